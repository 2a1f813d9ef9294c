"""Validation on data the fit never saw, and whether the identified model explains the log at all.

**Hold-out** (:func:`split`): the last ``fraction`` of each log's time (``--validate 0.3``) is kept
out of the fit. On it (:func:`validate`), per joint, the residual of the design (nominal) and of
the identified model:

- measured joint torques: the torque residual's RMS, and relative to the measured torque's RMS
  there; ``overall`` over every joint's samples together;
- commanded torques: the joint-angle error of forward runs, the held-out part cut into windows
  each started from its own (smoothed) state and driven by the logged commands; relative to the
  RMS of the angle's variation about its mean.

**Does the model explain the log** (:func:`assess`): three checks, each with a threshold; past any
of them the verdict is that the model cannot explain the log, with the figures, and the likely
cause named by trying each group of unknowns the fit did not have (encoder offsets, friction, the
delay, sensor biases): the one whose addition removes the most of the residual in one
Gauss-Newton step is named, if it removes at least half of it; else the design itself.

- the residual against the logs' own noise floor (commanded: over :data:`RESIDUAL_OVER_NOISE`
  times the angle noise; measured: a relative torque residual over :data:`MEASURED_RESIDUAL`);
- the correlation inflation of the residual (over :data:`INFLATION`: what is left is structure,
  not noise);
- the validation gap: the identified model's held-out residual over :data:`VALIDATION_GAP` times
  its residual on the fitted data.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.identify.cleaning import MIN_SEGMENT
from equiv_bench.identify.logs import Channel, Log

RESIDUAL_OVER_NOISE = 3.0
MEASURED_RESIDUAL = 0.15
INFLATION = 10.0
VALIDATION_GAP = 2.0
#: A candidate group is the likely cause when one Gauss-Newton step with it removes this share of the residual's square.
LIKELY = 0.5


def _cut(c: Channel, a: float, b: float) -> Channel:
    m = (c.t >= a) & (c.t <= b)
    return Channel(c.t[m], c.values[m])


def split(logs: Sequence[Log], fraction: float) -> tuple[list[Log], list[Log]]:
    """``(fit, held out)``: the last ``fraction`` of each log's time held out (``fraction`` 0: nothing).

    ``logs`` may be pieces of one log (cut at its gaps, :mod:`~equiv_bench.identify.cleaning`): the
    cut is at ``t0 + (1 - fraction)(t1 - t0)`` of the whole log (its pieces share a source); a piece
    across it is cut in two."""
    if not (0 <= fraction < 1) or not math.isfinite(fraction):
        raise InputError("<argument>", "--validate", fraction, "a fraction of each log to hold out, 0 <= f < 1 (0: none)")
    if fraction == 0:
        return list(logs), []
    spans: dict[str, tuple[float, float]] = {}
    for lg in logs:
        a, b = lg.span
        lo, hi = spans.get(lg.source, (a, b))
        spans[lg.source] = (min(lo, a), max(hi, b))
    fit, held = [], []
    for lg in logs:
        t0, t1 = spans[lg.source]
        cut = t0 + (1 - fraction) * (t1 - t0)
        a = replace(lg, q=_cut(lg.q, -math.inf, cut), tau=_cut(lg.tau, -math.inf, cut), qd=_cut(lg.qd, -math.inf, cut) if lg.qd is not None else None)
        b = replace(lg, q=_cut(lg.q, cut, math.inf), tau=_cut(lg.tau, cut - lg.tau.period, math.inf), qd=_cut(lg.qd, cut, math.inf) if lg.qd is not None else None)
        fit += [a] if len(a.q.t) >= MIN_SEGMENT and len(a.tau.t) >= 2 else []
        held += [b] if len(b.q.t) >= MIN_SEGMENT and len(b.tau.t) >= 2 else []
    for source in spans:
        if not any(lg.source == source for lg in fit) or not any(lg.source == source for lg in held):
            n = sum(len(lg.q.t) for lg in logs if lg.source == source)
            raise InputError(source, "--validate", fraction, f"a log long enough to hold out {fraction:.0%} of it ({n} angle samples; at least {MIN_SEGMENT} on each side)")
    return fit, held


@dataclass
class Validation:
    """The held-out residuals, per joint, of the design and of the identified model."""

    fraction: float
    joints: list[str]
    kind: str  #: "measured" (torque) or "commanded" (joint angle)
    rms: dict[str, list[float]]  #: nominal, identified
    relative: dict[str, list[float]]
    overall: dict[str, float]
    fit_relative: float = math.nan  #: the identified model's overall relative residual on the fitted data

    @property
    def beats_nominal(self) -> list[bool]:
        return [i < n for i, n in zip(self.relative["identified"], self.relative["nominal"], strict=True)]

    @property
    def gap(self) -> float:
        return self.overall["identified"] / self.fit_relative if self.fit_relative > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        return {
            "fraction": self.fraction,
            "joints": self.joints,
            "residual": "joint torque (N*m)" if self.kind == "measured" else "joint angle of forward runs (rad)",
            "rms": self.rms,
            "relative": self.relative | {"overall": self.overall},
            "relative_meaning": (
                "the residual RMS over the measured torque RMS on the held-out part, per joint; overall: over all joints' samples together"
                if self.kind == "measured"
                else "the angle error RMS over the RMS of the measured angle about its mean on the held-out part; overall: all joints together"
            ),
            "fit_relative_identified": self.fit_relative,
            "beats_nominal": self.beats_nominal,
        }

    def lines(self) -> list[str]:
        what = "torque" if self.kind == "measured" else "angle"
        out = [f"  validation on the last {self.fraction:.0%} of the log (never fitted), {what} residual relative to the measured:"]
        out.append(f"    {'joint':<12} {'nominal':>9} {'identified':>11}")
        for j, name in enumerate(self.joints):
            out.append(f"    {name:<12} {self.relative['nominal'][j]:>9.2%} {self.relative['identified'][j]:>11.2%}")
        out.append(f"    {'overall':<12} {self.overall['nominal']:>9.2%} {self.overall['identified']:>11.2%}")
        return out


def _relative(residual: np.ndarray, reference: np.ndarray) -> tuple[list[float], list[float], float]:
    rms = np.sqrt(np.mean(residual**2, axis=0))
    ref = np.sqrt(np.mean(reference**2, axis=0))
    rel = rms / np.where(ref > 0, ref, np.inf)
    overall = float(np.sqrt(np.sum(residual**2) / np.sum(reference**2))) if np.sum(reference**2) > 0 else math.inf
    return rms.tolist(), rel.tolist(), overall


def validate(ident: Any, held: Sequence[Log], fraction: float) -> Validation:
    """The held-out residuals of the design and the identified model (module docstring)."""
    problem = ident.problem
    nominal = getattr(problem, "nominal_values", None)
    design_values = nominal(ident.estimates) if nominal else {e.unknown.name: e.unknown.design for e in ident.estimates}
    values = ident.values()
    rms: dict[str, list[float]] = {}
    rel: dict[str, list[float]] = {}
    overall: dict[str, float] = {}
    if problem.kind == "measured":
        for key, v in (("nominal", design_values), ("identified", values)):
            measured, model = problem.held_out_torque(held, v)
            rms[key], rel[key], overall[key] = _relative(measured - model, measured)
        fit_measured = problem.tau
        fit_model = problem.predicted(values)
        fit_relative = _relative(fit_measured - fit_model, fit_measured)[2]
    else:
        for key, v in (("nominal", design_values), ("identified", values)):
            rms[key], rel[key], overall[key] = _forward_error(problem, held, v)
        fit_relative = _forward_error(problem, problem.logs, values)[2]  # the same measure on the fitted data
    return Validation(fraction, list(problem.design.joint_names), problem.kind, rms, rel, overall, fit_relative)


def _forward_error(problem: Any, logs: Sequence[Log], values: dict[str, float]) -> tuple[list[float], list[float], float]:
    """Joint-angle error of forward runs over ``logs``: windows as the fit's, each started from its own smoothed
    state (the encoder offsets of ``values`` taken out), driven by the logged commands; against the angles' spread."""
    from equiv_bench.identify.fit import Problem

    runs = Problem(problem.design, logs, problem.unknowns, timestep=problem.h, window=problem.nstep * problem.h, threads=problem.threads)
    try:
        starts = runs.start_vector()[runs.P :].reshape(runs.W, 2 * runs.n)
        starts[:, : runs.n] -= runs.offset_vector(values)[None, :]
        x = np.concatenate([[values.get(n, u.design) for n, u in zip(runs.names, runs.unknowns, strict=True)], starts.ravel()])
        measured = np.concatenate([w.q for w in runs.windows])
        return _relative(runs.residual(x).reshape(-1, runs.n), measured - measured.mean(axis=0))
    finally:
        runs.close()


# ------------------------------------------------------------------ does the model explain the log
@dataclass
class Assessment:
    explained: bool
    reasons: list[str] = field(default_factory=list)
    likely: str | None = None
    figures: dict[str, float] = field(default_factory=dict)

    @property
    def banner(self) -> str:
        if self.explained:
            return "IDENTIFIED: the model explains the log (residual at its noise floor, uncorrelated" + (", held-out data too)" if "validation_gap" in self.figures else ")")
        cause = f"; likely cause: {self.likely}" if self.likely else ""
        return f"THE MODEL CANNOT EXPLAIN THE LOG: {'; '.join(self.reasons)}{cause}"

    def to_dict(self) -> dict[str, Any]:
        return {"explained": self.explained, "banner": self.banner, "reasons": self.reasons, "likely_cause": self.likely, "figures": self.figures}


#: Groups of unknowns a fit may lack, tried as the likely cause, by the role or name pattern of their unknowns.
CAUSES: dict[str, str] = {
    "an encoder offset": "offset",
    "joint friction the model lacks": "friction",
    "a transport delay": "delay",
    "a torque sensor bias": "bias",
}


def _group(u: Any) -> str | None:
    if u.role == "offset":
        return "an encoder offset"
    if u.role == "delay":
        return "a transport delay"
    if u.name.endswith(("torque_bias", "_bias")):
        return "a torque sensor bias"
    if u.name.endswith((".damping", ".frictionloss")) or (u.name[:2] in ("cv", "fc") and u.name[2:].isdigit()):
        return "joint friction the model lacks"
    return None


def assess(ident: Any, validation: Validation | None, candidates: dict[str, Any]) -> Assessment:
    """Whether the identified model explains the log, and if not the likely cause (module docstring)."""
    problem = ident.problem
    r = problem.residual(ident.x) if problem.kind == "commanded" else problem.residual_of(ident.values())
    noise = problem.noise_floor()
    figures: dict[str, float] = {"correlation_inflation": ident.inflation}
    reasons = []
    if problem.kind == "commanded":
        ratio = float(np.sqrt(np.mean(r**2))) / noise if noise > 0 else math.nan
        figures["residual_over_noise"] = ratio
        if ratio > RESIDUAL_OVER_NOISE:
            reasons.append(f"the residual is {ratio:.3g} times the log's noise floor ({noise:.2g} rad; a right model reaches it)")
    else:
        rel = float(np.sqrt(np.sum((problem.tau - problem.predicted(ident.values())) ** 2) / np.sum(problem.tau**2)))
        figures["relative_residual"] = rel
        if rel > MEASURED_RESIDUAL:
            reasons.append(f"{rel:.1%} of the measured torque is left unexplained (over {MEASURED_RESIDUAL:.0%})")
    inflation = ident.inflation if problem.kind == "commanded" else _decimated_inflation(problem, r)
    figures["correlation_inflation" if problem.kind == "commanded" else "correlation_inflation_decimated"] = inflation
    if inflation > INFLATION:
        what = "" if problem.kind == "commanded" else ", one smoothing window apart"
        reasons.append(f"the residual is correlated (its variance inflation{what} is {inflation:.3g}, over {INFLATION:g}: structure, not noise)")
    if validation is not None:
        figures["validation_gap"] = validation.gap
        if validation.gap > VALIDATION_GAP:
            reasons.append(f"on held-out data the residual is {validation.gap:.3g} times the fitted one (over {VALIDATION_GAP:g})")
    if not reasons:
        return Assessment(True, [], None, figures)
    return Assessment(False, reasons, _likely_cause(ident, candidates, r), figures)


def _decimated_inflation(problem: Any, r: np.ndarray) -> float:
    """Measured torques: the residual's correlation inflation at samples one smoothing window apart. The
    smoothing filter alone correlates the residual over its window (white noise through it has an
    inflation of tens); samples a window apart are nearly independent unless the residual has structure."""
    from equiv_bench.identify.identify import MAX_LAG, long_run_inflation

    stride = max(1, int(problem.filter_stride))
    rows = r.reshape(-1, problem.n)
    kept = [p[::stride] for p in np.split(rows, np.cumsum(problem.chunk_sizes())[:-1])]
    count = sum(len(p) for p in kept)
    return long_run_inflation(kept, lags=max(1, min(MAX_LAG, count // 10)))


def _likely_cause(ident: Any, candidates: dict[str, Any], r: np.ndarray) -> str | None:
    """The group of unknowns the fit lacked whose addition removes most of the residual in one Gauss-Newton step."""
    problem = ident.problem
    if problem.kind == "measured":
        return _likely_measured(ident, r)
    have = set(problem.names)
    groups: dict[str, list[Any]] = {}
    for u in candidates.values():
        g = _group(u)
        applies = u.role not in ("offset", "delay") if problem.kind == "measured" else u.role != "bias"
        if g is not None and u.name not in have and applies:
            groups.setdefault(g, []).append(u)
    if not groups:
        return "the design itself (no group of unknowns the fit lacked explains the residual): another arm, or a model error beyond its unknowns"
    free = [i for i in range(len(ident.x)) if i >= problem.P or problem.names[i] in ident.free]
    base = problem.jacobian(ident.x, r)[:, free]
    D = problem.scale_vector()[free]
    best, gain = None, 0.0
    for name, extra in groups.items():
        J = np.hstack([base * D[None, :], _extra_columns(ident, extra, r)])
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        left = r + J @ step
        share = 1 - float(left @ left) / float(r @ r) if r @ r > 0 else 0.0
        if share > gain:
            best, gain = name, share
    if best is None or gain < LIKELY:
        return f"the design itself (adding {', '.join(groups)} removes at most {gain:.0%} of the residual): another arm, or a model error beyond its unknowns"
    extra = {u.name for u in groups[best]}
    return f"{best} ({gain:.0%} of the residual goes with {', '.join(sorted(extra)[:4])}{' ...' if len(extra) > 4 else ''} free: --unknowns auto,{','.join(sorted(extra)[:2])})"


def _likely_measured(ident: Any, r: np.ndarray) -> str | None:
    """Measured torques: the group of joint terms the fit lacked whose (linear) columns remove most of the residual."""
    problem = ident.problem
    A, names = problem.columns()
    A = A * problem.weights[0]
    have = set(problem.names)
    base = [k for k, nm in enumerate(names) if nm.startswith("pi:") or nm in have]
    groups = {"joint friction the model lacks": (".damping", ".frictionloss"), "a torque sensor bias": (".torque_bias",), "rotor inertia": (".armature",)}
    best, gain = None, 0.0
    for label, suffixes in groups.items():
        extra = [k for k, nm in enumerate(names) if nm.endswith(suffixes) and nm not in have]
        if not extra:
            continue
        M = A[:, base + extra]
        step = np.linalg.lstsq(M, r, rcond=None)[0]
        left = r - M @ step
        share = 1 - float(left @ left) / float(r @ r) if r @ r > 0 else 0.0
        if share > gain:
            best, gain = label, share
    if best is None or gain < LIKELY:
        return "the design itself (no group of joint terms the fit lacked explains the residual): another arm, unmodelled dynamics, or a delay between the torque and angle channels"
    return f"{best} ({gain:.0%} of the residual goes with it: --unknowns auto)"


def _extra_columns(ident: Any, extra: Sequence[Any], r: np.ndarray) -> np.ndarray:
    """Scaled Jacobian columns of unknowns the fit did not have, at the optimum (their design values)."""
    problem = ident.problem
    cols = []
    if problem.kind == "measured":
        for u in extra:
            v = ident.values() | {u.name: u.design + 1e-6 * u.scale}
            moved = ((problem.tau - problem.predicted(v)) * problem.weights).ravel()
            cols.append((moved - r) / 1e-6)
        return np.stack(cols, axis=1)
    from equiv_bench.identify.fit import Problem

    wider = Problem(problem.design, problem.logs, [*problem.unknowns, *extra], timestep=problem.h, window=problem.nstep * problem.h, threads=problem.threads)
    try:
        values = ident.values() | {u.name: u.design for u in extra}
        xw = np.concatenate([[values[n] for n in wider.names], ident.x[problem.P :]])
        J = wider.jacobian(xw, wider.residual(xw))
        D = wider.scale_vector()
        return np.stack([J[:, wider.names.index(u.name)] * D[wider.names.index(u.name)] for u in extra], axis=1)
    finally:
        wider.close()
