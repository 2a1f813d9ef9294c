#!/usr/bin/env bash
# Create .venv (if missing) and install equiv-bench with its test tools into it, at exactly the
# versions CI tested: requirements.lock (kept by scripts/update_lock.sh, which resolves the newest
# versions pyproject.toml allows, tests them and says what moved). pyproject.toml keeps ranges
# for `pip install equiv-bench`. Idempotent: a second run only checks that the install is current.
# VENV and PIP_LOCK override the venv's folder and the lock (scripts/update_lock.sh uses them).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=${VENV:-.venv}
LOCK=${PIP_LOCK:-requirements.lock}
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
quiet() { grep -v "^WARNING: Location" || true; }  # this machine's pip config names a local index folder that may be absent
stamp=$VENV/.equiv-bench-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ "$LOCK" -nt "$stamp" ]; then
  pip_pin=$(grep -E '^pip==' "$LOCK" | cut -d' ' -f1)
  "$VENV/bin/python" -m pip install --quiet "$pip_pin" 2>&1 | quiet
  "$VENV/bin/python" -m pip install --quiet -r "$LOCK" 2>&1 | quiet
  # The project itself, editable, with the locked setuptools (no build isolation: nothing unlocked
  # is fetched). setuptools warns on every editable install that a folder named like the package
  # may shadow it; that folder is this project, on purpose. Only that one warning is silenced.
  PYTHONWARNINGS="ignore:Editable installation:UserWarning" \
    "$VENV/bin/python" -m pip install --quiet --no-deps --no-build-isolation -e . 2>&1 | quiet
  "$VENV/bin/python" -m pip check >/dev/null || { "$VENV/bin/python" -m pip check >&2; exit 1; }
  "$VENV/bin/python" -c "import equiv_bench, mujoco, dm_control, pint" # fail loudly if the install did not work
  touch "$stamp"
fi
