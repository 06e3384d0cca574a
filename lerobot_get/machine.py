"""The machine a measurement ran on: CPU model and the flags that decide its speed (from /proc/cpuinfo).

Timings from different machines compare only with these beside them (README: the CPU model varies).
"""

from __future__ import annotations

from pathlib import Path

import torch


def _cpuinfo() -> list[str]:
    try:
        return Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return []


def cpu_flags() -> list[str]:
    """The CPU's matrix / vector flags that decide the matmul peaks."""
    line = next((line for line in _cpuinfo() if line.startswith("flags")), "")
    return sorted(set(line.split()) & {"avx2", "avx512f", "avx512_bf16", "amx_bf16", "amx_tile", "avx512_fp16"})


def cpu_model() -> str | None:
    line = next((line for line in _cpuinfo() if line.startswith("model name")), None)
    return None if line is None else line.split(":", 1)[1].strip()


def native_bf16() -> bool:
    """Whether this CPU multiplies bf16 matrices in hardware (AVX512-BF16 or AMX), where autocast pays."""
    return bool(torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported())
