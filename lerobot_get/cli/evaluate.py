"""``lerobot-get eval``: the paper's metric for one policy on one or more hands (stepped together)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from lerobot_get.errors import ActionError, LerobotGetError
from lerobot_get.hands import get_hand


def cmd_eval(args) -> None:
    from lerobot_get.eval.sim_policy import hands_policy_factory
    from lerobot_get.sim.evaluate import evaluate_many

    if args.envs < 1 or args.steps <= 3 or args.seed < 0 or args.threads < 1:
        raise LerobotGetError(f"--envs must be >= 1, --steps > 3, --seed >= 0 and --threads >= 1, "
                              f"got envs {args.envs}, steps {args.steps}, seed {args.seed}, threads {args.threads}")
    hands = [get_hand(h) for h in args.hands]
    repeated = sorted({h.id for h in hands if [g.id for g in hands].count(h.id) > 1})
    if repeated:
        raise LerobotGetError(f"--hands names hand(s) {', '.join(repeated)} more than once")
    if args.gif:
        gif = Path(args.gif)
        if gif.suffix.lower() != ".gif" or gif.is_dir():
            raise LerobotGetError(f"--gif must name a .gif file, got {args.gif!r}")
        folder = gif.resolve().parent
        nearest = next(p for p in (folder, *folder.parents) if p.exists())  # made on write if missing
        if not (nearest.is_dir() and os.access(nearest, os.W_OK)):
            raise LerobotGetError(f"--gif {args.gif!r}: cannot write to folder {folder}")
    frames = [] if args.gif else None
    try:
        results = evaluate_many(hands, hands_policy_factory(args.policy), envs=args.envs, steps=args.steps,
                                seed=args.seed, physics=args.physics, threads=args.threads, progress=not args.json,
                                frames=frames)
    except ActionError as e:
        raise ActionError(f"--policy {args.policy}: {e}") from None
    for result in results:
        result["policy"] = args.policy
    if args.gif:
        from lerobot_get.sim.render import save_gif

        results[0]["gif"] = str(save_gif(frames, args.gif))
    for result in results:
        if args.json:  # one object per hand and line
            print(json.dumps(result))
            continue
        print(f"hand {result['hand']}, policy {args.policy}, {args.physics} physics: {result['deg_per_s']:.2f} deg/s, "
              f"{result['drops_per_min']:.2f} drops/min ({args.envs} envs x {args.steps} steps, seed {args.seed}, "
              f"{result['divergences']} divergences)")



def add_parser(sub) -> None:
    p = sub.add_parser("eval", help="the paper's metric: cube yaw rate (deg/s) and drops/min")
    p.add_argument("--hands", "--hand", nargs="+", required=True, metavar="ID",
                   help="one or more hands, simulated together (the policy acts for all of them in one call)")
    p.add_argument("--policy", required=True,
                   help="zero | gait | expert:ID | expert: (each hand's own) | path to an expert's policy.pt (or "
                        "its folder) | get:CHECKPOINT (a GETPolicy pretrained_model folder or Hub id)")
    p.add_argument("--envs", type=int, default=100)
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--physics", choices=["fast", "strict"], default="fast")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--gif", help="also write an animated GIF of the first hand's env 0 (first 10 s)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_eval)
