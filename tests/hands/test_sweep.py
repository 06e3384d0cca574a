"""``lerobot-get hand sweep``: a few hands built, exported, reloaded, their FK checked three ways, held at zero,
and compared with entries of GET-Zero's embodiment table (facts from shared/reference, written out here)."""

import json

import pytest

from lerobot_get.cli import main
from lerobot_get.errors import HandError
from lerobot_get.hands.sweep import FK_TOLERANCE_M, check_hand_files, failures, read_reference, sweep
from lerobot_get.hands.user import add_user_hand

# GET-Zero's table entries (getzero_embodiments.json) of the full hand 001 and the link-length variant 600
FULL = {"joints": [str(i) for i in range(16)], "extended_links": [],
        "dfs_order": ["1", "0", "2", "3", "12", "13", "14", "15", "5", "4", "6", "7", "9", "8", "10", "11"]}
REFERENCE = {"001": FULL, "600": {"joints": ["0", "1", "2", "3", "5", "7", "9", "11", "12", "13", "14", "15"],
                                  "dfs_order": ["1", "0", "2", "3", "12", "13", "14", "15", "5", "7", "9", "11"],
                                  "extended_links": ["dip_3_long", "dip_long", "fingertip_2_long", "thumb_dip_long"]}}


def test_a_few_hands_pass_every_check_and_match_getzero_s_table(tmp_path, capsys, user_home):
    reference = tmp_path / "embodiments.json"
    reference.write_text(json.dumps({"embodiments": REFERENCE}))
    (tmp_path / "h.yaml").write_text("name: no_middle\nremoved_joints: [4, 5, 6, 7, 14]\n")
    add_user_hand(tmp_path / "h.yaml")  # a user hand is swept too, but is not in GET-Zero's table
    assert main(["hand", "sweep", "001", "600", "no_middle", "--reference", str(reference), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["hands"] == 3 and summary["failures"] == {} and summary["all_finite"]
    assert summary["reference_ids"] == 2 and summary["reference_mismatches"] == {}
    assert summary["max_fk_err_urdf_m"] <= FK_TOLERANCE_M and summary["max_fk_err_mujoco_m"] <= FK_TOLERANCE_M
    assert 0 < summary["max_hold_abs_q_rad"] < 0.1  # gravity sags the PD-held fingers a little


def test_a_hand_that_differs_from_the_table_or_fails_a_check_is_named(tmp_path, capsys):
    moved = FULL | {"dfs_order": FULL["dfs_order"][8:] + FULL["dfs_order"][:8]}  # the middle finger first
    reference = tmp_path / "embodiments.json"
    reference.write_text(json.dumps({"embodiments": {"001": moved}}))
    assert main(["hand", "sweep", "001", "--reference", str(reference)]) == 2
    out, err = capsys.readouterr()
    assert "1 hands compared, 1 differ" in out
    assert err == "lerobot-get: error: 1 of 1 hands fail the sweep: 001: differs from GET-Zero's table in dfs_order\n"

    row = check_hand_files("139")
    assert failures(row) == []
    assert failures(row | {"fk_err_mujoco_m": 2e-3}) == ["FK vs MuJoCo off by 2.0e-03 m"]
    assert failures(row | {"finite": False}) == ["not finite while held"]
    assert failures(row | {"start_penetration_m": 0.01}) == ["parts interpenetrate 1.0e-02 m at the zero pose"]


def test_workers_check_the_same_hands_as_one_process():
    one, two = sweep(["001", "139"]), sweep(["001", "139"], workers=2)
    for summary in (one, two):
        summary.pop("sweep_wall_s"), summary.pop("generate_s_total")
    assert one == two


@pytest.mark.parametrize("text, message", [
    ("{not json", "JSONDecodeError"),
    ('{"splits": {}}', "KeyError"),
    ('{"embodiments": []}', "'embodiments' must map ids to embodiments"),
])
def test_a_bad_reference_is_refused_in_one_line(tmp_path, capsys, text, message):
    path = tmp_path / "table.json"
    path.write_text(text)
    with pytest.raises(HandError, match=message):
        read_reference(path)
    assert main(["hand", "sweep", "001", "--reference", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"lerobot-get: error: --reference {path}") and len(err.splitlines()) == 1
    assert main(["hand", "sweep", "001", "--workers", "0"]) == 2
    assert "--workers >= 1" in capsys.readouterr().err
