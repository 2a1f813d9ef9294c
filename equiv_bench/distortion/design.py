"""The buildable prototype for an experiment: search, verification by simulation, and Eq. 25's compensation.

1. The experiment's response to every pi group on the flight arm (:mod:`.sensitivity`).
2. The search (:func:`equiv_bench.similitude.distortion_search.search`): per catalogue combination
   the design of least first-order predicted deviation ``max_tau |sum_j X_j delta_j| / scale``.
3. Verification: the chosen design and its runner-ups simulated as the experiment's system 2,
   each from its own MJCF, against the flight arm, by ``run``'s comparison (relative errors).
4. Compensation (Eq. 25, ``F = Mbar M^-1 (w - C) + Cbar``): the distorted prototype as the
   plant of the *exact* prototype at the same scale (every group matched), the law wrapped in the
   double inverse dynamics: how much of the motion's deviation it removes, what it costs in torque.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.files import Experiment, SystemRef
from equiv_bench.experiment.runner import RunResult, prepare, run
from equiv_bench.similitude.catalogue import DesignSpace, LinearMap, candidate, distortions, linear_map
from equiv_bench.similitude.distortion_search import Found, search
from equiv_bench.similitude.pi_groups import pi_groups, system_base
from equiv_bench.similitude.scaling import NAMED_DIMENSIONS, ScaleFactors
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import format_si

from .sensitivity import CHANNELS, GroupResponse, group_response

#: Designs of least predicted deviation verified by simulation; the least simulated deviation among them is chosen.
VERIFIED = 4


def check_experiment_for_design(exp: Experiment) -> None:
    """The experiment must be stated on the flight arm (or in tau): a distorted prototype's base is the search's to choose."""
    if exp.controller.designed_on != "system1":
        raise InputError(exp.source, "controller.designed_on", exp.controller.designed_on,
                         "system1 (the flight arm's gains: the prototype's follow from the scale factors of the design found)")  # fmt: skip
    spans = {"duration": exp.duration, "controller.period": exp.controller.period}
    if exp.reference.min_jerk is not None:
        spans["reference.min_jerk.duration"] = exp.reference.min_jerk.duration
    for key, d in spans.items():
        if d is not None and d.system2 is not None:
            raise InputError(exp.source, key, d.system2, "a span in tau or in system1's seconds (the prototype's time scale is the search's to choose)")
    if exp.system1.errors or exp.system1.set:
        raise InputError(exp.source, "system1", exp.system1.as_written(), "the flight arm as designed (no errors or set): the design is for it")


def with_prototype(exp: Experiment, system: System, *, set_values: dict[str, str] | None = None, compensation: bool | None = None) -> Experiment:
    """The experiment with ``system`` (inline) as system 2, optionally as-built values and compensation."""
    ref = SystemRef(system=system.to_dict(), set=set_values or {})
    update: dict[str, Any] = {"system2": ref}
    if compensation is not None:
        update["controller"] = exp.controller.model_copy(update={"compensation": compensation})
    return exp.model_copy(update=update)


@dataclass
class Candidate:
    found: Found
    system: System
    delta: dict[str, float]
    verified: dict[str, float] | None = None  #: channel -> simulated relative deviation


@dataclass
class DistortedDesign:
    space: DesignSpace
    experiment: Experiment | None
    lm: LinearMap
    response: GroupResponse | None
    candidates: list[Candidate]  #: the chosen first, then the runner-ups
    exact: System  #: every group matched, at the chosen design's base
    exact_space: DesignSpace | None = None
    compensation: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    result: RunResult | None = None  #: the chosen design's verification run

    @property
    def chosen(self) -> Candidate:
        return self.candidates[0]

    @property
    def system2(self) -> System:
        return self.chosen.system

    @property
    def scales(self) -> ScaleFactors:
        return ScaleFactors.of_systems(self.space.system1, self.system2)

    def how(self, name: str) -> str:
        sp = self.space
        return "fix" if name in sp.fixed else "choose" if name in sp.choose else "bounds" if name in sp.bounds else "free (matched)"

    def table(self) -> list[dict[str, Any]]:
        """Every group: flight arm, prototype, distortion, how the parameter was set, its cost per channel (alone, first order)."""
        s1, s2 = self.space.system1, self.system2
        g1 = {g.name: g for g in pi_groups(s1)}
        g2 = {g.name: g for g in pi_groups(s2, s1.base)}
        rows = []
        for name in self.lm.groups:
            d = self.chosen.delta[name]
            cost = {}
            if self.response is not None and name in self.response.X:
                for c in CHANNELS:
                    cost[c] = float(np.max(np.abs(self.response.X[name][c] * d))) / self.response.scales[c]
            rows.append({
                "group": f"Pi_{name}", "parameter": name, "form": g1[name].form, "flight": g1[name].value, "prototype": g2[name].value,
                "distortion": math.expm1(d), "log_distortion": d, "distorted": abs(d) > 1e-9, "set_by": self.how(name),
                "value": format_si(s2.value(name), s2.parameters[name].dimension),
                "cost": cost, "cost_max": max(cost.values()) if cost else None,
            })  # fmt: skip
        rows.sort(key=lambda r: (-(r["cost_max"] or 0.0), -abs(r["log_distortion"])))
        return rows

    def to_dict(self) -> dict[str, Any]:
        sp = self.space
        sc = self.scales
        return {
            "design": sp.source,
            "experiment": self.experiment.source if self.experiment else None,
            "objective": ("first-order predicted deviation max over channels of max_tau |sum_j X_j delta_j| / scale (Sec. IV.A)"
                          if self.response is not None else "the largest distortion max_j |ln Pi_j(2) / Pi_j(1)| (no --experiment)"),
            "system1": sp.system1.to_dict(),
            "system2": self.system2.to_dict(),
            "exact_at_same_scale": self.exact.to_dict(),
            "constraints": {
                "fix": {k: q.text for k, q in sp.fixed.items()},
                "choose": {k: [q.text for q in v] for k, v in sp.choose.items()},
                "bounds": {k: [lo.text, hi.text] for k, (lo, hi) in sp.bounds.items()},
                "scales": dict(sp.scales),
            },
            "chosen_parts": {n: format_si(self.system2.value(n), self.system2.parameters[n].dimension) for n in [*sp.choose, *sp.bounds]},
            "scales": {k: sc.factor(d) for k, d in NAMED_DIMENSIONS.items()},
            "distorted_groups": [r for r in self.table() if r["distorted"]],
            "groups": self.table(),
            "predicted": {"max": self.chosen.found.predicted, "per_channel": self.chosen.found.per_channel},
            "simulated": self.chosen.verified,
            "predicted_over_simulated": _ratio(self.chosen),
            "runner_ups": [
                {"parts": {n: format_si(c.system.value(n), c.system.parameters[n].dimension) for n in [*sp.choose, *sp.bounds]},
                 "predicted": c.found.predicted, "predicted_per_channel": c.found.per_channel, "simulated": c.verified}
                for c in self.candidates[1:]
            ],
            "compensation": self.compensation,
            "seconds": self.seconds,
        }


def _ratio(c: Candidate) -> dict[str, float] | None:
    if c.verified is None:
        return None
    return {k: (c.found.per_channel[k] / v if v > 0 else math.inf) for k, v in c.verified.items() if k in c.found.per_channel}


def simulated_deviation(result: RunResult) -> dict[str, float]:
    return {c: float(result.comparison.errors[c].relative) for c in CHANNELS if c in result.comparison.errors}


def design_distorted(space: DesignSpace, exp: Experiment | None, *, keep: int = 6, progress: Any = None) -> DistortedDesign:
    """Search the space for the experiment (or, without one, for the least distortion), verify, compensate."""
    start = time.perf_counter()
    lm = linear_map(space)
    response = None
    if exp is not None:
        check_experiment_for_design(exp)
        prepared = prepare(with_prototype(exp, space.system1))  # the experiment's own system 2 is what the search replaces
        s1 = prepared.sides["system1"].nominal
        if s1 is None or s1.values() != space.system1.values():
            raise InputError(exp.source, "system1", exp.system1.as_written(), f"the design's system 1 ({space.system1.source}): the flight arm the design is for")
        response = group_response(prepared, lm.groups, progress=progress)
    found = search(space, lm, response.weights(lm.groups) if response else None, keep=keep)
    candidates = []
    for f in found:
        values = {n: q.value for n, q in space.fixed.items()} | f.values(lm)
        s2 = candidate(space, f.x[: lm.k], values)
        candidates.append(Candidate(f, s2, distortions(space.system1, s2, lm.groups)))
    exact_space = DesignSpace(space.system1, f"{space.name}_exact", {}, source=space.source,
                              description=f"every pi group of {space.system1.name} matched, at the scale of {space.name}")  # fmt: skip
    b2 = system_base(candidates[0].system, space.system1.base)
    design = DistortedDesign(space, exp, lm, response, candidates, candidate(exact_space, np.log(b2.values), {}), exact_space=exact_space)
    if exp is not None:
        results = {}
        for i, c in enumerate(candidates[:VERIFIED]):
            r = run(with_prototype(exp, c.system))
            c.verified = simulated_deviation(r)
            results[i] = r
        # The first order screens, the simulation decides: of the verified designs, the least simulated deviation.
        best = min(results, key=lambda i: max(candidates[i].verified.values()))  # type: ignore[union-attr]
        candidates.insert(0, candidates.pop(best))
        design.result = results[best]
        b2 = system_base(candidates[0].system, space.system1.base)
        design.exact = candidate(design.exact_space, np.log(b2.values), {})  # type: ignore[arg-type]
        design.compensation = compensation(exp, design)
    design.seconds = time.perf_counter() - start
    return design


def compensation(exp: Experiment, design: DistortedDesign) -> dict[str, Any]:
    """Eq. 25 on the distorted groups: the distorted prototype as the plant of the exact one at its scale.

    Reported: the motion's (``q``, ``qd``) relative deviation from the flight arm without and with
    the compensation, and the torque: its deviation from the flight arm's (the compensation effort)
    and the peak torque of each prototype."""
    s2, exact = design.system2, design.exact
    distorted = {r["parameter"]: r["value"] for r in design.table() if r["distorted"]}
    if not distorted:
        return {"needed": False, "note": "no group is distorted: Eq. 27's mapped gains are exact"}
    out: dict[str, Any] = {"needed": True, "groups": [f"Pi_{n}" for n in distorted], "plant": s2.name, "design_model": exact.name}
    runs = {}
    for label, comp in (("without", False), ("with", True)):
        r = run(with_prototype(exp, exact, set_values=distorted, compensation=comp))
        runs[label] = r
        out[label] = simulated_deviation(r) | {"peak_torque_prototype": float(np.max(np.abs(r.trajectories["system2"].u)))}
    w, c = out["without"], out["with"]
    out["motion_removed"] = {ch: (1 - c[ch] / w[ch]) if w[ch] > 0 else 0.0 for ch in ("q", "qd")}
    out["torque_cost"] = {
        "deviation_from_flight": c["torque"],
        "peak_ratio_with_over_without": c["peak_torque_prototype"] / w["peak_torque_prototype"] if w["peak_torque_prototype"] > 0 else math.inf,
    }
    out["note"] = ("F = Mbar M^-1 (w - C) + Cbar (Eq. 25): M, C the exact prototype's (every group matched), Mbar, Cbar the distorted one's; "
                   "the law's own output w is Eq. 27's mapped gains on the exact design")  # fmt: skip
    return out
