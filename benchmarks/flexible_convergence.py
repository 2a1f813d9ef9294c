"""Convergence of the flexible link's hinge-chain model against the analytic hub-beam (Eq. 4-5).

Run: ``.venv/bin/python benchmarks/flexible_convergence.py`` (about 2 s). Prints, as Markdown
tables (docs/flexible_link.md quotes them):

1. the Earth link (paper Table 4), horizontal plane, for N = 4 ... 40 segments: the first and
   second flexible frequencies and their relative errors, the local order
   ``log(e_prev / e) / log(N / N_prev)``, the fastest mode, the stability limit ``2 / omega_max``
   (Euler and implicitfast alike) and the default timestep;
2. the same first-frequency errors for the two other hinge layouts (full segments with a clamp
   spring of ``2 E I / dl``, and the naive ``E I / dl``), with the fitted slopes of
   ``log|error|`` against ``log N``;
3. the Earth and Moon links at the default segment count, and the ratio of their first
   frequencies against the design's time scale.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from equiv_bench.models.flexible_link import LAYOUTS, flexible_link_spec, hub_beams_from_model, plane_frequencies  # noqa: E402
from equiv_bench.models.timestep import stable_limit  # noqa: E402
from equiv_bench.similitude.design import load_design  # noqa: E402
from equiv_bench.similitude.system import System, load_system  # noqa: E402

SEGMENTS = (4, 5, 6, 8, 10, 12, 16, 20, 24, 32, 40)
EARTH = ROOT / "experiments/systems/flexible_link_earth.yaml"
MOON = ROOT / "experiments/systems/flexible_link_moon.yaml"
DESIGN = ROOT / "experiments/designs/flexible_link_moon.yaml"


def measure(system: System, n: int, layout: str = "midpoint", plane: str = "horizontal") -> dict[str, float]:
    """Model and analytic frequencies of one plane, the fastest mode and the default step."""
    model = flexible_link_spec(system, n, layout=layout).compile()
    w = plane_frequencies(model)[plane]
    w = w[w > 0]
    ref = hub_beams_from_model(model)[plane].omegas(2)
    omega_max = float(np.concatenate(list(plane_frequencies(model).values())).max())
    return {
        "N": n,
        "omega1": float(w[0]),
        "omega2": float(w[1]) if len(w) > 1 else math.nan,
        "ref1": float(ref[0]),
        "ref2": float(ref[1]),
        "err1": float(w[0] / ref[0] - 1),
        "err2": float(w[1] / ref[1] - 1) if len(w) > 1 else math.nan,
        "omega_max": omega_max,
        "stable": stable_limit(omega_max),
        "timestep": float(model.opt.timestep),
    }


def slope(ns: list[int], errs: list[float]) -> float:
    """Least-squares slope of ``log|e|`` against ``log N``, negated (the convergence order)."""
    return float(-np.polyfit(np.log(ns), np.log(np.abs(errs)), 1)[0])


def markdown(headers: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---:" for _ in headers) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, nargs="*", default=list(SEGMENTS), help="segment counts (default: 4 ... 40)")
    args = parser.parse_args(argv)
    earth, moon = load_system(EARTH), load_system(MOON)
    ns = sorted(args.segments)

    ref = measure(earth, ns[0])["ref1"]
    print(f"## Earth link, horizontal plane (midpoint layout): error against the hub-beam value {ref:.6g} rad/s\n")
    rows, prev = [], None
    res = [measure(earth, n) for n in ns]
    for r in res:
        order = "" if prev is None else f"{math.log(prev['err1'] / r['err1']) / math.log(r['N'] / prev['N']):.3f}"
        rows.append(
            [
                str(r["N"]),
                f"{r['omega1']:.5f}",
                f"{r['err1']:+.4%}",
                order,
                f"{r['omega2']:.3f}",
                f"{r['err2']:+.4%}",
                f"{r['omega_max']:.5g}",
                f"{r['stable'] * 1e6:.4g}",
                f"{r['timestep'] * 1e6:.4g}",
            ]
        )
        prev = r
    headers = [
        "N",
        "omega_1 (rad/s)",
        "error 1",
        "local order",
        "omega_2 (rad/s)",
        "error 2",
        "omega_max (rad/s)",
        "2/omega_max (us)",
        "timestep (us)",
    ]
    print(markdown(headers, rows))
    fit = [r for r in res if r["N"] >= 8] or res
    print(
        f"\nfitted order (log|error 1| vs log N, N >= {fit[0]['N']}): {slope([r['N'] for r in fit], [r['err1'] for r in fit]):.3f}; "
        f"mode 2: {slope([r['N'] for r in fit], [r['err2'] for r in fit]):.3f}\n"
    )

    print("## First-frequency error of each hinge layout (Earth link, horizontal plane)\n")
    by_layout = {layout: [measure(earth, n, layout) for n in ns] for layout in LAYOUTS}
    rows = [
        [
            str(n),
            *(f"{by_layout[lay][i]['err1']:+.4%}" for lay in LAYOUTS),
            *(f"{by_layout[lay][i]['timestep'] * 1e6:.4g}" for lay in LAYOUTS),
        ]
        for i, n in enumerate(ns)
    ]
    print(markdown(["N", *(f"error, {lay}" for lay in LAYOUTS), *(f"timestep (us), {lay}" for lay in LAYOUTS)], rows))
    print()
    for lay in LAYOUTS:
        r = [x for x in by_layout[lay] if x["N"] >= 8] or by_layout[lay]
        print(f"fitted order, {lay}: {slope([x['N'] for x in r], [x['err1'] for x in r]):.3f}")
    print()

    print("## Earth and Moon links at the default segment count\n")
    scales = load_design(DESIGN).scales
    rows = []
    meas = {}
    for system in (earth, moon):
        n = int(system.options["segments"])
        for plane in ("horizontal", "vertical"):
            r = measure(system, n, plane=plane)
            meas[system.name, plane] = r
            rows.append(
                [
                    system.name,
                    plane,
                    str(n),
                    f"{r['ref1']:.6g}",
                    f"{r['omega1']:.6g}",
                    f"{r['err1']:+.4%}",
                    f"{r['timestep'] * 1e6:.6g}",
                    f"{r['stable'] * 1e6:.6g}",
                ]
            )
    headers = ["system", "plane", "N", "hub-beam omega_1 (rad/s)", "model omega_1 (rad/s)", "error", "timestep (us)", "2/omega_max (us)"]
    print(markdown(headers, rows))
    e, m = meas[earth.name, "horizontal"], meas[moon.name, "horizontal"]
    print(
        f"\nratio earth/moon: analytic {e['ref1'] / m['ref1']:.12g}, model {e['omega1'] / m['omega1']:.12g}, "
        f"timestep moon/earth {m['timestep'] / e['timestep']:.12g}; design time scale {scales.time:.12g}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
