"""The benchmarks of ``lerobot_get.bench`` on tiny settings: their JSON shape and how they measure."""

import json

import numpy as np
import pytest
import torch

from lerobot_get.cli import main
from lerobot_get.machine import native_bf16


def test_bench_sim_json_shape(capsys):
    assert main(["bench", "sim", "--hand", "139", "--envs", "1", "4", "--seconds", "0.05", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["hand"] == "139" and result["substeps"] == 5 and result["raw_steps_per_s"] > 0
    assert [(r["envs"], r["threads"]) for r in result["runs"]] == [(1, 1), (4, 1), (1, 2), (4, 2)]
    assert all(r["control_steps_per_s"] > 0 and r["ratio"] > 0 for r in result["runs"])


@pytest.mark.slow
def test_bench_policy_measures_peaks_presets_and_the_training_loop(demos, tmp_path):
    from lerobot_get.bench.policy import bench_preset, end_to_end, matmul_gflops, synthetic_demos
    from lerobot_get.datasets.embodiments import demo_info

    root, _ = demos
    assert matmul_gflops(64, 64, 64, torch.bfloat16, seconds=0.01) > 0
    row = bench_preset("small", batch_size=8, seconds=0.01, peak_gflops=100.0)
    assert {"train_samples_per_s", "reference_samples_per_s", "speedup_vs_reference", "select_action_ms_p50",
            "select_action_ms_p99", "train_samples_per_s_fp32", "fraction_of_peak"} <= set(row)
    assert row["train_gflop_per_sample"] > 0
    assert row["fraction_of_peak"] == pytest.approx(row["train_gflops"] / 100, abs=1e-3)
    run = end_to_end(root, "small", batch_size=8, seconds=0.01)
    assert run["data_s"] > 0 and run["updt_s"] > 0 and 0 < run["fraction_of_model_only"] < 1
    synthetic = synthetic_demos(tmp_path / "synthetic", frames=120, episode_steps=40)  # a checked demo dataset
    assert [e["length"] for e in demo_info(synthetic)["episodes"]] == [40, 40, 40]
    assert end_to_end(synthetic, "small", batch_size=8, seconds=0.01)["samples_per_s"] > 0


def test_training_is_timed_in_alternating_rounds_against_the_reference():
    from lerobot_get.bench.policy import bench_preset

    row = bench_preset("small", batch_size=8, seconds=0.06, rounds=3)
    per_round = row["speedup_vs_reference_per_round"]
    assert row["rounds"] == 3 and len(per_round) == 3 and all(r > 0 for r in per_round)
    assert row["speedup_vs_reference"] == pytest.approx(float(np.median(per_round)), abs=2e-3)
    assert row["train_samples_per_cpu_s"] > 0 and row["reference_samples_per_cpu_s"] > 0
    assert row["speedup_vs_reference_cpu_time"] > 0
    # bf16 is measured only where this CPU multiplies it in hardware (GETConfig turns it off elsewhere)
    assert ("train_samples_per_s_bf16" in row) == native_bf16() and row["precision"] == "fp32"
    assert row["parameters"] == 535504  # the small preset's


def test_bench_ppo_update_times_fp32_and_bf16_updates_in_rounds(capsys, cached_grasps):
    cached_grasps("139")
    args = ["bench", "ppo-update", "--hand", "139", "--rounds", "2", "--iterations", "1", "--envs", "16", "--json"]
    assert main(args) == 0
    result = json.loads(capsys.readouterr().out)
    assert (result["hand"], result["envs"], result["rounds"], result["native_bf16"]) == ("139", 16, 2, native_bf16())
    fp32, bf16 = result["settings"]["fp32"], result["settings"]["bf16"]
    assert fp32["update_speedup"] == 1.0 and 0 < fp32["update_s"] < fp32["iteration_s"]
    assert 0 < bf16["update_s"] < bf16["iteration_s"]
    assert bf16["update_speedup"] == pytest.approx(fp32["update_s"] / bf16["update_s"], rel=0.05)  # rounded medians
    assert main(["bench", "ppo-update", "--rounds", "0"]) == 2  # refused in one line
    assert "--rounds, --iterations" in capsys.readouterr().err
