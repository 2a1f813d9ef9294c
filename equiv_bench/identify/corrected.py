"""The flight arm predicted from a *distorted* prototype's log: the scaled log plus the distortion's effect, with a bound.

A distorted prototype (some pi groups unmatched: catalogue parts, bounded lengths, real time;
:mod:`equiv_bench.distortion`) run through the experiment does not move as the flight arm, even
nondimensionally. With ``y_log`` the log made nondimensional (``predict``'s uncorrected
prediction), ``y_1`` and ``y_2`` the simulations of the flight arm and of the prototype *as
designed*, each from its own MJCF, the corrected prediction is

    y_corr = y_log + (y_1 - y_2)                  (source: the two simulations)

and, to first order from the pi-group sensitivities (Sec. IV.A, ``X_j = d y_hat / d ln Pi_j``)
and the design's distortions ``delta_j = ln Pi_j(2) / Pi_j(1)``,

    y_corr,1 = y_log - sum_j X_j delta_j          (source: the sensitivities)

The corrected prediction uses the two simulations: they are exact for the design's distortion
at any size, while the sensitivities leave its second-order remainder (both are reported, with
their errors). What remains is how the prototype *as built* differs from its design (parts off,
friction, the controller's timing):

    |y_corr - y_flight| = |y_log - y_2|  <=  bound

``bound`` is ``predict``'s first-order bound of that difference from the identification
(``|sum_j S_j dp_j| + sum_j |S_j| h_j + 5 sigma_noise`` plus the model's step error), or its Monte
Carlo counterpart with the draws compared with the prototype's design instead of the flight arm,
whichever is larger. The uncorrected prediction's error is the distortion's effect plus that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from equiv_bench.experiment.compare import nondimensionalize, resample
from equiv_bench.experiment.runner import simulate_side
from equiv_bench.identify.flight import CHANNELS
from equiv_bench.identify.predict import Prediction, _model_step_error, _monte_carlo
from equiv_bench.similitude.scaling import differing_groups

#: A group whose Pi differs by more than this (relative) makes a pair distorted.
DISTORTED = 1e-6


@dataclass
class Corrected:
    tau: np.ndarray
    flight: dict[str, np.ndarray]  #: the flight arm's own simulation
    uncorrected: dict[str, np.ndarray]  #: the log, nondimensional (predict's prediction)
    design: dict[str, np.ndarray]  #: the prototype as designed, simulated
    corrected: dict[str, np.ndarray]  #: uncorrected + (flight - design)
    by_sensitivity: dict[str, np.ndarray] | None  #: uncorrected - sum X_j delta_j
    bound: dict[str, np.ndarray]
    groups: list[dict[str, Any]]
    experiment: str
    log: str
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def error_corrected(self) -> dict[str, np.ndarray]:
        return {c: np.abs(self.corrected[c] - self.flight[c]) for c in CHANNELS}

    @property
    def error_uncorrected(self) -> dict[str, np.ndarray]:
        return {c: np.abs(self.uncorrected[c] - self.flight[c]) for c in CHANNELS}

    def to_dict(self) -> dict[str, Any]:
        ec, eu = self.error_corrected, self.error_uncorrected
        channels = {}
        for c in CHANNELS:
            row = {
                "max_error_uncorrected": float(eu[c].max()),
                "max_error_corrected": float(ec[c].max()),
                "improvement": float(eu[c].max() / ec[c].max()) if ec[c].max() > 0 else math.inf,
                "max_bound": float(self.bound[c].max()),
                "max_error_over_bound": float(np.max(ec[c] / np.where(self.bound[c] > 0, self.bound[c], np.inf))),
                "within_bound": bool(np.all(ec[c] <= self.bound[c])),
            }
            if self.by_sensitivity is not None:
                row["max_error_corrected_by_sensitivity"] = float(np.abs(self.by_sensitivity[c] - self.flight[c]).max())
            channels[c] = row
        return {
            "experiment": self.experiment,
            "log": self.log,
            "source": "two simulations",
            "source_why": ("the correction is the difference of the flight arm's and the prototype design's own simulations: exact for the "
                           "design's distortion at any size; the first-order sensitivities (also shown) leave its second-order remainder"),
            "corrected": "y_log + (y_flight_simulated - y_prototype_design_simulated)",
            "bound": "max(first order |sum S_j dp_j| + sum |S_j| h_j + 5 sigma_noise, Monte Carlo against the prototype's design) + the model's step error",
            "within_bound": all(v["within_bound"] for v in channels.values()),
            "channels": channels,
            "distorted_groups": self.groups,
        } | self.info


def is_distorted(pred: Prediction) -> bool:
    """The experiment's two systems as designed differ in some pi group."""
    s1, s2 = pred.prepared.sides["system1"].nominal, pred.prepared.sides["system2"].nominal
    if s1 is None or s2 is None:
        return False
    return bool(differing_groups(s1, s2, base=s1.base, rtol=DISTORTED))


def corrected_prediction(pred: Prediction, *, samples: int = 16, seed: int = 0, sensitivities: bool = True) -> Corrected:
    """The corrected prediction of a distorted pair from ``predict``'s result (module docstring)."""
    from equiv_bench.distortion.sensitivity import group_response
    from equiv_bench.similitude.catalogue import distortions

    prepared = pred.prepared
    comp = pred.result.comparison
    tau = comp.tau
    nd1 = pred.result.nondimensional["system1"]
    keep = np.isin(nd1["tau"], tau)
    flight = {c: nd1[c][keep] for c in CHANNELS}
    log = {c: comp.system2_on_grid[c] for c in CHANNELS}
    proto = prepared.sides["system2"]
    nd2 = nondimensionalize(simulate_side(prepared, proto), proto.refs)
    design = {c: resample(nd2["tau"], nd2[c], tau) for c in CHANNELS}
    corrected = {c: log[c] + (flight[c] - design[c]) for c in CHANNELS}
    s1, s2 = prepared.sides["system1"].nominal, proto.nominal
    assert s1 is not None and s2 is not None
    names = [m.name for m in differing_groups(s1, s2, base=s1.base, rtol=DISTORTED) if m.name in s1.parameters and s1.value(m.name) != 0]
    delta = distortions(s1, s2, names)
    by_sens = None
    effect: dict[str, np.ndarray] = {}
    if sensitivities and names:
        resp = group_response(prepared, names)
        effect = {c: resample(resp.tau, resp.effect(delta, c), tau) for c in CHANNELS}
        by_sens = {c: log[c] - effect[c] for c in CHANNELS}
    mc = _monte_carlo(prepared, pred.identified, pred.log, design, tau, samples, seed, {c: np.asarray(v) for c, v in pred.noise.items()}, None)
    step = _model_step_error(prepared, pred.identified, 1.0 / pred.log.q.period, tau)
    bound = {c: np.maximum(pred.first_order[c], mc[c] + step[c]) for c in CHANNELS}  # predict's first order already holds the step error
    groups = [{"group": f"Pi_{n}", "distortion": math.expm1(d), "effect_q": float(np.abs(effect["q"]).max()) if effect else None} for n, d in delta.items()]
    return Corrected(tau, flight, log, design, corrected, by_sens, bound, groups, prepared.experiment.name, str(pred.log.source),
                     {"monte_carlo_samples": samples})  # fmt: skip
