"""``lerobot-get experiment dagger``: validation hands never trained on, the round chosen on them only,
and the real DAgger loop (real MuJoCo, the shipped experts, real lerobot-train) resuming piece by piece."""

import json

import pytest

from lerobot_get.cli import main


def test_validation_hands_are_held_out_of_the_paper_train_split():
    from lerobot_get.hands import split_ids, split_set

    paper = split_set("paper", split_ids("train"))
    assert paper["validation"] == ["014", "022", "095", "125", "141", "164", "165", "189"]
    assert not set(paper["validation"]) & set(paper["train"])
    assert sorted(paper["train"] + paper["validation"]) == sorted(split_ids("train"))
    assert split_set("cpu_scale", split_ids("train"))["validation"] == []
    # 141 164 165 189 have no expert meeting the bar: still validation hands (a student's score needs no expert)
    shipped = [h for h in split_ids("train") if h not in ("141", "164", "165", "189")]
    assert split_set("paper", shipped)["validation"] == paper["validation"]
    assert not {"141", "164", "165", "189"} & set(split_set("paper", shipped)["train"])


def test_a_validation_hand_asked_for_as_a_train_hand_is_refused(tmp_path, capsys):
    assert main(["experiment", "dagger", "--dataset", str(tmp_path), "--out", str(tmp_path / "d"),
                 "--hands", "001", "014"]) == 2
    err = capsys.readouterr().err
    assert "['014'] are validation hands of split set 'paper'" in err and err.count("\n") == 1


def test_a_training_set_with_a_validation_hand_is_refused(tmp_path):
    from conftest import SMALL_COLLECTION, prime_grasps, shipped_experts

    from lerobot_get.datasets.collect import collect
    from lerobot_get.eval.dagger import DaggerError, _check_no_validation
    from lerobot_get.hands import get_hand

    prime_grasps("014")
    root = tmp_path / "with_014"
    collect([get_hand("014")], shipped_experts("014"), root, SMALL_COLLECTION, progress=False)
    with pytest.raises(DaggerError, match=r"validation hands \['014'\]"):
        _check_no_validation(root, ["014", "022"])
    _check_no_validation(root, ["022"])  # no validation hand in it: passes


def test_the_round_is_chosen_on_validation_only():
    from lerobot_get.eval.dagger import select_round

    rounds = [{"round": r, "validation": {"deg_per_s": v}, "new_graph": {"deg_per_s": g}}
              for r, (v, g) in enumerate([(3.0, 9.0), (5.0, 1.0), (5.0, 2.0), (4.0, 20.0)])]
    assert select_round(rounds) == 1  # best validation; the earlier of the tie; new_graph's best (3) ignored


@pytest.mark.parametrize("flags, message", [
    (["--rounds", "-1"], "rounds must be >= 0"),
    (["--row", "XL"], "row 'XL' unknown"),
    (["--report", "validation"], "report categories ['validation'] unknown"),
    (["--policy-arg", "dropout"], "policy_args must be lerobot-train flags"),
])
def test_dagger_flags_are_refused_with_one_line(flags, message, tmp_path, capsys):
    assert main(["experiment", "dagger", "--dataset", str(tmp_path), "--out", str(tmp_path / "d"), *flags]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


@pytest.mark.slow
def test_dagger_rounds_train_score_and_resume(demos, tmp_path):
    """Round 0 on the demos of 001 and 009, one DAgger round (the student drives, the experts label, the
    aggregate fine-tunes it), each scored on the validation hands; a rerun redoes only what is missing."""
    from conftest import prime_grasps

    from lerobot_get.datasets.embodiments import read_embodiments
    from lerobot_get.eval.dagger import DaggerConfig, dagger

    prime_grasps("014", "022", "095", "125", "141", "164", "165", "189")
    root, _ = demos
    config = DaggerConfig(out=str(tmp_path / "dagger"), dataset=str(root), hands=("001", "009"), rounds=1,
                          hours=400 / 20 / 3600, collect_envs=1, first_steps=2, steps=2, batch_size=8, envs=2,
                          eval_steps=8, report=(), threads=1)
    result = dagger(config, progress=False)
    out = tmp_path / "dagger"
    assert [r["round"] for r in result["rounds"]] == [0, 1]
    assert result["train"] == ["001", "009"]
    assert result["validation"] == ["014", "022", "095", "125", "141", "164", "165", "189"]
    for r in result["rounds"]:
        assert set(r["per_hand"]) == set(result["validation"])  # scored on every validation hand
    assert set(result["rounds"][0]["train_driven"]["per_hand"]) == {"001", "009"}  # round 0's student drove them
    aggregate = read_embodiments(out / "round1" / "aggregate")
    assert set(aggregate.episodes) == {"001", "009"}
    assert len(aggregate.episodes) == len(read_embodiments(root).episodes) + 2  # + one driven episode per hand
    train_config = json.loads((out / "round1" / "train" / "checkpoints" / "last" / "pretrained_model" /
                               "train_config.json").read_text())
    assert train_config["dataset"]["root"] == str(out / "round1" / "aggregate")
    assert train_config["policy"]["pretrained_path"] == str(out / "round0" / "train" / "checkpoints" / "000002" /
                                                           "pretrained_model")
    assert (out / "dagger.png").stat().st_size > 0

    checkpoint = out / "round1" / "train" / "checkpoints" / "000002" / "pretrained_model" / "model.safetensors"
    trained_at = checkpoint.stat().st_mtime_ns
    (out / "round1" / "eval.json").unlink()  # interrupted before round 1 was scored
    again = dagger(config, progress=False)
    assert checkpoint.stat().st_mtime_ns == trained_at  # nothing retrained
    assert again["rounds"][1]["per_hand"] == result["rounds"][1]["per_hand"]  # rescored, the same (deterministic)

    with pytest.raises(ValueError, match="other settings"):
        dagger(DaggerConfig(**{**vars(config), "steps": 3}), progress=False)


def test_gaits_are_compared_on_shared_joints_by_phase():
    import numpy as np

    from lerobot_get.eval.teachers import PHASE_BINS, gait_correlation, gaits

    phase = np.linspace(0, 8 * np.pi, 4000, endpoint=False)  # 4 periods, 2 episodes of 2000 frames
    mask = np.zeros(16)
    mask[:4] = 1
    def frames(shift):
        action = np.zeros((len(phase), 16))
        action[:, :4] = np.sin(phase + shift)[:, None] + 0.3  # an offset: not part of the gait
        return {"action": action, "observation.phase": np.stack([np.sin(phase), np.cos(phase)], 1),
                "observation.joint_mask": np.tile(mask, (len(phase), 1)), "episode_index": np.repeat([0, 1], 2000)}
    same, opposite = gaits(frames(0.0), np.array([0, 1])), gaits(frames(np.pi), np.array([0, 1]))
    assert same[0].shape == (PHASE_BINS, 16) and same[1].sum() == 4
    assert abs(same[0].mean(0)).max() < 1e-9  # centred per slot
    assert gait_correlation(same, same) == pytest.approx(1.0)
    assert gait_correlation(same, opposite) == pytest.approx(-1.0)


def test_teachers_reads_the_demos_of_every_hand(demos, tmp_path, capsys):
    root, _ = demos
    assert main(["experiment", "teachers", "--dataset", str(root), "--out", str(tmp_path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["hands"] == ["001", "009"]
    matrix = result["across_hands"]
    assert matrix[0][1] == matrix[1][0] and -1 <= matrix[0][1] <= 1  # symmetric correlations
    assert matrix[0][0] == result["within_hand_split_half"]["001"]
    assert (tmp_path / "teachers.png").stat().st_size > 0


def test_lineage_follows_warm_starts_back_to_a_from_scratch_expert():
    from lerobot_get.eval.teachers import lineage

    rows = [{"hand": "a", "warm_start": None}, {"hand": "b", "warm_start": "a"}, {"hand": "c", "warm_start": "b"},
            {"hand": "d", "warm_start": "d"}, {"hand": "e", "warm_start": "f"}]  # d: a continuation of itself
    assert lineage(rows) == {"a": "a", "b": "a", "c": "a", "d": "d", "e": "f"}
