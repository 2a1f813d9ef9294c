"""The identified prototype against the flight arm: pi groups, their effect on the motion, compensation.

Given an experiment whose system 1 is the flight arm and system 2 the prototype's design:

- **Pi groups** of the as-built prototype (the design with the identified values) against the
  flight arm's, on the flight arm's base; each group's interval is the parameter intervals
  propagated to first order (statistical part through the covariance, step-error part added).
- **Effect on the motion** (Sec. IV.A): ``S_j(tau) = d y_hat / d p_j`` for every identified
  parameter (and the delay), by central differences of the experiment's prototype side simulated
  as built (:func:`~equiv_bench.identify.prototype.run_prototype`), for the nondimensional angles,
  velocities and commanded torques. The effect of parameter j is ``S_j (p_j - p_j(design))``, its
  uncertainty ``|S_j| h_j`` (``h_j`` the interval half-width); groups are ranked by the largest
  effect on the angles. This is the paper's sensitivity, taken at the as-built point and per
  parameter (so friction the design lacks, whose Pi is 0 there, has one too).
- **Compensation** (Eq. 25) configured from the identified model: the experiment run with the
  identified prototype as system 2's plant and ``compensation: true`` (the controller's design
  model stays the nominal one), and the same without compensation as the negative control.
  With a zero-order hold the compensation computed at a sample instant is held over the period
  while the state moves, so it is exact only when applied every step: that run is made too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.stats

from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import resample
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.runner import Prepared, run
from equiv_bench.identify.identify import each_alpha
from equiv_bench.identify.prototype import run_prototype
from equiv_bench.identify.timing import Timing
from equiv_bench.identify.unknowns import DELAY, as_built
from equiv_bench.similitude.pi_groups import pi_groups
from equiv_bench.similitude.system import System

CHANNELS = ("q", "qd", "torque")
#: Relative step of the central differences (of max(|p|, scale)).
SENSITIVITY_STEP = 1e-3


@dataclass(frozen=True)
class Identified:
    """What an identification says, as predict and the flight comparison need it (SI)."""

    design: System
    values: dict[str, float]  #: every estimated unknown (identified or held), the delay included
    intervals: dict[str, float]  #: total half-widths of the identified ones (95% together, plus step error)
    statistical: dict[str, float]
    step_error: dict[str, float]
    covariance: np.ndarray  #: statistical, in ``free`` order
    free: list[str]
    scales: dict[str, float]
    residual_rms: np.ndarray  #: (n,) rad

    @property
    def delay(self) -> float:
        return self.values.get(DELAY, 0.0)

    @property
    def system(self) -> System:
        return as_built(self.design, self.values, name=f"{self.design.name}_as_built")

    def check_design(self, nominal: System, source: str) -> None:
        """InputError unless ``nominal`` (the experiment's prototype design) is the design identified from."""
        mine, theirs = self.design.values(), nominal.values()
        odd = [k for k in set(mine) | set(theirs) if not math.isclose(mine.get(k, 0.0), theirs.get(k, 0.0), rel_tol=1e-9, abs_tol=0.0)]
        if odd:
            raise InputError(source, "system2", nominal.name, f"the design the identification started from ({self.design.source}; differs in {', '.join(sorted(odd))})")


@dataclass
class Sensitivity:
    tau: np.ndarray
    at: dict[str, np.ndarray]  #: the as-built prototype's channels (nondimensional)
    d: dict[str, dict[str, np.ndarray]]  #: parameter -> channel -> d y_hat / d p (per SI unit), on ``tau``
    step: dict[str, float]
    runs: int

    def effect(self, ident: Identified, channel: str = "q") -> np.ndarray:
        """``sum_j S_j (p_j - p_j(design))``: first-order difference of the as-built prototype from its design."""
        out = np.zeros_like(self.at[channel])
        for name, d in self.d.items():
            out += d[channel] * (ident.values[name] - _design_value(ident, name))
        return out

    def uncertainty(self, ident: Identified, channel: str = "q") -> np.ndarray:
        """``sum_j |S_j| h_j``: first-order effect of the intervals."""
        out = np.zeros_like(self.at[channel])
        for name, d in self.d.items():
            out += np.abs(d[channel]) * ident.intervals[name]
        return out


def _design_value(ident: Identified, name: str) -> float:
    return 0.0 if name == DELAY else ident.design.get(name, 0.0)


def _channels(nd: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {c: nd[c] for c in CHANNELS}


def sensitivities(prepared: Prepared, ident: Identified, *, label: str = "system2", progress: Any = None) -> Sensitivity:
    """``d y_hat / d p_j`` at the as-built point for every identified parameter and the delay (central differences)."""
    nominal = prepared.sides[label].nominal
    base_values = dict(ident.values)
    at = run_prototype(prepared, as_built(nominal, base_values), Timing(delay=ident.delay), label=label)
    tau = at.nondimensional["tau"]
    d: dict[str, dict[str, np.ndarray]] = {}
    steps: dict[str, float] = {}
    runs = 1
    for name in ident.intervals:
        p = base_values[name]
        h = SENSITIVITY_STEP * max(abs(p), ident.scales.get(name, 0.0))
        lo = p - h if p - h > 0 else p  # one-sided at a physical bound (friction, delay at 0)
        out = []
        for v in (p + h, lo):
            if v == p:
                out.append(_channels(at.nondimensional))
                continue
            vals = base_values | {name: v}
            r = run_prototype(prepared, as_built(nominal, vals), Timing(delay=vals.get(DELAY, 0.0)), label=label)
            out.append({c: resample(r.nondimensional["tau"], r.nondimensional[c], tau) for c in CHANNELS})
            runs += 1
            if progress is not None:
                progress(1)
        d[name] = {c: (out[0][c] - out[1][c]) / (p + h - lo) for c in CHANNELS}
        steps[name] = h
    return Sensitivity(tau, _channels(at.nondimensional), d, steps, runs)


# ------------------------------------------------------------------ pi groups
def pi_group_table(flight: System, ident: Identified, sens: Sensitivity | None) -> list[dict[str, Any]]:
    """Every pi group: flight arm, as-built prototype, deviation and its interval, effect on q_hat; ranked by effect."""
    base = flight.base
    proto = ident.system
    g_flight = {g.name: g for g in pi_groups(flight, base)}
    g_proto = {g.name: g for g in pi_groups(proto, base)}
    grad = _pi_gradients(ident, base)
    z = float(scipy.stats.norm.ppf(1 - each_alpha(len(ident.free)) / 2))  # the parameters' own level
    cov = ident.covariance
    rows = []
    for name in dict.fromkeys([*g_flight, *g_proto]):
        f = g_flight[name].value if name in g_flight else 0.0
        p = g_proto[name].value if name in g_proto else 0.0
        gvec = np.array([grad[k].get(name, 0.0) for k in ident.free])
        stat = z * math.sqrt(max(float(gvec @ cov @ gvec), 0.0)) if len(gvec) else 0.0
        step = sum(abs(grad[k].get(name, 0.0)) * ident.step_error.get(k, 0.0) for k in ident.free)
        row: dict[str, Any] = {
            "group": f"Pi_{name}",
            "form": (g_proto.get(name) or g_flight[name]).form,
            "flight": f,
            "as_built": p,
            "deviation": p - f,
            "relative_deviation": (p - f) / abs(f) if f else (None if p == 0 else math.inf),
            "interval": stat + step,
            "identified": name in ident.intervals,
        }
        if sens is not None and name in sens.d:
            e = sens.d[name]["q"] * (ident.values[name] - _design_value(ident, name))
            row["effect_q_hat_rad"] = float(np.max(np.abs(e)))
            row["effect_interval_rad"] = float(np.max(np.abs(sens.d[name]["q"])) * ident.intervals[name])
        rows.append(row)
    if sens is not None and DELAY in sens.d:
        e = sens.d[DELAY]["q"] * ident.delay
        Omega = flight.value("Omega")
        rows.append({
            "group": "Pi_delay", "form": "delay Omega (not a parameter of the arm: its controller's)",
            "flight": 0.0, "as_built": ident.delay * ident.design.value("Omega"), "deviation": ident.delay * ident.design.value("Omega"),
            "relative_deviation": None if ident.delay == 0 else math.inf,
            "interval": ident.intervals[DELAY] * ident.design.value("Omega"), "identified": True,
            "effect_q_hat_rad": float(np.max(np.abs(e))),
            "effect_interval_rad": float(np.max(np.abs(sens.d[DELAY]["q"])) * ident.intervals[DELAY]),
            "flight_Omega": Omega,
        })  # fmt: skip
    rows.sort(key=lambda r: -(r.get("effect_q_hat_rad") or 0.0))
    for rank, r in enumerate(rows, 1):
        r["rank"] = rank if "effect_q_hat_rad" in r else None
    return [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()} for r in rows]


def _pi_gradients(ident: Identified, base: tuple[str, ...]) -> dict[str, dict[str, float]]:
    """``d Pi / d p_k`` for every free parameter k (forward differences on the as-built system)."""
    g0 = {g.name: g.value for g in pi_groups(ident.system, base)}
    out: dict[str, dict[str, float]] = {}
    for k in ident.free:
        if k == DELAY:
            out[k] = {}
            continue
        h = 1e-7 * max(abs(ident.values[k]), ident.scales.get(k, 0.0))
        moved = as_built(ident.design, ident.values | {k: ident.values[k] + h})
        g1 = {g.name: g.value for g in pi_groups(moved, base)}
        out[k] = {name: (g1.get(name, 0.0) - g0.get(name, 0.0)) / h for name in g1}
    return out


# ------------------------------------------------------------------ compensation
def compensation_check(exp: Experiment, ident: Identified) -> dict[str, Any]:
    """Eq. 25 from the identified model: the identified prototype under compensation vs the flight arm, and without."""
    values = ident.system.to_dict()["parameters"]
    changed = {k: v for k, v in values.items() if k not in ident.design.parameters or ident.system.value(k) != ident.design.value(k)}
    out: dict[str, Any] = {"plant": "the identified as-built prototype (system 2), its controller designed on the nominal system"}
    cases = [("compensated", True, exp.controller.period), ("uncompensated", False, exp.controller.period)]
    if exp.controller.period is not None:  # Eq. 25 is exact only where it is applied: every step
        cases.append(("compensated_every_step", True, None))
    for key, compensate, period in cases:
        ref = exp.system2.model_copy(update={"set": dict(exp.system2.set) | changed, "errors": {}})
        controller = exp.controller.model_copy(update={"compensation": compensate, "period": period})
        e = exp.model_copy(update={"system2": ref, "controller": controller, "tolerances": None})
        r = run(e)
        out[key] = {
            "verdict": r.verdict.text,
            "equivalent": r.equivalent,
            "motion_equivalent": r.verdict.motion_equivalent,
            "channels": {c: v.to_dict() for c, v in r.verdict.channels.items()},
        }
    out["delay_note"] = (
        f"the transport delay ({ident.delay:.3g} s) is hardware timing, which Eq. 25 does not compensate; "
        "its effect on the motion is in the ranking (Pi_delay)"
    )
    out["set"] = changed
    return out
