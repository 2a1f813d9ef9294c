#!/usr/bin/env bash
# Update requirements.lock on purpose: resolve the newest versions pyproject.toml allows (uv),
# build a fresh venv of exactly those, run the whole test suite in it, and print what moved.
#
#   bash scripts/update_lock.sh           # resolve, install, test, show the changes (the lock is untouched)
#   bash scripts/update_lock.sh --write   # ... and, if the suite passed, replace requirements.lock
#
# The setup (scripts/setup.sh) installs requirements.lock with plain pip; only this script needs
# uv, which it installs into its own throw-away venv. The lock is universal (one file for every
# Python pyproject.toml allows: pins that differ carry markers), without hashes.
set -euo pipefail
cd "$(dirname "$0")/.."
write=0
case "${1:-}" in
  --write) write=1 ;;
  "") ;;
  *) echo "usage: bash scripts/update_lock.sh [--write]" >&2; exit 2 ;;
esac
PY=${PYTHON:-python3}
#: The uv release this lock is resolved with (a newer uv may resolve differently: bump it on purpose).
UV_VERSION=0.13.15
tmp=$(mktemp -d "${TMPDIR:-/tmp}/equiv-bench-lock.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

echo "resolving the newest versions pyproject.toml allows (uv $UV_VERSION)..." >&2
"$PY" -m venv "$tmp/tools"
"$tmp/tools/bin/python" -m pip install --quiet "uv==$UV_VERSION" 2>&1 | grep -v "^WARNING: Location" || true
printf 'pip\n' > "$tmp/tools.in"   # the installer itself is pinned too
"$tmp/tools/bin/uv" pip compile pyproject.toml "$tmp/tools.in" --extra dev --universal --python-version 3.11 --upgrade \
  --quiet --custom-compile-command "bash scripts/update_lock.sh --write" -o "$tmp/requirements.lock"
sed -i "s|-r $tmp/tools.in|the installer (scripts/update_lock.sh)|" "$tmp/requirements.lock"

echo "installing them into a fresh venv..." >&2
PIP_LOCK="$tmp/requirements.lock" VENV="$tmp/venv" bash scripts/setup.sh
echo "running the test suite there..." >&2
export MUJOCO_GL=${MUJOCO_GL:-egl}
if browser=$(bash scripts/browser.sh); then export EQUIV_BENCH_CHROMIUM="$browser"; fi
status=0
EQUIV_BENCH_LOCK="$tmp/requirements.lock" "$tmp/venv/bin/python" -m pytest -q -p no:cacheprovider || status=$?

echo
echo "what moved (requirements.lock -> newest allowed):"
"$PY" - requirements.lock "$tmp/requirements.lock" <<'EOF'
import re, sys
def pins(path):
    out = {}
    for line in open(path):
        m = re.match(r"([A-Za-z0-9_.-]+)==(\S+)\s*(?:;\s*(.*))?$", line.strip())
        if m:
            out[(m[1].lower(), m[3] or "")] = m[2]
    return out
old, new = pins(sys.argv[1]), pins(sys.argv[2])
rows = [(k, old.get(k), new.get(k)) for k in sorted(old.keys() | new.keys()) if old.get(k) != new.get(k)]
for (name, marker), a, b in rows:
    print(f"  {name}{' [' + marker + ']' if marker else ''}: {a or '(new)'} -> {b or '(removed)'}")
print("  nothing" if not rows else f"  {len(rows)} pins")
EOF
if [ "$status" != 0 ]; then
  echo "the suite FAILED on the newest versions (exit $status): requirements.lock left as it is" >&2
  exit "$status"
fi
if [ "$write" = 1 ]; then
  cp "$tmp/requirements.lock" requirements.lock
  echo "the suite passed: requirements.lock updated (commit it with the changes above)" >&2
else
  echo "the suite passed; run with --write to update requirements.lock" >&2
fi
