"""Check hands end to end (``lerobot-get hand sweep``): build each, export its URDF and MJCF, reload both,
compare our forward kinematics with yourdfpy's on the URDF and MuJoCo's on the MJCF, hold the zero pose
under gravity, and (given GET-Zero's embodiment table) compare joint sets, DFS order and extended links.

Run it after editing ``hand_configs/``: a hand that fails any check is named with the check it failed
(docs/hands.md, "Checks and figures").
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import mujoco
import numpy as np
import yourdfpy

from lerobot_get.errors import HandError
from lerobot_get.hands.codes import hand_code
from lerobot_get.hands.kinematics import joint_positions
from lerobot_get.hands.mjcf import TIMESTEP, mjcf_text
from lerobot_get.hands.registry import get_hand
from lerobot_get.hands.urdf import load_urdf, urdf_text

FK_SAMPLES = 4  # random joint configurations per hand, uniform within its limits
FK_TOLERANCE_M = 1e-6  # the exported MJCF rounds joint origins to ~1e-8 m; the URDF agrees to float precision
HOLD_S = 2.0  # s held by PD at the zero pose under gravity
STILL_RAD_S = 1e-3  # |joint velocity| at the end of the hold below which the hand is still
PENETRATION_M = 1e-4  # parts overlapping deeper than this at the zero pose start interpenetrating


def check_hand_files(hand_id: str) -> dict:
    """One hand's checks, measured (the verdict is :func:`failures`).

    Args:
        hand_id: a GET-Zero id (``"139"``) or a user hand's name.

    Returns:
        ``id``, ``dof``, ``joints`` (names by motor id), ``dfs_order``, ``extended_links`` (sorted link
        names); ``generate_s`` (s to build the hand and write both files); ``fk_err_urdf_m`` and
        ``fk_err_mujoco_m`` (largest |difference| in m of any joint frame's position in the palm frame,
        over ``FK_SAMPLES`` configurations); ``start_penetration_m`` (deepest contact at the zero pose, m,
        0 if none); ``hold_abs_q_rad`` and ``hold_abs_qvel_rad_s`` (largest |joint angle| and |joint
        velocity| after ``HOLD_S`` s of PD at the zero pose: the gravity sag and how still it is);
        ``finite`` (the held state has no NaN or inf).
    """
    start = time.perf_counter()
    hand = get_hand(hand_id)
    urdf, mjcf = urdf_text(hand), mjcf_text(hand)
    generate_s = time.perf_counter() - start

    q = np.random.default_rng(hand_code(hand.id)).uniform(hand.lower, hand.upper, size=(FK_SAMPLES, hand.dof))
    ours = joint_positions(hand, q)  # (samples, dof, 3), m
    robot = yourdfpy.URDF(robot=load_urdf(urdf).robot, build_scene_graph=True, load_meshes=False)
    model = mujoco.MjModel.from_xml_string(mjcf)
    data = mujoco.MjData(model)
    palm = model.body(hand.base_link).id
    qpos = [model.joint(name).qposadr[0] for name in hand.joint_names]
    err_urdf = err_mujoco = 0.0
    for angles, expected in zip(q, ours):
        robot.update_cfg(dict(zip(hand.joint_names, angles)))
        via_urdf = np.array([robot.get_transform(j.child_link, hand.base_link)[:3, 3] for j in hand.joints])
        data.qpos[qpos] = angles
        mujoco.mj_kinematics(model, data)
        rot = data.xmat[palm].reshape(3, 3)
        via_mujoco = np.array([rot.T @ (data.xpos[model.body(j.child_link).id] - data.xpos[palm])
                               for j in hand.joints])
        err_urdf = max(err_urdf, float(np.abs(via_urdf - expected).max()))
        err_mujoco = max(err_mujoco, float(np.abs(via_mujoco - expected).max()))

    mujoco.mj_resetData(model, data)  # zero pose, PD targets 0
    mujoco.mj_forward(model, data)
    penetration = float(-data.contact.dist[: data.ncon].min()) if data.ncon else 0.0
    for _ in range(round(HOLD_S / TIMESTEP)):
        mujoco.mj_step(model, data)
    return {
        "id": hand.id, "dof": hand.dof, "joints": hand.joint_names, "dfs_order": list(hand.dfs_order),
        "extended_links": sorted(hand.extended_links), "generate_s": generate_s,
        "fk_err_urdf_m": err_urdf, "fk_err_mujoco_m": err_mujoco, "start_penetration_m": max(penetration, 0.0),
        "hold_abs_q_rad": float(np.abs(data.qpos).max()),
        "hold_abs_qvel_rad_s": float(np.abs(data.qvel).max()),
        "finite": bool(np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()),
    }


def failures(row: dict) -> list[str]:
    """The checks one hand fails.

    Args:
        row: a :func:`check_hand_files` result.

    Returns:
        One short phrase per failed check (empty when the hand passes them all).
    """
    failed = [] if row["finite"] else ["not finite while held"]
    failed += [f"FK vs {name} off by {row[key]:.1e} m" for name, key in (("yourdfpy", "fk_err_urdf_m"),
                                                                        ("MuJoCo", "fk_err_mujoco_m"))
               if not row[key] <= FK_TOLERANCE_M]
    if not row["start_penetration_m"] <= PENETRATION_M:
        failed.append(f"parts interpenetrate {row['start_penetration_m']:.1e} m at the zero pose")
    if row["finite"] and not row["hold_abs_qvel_rad_s"] <= STILL_RAD_S:
        failed.append(f"not still after {HOLD_S:g} s held ({row['hold_abs_qvel_rad_s']:.1e} rad/s)")
    return failed


def read_reference(path: str | Path) -> dict[str, dict]:
    """GET-Zero's embodiment table (``getzero_embodiments.json``: ``{"embodiments": {id: {...}}}``).

    Args:
        path: the table's JSON file.

    Returns:
        ``{id: {"joints", "dfs_order", "extended_links", ...}}``, ids zero-padded (``"001"``).

    Raises:
        HandError: the file cannot be read or holds no ``embodiments`` table (one line).
    """
    try:
        table = json.loads(Path(path).read_text())["embodiments"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise HandError(f"--reference {path}: not GET-Zero's embodiment table "
                        f"(a JSON object with 'embodiments'): {type(e).__name__}: {e}") from None
    if not isinstance(table, dict):
        raise HandError(f"--reference {path}: 'embodiments' must map ids to embodiments")
    return table


def reference_mismatch(row: dict, embodiment: dict) -> list[str]:
    """What differs between one hand and its entry in GET-Zero's table.

    Args:
        row: a :func:`check_hand_files` result.
        embodiment: the table's entry for the same id (``joints``, ``dfs_order``, ``extended_links``).

    Returns:
        The names of the fields that differ (joint sets compared as sets, DFS order as a sequence,
        extended links as sorted lists).
    """
    try:
        differ = {"joints": set(row["joints"]) != set(embodiment["joints"]),
                  "dfs_order": row["dfs_order"] != list(embodiment["dfs_order"]),
                  "extended_links": row["extended_links"] != sorted(embodiment["extended_links"])}
    except (KeyError, TypeError):
        return ["entry unreadable"]
    return [name for name, bad in differ.items() if bad]


def sweep(hand_ids: list[str], workers: int = 1, reference: dict[str, dict] | None = None) -> dict:
    """Check every hand of ``hand_ids`` (:func:`check_hand_files`) and sum the results up.

    Args:
        hand_ids: GET-Zero ids or user hand names, each once (at least one).
        workers: processes that check hands side by side (1: in this process).
        reference: GET-Zero's table (:func:`read_reference`); hands it lacks (user hands) are not compared.

    Returns:
        ``hands`` (count), ``sweep_wall_s``, the largest value of each measure over the hands
        (``max_fk_err_urdf_m``, ``max_fk_err_mujoco_m``, ``max_start_penetration_m``,
        ``max_hold_abs_q_rad``, ``max_hold_abs_qvel_rad_s``), ``generate_s_total``, ``all_finite``,
        ``failures`` (``{id: [failed checks]}``, only hands that fail) and, with ``reference``,
        ``reference_ids`` (hands compared) and ``reference_mismatches`` (``{id: [differing fields]}``).
    """
    if workers < 1 or not hand_ids:
        raise HandError(f"a sweep needs at least one hand and --workers >= 1, got {len(hand_ids)} hands, "
                        f"{workers} workers")
    start = time.perf_counter()
    if workers == 1 or len(hand_ids) == 1:
        rows = [check_hand_files(hand_id) for hand_id in hand_ids]
    else:
        with ProcessPoolExecutor(workers) as pool:
            rows = list(pool.map(check_hand_files, hand_ids, chunksize=max(1, len(hand_ids) // (4 * workers))))
    summary = {"hands": len(rows), "sweep_wall_s": round(time.perf_counter() - start, 1),
               "generate_s_total": round(sum(r["generate_s"] for r in rows), 2)}
    for key in ("fk_err_urdf_m", "fk_err_mujoco_m", "start_penetration_m", "hold_abs_q_rad", "hold_abs_qvel_rad_s"):
        summary[f"max_{key}"] = max(r[key] for r in rows)
    summary["all_finite"] = all(r["finite"] for r in rows)
    summary["failures"] = {r["id"]: failed for r in rows if (failed := failures(r))}
    if reference is not None:
        compared = [r for r in rows if r["id"] in reference]
        summary["reference_ids"] = len(compared)
        summary["reference_mismatches"] = {r["id"]: bad for r in compared
                                           if (bad := reference_mismatch(r, reference[r["id"]]))}
    return summary
