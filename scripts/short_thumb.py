"""Why the short-thumb hands learn slowly: their grasp caches and thumb reach, beside their full-thumb twins.

For each hand: how many of the grasp search's attempts survive, and in the kept grasps which
fingertips touch the cube (the thumb's above all: without it the cube rests on the fingers alone),
how far the thumb tip is from the cube's surface, where the cube sits relative to the palm, and how
close the thumb's joints sit to their flexion limits. Then the thumb's reach (forward kinematics
only): thumb joints drawn uniformly within their limits, the other joints at the grasp pose, and the
cells (15 deg of azimuth around the cube x 10 mm of height, palm frame) of the resting cube's
surface that the thumb tip's collision geoms come within 8 mm of from outside. Prints one JSON
object per hand.

    python scripts/short_thumb.py 120 002 123 010 124 006 129 011 221 103 139 021

With ``--grid``, the first hand's grasp cache instead for each 3-joint-thumb pose of a grid over
motors 12, 13 and 15 (the search that chose ``short_thumb_grasp_pose`` in hand_configs/leap_v1.yaml):

    python scripts/short_thumb.py 124 --grid

With ``--pose MOTOR=RAD ...``, every hand's grasp pose takes these angles for these motors (over the
3-joint thumb's own), e.g. the ring stub of hands 142 and 024 (motor 9 alone, the fingertip on the palm):

    python scripts/short_thumb.py 142 024 --pose 9=1.6
"""

from __future__ import annotations

import argparse
import itertools
import json
from dataclasses import replace

import mujoco
import numpy as np

from lerobot_get.hands import get_hand, spec
from lerobot_get.hands.base import base_hand
from lerobot_get.hands.spec import Hand
from lerobot_get.sim.batch import BatchSim
from lerobot_get.sim.grasps import FINGERTIP_KINDS, GraspSearch, generate_grasps, touching_bodies
from lerobot_get.sim.scene import CUBE_SIZE, build_scene
from lerobot_get.sim.task import SCALE_BUCKETS

THUMB = ("12", "13", "14", "15")


def grasp_report(hand: Hand, physics: str = "fast", search: GraspSearch = GraspSearch()) -> dict:
    grasps, stats = generate_grasps(hand, physics, search, threads=1, progress=False)
    model = build_scene(hand, physics).compile()
    rows = np.concatenate([grasps[s] for s in SCALE_BUCKETS])
    scales = np.concatenate([[s] * len(grasps[s]) for s in SCALE_BUCKETS])
    sim = BatchSim(model, len(rows), hand.joint_names, threads=1)
    for i, s in enumerate(scales):
        sim.set_cube(i, s, 0.05, 1.0, np.zeros(3))
    sim.set_grasps(np.arange(len(rows)), rows)
    tips = {link.name: model.body(link.name).id for link in hand.links if link.kind in FINGERTIP_KINDS}
    thumb = next(name for name, link in ((lk.name, lk) for lk in hand.links) if link.kind == "thumb_fingertip")
    cube = model.body("cube").id
    palm = model.body(hand.base_link).id
    touching = {name: 0 for name in tips}
    tips_on_cube, thumb_gap, cube_above_palm = [], [], []
    for i in range(len(rows)):
        data = sim.forward(i)
        bodies = touching_bodies(model, data, cube)
        for name, body in tips.items():
            touching[name] += body in bodies
        tips_on_cube.append(sum(body in bodies for body in tips.values()))
        # thumb tip body origin to the cube's surface along the line to its centre (approximate: cube as a sphere
        # of its half edge), so a negative gap means the tip's origin is inside that sphere
        gap = np.linalg.norm(data.xpos[tips[thumb]] - data.xpos[cube]) - CUBE_SIZE / 2 * scales[i]
        thumb_gap.append(gap)
        cube_above_palm.append(float((data.xpos[cube] - data.xpos[palm]) @ data.xmat[palm].reshape(3, 3)[:, 2]))
    sim.close()
    n = len(rows)
    headroom = {j: round(float(np.median(hand.upper[k] - rows[:, k])), 3)
                for k, j in enumerate(hand.joint_names) if j in THUMB}
    return {"hand": hand.id, "fingers": hand.fingers, "dof": hand.dof,
            "kept": int(n), "attempts": search.attempts * len(SCALE_BUCKETS),
            "thumb_touches": round(touching[thumb] / n, 3),
            "touch_rate": {name: round(v / n, 3) for name, v in touching.items()},
            "fingertips_on_cube_mean": round(float(np.mean(tips_on_cube)), 2),
            "thumb_tip_gap_mm_median": round(1000 * float(np.median(thumb_gap)), 1),
            "cube_palm_normal_mm_median": round(1000 * float(np.median(cube_above_palm)), 1),
            "thumb_flexion_headroom_rad_median": headroom,
            "pose": {j: round(float(v), 3) for j, v in zip(hand.joint_names, hand.grasp_pose)}}


def thumb_reach(hand: Hand, samples: int = 20000, band: float = 0.008, seed: int = 0) -> dict:
    model = build_scene(hand, "fast").compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    palm = model.body(hand.base_link).id
    rot, origin = data.xmat[palm].reshape(3, 3).copy(), data.xpos[palm].copy()
    cube = (data.xpos[model.body("cube").id] - origin) @ rot
    tip = model.body(next(lk.name for lk in hand.links if lk.kind == "thumb_fingertip")).id
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == tip]
    thumb = [k for k, j in enumerate(hand.joint_names) if j in THUMB]
    qpos_index = [model.jnt_qposadr[model.joint(j).id] for j in hand.joint_names]
    rng = np.random.default_rng(seed)
    q = hand.grasp_pose.copy()
    points = []
    for _ in range(samples):
        q[thumb] = rng.uniform(hand.lower[thumb], hand.upper[thumb])
        data.qpos[qpos_index] = q
        mujoco.mj_kinematics(model, data)
        points.append((data.geom_xpos[geoms] - origin) @ rot - cube)
    rel = np.concatenate(points)
    excess = np.abs(rel) - CUBE_SIZE / 2  # signed distance to the cube (a box)
    sdf = np.linalg.norm(np.maximum(excess, 0), axis=1) + np.minimum(excess.max(axis=1), 0)
    near = (sdf >= 0) & (sdf < band)
    azimuth = np.degrees(np.arctan2(rel[near, 1], rel[near, 0]))
    cells = {(int((a + 180) // 15), int(np.floor(z / 0.01))) for a, z in zip(azimuth, rel[near, 2])}
    return {"hand": hand.id, "thumb_joints": [hand.joint_names[k] for k in thumb], "samples": samples,
            "surface_cells_reached": len(cells),
            "height_span_mm": [round(1000 * float(rel[near, 2].min()), 1), round(1000 * float(rel[near, 2].max()), 1)]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("hands", nargs="+")
    parser.add_argument("--physics", default="fast")
    parser.add_argument("--grid", action="store_true", help="grid over the 3-joint thumb's grasp pose")
    parser.add_argument("--pose", nargs="+", default=[], metavar="MOTOR=RAD",
                        help="grasp-pose angles that replace the base description's for these motors")
    args = parser.parse_args()
    if args.pose:
        base = base_hand()
        try:
            angles = {motor: float(rad) for motor, rad in (item.split("=") for item in args.pose)}
        except ValueError:
            raise SystemExit(f"--pose {' '.join(args.pose)}: each item must be MOTOR=RAD, e.g. 9=0.9") from None
        unknown = sorted(set(angles) - set(base.grasp_pose))
        if unknown:
            raise SystemExit(f"--pose: no motor {', '.join(unknown)} in the base hand (motors are 0..15)")
        thumb = {m: a for m, a in base.short_thumb_grasp_pose.items() if m not in angles}
        use_base(replace(base, grasp_pose=base.grasp_pose | angles, short_thumb_grasp_pose=thumb))
    if args.grid:
        pose_grid(args.hands[0], args.physics)
        return
    for hand_id in args.hands:
        hand = get_hand(hand_id)
        print(json.dumps(grasp_report(hand, args.physics) | thumb_reach(hand)), flush=True)


def use_base(posed) -> None:
    """Every Hand reads its grasp pose from the base description: from now on it reads ``posed``."""
    spec.base_hand = lambda: posed


def pose_grid(hand_id: str, physics: str) -> None:
    """One JSON line of grasp statistics per short-thumb pose (motors 12, 13, 15; rad) on ``hand_id``."""
    hand, base = get_hand(hand_id), base_hand()
    if not hand.has_short_thumb:
        raise SystemExit(f"hand {hand_id} has the whole thumb: --grid varies the 3-joint thumb's pose")
    keys = ("kept", "thumb_touches", "fingertips_on_cube_mean", "thumb_flexion_headroom_rad_median",
            "cube_palm_normal_mm_median", "thumb_tip_gap_mm_median")
    for pose in itertools.product([0.057, 0.6, 1.1, 1.57], [0.6, 1.073, 1.57], [0.8, 1.1, 1.35, 1.5]):
        use_base(replace(base, short_thumb_grasp_pose=dict(zip(("12", "13", "15"), pose))))
        report = grasp_report(hand, physics)
        print(json.dumps({"pose_12_13_15": list(pose)} | {k: report[k] for k in keys}), flush=True)


if __name__ == "__main__":
    main()
