"""Many copies of one scene, stepped together with ``mujoco.rollout`` (GIL-free, threaded).

Each env steps an ``MjModel`` whose cube carries that env's size, mass, friction and centre of mass
(domain randomisation), and where asked its own PD gains; the hand's shape is the same in all of them.
Envs with the same cube (and gains) share one model: a model is ~71 KB, so 256 private copies are
18 MB, 9x a core's 2 MB L2 cache, and stepping the training task's 80 pooled cubes shared instead
measured 4-10% faster (docs/simulator.md).
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from mujoco import rollout

from lerobot_get.sim.scene import CUBE_SIZE

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
CONTROL = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED
MAX_QVEL = 100.0  # rad/s (m/s for the cube): a joint or the cube this fast has blown up


class BatchSim:
    """``num_envs`` envs of one scene; ``state`` is the (envs, nstate) full physics state, time first.

    ``joint_names`` are the hand's joints in the order the caller uses for controls and angles (the
    actuators must follow the same order); the index arrays locate them, and the cube, in ``state``.
    """

    def __init__(self, model: mujoco.MjModel, num_envs: int, joint_names: list[str], threads: int = 2):
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self.model = model
        self.num_envs = num_envs
        self.threads = max(1, min(threads, num_envs))
        self._cubes: dict[tuple[float, ...], mujoco.MjModel] = {}  # cube -> the one model with that cube
        self.models = [copy.copy(model)] * num_envs  # env -> its model; the caller's ``model`` is never stepped
        self._datas = [mujoco.MjData(model) for _ in range(self.threads)]
        self._const_data = mujoco.MjData(model)
        self.nstate = mujoco.mj_stateSize(model, STATE)
        if self.nstate != 1 + model.nq + model.nv + model.na:
            raise RuntimeError(f"unexpected full-physics state layout ({self.nstate} values)")
        if [model.actuator(i).name for i in range(model.nu)] != list(joint_names):
            raise RuntimeError("actuators must follow the joint order")
        self.qpos = slice(1, 1 + model.nq)
        self.qvel = slice(1 + model.nq, 1 + model.nq + model.nv)
        self.q_index = 1 + np.array([model.jnt_qposadr[model.joint(n).id] for n in joint_names])
        self.qd_index = self.qvel.start + np.array([model.jnt_dofadr[model.joint(n).id] for n in joint_names])
        cube = model.joint("cube").id
        self.cube_pos_index = 1 + model.jnt_qposadr[cube] + np.arange(3)
        self.cube_quat_index = 1 + model.jnt_qposadr[cube] + 3 + np.arange(4)  # w, x, y, z
        self.cube_vel_index = self.qvel.start + model.jnt_dofadr[cube] + np.arange(6)  # linear (world), angular (local)
        self.cube_rest = model.qpos0[model.jnt_qposadr[cube] + np.arange(3)].copy()
        data = mujoco.MjData(model)
        x0 = np.empty(self.nstate)
        mujoco.mj_getState(model, data, x0, STATE)
        self.state = np.tile(x0, (num_envs, 1))
        self._cube_body = model.body("cube").id
        self._cube_geom = model.geom("cube").id
        self._xfrc = slice(model.nu + 6 * self._cube_body, model.nu + 6 * self._cube_body + 3)
        self._runner = rollout.Rollout(nthread=self.threads if self.threads > 1 else 0)
        self._buffers: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def close(self) -> None:
        self._runner.close()

    def step(self, ctrl: np.ndarray, cube_force: np.ndarray | None, substeps: int,
             max_qvel: float = MAX_QVEL) -> np.ndarray:
        """Advance every env by ``substeps`` physics steps under constant ``ctrl`` (envs, nu) and cube force.

        Returns the envs that went unstable, (envs,) bool: a MuJoCo warning, a non-finite state or
        |qvel| > ``max_qvel``; their rows are made finite, for the caller to reset.

        MuJoCo's warnings (every ``mjtWarning``: bad qpos/qvel/qacc, singular inertia, full contact or
        constraint buffers) are read through ``mujoco.rollout``, which clears an env's counters
        (``data.warning[i].number``) when it starts the env and stops the env before the next physics
        step once any is non-zero, its remaining states copies of the last. So an env that warned ends
        with its clock short of this control step's end, and one whose qpos/qvel/qacc went bad was also
        reset by MuJoCo (clock back near 0): the one clock comparison covers both, for every env at
        once, at no cost beyond the comparison. Not seen: a warning raised in the very last physics
        step of the call that leaves a finite state (singular inertia, a full constraint buffer); the
        next call starts from that state, where the same cause warns again in its first step.
        """
        control, out = self._buffer(substeps)
        control[:, :, : self.model.nu] = ctrl[:, None, :]
        if cube_force is not None:
            control[:, :, self._xfrc] = cube_force[:, None, :]
        expected_time = self.state[:, 0] + substeps * self.model.opt.timestep
        # skip_checks: the buffers are already full-size and contiguous, which is what it needs. Chunks of
        # MuJoCo's default size (envs / (10 threads)), not one per thread: envs differ in contacts, and with
        # one chunk per thread the first done waits (measured at 256 envs x 2 threads: ratio 0.56 -> 0.73).
        self._runner.rollout(self.models, self._datas, self.state, control, control_spec=CONTROL, nstep=substeps,
                             state=out, skip_checks=True)
        self.state[:] = out[:, -1]
        state = self.state
        warned = state[:, 0] < expected_time - 1e-9  # rollout stopped the env at a MuJoCo warning
        diverged = (warned | ~np.isfinite(state).all(axis=1)
                    | (np.abs(state[:, self.qvel]) > max_qvel).any(axis=1))  # NaN: caught by isfinite
        if diverged.any():
            state[diverged] = np.nan_to_num(state[diverged], nan=0.0, posinf=0.0, neginf=0.0)
        return diverged

    def set_grasps(self, envs: np.ndarray, rows: np.ndarray) -> None:
        """Start ``envs`` at rest from grasp rows [joint angles, cube xyz, cube quat wxyz], clock at 0."""
        dof = len(self.q_index)
        state = self.state
        state[envs] = 0.0
        state[np.ix_(envs, self.q_index)] = rows[:, :dof]
        state[np.ix_(envs, self.cube_pos_index)] = rows[:, dof : dof + 3]
        state[np.ix_(envs, self.cube_quat_index)] = rows[:, dof + 3 :]

    def grasp_rows(self) -> np.ndarray:
        """The current states as grasp rows (envs, dof + 7)."""
        idx = np.concatenate([self.q_index, self.cube_pos_index, self.cube_quat_index])
        return self.state[:, idx].copy()

    def _buffer(self, substeps: int) -> tuple[np.ndarray, np.ndarray]:
        if substeps not in self._buffers:
            ncontrol = mujoco.mj_stateSize(self.model, CONTROL)
            self._buffers[substeps] = (np.zeros((self.num_envs, substeps, ncontrol)),
                                       np.empty((self.num_envs, substeps, self.nstate)))
        return self._buffers[substeps]

    def set_cube(self, env: int, scale: float, mass: float, friction: float, com: np.ndarray,
                 pd_scale: np.ndarray | None = None) -> None:
        """Give env ``env`` its own cube (edge scaled by ``scale``, solid-box inertia, shifted COM (m, (3,)),
        mass in kg) and, with ``pd_scale`` ((2, nu): factors on each actuator's P and D gain), its own PD
        gains; envs given the same cube and gains share their model, so no other env changes."""
        pd = () if pd_scale is None else tuple(np.asarray(pd_scale, dtype=np.float64).ravel())
        if pd and len(pd) != 2 * self.model.nu:
            raise ValueError(f"pd_scale must have shape (2, {self.model.nu}), got {np.shape(pd_scale)}")
        key = (float(scale), float(mass), float(friction), *map(float, com), *pd)
        if key not in self._cubes:
            if len(self._cubes) >= 2 * self.num_envs:  # continuous draws: forget the cubes no env holds
                held = {id(m) for m in self.models}
                self._cubes = {k: m for k, m in self._cubes.items() if id(m) in held}
            self._cubes[key] = self._cube_model(*key[:3], np.asarray(key[3:6]), np.reshape(pd, (2, -1)) if pd else None)
        self.models[env] = self._cubes[key]

    def _cube_model(self, scale: float, mass: float, friction: float, com: np.ndarray,
                    pd_scale: np.ndarray | None) -> mujoco.MjModel:
        m, g, b = copy.copy(self.model), self._cube_geom, self._cube_body
        if pd_scale is not None:  # a position actuator: force = kp * ctrl - kp * q - kv * qd
            kp, kv = self.model.actuator_gainprm[:, 0] * pd_scale[0], -self.model.actuator_biasprm[:, 2] * pd_scale[1]
            m.actuator_gainprm[:, 0], m.actuator_biasprm[:, 1], m.actuator_biasprm[:, 2] = kp, -kp, -kv
        half = CUBE_SIZE / 2 * scale
        m.geom_size[g] = half
        m.geom_rbound[g] = half * np.sqrt(3)
        m.geom_aabb[g] = (0.0, 0.0, 0.0, half, half, half)
        m.geom_friction[g, 0] = friction
        m.body_mass[b] = mass
        m.body_inertia[b] = mass * (2 * half) ** 2 / 6
        m.body_ipos[b] = com
        # Constraint regularisation depends on body inverse weights: recompute them for the new mass.
        mujoco.mj_setConst(m, self._const_data)
        return m

    def forward(self, env: int) -> mujoco.MjData:
        """An MjData at env ``env``'s current state, after mj_forward (contacts, positions); for offline checks.
        Its warning counters (``data.warning.number``) are this forward's alone."""
        data = self._const_data
        mujoco.mj_setState(self.models[env], data, self.state[env], STATE)
        data.warning.number[:] = 0
        mujoco.mj_forward(self.models[env], data)
        return data
