#!/usr/bin/env bash
# The whole test suite, offline and on CPU: lint first (ruff), then pytest (arguments go to pytest,
# e.g. ./run_tests.sh -m "not slow" for the fast loop).
set -euo pipefail
cd "$(dirname "$0")"
source scripts/venv.sh
export HF_HUB_OFFLINE=1 MUJOCO_GL="${MUJOCO_GL:-egl}" CUDA_VISIBLE_DEVICES=""
.venv/bin/ruff check .
exec .venv/bin/python -m pytest "$@"
