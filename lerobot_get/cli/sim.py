"""``lerobot-get sim``: the cube-rotation simulator's grasp caches."""

from __future__ import annotations

import json

from lerobot_get.cli.common import hand_ids
from lerobot_get.hands import get_hand


def cmd_grasps(args) -> None:
    from lerobot_get.sim.grasps import (
        GraspSearch,
        cache_path,
        generate_grasps,
        save_grasps,
    )

    results = []
    for hand_id in hand_ids(args.ids):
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
            kept = (f"kept {r['kept']} of {search.attempts} per cube scale in {r['seconds']} s" if "kept" in r
                    else "already cached")
            print(f"hand {hand.id} ({args.physics}): {kept} -> {r['path']}")
    if args.json:
        print(json.dumps(results))



def add_parser(sub) -> None:
    sim = sub.add_parser("sim", help="the cube-rotation simulator: grasp caches")
    ss = sim.add_subparsers(dest="command", required=True)
    p = ss.add_parser("grasps", help="make (or find) the grasp cache episodes start from")
    p.add_argument("ids", nargs="+", metavar="ID", help="hand ids or names, or 'all'")
    p.add_argument("--physics", choices=["fast", "strict"], default="fast")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--force", action="store_true", help="rebuild even if cached")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_grasps)
