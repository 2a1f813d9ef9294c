"""The first-order model of the sweep metric that guidance and allocation share.

The sensitivity of the trajectory to each toleranced parameter (Sec. IV.A,
:func:`equiv_bench.tolerances.sensitivity.sensitivity`, one batch of runs) gives, to first order,
``q_hat(sample) - q_hat(other) = d0(tau) + sum_j A_j(tau) e_j`` with ``e_j`` the relative change of
``p_j`` and ``d0`` the undrawn plant's difference; the deviation of a sample is then
``dev(e) = max_tau |d0 + sum_j A_j e_j|``, and the yield of widths ``w`` is estimated on it from
:data:`SURROGATE_DRAWS` fixed draws (common random numbers, so two candidate widths are compared
on the same arms).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.runner import prepare
from equiv_bench.tolerances.draws import ParameterTolerance
from equiv_bench.tolerances.runs import reference_of
from equiv_bench.tolerances.sensitivity import sensitivity

SURROGATE_DRAWS = 4000
SURROGATE_ROWS = 2000  #: most tau rows the surrogate evaluates (every k-th, and each sensitivity's peak)


@dataclass
class Surrogate:
    """``dev(e) = max |d0 + A e|`` over the kept rows, for relative changes ``e``."""

    A: np.ndarray  #: (P, R) d q_hat / d ln p_j on the kept rows and joints
    d0: np.ndarray  #: (R,)
    shapes: np.ndarray  #: (M, P) fixed standard draws: uniform(-1, 1) or normal(0, 1)
    scale: np.ndarray  #: (P,) relative change per unit width (1 for relative widths, 1 / |p_j| for absolute)
    S: np.ndarray  #: (P,) max |A_j|: rad per 100% change

    def deviations(self, widths: np.ndarray) -> np.ndarray:
        e = self.shapes * (widths * self.scale)
        return np.max(np.abs(self.d0 + e @ self.A), axis=1)

    def yield_of(self, widths: np.ndarray, budget: float) -> float:
        return float(np.mean(self.deviations(widths) <= budget))


def surrogate(
    exp: Experiment, params: list[ParameterTolerance], *, executor: str | Any, scheduler: str | None, progress: bool
) -> tuple[Surrogate, int]:
    """The first-order model of the sweep metric from one batch of sensitivity runs."""
    tol = exp.tolerances
    assert tol is not None
    result = sensitivity(
        exp, system=tol.system, executor=executor, scheduler=scheduler, progress=progress, parameters=[p.name for p in params]
    )
    prepared = prepare(exp)
    ref = reference_of(prepared, tol.system)
    tau = result.tau
    other = np.stack([np.interp(tau, ref["tau"], ref["q"][:, j]) for j in range(ref["q"].shape[1])], axis=1)
    d0 = (result.q - other).ravel()
    rows = {r.parameter: r.normalised.ravel() for r in result.rows}
    A = np.stack([rows.get(p.name, np.zeros_like(d0)) for p in params])
    keep = np.unique(np.concatenate([np.arange(0, A.shape[1], max(1, A.shape[1] // SURROGATE_ROWS)), np.argmax(np.abs(A), axis=1)]))
    rng = np.random.default_rng(tol.seed)
    shapes = np.stack(
        [rng.uniform(-1, 1, SURROGATE_DRAWS) if p.distribution == "uniform" else rng.normal(0, 1, SURROGATE_DRAWS) for p in params], axis=1
    )
    scale = np.array([1.0 if p.relative else 1.0 / abs(p.nominal) for p in params])
    return Surrogate(A[:, keep], d0[keep], shapes, scale, np.max(np.abs(A), axis=1)), result.runs


