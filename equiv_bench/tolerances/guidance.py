"""What a sweep says to do: which toleranced parameter costs the yield, and what tolerance each would need.

From the sweep's own samples: the deviation against each parameter's drawn value (a scatter per
parameter). From the first-order model of the deviation that ``allocate`` uses
(:func:`equiv_bench.tolerances.surrogate.surrogate`: the Sec. IV.A sensitivity of the
trajectory to each parameter, one batch of runs, ``dev(e) = max_tau |d0 + sum_j A_j e_j|``):

- **explained**: how much yield the parameter costs: the model's yield with that parameter held
  at its nominal value, minus its yield at the file's widths (the parameters that explain most of
  the failing yield come first);
- **needed for the target**: the width that parameter alone would need for the target yield,
  the others at the file's widths (bisection on the model; ``None`` when even a width of 0 does
  not reach it, so others must tighten too, which is what ``equiv-bench allocate`` finds).

The model's yield at the file's widths is given beside the measured one, so a reader can see how
far to trust it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from equiv_bench.tolerances.surrogate import surrogate
from equiv_bench.tolerances.sweep import SweepResult

#: Bisection steps for the width a parameter alone needs (a relative precision of 2^-30).
BISECTIONS = 30


@dataclass(frozen=True)
class ParameterGuidance:
    name: str
    width: float  #: the file's width (relative, or SI absolute)
    relative: bool
    explained: float  #: the model's yield with this parameter exact, minus its yield at the file's widths
    needed: float | None  #: width alone for the target yield (None: not reachable by this parameter alone)
    correlation: float | None  #: of the sampled deviation with |drawn - nominal| (from the sweep's samples; None below 3 samples or without spread)

    def to_dict(self) -> dict[str, Any]:
        return {
            "parameter": self.name,
            "width": self.width,
            "width_kind": "relative" if self.relative else "absolute (SI)",
            "yield_explained": self.explained,
            "width_needed_for_target_alone": self.needed,
            "correlation_with_deviation": self.correlation,
        }


@dataclass(frozen=True)
class Guidance:
    target: float
    budget: float
    predicted_yield: float  #: the model's yield at the file's widths
    measured_yield: float
    parameters: list[ParameterGuidance]  #: by explained yield, largest first
    runs: int  #: sensitivity runs the model took

    def to_dict(self) -> dict[str, Any]:
        return {
            "target_yield": self.target,
            "budget_rad": self.budget,
            "model": "first order: dev(e) = max_tau |d0 + sum_j A_j e_j|, A_j the Sec. IV.A sensitivity (allocate's surrogate)",
            "model_yield_at_file_widths": self.predicted_yield,
            "measured_yield": self.measured_yield,
            "sensitivity_runs": self.runs,
            "parameters": [p.to_dict() for p in self.parameters],
        }


def _needed(model: Any, widths: np.ndarray, j: int, budget: float, target: float) -> float | None:
    trial = widths.copy()
    trial[j] = 0.0
    if model.yield_of(trial, budget) < target:
        return None
    lo, hi = 0.0, widths[j]
    trial[j] = hi
    if model.yield_of(trial, budget) >= target:
        return float(hi)  # the file's width is enough for this parameter already
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        trial[j] = mid
        if model.yield_of(trial, budget) >= target:
            lo = mid
        else:
            hi = mid
    return float(lo)


def guidance(result: SweepResult, target: float = 0.95, *, executor: str | Any = "local", progress: bool = False) -> Guidance:
    """Rank the sweep's parameters by the yield they cost and find the width each alone would need for ``target``."""
    params = result.parameters
    model, runs = surrogate(result.experiment, params, executor=executor, scheduler=None, progress=progress)
    widths = np.array([p.width for p in params], dtype=float)
    budget = result.budget
    base = model.yield_of(widths, budget)
    rows = []
    for j, p in enumerate(params):
        held = widths.copy()
        held[j] = 0.0
        spread = np.abs(result.values[:, j] - p.nominal)
        defined = len(spread) >= 3 and np.std(spread) > 0 and np.std(result.deviation) > 0  # undefined, not 0, otherwise
        corr = float(np.corrcoef(spread, result.deviation)[0, 1]) if defined else None
        rows.append(
            ParameterGuidance(
                p.name, p.width, p.relative, model.yield_of(held, budget) - base, _needed(model, widths, j, budget, target), corr
            )
        )
    rows.sort(key=lambda g: -g.explained)
    return Guidance(target, budget, base, result.yield_fraction, rows, runs)
