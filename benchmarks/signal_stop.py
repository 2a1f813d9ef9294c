"""How long a command takes to stop on Ctrl-C or SIGTERM: a run mid-simulation, sweeps on worker processes.

Run: ``.venv/bin/python benchmarks/signal_stop.py [--rounds N]`` (about a minute at the default 3
rounds). Each round starts the command, waits until it is working (a run: 1.5 s after MuJoCo is
loaded; a sweep: 1 s after its worker processes exist), sends the signal and measures the wall time
until the process has exited (its exit status and one-line message are checked). Printed: min /
median / max seconds per case. The tests (tests/test_reliability.py) hold hang limits only (10 s
and 15 s); this is the figure docs/reliability.md quotes.
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"


def long_flexible_run(folder: Path) -> Path:
    """The shipped flexible-link PD experiment lasting 600 s (a run that would take half a minute or more)."""
    data = yaml.safe_load((EXPERIMENTS / "flexible_link_pd.yaml").read_text())
    data["system1"] = str(EXPERIMENTS / data["system1"])
    data["system2"] = {k: str(EXPERIMENTS / v) if k == "design" else v for k, v in data["system2"].items()}
    data["duration"] = {"system1": "600 s"}
    path = folder / "flexible_link_pd_long.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def children_of(pid: int) -> int:
    count = 0
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                count += 1
        except (OSError, IndexError, ValueError):
            continue
    return count


def wait_until(ready: object, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if ready():  # type: ignore[operator]
            return
        time.sleep(0.01)
    raise RuntimeError("the command never started working")


def stop_time(argv: list[str], sig: signal.Signals, kind: str) -> float:
    proc = subprocess.Popen([sys.executable, "-m", "equiv_bench.cli", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if kind == "run":
        maps = Path(f"/proc/{proc.pid}/maps")
        wait_until(lambda: "libmujoco" in maps.read_text())
        time.sleep(1.5)
    else:
        wait_until(lambda: children_of(proc.pid) >= 2)
        time.sleep(1.0)
    proc.send_signal(sig)
    start = time.monotonic()
    _, err = proc.communicate(timeout=120)
    elapsed = time.monotonic() - start
    expected = 128 + int(sig)
    if proc.returncode != expected or err.count("\n") != 1:
        raise RuntimeError(f"{' '.join(argv)}: exit {proc.returncode} (expected {expected}), stderr {err!r}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        run = long_flexible_run(folder)
        sweep = EXPERIMENTS / "rigid_arm_sliding_mode_tolerances.yaml"
        cases = {
            "run (flexible link), SIGINT": (["run", str(run), "--results", str(folder / "r"), "--no-progress"], signal.SIGINT, "run"),
            "run (flexible link), SIGTERM": (["run", str(run), "--results", str(folder / "r"), "--no-progress"], signal.SIGTERM, "run"),
            "sweep --executor process, SIGINT": (
                ["sweep", str(sweep), "--executor", "process", "--samples", "400", "--results", str(folder / "r"), "--no-progress"],
                signal.SIGINT,
                "sweep",
            ),
            "sweep --executor dask, SIGTERM": (
                ["sweep", str(sweep), "--executor", "dask", "--samples", "400", "--results", str(folder / "r"), "--no-progress"],
                signal.SIGTERM,
                "sweep",
            ),
        }
        times: dict[str, list[float]] = {name: [] for name in cases}
        for _ in range(args.rounds):
            for name, (argv, sig, kind) in cases.items():
                times[name].append(stop_time(argv, sig, kind))
    print(f"seconds from the signal to the exit (min / median / max of {args.rounds}):")
    for name, values in times.items():
        print(f"  {name:<36} {min(values):.2f} / {statistics.median(values):.2f} / {max(values):.2f}")


if __name__ == "__main__":
    main()
