"""The cube-rotation task: action convention, observations, reward terms, yaw metric, resets, divergence."""

import warnings
from contextlib import closing
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from lerobot_get.conventions import ACTION_SCALE, CONTROL_DT
from lerobot_get.errors import ActionError, SimError
from lerobot_get.hands import get_hand
from lerobot_get.hands.base import base_hand
from lerobot_get.hands.spec import Hand
from lerobot_get.sim.batch import BatchSim
from lerobot_get.sim.grasps import (
    FINGERTIP_KINDS,
    GraspSearch,
    cache_path,
    generate_grasps,
    load_grasps,
    touching_bodies,
)
from lerobot_get.sim.scene import PHYSICS, build_scene
from lerobot_get.sim.task import (
    SCALE_BUCKETS,
    TRAINING_CUBES_PER_SCALE,
    CubeRotation,
    Randomization,
    RewardWeights,
    TaskConfig,
    yaw_delta,
)


@pytest.fixture
def task(small_grasps):
    env = CubeRotation(get_hand("139"), small_grasps("139"), 6, seed=3, threads=2)
    yield env
    env.close()


def _yaw_quat(angle, tilt=0.0):
    """Yaw about world z after a fixed tilt about x (w, x, y, z)."""
    qz = np.array([np.cos(angle / 2), 0, 0, np.sin(angle / 2)])
    qx = np.array([np.cos(tilt / 2), np.sin(tilt / 2), 0, 0])
    out = np.empty(4)
    mujoco.mju_mulQuat(out, qz, qx)
    return out


def test_yaw_delta_of_known_rotations():
    prev = np.stack([_yaw_quat(0.3), _yaw_quat(3.1), _yaw_quat(-0.2, tilt=0.7)])
    new = np.stack([_yaw_quat(0.35), _yaw_quat(-3.1), _yaw_quat(-0.1, tilt=0.7)])
    # 3.1 -> -3.1 is +0.083 rad through pi, not -6.2: the difference wraps.
    np.testing.assert_allclose(yaw_delta(prev, new), [0.05, 2 * np.pi - 6.2, 0.1], atol=1e-12)


def test_yaw_rate_of_a_cube_spun_at_a_known_rate(task):
    omega = np.array([0.8, -1.5, 3.0, 0.0, 0.2, -0.05])  # rad/s about world z
    for m in task.sim.models:
        m.opt.gravity[:] = 0.0
    state = task.sim.state
    state[:, task.cube_pos_index] = task.palm_pos + [0.0, 0.0, 0.25]  # free flight, no contact
    state[:, task.cube_quat_index] = [1.0, 0.0, 0.0, 0.0]
    state[:, task.cube_vel_index] = 0.0
    state[:, task.cube_vel_index[5]] = omega  # angular velocity (body frame = world frame here)
    task.cube_quat_prev[:] = task.cube_quat
    for _ in range(3):
        _, _, terminated, truncated, _ = task.step(np.zeros((6, task.dof)))
        np.testing.assert_allclose(task.yaw_rate, omega, atol=1e-6)
        assert not terminated.any() and not truncated.any()


def test_action_moves_targets_by_a_24th_and_clips(task):
    start = task.target.copy()
    action = np.zeros((6, task.dof))
    action[:, 0] = 1.0
    action[:, 1] = -7.0  # clipped to -1
    task.step(action)
    np.testing.assert_allclose(task.target[:, 0], np.minimum(start[:, 0] + ACTION_SCALE, task.upper[0]))
    np.testing.assert_allclose(task.target[:, 1], np.maximum(start[:, 1] - ACTION_SCALE, task.lower[1]))
    np.testing.assert_allclose(task.target[:, 2], start[:, 2])
    moved = task.target.copy()
    for bad in (np.nan, np.inf, -np.inf):  # a broken policy is an error, never a still hand
        action[4, 2] = bad
        message = rf"not finite \(1 of 66 values NaN or inf, first {bad} at index \(4, 2\)\)"
        with pytest.raises(ActionError, match=message):
            task.step(action)
        np.testing.assert_array_equal(task.target, moved)  # no target was made from it
    for _ in range(80):
        task.step(np.ones((6, task.dof)))
    np.testing.assert_array_equal(task.target.max(axis=0) <= task.upper, True)
    with pytest.raises(ValueError, match=r"action must have shape \(6, 11\)"):
        task.step(np.zeros((6, 16)))


def test_observation_layout(task):
    obs, *_ = task.step(np.zeros((6, task.dof)))
    hand, n = task.hand, task.dof
    assert obs.shape == (6, 3 * (2 * n + 2))
    newest = obs.reshape(6, 3, 2 * n + 2)[:, -1]
    # Recomputed from the raw MuJoCo state by joint name, not through the task's own helpers.
    model = task.model
    q = np.stack([task.sim.state[:, 1 + model.jnt_qposadr[model.joint(j).id]] for j in hand.joint_names], axis=1)
    lower = np.array([model.jnt_range[model.joint(j).id, 0] for j in hand.joint_names])
    upper = np.array([model.jnt_range[model.joint(j).id, 1] for j in hand.joint_names])
    np.testing.assert_allclose(newest[:, :n], 2 * (q - lower) / (upper - lower) - 1)
    assert (np.abs(newest[:, :n]) <= 1.01).all()  # soft joint limits let q pass a limit by a hair
    ctrl_target = task.target  # what the actuators were given, in rad
    np.testing.assert_allclose(newest[:, n : 2 * n], ctrl_target)
    assert ((ctrl_target >= lower) & (ctrl_target <= upper)).all()
    np.testing.assert_allclose(newest[:, 2 * n :], [[np.sin(2 * np.pi * 0.05 / 2), np.cos(2 * np.pi * 0.05 / 2)]] * 6)
    critic = task.critic_observation()
    assert critic.shape[0] == 6 and critic.shape[1] > obs.shape[1] and np.isfinite(critic).all()


def test_metric_skips_three_steps_after_reset_and_success_is_a_full_turn(small_grasps):
    with closing(CubeRotation(get_hand("139"), small_grasps("139"), 2, seed=0)) as env:
        omega = np.array([1.0, 3.0])  # rad/s
        for m in env.sim.models:
            m.opt.gravity[:] = 0.0
        state = env.sim.state
        state[:, env.cube_pos_index] = env.palm_pos + [0.0, 0.0, 0.25]
        state[:, env.cube_quat_index] = [1.0, 0.0, 0.0, 0.0]
        state[:, env.cube_vel_index[5]] = omega
        env.cube_quat_prev[:] = env.cube_quat
        total, first_success = np.zeros(2), [None, None]
        for step in range(1, 61):
            _, _, terminated, _, info = env.step(np.zeros((2, env.dof)))
            assert not terminated.any()
            expected = 0.0 if step <= 3 else 1.0
            np.testing.assert_allclose(info["yaw_step"], expected * omega * CONTROL_DT, atol=1e-7)
            total += info["yaw_step"]
            for i in range(2):
                if info["is_success"][i] and first_success[i] is None:
                    first_success[i] = step
        np.testing.assert_allclose(total, omega * CONTROL_DT * 57, atol=1e-5)
        # 3 rad/s: 2 pi after 3 skipped + ceil(2 pi / 0.15) = 42 counted steps; 1 rad/s never gets there in 3 s.
        assert first_success == [None, 3 + int(np.ceil(2 * np.pi / (3.0 * CONTROL_DT)))]


def test_reset_flushes_history_with_the_first_frame(task):
    obs = task.reset(np.array([1]))
    frames = obs[1].reshape(3, -1)
    np.testing.assert_allclose(frames[0], frames[2])
    assert task.progress[1] == 0


def test_reward_terms_on_hand_made_states(task):
    n = task.dof
    yaw = np.array([0.1, 1.0, -2.0, 0.0, 0.0, 0.0])
    dropped = np.array([False, False, False, True, False, False])
    linvel = np.zeros((6, 3))
    linvel[4] = [0.1, -0.2, 0.3]
    linvel[5] = [50.0, 0.0, 0.0]  # a blow-up's velocity is capped
    q = task.q_init.copy()
    q[1] += 0.1
    torque = np.zeros((6, n))
    torque[2] = 0.5
    terms = task.reward_terms(yaw, dropped, linvel, q, torque)
    np.testing.assert_allclose(terms["yaw_rate"], [0.125, 0.3125, -0.3125, 0, 0, 0])
    np.testing.assert_allclose(terms["drop"], [0, 0, 0, -10, 0, 0])
    np.testing.assert_allclose(terms["cube_linvel"], [0, 0, 0, 0, -0.18, -0.3])
    np.testing.assert_allclose(terms["pose"], [0, -0.1 * n * 0.01, 0, 0, 0, 0])
    np.testing.assert_allclose(terms["torque"], [0, 0, -0.1 * n * 0.25, 0, 0, 0])

    task.config.reward = RewardWeights(yaw_rate=2.0, yaw_rate_clip=0.5, drop=-3.0)
    terms = task.reward_terms(yaw, dropped, linvel, q, torque)
    np.testing.assert_allclose(terms["yaw_rate"][:3], [0.2, 1.0, -1.0])
    np.testing.assert_allclose(terms["drop"][3], -3.0)


def test_drop_terminates_and_resets(task):
    task.sim.state[2, task.cube_pos_index] = task.palm_pos + [0.0, 0.0, -0.2]  # below the drop height
    task.progress[:] = 10
    _, reward, terminated, truncated, info = task.step(np.zeros((6, task.dof)))
    assert terminated.tolist() == [False, False, True, False, False, False]
    assert info["dropped"][2] and not truncated.any()
    assert reward[2] <= -10.0 and reward[2] > -11.0
    assert task.progress[2] == 0 and task.progress[0] == 11
    assert task.cube_pos[2, 2] > task.config.drop_height  # back in a grasp


def test_timeout_truncates(small_grasps):
    with closing(CubeRotation(get_hand("139"), small_grasps("139"), 3, TaskConfig(episode_steps=5), seed=0)) as env:
        for step in range(1, 6):
            _, _, terminated, truncated, info = env.step(np.zeros((3, env.dof)))
            assert truncated.all() == (step == 5) and not terminated.any()
        assert (info["episode_length"] == 5).all() and (env.progress == 0).all()


def test_divergence_resets_only_that_env_and_is_bounded(task):
    task.sim.state[0, task.qd_index[0]] = 1e7  # a blow-up
    task.sim.state[1, task.cube_pos_index[0]] = np.nan
    _, reward, terminated, _, info = task.step(np.zeros((6, task.dof)))
    assert info["diverged"].tolist() == [True, True, False, False, False, False]
    assert terminated[:2].all() and task.divergences == 2
    np.testing.assert_allclose(reward[:2], task.config.reward.drop)
    assert np.isfinite(task.sim.state).all() and np.isfinite(reward).all()
    assert (task.progress[:2] == 0).all() and (task.progress[2:] == 1).all()
    obs, reward, *_ = task.step(np.zeros((6, task.dof)))
    assert np.isfinite(obs).all() and np.isfinite(reward).all()


def _far_joint(hand_id: str, joint: str, metres: float):
    """The hand with one joint ``metres`` from its parent link's frame along each axis: far past what
    ``hand add`` accepts (MAX_JOINT_OFFSET_M), built directly to reach the simulator's own guard."""
    hand = get_hand(hand_id)
    joints = tuple(replace(j, origin_xyz=(metres,) * 3) if j.name == joint else j for j in hand.joints)
    return Hand(id=f"{hand_id}-far{joint}", joints=joints, links=hand.links, dfs_order=hand.dfs_order)


def _huge_gains(spec):
    model = spec.compile()
    model.actuator_gainprm[:, 0], model.actuator_biasprm[:, 1] = 1e14, -1e14
    model.actuator_forcelimited[:] = 0
    return model


def _tiny_arena(spec):
    spec.memory = 20_000  # bytes: too few for the grasp's contacts' constraints
    return spec.compile()


@pytest.mark.parametrize("hand_id, make_model, warning", [
    ("139", _huge_gains, mujoco.mjtWarning.mjWARN_BADQACC),
    ("139", _tiny_arena, mujoco.mjtWarning.mjWARN_CNSTRFULL),
    ("001-far0", lambda spec: spec.compile(), mujoco.mjtWarning.mjWARN_INERTIA),
])
def test_mujoco_warnings_are_divergences(small_grasps, hand_id, make_model, warning):
    hand = _far_joint("001", "0", 1e9) if hand_id == "001-far0" else get_hand(hand_id)
    row = small_grasps("139" if hand_id == "139" else "001")[1.0][0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the bindings also report a compile-time warning as a UserWarning
        model = make_model(build_scene(hand))
    sim = BatchSim(model, 3, hand.joint_names, threads=1)
    try:
        sim.set_grasps(np.arange(3), np.tile(row, (3, 1)))
        # the same control step on one plain MjData: MuJoCo counts the warning there
        data = mujoco.MjData(model)
        mujoco.mj_setState(model, data, sim.state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        data.ctrl[:] = row[: hand.dof]
        mujoco.mj_step(model, data, nstep=PHYSICS["fast"].substeps)
        assert data.warning[warning].number > 0
        diverged = sim.step(np.tile(row[: hand.dof], (3, 1)), None, PHYSICS["fast"].substeps)
        assert diverged.all() and np.isfinite(sim.state).all()
    finally:
        sim.close()


def test_grasp_search_that_goes_unstable_writes_no_cache(user_home):
    # A 1,500 km link: MuJoCo warns (bad qacc) in some attempts and not others, which used to drop the
    # unstable ones and keep the cache the rest made.
    hand, search = _far_joint("001", "3", 1.5e6), GraspSearch(attempts=8)
    with pytest.raises(SimError, match=r"^hand 001-far3: MuJoCo went unstable in \d+ of 40 grasp-search attempts "
                                       r"\(fast physics: a MuJoCo warning, .*no grasp cache"):
        load_grasps(hand, search=search, progress=False)
    assert not cache_path(hand, "fast", search).exists()


def test_same_seed_same_rollout(small_grasps):
    grasps = small_grasps("139")

    def run(seed):
        with closing(CubeRotation(get_hand("139"), grasps, 4, seed=seed)) as env:
            rng = np.random.default_rng(0)
            out = [env.step(rng.uniform(-1, 1, (4, env.dof)))[:2] for _ in range(30)]
        return np.concatenate([np.concatenate([o.ravel(), r]) for o, r in out])

    np.testing.assert_array_equal(run(5), run(5))
    assert not np.array_equal(run(5), run(6))


def test_randomisation_reaches_the_models(task):
    """GET-Zero's randomisation (the default, which evaluations use): a fresh cube every episode, its own model."""
    cube_geom, cube_body = task.model.geom("cube").id, task.model.body("cube").id
    sizes = np.array([m.geom_size[cube_geom, 0] for m in task.sim.models])
    masses = np.array([m.body_mass[cube_body] for m in task.sim.models])
    frictions = np.array([m.geom_friction[cube_geom, 0] for m in task.sim.models])
    coms = np.array([m.body_ipos[cube_body] for m in task.sim.models])
    np.testing.assert_allclose(sizes * 2 / 0.075, task.cube_scale)
    np.testing.assert_allclose(masses, task.cube_mass)
    np.testing.assert_allclose(frictions, task.cube_friction)
    assert ((0.01 <= masses) & (masses <= 0.25)).all() and len(set(masses)) == 6
    assert ((0.3 <= frictions) & (frictions <= 3.0)).all() and len(set(frictions)) == 6
    assert (np.abs(coms) <= 0.01).all() and len({tuple(c) for c in coms}) == 6
    assert (np.abs(task.cube_scale - task.bucket) <= 0.025 + 1e-12).all()
    assert sorted(set(task.bucket)) == list(SCALE_BUCKETS)
    assert len({id(m) for m in task.sim.models}) == 6
    assert task.model.geom_size[cube_geom, 0] == 0.075 / 2  # the template model is untouched
    assert all(m is not task.model for m in task.sim.models)


@pytest.fixture
def pooled_task(small_grasps):
    """The expert trainer's randomisation: each episode's cube from a pool of 16 per scale bucket."""
    config = TaskConfig(randomization=Randomization(cubes_per_scale=TRAINING_CUBES_PER_SCALE))
    with closing(CubeRotation(get_hand("139"), small_grasps("139"), 12, config, seed=3, threads=2)) as env:
        yield env


def test_a_pooled_cube_is_one_of_its_buckets_and_envs_holding_it_share_its_model(pooled_task):
    task = pooled_task
    cube_geom, cube_body = task.model.geom("cube").id, task.model.body("cube").id
    masses = np.array([m.body_mass[cube_body] for m in task.sim.models])
    frictions = np.array([m.geom_friction[cube_geom, 0] for m in task.sim.models])
    coms = np.array([m.body_ipos[cube_body] for m in task.sim.models])
    np.testing.assert_allclose(masses, task.cube_mass)
    np.testing.assert_allclose(frictions, task.cube_friction)
    for i, bucket in enumerate(task.bucket):  # each env holds one of its own bucket's cubes
        assert any(np.allclose([s, m, f, *c], [task.cube_scale[i], masses[i], frictions[i], *coms[i]])
                   for s, m, f, c in task.cubes[bucket])
    for bucket, cubes in task.cubes.items():  # 16 different cubes per bucket, inside the ranges
        scale, mass, friction, com = (np.array([c[k] for c in cubes]) for k in range(4))
        assert len(set(mass)) == len(set(friction)) == len({tuple(c) for c in com}) == 16
        assert (np.abs(scale - bucket) <= 0.025 + 1e-12).all() and (np.abs(com) <= 0.01).all()
        assert ((0.01 <= mass) & (mass <= 0.25)).all() and ((0.3 <= friction) & (friction <= 3.0)).all()
    for i in range(task.num_envs):  # the same cube, the same model; another cube, another model
        for j in range(task.num_envs):
            same_cube = task.cube_mass[i] == task.cube_mass[j] and task.cube_friction[i] == task.cube_friction[j]
            assert (task.sim.models[i] is task.sim.models[j]) == same_cube
    seen = set()
    for _ in range(100):
        task.reset(np.array([0]))
        seen.add(float(task.cube_mass[0]))
    assert seen <= {float(c[1]) for c in task.cubes[task.bucket[0]]} and len(seen) >= 12
    with pytest.raises(ValueError, match="cubes_per_scale must be at least 1"):
        CubeRotation(task.hand, task.grasps, 2, TaskConfig(randomization=Randomization(cubes_per_scale=0)))


def test_set_cube_leaves_the_other_envs_cube(pooled_task):
    task, cube_geom = pooled_task, pooled_task.model.geom("cube").id
    task.sim.set_cube(0, 1.0, 0.05, 1.0, np.zeros(3))
    task.sim.set_cube(1, 1.0, 0.05, 1.0, np.zeros(3))
    assert task.sim.models[0] is task.sim.models[1]
    task.sim.set_cube(1, 1.1, 0.05, 1.0, np.zeros(3))
    assert task.sim.models[0].geom_size[cube_geom, 0] == pytest.approx(0.075 / 2)
    assert task.sim.models[1].geom_size[cube_geom, 0] == pytest.approx(0.075 / 2 * 1.1)


def test_pd_gains_drawn_per_episode_reach_the_actuators_and_move_the_hand(small_grasps):
    """A drawn P and D gain is the one MuJoCo steps (the same targets then move a joint differently) and the one
    the torque term reads; the default leaves every env on the built gains, as the experts trained."""
    hand, grasps = get_hand("139"), small_grasps("139")
    built = CubeRotation(hand, grasps, 2, seed=1, threads=1)
    kp, kv = built.kp_built, built.kv_built
    assert all(np.array_equal(m.actuator_gainprm[:, 0], kp) for m in built.sim.models)
    assert np.array_equal(built.kp, np.tile(kp, (2, 1))) and np.array_equal(built.kv, np.tile(kv, (2, 1)))
    soft = CubeRotation(hand, grasps, 2, TaskConfig(randomization=Randomization(p_gain=(0.5, 0.5), d_gain=(2.0, 2.0))),
                        seed=1, threads=1)
    for m in soft.sim.models:
        np.testing.assert_allclose(m.actuator_gainprm[:, 0], 0.5 * kp)
        np.testing.assert_allclose(m.actuator_biasprm[:, 1:3], np.stack([-0.5 * kp, -2.0 * kv], axis=1))
    np.testing.assert_allclose(soft.kp, 0.5 * np.tile(kp, (2, 1)))
    drawn = CubeRotation(hand, grasps, 4, TaskConfig(randomization=Randomization(p_gain=(0.9, 1.1))), seed=1, threads=1)
    factors = drawn.kp / kp
    assert np.all((factors >= 0.9) & (factors <= 1.1)) and len(np.unique(factors.round(6))) == factors.size
    for i, m in enumerate(drawn.sim.models):
        np.testing.assert_allclose(m.actuator_gainprm[:, 0], drawn.kp[i])
    for env, pd_scale in ((built, None), (soft, [[0.5] * hand.dof, [2.0] * hand.dof])):
        for i in range(2):  # the same cube, grasp and closing targets everywhere: only the gains differ
            env.sim.set_cube(i, 1.0, 0.05, 1.0, np.zeros(3), pd_scale)
        env.sim.state[:] = built.sim.state[0]
        env.target[:] = built.target[0]
        for _ in range(3):
            env.step(np.ones((2, hand.dof)))
    assert np.abs(soft.q - built.q).max() > 1e-3 and np.abs(built.q[0] - built.q[1]).max() < 1e-9
    for env in (built, soft, drawn):
        env.close()
    with pytest.raises(ValueError, match="pd_scale must have shape"):
        BatchSim(build_scene(hand, "fast").compile(), 1, hand.joint_names, 1).set_cube(0, 1.0, 0.05, 1.0, np.zeros(3),
                                                                                      np.ones(3))


def test_pushes_only_when_enabled(small_grasps):
    assert TaskConfig().randomization.pushes is False  # off unless a trainer asks (eval never does)
    for pushes in (False, True):
        config = TaskConfig()
        config.randomization.pushes = pushes
        with closing(CubeRotation(get_hand("139"), small_grasps("139"), 8, config, seed=1)) as env:
            for _ in range(10):
                env.step(np.zeros((8, env.dof)))
            assert (np.abs(env.cube_force).max() > 0) == pushes


def test_renders_each_envs_own_cube(small_grasps):
    """Env i's picture shows env i's cube: its size (env i's model) and its place (env i's state)."""
    from lerobot_get.sim.render import TaskRenderer

    def picture_and_cube(env, i):
        """Env i's picture and the cube's pixels in it (segmentation of the very scene the picture drew)."""
        renderer = TaskRenderer(env, i, 96, 64)
        try:
            picture = renderer().astype(int)
            renderer.renderer.enable_segmentation_rendering()
            segments = renderer.renderer.render()
        finally:
            renderer.close()
        cube = (segments[..., 0] == env.model.geom("cube").id) & (segments[..., 1] == mujoco.mjtObj.mjOBJ_GEOM)
        assert cube.sum() > 50  # the cube is in view
        return picture, cube

    with closing(CubeRotation(get_hand("139"), small_grasps("139"), 2, seed=0)) as env:
        # One pose (env 0's grasp) in both envs, a small cube in env 0 and a big one in env 1.
        env.sim.state[1] = env.sim.state[0]
        for i, scale in enumerate((0.9, 1.1)):
            env.sim.set_cube(i, scale, 0.05, 1.0, np.zeros(3))
        (small_picture, small), (big_picture, big) = picture_and_cube(env, 0), picture_and_cube(env, 1)
        assert np.abs(small_picture - big_picture).sum() > 0
        # The cube's area follows each env's own edge: (1.1 / 0.9)^2 = 1.49 times as many pixels (not 1: one cube).
        assert big.sum() / small.sum() == pytest.approx((1.1 / 0.9) ** 2, rel=0.15)

        # One cube size in both envs, env 1's cube 3 cm higher above the palm: higher in env 1's picture only.
        env.sim.set_cube(1, 0.9, 0.05, 1.0, np.zeros(3))
        for i, height in enumerate((0.04, 0.07)):
            env.sim.state[i, env.cube_pos_index] = env.palm_pos + [0.0, 0.0, height]
            env.sim.state[i, env.cube_quat_index] = [1.0, 0.0, 0.0, 0.0]
        (_, low), (_, high) = picture_and_cube(env, 0), picture_and_cube(env, 1)
        rows = np.arange(64)[:, None]
        assert (rows * low).sum() / low.sum() - (rows * high).sum() / high.sum() > 3  # rows count downwards


@pytest.mark.parametrize("hand_id, physics", [("139", "fast"), ("605", "strict")])
def test_grasp_cache_validity(small_grasps, hand_id, physics):
    hand = get_hand(hand_id)
    grasps = small_grasps(hand_id, physics)
    env = CubeRotation(hand, grasps, 1, TaskConfig(physics=physics), seed=0)
    try:
        model = env.model
        fingertips = {model.body(link.name).id for link in hand.links if link.kind in FINGERTIP_KINDS}
        cube = model.body("cube").id
        for scale in SCALE_BUCKETS:
            g = grasps[scale]
            assert g.shape[1] == hand.dof + 7 and len(g) > 0
            assert ((g[:, : hand.dof] >= hand.lower) & (g[:, : hand.dof] <= hand.upper)).all()
            np.testing.assert_allclose(np.linalg.norm(g[:, hand.dof + 3 :], axis=1), 1.0, atol=1e-6)
            env.sim.set_cube(0, scale, 0.05, 1.0, np.zeros(3))
            for row in g[:5]:
                env.sim.state[0] = 0.0
                env.sim.state[0, env.q_index] = row[: hand.dof]
                env.sim.state[0, env.cube_pos_index] = row[hand.dof : hand.dof + 3]
                env.sim.state[0, env.cube_quat_index] = row[hand.dof + 3 :]
                data = env.sim.forward(0)
                contacts = data.contact[: data.ncon]
                touching = {model.geom_bodyid[c.geom1] for c in contacts if model.geom_bodyid[c.geom2] == cube}
                touching |= {model.geom_bodyid[c.geom2] for c in contacts if model.geom_bodyid[c.geom1] == cube}
                assert len(touching & fingertips) >= 2
                assert data.xpos[cube, 2] > env.palm_pos[2]
    finally:
        env.close()


def test_grasp_cache_is_made_once_and_reused(user_home):
    hand, search = get_hand("139"), GraspSearch(attempts=8, seed=2)
    path = cache_path(hand, "fast", search)
    assert not path.exists()
    first = load_grasps(hand, search=search, progress=False)
    assert path.exists() and path.is_relative_to(user_home)
    mtime = path.stat().st_mtime_ns
    second = load_grasps(hand, search=search, progress=False)
    assert path.stat().st_mtime_ns == mtime
    for s in SCALE_BUCKETS:
        np.testing.assert_array_equal(first[s], second[s])
    path.write_bytes(b"not an npz")
    with pytest.raises(Exception, match="grasp cache .* is unreadable"):
        load_grasps(hand, search=search, progress=False)


def test_hand_without_grasps_is_a_clear_error():
    from lerobot_get.errors import SimError

    with pytest.raises(SimError, match="hand 139: no stable grasp found for cube scale 0.9 in 1 attempts"):
        generate_grasps(get_hand("139"), search=GraspSearch(attempts=1, noise=0.0, closure=-1.0), progress=False)


def test_short_thumb_grasps_start_from_the_short_thumbs_own_pose(small_grasps):
    short, full = get_hand("124"), get_hand("006")  # 006 is 124 with the whole thumb
    assert short.has_short_thumb and not full.has_short_thumb
    short_pose, full_pose = (dict(zip(h.joint_names, h.grasp_pose)) for h in (short, full))
    for joint, angle in base_hand().short_thumb_grasp_pose.items():
        assert short_pose[joint] == pytest.approx(angle)
    assert {j: full_pose[j] for j in ("12", "13", "14", "15")} == pytest.approx(
        {j: base_hand().grasp_pose[j] for j in ("12", "13", "14", "15")})
    assert {j: a for j, a in short_pose.items() if j not in ("12", "13", "15")} == pytest.approx(
        {j: a for j, a in full_pose.items() if j not in ("12", "13", "14", "15")})

    # With the whole thumb's angles the 3-joint thumb held 2.27 fingertips on the cube per grasp (1,280
    # attempts, docs/experts.md); with its own pose the shortened thumb opposes the fingers and more touch.
    grasps = small_grasps("124")
    with closing(CubeRotation(short, grasps, 1, seed=0)) as env:
        model = env.model
        thumb_tip = next(model.body(lk.name).id for lk in short.links if lk.kind == "thumb_fingertip")
        fingertips = {model.body(lk.name).id for lk in short.links if lk.kind in FINGERTIP_KINDS}
        thumb_on_cube, tips_on_cube = [], []
        for scale in SCALE_BUCKETS:
            env.sim.set_cube(0, scale, 0.05, 1.0, np.zeros(3))
            for row in grasps[scale]:
                env.sim.set_grasps(np.array([0]), row[None])
                touching = touching_bodies(model, env.sim.forward(0), model.body("cube").id)
                thumb_on_cube.append(thumb_tip in touching)
                tips_on_cube.append(len(touching & fingertips))
    assert np.mean(thumb_on_cube) >= 0.9
    assert np.mean(tips_on_cube) >= 2.5
