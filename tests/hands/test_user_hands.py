"""`hand add`: YAML and URDF descriptions, and every bad input as a one-line error with nothing written."""

import json

import numpy as np
import pytest

from lerobot_get.cli import main
from lerobot_get.hands import HandError, get_hand
from lerobot_get.hands.graph import joint_features
from lerobot_get.hands.kinematics import joint_positions
from lerobot_get.hands.urdf import urdf_text
from lerobot_get.hands.user import add_user_hand, hands_dir


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_yaml_hand_equals_the_getzero_variant(tmp_path, user_home):
    # hand 139: middle finger removed, thumb joint 14 removed
    path = write(tmp_path, "h.yaml", "name: no_middle\nremoved_joints: [4, 5, 6, 7, 14]\n")
    hand, target = add_user_hand(path)
    assert hand.id == "no_middle"
    assert sorted(p.name for p in target.iterdir()) == ["hand.json", "no_middle.urdf", "no_middle.xml"]
    again = get_hand("no_middle")
    ref = get_hand("139")
    assert again.joint_names == ref.joint_names and again.dfs_order == ref.dfs_order
    q = np.random.default_rng(0).uniform(ref.lower, ref.upper)
    np.testing.assert_allclose(joint_positions(again, q), joint_positions(ref, q))


def test_yaml_extensions_and_cli(tmp_path, user_home, capsys):
    path = write(tmp_path, "h.yaml",
                 "name: long_index\nremoved_joints: [3]\nextended_links: [mcp_joint, thumb_dip_long]\n")
    assert main(["hand", "add", str(path)]) == 0
    assert "added hand 'long_index'" in capsys.readouterr().out
    hand = get_hand("long_index")
    assert hand.extended_links == ["mcp_joint_long", "thumb_dip_long"]
    assert main(["hand", "show", "long_index", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["id"] == "long_index" and len(rec["joints"]) == 15
    main(["hand", "list"])
    assert "1 user hands" in capsys.readouterr().out


def test_urdf_hand_round_trip(tmp_path, user_home):
    path = write(tmp_path, "my_605.urdf", urdf_text(get_hand("605")))
    hand, _ = add_user_hand(path)
    assert hand.id == "my_605"
    ref = get_hand("605")
    assert hand.joint_names == ref.joint_names and hand.extended_links == ref.extended_links
    q = np.random.default_rng(1).uniform(ref.lower, ref.upper)
    np.testing.assert_allclose(joint_positions(hand, q), joint_positions(ref, q), atol=1e-12)
    # GET's per-joint tokens see the same hand whichever way it was described
    np.testing.assert_allclose(joint_features(hand), joint_features(ref), atol=1e-12)


FULL = urdf_text(get_hand("142"))


@pytest.mark.parametrize(
    "filename, text, message",
    [
        ("a.yaml", "name: a\nremoved_joints: [16]\n", "removed_joints 16 are not LEAP motor ids"),
        ("a.yaml", "name: a\nremoved_joints: [2]\n", "leaves a gap"),
        ("a.yaml", "name: a\nremoved_joints: [0]\n", "leaves a gap"),
        ("a.yaml", "name: a\nremoved_joints: [" + ", ".join(str(i) for i in range(16)) + "]\n", "no joint at all"),
        ("a.yaml", "name: a\nextended_links: [pip]\n", "cannot be extended"),
        ("a.yaml", "name: a\nextended_links: [elbow]\n", "unknown link 'elbow'"),
        ("a.yaml", "name: a\nremoved_joints: [4, 5, 6, 7]\nextended_links: [dip_2]\n", "not present in this hand"),
        ("a.yaml", "name: a\ncolour: red\n", "unknown key(s) colour"),
        ("a.yaml", "name: 123\n", "must be lowercase letters"),
        ("a.yaml", "name: a\nremoved_joints: [3\n", "not valid YAML"),
        ("a.urdf", FULL.replace('joint name="9"', 'joint name="21"'), "not a LEAP motor id"),
        ("a.urdf", FULL.replace('joint name="9"', 'joint name="0"'), "duplicate joint name '0'"),
        ("a.urdf", FULL.replace('<child link="fingertip"/>', '<child link="mcp_joint"/>', 1), "child of two joints"),
        ("a.urdf", FULL.replace('<parent link="pip"/>', '<parent link="dip"/>', 1), "cycle"),
        ("a.urdf", FULL.replace('<parent link="palm_lower"/>', '<parent link="pip"/>', 1), "not connected"),
        ("a.urdf", FULL[: len(FULL) // 2], "not a readable URDF"),
        # limits the motor would follow many turns past its stops (current-based position mode)
        ("a.urdf", FULL.replace('lower="-0.506"', 'lower="-inf"'), "joint '2' has a non-finite limit [-inf, 1.885]"),
        ("a.urdf", FULL.replace('upper="1.885"', 'upper="nan"'), "joint '2' has a non-finite limit"),
        ("a.urdf", FULL.replace('upper="1.885"', 'upper="1e9"'), "joint '2' limits [-0.506, 1000000000.0] rad leave"),
        ("a.urdf", FULL.replace('lower="-0.506" upper="1.885"', 'lower="-7" upper="7"'),
         "joint '2' limits [-7.0, 7.0] rad leave the motor's one turn around its calibrated zero"),
        ("a.urdf", FULL.replace('upper="1.885"', 'upper="3.1416"'), "joint '2' limits [-0.506, 3.1416] rad leave"),
        ("a.urdf", FULL.replace('<origin xyz="0.014999999999999968', '<origin xyz="nan', 1),
         "joint '2' has a non-finite origin or axis"),
        ("a.urdf", FULL.replace('<origin xyz="0.014999999999999968', '<origin xyz="1000.0', 1),
         "joint '2' sits 1e+03 m from its parent link's frame; a LEAP-derived link is at most 0.25 m long"),
    ],
)
def test_bad_descriptions(tmp_path, user_home, capsys, filename, text, message):
    path = write(tmp_path, filename, text)
    assert main(["hand", "add", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert len(err.strip().splitlines()) == 1
    assert not hands_dir().exists() or not any(hands_dir().iterdir())  # nothing half-written


def test_unreadable_file_and_existing_name(tmp_path, user_home, capsys):
    assert main(["hand", "add", str(tmp_path / "missing.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err
    path = write(tmp_path, "h.yaml", "name: twice\nremoved_joints: [3]\n")
    add_user_hand(path)
    with pytest.raises(HandError, match="already exists"):
        add_user_hand(path)
    add_user_hand(path, force=True)
    assert get_hand("twice").dof == 15


@pytest.mark.parametrize(
    "text, message",
    [
        ("name: a\nremoved_joints: 3\n", "removed_joints must be a list"),
        ('name: a\nremoved_joints: "12"\n', "removed_joints must be a list"),
        ('name: a\nextended_links: "dip"\n', "extended_links must be a list"),
    ],
)
def test_scalars_where_lists_belong(tmp_path, user_home, capsys, text, message):
    assert main(["hand", "add", str(write(tmp_path, "a.yaml", text))]) == 2
    assert message in capsys.readouterr().err


def test_empty_description_falls_back_and_files_are_readable(tmp_path, user_home):
    hand, target = add_user_hand(write(tmp_path, "d.yaml", "name: d\ndescription:\nremoved_joints: [3]\n"))
    assert hand.description == "user hand from d.yaml"
    from lerobot_get.files import umask

    assert target.stat().st_mode & 0o777 == 0o777 & ~umask()  # not mkdtemp's private 0700


def test_two_names_sharing_a_hand_code_are_refused(tmp_path, user_home, capsys):
    """h310 and h1427 both hash to code 782159: the second is refused, and nothing that maps codes keeps one of two."""
    import shutil

    from lerobot_get.datasets.embodiments import DemoEmbodiments, read_embodiments, write_embodiments
    from lerobot_get.errors import DemoError
    from lerobot_get.hands import hand_code
    from lerobot_get.policies.get.structure import HandBank

    assert hand_code("h310") == hand_code("h1427") == 782159
    assert main(["hand", "add", str(write(tmp_path, "a.yaml", "name: h310\nremoved_joints: [3]\n"))]) == 0
    capsys.readouterr()
    assert main(["hand", "add", str(write(tmp_path, "b.yaml", "name: h1427\nremoved_joints: [7]\n"))]) == 2
    err = capsys.readouterr().err
    assert err == ("lerobot-get: error: hand name 'h1427' travels as hand code 782159, which user hand 'h310' "
                   "already has: choose another name (--name)\n")
    assert not (hands_dir() / "h1427").exists()
    # a hand.json put there by hand (or by an older version) still cannot share a code anywhere downstream
    shutil.copytree(hands_dir() / "h310", hands_dir() / "h1427")
    both = [get_hand("h310"), get_hand("h1427")]
    with pytest.raises(DemoError, match="the hands collected: hands 'h310' and 'h1427' share hand code 782159"):
        DemoEmbodiments.of_episodes(both)
    with pytest.raises(HandError, match="hands 'h310' and 'h1427' share hand code 782159"):
        HandBank({h.id: h.to_dict() for h in both})
    one = DemoEmbodiments.of_episodes(both[:1])
    with pytest.raises(DemoError, match="the datasets being combined: hands 'h310' and 'h1427' share"):
        one + DemoEmbodiments.of_episodes(both[1:])
    forged = DemoEmbodiments({h.id: h for h in both}, {h.id: "" for h in both}, ["h310", "h1427"])
    (tmp_path / "ds" / "meta").mkdir(parents=True)
    write_embodiments(tmp_path / "ds", forged)
    with pytest.raises(DemoError, match="embodiments.json: hands 'h310' and 'h1427' share hand code 782159"):
        read_embodiments(tmp_path / "ds")
    write_embodiments(tmp_path / "ds", one)
    path = tmp_path / "ds" / "meta" / "embodiments.json"
    path.write_text(path.read_text().replace('"code": 782159', '"code": 1001'))
    with pytest.raises(DemoError, match="hand 'h310' is listed with code 1001, but its frames travel as 782159"):
        read_embodiments(tmp_path / "ds")


def test_one_unreadable_user_hand_is_skipped_and_named_by_hand_list(tmp_path, user_home, capsys):
    add_user_hand(write(tmp_path, "good.yaml", "name: good\nremoved_joints: [3]\n"))
    add_user_hand(write(tmp_path, "bad.yaml", "name: bad\nremoved_joints: [7]\n"))
    spec = hands_dir() / "bad" / "hand.json"
    spec.write_text(spec.read_text().replace('"origin_xyz": [', '"origin_xyz": [NaN, ', 1))  # edited by hand
    assert main(["hand", "list"]) == 0
    out, err = capsys.readouterr()
    assert "635 hands: 236 graph variants, 397 link-length variants, 1 user hands" not in out
    assert "634 hands: 236 graph variants, 397 link-length variants, 1 user hands" in out and "good" in out
    assert err.startswith("lerobot-get: warning: skipped user hand 'bad': ") and len(err.splitlines()) == 1
    assert main(["hand", "list", "--json"]) == 0
    assert [r["id"] for r in json.loads(capsys.readouterr().out)][-1] == "good"
