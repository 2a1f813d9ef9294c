"""Convergence and accuracy of the flexible link's hinge chain against the analytic hub-beam (Eq. 4-5).

Run: ``.venv/bin/python benchmarks/flexible_convergence.py`` (about five minutes, most of it the
uniform 40-segment step responses; ``--parts`` to choose, ``--hinge-scan`` adds the scan below).
Prints, as Markdown tables (docs/flexible_link.md quotes them):

1. ``uniform``: the Earth link (paper Table 4), horizontal plane, uniform chain, for N = 4 ... 40
   segments: the first and second flexible frequencies and their relative errors, the local order
   ``log(e_prev / e) / log(N / N_prev)``, the fastest mode, the stability limit ``2 / omega_max``
   (Euler and implicitfast alike) and the default timestep; the same first-frequency errors for
   the two other hinge layouts (full segments with a clamp spring of ``2 E I / dl``, and the naive
   ``E I / dl``), with the fitted slopes of ``log|error|`` against ``log N``;
2. ``modal``: the first three frequency errors and the default step of both discretisations;
3. ``targets``: for hub ratios 0.1, 1 and 10 (``Ih1 = Ih2 = eta rho l^3`` on the Earth link) and
   N = 4, 5, 6, 10 of each discretisation (and the uniform 40): the first three frequency errors,
   the MAC of the first three shapes at the segment nodes, the static tip deflection, and the step
   response's largest error over ten periods of the first mode against the modal superposition,
   at the model's own step and at a sixteenth of it (the rest is the integrator);
4. ``earth_moon``: the Earth and Moon links as shipped, and the ratio of their first frequencies
   against the design's time scale;
5. ``--hinge-scan``: the modal layout's joint position (a fraction of each segment, 0.30-0.50)
   against the worst third-mode MAC, the linear chain's step-response error (its own modal
   superposition against the hub-beam's: the discretisation alone) and the fastest mode, at 5 and
   6 segments over hub ratios 0.1, 1, 10.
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
from equiv_bench.models.hub_beam import HubBeam  # noqa: E402
from equiv_bench.models.link_checks import analytic_compliance, shape_macs, static_compliance, step_response  # noqa: E402
from equiv_bench.models.modal_fit import bending_fit, bending_matrices, hinge_positions  # noqa: E402
from equiv_bench.models.timestep import stable_limit  # noqa: E402
from equiv_bench.similitude.design import load_design  # noqa: E402
from equiv_bench.similitude.system import System, load_system, read_yaml, system_from_dict  # noqa: E402

SEGMENTS = (4, 5, 6, 8, 10, 12, 16, 20, 24, 32, 40)
EARTH = ROOT / "experiments/systems/flexible_link_earth.yaml"
MOON = ROOT / "experiments/systems/flexible_link_moon.yaml"
DESIGN = ROOT / "experiments/designs/flexible_link_moon.yaml"


def measure(system: System, n: int, layout: str = "midpoint", plane: str = "horizontal", discretisation: str | None = None) -> dict[str, float]:
    """Model and analytic frequencies of one plane (the first three), the fastest mode and the default step.

    ``discretisation`` defaults to the system's.
    """
    model = flexible_link_spec(system, n, layout=layout, discretisation=discretisation).compile()
    w = plane_frequencies(model)[plane]
    w = w[w > 0]
    ref = hub_beams_from_model(model)[plane].omegas(3)
    omega_max = float(np.concatenate(list(plane_frequencies(model).values())).max())
    out: dict[str, float] = {"N": n, "omega_max": omega_max, "stable": stable_limit(omega_max), "timestep": float(model.opt.timestep)}
    for k in range(3):
        out[f"omega{k + 1}"] = float(w[k]) if len(w) > k else math.nan
        out[f"ref{k + 1}"] = float(ref[k])
        out[f"err{k + 1}"] = float(w[k] / ref[k] - 1) if len(w) > k else math.nan
    return out


def link(eta1: float, eta2: float, base: Path | None = None, **options: object) -> System:
    """The Earth link (or ``base``) with the hub ratios ``Ih_j / (rho l^3) = eta_j`` and these options."""
    data = read_yaml(base or EARTH)
    probe = system_from_dict(data)
    rho_l3 = probe.value("rho") * probe.value("l") ** 3
    data["parameters"] = dict(data["parameters"]) | {"Ih1": f"{eta1 * rho_l3!r} kg*m^2", "Ih2": f"{eta2 * rho_l3!r} kg*m^2"}
    data["options"] = dict(data.get("options") or {}) | options
    return system_from_dict(data)


def targets(model_system: System, n: int, discretisation: str) -> dict[str, float]:
    """Worst over both planes: frequency errors 1-3, MAC 1-3, static error, step errors (own step, a sixteenth)."""
    model = flexible_link_spec(model_system, n, discretisation=discretisation).compile()
    beams = hub_beams_from_model(model)
    planes = plane_frequencies(model)
    macs, static, closed = shape_macs(model), static_compliance(model), analytic_compliance(model)
    fine = model.__copy__()
    fine.opt.timestep = model.opt.timestep / 16
    out: dict[str, float] = {"timestep": float(model.opt.timestep)}
    for k in range(3):
        out[f"err{k + 1}"] = max((float(planes[p][planes[p] > 0][k] / beams[p].omegas(3)[k] - 1) for p in beams), key=abs)
        out[f"mac{k + 1}"] = min(float(macs[p][k]) for p in beams)
    out["static"] = max((static[p] / closed[p] - 1 for p in beams), key=abs)
    out["step"] = max(step_response(model, p).error for p in beams)
    out["step_fine"] = max(step_response(fine, p).error for p in beams) if n <= 10 else math.nan
    return out


def chain_step_error(eta: float, n: int, fraction: float, periods: float = 10.0) -> float:
    """The linear chain's own step response (its modal superposition) against the hub-beam's, nondimensional, largest error / peak."""
    import scipy.linalg

    K, M = bending_matrices(eta, n, fraction, np.array(bending_fit(eta, 0.0, n, fraction).factors))
    lam, V = scipy.linalg.eigh(K, M)
    beam = HubBeam(E=1.0, I_area=1.0, rho=1.0, length=1.0, Ih=eta)
    t = np.linspace(0.0, periods * 2 * math.pi / beam.omegas(1)[0], 4001)
    ref = beam.tip_step_response(t, 1.0)
    lever = np.concatenate([[0.0], 1.0 - hinge_positions(n, fraction)])  # tip deflection in the hub frame: sum phi_k (1 - s_k)
    flex = lam > 1e-9 * lam.max()
    amp = V[0, flex] * (lever @ V[:, flex]) / lam[flex]  # torque on the hub dof, unit
    w = amp @ (1.0 - np.cos(np.outer(np.sqrt(lam[flex]), t)))
    return float(np.abs(w - ref).max() / np.abs(ref).max())


def slope(ns: list[int], errs: list[float]) -> float:
    """Least-squares slope of ``log|e|`` against ``log N``, negated (the convergence order)."""
    return float(-np.polyfit(np.log(ns), np.log(np.abs(errs)), 1)[0])


def markdown(headers: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---:" for _ in headers) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


PARTS = ("uniform", "modal", "targets", "earth_moon")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, nargs="*", default=list(SEGMENTS), help="segment counts (default: 4 ... 40)")
    parser.add_argument("--parts", default=",".join(PARTS), help=f"what to print (default: {','.join(PARTS)})")
    parser.add_argument("--hinge-scan", action="store_true", help="also scan the modal layout's joint position")
    args = parser.parse_args(argv)
    parts = set(args.parts.split(","))
    earth, moon = load_system(EARTH), load_system(MOON)
    ns = sorted(args.segments)
    if "uniform" in parts:
        uniform_tables(earth, ns)
    if "modal" in parts:
        modal_table(earth, ns)
    if "targets" in parts:
        targets_table()
    if "earth_moon" in parts:
        earth_moon_table(earth, moon)
    if args.hinge_scan:
        hinge_scan()
    return 0


def uniform_tables(earth: System, ns: list[int]) -> None:
    ref = measure(earth, ns[0], discretisation="uniform")["ref1"]
    print(f"## Earth link, horizontal plane (uniform, midpoint layout): error against the hub-beam value {ref:.6g} rad/s\n")
    rows, prev = [], None
    res = [measure(earth, n, discretisation="uniform") for n in ns]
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

    print("## First-frequency error of each uniform hinge layout (Earth link, horizontal plane)\n")
    by_layout = {layout: [measure(earth, n, layout, discretisation="uniform") for n in ns] for layout in LAYOUTS}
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


def modal_table(earth: System, ns: list[int]) -> None:
    print("## The two discretisations: first three frequency errors and the default step (Earth link, horizontal plane)\n")
    rows = []
    for n in ns:
        u, m = measure(earth, n, discretisation="uniform"), measure(earth, n, discretisation="modal")
        rows.append(
            [str(n)]
            + [f"{u[f'err{k}']:+.4%}" for k in (1, 2, 3)]
            + [f"{u['timestep'] * 1e6:.4g}"]
            + [f"{m[f'err{k}']:+.1e}" for k in (1, 2, 3)]
            + [f"{m['timestep'] * 1e6:.4g}", f"{m['omega_max']:.5g}"]
        )
    headers = ["N", "uniform: error 1", "error 2", "error 3", "timestep (us)", "modal: error 1", "error 2", "error 3", "timestep (us)", "omega_max (rad/s)"]
    print(markdown(headers, rows))
    print()


def targets_table() -> None:
    print("## Against the hub-beam: frequencies, shapes, static and step responses (worst of the two planes)\n")
    rows = []
    for eta in (0.1, 1.0, 10.0):
        system = link(eta, eta)
        for disc, ns in (("modal", (4, 5, 6, 10)), ("uniform", (4, 5, 6, 10, 40))):
            for n in ns:
                r = targets(system, n, disc)
                fine = "" if math.isnan(r["step_fine"]) else f"{r['step_fine']:.3%}"
                rows.append(
                    [f"{eta:g}", disc, str(n)]
                    + [f"{r[f'err{k}']:+.4%}" for k in (1, 2, 3)]
                    + [f"{r[f'mac{k}']:.4f}" for k in (1, 2, 3)]
                    + [f"{r['static']:+.3%}", f"{r['step']:.3%}", fine, f"{r['timestep'] * 1e6:.4g}"]
                )
                print(f"  eta {eta:g} {disc} N = {n} done", file=sys.stderr)
    headers = ["hub ratio", "layout", "N", "error 1", "error 2", "error 3", "MAC 1", "MAC 2", "MAC 3", "static", "step", "step at h/16", "h (us)"]
    print(markdown(headers, rows))
    print(
        "\nstep: largest |tip deflection - modal superposition| over ten periods of the first mode, relative to its peak "
        "(gravity and damping off, peak 1e-4 l), at the model's default step h; the targets: errors 0.1%, MAC 0.99, static 0.5%, step 1%\n"
    )


def earth_moon_table(earth: System, moon: System) -> None:
    print("## Earth and Moon links as shipped\n")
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
                    f"{system.options['discretisation']}, {n}",
                    f"{r['ref1']:.6g}",
                    f"{r['omega1']:.6g}",
                    f"{r['err1']:+.1e}",
                    f"{r['timestep'] * 1e6:.6g}",
                    f"{r['stable'] * 1e6:.6g}",
                ]
            )
    headers = ["system", "plane", "layout, N", "hub-beam omega_1 (rad/s)", "model omega_1 (rad/s)", "error", "timestep (us)", "2/omega_max (us)"]
    print(markdown(headers, rows))
    e, m = meas[earth.name, "horizontal"], meas[moon.name, "horizontal"]
    print(
        f"\nratio earth/moon: analytic {e['ref1'] / m['ref1']:.12g}, model {e['omega1'] / m['omega1']:.12g}, "
        f"timestep moon/earth {m['timestep'] / e['timestep']:.12g}; design time scale {scales.time:.12g}\n"
    )


def hinge_scan() -> None:
    print("## The modal layout's joint position (worst over hub ratios 0.1, 1, 10)\n")
    rows = []
    for fraction in np.round(np.arange(0.30, 0.501, 0.02), 2):
        row = [f"{fraction:.2f}"]
        for n in (5, 6):
            macs, steps, wmax, spread = [], [], [], []
            for eta in (0.1, 1.0, 10.0):
                model = flexible_link_spec(link(eta, eta), n, discretisation="modal", hinge_fraction=float(fraction)).compile()
                macs.append(float(shape_macs(model)["horizontal"][2]))
                steps.append(chain_step_error(eta, n, float(fraction)))
                wmax.append(float(np.concatenate(list(plane_frequencies(model).values())).max()))
                factors = bending_fit(eta, 0.0, n, float(fraction)).factors
                spread += [min(factors), max(factors)]
            row += [f"{min(macs):.4f}", f"{max(steps):.3%}", f"{min(spread):.2f}-{max(spread):.2f}", f"{max(wmax):.5g}"]
        rows.append(row)
        print(f"  fraction {fraction:.2f} done", file=sys.stderr)
    headers = ["joint at", "N = 5: MAC 3", "step (chain)", "stiffness / uniform", "omega_max", "N = 6: MAC 3", "step (chain)", "stiffness / uniform", "omega_max"]
    print(markdown(headers, rows))
    print()


if __name__ == "__main__":
    raise SystemExit(main())
