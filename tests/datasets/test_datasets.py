"""Demo datasets: schema round-trip, embodiment metadata, merge, resume, bad input, Hub upload, viz."""

import json
import shutil
import subprocess
import sys
from contextlib import closing
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import SMALL_COLLECTION as SMALL
from conftest import shipped_experts as _experts

from lerobot_get.cli import main
from lerobot_get.datasets import FEATURES, DemoError, read_embodiments
from lerobot_get.datasets import collect as collect_module
from lerobot_get.datasets.collect import CollectConfig, collect, parts_dir
from lerobot_get.datasets.embodiments import (
    DemoEmbodiments,
    check_dataset,
    demo_info,
    write_embodiments,
)
from lerobot_get.datasets.merge import push_demos
from lerobot_get.hands import get_hand, hand_code, split_ids
from lerobot_get.hands.urdf import load_urdf, urdf_text
from lerobot_get.hands.user import add_user_hand
from lerobot_get.paths import SHIPPED_EXPERTS
from lerobot_get.sim.gym_env import LeapCubeRotateEnv


def _frames(root: Path) -> dict:
    return pq.read_table(sorted((root / "data").glob("*/*.parquet"))).to_pydict()


def test_schema_round_trip_through_lerobot(demos):
    from lerobot.datasets import LeRobotDataset

    root, summary = demos
    assert summary["episodes"] == 12 and not parts_dir(root).exists()
    dataset = LeRobotDataset("local/two_hands", root=root)
    assert dataset.meta.total_episodes == 12 and dataset.fps == 20 and dataset.meta.robot_type == "leap_hand"
    for key, feature in FEATURES.items():
        assert dataset.meta.features[key]["shape"] == feature["shape"]
        assert dataset.meta.features[key]["names"] == feature["names"]
    hand = get_hand("009")
    item = dataset[dataset.meta.episodes[7]["dataset_from_index"] + 3]  # an episode of hand 009
    mask = item["observation.joint_mask"].numpy()
    slots = [int(j) for j in hand.joint_names]
    assert np.flatnonzero(mask).tolist() == slots
    state = item["observation.state"].numpy()
    assert np.all(state[mask == 0] == 0) and np.all(item["action"].numpy()[mask == 0] == 0)
    assert np.all((state[slots] >= hand.lower - 0.05) & (state[slots] <= hand.upper + 0.05))
    assert int(item["observation.hand_index"]) == hand_code("009")
    assert np.all(np.abs(item["action"].numpy()) <= 1)
    assert item["task"].startswith("Rotate the cube")


def test_dataset_keys_are_the_envs_observation(demos, primed_grasps):
    """What the dataset stores is what the LeRobot env emits, key for key (agent_pos -> observation.state)."""
    from lerobot_get.sim.lerobot_env import LeapCubeEnv

    with closing(LeapCubeRotateEnv(hand="009")) as env:
        obs, _ = env.reset(seed=0)
        mapping = LeapCubeEnv().features_map
        assert {mapping[k] for k in obs} | {"action"} == set(FEATURES)
        for key, value in obs.items():
            assert value.shape == FEATURES[mapping[key]]["shape"] and value.dtype == np.float32
        assert obs["hand_index"][0] == hand_code("009")


def test_every_episode_has_its_hand(demos):
    root, summary = demos
    info = demo_info(root)
    assert info["hands"] == ["001", "009"]
    assert [e["hand"] for e in info["episodes"]] == ["001"] * 6 + ["009"] * 6
    assert all(1 <= e["length"] <= 50 for e in info["episodes"])
    assert sum(e["length"] for e in info["episodes"]) == summary["frames"]
    embodiments = read_embodiments(root)
    for hand_id in ("001", "009"):
        hand = get_hand(hand_id)
        assert embodiments.hands[hand_id].to_dict() == hand.to_dict()
        assert embodiments.urdf[hand_id] == urdf_text(hand)
        urdf = load_urdf(embodiments.urdf[hand_id])
        assert sorted(urdf.joint_map) == sorted(hand.joint_names)
    # per frame too: the hand code agrees with the metadata for every frame
    frames = _frames(root)
    for episode, code in zip(frames["episode_index"], frames["observation.hand_index"], strict=True):
        assert int(code) == hand_code(embodiments.episodes[episode])


def test_a_user_hand_travels_with_its_description(user_home, tmp_path):
    spec = tmp_path / "no_ring.yaml"
    spec.write_text("name: no_ring\nremoved_joints: [8, 9, 10, 11]\n")
    hand, _ = add_user_hand(spec)
    root = tmp_path / "ds"
    (root / "meta").mkdir(parents=True)
    write_embodiments(root, DemoEmbodiments.of_episodes([get_hand("001"), hand, hand]))
    shutil.rmtree(user_home)  # a machine that never saw the hand
    read = read_embodiments(root)
    assert read.hand(2).to_dict() == hand.to_dict() and read.hand(0).id == "001"
    assert read.codes()[hand_code("no_ring")] == "no_ring" and hand_code("no_ring") >= 1000


def test_merge_keeps_embodiments(demos, tmp_path):
    root, _ = demos
    single = tmp_path / "single_009"
    config = CollectConfig(hours=2 * 50 / 20 / 3600, num_envs=2, episode_steps=50, threads=1, seed=3, pd_gains=True)
    collect([get_hand("009")], _experts("009"), single, config, progress=False)  # with GET-Zero's PD-gain draws
    merged = tmp_path / "merged"
    assert main(["demos", "merge", str(single), str(root), "--out", str(merged), "--json"]) == 0
    info = demo_info(merged)
    assert info["hands"] == ["009", "001"]
    assert [e["hand"] for e in info["episodes"]] == ["009"] * 2 + ["001"] * 6 + ["009"] * 6
    before = demo_info(single)["episodes"] + demo_info(root)["episodes"]
    assert [e["length"] for e in info["episodes"]] == [e["length"] for e in before]
    first = before[0]["length"]
    assert np.allclose(_frames(merged)["action"][:first], _frames(single)["action"][:first])
    assert "| 009 | 12 | 8 |" in (merged / "README.md").read_text()  # the card's hand table


def test_an_interrupted_collection_resumes_to_the_same_dataset(demos, tmp_path, monkeypatch):
    root, _ = demos
    out = tmp_path / "resumed"
    real_write = collect_module.write_part
    calls = []

    def crash_after_two(part_root, *args):
        calls.append(part_root)
        if len(calls) == 3:  # the third part dies half-written: a folder, no embodiments file
            (part_root / "data").mkdir(parents=True)
            raise KeyboardInterrupt
        real_write(part_root, *args)

    monkeypatch.setattr(collect_module, "write_part", crash_after_two)
    hands = [get_hand("001"), get_hand("009")]
    with pytest.raises(KeyboardInterrupt):
        collect(hands, _experts("001", "009"), out, SMALL, progress=False)
    assert not out.exists() and (calls[2] / "data").exists()
    monkeypatch.setattr(collect_module, "write_part", real_write)
    with pytest.raises(DemoError, match="other settings"):
        collect(hands, _experts("001", "009"), out, CollectConfig(**{**SMALL.__dict__, "seed": 1}), progress=False)
    summary = collect(hands, _experts("001", "009"), out, SMALL, progress=False)
    # parts are written round by round across the hands: 001 r0, 009 r0, then 001 r1 died
    assert summary["hands"]["001"]["rounds_resumed"] == 1 and summary["hands"]["009"]["rounds_resumed"] == 1
    assert demo_info(out) == demo_info(root)
    fresh, resumed = _frames(root), _frames(out)
    for key in FEATURES:
        assert np.array_equal(np.asarray(fresh[key]), np.asarray(resumed[key])), key
    with pytest.raises(DemoError, match="already holds"):
        collect(hands, _experts("001", "009"), out, SMALL, progress=False)


def _copy(root: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "copy"
    shutil.copytree(root, copy)
    return copy


def test_features_that_do_not_match_the_schema(demos, tmp_path, capsys):
    copy = _copy(demos[0], tmp_path)
    info_path = copy / "meta" / "info.json"
    info = json.loads(info_path.read_text())
    info["features"]["observation.state"]["shape"] = [12]
    info_path.write_text(json.dumps(info))
    with pytest.raises(DemoError, match=r"info.json: features do not match.*'observation.state' has shape \(12,\)"):
        check_dataset(copy)
    assert main(["demos", "info", str(copy)]) == 2
    err = capsys.readouterr().err
    assert "info.json" in err and len(err.strip().splitlines()) == 1


def test_an_episode_of_an_unknown_hand(demos, tmp_path):
    copy = _copy(demos[0], tmp_path)
    path = copy / "meta" / "embodiments.json"
    data = json.loads(path.read_text())
    data["episodes"][4] = "139"
    path.write_text(json.dumps(data))
    with pytest.raises(DemoError,
                       match=r"embodiments.json: episode 4 names hand '139', which the file does not describe"):
        read_embodiments(copy)
    data["hands"]["139"] = data["hands"]["001"] | {"code": 139}
    path.write_text(json.dumps(data))
    with pytest.raises(DemoError,
                       match=r"episode 4 has frames of hand\(s\) \['001'\], but meta/embodiments.json says 139"):
        check_dataset(copy)


def test_a_truncated_parquet_file(demos, tmp_path):
    copy = _copy(demos[0], tmp_path)
    data_file = sorted((copy / "data").glob("*/*.parquet"))[0]
    data_file.write_bytes(data_file.read_bytes()[:-100])
    with pytest.raises(DemoError, match=rf"{data_file.name} is not a readable parquet file"):
        check_dataset(copy)
    with pytest.raises(DemoError, match="not a lerobot_get demo dataset"):
        read_embodiments(tmp_path)


def test_a_truncated_tasks_file(demos, tmp_path, capsys):
    copy = _copy(demos[0], tmp_path)
    tasks = copy / "meta" / "tasks.parquet"
    tasks.write_bytes(tasks.read_bytes()[:-100])
    with pytest.raises(DemoError,
                       match=r"meta/tasks.parquet is not a readable parquet file \(truncated or corrupt\?\)"):
        check_dataset(copy)
    assert main(["demos", "info", str(copy)]) == 2
    err = capsys.readouterr().err
    assert "tasks.parquet is not a readable parquet file" in err and len(err.strip().splitlines()) == 1
    tasks.unlink()
    with pytest.raises(DemoError, match=r"meta/tasks.parquet is missing"):
        check_dataset(copy)


def test_push_to_hub_uploads_the_embodiments_and_the_card(demos, monkeypatch):
    """The Hub is faked at its API (no network): what would be uploaded, and the card text."""
    from huggingface_hub import DatasetCard
    from lerobot.datasets import lerobot_dataset

    calls = {}

    class FakeHub:
        def create_repo(self, **kwargs):
            calls["create_repo"] = kwargs

        def upload_folder(self, **kwargs):
            calls["upload_folder"] = kwargs

        def delete_tag(self, *args, **kwargs):
            pass

        def create_tag(self, repo_id, tag, **kwargs):
            calls["tag"] = tag

    monkeypatch.setattr(lerobot_dataset, "HfApi", FakeHub)
    monkeypatch.setattr(DatasetCard, "push_to_hub",
                        lambda card, **kwargs: calls.setdefault("card", (str(card), kwargs)))
    root, _ = demos
    push_demos(root, "me/leap_demos", private=True)
    upload = calls["upload_folder"]
    assert Path(upload["folder_path"]) == root and upload["repo_type"] == "dataset"
    assert upload["ignore_patterns"] == ["images/", "videos/"]  # meta/embodiments.json goes up with meta/
    assert calls["create_repo"]["private"] is True and calls["tag"] == "v3.0"
    card, kwargs = calls["card"]
    assert kwargs["repo_id"] == "me/leap_demos"
    assert "| 001 | 16 | 6 |" in card and "meta/embodiments.json" in card and "observation.hand_index" in card


def test_lerobots_dataset_visualiser_reads_it(demos, tmp_path):
    pytest.importorskip("rerun")
    root, _ = demos
    result = subprocess.run([str(Path(sys.executable).with_name("lerobot-dataset-viz")), "--repo-id", "local/two_hands",
                             "--root", str(root), "--episode-index", "7", "--mode", "local", "--save", "1",
                             "--output-dir", str(tmp_path), "--num-workers", "0"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    recordings = list(tmp_path.glob("*.rrd"))
    assert recordings and recordings[0].stat().st_size > 1000


def test_collect_cli_errors(tmp_path, capsys):
    no_expert = next(h for h in split_ids("new_graph") if not (SHIPPED_EXPERTS / h).exists())
    assert main(["demos", "collect", "--hands", no_expert, "--hours", "0.01", "--out", str(tmp_path / "x")]) == 2
    assert f"no expert for hand {no_expert}" in capsys.readouterr().err
    assert main(["demos", "collect", "--hands", "001", "--hours", "0", "--out", str(tmp_path / "x")]) == 2
    assert "--hours must be > 0" in capsys.readouterr().err
    assert main(["demos", "collect", "--hands", "001", "--hours", "0.01", "--student", str(tmp_path), "--out",
                 str(tmp_path / "x")]) == 2
    assert "model.safetensors is missing" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_dart_noise_and_a_dagger_student_drive_but_the_expert_labels(small_grasps, tmp_path):
    from lerobot_get.conventions import ACTION_SCALE
    from lerobot_get.eval.sim_policy import hands_policy_factory
    from lerobot_get.experts.policy import ExpertPolicy
    from lerobot_get.policies.get import GETPolicy
    from lerobot_get.policies.get.configuration_get import demo_schema_config
    from lerobot_get.sim.task import CubeRotation, Randomization, TaskConfig

    hand = get_hand("001")
    config = TaskConfig(episode_steps=20, randomization=Randomization(enabled=True, pushes=False))
    slots = [int(j) for j in hand.joint_names]
    task = CubeRotation(hand, small_grasps("001"), 2, config, seed=0, threads=1, auto_reset=False)
    try:
        expert = ExpertPolicy.load(_experts("001")["001"], 2, hand)
        GETPolicy(demo_schema_config("small")).save_pretrained(tmp_path / "student")  # an untrained student
        runs = {noise: collect_module.rollout_round([task], [expert], [(0, 1, 0)], [2], action_noise=noise)[0][0]
                for noise in (0.0, 0.3)}
        student = collect_module.rollout_round([task], [expert], [(0, 1, 0)], [2],
                                               actor=hands_policy_factory(f"get:{tmp_path / 'student'}")([task]))[0][0]
    finally:
        task.close()
    clean, noisy = runs[0.0][0], runs[0.3][0]
    for driven in (noisy, student[0]):
        assert np.array_equal(clean["observation.state"][0], driven["observation.state"][0])  # same start
        assert np.array_equal(clean["action"][0], driven["action"][0])  # the label is the expert's action there
        assert not np.allclose(clean["observation.state"][-1], driven["observation.state"][-1])  # another path

    def executed(episode):  # target_{t+1} - target_t = action_t / 24 where the target stays inside the limits
        target = episode["observation.pd_target"][:, slots].astype(np.float64)
        step = np.diff(target, axis=0) / ACTION_SCALE
        inside = (np.abs(step) < 0.999) & (target[1:] > hand.lower + 1e-5) & (target[1:] < hand.upper - 1e-5)
        return step[inside], episode["action"][:-1, slots][inside]

    step, label = executed(clean)
    assert len(step) > 100 and np.allclose(step, label, atol=1e-3)  # noise 0: the recorded action is the one executed
    step, label = executed(noisy)
    assert np.std(step - label) == pytest.approx(0.3, rel=0.25)  # noise 0.3: executed = label + N(0, 0.3²)
    step, label = executed(student[0])
    assert not np.allclose(step, label, atol=0.05)  # the student's actions moved the hand, the expert's were recorded
    with pytest.raises(DemoError, match="--action-noise in"):
        CollectConfig(action_noise=2.0)


def test_an_expert_with_nan_weights_stops_the_collection_naming_its_hand(small_grasps, tmp_path, capsys):
    """Its NaN labels are neither executed nor recorded, also where a student drives (DAgger)."""
    import torch

    from lerobot_get.errors import ActionError
    from lerobot_get.experts.policy import ExpertPolicy
    from lerobot_get.sim.evaluate import PerHand, ZeroPolicy
    from lerobot_get.sim.task import CubeRotation, TaskConfig

    broken = tmp_path / "experts" / "001"
    broken.mkdir(parents=True)
    module = torch.jit.load(str(_experts("001")["001"]))
    with torch.no_grad():
        for p in module.parameters():
            p.fill_(float("nan"))
    module.save(str(broken / "policy.pt"))
    (broken / "manifest.json").write_bytes((_experts("001")["001"].parent / "manifest.json").read_bytes())
    out = tmp_path / "demos"
    assert main(["demos", "collect", "--hands", "001", "--experts", str(broken.parent), "--hours", "0.001",
                 "--envs", "2", "--threads", "1", "--out", str(out)]) == 2
    assert capsys.readouterr().err == ("lerobot-get: error: hand 001's expert gave a NaN or inf action (32 of 32 "
                                       "values): its checkpoint is broken; nothing of this round is written\n")
    assert not out.exists()

    hand = get_hand("001")
    task = CubeRotation(hand, small_grasps("001"), 2, TaskConfig(episode_steps=20), seed=0, threads=1, auto_reset=False)
    try:
        expert = ExpertPolicy.load(broken / "policy.pt", 2, hand)
        student = PerHand([task], ZeroPolicy)  # a finite actor
        with pytest.raises(ActionError, match="hand 001's expert gave a NaN or inf action"):
            collect_module.rollout_round([task], [expert], [(0, 1, 0)], [2], actor=student)
    finally:
        task.close()


def test_no_silent_duplicates(demos, tmp_path, capsys):
    """A hand named twice, a dataset merged with itself or a copy of it, --out inside an input: refused, one line,
    nothing written."""
    root, _ = demos
    assert main(["demos", "collect", "--hands", "001", "1", "--hours", "0.01", "--out", str(tmp_path / "x")]) == 2
    assert capsys.readouterr().err == ("lerobot-get: error: hand 001 is given twice ('001' and '1'); "
                                       "name each hand once\n")
    assert not (tmp_path / "x").exists() and not (tmp_path / "x.parts").exists()
    link = tmp_path / "same"
    link.symlink_to(root)
    for twice in ([root, root], [root, link]):
        assert main(["demos", "merge", *map(str, twice), "--out", str(tmp_path / "m")]) == 2
        err = capsys.readouterr().err
        assert "is given twice" in err and "would duplicate every episode" in err and len(err.splitlines()) == 1
    copy = _copy(root, tmp_path)
    assert main(["demos", "merge", str(root), str(copy), "--out", str(tmp_path / "m")]) == 2
    assert capsys.readouterr().err == (f"lerobot-get: error: {copy} holds the same episodes as {root} (identical "
                                       "meta/ and data files): merging a dataset with a copy of itself would "
                                       "duplicate every episode\n")
    inside = root / "merged"
    assert main(["demos", "merge", str(root), "--out", str(inside)]) == 2
    assert f"--out {inside} is inside the input dataset {root}" in capsys.readouterr().err
    assert not (tmp_path / "m").exists() and not inside.exists()


def test_info_says_the_datasets_fps_and_merge_refuses_another(demos, tmp_path, capsys):
    copy = _copy(demos[0], tmp_path)
    info_path = copy / "meta" / "info.json"
    info_path.write_text(json.dumps(json.loads(info_path.read_text()) | {"fps": 30}))
    assert main(["demos", "info", str(copy)]) == 0
    assert "h at 30 Hz)" in capsys.readouterr().out
    assert main(["demos", "info", str(copy), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["fps"] == 30
    assert main(["demos", "merge", str(demos[0]), str(copy), "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert err == (f"lerobot-get: error: {copy} is recorded at 30 fps, {demos[0]} at 20: "
                   "datasets of different frame rates cannot be merged\n")
    info_path.write_text(json.dumps(json.loads(info_path.read_text()) | {"fps": "20"}))
    assert main(["demos", "info", str(copy)]) == 2
    assert "fps must be a whole number of frames per second >= 1, got '20'" in capsys.readouterr().err


def test_a_second_writer_into_the_same_out_is_refused_at_once(tmp_path, capsys):
    """Another process holds --out (a collection still running): refused in one line, its work untouched."""
    out = tmp_path / "shared"
    script = (f"import sys\nfrom lerobot_get.files import writer_lock\nwith writer_lock({str(out)!r}):\n"
              "    print('held', flush=True)\n    sys.stdin.read()\n")
    holder = subprocess.Popen([sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert main(["demos", "collect", "--hands", "001", "--hours", "0.01", "--out", str(out)]) == 2
        assert capsys.readouterr().err == (f"lerobot-get: error: {out} is being written by another process (it holds "
                                           f"{tmp_path / '.shared.lock'}): wait for it to finish, or choose another "
                                           "--out\n")
        assert main(["demos", "merge", str(tmp_path / "a"), "--out", str(out)]) == 2
        assert "is being written by another process" in capsys.readouterr().err
        assert not out.exists() and not (tmp_path / "shared.parts").exists()
    finally:
        holder.stdin.close()
        holder.wait(timeout=60)
    assert main(["demos", "merge", str(tmp_path / "a"), "--out", str(out)]) == 2  # free again: on to the next check
    assert "is being written" not in capsys.readouterr().err


def test_ctrl_c_says_what_stopped_and_how_to_resume(tmp_path, capsys, monkeypatch):
    import lerobot_get.datasets.collect as collect_module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(collect_module, "collect", interrupted)
    out = tmp_path / "demos"
    assert main(["demos", "collect", "--hands", "001", "--hours", "0.01", "--out", str(out)]) == 130
    assert capsys.readouterr().err == (f"lerobot-get: interrupted: demos collect stopped; run the same command "
                                       f"again: it resumes from {out}.parts/\n")


def test_a_hands_episodes_do_not_depend_on_the_hands_simulated_beside_it(tmp_path):
    from lerobot_get.eval.sim_policy import hands_policy_factory
    from lerobot_get.experts.policy import ExpertPolicy
    from lerobot_get.policies.get import GETPolicy
    from lerobot_get.policies.get.configuration_get import demo_schema_config
    from lerobot_get.sim.grasps import load_grasps
    from lerobot_get.sim.task import CubeRotation, Randomization, TaskConfig

    config = TaskConfig(episode_steps=15, randomization=Randomization(enabled=True, pushes=False))
    hands = [get_hand("001"), get_hand("009")]
    GETPolicy(demo_schema_config("small")).save_pretrained(tmp_path / "student")
    student = hands_policy_factory(f"get:{tmp_path / 'student'}")

    def rounds(ids, actor):
        tasks = [CubeRotation(h, load_grasps(h, "fast", threads=1, progress=False), 3, config, seed=0, threads=1,
                              auto_reset=False) for h in hands if h.id in ids]
        try:
            experts = [ExpertPolicy.load(_experts(t.hand.id)[t.hand.id], 3, t.hand) for t in tasks]
            seeds = [(0, hand_code(t.hand.id), 0) for t in tasks]
            return collect_module.rollout_round(tasks, experts, seeds, [3] * len(tasks), 0.2,
                                                student(tasks) if actor else None)
        finally:
            for task in tasks:
                task.close()

    for actor in (False, True):
        together, alone = rounds({"001", "009"}, actor), rounds({"009"}, actor)
        assert together[1][1]["env_seconds"] == alone[0][1]["env_seconds"]
        for key in FEATURES:
            for beside, single in zip(together[1][0], alone[0][0], strict=True):
                if actor:  # the student's arithmetic on 6 envs instead of 3: equal to float32 rounding
                    np.testing.assert_allclose(beside[key], single[key], atol=1e-4, err_msg=key)
                else:      # the experts and DART noise are per hand: bit for bit
                    assert np.array_equal(beside[key], single[key]), key
        assert not np.allclose(together[0][0][0]["observation.state"][-1], together[1][0][0]["observation.state"][-1])
