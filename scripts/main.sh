#!/usr/bin/env bash
# Set up (first run only) and run the main job: the paper's Sec. VI.A design.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL=${MUJOCO_GL:-egl}
.venv/bin/equiv-bench design experiments/designs/rigid_arm_earth.yaml
echo
.venv/bin/equiv-bench run experiments/rigid_arm_sliding_mode.yaml
