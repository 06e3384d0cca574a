"""Ids, joint sets and kinematics against GET-Zero's rules (shared/reference README) on a sample."""

import numpy as np
import pytest

from lerobot_get.hands import HandError, all_ids, get_hand, split_ids
from lerobot_get.hands.family import N_GRAPH_VARIANTS

PALM_TO_DIP_RPY = (1.5707963267948950037, -1.5707963267948945596, 0.0)
PIP_TO_FINGERTIP_RPY = (1.5707963267948958919, -1.570796326794896336, 0.0)
THUMB_BRIDGE_RPY = (-1.570796326794896558, 3.14, -1.9721522630516624601e-31)


def test_all_ids_build_with_between_2_and_16_joints():
    hands = [get_hand(i) for i in all_ids()]
    assert len(hands) == 633
    assert {h.id for h in hands} == {f"{i:03d}" for i in range(1, 634)}
    assert all(4 <= h.dof <= 16 for h in hands)
    # graph variants are distinct joint sets; 237-579 all have hand 001's joints
    assert len({tuple(h.joint_names) for h in hands[:N_GRAPH_VARIANTS]}) == N_GRAPH_VARIANTS
    assert all(h.joint_names == hands[0].joint_names for h in hands[236:579])


@pytest.mark.parametrize(
    "hand_id, fingers",
    [
        ("001", {"index": 4, "thumb": 4, "middle": 4, "ring": 4}),
        ("002", {"index": 4, "thumb": 4, "middle": 4, "ring": 3}),
        ("003", {"index": 4, "thumb": 4, "middle": 4, "ring": 2}),
        ("095", {"index": 1, "thumb": 4, "middle": 0, "ring": 4}),
        ("139", {"index": 4, "thumb": 3, "middle": 0, "ring": 4}),
        ("142", {"index": 4, "thumb": 3, "middle": 0, "ring": 1}),
    ],
)
def test_finger_counts_match_getzero(hand_id, fingers):
    assert get_hand(hand_id).fingers == fingers


def test_removed_links_are_bridged_by_rule():
    ring2 = get_hand("003")  # ring keeps dip, fingertip: MCP flexion 9 goes palm -> dip_3, then DIP 11
    assert [n for n in ring2.dfs_order if n in ("8", "9", "10", "11")] == ["9", "11"]
    j9 = ring2.joint("9")
    assert (j9.parent_link, j9.child_link) == ("palm_lower", "dip_3")
    assert j9.origin_xyz == get_hand("001").joint("9").origin_xyz
    np.testing.assert_allclose(j9.origin_rpy, PALM_TO_DIP_RPY)

    ring3 = get_hand("002")  # ring keeps mcp_joint, pip, fingertip: PIP joint 10 goes pip_3 -> fingertip_3
    j10 = ring3.joint("10")
    assert (j10.parent_link, j10.child_link) == ("pip_3", "fingertip_3")
    np.testing.assert_allclose(j10.origin_rpy, PIP_TO_FINGERTIP_RPY)
    assert "11" not in ring3.joint_names


def test_three_joint_thumb_keeps_motor_15_with_joint_14s_origin_and_limits():
    full, short = get_hand("001"), get_hand("139")
    assert "14" not in short.joint_names
    j15 = short.joint("15")
    assert (j15.parent_link, j15.child_link) == ("thumb_pip", "thumb_fingertip")
    assert j15.origin_xyz == full.joint("14").origin_xyz
    assert (j15.lower, j15.upper) == (full.joint("14").lower, full.joint("14").upper)
    np.testing.assert_allclose(j15.origin_rpy, THUMB_BRIDGE_RPY)


def test_dfs_order_is_index_thumb_middle_ring():
    assert get_hand("001").dfs_order == ("1", "0", "2", "3", "12", "13", "14", "15",
                                         "5", "4", "6", "7", "9", "8", "10", "11")
    assert get_hand("142").dfs_order == ("1", "0", "2", "3", "12", "13", "15", "9")


def test_link_extensions_move_the_next_joint_15mm_along_the_link():
    full = get_hand("001")
    assert get_hand("237").extended_links == []  # 237 = nothing extended
    assert get_hand("238").extended_links == ["fingertip_3_long"]  # last link varies fastest
    assert get_hand("579").extended_links == sorted(
        ["mcp_joint_long", "dip_long", "mcp_joint_2_long", "dip_2_long", "mcp_joint_3_long", "dip_3_long"]
    )
    h = get_hand("605")  # GET-Zero drew: index 3-joint + mcp_joint, dip_2, dip_3, thumb_dip extended
    assert h.extended_links == ["dip_2_long", "dip_3_long", "mcp_joint_long", "thumb_dip_long"]
    np.testing.assert_allclose(h.joint("0").origin_xyz, [-0.0122, 0.0531, 0.0145], atol=1e-6)
    np.testing.assert_allclose(h.joint("7").origin_xyz, [-4.088e-09, -0.0511, 0.0002], atol=1e-6)
    np.testing.assert_allclose(h.joint("15").origin_xyz, [-1.249e-16, 0.0616, 0.0002], atol=1e-6)
    assert h.joint("4").origin_xyz == full.joint("4").origin_xyz  # middle mcp_joint not extended
    assert h.joint("0").parent_link == "mcp_joint_long"


def test_splits_have_getzero_sizes_and_link_variants_extend_their_graph():
    sizes = {s: len(split_ids(s)) for s in ("train", "new_graph", "new_geo", "new_graph_geo")}
    assert sizes == {"train": 44, "new_graph": 10, "new_geo": 10, "new_graph_geo": 10}
    for graph_id, geo_id in zip(split_ids("new_graph"), split_ids("new_graph_geo")):
        assert get_hand(geo_id).joint_names == get_hand(graph_id).joint_names
        assert get_hand(geo_id).extended_links


@pytest.mark.parametrize("bad", ["0", "634", "9999", "nope"])
def test_unknown_ids_are_clear_errors(bad, user_home):
    with pytest.raises(HandError, match="unknown hand id|unknown hand"):
        get_hand(bad)


def test_spec_round_trips_through_dict():
    from lerobot_get.hands.spec import Hand

    for hand_id in ("001", "142", "605"):
        hand = get_hand(hand_id)
        assert Hand.from_dict(hand.to_dict()) == hand


def _hands_import_graph() -> dict[str, set[str]]:
    """lerobot_get.hands module -> the lerobot_get.hands modules it imports, at module or function level."""
    import ast
    from pathlib import Path

    import lerobot_get.hands

    pkg = "lerobot_get.hands"
    root = Path(lerobot_get.hands.__file__).parent
    modules = {pkg if p.stem == "__init__" else f"{pkg}.{p.stem}": p for p in root.glob("*.py")}
    graph = {}
    for name, path in modules.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: resolved against this module's package
                    base = pkg.rsplit(".", node.level - 1)[0]
                    source = f"{base}.{node.module}" if node.module else base
                else:
                    source = node.module
                # `from pkg import sub` imports the submodule; any other name comes from pkg itself
                subs = {f"{source}.{a.name}" for a in node.names} & modules.keys()
                deps |= subs or {source}
        graph[name] = {d for d in deps if d in modules and d != name}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` as a path (first module repeated at the end), or None."""
    done, path = set(), []

    def visit(name):
        if name in path:
            return path[path.index(name):] + [name]
        if name in done:
            return None
        path.append(name)
        for dep in sorted(graph[name]):
            if found := visit(dep):
                return found
        path.pop()
        done.add(name)
        return None

    return next((c for c in map(visit, sorted(graph)) if c), None)


def test_hands_modules_import_no_cycle():
    graph = _hands_import_graph()
    assert "lerobot_get.hands.user" in graph["lerobot_get.hands.registry"]  # function-level imports are seen
    cycle = _cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
