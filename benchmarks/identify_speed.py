"""Wall time of ``equiv-bench identify`` on the shipped 20 s logs, and the held-out validation table (issue 23).

1. ``experiments/prototype_logs/arm7_measured.yaml``: a 1 kHz measured-torque log of the seven-joint arm
   (about 19,000 rows after the logger's gaps, 7 joints), ``--torque measured --validate 0.3``;
2. ``experiments/prototype_logs/rigid_arm_earth_excitation.yaml``: the two-link Earth arm's 20 s
   commanded-torque log (angles at 500 Hz, commands at 1 kHz), the default output-error fit.

Each log is made with ``make-log`` first (not timed), then identified through the command line in this
process; the time is the wall time of the ``identify`` call (``time.perf_counter``), one run each, with
the load average printed before and after (the machine may be shared).

    .venv/bin/python benchmarks/identify_speed.py          # about 2 minutes
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from equiv_bench.cli import main as cli

ROOT = Path(__file__).resolve().parents[1]
LOGS = ROOT / "experiments" / "prototype_logs"
CASES = [
    ("seven-joint arm, measured torques", ROOT / "models" / "arm7.xml", LOGS / "arm7_measured.yaml", ["--torque", "measured"]),
    ("two-link Earth arm, commanded torques", ROOT / "experiments" / "systems" / "rigid_arm_earth.yaml", LOGS / "rigid_arm_earth_excitation.yaml", []),
]


def _quiet(argv: list[str]) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = cli(argv)
    return rc, out.getvalue()


def main() -> int:
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print("| log | rows | joints | identify wall time (s) | validation overall: nominal -> identified | banner |")
    print("|---|---|---|---|---|---|")
    tables = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, design, recipe, extra in CASES:
            log = Path(tmp) / f"{recipe.stem}.csv"
            rc, _ = _quiet(["make-log", str(recipe), "-o", str(log)])
            if rc:
                print(f"make-log failed for {recipe}", file=sys.stderr)
                return rc
            rows = sum(1 for line in log.read_text().splitlines() if line and line[0].isdigit())
            t0 = time.perf_counter()
            rc, out = _quiet(["identify", str(design), str(log), *extra, "--results", str(Path(tmp) / "results"), "--json", "--no-progress"])
            seconds = time.perf_counter() - t0
            if rc:
                print(f"identify failed for {log}", file=sys.stderr)
                return rc
            data = json.loads(out)
            v = data["validation"]
            overall = v["relative"]["overall"]
            print(f"| {label} | {rows} | {len(v['joints'])} | {seconds:.1f} | {overall['nominal']:.2%} -> {overall['identified']:.2%} | "
                  f"{data['assessment']['banner'].split(':')[0]} |")  # fmt: skip
            tables.append((label, v))
    for label, v in tables:
        print(f"\n{label}: held-out {v['fraction']:.0%}, residual relative to the measured ({'torque' if 'measured' in label else 'angle variation'})\n")
        print("| joint | nominal | identified |")
        print("|---|---|---|")
        for j, name in enumerate(v["joints"]):
            print(f"| {name} | {v['relative']['nominal'][j]:.2%} | {v['relative']['identified'][j]:.2%} |")
        print(f"| overall | {v['relative']['overall']['nominal']:.2%} | {v['relative']['overall']['identified']:.2%} |")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
