"""``lerobot-get bench``: the benchmarks of :mod:`lerobot_get.bench` (simulator, GET policy, distillation
loop, the expert's PPO update); each prints a summary, or its result as one JSON object with ``--json``."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys

from lerobot_get.errors import LerobotGetError, SimError


def cmd_bench_sim(args) -> None:
    from lerobot_get.bench.sim import bench_sim

    if min(args.envs) < 1 or args.seconds <= 0:
        raise SimError(f"--envs must be >= 1 and --seconds > 0, got envs {args.envs}, seconds {args.seconds}")
    with contextlib.redirect_stdout(sys.stderr):  # stdout is the result alone
        result = bench_sim(args.hand, envs=tuple(args.envs), seconds=args.seconds, physics=args.physics)
    if args.json:
        print(json.dumps(result))
        return
    print(f"hand {result['hand']} ({result['physics']} physics, {result['load']}): raw mj_step "
          f"{result['raw_steps_per_s']:.0f}/s (median), {result['substeps']} substeps per control step")
    for run in result["runs"]:
        print(f"  {run['envs']:>5} envs x {run['threads']} thread(s): {run['control_steps_per_s']:>9.0f} "
              f"control steps/s  ratio {run['ratio']:.2f} (raw {run['raw_steps_per_s']:.0f}/s)")


def cmd_bench_policy(args) -> None:
    import torch

    from lerobot_get.bench.policy import bench_policy

    if args.seconds <= 0 or args.batch_size < 1:
        raise LerobotGetError(f"--seconds must be > 0 and --batch-size >= 1, got {args.seconds}, {args.batch_size}")
    if args.threads:
        torch.set_num_threads(args.threads)
    with contextlib.redirect_stdout(sys.stderr):  # LeRobot's dataset loading prints; stdout is the result alone
        result = bench_policy(seconds=args.seconds, batch_size=args.batch_size, dataset=args.dataset)
    if args.json:
        print(json.dumps(result))
        return
    print(f"CPU flags {' '.join(result['cpu_flags'])}; {result['torch_threads']} torch threads; "
          f"matmul 2048^3 fp32 {result['peak_gflops']['fp32']['2048x2048x2048']:.0f}, "
          f"bf16 {result['peak_gflops']['bf16']['2048x2048x2048']:.0f} GFLOP/s")
    for name, row in result["presets"].items():
        bf16 = row.get("train_samples_per_s_bf16")  # absent where this CPU has no bf16 matmul
        print(f"  {name:5s} {row['precision']}: train {row['train_samples_per_s']:.0f} samples/s "
              f"(fp32 {row['train_samples_per_s_fp32']:.0f}, bf16 {'-' if bf16 is None else f'{bf16:.0f}'}; "
              f"reference {row['reference_samples_per_s']:.0f}, x{row['speedup_vs_reference']:.2f}), "
              f"{row['train_gflops']:.0f} GFLOP/s "
              f"= {row.get('fraction_of_peak', 0):.0%} of peak; select_action p50 {row['select_action_ms_p50']:.2f} ms")
    for run in result["end_to_end"]["runs"]:
        print(f"  lerobot-train loop, small, batch {run['batch_size']}: data_s {run['data_s']:.3f}, "
              f"updt_s {run['updt_s']:.3f} ({run['data_over_updt']:.2f}x), {run['samples_per_s']:.0f} samples/s "
              f"= {run['fraction_of_model_only']:.0%} of model-only")

def cmd_bench_distill(args) -> None:
    from lerobot_get.bench.distill import bench_distill

    if args.envs < 1 or args.steps <= 3 or args.threads < 1 or args.seconds <= 0:
        raise LerobotGetError(f"--envs and --threads must be >= 1, --steps > 3 and --seconds > 0, got envs "
                              f"{args.envs}, steps {args.steps}, threads {args.threads}, seconds {args.seconds}")
    with contextlib.redirect_stdout(sys.stderr):  # LeRobot prints while loading; stdout is the result alone
        result = bench_distill(args.policy, args.hands, args.envs, args.steps, args.threads,
                               train_seconds=args.seconds)
    if args.json:
        print(json.dumps(result))
        return
    print(f"CPU flags {' '.join(result['cpu_flags'])}; hands {' '.join(result['hands'])}, {result['envs']} envs x "
          f"{result['steps']} steps each; simulator alone {result['sim_only_steps_per_s']:.0f} control steps/s")
    for key in ("scoring", "scoring_one_hand_at_a_time", "collection"):
        print(f"  {key.replace('_', ' ')}: {result[key]['steps_per_s']:.0f} steps/s "
              f"= {result[key]['ratio_to_sim']:.2f} of the simulator")
    for preset, rows in result["training"].items():
        for batch, row in rows.items():
            print(f"  training {preset} {batch.replace('_', ' ')}: {row['samples_per_s']:.0f} samples/s, "
                  f"x{row['speedup_vs_reference']:.2f} the reference")


def cmd_bench_ppo_update(args) -> None:
    from lerobot_get.bench.ppo_update import bench_ppo_update

    if min(args.rounds, args.iterations, args.threads, args.envs) < 1:
        raise LerobotGetError(f"--rounds, --iterations, --threads and --envs must be >= 1, got rounds {args.rounds}, "
                              f"iterations {args.iterations}, threads {args.threads}, envs {args.envs}")
    with contextlib.redirect_stdout(sys.stderr):  # stdout is the result alone
        result = bench_ppo_update(args.hand, args.rounds, args.iterations, args.threads, args.envs)
    if args.json:
        print(json.dumps(result))
        return
    print(f"hand {result['hand']}, {result['envs']} envs, {result['threads']} thread(s); CPU flags "
          f"{' '.join(result['cpu_flags'])} (native bf16: {result['native_bf16']})")
    for name, row in result["settings"].items():
        print(f"  {name}: update {row['update_s']:.3f} s (x{row['update_speedup']:.2f} fp32), "
              f"iteration {row['iteration_s']:.3f} s")


def add_parser(sub) -> None:
    bench = sub.add_parser("bench", help="benchmarks: a summary, or JSON with --json")
    bs = bench.add_subparsers(dest="command", required=True)
    output = argparse.ArgumentParser(add_help=False)  # what every benchmark takes
    output.add_argument("--json", action="store_true", help="print the whole result as one JSON object")
    p = bs.add_parser("sim", parents=[output], help="batched control steps/s vs the raw single-thread mj_step rate")
    p.add_argument("--hand", default="001")
    p.add_argument("--envs", type=int, nargs="+", default=[1, 64, 256, 1024])
    p.add_argument("--seconds", type=float, default=2.0, help="measuring time per configuration")
    p.add_argument("--physics", choices=["fast", "strict"], default="fast")
    p.set_defaults(func=cmd_bench_sim)

    p = bs.add_parser("policy", parents=[output],
                      help="GET training vs matmul peak and a reference, the lerobot-train data path, "
                           "select_action latency")
    p.add_argument("--seconds", type=float, default=10.0, help="per measurement")
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--threads", type=int, help="torch threads (default: torch's)")
    p.add_argument("--dataset", help="a demo dataset for the end-to-end loop (default: a synthetic one, 20k frames)")
    p.set_defaults(func=cmd_bench_policy)

    p = bs.add_parser("distill", parents=[output],
                      help="scoring, DAgger collection and training rates against the simulator alone")
    p.add_argument("--policy", default="checkpoints/policies/get", help="a GET pretrained_model folder")
    p.add_argument("--hands", nargs="+", default=["001", "004", "590", "580"],
                   help="scored together (default: one hand of each category)")
    p.add_argument("--envs", type=int, default=32)
    p.add_argument("--steps", type=int, default=100, help="control steps per hand for sim-only and scoring")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seconds", type=float, default=10.0, help="measuring time per training configuration")
    p.set_defaults(func=cmd_bench_distill)

    p = bs.add_parser("ppo-update", parents=[output],
                      help="the expert trainer's PPO update and iteration, fp32 vs bf16 autocast, alternating")
    p.add_argument("--hand", default="056")
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--iterations", type=int, default=3, help="PPO iterations per setting per round")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--envs", type=int, default=512)
    p.set_defaults(func=cmd_bench_ppo_update)
