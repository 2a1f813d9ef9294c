"""Monte Carlo tolerance sweeps: N as-built arms drawn from manufacturing tolerances, each run closed loop.

The ``tolerances:`` section of an experiment names the system that is manufactured (default
system 2, the prototype), the sample count, the seed and a tolerance per parameter::

    tolerances:
      system: system2
      samples: 200
      seed: 1
      parameters:
        m2: {distribution: uniform, relative: 0.005}   # m2 (1 + U(-0.005, 0.005))
        Ih1: {distribution: normal, relative: 0.02}    # Ih1 (1 + N(0, 0.02^2))
        M2: {distribution: uniform, absolute: 2 g}     # M2 + U(-2 g, 2 g)

Every draw is made up front, sample by sample and within a sample in the order the
parameters are written, from ``numpy.random.default_rng(seed)``: sample ``i`` is the same in
a sweep of any size, on any executor. A draw that is not physical (a negative mass, principal
inertias no real body has) is an :class:`InputError` naming the parameter and the sample: a
tolerance that wide is a mistake in the file, and silently clipping or redrawing would
sweep a distribution other than the one written.

Each sample is the experiment's as-built plant of that system with the drawn values, on the
nominal step and log grid, under the unchanged controller (designed on the nominal
system). Its metric (:func:`equiv_bench.tolerances.metric.deviation`) is the largest
nondimensional joint-angle deviation from the *other* system's trajectory (run once), on the
common tau grid: exactly what ``run`` compares; the velocity and torque deviations are
measured and written too. The yield is the fraction of samples within the experiment's
``tolerance``.

How a run is computed (native PD actuators or a vectorised law on ``mujoco.batch``, or the
per-sample Python loop) depends on the experiment only: :mod:`equiv_bench.tolerances.runs`.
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
from equiv_bench.experiment.runner import prepare
from equiv_bench.progress import progress_bar
from equiv_bench.tolerances.draws import ParameterTolerance, check_physical, draw_values, sampled_runs, tolerance_specs
from equiv_bench.tolerances.executors import open_executor
from equiv_bench.tolerances.metric import CONFIDENCE, budget_of, clopper_pearson, verdict_channels, verdict_passes
from equiv_bench.tolerances.runs import Chunk, own_plant, run_chunk, run_plants

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95, 0.99)


# ================================================================== the sweep
@dataclass
class SweepResult:
    experiment: Experiment
    label: str
    seed: int
    parameters: list[ParameterTolerance]
    values: np.ndarray  #: (N, P) SI values drawn
    deviation: np.ndarray  #: (N,) max nondimensional joint-angle deviation from the other system
    per_joint: np.ndarray  #: (N, n) the same per joint
    nominal_deviation: float  #: the undrawn as-built plant's deviation (rounding for an equivalent pair)
    path: str  #: one of :data:`equiv_bench.tolerances.runs.PATHS`
    executor: str
    steps_per_run: int
    wall_seconds: float  #: the N runs, from the first chunk submitted to the last result
    channels: dict[str, np.ndarray] = field(default_factory=dict)  #: (N, n) per channel logged: max |x_hat - x_hat_other|
    scales: dict[str, np.ndarray] = field(default_factory=dict)  #: (N,) per channel: the scale run's verdict divides by
    budget: float = 0.0  #: rad: the joint-angle deviation a sample may have (:func:`~equiv_bench.tolerances.metric.budget_of`)
    passes_verdict: np.ndarray | None = None  #: (N,) whether each sample passes ``run``'s verdict (metric.verdict_channels)
    created: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S%z"))

    @property
    def tolerance(self) -> float:
        """The budget (rad) the yield is counted against."""
        return self.budget

    @property
    def within(self) -> np.ndarray:
        return self.deviation <= self.tolerance

    @property
    def yield_fraction(self) -> float:
        return float(np.mean(self.within))

    @property
    def yield_interval(self) -> tuple[float, float]:
        """The :data:`~equiv_bench.tolerances.metric.CONFIDENCE` interval of the yield (exact binomial)."""
        return clopper_pearson(int(self.within.sum()), len(self.within))

    @property
    def throughput(self) -> float:
        """Simulation steps per second over the sweep's wall time."""
        return len(self.deviation) * self.steps_per_run / self.wall_seconds if self.wall_seconds > 0 else math.inf

    def summary(self) -> dict[str, Any]:
        from equiv_bench.output.report import package_versions
        from equiv_bench.tolerances.executors import cpu_count

        d = self.deviation
        return {
            "experiment": self.experiment.name,
            "source": self.experiment.source,
            "system": self.label,
            "samples": len(d),
            "seed": self.seed,
            "parameters": [p.to_dict() for p in self.parameters],
            "metric": "max over tau and joints of |q_hat(sample) - q_hat(other system)| on the common tau grid (rad)",
            "tolerance": self.tolerance,
            "budget_rad": self.budget,
            "yield": self.yield_fraction,
            "yield_interval": list(self.yield_interval),
            "yield_interval_meaning": f"the {CONFIDENCE:.0%} Clopper-Pearson interval of the yield from {len(d)} samples",
            "verdict_yield": float(np.mean(self.passes_verdict)) if self.passes_verdict is not None and len(self.passes_verdict) else None,
            "verdict_yield_meaning": "the fraction of samples that pass run's verdict: every channel of verdict_channels "
            "within the experiment's tolerance relative to the channel's scale (system 1's, as run takes it)",
            "verdict_channels": verdict_channels(self.experiment, self.channels),
            "within_tolerance": int(self.within.sum()),
            "deviation": {
                "mean": float(d.mean()),
                "std": float(d.std()),
                "min": float(d.min()),
                "max": float(d.max()),
                "quantiles": {f"{q:g}": float(np.quantile(d, q)) for q in QUANTILES},
            },
            "nominal_deviation": self.nominal_deviation,
            "channels": {
                c: {"max": float(v.max()), "median": float(np.median(v.max(axis=1))), "q95": float(np.quantile(v.max(axis=1), 0.95))}
                for c, v in self.channels.items()
            },
            "path": self.path,
            "executor": self.executor,
            "steps_per_run": self.steps_per_run,
            "total_steps": len(d) * self.steps_per_run,
            "wall_seconds": self.wall_seconds,
            "throughput_steps_per_s": self.throughput,
            "cpu_count": cpu_count(),
            "versions": package_versions(),
            "created": self.created,
        }


def sweep(
    exp: Experiment,
    *,
    samples: int | None = None,
    seed: int | None = None,
    executor: str | Any = "local",
    scheduler: str | None = None,
    progress: bool = True,
) -> SweepResult:
    """Draw the samples, run each closed loop on the executor, measure the deviation of each."""
    if exp.tolerances is None:
        raise InputError(exp.source, "tolerances", None, "a tolerances: section (system, samples, seed, parameters) for sweep")
    n = samples if samples is not None else exp.tolerances.samples
    if n < 1:
        raise InputError("<argument>", "--samples", n, "at least 1 sample")
    s = seed if seed is not None else exp.tolerances.seed
    label = exp.tolerances.system
    prepared = prepare(exp)
    side = prepared.sides[label]
    params = tolerance_specs(exp, side)
    values = draw_values(params, n, s)
    check_physical(exp, side, params, values)
    plants, context = sampled_runs(prepared, label, params, values)
    path, reference = context.path, context.reference
    with open_executor(executor, threaded=context.threaded, scheduler=scheduler) as plan:
        nominal = run_chunk(Chunk(context, (own_plant(side),), 1))[0]
        with progress_bar(n, f"sweep {exp.name}", progress) as bar:
            start = time.perf_counter()
            outputs = run_plants(context, plants, plan, progress=bar.update)
            wall = time.perf_counter() - start
    return SweepResult(
        experiment=exp,
        label=label,
        seed=s,
        parameters=params,
        values=values,
        deviation=np.array([o.deviation for o in outputs], dtype=float),
        per_joint=np.array([o.per_joint for o in outputs], dtype=float),
        nominal_deviation=float(nominal.deviation),  # type: ignore[arg-type]
        path=path,
        executor=plan.name,
        steps_per_run=round(side.duration / side.timestep),
        wall_seconds=wall,
        channels=(channels := {c: np.array([o.channels[c] for o in outputs], dtype=float) for c in outputs[0].channels}),
        scales=(scales := {c: np.array([o.scales[c] for o in outputs], dtype=float) for c in outputs[0].scales}),
        budget=budget_of(exp, reference),
        passes_verdict=verdict_passes(exp, channels, scales),
    )


# ================================================================== writing
def write_samples_csv(result: SweepResult, path: Path) -> Path:
    """One row per sample: the drawn values, the deviation (per joint), every other channel's, the verdict."""
    n_joints = result.per_joint.shape[1]
    extra = [c for c in result.channels if c != "q"]

    def components(c: str) -> list[str]:
        if c == "deflection":  # the tip deflection in the hub frame
            return [f"deviation_deflection_{axis}" for axis in ("axial", "horizontal", "vertical")]
        return [f"deviation_{c}_joint{j + 1}" for j in range(result.channels[c].shape[1])]

    verdict = result.passes_verdict is not None and len(result.passes_verdict) == len(result.deviation)
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["sample"]
            + [f"{p.name} [{p.unit}]" if p.unit else p.name for p in result.parameters]
            + ["deviation"]
            + [f"deviation_joint{j + 1}" for j in range(n_joints)]
            + [name for c in extra for name in components(c)]
            + ["within_tolerance"]
            + (["passes_verdict"] if verdict else [])
        )
        for i in range(len(result.deviation)):
            w.writerow(
                [i]
                + [repr(float(v)) for v in result.values[i]]
                + [repr(float(result.deviation[i]))]
                + [repr(float(v)) for v in result.per_joint[i]]
                + [repr(float(v)) for c in extra for v in result.channels[c][i]]
                + [bool(result.within[i])]
                + ([bool(result.passes_verdict[i])] if verdict else [])  # type: ignore[index]
            )
    return path


def write_histogram(result: SweepResult, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = result.deviation
    positive = d[d > 0]
    lo = float(min(positive.min(), result.tolerance)) if positive.size else result.tolerance / 10
    hi = float(max(d.max(), result.tolerance))
    bins = np.logspace(math.log10(lo) - 0.05, math.log10(hi) + 0.05, 40)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.hist(np.clip(d, bins[0], None), bins=bins, color="#4c72b0", alpha=0.85)
    ax.axvline(result.tolerance, color="#c44e52", lw=2, label=f"budget {result.tolerance:g} rad")
    ax.set_xscale("log")
    ax.set_xlabel(r"max nondimensional joint-angle deviation  max$_\tau$ $|\hat q - \hat q_{\mathrm{other}}|$ (rad)")
    ax.set_ylabel("samples")
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # whole samples
    ax.set_title(f"{result.experiment.name}: {len(d)} as-built {result.label} arms, yield {result.yield_fraction:.1%}")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _as_written(result: SweepResult, name: str) -> str:
    """The width as the experiment file gives it (``2 g``, or a relative number)."""
    tol = result.experiment.tolerances
    spec = tol.parameters.get(name) if tol is not None else None
    if spec is None:
        return "-"
    return spec.absolute if spec.absolute is not None else f"{spec.relative:g} relative"


def _interval(bounds: tuple[float, float]) -> str:
    return f"{bounds[0]:.1%} to {bounds[1]:.1%}"


def _action(result: SweepResult, guide: Any) -> str:
    """What to do first when the target is not met: ``tighten m2 from ±0.5% to ±0.434% for 95% yield`` (the
    parameter that costs the most yield, when it alone can reach the target), else ``""``."""
    if guide is None or result.yield_fraction >= guide.target:
        return ""
    for g in sorted(guide.parameters, key=lambda g: -g.explained):
        if g.needed is None:
            continue
        unit = next((p.unit for p in result.parameters if p.name == g.name), "")
        now, needed = ((f"±{100 * w:.3g}%" if g.relative else f"±{w:.3g} {unit}".rstrip()) for w in (g.width, g.needed))
        return f"tighten {g.name} from {now} to {needed} for {guide.target:.0%} yield"
    return ""


def sweep_page(result: SweepResult, folder: Path, guide: Any = None) -> str:
    """The self-contained page of a sweep: yield, histogram, scatter, and what to do (:mod:`~equiv_bench.tolerances.guidance`)."""
    from equiv_bench.output import html

    s = result.summary()
    ok = guide is None or result.yield_fraction >= guide.target
    verdict_yield = s["verdict_yield"]
    lines = [
        f"{s['samples']} as-built {result.label} arms (seed {s['seed']}): {s['within_tolerance']} within the joint-angle budget of {result.budget:g} rad; "
        f"the yield's {CONFIDENCE:.0%} interval is {_interval(result.yield_interval)}.",
        f"Passing run's verdict ({', '.join(s['verdict_channels'])} each within the experiment's tolerance): {verdict_yield:.1%}. "
        "The two yields differ because they ask different questions: the budget bounds the joint angles' largest nondimensional "
        "deviation in rad, the verdict each channel's largest difference relative to its scale against its own tolerance."
        if verdict_yield is not None
        else "",
    ]
    if guide is not None:
        lines.append(
            f"Target yield {guide.target:.0%}: {'met' if ok else 'NOT met'}. The first-order model predicts {guide.predicted_yield:.1%} at the file's widths."
        )
    sections = []
    if guide is not None:
        units = {p.name: p.unit for p in result.parameters}
        rows = [
            [
                g.name,
                g.width,
                "relative" if g.relative else f"absolute ({units.get(g.name) or 'dimensionless'})",
                f"{100 * g.explained:+.1f} points",
                g.needed if g.needed is not None else "not alone",
                g.correlation if g.correlation is not None else "undefined",
            ]
            for g in guide.parameters
        ]
        sections.append(
            html.section(
                "What to do",
                note="Parameters by the yield they cost (the model's yield with the parameter exact, minus at the file's widths), and the width "
                f"each alone would need for {guide.target:.0%} (the others as in the file; 'not alone': others must tighten too, see equiv-bench allocate). "
                "Highlighted: the parameters that cost half a point of yield or more.",
                **html.table(
                    ["parameter", "width", "kind", "yield explained", "width alone for the target", "correlation with deviation"],
                    rows,
                    highlight=[g.explained >= 0.005 for g in guide.parameters],
                ),
            )
        )
    sections.append(
        html.section(
            "Deviations",
            figures=[
                (folder / "histogram.png", "the distribution of the sampled arms' deviation, with the budget"),
                (folder / "scatter.svg", "each sample's deviation against each drawn parameter (red: outside the budget)"),
            ],
            links=[("samples.csv", "every sample: drawn values, deviations, verdict"), ("summary.json", "the summary as data")],
        )
    )
    sections.append(
        html.section(
            "Tolerances drawn",
            **html.table(
                ["parameter", "nominal", "unit", "distribution", "width", "kind", "as written"],
                [[p.name, p.nominal, p.unit, p.distribution, p.width, "relative" if p.relative else "absolute", _as_written(result, p.name)]
                 for p in result.parameters],
            ),
        )
    )
    sections.append(html.section("Runs", pairs=[("path", s["path"]), ("executor", s["executor"]), ("steps per run", s["steps_per_run"]),
                                                ("wall seconds", f"{s['wall_seconds']:.2f}"), ("steps per second", f"{s['throughput_steps_per_s']:.4g}")]))  # fmt: skip
    head = f"YIELD {result.yield_fraction:.1%} ({_interval(result.yield_interval)})"
    action = _action(result, guide)
    if action:  # lead with the action, the yield after it
        head = "TIGHTEN " + action.removeprefix("tighten ")  # the parameter's name as written (m2 is not M2)
        lines = [f"Yield {result.yield_fraction:.1%} ({_interval(result.yield_interval)}).", *lines]
    return html.summary_page(
        f"Sweep: {result.experiment.name}", f"{s['samples']} samples", head, "ok" if ok else "bad", [x for x in lines if x], sections
    )


def write_sweep(result: SweepResult, results_root: Path, guide: Any = None) -> Path:
    """``results/<experiment>/sweep-<run-id>/``: samples.csv, summary.json, histogram.png, scatter.svg, report.html
    (written whole, then renamed); with ``guide`` (:func:`~equiv_bench.tolerances.guidance.guidance`), what to do."""
    from equiv_bench.files import json_text, staged_run_dir
    from equiv_bench.output.html import write_index, write_summary

    with staged_run_dir(results_root, result.experiment.name, prefix="sweep-") as (tmp, final):
        write_samples_csv(result, tmp / "samples.csv")
        summary = result.summary() | ({"guidance": guide.to_dict()} if guide is not None else {})
        (tmp / "summary.json").write_text(json_text(summary))
        write_histogram(result, tmp / "histogram.png")
        write_scatter(result, tmp / "scatter.svg")
        write_summary(tmp, sweep_page(result, tmp, guide), kind="sweep", experiment=result.experiment.name,
                      headline=f"yield {result.yield_fraction:.1%}", css="ok" if guide is None or result.yield_fraction >= guide.target else "bad",
                      outcome="-" if guide is None else "target met" if result.yield_fraction >= guide.target else "target not met",
                      outcome_css="neutral" if guide is None else "ok" if result.yield_fraction >= guide.target else "bad",
                      figures=f"{len(result.deviation)} samples, budget {result.budget:g} rad")  # fmt: skip
    write_index(results_root)
    return final


def write_scatter(result: SweepResult, path: Any) -> Any:
    """The deviation of every sample against each toleranced parameter's drawn value, with the budget (SVG)."""
    import matplotlib
    from matplotlib.backends.backend_svg import FigureCanvasSVG
    from matplotlib.figure import Figure

    params = result.parameters
    cols = min(4, len(params))
    rows = -(-len(params) // cols)
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "equiv-bench"}):
        fig = Figure(figsize=(3.2 * cols, 2.6 * rows))
        axes = fig.subplots(rows, cols, squeeze=False)
        ok = result.within
        for k, p in enumerate(params):
            ax = axes[k // cols, k % cols]
            x = result.values[:, k]
            ax.scatter(x[ok], result.deviation[ok], s=14, color="#4c72b0", label="within budget")
            ax.scatter(x[~ok], result.deviation[~ok], s=14, color="#c44e52", label="outside")
            ax.axhline(result.budget, color="0.3", ls=":", lw=1)
            ax.axvline(p.nominal, color="0.2", ls="--", lw=1, label="nominal")
            ax.set_title(f"{p.name} [{p.unit}]" if p.unit else p.name, fontsize=10)
            ax.tick_params(labelsize=8)
            ax.set_yscale("log")
            ax.grid(alpha=0.3)
        for k in range(len(params), rows * cols):
            axes[k // cols, k % cols].set_visible(False)
        axes[0, 0].legend(fontsize=7)
        fig.supylabel("max joint-angle deviation (rad)", fontsize=9)
        fig.suptitle(f"{result.experiment.name}: deviation of each sampled arm against each drawn parameter (budget dotted)", fontsize=10)
        fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.88, hspace=0.55, wspace=0.35)
        FigureCanvasSVG(fig).print_svg(path, metadata={"Date": None})
    return path
