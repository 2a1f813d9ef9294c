"""Tolerance allocation: the manufacturing tolerances that meet a target yield at least cost.

Given the deviation budget ``b`` (rad, default the experiment's ``tolerance``) and a target
yield ``Y*`` (the fraction of as-built arms whose sweep metric is ``<= b``), find a width
``w_j`` for every toleranced parameter (its distribution and kind as written in the file) with

    cost = sum_j c_j log2(w0_j / w_j)      minimal,   subject to   yield(w) >= Y*,   w_j <= w0_j

``w0_j`` is the file's width (what the shop makes at base cost, so never widened) and ``c_j``
the cost of halving parameter ``j``'s tolerance (``tolerances.costs``, 1 if not given): each
halving costs its parameter's ``c_j``, a common model of machining cost that grows as a
tolerance tightens.

1. **Surrogate.** The sensitivity of the trajectory to each toleranced parameter (Sec. IV.A,
   :func:`equiv_bench.tolerances.sensitivity.sensitivity`, one batch) gives, to first order,
   ``q_hat(sample) - q_hat(other) = d0(tau) + sum_j A_j(tau) e_j`` with ``e_j`` the relative
   change of ``p_j`` and ``d0`` the undrawn plant's difference. The yield of widths ``w`` is
   estimated on it from :data:`SURROGATE_DRAWS` fixed draws (common random numbers, so two
   candidate widths are compared on the same arms).
2. **Greedy.** From the file's widths, repeatedly tighten by a factor ``2^(-1/4)`` the parameter
   with the largest predicted yield gained per cost (ties: the most sensitive, largest
   ``S_j w_j``), until the predicted yield reaches ``Y*``; then loosen back, most expensive
   first, whatever keeps it there.
3. **Verification.** A fresh sweep (new seed, ``--samples`` arms) at the allocated widths
   measures the yield, with its Clopper-Pearson interval at 95%. When ``Y*`` is outside it
   (the surrogate is first order), the widths are scaled together by ``b / D_(Y*)`` (``D``
   the sweep's deviations: a deviation scales with the widths to first order) and verified
   again by another fresh sweep, at most ``--rounds`` times in all.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.runner import prepare, run
from equiv_bench.progress import progress_bar
from equiv_bench.tolerances.draws import ParameterTolerance, tolerance_specs
from equiv_bench.tolerances.metric import CONFIDENCE, budget_of, clopper_pearson
from equiv_bench.tolerances.runs import reference_of
from equiv_bench.tolerances.surrogate import SURROGATE_DRAWS, Surrogate, surrogate
from equiv_bench.tolerances.sweep import SweepResult, sweep, write_histogram, write_samples_csv

STEP = 2 ** (-1 / 4)  #: one tightening: the width times this (a quarter of a halving)
MAX_STEPS = 400


@dataclass
class Round:
    widths: np.ndarray
    seed: int
    result: SweepResult
    interval: tuple[float, float]

    @property
    def measured(self) -> float:
        return self.result.yield_fraction


@dataclass
class Allocation:
    experiment: Experiment
    target: float
    budget: float
    parameters: list[ParameterTolerance]
    costs: np.ndarray
    file_widths: np.ndarray
    widths: np.ndarray  #: the allocated widths (the last round's)
    predicted: float  #: the surrogate's yield at the greedy's widths
    steps: list[dict[str, Any]]
    rounds: list[Round]
    sensitivity_runs: int
    created: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S%z"))

    @property
    def final(self) -> Round:
        return self.rounds[-1]

    @property
    def met(self) -> bool:
        """The final verifying sweep's yield is at least the target (its point estimate)."""
        return self.final.measured >= self.target

    @property
    def guaranteed(self) -> bool:
        """The target is below the final sweep's whole Clopper-Pearson interval: met at its confidence level."""
        return self.final.interval[0] >= self.target

    @property
    def cost(self) -> float:
        return float(np.sum(self.costs * np.log2(self.file_widths / self.widths)))

    def tolerances_section(self) -> dict[str, Any]:
        """The allocated ``tolerances:`` section, in the file's own form (SI units for absolute widths),
        with the budget it was allocated for and the file's costs, so that a sweep of it checks the allocation."""
        params = {}
        for p, w in zip(self.parameters, self.widths, strict=True):
            entry: dict[str, Any] = {"distribution": p.distribution}
            if p.relative:
                entry["relative"] = float(f"{w:.4g}")
            else:
                entry["absolute"] = f"{w:.4g} {p.unit}".strip()
            params[p.name] = entry
        tol = self.experiment.tolerances
        assert tol is not None
        section: dict[str, Any] = {"system": tol.system, "samples": self.final.result.deviation.size, "seed": self.final.seed}
        section |= {"parameters": params, "budget": float(self.budget)}  # the budget the widths were allocated for
        return section | ({"costs": dict(tol.costs)} if tol.costs else {})

    def to_dict(self) -> dict[str, Any]:
        rows = []
        for j, p in enumerate(self.parameters):
            rows.append(
                {
                    "parameter": p.name,
                    "distribution": p.distribution,
                    "width_kind": "relative" if p.relative else f"absolute ({p.unit})",
                    "file_width": float(self.file_widths[j]),
                    "allocated_width": float(self.widths[j]),
                    "tightened_by": float(self.file_widths[j] / self.widths[j]),
                    "cost_per_halving": float(self.costs[j]),
                    "cost": float(self.costs[j] * math.log2(self.file_widths[j] / self.widths[j])),
                }
            )
        return {
            "experiment": self.experiment.name,
            "source": self.experiment.source,
            "target_yield": self.target,
            "budget_rad": self.budget,
            "metric": "max over tau and joints of |q_hat(sample) - q_hat(other system)| (the sweep's)",
            "cost_model": "sum_j c_j log2(file width_j / width_j); c_j from tolerances.costs (default 1); no width above the file's",
            "allocation": rows,
            "total_cost": self.cost,
            "surrogate": {
                "method": "first-order trajectory sensitivities (Sec. IV.A), Monte Carlo on fixed draws",
                "draws": SURROGATE_DRAWS,
                "predicted_yield": self.predicted,
                "sensitivity_runs": self.sensitivity_runs,
            },
            "greedy_steps": self.steps,
            "verification": [
                {
                    "round": i + 1,
                    "widths": {p.name: float(w) for p, w in zip(self.parameters, r.widths, strict=True)},
                    "samples": int(r.result.deviation.size),
                    "seed": r.seed,
                    "yield": r.measured,
                    "interval": list(r.interval),
                    "confidence_level": CONFIDENCE,
                    "target_within_interval": r.interval[0] <= self.target <= r.interval[1],
                    "wall_seconds": r.result.wall_seconds,
                    "path": r.result.path,
                    "executor": r.result.executor,
                }
                for i, r in enumerate(self.rounds)
            ],
            "met": self.met,
            "met_meaning": "the final verifying sweep's yield is at least the target",
            "guaranteed": self.guaranteed,
            "guaranteed_meaning": f"the lower end of its {CONFIDENCE:.0%} Clopper-Pearson interval is at least the target",
            "tolerances": self.tolerances_section(),
            "created": self.created,
        }


def _costs(exp: Experiment, params: list[ParameterTolerance]) -> np.ndarray:
    tol = exp.tolerances
    assert tol is not None
    names = [p.name for p in params]
    for name, c in tol.costs.items():
        if name not in names:
            raise InputError(exp.source, f"tolerances.costs.{name}", c, f"a toleranced parameter: {', '.join(names)}")
        if not (c > 0 and math.isfinite(c)):
            raise InputError(exp.source, f"tolerances.costs.{name}", c, "a cost > 0")
    return np.array([float(tol.costs.get(n, 1.0)) for n in names])


def _with_widths(exp: Experiment, params: list[ParameterTolerance], widths: np.ndarray, seed: int) -> Experiment:
    tol = exp.tolerances
    assert tol is not None
    specs = {}
    for p, w in zip(params, widths, strict=True):
        spec = tol.parameters[p.name]
        if p.relative:
            specs[p.name] = spec.model_copy(update={"relative": float(w)})
        else:
            specs[p.name] = spec.model_copy(update={"absolute": f"{float(w)!r} {p.unit}".strip()})
    return exp.model_copy(update={"tolerances": tol.model_copy(update={"parameters": specs, "seed": seed})})


def greedy(
    model: Surrogate, widths0: np.ndarray, costs: np.ndarray, budget: float, target: float, source: str,
    progress: Callable[[int], object] | None = None,
) -> tuple[np.ndarray, float, list[dict[str, Any]]]:
    """Tighten the best yield per cost (ties: most sensitive) until the predicted yield reaches ``target``; loosen back what is not needed."""
    w = widths0.copy()
    y = model.yield_of(w, budget)
    steps: list[dict[str, Any]] = [{"start": "the file's widths", "predicted_yield": y}]
    while y < target:
        if progress is not None:
            progress(1)
        if len(steps) > MAX_STEPS:
            raise InputError(source, "--yield", target, f"a yield reachable by tightening (predicted {y:.3f} after {MAX_STEPS} steps)")
        gains = []
        for j in range(len(w)):
            trial = w.copy()
            trial[j] *= STEP
            gains.append((model.yield_of(trial, budget) - y) / (costs[j] * 0.25))
        gains_a = np.array(gains)
        best = np.flatnonzero(gains_a == gains_a.max())
        j = int(best[np.argmax((model.S * w * model.scale)[best])])  # the most sensitive among the best
        w[j] *= STEP
        y = model.yield_of(w, budget)
        steps.append({"tighten": j, "predicted_yield": y})
    for j in np.argsort(-costs):  # loosen back, most expensive first
        while w[j] < widths0[j]:
            trial = w.copy()
            trial[j] = min(widths0[j], w[j] / STEP)
            ty = model.yield_of(trial, budget)
            if ty < target:
                break
            w, y = trial, ty
            steps.append({"loosen": int(j), "predicted_yield": y})
    return w, y, steps


def allocate(
    exp: Experiment,
    *,
    target: float = 0.95,
    budget: float | None = None,
    samples: int = 1000,
    seed: int | None = None,
    rounds: int = 3,
    executor: str | Any = "local",
    scheduler: str | None = None,
    progress: bool = True,
) -> Allocation:
    """Allocate the tolerances of ``exp`` for ``target`` yield within ``budget`` rad, and verify by fresh sweeps."""
    if not 0 < target < 1:
        raise InputError("<argument>", "--yield", target, "a target yield strictly between 0 and 1, e.g. 0.95")
    if budget is not None and not budget > 0:
        raise InputError("<argument>", "--budget", budget, "a positive deviation budget in rad")
    if samples < 10:
        raise InputError("<argument>", "--samples", samples, "at least 10 samples for the verifying sweep")
    if rounds < 1:
        raise InputError("<argument>", "--rounds", rounds, "at least 1 verifying sweep")
    if exp.tolerances is None:
        raise InputError(
            exp.source, "tolerances", None, "a tolerances: section (the parameters to allocate, their distributions and widths)"
        )
    prepared = prepare(exp)
    if budget is not None:
        b = budget
    elif exp.tolerances.budget is not None:
        b = exp.tolerances.budget
    else:
        b = budget_of(exp, reference_of(prepared, exp.tolerances.system))
    nominal = run(exp, prepared=prepared).comparison.errors["q"].max_abs  # the pair with no manufacturing error at all
    if nominal > b:
        raise InputError(
            "<argument>" if budget is not None else exp.source, "--budget" if budget is not None else "tolerances.budget", b,
            f"a budget above the nominal pair's own deviation {nominal:.3g} rad (with every tolerance at 0 it is not met: "
            "no allocation can reach any yield)",
        )  # fmt: skip
    exp_b = exp.model_copy(update={"tolerances": exp.tolerances.model_copy(update={"budget": b})})
    params = tolerance_specs(exp_b, prepared.sides[exp.tolerances.system])
    costs = _costs(exp_b, params)
    widths0 = np.array([p.width for p in params])
    if np.any(widths0 <= 0):
        zero = params[int(np.argmax(widths0 <= 0))].name
        raise InputError(exp.source, f"tolerances.parameters.{zero}", 0, "a width > 0 to allocate from")
    model, runs = surrogate(exp_b, params, executor=executor, scheduler=scheduler, progress=progress)
    with progress_bar(None, "allocating", progress, unit="step") as bar:
        widths, predicted, steps = greedy(model, widths0, costs, b, target, exp.source, progress=bar.update)
    for step in steps:  # parameters by name in the record
        for key in ("tighten", "loosen"):
            if key in step:
                step[key] = params[step[key]].name
    s = (seed if seed is not None else exp.tolerances.seed) + 1  # fresh arms: not the file's draws
    done: list[Round] = []
    w = widths
    for i in range(rounds):
        result = sweep(_with_widths(exp_b, params, w, s + i), samples=samples, executor=executor, scheduler=scheduler, progress=progress)
        k = int(result.within.sum())
        done.append(Round(w.copy(), s + i, result, clopper_pearson(k, samples)))
        if done[-1].measured >= target or i == rounds - 1:
            break
        q = float(np.quantile(result.deviation, target))
        w = np.minimum(widths0, w * (b / q)) if q > 0 else widths0.copy()
    return Allocation(exp_b, target, b, params, costs, widths0, done[-1].widths, predicted, steps, done, runs)


def write_allocation(result: Allocation, results_root: Path) -> Path:
    """``results/<experiment>/allocate-<run-id>/``: allocation.json, tolerances.yaml, the verifying sweep's samples and histogram."""

    import yaml

    from equiv_bench.files import json_text, staged_run_dir

    with staged_run_dir(results_root, result.experiment.name, prefix="allocate-") as (tmp, final):
        (tmp / "allocation.json").write_text(json_text(result.to_dict()))
        (tmp / "tolerances.yaml").write_text(
            f"# allocated for yield {result.target:g} within {result.budget:g} rad (equiv-bench allocate)\n"
            + yaml.safe_dump({"tolerances": result.tolerances_section()}, sort_keys=False)
        )
        write_samples_csv(result.final.result, tmp / "samples.csv")
        (tmp / "summary.json").write_text(json_text(result.final.result.summary()))
        write_histogram(result.final.result, tmp / "histogram.png")
    return final
