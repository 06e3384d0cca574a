"""``lerobot-get expert``: per-hand PPO experts (train, farm, plot, list)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from lerobot_get.cli.common import add_ray_argument, config_errors, hand_ids
from lerobot_get.errors import ExpertError
from lerobot_get.files import writer_lock
from lerobot_get.hands import get_hand
from lerobot_get.paths import SHIPPED_EXPERTS


def _expert_config(args):
    """The flags of a training: the run's own here (--seed, --iterations, --minutes), the config's
    (--envs, --threads) checked by ExpertConfig itself, --reward-scale by ``scaled_reward``."""
    from lerobot_get.experts.config import COUNTS_RULE, SEED_RULE, ExpertConfig, scaled_reward

    seed = getattr(args, "seed", 0)  # farm has --seeds, all >= 0
    if seed < 0:
        raise ExpertError(f"{SEED_RULE}, got seed {seed}")
    if args.iterations < 1 or (args.minutes is not None and args.minutes <= 0):
        raise ExpertError(f"{COUNTS_RULE}, got iterations {args.iterations}, minutes {args.minutes}")
    with config_errors():
        config = ExpertConfig(num_envs=args.envs, threads=args.threads)
    return scaled_reward(config, _reward_scales(args.reward_scale or []))


def _reward_scales(items: list[str]) -> dict[str, float]:
    """``--reward-scale TERM=FACTOR`` flags as ``{term: factor}``; a malformed or repeated one is refused."""
    scales = {}
    for item in items:
        term, _, factor = item.partition("=")
        try:
            value = float(factor)
        except ValueError:
            raise ExpertError(f"--reward-scale {item!r}: want TERM=FACTOR, e.g. drop=3") from None
        if term in scales:
            raise ExpertError(f"--reward-scale names {term} twice; give each term once")
        scales[term] = value
    return scales


def _stop_at(args) -> float | None:
    if args.stop_at is not None and not args.stop_at > 0:
        raise ExpertError(f"--stop-at must be > 0 deg/s, got {args.stop_at}")
    return args.stop_at


def cmd_expert_train(args) -> None:
    from lerobot_get.experts.farm import replace_expert_folder
    from lerobot_get.experts.policy import resolve_expert
    from lerobot_get.experts.train import BAR, train_expert
    from lerobot_get.experts.warm_start import nearest_expert

    hand = get_hand(args.hand)
    config = _expert_config(args)
    stop_at = _stop_at(args)
    out = Path(args.out or f"outputs/experts/{hand.id}/seed{args.seed}")
    warm_start = None
    if args.warm_start == "nearest":
        warm_start = nearest_expert(hand)[1]
    elif args.warm_start is not None:
        warm_start = resolve_expert(args.warm_start)
    try:
        with writer_lock(out):  # two trainings in one run folder would overwrite each other's checkpoints
            manifest = train_expert(hand, out, seed=args.seed, iterations=args.iterations, minutes=args.minutes,
                                    resume=args.resume, config=config, progress=not args.json, warm_start=warm_start,
                                    stop_at=stop_at)
    except (FileExistsError, FileNotFoundError) as e:
        raise ExpertError(str(e)) from None
    shipped = None
    if args.ship and manifest["passes"]:  # as the farm ships: only an expert that meets the bar
        shipped = Path(args.ship) / hand.id
        replace_expert_folder(shipped, out / "policy.pt", manifest)
    if args.json:
        report = {k: v for k, v in manifest.items() if k != "config"}
        print(json.dumps(report | ({"shipped": shipped and str(shipped)} if args.ship else {})))
        return
    score = manifest["score"]
    ship = "" if not args.ship else f"; shipped to {shipped}" if shipped else "; not shipped"
    print(f"expert {hand.id} seed {args.seed}: {score['deg_per_s']:.2f} deg/s, {score['drops_per_min']:.2f} drops/min "
          f"after {manifest['env_steps'] / 1e6:.1f}M steps in {manifest['wall_time_s'] / 60:.1f} min "
          f"({'passes' if manifest['passes'] else 'below'} the bar: {BAR}); {out / 'policy.pt'}{ship}")


def cmd_expert_farm(args) -> None:
    from lerobot_get.experts.farm import farm, parse_shard
    from lerobot_get.experts.train import BAR

    shard = parse_shard(args.shard)
    if args.seeds < 1:
        raise ExpertError(f"--seeds must be >= 1, got {args.seeds}")
    if args.screen is not None and args.screen < 1:
        raise ExpertError(f"--screen must be >= 1 iteration, got {args.screen}")
    config = _expert_config(args)
    summaries = farm(hand_ids(args.hands), args.out, seeds=args.seeds, shard=shard, iterations=args.iterations,
                     minutes=args.minutes, config=config, progress=not args.json, ship=args.ship, screen=args.screen,
                     warm_start=args.warm_start, stop_at=_stop_at(args), ray=args.ray)
    if args.json:
        print(json.dumps(summaries))
        return
    for s in summaries:
        print(f"hand {s['hand']}: best seed {s['best_seed']} {s['deg_per_s']:.2f} deg/s "
              f"({'passes' if s['passes'] else 'FAILS'} the bar: {BAR}); seeds {s['seeds']}")


def cmd_expert_plot(args) -> None:
    from lerobot_get.experts.plot import plot_curves

    if Path(args.out).suffix.lower() != ".png":
        raise ExpertError(f"--out must name a .png file, got {args.out!r}")
    print(f"wrote {plot_curves([Path(r) for r in args.runs], Path(args.out))}")


def cmd_expert_list(args) -> None:
    from lerobot_get.experts.policy import list_experts

    rows = list_experts(Path(args.root))
    if args.json:
        for row in rows:
            print(json.dumps(row))
        return
    print("| hand | fingers (index, thumb, middle, ring joints) | deg/s | drops/min | strict deg/s "
          "| env steps (M) | wall time (min) | steps to 12 deg/s (M) | warm start from |")
    print("|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        fingers = get_hand(row["hand"]).fingers
        strict = "–" if row["strict_deg_per_s"] is None else f"{row['strict_deg_per_s']:.2f}"
        to_bar = "–" if row["steps_to_bar"] is None else f"{row['steps_to_bar'] / 1e6:.2f}"
        print(f"| {row['hand']} | {fingers['index']} {fingers['thumb']} {fingers['middle']} {fingers['ring']} "
              f"| {row['deg_per_s']:.2f} | {row['drops_per_min']:.2f} | {strict} | {row['env_steps'] / 1e6:.1f} "
              f"| {row['wall_time_s'] / 60:.1f} | {to_bar} | {row['warm_start'] or 'scratch'} |")


def add_parser(sub) -> None:
    expert = sub.add_parser("expert", help="per-hand PPO experts (rsl-rl): train one, or farm many")
    es = expert.add_subparsers(dest="command", required=True)
    training = argparse.ArgumentParser(add_help=False)  # options shared by train and farm
    training.add_argument("--iterations", type=int, default=700,
                          help="PPO iterations of 512 envs x 24 steps (700 = 8.6M steps, ~45 min for hand 001 here)")
    training.add_argument("--minutes", type=float, help="stop after this much training wall time")
    training.add_argument("--envs", type=int, default=512)
    training.add_argument("--threads", type=int, default=2)
    training.add_argument("--stop-at", type=float, metavar="DEG_S",
                          help="stop at the first quick evaluation with >= DEG_S deg/s and <= 2 drops/min")
    training.add_argument("--reward-scale", action="append", metavar="TERM=FACTOR",
                          help="multiply a reward term (drop, pose, torque, cube_linvel, yaw_rate) or bound "
                               "(yaw_rate_clip, cube_linvel_cap) by FACTOR; repeatable (e.g. drop=3)")
    training.add_argument("--json", action="store_true")

    p = es.add_parser("train", parents=[training], help="train one expert")
    p.add_argument("--hand", required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="run folder (default outputs/experts/<hand>/seed<seed>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    p.add_argument("--ship", help="if the expert meets the bar, copy its policy.pt + manifest.json to SHIP/<hand>/ "
                                  "(e.g. checkpoints/experts), as the farm does")
    p.add_argument("--warm-start", metavar="EXPERT",
                   help="begin from a shipped expert's actor, weights mapped by motor id: 'nearest' (by graph), "
                        "expert:ID, or a policy.pt path (one of --hand's own runs, checkpoint.pt beside it, "
                        "goes on whole: actor, std, critic, optimiser)")
    p.set_defaults(func=cmd_expert_train, on_interrupt=lambda a: (
        f"`expert train --resume` with --out {a.out or f'outputs/experts/{a.hand}/seed{a.seed}'} continues from its "
        "last checkpoint (checkpoint.pt), if it has one"))

    p = es.add_parser("farm", parents=[training], help="train many hands x seeds, keep the best seed per hand")
    p.add_argument("--hands", nargs="+", required=True, metavar="ID")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--shard", default="0/1", help="i/n: this worker takes every n-th hand from the i-th")
    p.add_argument("--screen", type=int, metavar="K",
                   help="train every seed K iterations first, then only the best seed on to --iterations")
    p.add_argument("--out", default="outputs/experts")
    p.add_argument("--warm-start", action=argparse.BooleanOptionalAction, default=False,
                   help="begin each hand from the nearest shipped expert by graph (under --ship if given)")
    p.add_argument("--ship", help="also copy each hand's best policy.pt + manifest.json to SHIP/<hand>/ "
                                  "(e.g. checkpoints/experts)")
    add_ray_argument(p)
    p.set_defaults(func=cmd_expert_farm)

    p = es.add_parser("plot", help="learning curves of runs (deg/s vs wall time and env steps) as a PNG")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folders (with manifest.json or progress.json)")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_expert_plot)

    p = es.add_parser("list", help="the shipped experts' table (hand, fingers, deg/s, drops/min, strict deg/s, "
                                    "env steps, wall time, steps to the bar, warm start)")
    p.add_argument("--root", default=str(SHIPPED_EXPERTS),
                   help="folder of <hand>/manifest.json (default: the shipped experts)")
    p.add_argument("--json", action="store_true", help="one JSON object per expert per line")
    p.set_defaults(func=cmd_expert_list)
