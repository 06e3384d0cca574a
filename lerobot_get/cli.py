"""``lerobot-get``: the package's command line (hands, simulator, experts, demo datasets)."""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path

from lerobot_get.hands import HandError, all_ids, get_hand, split_ids
from lerobot_get.hands.files import write_atomic
from lerobot_get.paths import SHIPPED_EXPERTS


def _hand_ids(ids: list[str]) -> list[str]:
    if ids == ["all"]:
        return all_ids()
    return [get_hand(i).id for i in ids]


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

    ids = split_ids(args.split) if args.split else all_ids() + user_hand_names()
    rows = [_summary(i) for i in ids]
    if args.json:
        print(json.dumps(rows))
        return
    print(f"{'id':>8}  {'split':<13} {'dof':>3}  I T M R  extended links")
    for r in rows:
        f = r["fingers"]
        print(f"{r['id']:>8}  {r['split'] or '-':<13} {r['dof']:>3}  {f['index']} {f['thumb']} {f['middle']} {f['ring']}  {', '.join(r['extended_links']) or '-'}")
    family = [r for r in rows if r["id"].isdigit()]
    graph = sum(int(r["id"]) <= N_GRAPH_VARIANTS for r in family)
    print(f"{len(rows)} hands: {graph} graph variants, {len(family) - graph} link-length variants, {len(rows) - len(family)} user hands")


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
    for hand_id in _hand_ids(args.ids):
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
            print(f"  {'  ' * depth}joint {j.name:>2}: {j.parent_link} -> {j.child_link}  [{j.lower:+.3f}, {j.upper:+.3f}] rad")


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
        raise HandError(f"--q names joint(s) {', '.join(unknown)} that hand {hand.id} does not have (it has {', '.join(hand.joint_names)})")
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

    ids = _hand_ids(args.ids)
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
    print(f"added hand {hand.id!r}: {hand.dof} joints {hand.fingers}, extended {hand.extended_links or 'none'}; files in {target}")


def cmd_bench_sim(args) -> None:
    from lerobot_get.sim.bench import bench_sim

    if min(args.envs) < 1 or args.seconds <= 0:
        raise HandError(f"--envs must be >= 1 and --seconds > 0, got envs {args.envs}, seconds {args.seconds}")
    result = bench_sim(args.hand, envs=tuple(args.envs), seconds=args.seconds, physics=args.physics)
    if args.json:
        print(json.dumps(result))
        return
    print(f"hand {result['hand']} ({result['physics']} physics, cube held, {result['contacts']} contacts): "
          f"raw mj_step {result['raw_steps_per_s']:.0f}/s, {result['substeps']} substeps per control step")
    for run in result["runs"]:
        print(f"  {run['envs']:>5} envs x {run['threads']} thread(s): {run['control_steps_per_s']:>9.0f} control steps/s  ratio {run['ratio']:.2f}")


def cmd_grasps(args) -> None:
    from lerobot_get.sim.grasps import (
        GraspSearch,
        cache_path,
        generate_grasps,
        save_grasps,
    )

    results = []
    for hand_id in _hand_ids(args.ids):
        hand = get_hand(hand_id)
        search = GraspSearch()  # the settings episodes load their caches with
        path = cache_path(hand, args.physics, search)
        if path.exists() and not args.force:
            results.append({"hand": hand.id, "physics": args.physics, "path": str(path), "cached": True})
        else:
            grasps, stats = generate_grasps(hand, args.physics, search, threads=args.threads, progress=not args.json)
            results.append(stats | {"path": str(save_grasps(grasps, path)), "cached": False})
        r = results[-1]
        if not args.json:
            kept = f"kept {r['kept']} of {search.attempts} per cube scale in {r['seconds']} s" if "kept" in r else "already cached"
            print(f"hand {hand.id} ({args.physics}): {kept} -> {r['path']}")
    if args.json:
        print(json.dumps(results))


def _expert_config(args):
    from lerobot_get.experts.train import ExpertConfig

    if getattr(args, "seed", 0) < 0 or args.threads < 1:
        raise HandError(f"--seed must be >= 0 and --threads >= 1, got seed {getattr(args, 'seed', 0)}, threads {args.threads}")
    if args.envs < 1 or args.iterations < 1 or (args.minutes is not None and args.minutes <= 0):
        raise HandError(f"--envs and --iterations must be >= 1 and --minutes > 0, got envs {args.envs}, "
                        f"iterations {args.iterations}, minutes {args.minutes}")
    return ExpertConfig(num_envs=args.envs, threads=args.threads)


def cmd_expert_train(args) -> None:
    from lerobot_get.experts.train import BAR, train_expert

    hand = get_hand(args.hand)
    config = _expert_config(args)
    out = Path(args.out or f"outputs/experts/{hand.id}/seed{args.seed}")
    try:
        manifest = train_expert(hand, out, seed=args.seed, iterations=args.iterations, minutes=args.minutes,
                                resume=args.resume, config=config, progress=not args.json)
    except (FileExistsError, FileNotFoundError) as e:
        raise HandError(str(e)) from None
    if args.json:
        print(json.dumps({k: v for k, v in manifest.items() if k != "config"}))
        return
    score = manifest["score"]
    print(f"expert {hand.id} seed {args.seed}: {score['deg_per_s']:.2f} deg/s, {score['drops_per_min']:.2f} drops/min "
          f"after {manifest['env_steps'] / 1e6:.1f}M steps in {manifest['wall_time_s'] / 60:.1f} min "
          f"({'passes' if manifest['passes'] else 'below'} the bar: {BAR}); {out / 'policy.pt'}")


def cmd_expert_farm(args) -> None:
    from lerobot_get.experts.farm import farm, parse_shard
    from lerobot_get.experts.train import BAR

    shard = parse_shard(args.shard)
    if args.seeds < 1:
        raise HandError(f"--seeds must be >= 1, got {args.seeds}")
    if args.screen is not None and args.screen < 1:
        raise HandError(f"--screen must be >= 1 iteration, got {args.screen}")
    config = _expert_config(args)
    summaries = farm(_hand_ids(args.hands), args.out, seeds=args.seeds, shard=shard, iterations=args.iterations,
                     minutes=args.minutes, config=config, progress=not args.json, ship=args.ship, screen=args.screen)
    if args.json:
        print(json.dumps(summaries))
        return
    for s in summaries:
        print(f"hand {s['hand']}: best seed {s['best_seed']} {s['deg_per_s']:.2f} deg/s "
              f"({'passes' if s['passes'] else 'FAILS'} the bar: {BAR}); seeds {s['seeds']}")


def cmd_eval(args) -> None:
    from lerobot_get.eval.sim_policy import policy_factory
    from lerobot_get.sim.evaluate import evaluate

    if args.envs < 1 or args.steps <= 3 or args.seed < 0 or args.threads < 1:
        raise HandError(f"--envs must be >= 1, --steps > 3, --seed >= 0 and --threads >= 1, got envs {args.envs}, "
                        f"steps {args.steps}, seed {args.seed}, threads {args.threads}")
    hand = get_hand(args.hand)
    if args.gif:
        gif = Path(args.gif)
        if gif.suffix.lower() != ".gif" or gif.is_dir():
            raise HandError(f"--gif must name a .gif file, got {args.gif!r}")
        folder = gif.resolve().parent
        nearest = next(p for p in (folder, *folder.parents) if p.exists())  # made on write if missing
        if not (nearest.is_dir() and os.access(nearest, os.W_OK)):
            raise HandError(f"--gif {args.gif!r}: cannot write to folder {folder}")
    frames = [] if args.gif else None
    result = evaluate(hand, policy_factory(args.policy), envs=args.envs, steps=args.steps, seed=args.seed,
                      physics=args.physics, threads=args.threads, progress=not args.json, frames=frames)
    result["policy"] = args.policy
    if args.gif:
        from lerobot_get.sim.render import save_gif

        result["gif"] = str(save_gif(frames, args.gif))
    if args.json:
        print(json.dumps(result))
        return
    print(f"hand {result['hand']}, policy {args.policy}, {args.physics} physics: {result['deg_per_s']:.2f} deg/s, "
          f"{result['drops_per_min']:.2f} drops/min ({args.envs} envs x {args.steps} steps, seed {args.seed}, "
          f"{result['divergences']} divergences)")


def cmd_expert_plot(args) -> None:
    from lerobot_get.experts.plot import plot_curves

    if Path(args.out).suffix.lower() != ".png":
        raise HandError(f"--out must name a .png file, got {args.out!r}")
    print(f"wrote {plot_curves([Path(r) for r in args.runs], Path(args.out))}")


def cmd_expert_list(args) -> None:
    from lerobot_get.experts.policy import list_experts

    rows = list_experts(Path(args.root))
    if args.json:
        for row in rows:
            print(json.dumps(row))
        return
    print("| hand | fingers (index, thumb, middle, ring joints) | deg/s | drops/min | wall time (min) | env steps (M) |")
    print("|---|---|---|---|---|---|")
    for row in rows:
        fingers = get_hand(row["hand"]).fingers
        print(f"| {row['hand']} | {fingers['index']} {fingers['thumb']} {fingers['middle']} {fingers['ring']} "
              f"| {row['deg_per_s']:.2f} | {row['drops_per_min']:.2f} | {row['wall_time_s'] / 60:.1f} | {row['env_steps'] / 1e6:.1f} |")


def cmd_demos_collect(args) -> None:
    from lerobot_get.datasets.collect import CollectConfig, collect, file_sha256

    config = CollectConfig(hours=args.hours, num_envs=args.envs, seed=args.seed, threads=args.threads,
                           action_noise=args.action_noise)
    hands = [get_hand(i) for i in _hand_ids(args.hands)]
    experts = {}
    for hand in hands:
        path = Path(args.experts) / hand.id / "policy.pt"
        if not path.exists():
            have = sorted(p.parent.name for p in Path(args.experts).glob("*/policy.pt"))
            raise HandError(f"no expert for hand {hand.id}: {path} is missing (experts in {args.experts}: {', '.join(have) or 'none'})")
        experts[hand.id] = path
    actor = actor_id = None
    if args.student:  # DAgger: the student drives, the expert labels
        from lerobot_get.eval.sim_policy import CheckpointPolicy

        weights = Path(args.student) / "model.safetensors"
        if not weights.exists():
            raise HandError(f"--student {args.student}: {weights} is missing (give a LeRobot pretrained_model folder)")
        actor_id = file_sha256(weights)
        actor = lambda task: CheckpointPolicy(task, args.student)  # noqa: E731
    summary = collect(hands, experts, args.out, config, repo_id=args.repo_id, progress=not args.json, actor=actor,
                      actor_id=actor_id)
    if args.json:
        print(json.dumps(summary))
        return
    quality = ", ".join(f"{h} {s['deg_per_s']:.1f} deg/s" for h, s in summary["hands"].items() if "deg_per_s" in s)
    print(f"{summary['root']}: {summary['episodes']} episodes, {summary['frames']} frames ({summary['hours']} h) of "
          f"{len(hands)} hand(s); demos {quality}; simulated in {summary['sim_s']:.0f} s, written in {summary['write_s']:.0f} s "
          f"({summary['frames_per_s_written']} frames/s), {summary['data_bytes_per_frame']} bytes/frame")


def cmd_demos_info(args) -> None:
    from lerobot_get.datasets.embodiments import demo_info, lengths_by_hand
    from lerobot_get.datasets.schema import FEATURES, FPS

    info = demo_info(args.root)
    if args.json:
        print(json.dumps(info))
        return
    frames = lengths_by_hand(info)
    total = sum(sum(n) for n in frames.values())
    print(f"{args.root}: {len(info['episodes'])} episodes, {total} frames ({total / FPS / 3600:.2f} h at {FPS} Hz)")
    for hand, lengths in frames.items():
        print(f"  hand {hand}: {len(lengths)} episodes, {sum(lengths)} frames")
    print("  features: " + ", ".join(f"{k} {f['shape']}" for k, f in FEATURES.items()))


def cmd_demos_merge(args) -> None:
    from lerobot_get.datasets.merge import merge_demos

    info = merge_demos(args.roots, args.out, args.repo_id)
    if args.json:
        print(json.dumps(info))
        return
    print(f"{args.out}: {len(info['episodes'])} episodes of hands {', '.join(info['hands'])}")


def cmd_demos_push(args) -> None:
    from lerobot_get.datasets.merge import push_demos

    push_demos(args.root, args.repo_id, private=args.private)
    print(f"pushed {args.root} to https://huggingface.co/datasets/{args.repo_id}")


def cmd_experiment_fk_only(args) -> None:
    from lerobot_get.eval.fk_only import MODELS, PAPER_MM, fk_only

    if args.seeds < 1 or args.minutes <= 0:
        raise HandError(f"--seeds must be >= 1 and --minutes > 0, got seeds {args.seeds}, minutes {args.minutes}")
    if args.dataset:
        from lerobot_get.datasets.embodiments import check_dataset

        check_dataset(args.dataset)
    table = fk_only(seeds=args.seeds, minutes=args.minutes, preset=args.preset, out=args.out, dataset=args.dataset,
                    progress=not args.json)
    if args.json:
        print(json.dumps(table))
        return
    print(f"FK-only, mean per-joint error on the new_graph hands ({args.seeds} seed(s), {args.minutes} min per model, "
          f"preset {args.preset}); table and plot in {args.out}")
    for name in MODELS:
        row = table[name]
        print(f"  {name:7s} {row['mean_mm']:7.2f} ± {row['std_mm']:.2f} mm   (paper {PAPER_MM[name][0]:.2f} ± {PAPER_MM[name][1]:.2f})")


def _experiment_config(args, **extra):
    from lerobot_get.eval.table1 import ExperimentConfig

    given = {k: getattr(args, k) for k in ("dataset", "out", "rows", "seeds", "split_set", "preset", "steps", "batch_size",
                                           "lr", "envs", "eval_steps", "threads", "hands_per_category")}
    try:  # flags left out take the config's defaults: one place for them
        return ExperimentConfig(**{k: v for k, v in given.items() if v is not None}, **extra)
    except ValueError as e:
        raise HandError(str(e)) from None


def cmd_experiment_table1(args) -> None:
    from lerobot_get.eval.table1 import table1, table_markdown

    table = table1(_experiment_config(args), progress=not args.json)
    if args.json:
        print(json.dumps({k: v for k, v in table.items() if k != "per_hand"}))
        return
    print(table_markdown(table), end="")
    print(f"table1.json (per-hand scores too), table1.md, table1.png in {table['config']['out']}")


def cmd_experiment_dataset_size(args) -> None:
    from lerobot_get.eval.table1 import ZERO_SHOT, dataset_size

    extra = ({"sizes": tuple(args.sizes)} if args.sizes else {}) | ({} if args.rows else {"rows": ("GET", "ET")})
    result = dataset_size(_experiment_config(args, **extra), progress=not args.json)
    if args.json:
        print(json.dumps(result))
        return
    print(f"zero-shot deg/s against train hands (order {' '.join(result['order'])}); "
          f"dataset_size.json and .png in {result['config']['out']}")
    for p in result["points"]:
        print(f"  {p['row']:7s} seed {p['seed']} {p['hands']:3d} hands: "
              + "  ".join(f"{c} {p[c]:6.2f}" for c in ZERO_SHOT))


def cmd_bench_policy(args) -> None:
    import torch

    from lerobot_get.policies.get.bench import bench_policy

    if args.seconds <= 0 or args.batch_size < 1:
        raise HandError(f"--seconds must be > 0 and --batch-size >= 1, got {args.seconds}, {args.batch_size}")
    if args.threads:
        torch.set_num_threads(args.threads)
    result = bench_policy(seconds=args.seconds, batch_size=args.batch_size, dataset=args.dataset)
    if args.json:
        print(json.dumps(result))
        return
    print(f"CPU flags {' '.join(result['cpu_flags'])}; {result['torch_threads']} torch threads; "
          f"matmul 2048^3 fp32 {result['peak_gflops']['fp32']['2048x2048x2048']:.0f}, "
          f"bf16 {result['peak_gflops']['bf16']['2048x2048x2048']:.0f} GFLOP/s")
    for name, row in result["presets"].items():
        print(f"  {name:5s} {row['precision']}: train {row['train_samples_per_s']:.0f} samples/s "
              f"(fp32 {row['train_samples_per_s_fp32']:.0f}, bf16 {row['train_samples_per_s_bf16']:.0f}; reference "
              f"{row['reference_samples_per_s']:.0f}, x{row['speedup_vs_reference']:.2f}), {row['train_gflops']:.0f} GFLOP/s "
              f"= {row.get('fraction_of_peak', 0):.0%} of peak; select_action p50 {row['select_action_ms_p50']:.2f} ms")
    for run in result["end_to_end"]["runs"]:
        print(f"  lerobot-train loop, small, batch {run['batch_size']}: data_s {run['data_s']:.3f}, updt_s {run['updt_s']:.3f} "
              f"({run['data_over_updt']:.2f}x), {run['samples_per_s']:.0f} samples/s = {run['fraction_of_model_only']:.0%} of model-only")


def cmd_hand_check(args) -> None:
    from lerobot_get.robots.motors import check_hand

    hand = get_hand(args.hand)
    try:
        report = check_hand(args.port, hand, args.baudrate)
    except ConnectionError as e:
        raise HandError(str(e)) from None
    if args.json:
        print(json.dumps(report))
        return
    for m in report["motors"]:
        note = "" if m["expected"] else "  <- not in hand " + hand.id
        print(f"motor {m['id']:2d}: model {m['model_number']}, {m['voltage_v']:.1f} V, {m['temperature_c']} C{note}")
    ok = not (report["missing"] or report["unexpected"] or report["wrong_model"])
    print(f"hand {hand.id} on {args.port}: " + ("all expected motors answer" if ok else
          f"missing {report['missing']}, unexpected {report['unexpected']}, not XC330-M288 {report['wrong_model']}"))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="lerobot-get", description="GET-Zero on LEAP hand variants, as a LeRobot plugin.")
    sub = parser.add_subparsers(dest="group", required=True)
    hand = sub.add_parser("hand", help="the LEAP hand family: list, show, fk, export, render, add")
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

    p = hs.add_parser("add", help="register a user hand from a YAML (removed joints, extended links) or a LEAP-derived URDF")
    p.add_argument("file")
    p.add_argument("--name", help="id for the new hand (default: the YAML's name or the URDF file name)")
    p.add_argument("--force", action="store_true", help="replace an existing user hand of that name")
    p.set_defaults(func=cmd_add)

    p = hs.add_parser("check", help="broadcast-ping a real hand's motors: missing / unexpected ids, voltages, temperatures")
    p.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0")
    p.add_argument("--hand", default="001", help="the variant the hand is built as (which motors must exist)")
    p.add_argument("--baudrate", type=int, default=4_000_000)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_hand_check)

    bench = sub.add_parser("bench", help="benchmarks that print JSON")
    bs = bench.add_subparsers(dest="command", required=True)
    p = bs.add_parser("sim", help="batched control steps/s vs the raw single-thread mj_step rate")
    p.add_argument("--hand", default="001")
    p.add_argument("--envs", type=int, nargs="+", default=[1, 64, 256, 1024])
    p.add_argument("--seconds", type=float, default=2.0, help="measuring time per configuration")
    p.add_argument("--physics", choices=["fast", "strict"], default="fast")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench_sim)

    p = bs.add_parser("policy", help="GET training vs matmul peak and a reference, the lerobot-train data path, select_action latency")
    p.add_argument("--seconds", type=float, default=10.0, help="per measurement")
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--threads", type=int, help="torch threads (default: torch's)")
    p.add_argument("--dataset", help="a demo dataset for the end-to-end loop (default: a synthetic one, 20k frames)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench_policy)

    sim = sub.add_parser("sim", help="the cube-rotation simulator: grasp caches")
    ss = sim.add_subparsers(dest="command", required=True)
    p = ss.add_parser("grasps", help="make (or find) the grasp cache episodes start from")
    p.add_argument("ids", nargs="+", metavar="ID", help="hand ids or names, or 'all'")
    p.add_argument("--physics", choices=["fast", "strict"], default="fast")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--force", action="store_true", help="rebuild even if cached")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_grasps)

    expert = sub.add_parser("expert", help="per-hand PPO experts (rsl-rl): train one, or farm many")
    es = expert.add_subparsers(dest="command", required=True)
    training = argparse.ArgumentParser(add_help=False)  # options shared by train and farm
    training.add_argument("--iterations", type=int, default=700,
                          help="PPO iterations of 512 envs x 24 steps (700 = 8.6M steps, ~45 min for hand 001 here)")
    training.add_argument("--minutes", type=float, help="stop after this much training wall time")
    training.add_argument("--envs", type=int, default=512)
    training.add_argument("--threads", type=int, default=2)
    training.add_argument("--json", action="store_true")

    p = es.add_parser("train", parents=[training], help="train one expert")
    p.add_argument("--hand", required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="run folder (default outputs/experts/<hand>/seed<seed>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    p.set_defaults(func=cmd_expert_train)

    p = es.add_parser("farm", parents=[training], help="train many hands x seeds, keep the best seed per hand")
    p.add_argument("--hands", nargs="+", required=True, metavar="ID")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--shard", default="0/1", help="i/n: this worker takes every n-th hand from the i-th")
    p.add_argument("--screen", type=int, metavar="K",
                   help="train every seed K iterations first, then only the best seed on to --iterations")
    p.add_argument("--out", default="outputs/experts")
    p.add_argument("--ship", help="also copy each hand's best policy.pt + manifest.json to SHIP/<hand>/ "
                                  "(e.g. checkpoints/experts)")
    p.set_defaults(func=cmd_expert_farm)

    p = es.add_parser("plot", help="learning curves of runs (deg/s vs wall time and env steps) as a PNG")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folders (with manifest.json or progress.json)")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_expert_plot)

    p = es.add_parser("list", help="the shipped experts' table (hand, fingers, deg/s, drops/min, wall time, steps)")
    p.add_argument("--root", default=str(SHIPPED_EXPERTS), help="folder of <hand>/manifest.json (default: the shipped experts)")
    p.add_argument("--json", action="store_true", help="one JSON object per expert per line")
    p.set_defaults(func=cmd_expert_list)

    demos = sub.add_parser("demos", help="expert demonstrations as LeRobot datasets: collect, info, merge, push")
    ds = demos.add_subparsers(dest="command", required=True)
    p = ds.add_parser("collect", help="roll out each hand's expert into one LeRobot v3.0 dataset (resumable)")
    p.add_argument("--hands", nargs="+", required=True, metavar="ID")
    p.add_argument("--hours", type=float, default=7.0, help="of demonstrations per hand at 20 Hz (GET-Zero: 7)")
    p.add_argument("--out", required=True, help="the dataset folder (must not exist; <out>.parts/ holds work in progress)")
    p.add_argument("--repo-id", help="Hub name for the dataset (default local/<out name>)")
    p.add_argument("--experts", default=str(SHIPPED_EXPERTS), help="folder of <hand>/policy.pt (default: the shipped experts)")
    p.add_argument("--envs", type=int, default=100, help="episodes simulated together")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--student", metavar="CHECKPOINT",
                   help="DAgger: a GET pretrained_model folder drives the hand, the expert labels each frame")
    p.add_argument("--action-noise", type=float, default=0.0,
                   help="std of noise on the executed action; the clean expert action is recorded (DART)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demos_collect)
    p = ds.add_parser("info", help="a demo dataset's hands and each episode's hand and length (checks it too)")
    p.add_argument("root")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demos_info)
    p = ds.add_parser("merge", help="combine demo datasets into one (LeRobot's aggregate), keeping their hands")
    p.add_argument("roots", nargs="+", metavar="ROOT")
    p.add_argument("--out", required=True)
    p.add_argument("--repo-id")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demos_merge)
    p = ds.add_parser("push", help="upload a demo dataset and its card to the Hugging Face Hub")
    p.add_argument("root")
    p.add_argument("--repo-id", required=True)
    p.add_argument("--private", action="store_true")
    p.set_defaults(func=cmd_demos_push)

    experiment = sub.add_parser("experiment", help="the paper's experiments")
    xs = experiment.add_subparsers(dest="command", required=True)
    p = xs.add_parser("fk-only", help="Table 3: GET, ET, ET+DFS learn forward kinematics on train hands, tested on new_graph")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--minutes", type=float, default=6.0, help="training wall time per model and seed")
    p.add_argument("--preset", choices=["small", "paper"], default="small")
    p.add_argument("--dataset", help="a demo dataset: half of each batch from its states of train hands")
    p.add_argument("--out", default="outputs/fk_only", help="runs.json (resumable), table.json, fk_only.png")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_experiment_fk_only)

    runs = argparse.ArgumentParser(add_help=False)  # what table1 and dataset-size share: one budget, one protocol
    runs.add_argument("--dataset", required=True, help="demo dataset of the train hands (lerobot-get demos collect)")
    runs.add_argument("--out", help="runs, per-hand scores and results; resumable (default outputs/table1)")
    runs.add_argument("--seeds", type=int, help="(default 3)")
    runs.add_argument("--split-set", help="a split set of hand_configs/splits.yaml (default cpu_scale)")
    runs.add_argument("--preset", choices=["small", "paper"], help="(default small)")
    runs.add_argument("--steps", type=int, help="lerobot-train steps per run, every row (default 4000)")
    runs.add_argument("--batch-size", type=int, help="(default 64)")
    runs.add_argument("--lr", type=float, help="(default 5e-4)")
    runs.add_argument("--envs", type=int, help="evaluation envs per hand (default 32)")
    runs.add_argument("--eval-steps", type=int, help="evaluation control steps per hand (default 400 = 20 s)")
    runs.add_argument("--threads", type=int, help="(default 2)")
    runs.add_argument("--hands-per-category", type=int, help="score only the first K hands of each category")
    runs.add_argument("--json", action="store_true")
    p = xs.add_parser("table1", parents=[runs], help="Table 1: rows x seeds trained by lerobot-train, scored on "
                                                    "train, new_graph, new_geo, new_graph_geo hands")
    p.add_argument("--rows", nargs="+", help="of ET ET+DFS GET ET+SL ET+PE+SE ET+PE+SL ET+SE+SL (default GET ET ET+DFS)")
    p.set_defaults(func=cmd_experiment_table1)
    p = xs.add_parser("dataset-size", parents=[runs], help="Fig. 5: zero-shot deg/s against the number of train hands")
    p.add_argument("--rows", nargs="+", help="(default GET ET)")
    p.add_argument("--sizes", type=int, nargs="+", help="numbers of train hands, nested sets (default 1 5 10)")
    p.set_defaults(func=cmd_experiment_dataset_size)

    p = sub.add_parser("eval", help="the paper's metric: cube yaw rate (deg/s) and drops/min")
    p.add_argument("--hand", required=True)
    p.add_argument("--policy", required=True, help="zero | gait | expert:ID | path to an expert's policy.pt (or its folder) | "
                                                        "get:CHECKPOINT (a GETPolicy pretrained_model folder)")
    p.add_argument("--envs", type=int, default=100)
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--physics", choices=["fast", "strict"], default="fast")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--gif", help="also write an animated GIF of env 0 (first 10 s)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_eval)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # Importing lerobot.datasets warns at length when torchcodec lacks FFmpeg; our datasets have no video.
    logging.getLogger("lerobot.utils.import_utils").setLevel(logging.ERROR)
    try:
        args.func(args)
    except HandError as e:
        print(f"lerobot-get: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:  # an expert training checkpoints before it raises TrainingPaused
        print(f"lerobot-get: {e or 'interrupted'}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `lerobot-get hand show all --json | head` (before OSError: it is one)
        sys.stderr.close()
    except OSError as e:  # e.g. an --out folder that cannot be written
        print(f"lerobot-get: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
