"""Global sensitivity of the sweep metric: Sobol indices over the experiment's tolerance ranges (SALib).

The local analysis of :mod:`equiv_bench.tolerances.sensitivity` differentiates the trajectory
at the as-built values; a yield depends on what the deviation does over the whole tolerance box,
where the parameters act together and not linearly (the metric is a maximum of absolute values).
Sobol indices answer that: with the deviation ``Y = f(p_1, ..., p_P)`` of a sample (the
sweep's metric, :func:`equiv_bench.tolerances.metric.deviation`) and the ``p_j`` independent,
distributed as the file's ``tolerances.parameters`` say (uniform on ``nominal +- width``,
or normal with ``sigma = width``),

    S1_j = Var(E[Y | p_j]) / Var(Y)          (first order: p_j alone)
    ST_j = E[Var(Y | p_~j)] / Var(Y)         (total: p_j with every interaction)

estimated by SALib from ``N (P + 2)`` runs on Saltelli's extension of a scrambled Sobol'
sequence (``SALib.sample.sobol``; ``N``, a power of 2, is ``--sobol``), each with a bootstrap
confidence interval at 95% (``SALib.analyze.sobol``, its ``*_conf`` half-widths). Every run is
a closed-loop run of the as-built plant, as in a sweep, all on the executor at once.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.runner import Prepared, prepare
from equiv_bench.progress import progress_bar
from equiv_bench.tolerances.draws import ParameterTolerance, check_physical, sampled_runs, tolerance_specs
from equiv_bench.tolerances.executors import open_executor
from equiv_bench.tolerances.metric import budget_of
from equiv_bench.tolerances.runs import run_plants

CONFIDENCE = 0.95


@dataclass
class SobolResult:
    experiment: Experiment
    label: str
    parameters: list[ParameterTolerance]
    base_samples: int  #: N
    values: np.ndarray  #: (N (P + 2), P) the SI values run
    deviation: np.ndarray  #: (N (P + 2),) the metric of each run
    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    seed: int
    path: str
    executor: str
    wall_seconds: float
    budget: float = 0.0  #: rad, the sweep's budget (:func:`~equiv_bench.tolerances.metric.budget_of`)
    created: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S%z"))

    @property
    def runs(self) -> int:
        return len(self.deviation)

    def table(self) -> list[dict[str, Any]]:
        """One row per parameter, by total index (largest first)."""
        order = np.argsort(-np.nan_to_num(self.ST, nan=-np.inf))
        return [
            {
                "parameter": self.parameters[j].name,
                "distribution": self.parameters[j].distribution,
                "width": self.parameters[j].width,
                "width_kind": "relative" if self.parameters[j].relative else f"absolute ({self.parameters[j].unit})",
                "S1": float(self.S1[j]),
                "S1_conf": float(self.S1_conf[j]),
                "ST": float(self.ST[j]),
                "ST_conf": float(self.ST_conf[j]),
            }
            for j in order
        ]

    def to_dict(self) -> dict[str, Any]:
        def clean(v: Any) -> Any:
            return None if isinstance(v, float) and not math.isfinite(v) else v

        d = self.deviation
        return {
            "experiment": self.experiment.name,
            "source": self.experiment.source,
            "system": self.label,
            "method": "Sobol indices, Saltelli sampling of a scrambled Sobol' sequence (SALib.sample.sobol, SALib.analyze.sobol)",
            "output": "the sweep metric: max over tau and joints of |q_hat(sample) - q_hat(other system)|",
            "base_samples": self.base_samples,
            "runs": self.runs,
            "seed": self.seed,
            "confidence_level": CONFIDENCE,
            "confidence": "S1_conf, ST_conf: half-widths of the bootstrap confidence intervals",
            "indices": [{k: clean(v) for k, v in row.items()} for row in self.table()],
            "deviation": {"mean": float(d.mean()), "std": float(d.std()), "min": float(d.min()), "max": float(d.max())},
            "tolerance": self.budget,
            "budget_rad": self.budget,
            "yield_over_the_design": float(np.mean(d <= self.budget)),
            "path": self.path,
            "executor": self.executor,
            "wall_seconds": self.wall_seconds,
            "created": self.created,
        }


def problem_of(params: list[ParameterTolerance]) -> dict[str, Any]:
    """SALib's problem: uniform ``nominal +- width`` (``unif``, bounds), normal ``sigma = width`` (``norm``, mean and sigma)."""
    bounds, dists = [], []
    for p in params:
        w = p.width * abs(p.nominal) if p.relative else p.width
        if p.distribution == "uniform":
            bounds.append([p.nominal - w, p.nominal + w])
            dists.append("unif")
        else:
            bounds.append([p.nominal, w])
            dists.append("norm")
    return {"num_vars": len(params), "names": [p.name for p in params], "bounds": bounds, "dists": dists}


def check_sobol(exp: Experiment, base_samples: int) -> tuple[Prepared, list[ParameterTolerance]]:
    """The experiment prepared and its tolerances, or the error a Sobol study would end in (checked before any run)."""
    if base_samples < 2 or base_samples & (base_samples - 1):
        raise InputError("<argument>", "--sobol", base_samples, "a power of 2 of at least 2 (the Sobol' sequence's balance)")
    if exp.tolerances is None:
        raise InputError(exp.source, "tolerances", None, "a tolerances: section (its parameters are the ranges of the Sobol indices)")
    prepared = prepare(exp)
    params = tolerance_specs(exp, prepared.sides[exp.tolerances.system])
    if any(p.width == 0 for p in params):
        zero = next(p.name for p in params if p.width == 0)
        raise InputError(exp.source, f"tolerances.parameters.{zero}", 0, "a width > 0 (a Sobol index needs a range)")
    return prepared, params


def sobol(
    exp: Experiment,
    base_samples: int,
    *,
    seed: int | None = None,
    executor: str | Any = "local",
    scheduler: str | None = None,
    progress: bool = True,
) -> SobolResult:
    """First-order and total Sobol indices of the sweep metric over the file's tolerances."""
    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as sample

    prepared, params = check_sobol(exp, base_samples)
    assert exp.tolerances is not None
    s = seed if seed is not None else exp.tolerances.seed
    label = exp.tolerances.system
    side = prepared.sides[label]
    problem = problem_of(params)
    values = sample.sample(problem, base_samples, calc_second_order=False, seed=s)
    check_physical(exp, side, params, values)
    plants, context = sampled_runs(prepared, label, params, values)
    path, reference = context.path, context.reference
    with open_executor(executor, threaded=context.threaded, scheduler=scheduler) as plan:
        with progress_bar(len(plants), f"sobol {exp.name}", progress) as bar:
            start = time.perf_counter()
            outputs = run_plants(context, plants, plan, progress=bar.update)
            wall = time.perf_counter() - start
        executor_name = plan.name
    Y = np.array([o.deviation for o in outputs], dtype=float)
    Si = analyze.analyze(problem, Y, calc_second_order=False, conf_level=CONFIDENCE, print_to_console=False, seed=s)
    return SobolResult(
        experiment=exp,
        label=label,
        parameters=params,
        base_samples=base_samples,
        values=values,
        deviation=Y,
        S1=np.asarray(Si["S1"], dtype=float),
        S1_conf=np.asarray(Si["S1_conf"], dtype=float),
        ST=np.asarray(Si["ST"], dtype=float),
        ST_conf=np.asarray(Si["ST_conf"], dtype=float),
        seed=s,
        path=path,
        executor=executor_name,
        wall_seconds=wall,
        budget=budget_of(exp, reference),
    )


def write_sobol(result: SobolResult, folder: Path) -> list[Path]:
    """``sobol.csv`` (the indices) and ``sobol.png`` (bars with their confidence intervals) into ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result.table()
    path = folder / "sobol.csv"
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    fig, ax = plt.subplots(figsize=(8, 0.45 * len(rows) + 1.8))
    y = np.arange(len(rows))[::-1]
    ax.barh(y + 0.2, [r["S1"] for r in rows], 0.4, xerr=[r["S1_conf"] for r in rows], label="first order S1", color="#4c72b0")
    ax.barh(y - 0.2, [r["ST"] for r in rows], 0.4, xerr=[r["ST_conf"] for r in rows], label="total ST", color="#c44e52")
    ax.set_yticks(y, [r["parameter"] for r in rows])
    ax.set_xlabel(f"Sobol index of the deviation (bars: {CONFIDENCE:.0%} confidence)")
    ax.set_title(f"{result.experiment.name}: {result.runs} runs (N = {result.base_samples})")
    ax.axvline(0, color="k", lw=0.5)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    png = folder / "sobol.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return [path, png]
