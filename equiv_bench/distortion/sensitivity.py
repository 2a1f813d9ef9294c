"""The experiment's response to every pi group, on every channel: ``X_j(tau) = d y_hat / d ln Pi_j`` (Sec. IV.A, Eq. 12-17).

Taken on the flight arm (system 1) of the experiment, which every undistorted prototype matches
nondimensionally, by central differences: the flight arm's plant with ``p_j`` times ``1 +- h``
(the controller, its gains and design model unchanged), simulated by the experiment's own side
(:func:`~equiv_bench.identify.prototype.run_prototype`, no delay, ideal sensors), for the
nondimensional angles ``q``, velocities ``qd / Omega`` and commanded torques
``tau / (m1 k1^2 Omega^2)``:

    X_j(tau) = (y_hat(p_j (1 + h)) - y_hat(p_j (1 - h))) / (ln(1 + h) - ln(1 - h))

``h = 1e-3``, made 10 and 100 times smaller where a perturbed plant is not physical (a thin
link's ``J_yy`` may grow by its ``J_xx`` only). Each channel is divided by its scale on the
flight arm's run (``run``'s: ``max(range, peak)``), so ``sum_j X_j delta_j / scale`` is the
predicted relative deviation ``run`` reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import channel_scale, resample
from equiv_bench.experiment.runner import Prepared
from equiv_bench.identify.prototype import run_prototype
from equiv_bench.identify.timing import Timing
from equiv_bench.similitude.system import System, system_from_dict
from equiv_bench.similitude.units import format_si

CHANNELS = ("q", "qd", "torque")
STEPS = (1e-3, 1e-4, 1e-5)
#: Instants the search's linear programme keeps (the run's log, thinned evenly).
GRID = 400


@dataclass
class GroupResponse:
    """``X_j`` per channel on a tau grid, the flight arm's run there, and each channel's scale."""

    tau: np.ndarray
    flight: dict[str, np.ndarray]  #: channel -> (N, n)
    X: dict[str, dict[str, np.ndarray]]  #: group -> channel -> (N, n), per unit ln Pi_j
    scales: dict[str, float]
    runs: int

    def weights(self, groups: list[str]) -> dict[str, np.ndarray]:
        """Per channel, rows (instant, joint) by columns (groups): ``X_j / scale``, thinned to :data:`GRID` instants."""
        keep = np.unique(np.linspace(0, len(self.tau) - 1, min(GRID, len(self.tau))).round().astype(int))
        out = {}
        for c in CHANNELS:
            cols = [self.X[g][c][keep].reshape(-1) if g in self.X else np.zeros(len(keep) * self.flight[c].shape[1]) for g in groups]
            out[c] = np.stack(cols, axis=1) / self.scales[c]
        return out

    def effect(self, delta: dict[str, float], channel: str) -> np.ndarray:
        """``sum_j X_j delta_j``: the first-order difference a prototype with these distortions makes, on ``tau``."""
        out = np.zeros_like(self.flight[channel])
        for g, d in delta.items():
            if g in self.X:
                out = out + self.X[g][channel] * d
        return out


def _perturbed(system: System, name: str, factor: float) -> System:
    data = system.to_dict()
    q = system.parameters[name]
    data["parameters"][name] = format_si(q.value * factor, q.dimension)
    return system_from_dict(data, source=f"{system.source} ({name} x {factor:g})")


def _channels(prepared: Prepared, plant: System, tau: np.ndarray | None) -> dict[str, np.ndarray]:
    nd = run_prototype(prepared, plant, Timing(), label="system1").nondimensional
    if tau is None:
        return {c: nd[c] for c in (*CHANNELS, "tau")}
    return {c: resample(nd["tau"], nd[c], tau) for c in CHANNELS}


def group_response(prepared: Prepared, groups: list[str], *, progress: Any = None) -> GroupResponse:
    """``X_j`` for every group in ``groups`` (module docstring)."""
    flight = prepared.sides["system1"]
    if flight.nominal is None:
        raise InputError(prepared.experiment.source, "system1", flight.name, "a system file (a design space is of a system file's parameters)")
    nominal = replace(flight.nominal)
    at = _channels(prepared, nominal, None)
    tau = at.pop("tau")
    X: dict[str, dict[str, np.ndarray]] = {}
    runs = 1
    for g in groups:
        for h in STEPS:
            try:
                plus = _channels(prepared, _perturbed(nominal, g, 1 + h), tau)
                minus = _channels(prepared, _perturbed(nominal, g, 1 - h), tau)
            except (InputError, ValueError):
                continue  # a plant that is not physical at this step: a smaller one
            runs += 2
            X[g] = {c: (plus[c] - minus[c]) / (math.log1p(h) - math.log1p(-h)) for c in CHANNELS}
            break
        else:
            raise InputError(prepared.experiment.source, "system1", g, f"a flight arm whose {g} can move by 1e-5 of itself and stay a physical arm")
        if progress is not None:
            progress(1)
    scales = {c: channel_scale(at[c]) for c in CHANNELS}
    return GroupResponse(tau, at, X, scales, runs)
