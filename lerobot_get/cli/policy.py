"""``lerobot-get policy``: trained GET checkpoints: publishing one, averaging several."""

from __future__ import annotations


def cmd_policy_push(args) -> None:
    from lerobot_get.policies.hub import push_policy

    url = push_policy(args.checkpoint, args.repo_id, private=args.private)
    print(f"pushed {args.checkpoint} to {url} (load it with --policy.path={args.repo_id})")


def cmd_policy_average(args) -> None:
    from lerobot_get.policies.hub import average_policies

    out = average_policies(args.checkpoints, args.out)
    print(f"averaged {len(args.checkpoints)} checkpoints into {out} (score it with --policy get:{out})")


def add_parser(sub) -> None:
    policy = sub.add_parser("policy", help="trained GET checkpoints: push one to the Hugging Face Hub, average several")
    ps = policy.add_subparsers(dest="command", required=True)
    p = ps.add_parser("push", help="upload a pretrained_model folder (e.g. checkpoints/policies/get) as a Hub "
                                   "model repo")
    p.add_argument("checkpoint", help="a GET pretrained_model folder with its README.md model card")
    p.add_argument("--repo-id", required=True, help="e.g. your-name/get-leap-hand")
    p.add_argument("--private", action="store_true")
    p.set_defaults(func=cmd_policy_push)
    p = ps.add_parser("average", help="the mean weights of several checkpoints of one run (weight averaging)")
    p.add_argument("checkpoints", nargs="+", help="pretrained_model folders of one lerobot-train run")
    p.add_argument("--out", required=True, help="the averaged pretrained_model folder")
    p.set_defaults(func=cmd_policy_average)
