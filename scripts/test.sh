#!/usr/bin/env bash
# Set up (first run only) and run the whole test suite, then ruff.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
if browser=$(bash scripts/browser.sh); then export EQUIV_BENCH_CHROMIUM="$browser"; fi
.venv/bin/python -m pytest "$@"
.venv/bin/ruff check equiv_bench tests
