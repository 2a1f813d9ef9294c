"""Every shipped experiment, run once: per-channel errors (absolute and relative to the channel's
scale), the verdict and whether it is what the file expects. Prints the Markdown table of
docs/equivalence.md.

    .venv/bin/python benchmarks/equivalence_figures.py
"""

from __future__ import annotations

import sys
from pathlib import Path

from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import run
from equiv_bench.experiment.verdict import VERDICT_CHANNELS

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    rows = []
    for path in sorted((ROOT / "experiments").glob("*.yaml")):
        r = run(load_experiment(path))
        cells = []
        for c in VERDICT_CHANNELS:
            e = r.comparison.errors.get(c)
            cells.append("" if e is None else f"{e.max_abs:.1e} / {e.relative:.1e}")
        verdict = "equivalent" if r.equivalent else "motion only" if r.verdict.motion_equivalent else "not equivalent"
        met = r.verdict.meets(r.prepared.experiment.expect_equivalent)
        rows.append(f"| `{path.stem}` | " + " | ".join(cells) + f" | {verdict} | {'yes' if met else 'NO' if met is False else '-'} |")
        print(f"{path.stem}: {r.verdict.text}", file=sys.stderr)
    print("| experiment | q: abs / rel | qd: abs / rel | torque: abs / rel | deflection: abs / rel | verdict | as expected |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
