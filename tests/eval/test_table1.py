"""Table 1 and Fig. 5 (``lerobot-get experiment table1 / dataset-size``): split sets, settings, and the
real train -> score -> table path on tiny settings (real lerobot-train, real MuJoCo)."""

import json
import math
import os

import pytest

from lerobot_get.cli import main
from lerobot_get.hands import HandError, split_ids, split_set


def test_cpu_scale_split_set_follows_the_experts_and_the_paper_ids():
    paper_train = split_ids("train")
    cpu = split_set("cpu_scale", ["009", "001", "139", "103"])  # 139 is new_graph: never a train hand
    assert cpu["train"] == ["001", "009", "103"]  # the paper's order
    assert cpu["new_geo"] == [f"{590 + paper_train.index(h)}" for h in cpu["train"]] == ["590", "596", "609"]
    assert cpu["new_graph"] == split_ids("new_graph") and cpu["new_graph_geo"] == split_ids("new_graph_geo")
    paper = split_set("paper", paper_train)  # every train hand with an expert: all but the validation hands train
    assert paper == {s: split_ids(s) for s in ("new_graph", "new_geo", "new_graph_geo")} | {
        "train": [h for h in paper_train if h not in paper["validation"]],
        "validation": ["014", "022", "095", "125", "141", "164", "165", "189"]}
    with pytest.raises(HandError, match="unknown split set 'tiny'"):
        split_set("tiny")
    with pytest.raises(HandError, match="no train hands"):
        split_set("cpu_scale", ["139"])


def test_more_graphs_add_only_hands_of_no_split_with_an_expert():
    import numpy as np

    from lerobot_get.hands.family import N_GRAPH_VARIANTS, hand_split, more_graphs

    unsplit = [f"{i:03d}" for i in range(1, N_GRAPH_VARIANTS + 1) if hand_split(f"{i:03d}") is None]
    assert len(unsplit) == 182 and list(more_graphs()) == list(np.random.default_rng(0).permutation(unsplit)[:16])
    paper_train = split_ids("train")
    more = split_set("paper_more_graphs", paper_train + ["005", "137", "004"])  # 004 is new_graph, 197 has no expert
    paper = split_set("paper", paper_train)
    assert more["train"] == paper["train"] + ["137", "005"]  # the drawing order
    assert {k: v for k, v in more.items() if k != "train"} == {k: v for k, v in paper.items() if k != "train"}


def test_size_order_starts_with_001_then_the_papers_shuffle():
    from lerobot_get.eval.dataset_size import size_order

    assert size_order(["001", "002", "006", "009", "103"]) == ["001", "009", "002", "103", "006"]
    assert size_order(["006", "002"]) == ["002", "006"]


@pytest.mark.parametrize("flags, message", [
    (["--rows", "GET", "XL"], "rows ['XL'] unknown"),
    (["--seeds", "0"], "must be >= 1"),
    (["--lr", "0"], "lr > 0"),
    (["--eval-steps", "3"], "eval_steps must be > 3"),
    (["--split-set", "tiny"], "split set 'tiny' unknown"),
    (["--hands-per-category", "0"], "hands_per_category must be >= 1"),
])
def test_experiment_flags_are_refused_by_the_config_with_one_line(flags, message, tmp_path, capsys):
    assert main(["experiment", "table1", "--dataset", str(tmp_path), *flags]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_dataset_with_hands_outside_the_train_split_is_refused(cached_grasps, tmp_path):
    from conftest import SMALL_COLLECTION, shipped_experts

    from lerobot_get.datasets.collect import collect
    from lerobot_get.eval.runs import ExperimentConfig, ExperimentError, splits
    from lerobot_get.hands import get_hand

    cached_grasps("139")
    root = tmp_path / "new_graph_demos"
    collect([get_hand("139")], shipped_experts("139"), root, SMALL_COLLECTION, progress=False)
    with pytest.raises(ExperimentError, match=r"hands \['139'\], which are not train hands of split set cpu_scale"):
        splits(ExperimentConfig(dataset=str(root), out=str(tmp_path / "out")))


@pytest.fixture(scope="module")
def tiny_table(demos, tmp_path_factory):
    """GET and ET, 1 seed, 2 lerobot-train steps each, scored on the first hand of each category."""
    from conftest import prime_grasps

    from lerobot_get.eval.runs import ExperimentConfig
    from lerobot_get.eval.table1 import table1

    prime_grasps("004", "590", "580")  # 001 is primed by the demos fixture
    root, _ = demos
    config = ExperimentConfig(dataset=str(root), out=str(tmp_path_factory.mktemp("table1")), rows=("GET", "ET"),
                              seeds=1, steps=2, batch_size=8, save_freq=1, envs=2, eval_steps=8, threads=1,
                              hands_per_category=1)
    return config, table1(config, progress=False)


@pytest.mark.slow
def test_table1_trains_each_row_and_scores_every_category(tiny_table):
    config, table = tiny_table
    assert table["splits"]["train"] == ["001", "009"]  # the dataset's hands, both with a shipped expert
    assert table["scored"] == {"train": ["001"], "new_graph": ["004"], "new_geo": ["590"], "new_graph_geo": ["580"]}
    assert set(table["rows"]) == {"RL experts", "GET", "ET"}
    categories = {"train", "new_graph", "new_geo", "new_graph_geo"}
    for row in ("GET", "ET"):
        summary = table["rows"][row]
        assert categories <= set(summary) and summary["seeds"] == 1
        for category in categories:  # [mean, std] over seeds; one seed: std 0, mean that hand's score
            mean, std = summary[category]
            assert math.isfinite(mean) and std == 0.0
        runs = table["runs"][row]["0"]
        assert sorted(runs) == sorted(summary["per_hand"]) == ["001", "004", "580", "590"]
        assert summary["per_hand"]["004"] == [runs["004"]["deg_per_s"], 0.0] == [summary["new_graph"][0], 0.0]
        assert all(r["envs"] == 2 and r["steps"] == 8 for r in runs.values())
    experts = table["rows"]["RL experts"]
    assert {"train", "new_graph"} <= set(experts) and not {"new_geo", "new_graph_geo"} & set(experts)  # 001, 004 only
    assert table["command"].startswith("lerobot-get experiment table1 --dataset ")
    # the rows really differ: ET has no graph biases, so its checkpoint holds other weights
    get_cfg = json.loads((_run(config, "GET") / "train/checkpoints/000002/pretrained_model/config.json").read_text())
    et_cfg = json.loads((_run(config, "ET") / "train/checkpoints/000002/pretrained_model/config.json").read_text())
    assert get_cfg["spatial_bias"] and not et_cfg["spatial_bias"] and not et_cfg["self_model"]
    out = _run(config, "GET").parent.parent
    md = (out / "table1.md").read_text()
    assert md.startswith("| | Training | New Graph | New Geo | New Graph & Geo |")
    assert "| GET / best of ET |" in md and "GET-Zero (paper, 5 seeds)" in md
    assert (out / "table1.png").stat().st_size > 10_000
    assert json.loads((out / "table1.json").read_text())["rows"] == table["rows"]


def _run(config, row, seed=0):
    from pathlib import Path

    from lerobot_get.eval.runs import run_folder

    return run_folder(Path(config.out), row, seed)


@pytest.mark.slow
def test_table1_skips_finished_pieces_and_resumes_an_interrupted_run(tiny_table):
    from lerobot_get.eval.runs import ExperimentConfig, ExperimentError
    from lerobot_get.eval.table1 import table1

    config, first = tiny_table
    get, et = _run(config, "GET"), _run(config, "ET")
    logs = {p: (p / "train.log").stat().st_size for p in (get, et)}
    scores = {p: (p / "eval.json").stat().st_mtime_ns for p in (get, et)}
    again = table1(config, progress=False)
    assert again["rows"] == first["rows"]
    assert {p: (p / "train.log").stat().st_size for p in (get, et)} == logs  # nothing trained again
    assert {p: (p / "eval.json").stat().st_mtime_ns for p in (get, et)} == scores  # nothing scored again

    # interrupt GET after its first checkpoint: step 2 gone, "last" back at step 1, the run unfinished
    checkpoints = get / "train" / "checkpoints"
    import shutil

    shutil.rmtree(checkpoints / "000002")
    (checkpoints / "last").unlink()
    os.symlink("000001", checkpoints / "last")
    run = json.loads((get / "run.json").read_text())
    (get / "run.json").write_text(json.dumps(run | {"finished": False}))
    (get / "eval.json").unlink()
    resumed = table1(config, progress=False)
    assert json.loads((get / "run.json").read_text())["finished"]
    state = json.loads((checkpoints / "000002" / "training_state" / "training_step.json").read_text())
    assert state["step"] == 2
    log = (get / "train.log").read_text()
    assert (get / "train.log").stat().st_size > logs[get] and "Resum" in log[logs[get]:]
    assert (et / "train.log").stat().st_size == logs[et]
    assert set(resumed["rows"]["GET"]) == set(first["rows"]["GET"])

    other = ExperimentConfig(**{**config.__dict__, "steps": 3})
    with pytest.raises(ExperimentError, match="trained with other settings"):
        table1(other, progress=False)


@pytest.mark.slow
def test_dataset_size_reuses_the_table_run_and_trains_on_nested_sets(tiny_table):
    from lerobot_get.eval.dataset_size import dataset_size
    from lerobot_get.eval.runs import ExperimentConfig

    config, _ = tiny_table
    get = _run(config, "GET")
    log = (get / "train.log").stat().st_size
    result = dataset_size(ExperimentConfig(**{**config.__dict__, "rows": ("GET",), "sizes": (1, 2)}), progress=False)
    assert (get / "train.log").stat().st_size == log  # the 2-hand point is Table 1's run
    one = get.parent / "seed0_1hands"
    assert json.loads((one / "run.json").read_text())["settings"]["hands"] == ["001"]
    from lerobot_get.datasets.embodiments import read_embodiments

    trained_on = json.loads((one / "train/checkpoints/last/pretrained_model/train_config.json").read_text())["dataset"]
    episodes = read_embodiments(config.dataset).episodes
    assert trained_on["episodes"] == [i for i, h in enumerate(episodes) if h == "001"] and "009" in episodes
    assert [(p["hands"], p["train_hands"]) for p in result["points"]] == [(1, ["001"]), (2, ["001", "009"])]
    assert all(math.isfinite(p["new_graph"]) for p in result["points"])
    curve = result["curves"]["GET"]
    assert list(curve) == ["1", "2"] and curve["2"][0] == result["points"][1]["new_graph"]
    assert (get.parent.parent / "dataset_size.png").stat().st_size > 10_000


def test_trained_hands_are_the_checkpoints_dataset_episodes(demos, tmp_path):
    from lerobot_get.datasets.embodiments import read_embodiments
    from lerobot_get.eval.zero_shot import trained_hands

    root, _ = demos
    episodes = read_embodiments(root).episodes
    first_009 = episodes.index("009")
    for given, hands in ((None, ["001", "009"]), ([0, 1], ["001"]), ([first_009], ["009"])):
        (tmp_path / "train_config.json").write_text(json.dumps({"dataset": {"root": str(root), "episodes": given}}))
        assert trained_hands(tmp_path) == hands
    (tmp_path / "train_config.json").write_text(json.dumps({"dataset": {"root": str(tmp_path / "gone")}}))
    assert trained_hands(tmp_path) is None  # its dataset is not on this machine
    (tmp_path / "train_config.json").unlink()
    assert trained_hands(tmp_path) is None


def test_leading_episodes_take_each_hands_first_hours_and_refuse_too_many():
    from lerobot_get.eval.data_hours import leading_episodes
    from lerobot_get.eval.runs import ExperimentError

    hands = ["001", "009", "001", "001", "009", "002"]
    episode = 20 / 3600  # h: one full episode, as demos collect counts them
    assert leading_episodes(hands, ["001", "009"], episode) == [0, 1]
    assert leading_episodes(hands, ["001", "009"], 1.5 * episode) == [0, 1, 2, 4]  # whole episodes: 2 each
    with pytest.raises(ExperimentError, match=r"is 3 episodes, but the dataset holds only \{'009': 2\}"):
        leading_episodes(hands, ["001", "009"], 3 * episode)


@pytest.mark.slow
def test_data_hours_reuses_the_table_run_and_trains_on_each_hands_first_episodes(tiny_table):
    from lerobot_get.datasets.embodiments import check_dataset
    from lerobot_get.eval.data_hours import data_hours
    from lerobot_get.eval.runs import ExperimentConfig

    config, _ = tiny_table
    get = _run(config, "GET")
    log = (get / "train.log").stat().st_size
    embodiments, lengths = check_dataset(config.dataset)
    per_hand = {hand: embodiments.episodes.count(hand) for hand in ("001", "009")}
    assert len(set(per_hand.values())) == 1  # the demos fixture: the same episodes per hand
    episode = 20 / 3600  # h per full episode, as demos collect counts them
    every = per_hand["001"] * episode
    result = data_hours(ExperimentConfig(**{**config.__dict__, "rows": ("GET",), "hours": (episode, every)}),
                        progress=False)
    assert (get / "train.log").stat().st_size == log  # all of it: Table 1's run
    part = get.parent / f"seed0_{episode:g}h"
    assert json.loads((part / "run.json").read_text())["settings"]["hours_per_hand"] == episode
    trained_on = json.loads((part / "train/checkpoints/last/pretrained_model/train_config.json").read_text())["dataset"]
    assert trained_on["episodes"] == [embodiments.episodes.index("001"), embodiments.episodes.index("009")]
    assert [p["frames"] for p in result["points"]] == [sum(lengths[i] for i in trained_on["episodes"]), sum(lengths)]
    assert all(math.isfinite(p["new_graph"]) for p in result["points"])
    assert list(result["curves"]["GET"]) == [f"{episode:g}", f"{every:g}"]
    assert (get.parent.parent / "data_hours.png").stat().st_size > 10_000


@pytest.mark.slow
def test_table1_on_ray_scores_like_here_and_reuses_the_finished_runs(tiny_table, ray_cluster):
    """The rows x seeds as Ray tasks on a local cluster (2 workers): GET's lost scores are measured again on a
    worker, the same as here (scoring is deterministic); nothing is trained again, ET's scores are kept."""
    from lerobot_get.eval.table1 import table1

    config, _ = tiny_table
    get, et = _run(config, "GET"), _run(config, "ET")
    logs = {p: (p / "train.log").stat().st_size for p in (get, et)}
    before = json.loads((get / "eval.json").read_text())["hands"]
    kept = (et / "eval.json").stat().st_mtime_ns
    here = table1(config, progress=False)
    (get / "eval.json").unlink()
    on_ray = table1(config, progress=False, ray="auto")
    again = json.loads((get / "eval.json").read_text())["hands"]
    assert sorted(again) == sorted(before) == ["001", "004", "580", "590"]
    assert all({k: v for k, v in again[h].items() if k != "eval_s"} == {k: v for k, v in before[h].items()
                                                                         if k != "eval_s"} for h in before)
    assert on_ray["rows"] == here["rows"] and on_ray["train_s"] == here["train_s"]
    assert {p: (p / "train.log").stat().st_size for p in (get, et)} == logs  # nothing trained again
    assert (et / "eval.json").stat().st_mtime_ns == kept


@pytest.mark.slow
def test_zero_shot_scores_shipped_style_checkpoints_beside_the_experts(trained_get, tmp_path, capsys):
    from conftest import prime_grasps

    prime_grasps("004", "590", "580")
    out = tmp_path / "zero_shot"
    assert main(["experiment", "zero-shot", "--policy", f"GET={trained_get}", "--hands-per-category", "1",
                 "--envs", "2", "--eval-steps", "8", "--threads", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("| | Training | New Graph | New Geo | New Graph & Geo |")
    table = json.loads((out / "zero_shot.json").read_text())
    assert table["scored"] == {"train": ["001"], "new_graph": ["004"], "new_geo": ["590"], "new_graph_geo": ["580"]}
    assert {"train", "new_graph", "new_geo", "new_graph_geo"} <= set(table["rows"]["GET"])
    assert sorted(table["rows"]["RL experts"]["per_hand"]) == ["001", "004"]
    assert table["config"]["trained_on"] == {"GET": ["001", "009"]}  # Training: hands it learned from
    assert "Hands: Training 001; New Graph 004; New Geo 590; New Graph & Geo 580" in printed
    assert (out / "zero_shot.png").stat().st_size > 10_000

    # the same name on other weights is scored again; the same weights are not
    import shutil

    from safetensors.torch import load_file, save_file

    scored = json.loads((out / "GET" / "eval.json").read_text())["hands"]
    other = tmp_path / "other_get"
    shutil.copytree(trained_get, other)
    weights = load_file(other / "model.safetensors")
    save_file({k: v + 0.01 if v.is_floating_point() else v for k, v in weights.items()}, other / "model.safetensors")
    for checkpoint, rescored in ((trained_get, False), (other, True)):
        written = (out / "GET" / "eval.json").stat().st_mtime_ns
        assert main(["experiment", "zero-shot", "--policy", f"GET={checkpoint}", "--hands-per-category", "1",
                     "--envs", "2", "--eval-steps", "8", "--threads", "1", "--out", str(out)]) == 0
        assert ((out / "GET" / "eval.json").stat().st_mtime_ns != written) == rescored
        again = json.loads((out / "GET" / "eval.json").read_text())["hands"]
        assert all((again[h]["weights_sha256"] != scored[h]["weights_sha256"]) == rescored for h in scored)
    capsys.readouterr()
    assert main(["experiment", "zero-shot", "--policy", "GET", "--out", str(out)]) == 2
    assert "expected NAME=CHECKPOINT" in capsys.readouterr().err


def test_kept_scores_are_redone_when_a_hands_grasp_pose_moves(tmp_path):
    from conftest import prime_grasps

    from lerobot_get.eval.runs import evaluate_hands

    prime_grasps("001", "119")  # 119 has the 3-joint thumb, 001 the whole one
    path, protocol = tmp_path / "eval.json", {"envs": 2, "steps": 8, "seed": 0, "physics": "fast"}
    first = evaluate_hands("expert:", ["001", "119"], path, protocol, threads=1)
    assert first["119"]["grasp_pose"][-3:] == pytest.approx([1.1, 1.073, 1.1])
    # kept results written before the pose was recorded were scored with the whole thumb's pose:
    # still 001's, no longer 119's
    saved = json.loads(path.read_text())
    for result in saved["hands"].values():
        del result["grasp_pose"]
        result["deg_per_s"] = -1.0
    path.write_text(json.dumps(saved))
    again = evaluate_hands("expert:", ["001", "119"], path, protocol, threads=1)
    assert again["001"]["deg_per_s"] == -1.0 and "grasp_pose" not in again["001"]
    assert again["119"]["deg_per_s"] == first["119"]["deg_per_s"] and "grasp_pose" in again["119"]


@pytest.mark.slow
def test_hands_scored_together_score_as_they_do_alone(trained_get, primed_grasps):
    """Batched scoring (every hand's envs stepped together, one policy call per step) against one hand at a
    time, same seed. Experts act per hand, so their scores are identical. GET acts for all hands in one
    batch: a row's float32 arithmetic can round differently in a larger batch (~1e-7 relative) and contacts
    amplify such differences over an episode, so GET is held to 0.05 deg/s, far inside the metric's own
    noise between protocol seeds (0.3-0.9 deg/s per hand, docs/results/bar_seed_spread.json)."""
    from lerobot_get.eval.sim_policy import hands_policy_factory, policy_factory
    from lerobot_get.hands import get_hand
    from lerobot_get.sim.evaluate import evaluate, evaluate_many

    hands = [get_hand("001"), get_hand("009")]
    protocol = {"envs": 4, "steps": 40, "seed": 2, "threads": 1, "progress": False}
    together = evaluate_many(hands, hands_policy_factory("expert:"), **protocol)
    alone = [evaluate(h, policy_factory(f"expert:{h.id}"), **protocol) for h in hands]
    assert together == alone
    assert together[0]["deg_per_s"] != together[1]["deg_per_s"]  # two hands, two experts: not one copied
    spec = f"get:{trained_get}"
    together = evaluate_many(hands, hands_policy_factory(spec), **protocol)
    alone = [evaluate(h, policy_factory(spec), **protocol) for h in hands]
    for a, b in zip(together, alone, strict=True):
        assert a["hand"] == b["hand"] and abs(a["deg_per_s"] - b["deg_per_s"]) <= 0.05, (a, b)
        one_drop = 60 / (protocol["envs"] * protocol["steps"] / 20)  # drops/min of a single drop
        assert abs(a["drops_per_min"] - b["drops_per_min"]) <= one_drop


def test_a_dataset_replaced_under_the_same_path_is_not_reused(demos, tmp_path):
    import shutil

    from lerobot_get.eval.runs import ExperimentConfig, ExperimentError, train_run

    root = tmp_path / "demos"
    shutil.copytree(demos[0], root)
    config = ExperimentConfig(dataset=str(root), out=str(tmp_path / "out"), steps=2, batch_size=8, save_freq=1)
    folder = tmp_path / "out" / "GET" / "seed0"
    folder.mkdir(parents=True)
    settings = config.training() | {"row": "GET", "seed": 0, "hands": ["001", "009"]}
    (folder / "run.json").write_text(json.dumps({"settings": settings, "train_s": 1.0, "finished": False}))
    info = root / "meta" / "info.json"
    info.write_text(info.read_text() + "\n")  # the same path, other content
    assert config.training()["dataset_sha256"] != settings["dataset_sha256"]
    with pytest.raises(ExperimentError, match=r"other settings \(dataset_sha256 differ"):
        train_run(config, "GET", 0, folder, ["001", "009"], None)


def test_the_paper_split_scores_its_validation_hands_though_no_dataset_holds_them(demos, tmp_path):
    from lerobot_get.eval.runs import ExperimentConfig, categories, scored, splits

    config = ExperimentConfig(dataset=str(demos[0]), out=str(tmp_path), split_set="paper", hands_per_category=1)
    split = splits(config)
    assert split["train"] == ["001", "009"]
    assert split["validation"] == ["014", "022", "095", "125", "141", "164", "165", "189"]
    assert categories(split) == ["train", "validation", "new_graph", "new_geo", "new_graph_geo"]
    assert scored(config, split)["validation"] == ["014"]


@pytest.mark.slow
def test_paper_split_runs_are_scored_with_the_checkpoint_best_on_validation(demos, tmp_path):
    from conftest import prime_grasps

    from lerobot_get.eval.runs import ExperimentConfig, run_folder
    from lerobot_get.eval.table1 import table1
    from lerobot_get.files import file_sha256

    prime_grasps("014", "004", "590", "580")
    config = ExperimentConfig(dataset=str(demos[0]), out=str(tmp_path / "paper"), rows=("GET",), seeds=1, steps=2,
                              batch_size=8, save_freq=1, envs=2, eval_steps=8, threads=1, hands_per_category=1,
                              split_set="paper")
    table = table1(config, progress=False)
    folder = run_folder(tmp_path / "paper", "GET", 0)
    selection = json.loads((folder / "selection.json").read_text())
    assert selection["validation"] == ["014"] and sorted(selection["curve"]) == ["1", "2"]
    assert selection["step"] == max((1, 2), key=lambda s: (selection["curve"][str(s)][0], -s))
    assert table["selected"]["GET"]["0"] == selection and "validation hands" in table["selection"]
    checkpoints = folder / "train" / "checkpoints"

    def scored_with(step: int) -> bool:
        weights = file_sha256(checkpoints / f"{step:06d}" / "pretrained_model" / "model.safetensors")
        hands = json.loads((folder / "eval.json").read_text())["hands"]
        return {r["weights_sha256"] for r in hands.values()} == {weights}

    assert scored_with(selection["step"])
    # the other checkpoint made best on validation: it is chosen, and every category scored again with it
    other = 3 - selection["step"]
    kept = folder / "validation" / f"{other:06d}.json"
    scores = json.loads(kept.read_text())
    scores["hands"]["014"]["deg_per_s"] = 1e3
    kept.write_text(json.dumps(scores))
    again = table1(config, progress=False)
    assert again["selected"]["GET"]["0"]["step"] == other and scored_with(other)
    assert f"chosen steps (per seed): GET {other}" in (tmp_path / "paper" / "table1.md").read_text()
    assert (tmp_path / "paper" / "table1_validation.png").stat().st_size > 10_000
    # Fig. 5's point on every train hand is this run, with this choice: nothing is scored with another checkpoint
    from lerobot_get.eval.dataset_size import dataset_size

    scores_before = (folder / "eval.json").read_text()
    point = dataset_size(ExperimentConfig(**{**config.__dict__, "sizes": (2,)}), progress=False)["points"][0]
    assert (folder / "eval.json").read_text() == scores_before and scored_with(other)
    assert point["new_graph"] == again["rows"]["GET"]["new_graph"][0]
