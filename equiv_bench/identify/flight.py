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
  System 2's commands act the identified transport delay late (as on the prototype), so a delay that
  makes the loop unstable shows here too (:mod:`~equiv_bench.identify.stability`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import scipy.stats

from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import resample
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.runner import Prepared, prepare
from equiv_bench.identify.designs import Design, ModelDesign, SystemDesign, offset_name
from equiv_bench.identify.identify import each_alpha
from equiv_bench.identify.prototype import run_prototype
from equiv_bench.identify.stability import run_with_delay
from equiv_bench.identify.timing import Sensor, Timing
from equiv_bench.identify.unknowns import DELAY
from equiv_bench.similitude.pi_groups import pi_groups
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import Dimension

CHANNELS = ("q", "qd", "torque")
#: Relative step of the central differences (of max(|p|, scale)).
SENSITIVITY_STEP = 1e-3


@dataclass(frozen=True)
class Identified:
    """What an identification says, as predict and the flight comparison need it (SI)."""

    design: Design
    values: dict[str, float]  #: every estimated unknown (identified or held), the delay and offsets included
    intervals: dict[str, float]  #: total half-widths of the identified ones (95% together, plus step error)
    statistical: dict[str, float]
    step_error: dict[str, float]
    covariance: np.ndarray  #: statistical, in ``free`` order
    free: list[str]
    scales: dict[str, float]
    residual_rms: np.ndarray  #: (n,) rad
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)  #: each unknown's physical bounds
    designs: dict[str, float] = field(default_factory=dict)  #: each unknown's design value (0: absent from the design)
    dimensions: dict[str, Dimension] = field(default_factory=dict)  #: each unknown's dimension

    @property
    def delay(self) -> float:
        return self.values.get(DELAY, 0.0)

    @property
    def offsets(self) -> np.ndarray:
        """``(n,)`` the identified encoder offsets (0 where none was estimated): a logged angle minus the true one."""
        return np.array([self.values.get(offset_name(self.design, j), 0.0) for j in range(self.design.n_joints)])

    def timing(self, values: dict[str, float] | None = None, sensor: Sensor | None = None) -> Timing:
        """The prototype's controller hardware as identified (or with ``values``): its delay, and its
        encoders' offsets in ``sensor`` (default: read every step, without noise). The law reads the
        offset angles, so an encoder zeroed off moves the arm by the offset: part of the prediction."""
        v = self.values if values is None else values
        offsets = tuple(v.get(offset_name(self.design, j), 0.0) for j in range(self.design.n_joints))
        q = sensor if sensor is not None else Sensor()
        if any(offsets):
            q = replace(q, offset=offsets)
        return Timing(delay=v.get(DELAY, 0.0), q=q if (any(offsets) or sensor is not None) else None)

    @property
    def system(self) -> System | None:
        """The as-built system of a system-file design (``None`` for an MJCF design)."""
        return self.design.as_built(self.values, name=f"{self.design.name}_as_built") if isinstance(self.design, SystemDesign) else None

    def design_value(self, name: str) -> float:
        return self.designs.get(name, 0.0 if name == DELAY else self.design.values().get(name, 0.0))

    def plant_xml(self, side: Any, values: dict[str, float] | None = None) -> str:
        """``side``'s plant MJCF (an experiment's prototype side) with the identified values, or ``values``."""
        return self.design.plant_xml(side, self.values if values is None else values)

    def check_design(self, side: Any, source: str) -> None:
        """InputError unless ``side`` (the experiment's prototype side) is built from the design identified from."""
        theirs = experiment_design(side)
        odd = self.design.same_as(theirs)
        if odd:
            shown = ", ".join(odd[:6]) + (f" and {len(odd) - 6} more" if len(odd) > 6 else "")
            raise InputError(source, "system2", side.name, f"the design the identification started from ({self.design.source}; differs in {shown})")


def experiment_design(side: Any) -> Design:
    """The design an experiment's side is built from: its system file's, or its nominal MJCF."""
    if side.nominal is not None:
        return SystemDesign(side.nominal)
    return ModelDesign.from_xml(side.design_xml, side.name, list(side.joints.names))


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
    return ident.design_value(name)


def _channels(nd: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {c: nd[c] for c in CHANNELS}


def sensitivities(prepared: Prepared, ident: Identified, *, label: str = "system2", progress: Any = None) -> Sensitivity:
    """``d y_hat / d p_j`` at the as-built point for every identified parameter and the delay (central differences)."""
    side = prepared.sides[label]
    base_values = dict(ident.values)
    at = run_prototype(prepared, ident.plant_xml(side, base_values), ident.timing(), label=label)
    tau = at.nondimensional["tau"]
    d: dict[str, dict[str, np.ndarray]] = {}
    steps: dict[str, float] = {}
    runs = 1
    for name in ident.intervals:
        p = base_values[name]
        h = SENSITIVITY_STEP * max(abs(p), ident.scales.get(name, 0.0))
        low = ident.bounds.get(name, (0.0, math.inf))[0]
        lo = p - h if p - h > low else p  # one-sided at a physical bound (friction, delay at 0)
        out = []
        for v in (p + h, lo):
            if v == p:
                out.append(_channels(at.nondimensional))
                continue
            vals = base_values | {name: v}
            r = run_prototype(prepared, ident.plant_xml(side, vals), ident.timing(vals), label=label)
            out.append({c: resample(r.nondimensional["tau"], r.nondimensional[c], tau) for c in CHANNELS})
            runs += 1
            if progress is not None:
                progress(1)
        d[name] = {c: (out[0][c] - out[1][c]) / (p + h - lo) for c in CHANNELS}
        steps[name] = h
    return Sensitivity(tau, _channels(at.nondimensional), d, steps, runs)


# ------------------------------------------------------------------ pi groups
def seen_base(system: System) -> tuple[str, ...]:
    """The system's base with every base variable the motion cannot see replaced by one it can.

    A planar rigid arm never reveals ``J1xx``, so ``k1 = sqrt(J1xx / m1)`` (the paper's base) moves
    with an identified ``m1`` while ``J1xx`` stays at its design value: a 4% lighter ``m1`` moved
    every length group by 1.7% through ``k1``. The link length ``l1`` (measured geometry, the
    same length dimension) takes its place."""
    return tuple("l1" if b == "k1" else b for b in system.base)


def pi_group_table(flight: System, ident: Identified, sens: Sensitivity | None, prepared: Prepared | None = None) -> list[dict[str, Any]]:
    """Every pi group: flight arm, as-built prototype, deviation and its interval, effect on q_hat; ranked by effect.

    An MJCF design has no pi groups of a system file: its table is every identified field against the
    flight arm's, nondimensional (:func:`field_table`)."""
    if not isinstance(ident.design, SystemDesign):
        assert prepared is not None
        return field_table(prepared, ident, sens)
    base = seen_base(flight)
    proto = ident.system
    assert proto is not None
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
    rows += _delay_rows(ident, sens, flight.value("Omega"))
    return _ranked(rows)


def _delay_rows(ident: Identified, sens: Sensitivity | None, flight_Omega: float) -> list[dict[str, Any]]:
    if sens is None or DELAY not in sens.d:
        return []
    e = sens.d[DELAY]["q"] * ident.delay
    Omega = ident.design.Omega
    return [{
        "group": "Pi_delay", "form": "delay Omega (not a parameter of the arm: its controller's)",
        "flight": 0.0, "as_built": ident.delay * Omega, "deviation": ident.delay * Omega,
        "relative_deviation": None if ident.delay == 0 else math.inf,
        "interval": ident.intervals[DELAY] * Omega, "identified": True,
        "effect_q_hat_rad": float(np.max(np.abs(e))),
        "effect_interval_rad": float(np.max(np.abs(sens.d[DELAY]["q"])) * ident.intervals[DELAY]),
        "flight_Omega": flight_Omega,
    }]  # fmt: skip


def _ranked(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    rows.sort(key=lambda r: -(r.get("effect_q_hat_rad") or 0.0))
    for rank, r in enumerate(rows, 1):
        r["rank"] = rank if "effect_q_hat_rad" in r else None
    return [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()} for r in rows]


def field_table(prepared: Prepared, ident: Identified, sens: Sensitivity | None) -> list[dict[str, Any]]:
    """An MJCF prototype's identified fields against the flight arm's, nondimensional, ranked by effect on q_hat.

    Each field ``p`` of dimension ``M^a L^b T^c`` is compared as ``p / (M^a L^b T^c)`` with each
    system's own reference mass, length and time (the flight arm's field mapped to the prototype by
    the scale factors: ``p_flight s_M^a s_L^b s_T^c``), so a deviation is the departure of the
    built prototype from the exact scaled copy of the flight arm."""
    flight_side = prepared.sides["system1"]
    flight = experiment_design(flight_side).values()
    scales = prepared.scales
    rows = []
    for name, value in ident.values.items():
        u_dim = ident.dimensions.get(name)
        if name == DELAY or name in offset_names(ident.design) or name not in flight:
            continue
        factor = scales.factor(u_dim) if u_dim is not None else 1.0
        f = flight[name] * factor
        row: dict[str, Any] = {
            "group": name, "form": f"{name} against the flight arm's, mapped by the scale factors (x{factor:.6g})",
            "flight": f, "as_built": value, "deviation": value - f,
            "relative_deviation": (value - f) / abs(f) if f else (None if value == 0 else math.inf),
            "interval": ident.intervals.get(name), "identified": name in ident.intervals,
        }  # fmt: skip
        if sens is not None and name in sens.d:
            e = sens.d[name]["q"] * (value - _design_value(ident, name))
            row["effect_q_hat_rad"] = float(np.max(np.abs(e)))
            row["effect_interval_rad"] = float(np.max(np.abs(sens.d[name]["q"])) * ident.intervals[name])
        rows.append(row)
    rows += _delay_rows(ident, sens, flight_side.Omega)
    return _ranked(rows)


def offset_names(design: Design) -> set[str]:
    return {offset_name(design, j) for j in range(design.n_joints)}


def _pi_gradients(ident: Identified, base: tuple[str, ...]) -> dict[str, dict[str, float]]:
    """``d Pi / d p_k`` for every free parameter k (forward differences on the as-built system)."""
    assert isinstance(ident.design, SystemDesign)
    g0 = {g.name: g.value for g in pi_groups(ident.system, base)}
    out: dict[str, dict[str, float]] = {}
    for k in ident.free:
        if k == DELAY or k in offset_names(ident.design):
            out[k] = {}
            continue
        h = 1e-7 * max(abs(ident.values[k]), ident.scales.get(k, 0.0))
        moved = ident.design.as_built(ident.values | {k: ident.values[k] + h})
        g1 = {g.name: g.value for g in pi_groups(moved, base)}
        out[k] = {name: (g1.get(name, 0.0) - g0.get(name, 0.0)) / h for name in g1}
    return out


# ------------------------------------------------------------------ compensation
def compensation_check(exp: Experiment, ident: Identified) -> dict[str, Any]:
    """Eq. 25 from the identified model: the identified prototype under compensation vs the flight arm, and without.

    System 2's plant is the identified prototype (its MJCF with the identified values), its
    controller designed on the nominal system."""
    out: dict[str, Any] = {"plant": "the identified as-built prototype (system 2), its controller designed on the nominal system"}
    d = ident.delay
    cases = [("compensated", True, exp.controller.period, d), ("uncompensated", False, exp.controller.period, d)]
    if exp.controller.period is not None:  # Eq. 25 is exact only where it is applied: every step
        cases.append(("compensated_every_step", True, None, d))
    if d > 0:  # Eq. 25 itself, without the hardware's delay: exact every step
        cases.append(("compensated_every_step_without_delay", True, None, 0.0))
    for key, compensate, period, delay in cases:
        controller = exp.controller.model_copy(update={"compensation": compensate, "period": period})
        e = exp.model_copy(update={"controller": controller, "tolerances": None})
        prepared = prepare(e)
        side = prepared.sides["system2"]
        built = replace(side, plant=ident.system if ident.system is not None else side.plant, xml=ident.plant_xml(side), compensate=compensate)
        prepared.sides["system2"] = built
        r = run_with_delay(e, prepared, delay)  # the prototype's commands act the identified delay late
        out[key] = {
            "verdict": r.verdict.text,
            "equivalent": r.equivalent,
            "motion_equivalent": r.verdict.motion_equivalent,
            "channels": {c: v.to_dict() for c, v in r.verdict.channels.items()},
            "delay_s": delay,
        }
    out["delay_note"] = (
        f"system 2 runs with the identified transport delay ({ident.delay:.3g} s): hardware timing, which Eq. 25 does not "
        "compensate; its effect on the motion is in the ranking (Pi_delay), its effect on stability under 'stability'"
    )
    out["delay_s"] = d
    out["set"] = {k: v for k, v in ident.values.items() if k in ident.intervals}
    return out
