"""The metric, its baselines and CLI, the gymnasium env, and the LeRobot env through lerobot-eval's rollout."""

import json
from contextlib import closing

import gymnasium as gym
import numpy as np
import pytest
import torch

import lerobot_get.sim  # noqa: F401  (registers the gym id)
from lerobot_get.cli import main
from lerobot_get.hands import get_hand
from lerobot_get.sim.evaluate import BASELINES, evaluate

GYM_ID = "lerobot_get/LeapCubeRotate-v0"


def test_eval_zero_action_holds_the_cube_and_is_deterministic():
    first = evaluate(get_hand("139"), BASELINES["zero"], envs=8, steps=60, seed=4, progress=False)
    again = evaluate(get_hand("139"), BASELINES["zero"], envs=8, steps=60, seed=4, progress=False)
    assert first == again
    assert abs(first["deg_per_s"]) < 2.0 and first["divergences"] == 0
    assert set(first) >= {"hand", "deg_per_s", "drops_per_min", "envs", "steps", "seed"}


def test_eval_cli_json_and_errors(capsys):
    assert main(["eval", "--hand", "139", "--policy", "gait", "--envs", "4", "--steps", "30", "--seed", "1",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    settings = (result["hand"], result["envs"], result["steps"], result["seed"], result["policy"])
    assert settings == ("139", 4, 30, 1, "gait")
    assert np.isfinite(result["deg_per_s"]) and result["drops_per_min"] >= 0
    assert main(["eval", "--hand", "139", "--policy", "zero", "--envs", "2", "--steps", "20"]) == 0
    assert "deg/s" in capsys.readouterr().out
    assert main(["eval", "--hand", "139", "--policy", "nope"]) == 2
    assert "unknown --policy 'nope'" in capsys.readouterr().err
    assert main(["eval", "--hand", "139", "--policy", "zero", "--steps", "2"]) == 2
    assert "--steps > 3" in capsys.readouterr().err


def test_eval_gif(tmp_path, capsys):
    from PIL import Image

    gif = tmp_path / "run.gif"
    assert main(["eval", "--hand", "139", "--policy", "gait", "--envs", "2", "--steps", "6", "--gif", str(gif),
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["gif"] == str(gif)
    with Image.open(gif) as image:
        assert image.n_frames == 6 and image.size == (640, 480)  # legible: >= 480 px wide
        frame = np.asarray(image.convert("RGB"))
    # a light backdrop, not black: the top corners are empty space, the centre is hand or cube
    assert frame[:20, :20].mean() > 180 and frame[:20, -20:].mean() > 180
    assert np.abs(frame[180:300, 260:380].astype(int) - frame[:20, :20].mean()).mean() > 30
    assert main(["eval", "--hand", "139", "--policy", "gait", "--gif", str(tmp_path / "run.mp4")]) == 2
    assert "--gif must name a .gif file" in capsys.readouterr().err
    (tmp_path / "file.txt").write_text("x")
    assert main(["eval", "--hand", "139", "--policy", "gait", "--gif", str(tmp_path / "file.txt" / "x.gif")]) == 2
    assert "cannot write to folder" in capsys.readouterr().err
    assert main(["eval", "--hand", "139", "--policy", "zero", "--seed", "-1"]) == 2
    assert "--seed >= 0" in capsys.readouterr().err


def test_grasps_cli(capsys):
    assert main(["sim", "grasps", "139", "--json"]) == 0  # made by an earlier test, or now
    assert main(["sim", "grasps", "139", "--json"]) == 0
    [cached] = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert cached["cached"] is True and cached["hand"] == "139"
    assert main(["sim", "grasps", "139", "--force", "--json"]) == 0
    [made] = json.loads(capsys.readouterr().out)
    assert made["cached"] is False and made["path"] == cached["path"]
    assert set(made["kept"]) == {"0.90", "0.95", "1.00", "1.05", "1.10"} and min(made["kept"].values()) > 0


def test_gym_env_spaces_steps_and_render():
    with closing(gym.make(GYM_ID, hand="139", render_mode="rgb_array", width=96, height=64)) as env:
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs) and info == {"is_success": False}
        # 139: no middle finger, no 14
        assert obs["joint_mask"].tolist() == [1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 1]
        assert env.action_space.shape == (16,)
        for _ in range(3):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward) and set(info) >= {"is_success", "yaw_rate", "dropped"}
        assert obs["agent_pos"][4:8].tolist() == [0, 0, 0, 0]  # absent slots stay zero
        image = env.render()
        assert image.shape == (64, 96, 3) and image.dtype == np.uint8 and image.std() > 1
        with pytest.raises(ValueError, match="16 values"):
            env.step(np.zeros(11))


def test_gym_env_reset_seed_is_reproducible():
    def run(env):
        obs, _ = env.reset(seed=7)
        rng = np.random.default_rng(0)
        return np.array([obs["agent_pos"]] + [env.step(rng.uniform(-1, 1, 16))[0]["agent_pos"] for _ in range(5)])

    with closing(gym.make(GYM_ID, hand="139")) as env:
        first, again = run(env), run(env)  # the first seeded reset too
    with closing(gym.make(GYM_ID, hand="139")) as other:
        np.testing.assert_array_equal(first, again)
        np.testing.assert_array_equal(first, run(other))


def test_gym_env_episodes_see_every_cube_size():
    """One env is env 0 of its task, whose bucket would always be the smallest cube: lerobot-eval would
    score every episode on it."""
    with closing(gym.make(GYM_ID, hand="139")) as env:
        task_scales = []
        for seed in range(40):  # all five buckets unless 40 draws of 5 miss one (p < 0.1%)
            env.reset(seed=seed)
            task = env.unwrapped._task
            assert abs(task.cube_scale[0] - task.bucket[0]) <= 0.025 + 1e-12
            task_scales.append(float(task.bucket[0]))
    assert set(task_scales) == {0.9, 0.95, 1.0, 1.05, 1.1}
    with closing(gym.make(GYM_ID, hand="139", randomize=False)) as env:
        env.reset(seed=0)
        assert env.unwrapped._task.cube_scale[0] == 1.0


def test_gym_env_episode_length_is_its_own():
    with closing(gym.make(GYM_ID, hand="139", episode_steps=7)) as env:
        assert env.spec.max_episode_steps is None  # no TimeLimit of 400 on top
        env.reset(seed=0)
        truncated = [env.step(np.zeros(16))[3] for _ in range(7)]
        assert truncated == [False] * 6 + [True]
        with pytest.raises(ValueError, match="unknown physics setting 'loose'"):
            gym.make(GYM_ID, hand="139", physics="loose")
        with closing(gym.make(GYM_ID, hand="139", render_mode="rgb_array")) as fresh:
            with pytest.raises(RuntimeError, match=r"call reset\(\) before render"):
                fresh.unwrapped.render()


def test_gym_env_passes_gymnasium_checker():
    from gymnasium.utils.env_checker import check_env

    with closing(gym.make(GYM_ID, hand="139")) as env:
        check_env(env.unwrapped, skip_render_check=True)


def test_lerobot_env_runs_in_lerobot_eval_rollout():
    from lerobot.envs.configs import EnvConfig
    from lerobot.envs.factory import make_env, make_env_pre_post_processors
    from lerobot.processor import PolicyProcessorPipeline
    from lerobot.processor.converters import policy_action_to_transition, transition_to_policy_action
    from lerobot.scripts.lerobot_eval import rollout

    import lerobot_policy_get  # noqa: F401  (what LeRobot's plugin discovery imports)

    cfg = EnvConfig.get_choice_class("leap_cube")(hand="139", episode_length=6)

    class HoldStill(torch.nn.Module):  # the trivial policy: no change of PD targets
        def reset(self):
            pass

        def select_action(self, batch):
            assert batch["observation.state"].shape == (2, 16) and batch["observation.joint_mask"].shape == (2, 16)
            return torch.zeros(batch["observation.state"].shape[0], 16)

    env_pre, env_post = make_env_pre_post_processors(cfg, None)
    pre = PolicyProcessorPipeline(steps=[])
    post = PolicyProcessorPipeline(steps=[], to_transition=policy_action_to_transition,
                                   to_output=transition_to_policy_action)
    envs = make_env(cfg, n_envs=2)
    vec = envs["leap_cube"][0]
    try:
        out = rollout(vec, HoldStill(), env_pre, env_post, pre, post, seeds=[0, 1])
        assert out["action"].shape == (2, 6, 16) and out["reward"].shape == (2, 6)
        assert out["done"][:, -1].all() and not out["success"].any()
    finally:
        vec.close()


def test_deg_per_s_reward_sums_to_the_episodes_yaw_rate():
    from lerobot.envs.configs import EnvConfig

    import lerobot_policy_get  # noqa: F401  (registers leap_cube)
    from lerobot_get.conventions import CONTROL_DT
    from lerobot_get.sim.gym_env import LeapCubeRotateEnv

    with pytest.raises(ValueError, match="--env.reward must be one of task, deg_per_s"):
        EnvConfig.get_choice_class("leap_cube")(reward="degrees")
    steps = 30
    envs = {r: LeapCubeRotateEnv(hand="001", episode_steps=steps, reward=r) for r in ("task", "deg_per_s")}
    try:
        sums = {}
        for r, env in envs.items():
            obs, _ = env.reset(seed=4)
            sums[r], t = 0.0, 0
            for t in range(steps):
                action = np.zeros(16, dtype=np.float32)
                action[[1, 5, 9]] = np.sin(0.5 * t)  # stir the cube so it turns
                obs, reward, terminated, truncated, _ = env.step(action)
                sums[r] += reward
                if terminated or truncated:
                    break
            assert truncated and not terminated
            sums[r, "yaw"] = envs[r]._task.episode_yaw[0]
        assert sums["task", "yaw"] == sums["deg_per_s", "yaw"] != 0  # the reward does not change the episode
        assert sums["deg_per_s"] == pytest.approx(np.degrees(sums["deg_per_s", "yaw"]) / (steps * CONTROL_DT))
        assert sums["deg_per_s"] != pytest.approx(sums["task"])
    finally:
        for env in envs.values():
            env.close()
