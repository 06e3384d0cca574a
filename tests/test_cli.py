"""The CLI contract (other stages and checks depend on it)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lerobot_get.cli import main
from lerobot_get.hands import get_hand
from lerobot_get.hands.kinematics import joint_positions

SHOW_KEYS = {"id", "joints", "spd", "parent_distance", "child_distance", "dfs_order"}
JOINT_KEYS = {"name", "parent", "parent_link", "child_link", "origin_xyz", "origin_rpy", "axis", "lower", "upper"}


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_list_counts_and_splits(capsys, user_home):
    rc, out, _ = run(capsys, "hand", "list", "--json")
    rows = json.loads(out)
    assert rc == 0 and len(rows) == 633
    assert sum(int(r["id"]) <= 236 for r in rows) == 236
    rc, out, _ = run(capsys, "hand", "list")
    assert "633 hands: 236 graph variants, 397 link-length variants, 0 user hands" in out
    rc, out, _ = run(capsys, "hand", "list", "--split", "new_graph", "--json")
    assert [r["id"] for r in json.loads(out)] == ["004", "024", "046", "071", "098", "122", "139", "142", "200", "204"]


def test_show_json_contract(capsys):
    rc, out, _ = run(capsys, "hand", "show", "142", "001", "--json")
    lines = [json.loads(line) for line in out.splitlines()]
    assert rc == 0 and [r["id"] for r in lines] == ["142", "001"]
    rec = lines[0]
    assert set(rec) == SHOW_KEYS
    assert all(set(j) == JOINT_KEYS for j in rec["joints"])
    names = [j["name"] for j in rec["joints"]]
    assert names == ["0", "1", "2", "3", "9", "12", "13", "15"]
    by_name = {j["name"]: j for j in rec["joints"]}
    assert by_name["1"]["parent"] is None and by_name["0"]["parent"] == "1" and by_name["15"]["parent"] == "13"
    assert by_name["9"]["child_link"] == "fingertip_3"
    n = len(names)
    assert all(len(rec[k]) == n and all(len(row) == n for row in rec[k])
               for k in ("spd", "parent_distance", "child_distance"))
    assert rec["parent_distance"][names.index("1")][names.index("3")] == 3
    assert rec["dfs_order"] == ["1", "0", "2", "3", "12", "13", "15", "9"]


def test_show_all_is_one_line_per_hand(capsys):
    rc, out, _ = run(capsys, "hand", "show", "all", "--json")
    assert rc == 0 and len(out.splitlines()) == 633


def test_fk_json(capsys):
    rc, out, _ = run(capsys, "hand", "fk", "139", "--q", '{"1": 0.4, "13": -0.2}', "--json")
    result = json.loads(out)
    hand = get_hand("139")
    q = np.zeros(hand.dof)
    q[hand.index("1")], q[hand.index("13")] = 0.4, -0.2
    expected = joint_positions(hand, q)
    assert list(result) == hand.joint_names
    np.testing.assert_allclose([result[n] for n in hand.joint_names], expected)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["hand", "show", "999", "--json"], "unknown hand id '999'"),
        (["hand", "fk", "142", "--q", '{"5": 0.1}'], "joint(s) 5 that hand 142 does not have"),
        (["hand", "fk", "142", "--q", "{oops"], "--q is not JSON"),
        (["hand", "fk", "001", "--q", '{"1": 99}'],
         "hand 001: joint 1 angle 99 rad is outside its limits [-0.314, 2.230]"),
    ],
)
def test_bad_input_is_one_line_error(capsys, argv, message, user_home):
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1


def test_export_urdf_and_mjcf(tmp_path, capsys):
    import mujoco
    import yourdfpy

    rc, _, _ = run(capsys, "hand", "export", "001", "142", "--format", "urdf", "--out", str(tmp_path))
    rc2, _, _ = run(capsys, "hand", "export", "001", "142", "--format", "mjcf", "--out", str(tmp_path))
    assert rc == rc2 == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["001.urdf", "001.xml", "142.urdf", "142.xml"]
    urdf = yourdfpy.URDF.load(str(tmp_path / "142.urdf"), load_meshes=False)
    assert sorted(urdf.actuated_joint_names, key=int) == get_hand("142").joint_names
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "142.xml"))
    assert model.nu == 8


def test_render_png_shows_the_hand(tmp_path):
    from PIL import Image

    script = Path(sys.executable).parent / "lerobot-get"
    out = tmp_path / "h.png"
    subprocess.run([str(script), "hand", "render", "139", "--out", str(out), "--width", "320", "--height", "240"],
                   check=True)
    img = np.asarray(Image.open(out))
    assert img.shape == (240, 320, 3)
    # the red palm is in the picture, not just background
    red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)
    assert red.mean() > 0.02


@pytest.mark.parametrize(
    "argv, message",
    [
        (["hand", "render", "001", "--out", "x.png", "--q", "[1, 2]"], "--q must be a JSON object"),
        (["hand", "render", "001", "--out", "x.png", "--q", '{"0": "x"}'], "--q values must be numbers"),
        (["hand", "render", "001", "--out", "picture"], "name it <something>.png"),
        (["hand", "render", "001", "--out", "x.png", "--width", "0"], "at least 16 pixels"),
        (["hand", "fk", "001", "--q", '{"0": NaN}'], "must be finite"),
        (["bench", "sim", "--envs", "0"], "--envs must be >= 1"),
    ],
)
def test_more_bad_input(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())  # nothing written


def test_exported_files_have_normal_permissions(tmp_path, capsys):
    import os

    assert main(["hand", "export", "001", "--format", "mjcf", "--out", str(tmp_path)]) == 0
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "001.xml").stat().st_mode & 0o777 == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == ["001.xml"]  # no temp file left


def test_broken_pipe_is_quiet():
    script = Path(sys.executable).parent / "lerobot-get"
    out = subprocess.run(f"'{script}' hand show all --json | head -1", shell=True, capture_output=True, text=True)
    assert out.stdout.startswith('{"id": "001"') and "error" not in out.stderr


def test_one_package_error_with_a_subclass_per_stage():
    import lerobot_get.hands
    import lerobot_get.hands.errors
    from lerobot_get import errors
    from lerobot_get.datasets.embodiments import DemoError

    stages = (errors.HandError, errors.SimError, errors.ExpertError, errors.DemoError, errors.RobotError)
    assert issubclass(errors.LerobotGetError, ValueError)
    assert all(issubclass(e, errors.LerobotGetError) and e is not errors.LerobotGetError for e in stages)
    assert lerobot_get.hands.HandError is lerobot_get.hands.errors.HandError is errors.HandError
    assert DemoError is errors.DemoError and not issubclass(DemoError, errors.HandError)


def test_the_shared_file_helpers_live_at_the_base():
    import importlib.util

    import lerobot_get.files

    assert callable(lerobot_get.files.write_atomic)
    assert importlib.util.find_spec("lerobot_get.hands.files") is None  # one place, below every stage


@pytest.mark.parametrize("error", ["HandError", "SimError", "ExpertError", "DemoError", "RobotError",
                                   "LerobotGetError"])
def test_the_cli_prints_any_stage_error_on_one_line(capsys, monkeypatch, error):
    from lerobot_get import errors
    from lerobot_get.cli import bench

    def fails(args):
        raise getattr(errors, error)("what went wrong")

    monkeypatch.setattr(bench, "cmd_bench_sim", fails)
    assert main(["bench", "sim"]) == 2
    assert capsys.readouterr().err == "lerobot-get: error: what went wrong\n"


POLICY_BENCH = {  # the shape of bench_policy's result, small
    "device": "cpu", "cpu_flags": ["avx2"], "native_bf16": False, "torch_threads": 2,
    "peak_gflops": {"fp32": {"2048x2048x2048": 100.0}, "bf16": {"2048x2048x2048": 20.0}},
    "best_native_peak_gflops": 100.0,
    "presets": {p: {"precision": "fp32", "batch_size": 8, "train_samples_per_s": 900.0,
                    "train_samples_per_s_fp32": 900.0, "parameters": 1000,  # no bf16 on a CPU without it
                    "reference_samples_per_s": 450.0, "speedup_vs_reference": 2.0, "train_gflop_per_sample": 0.01,
                    "train_gflops": 9.0, "select_action_ms_p50": 1.5, "select_action_ms_p99": 2.5,
                    "fraction_of_peak": 0.09} for p in ("paper", "small")},
    "end_to_end": {"dataset": "synthetic (20000 frames)", "preset": "small",
                   "runs": [{"batch_size": 64, "data_s": 0.01, "updt_s": 0.02, "data_over_updt": 0.5,
                             "samples_per_s": 2000.0, "fraction_of_model_only": 0.667}]},
}


@pytest.mark.parametrize("which", ["sim", "policy"])
def test_both_benchmarks_print_json_with_json_and_a_summary_without(capsys, monkeypatch, which):
    import lerobot_get.bench.policy as policy_bench
    import lerobot_get.bench.sim as sim_bench

    sim_result = {"hand": "139", "physics": "fast", "load": "the task's batch", "raw_steps_per_s": 5000.0,
                  "substeps": 5, "runs": [{"envs": 1, "threads": 1, "raw_steps_per_s": 5000.0,
                                           "control_steps_per_s": 900.0, "ratio": 0.9}]}

    def noisy(result):
        def bench(*args, **kwargs):
            print("a library talking on stdout")
            return result
        return bench

    monkeypatch.setattr(sim_bench, "bench_sim", noisy(sim_result))
    monkeypatch.setattr(policy_bench, "bench_policy", noisy(POLICY_BENCH))
    expected = sim_result if which == "sim" else POLICY_BENCH
    assert main(["bench", which, "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == expected  # stdout is the result alone
    assert main(["bench", which]) == 0
    out = capsys.readouterr().out
    assert "a library talking" not in out and "{" not in out
    assert ("control steps/s" in out) if which == "sim" else ("select_action p50 1.50 ms" in out)
