"""Experts: the rsl-rl VecEnv contract, a tiny resumable training, loading for eval, the farm."""

import json
import re
import shutil
import signal
import subprocess
import sys
import time
from contextlib import closing
from dataclasses import asdict, make_dataclass, replace
from pathlib import Path

import numpy as np
import pytest
import torch

from lerobot_get.cli import main
from lerobot_get.conventions import ACTION_SCALE
from lerobot_get.errors import ExpertError
from lerobot_get.experts.farm import farm, parse_shard
from lerobot_get.experts.policy import ExpertPolicy
from lerobot_get.experts.train import ExpertConfig, ExpertTraining, meets_bar, train_expert
from lerobot_get.experts.vec_env import RotationVecEnv
from lerobot_get.hands import get_hand, spec
from lerobot_get.hands.base import base_hand
from lerobot_get.paths import SHIPPED_EXPERTS
from lerobot_get.sim.task import CubeRotation, TaskConfig

TINY = dict(num_envs=16, steps_per_env=4, actor_hidden=(32,), critic_hidden=(32,),
            eval_envs=4, eval_steps=10, final_eval_envs=4, final_eval_steps=10, eval_minutes=0.0,
            checkpoint_minutes=0.0)


def test_vec_env_contract(small_grasps):
    with closing(CubeRotation(get_hand("139"), small_grasps("139"), 4, TaskConfig(episode_steps=6), seed=0)) as task:
        env = RotationVecEnv(task)
        obs = env.get_observations()
        assert set(obs.keys()) == {"policy", "critic"} and obs["policy"].shape == (4, 3 * (2 * 11 + 2))
        assert obs["policy"].dtype == torch.float32 and obs["critic"].shape[1] > obs["policy"].shape[1]
        target = task.target.copy()
        obs, reward, dones, extras = env.step(torch.full((4, 11), 5.0))  # the env clips actions
        np.testing.assert_allclose(task.target, np.minimum(target + ACTION_SCALE, task.upper))
        assert reward.shape == (4,) and dones.shape == (4,) and extras["time_outs"].shape == (4,)
        assert all(k.startswith("Env/") for k in extras["log"])
        env.episode_length_buf = torch.tensor([5, 0, 0, 5])  # read fresh: the task's counter itself
        assert task.progress.tolist() == [5, 0, 0, 5]
        _, _, dones, extras = env.step(torch.zeros(4, 11))
        assert dones.tolist() == [1, 0, 0, 1] and extras["time_outs"].tolist() == [True, False, False, True]
        assert env.episode_length_buf.tolist() == [0, 1, 1, 0]


@pytest.mark.slow
def test_tiny_training_resumes_and_its_policy_evaluates(tmp_path, capsys, monkeypatch):
    hand = get_hand("139")
    out = tmp_path / "run"
    first = train_expert(hand, out, seed=1, iterations=2, config=ExpertConfig(**TINY), progress=False)
    assert first["iterations"] == 2 and first["env_steps"] == 2 * 16 * 4 and first["hand"] == "139"
    assert set(first) >= {"seed", "wall_time_s", "time_to_12_deg_s", "commit", "score", "passes", "curve"}
    assert np.isfinite(first["score"]["deg_per_s"]) and (out / "policy.pt").exists() and (out / "tb").is_dir()
    with pytest.raises(FileExistsError, match="pass --resume"):
        train_expert(hand, out, seed=1, iterations=4, config=ExpertConfig(**TINY), progress=False)
    saved = torch.load(out / "checkpoint.pt", weights_only=False)
    with pytest.raises(ExpertError, match="holds a run of"):
        train_expert(hand, out, seed=2, iterations=4, resume=True, config=ExpertConfig(**TINY), progress=False)
    with pytest.raises(ExpertError, match="holds a run of"):  # so is another PPO setting
        train_expert(hand, out, seed=1, iterations=4, resume=True, config=ExpertConfig(**TINY, desired_kl=0.02),
                     progress=False)
    with pytest.raises(ExpertError, match="holds a run of"):  # another reward is another experiment
        train_expert(hand, out, seed=1, iterations=4, resume=True, config=ExpertConfig(**TINY, task=TaskConfig()),
                     progress=False)
    with monkeypatch.context() as patch:  # another grasp pose for 139's 3-joint thumb is another task
        base = base_hand()
        moved = replace(base, short_thumb_grasp_pose={"12": 1.0, "13": 1.0, "15": 1.0})
        patch.setattr(spec, "base_hand", lambda: moved)
        with pytest.raises(ExpertError, match="holds a run of"):
            train_expert(get_hand("139"), out, seed=1, iterations=4, resume=True, config=ExpertConfig(**TINY),
                         progress=False)
    (out / "progress.json").unlink()  # only a mirror: the checkpoint carries the run's state
    resumed = train_expert(hand, out, seed=1, iterations=4, resume=True, config=ExpertConfig(**TINY), progress=False)
    assert resumed["iterations"] == 4 and resumed["env_steps"] == 4 * 16 * 4
    assert resumed["wall_time_s"] >= first["wall_time_s"] and len(resumed["curve"]) > len(first["curve"])
    assert resumed["curve"][: len(first["curve"])] == first["curve"]
    checkpoint = torch.load(out / "checkpoint.pt", weights_only=False)
    assert checkpoint["infos"]["state"]["iteration"] == 4
    assert any((checkpoint["actor_state_dict"][k] != saved["actor_state_dict"][k]).any()
               for k in saved["actor_state_dict"])
    assert len(list((out / "tb").glob("events.*"))) == 2  # one tensorboard file per learn(), not per iteration
    assert not list((out / "tb").glob("model_*.pt"))
    with pytest.raises(FileNotFoundError, match="no checkpoint.pt to resume"):
        train_expert(hand, tmp_path / "empty", resume=True, config=ExpertConfig(**TINY), progress=False)

    policy = ExpertPolicy.load(out / "policy.pt", 3, hand)
    action = policy(np.zeros((3, json.loads((out / "manifest.json").read_text())["obs_dim"])))
    assert action.shape == (3, 11) and (np.abs(action) <= 1).all()
    with pytest.raises(ExpertError, match="was trained on hand 139"):
        ExpertPolicy.load(out / "policy.pt", 3, get_hand("001"))

    assert main(["eval", "--hand", "139", "--policy", str(out), "--envs", "3", "--steps", "8", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["policy"] == str(out)
    assert main(["eval", "--hand", "001", "--policy", str(out / "policy.pt"), "--envs", "2", "--steps", "8"]) == 2
    assert "was trained on hand 139" in capsys.readouterr().err
    assert main(["expert", "plot", str(out), "--out", str(tmp_path / "curve.png")]) == 0
    assert (tmp_path / "curve.png").read_bytes()[:4] == b"\x89PNG"
    running = tmp_path / "running"  # a run still training has only its progress file
    running.mkdir()
    (running / "progress.json").write_text((out / "progress.json").read_text())
    assert main(["expert", "plot", str(running), "--out", str(tmp_path / "running.png")]) == 0
    capsys.readouterr()
    assert main(["expert", "plot", str(tmp_path), "--out", str(tmp_path / "c.png")]) == 2
    assert "is not an expert run folder" in capsys.readouterr().err
    (tmp_path / "broken.pt").write_bytes(b"not a checkpoint")
    assert main(["eval", "--hand", "139", "--policy", str(tmp_path / "broken.pt"), "--envs", "2", "--steps", "8"]) == 2
    assert "cannot be loaded" in capsys.readouterr().err


def test_sigterm_pauses_a_training_at_an_iteration_end_with_a_checkpoint(tmp_path):
    out = tmp_path / "run"
    script = (f"from lerobot_get.experts.train import ExpertConfig, train_expert\n"
              f"from lerobot_get.hands import get_hand\n"
              f"train_expert(get_hand('139'), {str(out)!r}, iterations=10**6, config=ExpertConfig(**{TINY!r}), "
              f"progress=False)\n")
    child = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / "checkpoint.pt").exists() and time.monotonic() < deadline and child.poll() is None:
        time.sleep(0.2)
    child.send_signal(signal.SIGTERM)  # a batch scheduler's pre-emption notice
    _, err = child.communicate(timeout=60)
    assert child.returncode == 1 and "TrainingPaused" in err, err[-2000:]  # not killed (-15): it stopped itself
    paused = int(re.search(r"paused after iteration (\d+)", err).group(1))
    saved = torch.load(out / "checkpoint.pt", weights_only=False)["infos"]["state"]
    assert saved["iteration"] == paused and not (out / "manifest.json").exists()
    resumed = train_expert(get_hand("139"), out, iterations=paused + 1, resume=True, config=ExpertConfig(**TINY),
                           progress=False)
    assert resumed["iterations"] == paused + 1


@pytest.mark.slow
def test_farm_keeps_the_best_seed_skips_finished_work_and_shards(tmp_path, monkeypatch):
    import lerobot_get.experts.train as train_module

    config = ExpertConfig(**TINY)
    monkeypatch.setattr(train_module, "PASS_DEG_PER_S", -1e9)  # a 2-iteration expert "passes", so it is shipped
    monkeypatch.setattr(train_module, "MAX_DROPS_PER_MIN", 1e9)
    summaries = farm(["139", "140"], tmp_path, seeds=2, shard=(1, 2), iterations=2, config=config, progress=False,
                     ship=tmp_path / "ship")
    assert [s["hand"] for s in summaries] == ["140"]  # shard 1/2 of two hands
    assert not (tmp_path / "139").exists()
    best = json.loads((tmp_path / "140" / "best" / "manifest.json").read_text())
    scores = {int(k): v for k, v in summaries[0]["seeds"].items()}
    assert best["score"]["deg_per_s"] == max(scores.values()) and best["seed"] == summaries[0]["best_seed"]
    assert (tmp_path / "140" / "best" / "policy.pt").exists()
    shipped = tmp_path / "ship" / "140"
    assert json.loads((shipped / "manifest.json").read_text()) == best
    chosen = (tmp_path / "140" / f"seed{best['seed']}" / "policy.pt").read_bytes()
    assert (shipped / "policy.pt").read_bytes() == chosen == (tmp_path / "140" / "best" / "policy.pt").read_bytes()
    other = 1 - best["seed"]
    assert (tmp_path / "140" / f"seed{other}" / "policy.pt").read_bytes() != chosen
    assert summaries[0]["passes"]
    monkeypatch.setattr(train_module, "PASS_DEG_PER_S", 12.0)
    unshipped = farm(["140"], tmp_path, seeds=2, iterations=2, config=config, progress=False, ship=tmp_path / "ship2")
    assert not unshipped[0]["passes"] and not (tmp_path / "ship2").exists()  # below the bar: kept in best/, not shipped
    stamp = (tmp_path / "140" / "seed0" / "manifest.json").stat().st_mtime_ns
    again = farm(["139", "140"], tmp_path, seeds=2, shard=(1, 2), iterations=2, config=config, progress=False)
    assert again == unshipped and (tmp_path / "140" / "seed0" / "manifest.json").stat().st_mtime_ns == stamp
    assert json.loads((tmp_path / "farm-1-of-2.json").read_text()) == unshipped
    earlier = {"hand": "009", "errors": {}, "best_seed": 0, "deg_per_s": 14.6, "passes": True, "seeds": {"0": 14.6}}
    (tmp_path / "farm-0-of-1.json").write_text(json.dumps([earlier]))
    farm(["140"], tmp_path, seeds=2, iterations=2, config=config, progress=False)
    assert json.loads((tmp_path / "farm-0-of-1.json").read_text()) == [earlier] + unshipped  # earlier hands stay
    # a second farm on the same folder that writes its entry while this one trains: both entries stay
    import lerobot_get.experts.farm as farm_module
    real_train_seed, concurrent = farm_module._train_seed, {**earlier, "hand": "013"}

    def train_beside_another_farm(*args, **kwargs):
        summary = tmp_path / "farm-0-of-1.json"
        summary.write_text(json.dumps(json.loads(summary.read_text()) + [concurrent]))
        return real_train_seed(*args, **kwargs)

    monkeypatch.setattr(farm_module, "_train_seed", train_beside_another_farm)
    farm(["140"], tmp_path, seeds=1, iterations=2, config=config, progress=False)
    monkeypatch.setattr(farm_module, "_train_seed", real_train_seed)
    assert [s["hand"] for s in json.loads((tmp_path / "farm-0-of-1.json").read_text())] == ["009", "013", "140"]
    (tmp_path / "farm-0-of-1.json").write_text("{not json")
    with pytest.raises(ExpertError, match="farm-0-of-1.json is not a farm summary"):
        farm(["140"], tmp_path, seeds=2, iterations=2, config=config, progress=False)


def test_the_bar_wants_speed_without_flinging():
    from lerobot_get.experts.farm import _best

    flinging = {"deg_per_s": 30.5, "drops_per_min": 13.4}  # hand 006's quick eval at 3.2M steps
    holding = {"deg_per_s": 12.1, "drops_per_min": 0.1}
    assert meets_bar(holding) and not meets_bar(flinging) and not meets_bar({"deg_per_s": 11.9, "drops_per_min": 0.0})
    assert _best([{"score": flinging}, {"score": holding}])["score"] is holding
    assert _best([{"score": flinging}, {"score": {"deg_per_s": 9.0, "drops_per_min": 0.0}}])["score"] is flinging


def test_farm_screen_gives_the_rest_of_the_budget_to_the_best_seed_only(tmp_path):
    summary, = farm(["140"], tmp_path, seeds=2, iterations=3, screen=1, config=ExpertConfig(**TINY), progress=False)
    iterations = {s: json.loads((tmp_path / "140" / f"seed{s}" / "manifest.json").read_text())["iterations"]
                  for s in (0, 1)}
    best = summary["best_seed"]
    assert iterations[best] == 3 and iterations[1 - best] == 1


@pytest.mark.parametrize("text", ["1", "2/2", "a/b", "-1/3", "0/0"])
def test_bad_shards(text):
    with pytest.raises(ExpertError, match="--shard"):
        parse_shard(text)


def test_expert_cli_errors(capsys, tmp_path):
    assert main(["expert", "train", "--hand", "139", "--envs", "0"]) == 2
    assert "--envs and --iterations must be >= 1" in capsys.readouterr().err
    assert main(["expert", "train", "--hand", "139", "--threads", "0"]) == 2
    assert "--threads >= 1" in capsys.readouterr().err
    assert main(["expert", "train", "--hand", "139", "--resume", "--out", str(tmp_path / "none")]) == 2
    assert "no checkpoint.pt to resume" in capsys.readouterr().err
    assert main(["eval", "--hand", "139", "--policy", "zero", "--threads", "0"]) == 2
    assert "--threads >= 1" in capsys.readouterr().err
    assert main(["expert", "farm", "--hands", "139", "--shard", "5/2"]) == 2
    assert "--shard '5/2'" in capsys.readouterr().err
    assert main(["expert", "farm", "--hands", "139", "--screen", "0"]) == 2
    assert "--screen must be >= 1" in capsys.readouterr().err
    assert main(["eval", "--hand", "139", "--policy", "expert:999"]) == 2
    assert "no shipped expert for hand '999'" in capsys.readouterr().err


def test_expert_list_reads_and_checks_manifests(tmp_path, capsys):
    assert main(["expert", "list", "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    hands = [r["hand"] for r in rows]
    assert hands == sorted(hands) and {"001", "009"} <= set(hands)
    assert set(rows[0]) == {"hand", "deg_per_s", "drops_per_min", "strict_deg_per_s", "env_steps", "wall_time_s",
                            "time_to_bar_s", "steps_to_bar", "passes", "warm_start", "checkpoint"}
    assert all(meets_bar(r) and Path(r["checkpoint"]).exists() for r in rows)  # every shipped expert
    shutil.copytree(SHIPPED_EXPERTS / "009", tmp_path / "009")
    assert main(["expert", "list", "--root", str(tmp_path)]) == 0
    assert "| 009 | 4 4 3 1 | 14.61 |" in capsys.readouterr().out
    manifest = tmp_path / "009" / "manifest.json"
    manifest.write_text(json.dumps({k: v for k, v in json.loads(manifest.read_text()).items() if k != "score"}))
    assert main(["expert", "list", "--root", str(tmp_path)]) == 2
    assert "009/manifest.json is not a valid expert manifest: KeyError: 'score'" in capsys.readouterr().err


def test_plot_reads_the_longer_of_manifest_and_progress(tmp_path):
    from lerobot_get.experts.plot import read_curve

    point = {"wall_s": 1.0, "env_steps": 10, "deg_per_s": 2.0, "drops_per_min": 0.0}
    reward = {"yaw_rate": 1.25, "yaw_rate_clip": 0.5, "pose": -0.03}
    (tmp_path / "manifest.json").write_text(json.dumps({"hand": "022", "seed": 1, "curve": [point],
                                                        "config": {"task": {"reward": reward}}}))
    (tmp_path / "progress.json").write_text(json.dumps({"identity": {"hand": "022", "seed": 1}, "curve": [point] * 3}))
    label, curve = read_curve(tmp_path)  # a run extended past its manifest, paused before its new one
    assert len(curve) == 3 and label == "hand 022 seed 1, yaw clip 0.5, pose -0.03"
    (tmp_path / "manifest.json").write_text(json.dumps({"hand": "022", "seed": 1, "curve": [point] * 4,
                                                        "warm_start": {"hand": "011"},
                                                        "config": {"mixed_precision": True}}))
    assert read_curve(tmp_path)[0] == "hand 022 seed 1, from 011, bf16 update"
    # a run's changed PPO settings: in progress, the identity's own; in a manifest, the whole config
    (tmp_path / "manifest.json").unlink()  # a run still training
    (tmp_path / "progress.json").write_text(json.dumps({"identity": {"hand": "001", "seed": 0, "training": {
        "desired_kl": 0.02, "pushes": False}}, "curve": [point] * 5}))
    assert read_curve(tmp_path)[0] == "hand 001 seed 0, desired_kl 0.02, pushes False"
    config = asdict(ExpertConfig(init_std=0.3, mixed_precision=False))
    (tmp_path / "manifest.json").write_text(json.dumps({"hand": "001", "seed": 0, "curve": [point] * 6,
                                                        "config": config}))
    assert read_curve(tmp_path)[0] == "hand 001 seed 0, yaw clip 0.5, init_std 0.3"


def test_plot_gives_each_of_many_runs_its_own_colour(tmp_path, monkeypatch):
    from lerobot_get.experts import plot

    point = {"wall_s": 1.0, "env_steps": 10, "deg_per_s": 2.0, "drops_per_min": 0.0}
    runs = []
    for seed in range(12):
        run = tmp_path / f"seed{seed}"
        run.mkdir()
        (run / "manifest.json").write_text(json.dumps({"hand": "022", "seed": seed, "curve": [point]}))
        runs.append(run)
    figures = []
    monkeypatch.setattr(plot.plt, "close", figures.append)  # keep the figure to look at its lines
    plot.plot_curves(runs, tmp_path / "c.png")
    assert len({line.get_color() for line in figures[0].axes[0].lines[:12]}) == 12


@pytest.mark.parametrize("mixed_precision", [False, True])
def test_mixed_precision_is_the_ppo_updates_own(tmp_path, cached_grasps, mixed_precision):
    """The flag reaches rsl-rl's PPO (its bf16 autocast of the update), the update still learns, and the
    exported actor stays fp32 (quick evaluations and the shipped policy run it in fp32)."""
    cached_grasps("139")
    config = ExpertConfig(**TINY, mixed_precision=mixed_precision)
    training = ExpertTraining(get_hand("139"), tmp_path / "run", seed=0, config=config, progress=False)
    try:
        assert training.runner.alg.use_mixed_precision is mixed_precision
        before = {k: v.clone() for k, v in training.runner.alg.actor.state_dict().items()}
        training.learn(2)
        after = training.runner.alg.actor.state_dict()
        assert all(v.dtype == torch.float32 for k, v in after.items() if v.is_floating_point())
        assert any(not torch.equal(before[k], v) for k, v in after.items() if k.startswith("mlp."))
    finally:
        training.close()


def test_expert_config_checks_its_values():
    ExpertConfig(**TINY)  # the tiny trainings' settings pass
    for bad, message in [({"num_envs": 0}, "--envs and --iterations must be >= 1 and --minutes > 0, got envs 0"),
                         ({"threads": 0}, "--seed must be >= 0 and --threads >= 1, got threads 0"),
                         ({"steps_per_env": 0}, "steps_per_env must be >= 1, got 0"),
                         ({"eval_steps": 3}, "eval_steps must be >= 4, got 3"),
                         ({"actor_hidden": ()}, "actor_hidden must be a non-empty list"),
                         ({"gamma": 1.5}, r"gamma must be in \[0, 1\], got 1.5"),
                         ({"learning_rate": 0.0}, "learning_rate must be > 0")]:
        with pytest.raises(ValueError, match=message):
            ExpertConfig(**bad)


def test_expert_cli_checks_the_run_flags_and_the_config_one_line_each(capsys):
    for argv, message in [(["--iterations", "0"], "--envs and --iterations must be >= 1 and --minutes > 0, "
                                                  "got iterations 0"),
                          (["--minutes", "0"], "got iterations 700, minutes 0.0"),
                          (["--seed", "-1"], "--seed must be >= 0 and --threads >= 1, got seed -1"),
                          (["--envs", "-3"], "got envs -3")]:
        assert main(["expert", "train", "--hand", "139", *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith("lerobot-get: error: ") and message in err and len(err.splitlines()) == 1
    assert main(["expert", "farm", "--hands", "139", "--threads", "0"]) == 2
    assert "--threads >= 1, got threads 0" in capsys.readouterr().err


class _Payload:
    """What a crafted checkpoint smuggles in: unpickling it calls open(marker, "w"), creating a file."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return open, (self.marker, "w")


def test_a_crafted_pickle_in_a_run_folder_is_refused_and_runs_nothing(tmp_path, capsys, cached_grasps):
    cached_grasps("139")
    run, marker = tmp_path / "run", tmp_path / "pwned"
    run.mkdir()
    torch.save({"actor_state_dict": _Payload(marker), "iter": 0, "infos": {}}, run / "checkpoint.pt")
    (run / "policy.pt").write_bytes(b"")
    (run / "manifest.json").write_text(json.dumps({"hand": "139"}))
    flags = ["--envs", "16", "--iterations", "1", "--threads", "1"]
    for argv in (["--resume", "--out", str(run)],  # resume
                 ["--warm-start", str(run / "policy.pt"), "--out", str(tmp_path / "warm")]):  # same-hand warm start
        assert main(["expert", "train", "--hand", "139", *flags, *argv]) == 2
        err = capsys.readouterr().err
        assert "is not a plain checkpoint" in err and "_io.open" in err and "refused" in err, err
        assert len(err.strip().splitlines()) == 1, err
        assert not marker.exists()  # the payload never ran
    (run / "checkpoint.pt").write_bytes((run / "checkpoint.pt").read_bytes()[:100])  # truncated
    assert main(["expert", "train", "--hand", "139", *flags, "--resume", "--out", str(run)]) == 2
    err = capsys.readouterr().err
    assert "cannot be read (truncated, or not an expert checkpoint)" in err and len(err.strip().splitlines()) == 1


def test_a_crafted_pickle_as_policy_pt_is_refused_and_runs_nothing(tmp_path):
    """policy.pt is TorchScript, read by TorchScript's own loader: a pickle there is refused, never unpickled."""
    from lerobot_get.experts.warm_start import warm_start_actor

    marker, policy = tmp_path / "pwned", tmp_path / "policy.pt"
    torch.save({"weights": _Payload(marker)}, policy)
    with pytest.raises(ExpertError, match="cannot be loaded"):
        ExpertPolicy.load(policy, 1)
    with pytest.raises(ExpertError, match="cannot be loaded"):
        warm_start_actor(torch.nn.Linear(1, 1), policy, get_hand("139"), get_hand("139"), 3)
    assert not marker.exists()


@pytest.mark.slow
def test_expert_train_scales_the_reward_continues_a_run_whole_and_ships_it_past_the_bar(
        tmp_path, capsys, monkeypatch, cached_grasps):
    """The drop-penalty fine-tune: a run goes on from its own policy.pt under a scaled reward, shipped if it passes."""
    import lerobot_get.experts.config as config_module
    import lerobot_get.experts.train as train_module

    cached_grasps("139")
    tiny = make_dataclass("TinyExpertConfig", [(k, type(v), v) for k, v in TINY.items()], bases=(ExpertConfig,))
    monkeypatch.setattr(config_module, "ExpertConfig", tiny)  # the CLI's config, on tiny settings
    first, steady, ship = tmp_path / "first", tmp_path / "steady", tmp_path / "ship"
    flags = ["expert", "train", "--hand", "139", "--envs", "16", "--threads", "1", "--iterations", "1", "--json"]
    assert main([*flags, "--out", str(first)]) == 0
    assert "shipped" not in json.loads(capsys.readouterr().out)
    monkeypatch.setattr(train_module, "PASS_DEG_PER_S", -1e9)  # a 1-iteration expert "passes", so it is shipped
    monkeypatch.setattr(train_module, "MAX_DROPS_PER_MIN", 1e9)
    scales = ["--reward-scale", "drop=3", "--reward-scale", "yaw_rate_clip=0.5"]
    assert main([*flags, "--out", str(steady), "--warm-start", str(first / "policy.pt"), *scales,
                 "--ship", str(ship)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["shipped"] == str(ship / "139") and report["warm_start"]["hand"] == "139"
    manifest = json.loads((steady / "manifest.json").read_text())
    reward = manifest["config"]["task"]["reward"]
    default = asdict(ExpertConfig().task.reward)
    assert reward == default | {"drop": 3 * default["drop"], "yaw_rate_clip": 0.5 * default["yaw_rate_clip"]}
    assert json.loads((ship / "139" / "manifest.json").read_text()) == manifest
    assert (ship / "139" / "policy.pt").read_bytes() == (steady / "policy.pt").read_bytes()
    resume = [*flags[:-1], "--out", str(steady), "--resume", "--iterations", "2",
              "--warm-start", str(first / "policy.pt")]
    assert main(resume) == 2  # the scales are part of the run: resuming without them is refused
    err = capsys.readouterr().err
    assert "holds a run of" in err and "'drop': -30.0" in err and len(err.splitlines()) == 1
    monkeypatch.setattr(train_module, "PASS_DEG_PER_S", 1e9)  # below the bar: not shipped
    assert main([*resume, *scales, "--ship", str(tmp_path / "ship2")]) == 0
    assert capsys.readouterr().out.rstrip().endswith("; not shipped") and not (tmp_path / "ship2").exists()
    assert json.loads((steady / "manifest.json").read_text())["iterations"] == 2


def test_bad_reward_scales_are_refused_in_one_line_before_any_training(capsys):
    for argv, message in [(["--reward-scale", "dorp=3"], "--reward-scale dorp=3: want TERM=FACTOR with TERM one of "
                                                         "cube_linvel, cube_linvel_cap, drop, pose"),
                          (["--reward-scale", "drop=0"], "FACTOR a finite number > 0"),
                          (["--reward-scale", "drop=inf"], "FACTOR a finite number > 0"),
                          (["--reward-scale", "drop"], "--reward-scale 'drop': want TERM=FACTOR, e.g. drop=3"),
                          (["--reward-scale", "drop=2", "--reward-scale", "drop=3"], "names drop twice")]:
        for command in (["train", "--hand", "139"], ["farm", "--hands", "139"]):
            assert main(["expert", *command, *argv]) == 2
            err = capsys.readouterr().err
            assert err.startswith("lerobot-get: error: ") and message in err and len(err.splitlines()) == 1, err
