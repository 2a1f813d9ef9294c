"""``modes``: natural frequencies of a model at rest, beside the analytic hub-beam values.

The model is linearised at ``qpos0`` with gravity off and the actuators passive
(:mod:`equiv_bench.models.modes`). For a flexible link (a model whose ``<custom>`` field
``equiv_kind`` is ``flexible_link``) the modes are split into the decoupled planes (horizontal:
``joint1`` and ``bend*_z``; vertical: ``joint2`` and ``bend*_y``; torsion: ``twist*``) and each
bending mode is shown beside the analytic hub-beam frequency (Eq. 4-5, :mod:`equiv_bench.models.hub_beam`)
of its plane, with the relative error and the MAC of its shape against the analytic shape at
the segment nodes; then each plane's static tip deflection under a tip load (hub locked) beside
the closed form ``l^3 / (3 E I)`` (:mod:`equiv_bench.models.link_checks`).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.models.flexible_link import (
    analytic_torsion,
    custom_numeric,
    custom_text,
    flexible_link_spec,
    hub_beams_from_model,
    is_flexible_link,
    plane_frequencies,
)
from equiv_bench.models.link_checks import analytic_compliance, shape_macs, static_compliance
from equiv_bench.models.modes import natural_frequencies
from equiv_bench.models.timestep import integrator_name, stable_limit
from equiv_bench.output.tables import format_table, print_json
from equiv_bench.similitude.parameters import DISCRETISATIONS
from equiv_bench.similitude.system import MAX_SEGMENTS, load_system

MODEL_SUFFIXES = (".xml",)
SYSTEM_SUFFIXES = (".yaml", ".yml")
#: Rigid-body modes of the flexible link: one per hub joint, turning freely.
RIGID_JOINTS = ("joint1", "joint2")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("modes", help="natural frequencies of a model at rest (and the analytic hub-beam values of a flexible link)")
    p.add_argument("model", type=Path, metavar="MODEL_OR_SYSTEM", help="an .xml model or a .yaml system file")
    p.add_argument("--segments", type=int, metavar="N", help="segments of a flexible link built from a system file (default: the file's)")
    p.add_argument(
        "--discretisation",
        choices=DISCRETISATIONS,
        help="discretisation of a flexible link built from a system file (default: the file's; the segments stay the file's)",
    )
    p.add_argument("--count", type=int, default=6, metavar="K", help="flexible modes to show (default 6)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_modes)


def load_model(path: Path, segments: int | None = None, discretisation: str | None = None) -> mujoco.MjModel:
    """Compile an ``.xml`` model, or build the model of a ``.yaml`` system file."""
    if segments is not None and not 1 <= segments <= MAX_SEGMENTS:
        raise InputError("<argument>", "--segments", segments, f"a whole number of segments from 1 to {MAX_SEGMENTS}")
    if discretisation is not None and discretisation not in DISCRETISATIONS:
        raise InputError("<argument>", "--discretisation", discretisation, f"one of {', '.join(DISCRETISATIONS)}")
    suffix = path.suffix.lower()
    if suffix not in MODEL_SUFFIXES + SYSTEM_SUFFIXES:
        raise InputError(path, "<file>", path.suffix or path.name, "an .xml model or a .yaml system file")
    if not path.is_file():
        raise InputError(path, "<file>", str(path), "an existing .xml model or .yaml system file")
    if suffix in MODEL_SUFFIXES:
        if segments is not None:
            raise InputError("<argument>", "--segments", segments, "a system file (an .xml model has its segments built in)")
        if discretisation is not None:
            raise InputError("<argument>", "--discretisation", discretisation, "a system file (an .xml model has its discretisation built in)")
        try:
            return mujoco.MjModel.from_xml_path(str(path))
        except ValueError as exc:
            raise InputError(path, "<model>", " ".join(str(exc).split()), "a valid MJCF model") from None
    system = load_system(path)
    if system.kind == "flexible_link":
        return flexible_link_spec(system, segments, discretisation=discretisation).compile()
    for flag, value in (("--segments", segments), ("--discretisation", discretisation)):
        if value is not None:
            raise InputError("<argument>", flag, value, f"a flexible_link system ({path} is a {system.kind})")
    try:
        from equiv_bench.models import build_model

        return build_model(system)
    except ModuleNotFoundError as exc:
        raise InputError(path, "kind", system.kind, f"a kind with a model generator (importing it failed: {exc})") from None


def _joint_names(model: mujoco.MjModel) -> list[str]:
    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint#{j}" for j in range(model.njnt)]


def modes_report(model: mujoco.MjModel, count: int = 6) -> dict[str, Any]:
    """Everything ``modes`` prints, as a JSON-ready mapping."""
    omega_all = natural_frequencies(model)
    Omega = custom_numeric(model, "equiv_Omega")
    omega_max = float(omega_all.max(initial=0.0))
    integ = integrator_name(model)
    limit = stable_limit(omega_max, integ)
    report: dict[str, Any] = {
        "model": _model_name(model),
        "kind": custom_text(model, "equiv_kind"),
        "name": custom_text(model, "equiv_name"),
        "nv": int(model.nv),
        "Omega": Omega,
        "timestep": float(model.opt.timestep),
        "integrator": integ,
        "omega_max": omega_max,
        "stable_step": limit if math.isfinite(limit) else None,
        "frequencies": [float(w) for w in omega_all],
        "rigid_modes": int(np.count_nonzero(omega_all == 0.0)),
    }
    rows: list[dict[str, Any]] = []
    if is_flexible_link(model):
        segments = custom_numeric(model, "equiv_segments")
        report["segments"] = int(segments) if segments is not None else None
        report["discretisation"] = custom_text(model, "equiv_discretisation")
        planes = plane_frequencies(model)
        beams = hub_beams_from_model(model)
        flexible = sorted(
            ((float(w), plane, k) for plane, ws in planes.items() for k, w in enumerate(ws[ws > 0], start=1)),
            key=lambda t: (t[0], t[1]),
        )[:count]
        need = {plane: max((k for _, pl, k in flexible if pl == plane), default=0) for plane in planes}
        analytic: dict[str, np.ndarray] = {}
        report["analytic"] = {}
        for plane, beam in beams.items():
            analytic[plane] = beam.omegas(max(need.get(plane, 0), 1))
            report["analytic"][plane] = {
                "equation": "hub-beam, Eq. 4-5",
                "E": beam.E,
                "I": beam.I_area,
                "rho": beam.rho,
                "l": beam.length,
                "Ih": beam.Ih,
                "eta": beam.eta,
                "beta": [float(b) for b in beam.betas(len(analytic[plane]))],
                "omega": [float(w) for w in analytic[plane]],
            }
        if "torsion" in planes:
            tors = analytic_torsion(model, max(need.get("torsion", 0), 1))
            if tors is not None:
                analytic["torsion"] = tors
                report["analytic"]["torsion"] = {"equation": "clamped-free shaft", "omega": [float(w) for w in tors]}
        macs = shape_macs(model, max(need.values(), default=0)) if segments is not None else {}
        for i, (w, plane, k) in enumerate(flexible, start=1):
            ref = float(analytic[plane][k - 1]) if plane in analytic and k <= len(analytic[plane]) else None
            mac = macs.get(plane)
            rows.append(
                {
                    "mode": i,
                    "plane": plane,
                    "order": k,
                    "omega": w,
                    "omega_over_Omega": w / Omega if Omega else None,
                    "analytic": ref,
                    "relative_error": (w - ref) / ref if ref else None,
                    "mac": float(mac[k - 1]) if mac is not None and k <= len(mac) else None,
                }
            )
        report["rigid_joints"] = [n for n in _joint_names(model) if n in RIGID_JOINTS]
        compliance, closed = static_compliance(model), analytic_compliance(model)
        report["static"] = {
            plane: {
                "load": "tip torque" if plane == "torsion" else "tip force",
                "unit": "rad/(N*m)" if plane == "torsion" else "m/N",
                "model": c,
                "closed_form": closed[plane],
                "equation": "l / (G Jt)" if plane == "torsion" else "l^3 / (3 E I)",
                "relative_error": c / closed[plane] - 1.0,
            }
            for plane, c in compliance.items()
            if plane in closed
        }
    else:
        for i, w in enumerate(omega_all[omega_all > 0][:count], start=1):
            rows.append({"mode": i, "omega": float(w), "omega_over_Omega": float(w) / Omega if Omega else None})
    report["modes"] = rows
    return report


def _model_name(model: mujoco.MjModel) -> str:
    """The model's name: the first string of ``names``."""
    return bytes(model.names).split(b"\0", 1)[0].decode()


def _print(report: dict[str, Any]) -> None:
    head = f"{report['model'] or '<model>'}"
    if report["kind"]:
        extra = f", {report['segments']} segments" if report.get("segments") else ""
        extra += f", {report['discretisation']}" if report.get("discretisation") else ""
        head += f" ({report['kind']}{extra})"
    head += f": {report['nv']} dofs"
    if report["Omega"]:
        head += f", Omega = {report['Omega']:.6g} 1/s"
    print(head)
    step = f"timestep {report['timestep']:.6g} s ({report['integrator']})"
    if report["stable_step"] is not None:
        step += f"; fastest mode {report['omega_max']:.6g} rad/s, stable below {report['stable_step']:.6g} s"
    print(step)
    rigid = f"{report['rigid_modes']} rigid-body mode(s) at 0 rad/s"
    if report.get("rigid_joints"):
        rigid += f" (free hub joints {', '.join(report['rigid_joints'])})"
    print(rigid)
    rows = report["modes"]
    if not rows:
        print("no flexible (non-zero) modes")
        return
    has_Omega = bool(report["Omega"])
    if report.get("analytic") is not None:
        headers = ["mode", "plane", "k", "omega (rad/s)", *(["omega/Omega"] if has_Omega else []), "analytic (rad/s)", "rel. error", "MAC"]
        table = [
            (
                r["mode"],
                r["plane"],
                r["order"],
                r["omega"],
                *([r["omega_over_Omega"]] if has_Omega else []),
                "-" if r["analytic"] is None else r["analytic"],
                "-" if r["relative_error"] is None else f"{r['relative_error']:+.4%}",
                "-" if r.get("mac") is None else f"{r['mac']:.5f}",
            )
            for r in rows
        ]
    else:
        headers = ["mode", "omega (rad/s)", *(["omega/Omega"] if has_Omega else [])]
        table = [(r["mode"], r["omega"], *([r["omega_over_Omega"]] if has_Omega else [])) for r in rows]
    print(format_table(headers, table))
    for plane, a in (report.get("analytic") or {}).items():
        if "eta" in a:
            print(f"{plane}: eta = Ih / (rho l^3) = {a['eta']:.6g}, beta = " + ", ".join(f"{b:.6g}" for b in a["beta"]))
    if report.get("static"):
        print("MAC: each mode shape against the analytic one at the segment nodes k l / N (1 = the same shape)")
        print("static tip deflection, hub locked, per unit load:")
        for plane, st in report["static"].items():
            print(
                f"  {plane} ({st['load']}): {st['model']:.6g} {st['unit']}, closed form {st['equation']} = "
                f"{st['closed_form']:.6g} {st['unit']}, rel. error {st['relative_error']:+.4%}"
            )


def cmd_modes(args: argparse.Namespace) -> int:
    if args.count < 1:
        raise InputError("<argument>", "--count", args.count, "a number of modes >= 1")
    model = load_model(args.model, args.segments, args.discretisation)
    report = modes_report(model, args.count)
    if args.json:
        print_json(report)
    else:
        _print(report)
    return 0
