"""``lerobot-get eval``: the paper's metric for one hand and one policy."""

from __future__ import annotations

import json
import os
from pathlib import Path

from lerobot_get.errors import LerobotGetError
from lerobot_get.hands import get_hand


def cmd_eval(args) -> None:
    from lerobot_get.eval.sim_policy import policy_factory
    from lerobot_get.sim.evaluate import evaluate

    if args.envs < 1 or args.steps <= 3 or args.seed < 0 or args.threads < 1:
        raise LerobotGetError(f"--envs must be >= 1, --steps > 3, --seed >= 0 and --threads >= 1, "
                              f"got envs {args.envs}, steps {args.steps}, seed {args.seed}, threads {args.threads}")
    hand = get_hand(args.hand)
    if args.gif:
        gif = Path(args.gif)
        if gif.suffix.lower() != ".gif" or gif.is_dir():
            raise LerobotGetError(f"--gif must name a .gif file, got {args.gif!r}")
        folder = gif.resolve().parent
        nearest = next(p for p in (folder, *folder.parents) if p.exists())  # made on write if missing
        if not (nearest.is_dir() and os.access(nearest, os.W_OK)):
            raise LerobotGetError(f"--gif {args.gif!r}: cannot write to folder {folder}")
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



def add_parser(sub) -> None:
    p = sub.add_parser("eval", help="the paper's metric: cube yaw rate (deg/s) and drops/min")
    p.add_argument("--hand", required=True)
    p.add_argument("--policy", required=True,
                   help="zero | gait | expert:ID | path to an expert's policy.pt (or its folder) | "
                                                        "get:CHECKPOINT (a GETPolicy pretrained_model folder)")
    p.add_argument("--envs", type=int, default=100)
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--physics", choices=["fast", "strict"], default="fast")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--gif", help="also write an animated GIF of env 0 (first 10 s)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_eval)
