#!/usr/bin/env bash
# Create .venv at the repo root when missing (Python 3.12+, as lerobot 0.6 needs) and install the
# package with its test extra. Sourced by quickstart.sh and run_tests.sh; safe to run again.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
if [ ! -x "$VENV/bin/python" ] || [ ! -x "$VENV/bin/ruff" ] || ! "$VENV/bin/python" -c "import lerobot_get, lerobot, mujoco, pytest, ray" 2>/dev/null; then
  PY=""
  for cand in python3.12 python3.13 python3; do
    if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys; sys.exit(sys.version_info < (3, 12))' 2>/dev/null; then
      PY="$cand"; break
    fi
  done
  if [ -z "$PY" ]; then
    echo "error: Python >= 3.12 not found (lerobot 0.6 needs it; with pyenv: pyenv install 3.12)" >&2
    exit 1
  fi
  echo "creating $VENV with $($PY --version) (first time: ~3 GB of packages, a few minutes)" >&2
  [ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q -e "$ROOT[test]"
fi
