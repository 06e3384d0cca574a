"""``lerobot-get demos``: expert demonstrations as LeRobot datasets (collect, info, merge, push, import)."""

from __future__ import annotations

import json
from pathlib import Path

from lerobot_get.cli.common import config_errors, hand_ids
from lerobot_get.errors import DemoError
from lerobot_get.files import writer_lock
from lerobot_get.hands import get_hand
from lerobot_get.paths import SHIPPED_EXPERTS


def cmd_demos_collect(args) -> None:
    from lerobot_get.datasets.collect import CollectConfig, collect
    from lerobot_get.files import file_sha256

    with config_errors():  # CollectConfig checks --hours, --envs, --seed, --threads, --action-noise
        config = CollectConfig(hours=args.hours, num_envs=args.envs, seed=args.seed, threads=args.threads,
                               action_noise=args.action_noise, pd_gains=args.pd_gains)
    hands = [get_hand(i) for i in hand_ids(args.hands)]
    experts = {}
    for hand in hands:
        path = Path(args.experts) / hand.id / "policy.pt"
        if not path.exists():
            have = sorted(p.parent.name for p in Path(args.experts).glob("*/policy.pt"))
            raise DemoError(f"no expert for hand {hand.id}: {path} is missing "
                            f"(experts in {args.experts}: {', '.join(have) or 'none'})")
        experts[hand.id] = path
    actor = actor_id = None
    if args.student:  # DAgger: the student drives, the expert labels
        from lerobot_get.eval.sim_policy import hands_policy_factory

        weights = Path(args.student) / "model.safetensors"
        if not weights.exists():
            raise DemoError(f"--student {args.student}: {weights} is missing (give a LeRobot pretrained_model folder)")
        actor_id = file_sha256(weights)
        actor = hands_policy_factory(f"get:{args.student}")
    with writer_lock(args.out):  # a second collection into the same --out would mix its parts with ours
        summary = collect(hands, experts, args.out, config, repo_id=args.repo_id, progress=not args.json, actor=actor,
                          actor_id=actor_id)
    if args.json:
        print(json.dumps(summary))
        return
    quality = ", ".join(f"{h} {s['deg_per_s']:.1f} deg/s" for h, s in summary["hands"].items() if "deg_per_s" in s)
    print(f"{summary['root']}: {summary['episodes']} episodes, {summary['frames']} frames ({summary['hours']} h) of "
          f"{len(hands)} hand(s); demos {quality}; simulated in {summary['sim_s']:.0f} s, "
          f"written in {summary['write_s']:.0f} s "
          f"({summary['frames_per_s_written']} frames/s), {summary['data_bytes_per_frame']} bytes/frame")


def cmd_demos_info(args) -> None:
    from lerobot_get.datasets.embodiments import demo_info, lengths_by_hand
    from lerobot_get.datasets.schema import FEATURES

    info = demo_info(args.root)
    if args.json:
        print(json.dumps(info))
        return
    frames = lengths_by_hand(info)
    total = sum(sum(n) for n in frames.values())
    fps = info["fps"]  # what the dataset says it was recorded at
    print(f"{args.root}: {len(info['episodes'])} episodes, {total} frames ({total / fps / 3600:.2f} h at {fps} Hz)")
    for hand, lengths in frames.items():
        print(f"  hand {hand}: {len(lengths)} episodes, {sum(lengths)} frames")
    print("  features: " + ", ".join(f"{k} {f['shape']}" for k, f in FEATURES.items()))


def cmd_demos_merge(args) -> None:
    from lerobot_get.datasets.merge import merge_demos

    with writer_lock(args.out):
        info = merge_demos(args.roots, args.out, args.repo_id)
    if args.json:
        print(json.dumps(info))
        return
    print(f"{args.out}: {len(info['episodes'])} episodes of hands {', '.join(info['hands'])}")


def cmd_demos_push(args) -> None:
    from lerobot_get.datasets.merge import push_demos

    push_demos(args.root, args.repo_id, private=args.private)
    print(f"pushed {args.root} to https://huggingface.co/datasets/{args.repo_id}")



def cmd_demos_import(args) -> None:
    from lerobot_get.datasets.import_robot import import_robot_dataset

    info = import_robot_dataset(args.source, get_hand(args.hand), args.out, repo_id=args.repo_id)
    if args.json:
        print(json.dumps(info))
        return
    frames = sum(e["length"] for e in info["episodes"])
    print(f"{args.out}: {len(info['episodes'])} episodes, {frames} frames of hand {args.hand} from {info['source']}; "
          f"{info['saturated']:.1%} of action values at +-1 (moves faster than 1/24 rad a frame)")


def add_parser(sub) -> None:
    demos = sub.add_parser("demos", help="demonstrations as LeRobot datasets: collect, info, merge, push, import")
    ds = demos.add_subparsers(dest="command", required=True)
    p = ds.add_parser("collect", help="roll out each hand's expert into one LeRobot v3.0 dataset (resumable)")
    p.add_argument("--hands", nargs="+", required=True, metavar="ID")
    p.add_argument("--hours", type=float, default=7.0, help="of demonstrations per hand at 20 Hz (GET-Zero: 7)")
    p.add_argument("--out", required=True,
                   help="the dataset folder (must not exist; <out>.parts/ holds work in progress)")
    p.add_argument("--repo-id", help="Hub name for the dataset (default local/<out name>)")
    p.add_argument("--experts", default=str(SHIPPED_EXPERTS),
                   help="folder of <hand>/policy.pt (default: the shipped experts)")
    p.add_argument("--envs", type=int, default=100, help="episodes simulated together")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--student", metavar="CHECKPOINT",
                   help="DAgger: a GET pretrained_model folder drives the hand, the expert labels each frame")
    p.add_argument("--action-noise", type=float, default=0.0,
                   help="std of noise on the executed action; the clean expert action is recorded (DART)")
    p.add_argument("--pd-gains", action="store_true",
                   help="draw each joint's P and D gain per episode (GET-Zero's demos: P +-3.3%%, D +-10%%)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demos_collect,
                   on_interrupt=lambda a: f"run the same command again: it resumes from {a.out}.parts/")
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
    p = ds.add_parser("import", help="a dataset recorded on a LEAP hand (lerobot-record, lerobot-rollout) as demos")
    p.add_argument("source", metavar="ROBOT_DATASET", help="its folder, or a Hub dataset repo id in the local cache")
    p.add_argument("--hand", required=True, metavar="ID", help="the variant it was recorded on (--robot.hand)")
    p.add_argument("--out", required=True, help="the demo dataset folder (must not exist)")
    p.add_argument("--repo-id", help="Hub name for the dataset (default local/<out name>)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_demos_import)
