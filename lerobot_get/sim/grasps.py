"""Per-hand grasp cache: stable in-palm cube grasps that episodes start from (GET-Zero's protocol).

For each cube-scale bucket: canonical pose + U(±0.25) rad, a cube of that scale on the palm with a
random yaw, the PD targets held (slightly closed) for 50 control steps; a grasp is kept when the cube is still in the
hand and at least two fingertips touch it. Cached on disk by a hash of the scene. A hand whose search goes unstable
in any attempt (a MuJoCo warning, a non-finite state, a blow-up) gets no cache: its description cannot be simulated
as written, and the attempts that happened to stay finite would only hide that.
"""

from __future__ import annotations

import hashlib
import io
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lerobot_get.errors import SimError
from lerobot_get.files import write_atomic
from lerobot_get.hands.spec import Hand
from lerobot_get.paths import user_home
from lerobot_get.sim.batch import MAX_QVEL, BatchSim
from lerobot_get.sim.scene import CUBE_MASS, CUBE_SIZE, PHYSICS, build_scene
from lerobot_get.sim.task import SCALE_BUCKETS

FINGERTIP_KINDS = ("fingertip", "thumb_fingertip")


@dataclass(frozen=True)
class GraspSearch:
    attempts: int = 256  # per scale bucket
    noise: float = 0.25  # rad, uniform around the canonical pose
    closure: float = 0.3  # rad the flexion targets are held beyond the sampled pose while settling
    hold_steps: int = 50  # control steps the grasp must survive
    min_fingertips: int = 2
    max_sink: float = 0.02  # m the cube may sink below its resting height and still count as held
    seed: int = 0


CACHE_VERSION = 1  # bump when the search procedure changes


def cache_path(hand: Hand, physics: str, search: GraspSearch) -> Path:
    """Keyed by everything that decides the grasps: scene, search settings, pose, scales, the procedure."""
    scene = build_scene(hand, physics).to_xml()
    inputs = {"search": asdict(search), "pose": hand.grasp_pose.tolist(), "flexion": hand.flexion_mask.tolist(),
              "scales": SCALE_BUCKETS, "fingertips": FINGERTIP_KINDS, "version": CACHE_VERSION}
    key = hashlib.sha1((scene + json.dumps(inputs, sort_keys=True)).encode()).hexdigest()[:12]
    return user_home() / "grasps" / f"{hand.id}-{physics}-{key}.npz"


def load_grasps(hand: Hand, physics: str = "fast", search: GraspSearch = GraspSearch(), threads: int = 2,
                progress: bool = True) -> dict[float, np.ndarray]:
    """The hand's grasp cache, made (and saved) on first use."""
    path = cache_path(hand, physics, search)
    if path.exists():
        try:
            with np.load(path) as f:
                return {s: f[_key(s)] for s in SCALE_BUCKETS}
        except (OSError, KeyError, ValueError) as e:
            raise SimError(f"grasp cache {path} is unreadable ({e}); delete it to rebuild") from None
    grasps, _ = generate_grasps(hand, physics, search, threads, progress)
    save_grasps(grasps, path)
    return grasps


def save_grasps(grasps: dict[float, np.ndarray], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    np.savez(buffer, **{_key(s): g for s, g in grasps.items()})
    write_atomic(path, buffer.getvalue())
    return path


def _key(scale: float) -> str:
    return f"scale_{scale:.2f}"


def touching_bodies(model, data, body: int) -> set[int]:
    """The bodies in contact with ``body`` in ``data`` (after ``mj_forward``)."""
    touching = set()
    for c in range(data.ncon):
        b1, b2 = model.geom_bodyid[data.contact.geom1[c]], model.geom_bodyid[data.contact.geom2[c]]
        if body in (b1, b2):
            touching.add(b2 if b1 == body else b1)
    return touching


def generate_grasps(hand: Hand, physics: str = "fast", search: GraspSearch = GraspSearch(), threads: int = 2,
                    progress: bool = True) -> tuple[dict[float, np.ndarray], dict]:
    """Search grasps for every scale bucket; returns ({scale: (k, dof + 7) [q, cube xyz, cube quat wxyz]}, stats)."""
    t0 = time.perf_counter()
    model = build_scene(hand, physics).compile()
    n = search.attempts * len(SCALE_BUCKETS)
    sim = BatchSim(model, n, hand.joint_names, threads)
    rng = np.random.default_rng(search.seed)
    scales = np.array([SCALE_BUCKETS[i % len(SCALE_BUCKETS)] for i in range(n)])
    for i, s in enumerate(scales):
        sim.set_cube(i, s, CUBE_MASS, 1.0, np.zeros(3))

    m = model
    rest = sim.cube_rest.copy()
    q0 = np.clip(hand.grasp_pose + rng.uniform(-search.noise, search.noise, (n, hand.dof)), hand.lower, hand.upper)
    yaw = rng.uniform(-np.pi / 4, np.pi / 4, n)
    cube_pos = np.tile(rest, (n, 1))
    cube_pos[:, 2] += CUBE_SIZE / 2 * (scales - 1)  # bigger cubes start higher, resting on the palm
    cube_quat = np.stack([np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)], axis=1)
    sim.set_grasps(np.arange(n), np.concatenate([q0, cube_pos, cube_quat], axis=1))

    # Deviation from GET-Zero (measured): holding the targets at the sampled pose leaves most fingertips
    # a hair off the cube (hand 139: 10% kept); closing the flexion joints a little further while the
    # grasp settles puts them on it (40-65%). Episodes then start with the targets at the settled angles.
    targets = np.clip(q0 + search.closure * hand.flexion_mask, hand.lower, hand.upper)
    substeps = PHYSICS[physics].substeps
    diverged = np.zeros(n, dtype=bool)
    try:
        for _ in tqdm(range(search.hold_steps), desc=f"grasps {hand.id}", unit="step",
                      disable=None if progress else True, leave=False):
            diverged |= sim.step(targets, None, substeps)
        alive = ~diverged & (sim.state[:, sim.cube_pos_index[2]] > cube_pos[:, 2] - search.max_sink)

        fingertips = {m.body(link.name).id for link in hand.links if link.kind in FINGERTIP_KINDS}
        need = min(search.min_fingertips, len(fingertips))
        cube_body = m.body("cube").id
        for i in np.flatnonzero(alive):
            data = sim.forward(i)
            diverged[i] = data.warning.number.any()
            alive[i] = not diverged[i] and len(touching_bodies(m, data, cube_body) & fingertips) >= need
        rows = sim.grasp_rows()
    finally:
        sim.close()
    if diverged.any():
        raise SimError(f"hand {hand.id}: MuJoCo went unstable in {int(diverged.sum())} of {n} grasp-search "
                       f"attempts ({physics} physics: a MuJoCo warning, a non-finite state or |qvel| > {MAX_QVEL:g}), "
                       "so it gets no grasp cache; check its description's joint origins, axes and limits")

    # Fingers closed onto a joint limit sit a few mrad past it (soft limits): store them at the limit.
    rows[:, : hand.dof] = np.clip(rows[:, : hand.dof], hand.lower, hand.upper)
    grasps = {s: rows[alive & (scales == s)] for s in SCALE_BUCKETS}
    empty = [s for s, g in grasps.items() if len(g) == 0]
    if empty:
        raise SimError(f"hand {hand.id}: no stable grasp found for cube scale {empty[0]} in {search.attempts} "
                       f"attempts (canonical pose + U(±{search.noise}) rad, >= {need} fingertips on the cube)")
    stats = {"hand": hand.id, "physics": physics, "attempts_per_scale": search.attempts,
             "kept": {f"{s:.2f}": len(g) for s, g in grasps.items()}, "seconds": round(time.perf_counter() - t0, 2)}
    return grasps, stats
