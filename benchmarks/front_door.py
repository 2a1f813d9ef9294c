"""The front door's cost: CPU seconds of short commands, a whole run against a hand-written script, bytes written.

Run: ``.venv/bin/python benchmarks/front_door.py [--rounds N]`` (about a minute at the default 7
rounds). Every figure is a whole process's CPU time (user + system, of the process and its
children, from ``os.wait4``), not wall time: the machine may be shared. The commands run A/B
paired, in turn within each round (so a busy spell slows all of a round alike), and each row
gives the minimum, median and maximum over the rounds; the ratio row is the per-round ratio
``run / hand script``. Measured:

1. ``equiv-bench --help`` and ``equiv-bench pi-groups experiments/systems/rigid_arm_moon.yaml``;
2. ``equiv-bench run experiments/rigid_arm_sliding_mode.yaml`` against ``benchmarks/hand_script.py``
   (the same two committed models, the same sliding-mode law, one comparison, one plot), and,
   to show where the difference goes, the same run without plots (``output.plots: false``) and
   the imports alone that both pay (``import matplotlib.pyplot, mujoco``);
3. the bytes a rigid-arm and a flexible-link run write by default, and with ``--csv``.

The commands run from a temporary folder holding a copy of the examples (``equiv-bench
examples``), so the repository's ``results/`` is untouched.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
EQUIV_BENCH = str(BIN / "equiv-bench")
PYTHON = sys.executable


def cpu_seconds(cmd: list[str], cwd: Path) -> float:
    """User + system CPU seconds of one whole process (and its children); raises if it fails."""
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode() if proc.stderr else ""
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}: {err.strip()}")
    return usage.ru_utime + usage.ru_stime


def spread(values: list[float], fmt: str = ".3f") -> str:
    return f"{min(values):{fmt}} / {statistics.median(values):{fmt}} / {max(values):{fmt}}"


def newest_run(results: Path, name: str) -> Path:
    return max((results / name).iterdir(), key=lambda p: p.stat().st_mtime)


def folder_bytes(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_size for p in sorted(folder.iterdir()) if p.is_file()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7, help="paired rounds (default 7)")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="front_door-"))
    subprocess.run([EQUIV_BENCH, "examples", str(work / "ex")], check=True, stdout=subprocess.DEVNULL)
    cwd = work / "ex"
    sliding = (cwd / "experiments" / "rigid_arm_sliding_mode.yaml").read_text()
    (cwd / "experiments" / "no_plots.yaml").write_text(sliding + "output: {plots: false}\n")
    commands = {
        "help": [EQUIV_BENCH, "--help"],
        "pi-groups": [EQUIV_BENCH, "pi-groups", "experiments/systems/rigid_arm_moon.yaml"],
        "run": [EQUIV_BENCH, "run", "experiments/rigid_arm_sliding_mode.yaml", "--results", str(work / "results")],
        "hand": [PYTHON, str(ROOT / "benchmarks" / "hand_script.py"), str(work / "hand.png")],
        "run-no-plots": [EQUIV_BENCH, "run", "experiments/no_plots.yaml", "--results", str(work / "results")],
        "imports": [PYTHON, "-c", "import matplotlib.pyplot, mujoco"],
    }
    for cmd in commands.values():  # warm the file cache, pint's definition cache and matplotlib's font cache
        cpu_seconds(cmd, cwd)
    times: dict[str, list[float]] = {k: [] for k in commands}
    load = [os.getloadavg()[0]]
    for _ in range(args.rounds):
        for name, cmd in commands.items():
            times[name].append(cpu_seconds(cmd, cwd))
    load.append(os.getloadavg()[0])
    ratios = [r / h for r, h in zip(times["run"], times["hand"], strict=True)]

    print(f"# Front door, {time.strftime('%Y-%m-%d %H:%M')}, {args.rounds} paired rounds, CPU seconds (user + sys)\n")
    print(f"Python {sys.version.split()[0]}; load average {load[0]:.2f} before, {load[1]:.2f} after.\n")
    print("| command | min / median / max |")
    print("|---|---|")
    print(f"| `equiv-bench --help` | {spread(times['help'])} |")
    print(f"| `equiv-bench pi-groups experiments/systems/rigid_arm_moon.yaml` | {spread(times['pi-groups'])} |")
    print(f"| `equiv-bench run experiments/rigid_arm_sliding_mode.yaml` | {spread(times['run'])} |")
    print(f"| `benchmarks/hand_script.py` | {spread(times['hand'])} |")
    print(f"| ratio run / hand script (per round) | {spread(ratios, '.2f')} |")
    print(f"| the same run with `output: {{plots: false}}` | {spread(times['run-no-plots'])} |")
    print(f"| `python -c 'import matplotlib.pyplot, mujoco'` (both pay it) | {spread(times['imports'])} |")

    print("\n| run | files written | bytes |")
    print("|---|---|---|")
    for experiment in ("rigid_arm_sliding_mode", "flexible_link_pd"):
        for extra in ([], ["--csv"]):
            subprocess.run(
                [EQUIV_BENCH, "run", f"experiments/{experiment}.yaml", "--results", str(work / "sizes"), *extra],
                cwd=cwd,
                check=True,
                stdout=subprocess.DEVNULL,
            )
            files = folder_bytes(newest_run(work / "sizes", experiment))
            label = f"`{experiment}`" + (" `--csv`" if extra else "")
            print(f"| {label} | {', '.join(f'{k} {v:,}' for k, v in files.items())} | {sum(files.values()):,} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
