"""``lerobot-get experiment``: the paper's experiments (Table 3 FK-only, Table 1, Fig. 5, zero-shot) and
the data-hours choice."""

from __future__ import annotations

import argparse
import json

from lerobot_get.cli.common import add_ray_argument, config_errors
from lerobot_get.errors import LerobotGetError


def cmd_experiment_fk_only(args) -> None:
    from lerobot_get.eval.fk_only import MODELS, PAPER_MM, fk_only

    if args.seeds < 1 or args.minutes <= 0:
        raise LerobotGetError(f"--seeds must be >= 1 and --minutes > 0, got seeds {args.seeds}, "
                              f"minutes {args.minutes}")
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
        print(f"  {name:7s} {row['mean_mm']:7.2f} ± {row['std_mm']:.2f} mm   "
              f"(paper {PAPER_MM[name][0]:.2f} ± {PAPER_MM[name][1]:.2f})")


def _experiment_config(args, **extra):
    from lerobot_get.eval.runs import ExperimentConfig

    given = {k: getattr(args, k) for k in ("dataset", "out", "rows", "seeds", "split_set", "preset", "steps",
                                           "batch_size",
                                           "lr", "envs", "eval_steps", "threads", "hands_per_category")}
    if args.policy_arg:
        given["policy_args"] = [f"--policy.{a}" for a in args.policy_arg]
    with config_errors():  # flags left out take the config's defaults: one place for them
        return ExperimentConfig(**{k: v for k, v in given.items() if v is not None}, **extra)


def cmd_experiment_table1(args) -> None:
    from lerobot_get.eval.report import table_markdown
    from lerobot_get.eval.table1 import table1

    table = table1(_experiment_config(args), progress=not args.json, ray=args.ray)
    if args.json:
        print(json.dumps({k: v for k, v in table.items() if k != "runs"}))
        return
    print(table_markdown(table), end="")
    print(f"table1.json (per-hand scores too), table1.md, table1.png in {table['config']['out']}")


def cmd_experiment_dataset_size(args) -> None:
    from lerobot_get.eval.dataset_size import dataset_size

    extra = ({"sizes": tuple(args.sizes)} if args.sizes else {}) | ({} if args.rows else {"rows": ("GET", "ET")})
    result = dataset_size(_experiment_config(args, **extra), progress=not args.json, ray=args.ray)
    _print_curves(args, result, f"train hands (order {' '.join(result['order'])}); dataset_size.json", "hands")


def _print_curves(args, result: dict, what: str, unit: str) -> None:
    """A curve experiment's result: JSON, or one line per row of New Graph deg/s at each x."""
    if args.json:
        print(json.dumps(result))
        return
    print(f"New Graph deg/s (zero-shot) against {what} and .png in {result['config']['out']}")
    for row, curve in result["curves"].items():
        print(f"  {row:7s} " + "  ".join(f"{x} {unit} {v[0]:5.2f} ± {v[1]:.2f}" for x, v in curve.items()))


def cmd_experiment_data_hours(args) -> None:
    from lerobot_get.eval.data_hours import data_hours

    extra = ({"hours": tuple(args.hours)} if args.hours else {}) | ({} if args.rows else {"rows": ("GET",)})
    result = data_hours(_experiment_config(args, **extra), progress=not args.json, ray=args.ray)
    _print_curves(args, result, f"demo hours per train hand, {result['samples_per_run']} samples per run; "
                  "data_hours.json", "h")


def cmd_experiment_zero_shot(args) -> None:
    from lerobot_get.eval.report import table_markdown
    from lerobot_get.eval.zero_shot import zero_shot

    policies = {}
    for item in args.policy:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            raise LerobotGetError(f"--policy {item!r}: expected NAME=CHECKPOINT, e.g. GET=checkpoints/policies/get")
        if name in policies:
            raise LerobotGetError(f"--policy {name} is given twice ({policies[name]} and {path}): "
                                  "one checkpoint per name")
        policies[name] = path
    with config_errors():  # ExperimentConfig checks the values
        table = zero_shot(policies, args.out, args.split_set, args.hands_per_category, args.envs, args.eval_steps,
                          args.threads, progress=not args.json, ray=args.ray)
    if args.json:
        print(json.dumps({k: v for k, v in table.items() if k != "runs"}))
        return
    print(table_markdown(table), end="")
    print(f"zero_shot.json (per-hand scores too), zero_shot.md, zero_shot.png in {args.out}")

def cmd_experiment_dagger(args) -> None:
    from lerobot_get.eval.dagger import DaggerConfig, dagger

    given = {k: getattr(args, k) for k in ("out", "dataset", "student", "split_set", "hands", "experts", "rounds",
                                           "hours", "collect_envs", "row", "preset", "first_steps",
                                           "steps", "batch_size", "lr", "seed", "envs", "eval_steps", "report",
                                           "threads")}
    given["policy_args"] = [f"--policy.{a}" for a in args.policy_arg] if args.policy_arg else None
    with config_errors():  # flags left out take the config's defaults: one place for them
        config = DaggerConfig(**{k: v for k, v in given.items() if v is not None})
    result = dagger(config, progress=not args.json)
    if args.json:
        print(json.dumps(result))
        return
    chosen = result["rounds"][result["selected"]]
    print(f"chosen on validation ({' '.join(result['validation'])}): round {result['selected']}, "
          f"{chosen['validation']['deg_per_s']:.2f} deg/s; {chosen['checkpoint']}")
    print(f"dagger.json and dagger.png in {config.out}")


def cmd_experiment_teachers(args) -> None:
    from lerobot_get.eval.teachers import teachers

    result = teachers(args.dataset, args.out)
    if args.json:
        print(json.dumps(result))
        return
    summary = result["summary"]
    print(f"experts' gaits on shared joints ({len(result['hands'])} hands): each hand against itself (two halves of "
          f"its episodes) r = {summary['within_hand_mean']:.2f}, between hands r = {summary['across_hands_mean']:.2f} "
          f"(quartiles {' '.join(f'{q:.2f}' for q in summary['across_hands_quartiles'])}; same warm-start lineage "
          f"{summary['same_lineage_mean']}, other lineages {summary['other_lineage_mean']}); "
          f"teachers.json and teachers.png in {args.out}")


def add_parser(sub) -> None:
    experiment = sub.add_parser("experiment", help="the paper's experiments")
    xs = experiment.add_subparsers(dest="command", required=True)
    p = xs.add_parser("fk-only",
                      help="Table 3: GET, ET, ET+DFS learn forward kinematics on train hands, tested on new_graph")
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
    runs.add_argument("--policy-arg", action="append", metavar="NAME=VALUE",
                      help="a GET setting for every row (lerobot-train --policy.NAME=VALUE), e.g. "
                           "embedding_dropout=0.1; repeat for more")
    add_ray_argument(runs)
    runs.add_argument("--json", action="store_true")
    p = xs.add_parser("table1", parents=[runs], help="Table 1: rows x seeds trained by lerobot-train, scored on "
                                                    "train, new_graph, new_geo, new_graph_geo hands")
    p.add_argument("--rows", nargs="+",
                   help="of ET ET+DFS GET ET+SL ET+PE+SE ET+PE+SL ET+SE+SL (default GET ET ET+DFS)")
    p.set_defaults(func=cmd_experiment_table1)
    p = xs.add_parser("dataset-size", parents=[runs], help="Fig. 5: New Graph deg/s against the number of train hands")
    p.add_argument("--rows", nargs="+", help="(default GET ET)")
    p.add_argument("--sizes", type=int, nargs="+", help="numbers of train hands, nested sets (default 1 3 5 10)")
    p.set_defaults(func=cmd_experiment_dataset_size)
    p = xs.add_parser("data-hours", parents=[runs],
                      help="New Graph deg/s against demo hours per train hand (how many hours to collect)")
    p.add_argument("--rows", nargs="+", help="(default GET)")
    p.add_argument("--hours", type=float, nargs="+",
                   help="hours per train hand, each hand's first episodes (default 0.05 0.1 0.2)")
    p.set_defaults(func=cmd_experiment_data_hours)

    p = xs.add_parser("zero-shot", help="trained checkpoints and the shipped experts on the hands of each category")
    p.add_argument("--policy", action="append", required=True, metavar="NAME=CHECKPOINT",
                   help="e.g. GET=checkpoints/policies/get (repeat for each row)")
    p.add_argument("--out", required=True)
    p.add_argument("--split-set", default="cpu_scale")
    p.add_argument("--hands-per-category", type=int, default=2, help="the first K hands of each category")
    p.add_argument("--envs", type=int, default=32)
    p.add_argument("--eval-steps", type=int, default=400, help="control steps per hand (20 Hz)")
    p.add_argument("--threads", type=int, default=2)
    add_ray_argument(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_experiment_zero_shot)

    p = xs.add_parser("teachers", help="how alike the experts' gaits are: phase-binned actions correlated on the "
                                       "joints two hands share, against each hand's own split-half")
    p.add_argument("--dataset", required=True, help="demos of several hands (lerobot-get demos collect)")
    p.add_argument("--out", required=True, help="teachers.json and teachers.png")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_experiment_teachers)

    p = xs.add_parser("dagger", help="a GET student distilled from the train experts, then DAgger rounds; every "
                                     "round scored, the round chosen on validation hands")
    p.add_argument("--dataset", required=True,
                   help="demos of the train hands (lerobot-get demos collect): round 0's data, every aggregate's base")
    p.add_argument("--student", help="a pretrained_model trained on --dataset as round 0 (default: train it)")
    p.add_argument("--out", required=True, help="rounds, checkpoints, dagger.json/png; resumable (rerun to resume)")
    p.add_argument("--split-set", help="train and validation hands, reported categories (default paper)")
    p.add_argument("--hands", nargs="+", help="train hands (default: the split set's)")
    p.add_argument("--experts", help="folder of <hand>/policy.pt that label the frames (default the shipped ones)")
    p.add_argument("--rounds", type=int, help="DAgger rounds after round 0 (default 3; raise it to go on)")
    p.add_argument("--hours", type=float, help="per train hand per round, driven by the student (default 0.1)")
    p.add_argument("--collect-envs", type=int, help="episodes simulated together while collecting (default 18)")
    p.add_argument("--row", help="round 0's ablation row, e.g. GET, ET, ET+DFS (default GET)")
    p.add_argument("--policy-arg", action="append", metavar="NAME=VALUE",
                   help="a GET setting for round 0 (lerobot-train --policy.NAME=VALUE), e.g. embedding_dropout=0.1; "
                        "repeat for more")
    p.add_argument("--preset", choices=["small", "paper"])
    p.add_argument("--first-steps", type=int, help="lerobot-train steps of round 0 (default 4000)")
    p.add_argument("--steps", type=int, help="lerobot-train steps of each round (default 2500)")
    p.add_argument("--batch-size", type=int)
    p.add_argument("--lr", type=float)
    p.add_argument("--seed", type=int)
    p.add_argument("--envs", type=int, help="scoring envs per hand (default 32)")
    p.add_argument("--eval-steps", type=int, help="scoring control steps per hand (default 400)")
    p.add_argument("--report", nargs="+", help="test categories scored each round, never chosen on (default new_graph)")
    p.add_argument("--threads", type=int)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_experiment_dagger)
