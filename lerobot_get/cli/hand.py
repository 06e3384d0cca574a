"""``lerobot-get hand``: the LEAP hand family (list, show, fk, export, render, add, sweep) and a real hand's check."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from lerobot_get.cli.common import hand_ids
from lerobot_get.errors import RobotError
from lerobot_get.files import write_atomic
from lerobot_get.hands import HandError, all_ids, get_hand, split_ids


def _summary(hand_id: str) -> dict:
    from lerobot_get.hands.family import describe, hand_split

    hand = get_hand(hand_id)
    return {
        "id": hand.id,
        "split": hand_split(hand.id) if hand.id.isdigit() else None,
        "dof": hand.dof,
        "fingers": hand.fingers,
        "extended_links": hand.extended_links,
        "description": describe(hand.id) if hand.id.isdigit() else hand.description,
    }


def cmd_list(args) -> None:
    from lerobot_get.hands.family import N_GRAPH_VARIANTS
    from lerobot_get.hands.user import user_hand_names

    rows = [_summary(i) for i in (split_ids(args.split) if args.split else all_ids())]
    if not args.split:
        for name in user_hand_names():
            try:
                rows.append(_summary(name))
            except HandError as e:  # one bad user hand must not hide the others
                print(f"lerobot-get: warning: skipped user hand {name!r}: {e}", file=sys.stderr)
    if args.json:
        print(json.dumps(rows))
        return
    print(f"{'id':>8}  {'split':<13} {'dof':>3}  I T M R  extended links")
    for r in rows:
        f = r["fingers"]
        print(f"{r['id']:>8}  {r['split'] or '-':<13} {r['dof']:>3}  {f['index']} {f['thumb']} {f['middle']} "
              f"{f['ring']}  {', '.join(r['extended_links']) or '-'}")
    family = [r for r in rows if r["id"].isdigit()]
    graph = sum(int(r["id"]) <= N_GRAPH_VARIANTS for r in family)
    print(f"{len(rows)} hands: {graph} graph variants, {len(family) - graph} link-length variants, "
          f"{len(rows) - len(family)} user hands")


def show_record(hand) -> dict:
    from lerobot_get.hands.graph import embodiment_graph

    graph = embodiment_graph(hand)
    return {
        "id": hand.id,
        "joints": [{"name": j.name, "parent": hand.parent_joint(j.name)} | j.to_dict() for j in hand.joints],
        "spd": graph.spd.tolist(),
        "parent_distance": graph.parent_distance.tolist(),
        "child_distance": graph.child_distance.tolist(),
        "dfs_order": list(hand.dfs_order),
    }


def cmd_show(args) -> None:
    for hand_id in hand_ids(args.ids):
        hand = get_hand(hand_id)
        if args.json:
            print(json.dumps(show_record(hand)))
            continue
        print(f"hand {hand.id}: {hand.dof} joints, {hand.description}")
        for name in hand.dfs_order:
            j = hand.joint(name)
            depth = 0
            parent = hand.parent_joint(name)
            while parent is not None:
                depth, parent = depth + 1, hand.parent_joint(parent)
            print(f"  {'  ' * depth}joint {j.name:>2}: {j.parent_link} -> {j.child_link}  "
                  f"[{j.lower:+.3f}, {j.upper:+.3f}] rad")


def parse_q(hand, text: str | None):
    """--q JSON {joint name: angle in rad} -> angles in the order of hand.joints (missing joints 0)."""
    import numpy as np

    try:
        given = json.loads(text) if text else {}
    except json.JSONDecodeError as e:
        raise HandError(f"--q is not JSON ({e.msg}); expected e.g. '{{\"0\": 0.1}}'") from None
    if not isinstance(given, dict):
        raise HandError("--q must be a JSON object of joint name -> angle (rad)")
    unknown = sorted(set(given) - set(hand.joint_names), key=str)
    if unknown:
        raise HandError(f"--q names joint(s) {', '.join(unknown)} that hand {hand.id} does not have "
                        f"(it has {', '.join(hand.joint_names)})")
    try:
        q = np.array([float(given.get(name, 0.0)) for name in hand.joint_names])
    except (TypeError, ValueError):
        raise HandError("--q values must be numbers (radians)") from None
    if not np.isfinite(q).all():
        raise HandError("--q values must be finite")
    return q


def cmd_fk(args) -> None:
    from lerobot_get.hands.kinematics import joint_positions

    hand = get_hand(args.id)
    q = parse_q(hand, args.q)
    positions = joint_positions(hand, q)
    result = {name: [float(v) for v in positions[i]] for i, name in enumerate(hand.joint_names)}
    if args.json:
        print(json.dumps(result))
    else:
        for name, p in result.items():
            print(f"joint {name:>2}: x {p[0]:+.4f}  y {p[1]:+.4f}  z {p[2]:+.4f}  m")


def cmd_export(args) -> None:
    from tqdm import tqdm

    from lerobot_get.hands.mjcf import mjcf_text
    from lerobot_get.hands.urdf import urdf_text

    ids = hand_ids(args.ids)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write, ext = (urdf_text, "urdf") if args.format == "urdf" else (mjcf_text, "xml")
    for hand_id in tqdm(ids, desc=f"export {args.format}", unit="hand", disable=len(ids) < 10):
        write_atomic(out / f"{hand_id}.{ext}", write(get_hand(hand_id)))
    print(f"wrote {len(ids)} {args.format.upper()} file(s) to {out}")


def cmd_render(args) -> None:
    from lerobot_get.hands.render import render_hand, save_png

    hand = get_hand(args.id)
    if Path(args.out).suffix.lower() != ".png":
        raise HandError(f"--out {args.out}: the picture is a PNG, name it <something>.png")
    if args.width < 16 or args.height < 16:
        raise HandError(f"--width/--height must be at least 16 pixels, got {args.width}x{args.height}")
    q = parse_q(hand, args.q) if args.q else None
    path = save_png(render_hand(hand, q, args.width, args.height), args.out)
    print(f"rendered hand {hand.id} to {path}")


def cmd_add(args) -> None:
    from lerobot_get.hands.user import add_user_hand

    hand, target = add_user_hand(args.file, args.name, args.force)
    print(f"added hand {hand.id!r}: {hand.dof} joints {hand.fingers}, extended {hand.extended_links or 'none'}; "
          f"files in {target}")


def cmd_sweep(args) -> None:
    from lerobot_get.hands.sweep import FK_TOLERANCE_M, HOLD_S, read_reference, sweep

    reference = read_reference(args.reference) if args.reference else None
    summary = sweep(hand_ids(args.ids or ["all"]), args.workers, reference)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{summary['hands']} hands in {summary['sweep_wall_s']:.1f} s: FK within "
              f"{summary['max_fk_err_urdf_m']:.1e} m of yourdfpy and {summary['max_fk_err_mujoco_m']:.1e} m of MuJoCo "
              f"(tolerance {FK_TOLERANCE_M:g} m); deepest contact at the zero pose "
              f"{summary['max_start_penetration_m']:.1e} m; held {HOLD_S:g} s: sag {summary['max_hold_abs_q_rad']:.3f} "
              f"rad, |qvel| {summary['max_hold_abs_qvel_rad_s']:.1e} rad/s, "
              f"{'all finite' if summary['all_finite'] else 'NOT all finite'}")
        if reference is not None:
            print(f"GET-Zero's table: {summary['reference_ids']} hands compared, "
                  f"{len(summary['reference_mismatches'])} differ")
    bad = {**{i: ", ".join(f) for i, f in summary["failures"].items()},
           **{i: "differs from GET-Zero's table in " + ", ".join(f)
              for i, f in summary.get("reference_mismatches", {}).items()}}
    if bad:
        shown = "; ".join(f"{i}: {why}" for i, why in list(bad.items())[:5])
        raise HandError(f"{len(bad)} of {summary['hands']} hands fail the sweep: {shown}"
                        + (f"; and {len(bad) - 5} more" if len(bad) > 5 else ""))


def cmd_hand_check(args) -> None:
    from lerobot_get.robots.motors import check_hand

    hand = get_hand(args.hand)
    try:
        report = check_hand(args.port, hand, args.baudrate)
    except ConnectionError as e:
        raise RobotError(str(e)) from None
    if args.json:
        print(json.dumps(report))
        return
    for m in report["motors"]:
        note = "" if m["expected"] else "  <- not in hand " + hand.id
        print(f"motor {m['id']:2d}: model {m['model_number']}, {m['voltage_v']:.1f} V, {m['temperature_c']} C{note}")
    ok = not (report["missing"] or report["unexpected"] or report["wrong_model"])
    print(f"hand {hand.id} on {args.port}: " + ("all expected motors answer" if ok else
          f"missing {report['missing']}, unexpected {report['unexpected']}, not XC330-M288 {report['wrong_model']}"))



def add_parser(sub) -> None:
    hand = sub.add_parser("hand", help="the LEAP hand family: list, show, fk, export, render, add, sweep")
    hs = hand.add_subparsers(dest="command", required=True)

    p = hs.add_parser("list", help="list hand ids (GET-Zero 001-633 and user hands)")
    p.add_argument("--split", choices=["train", "new_graph", "new_geo", "new_graph_geo"])
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_list)

    p = hs.add_parser("show", help="joints and graph of hands (one JSON object per line with --json)")
    p.add_argument("ids", nargs="+", metavar="ID", help="hand ids or names, or 'all'")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_show)

    p = hs.add_parser("fk", help="joint frame positions in the palm_lower frame (m)")
    p.add_argument("id")
    p.add_argument("--q", help='joint angles as JSON, e.g. \'{"0": 0.1}\' (missing joints are 0)')
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_fk)

    p = hs.add_parser("export", help="write URDF or MJCF files named <id>.urdf / <id>.xml")
    p.add_argument("ids", nargs="+", metavar="ID", help="hand ids or names, or 'all'")
    p.add_argument("--format", choices=["urdf", "mjcf"], required=True)
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_export)

    p = hs.add_parser("render", help="PNG picture of a hand (MuJoCo offscreen)")
    p.add_argument("id")
    p.add_argument("--out", required=True)
    p.add_argument("--q", help="joint angles as JSON (default: open hand)")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.set_defaults(func=cmd_render)

    p = hs.add_parser("add", help="register a user hand from a YAML (removed joints, extended links) "
                                  "or a LEAP-derived URDF")
    p.add_argument("file")
    p.add_argument("--name", help="id for the new hand (default: the YAML's name or the URDF file name)")
    p.add_argument("--force", action="store_true", help="replace an existing user hand of that name")
    p.set_defaults(func=cmd_add)

    p = hs.add_parser("sweep", help="check hands end to end: build, export URDF + MJCF, reload, FK three ways, "
                                    "hold the zero pose; optionally against GET-Zero's embodiment table")
    p.add_argument("ids", nargs="*", metavar="ID", help="hand ids or names, or 'all' (default: all 633)")
    p.add_argument("--reference", metavar="FILE",
                   help="GET-Zero's embodiment table (JSON) to compare joint sets, DFS order and extended links with")
    p.add_argument("--workers", type=int, default=1, help="processes checking hands side by side")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sweep)

    p = hs.add_parser("check", help="broadcast-ping a real hand's motors: missing / unexpected ids, voltages, "
                                    "temperatures")
    p.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0")
    p.add_argument("--hand", default="001", help="the variant the hand is built as (which motors must exist)")
    p.add_argument("--baudrate", type=int, default=4_000_000)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_hand_check)
