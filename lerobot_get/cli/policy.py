"""``lerobot-get policy``: publishing trained GET checkpoints."""

from __future__ import annotations


def cmd_policy_push(args) -> None:
    from lerobot_get.policies.hub import push_policy

    url = push_policy(args.checkpoint, args.repo_id, private=args.private)
    print(f"pushed {args.checkpoint} to {url} (load it with --policy.path={args.repo_id})")


def add_parser(sub) -> None:
    policy = sub.add_parser("policy", help="trained GET checkpoints: push one to the Hugging Face Hub")
    ps = policy.add_subparsers(dest="command", required=True)
    p = ps.add_parser("push", help="upload a pretrained_model folder (e.g. checkpoints/policies/get) as a Hub "
                                   "model repo")
    p.add_argument("checkpoint", help="a GET pretrained_model folder with its README.md model card")
    p.add_argument("--repo-id", required=True, help="e.g. your-name/get-leap-hand")
    p.add_argument("--private", action="store_true")
    p.set_defaults(func=cmd_policy_push)
