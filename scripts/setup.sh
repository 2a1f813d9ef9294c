#!/usr/bin/env bash
# Create .venv (if missing) and install equiv-bench with its test tools into it.
# Idempotent: a second run only checks that the install is current.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.equiv-bench-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip 2>&1 | grep -v "^WARNING: Location" || true
  # setuptools warns on every editable install that a folder named like the package may shadow
  # it; that folder is this project, on purpose. Only that one warning is silenced.
  PYTHONWARNINGS="ignore:Editable installation:UserWarning" \
    .venv/bin/python -m pip install --quiet -e ".[dev]" 2>&1 | grep -v "^WARNING: Location" || true
  .venv/bin/python -c "import equiv_bench, mujoco, dm_control, pint" # fail loudly if the install did not work
  touch "$stamp"
fi
