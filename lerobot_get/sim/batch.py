"""Many copies of one scene, stepped together with ``mujoco.rollout`` (GIL-free, threaded).

Each env owns a copy of the ``MjModel`` so that its cube can carry its own size, mass, friction and
centre of mass (domain randomisation); the hand is the same in all of them.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
from mujoco import rollout

from lerobot_get.sim.scene import CUBE_SIZE

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
CONTROL = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED


class BatchSim:
    """``num_envs`` envs of one scene; ``state`` is the (envs, nstate) full physics state, time first."""

    def __init__(self, model: mujoco.MjModel, num_envs: int, threads: int = 2):
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self.model = model
        self.num_envs = num_envs
        self.threads = max(1, min(threads, num_envs))
        self.models = [copy.copy(model) for _ in range(num_envs)]
        self._datas = [mujoco.MjData(model) for _ in range(self.threads)]
        self._const_data = mujoco.MjData(model)
        self.nstate = mujoco.mj_stateSize(model, STATE)
        if self.nstate != 1 + model.nq + model.nv + model.na:
            raise RuntimeError(f"unexpected full-physics state layout ({self.nstate} values)")
        self.qpos = slice(1, 1 + model.nq)
        self.qvel = slice(1 + model.nq, 1 + model.nq + model.nv)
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

    def step(self, ctrl: np.ndarray, cube_force: np.ndarray | None, substeps: int) -> None:
        """Advance every env by ``substeps`` physics steps under constant ``ctrl`` (envs, nu) and cube force."""
        control, out = self._buffer(substeps)
        control[:, :, : self.model.nu] = ctrl[:, None, :]
        if cube_force is not None:
            control[:, :, self._xfrc] = cube_force[:, None, :]
        # skip_checks: the buffers are already full-size and contiguous, which is what it needs.
        self._runner.rollout(self.models, self._datas, self.state, control, control_spec=CONTROL, nstep=substeps,
                             state=out, skip_checks=True, chunk_size=max(1, -(-self.num_envs // self.threads)))
        self.state[:] = out[:, -1]

    def _buffer(self, substeps: int) -> tuple[np.ndarray, np.ndarray]:
        if substeps not in self._buffers:
            ncontrol = mujoco.mj_stateSize(self.model, CONTROL)
            self._buffers[substeps] = (np.zeros((self.num_envs, substeps, ncontrol)),
                                       np.empty((self.num_envs, substeps, self.nstate)))
        return self._buffers[substeps]

    def set_cube(self, env: int, scale: float, mass: float, friction: float, com: np.ndarray) -> None:
        """Give env ``env`` its own cube (edge scaled by ``scale``, solid-box inertia, shifted COM)."""
        m, g, b = self.models[env], self._cube_geom, self._cube_body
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

    def forward(self, env: int) -> mujoco.MjData:
        """An MjData at env ``env``'s current state, after mj_forward (contacts, positions); for offline checks."""
        data = self._const_data
        mujoco.mj_setState(self.models[env], data, self.state[env], STATE)
        mujoco.mj_forward(self.models[env], data)
        return data
