"""What the flexible link's discretisation costs a run, a sensitivity study and a sweep, side by side (issue 27).

Run: ``.venv/bin/python benchmarks/flexible_sweep_cost.py`` (about ten minutes on 2 cores;
``--quick`` for a smoke run). Prints Markdown (docs/tolerances.md and docs/benchmarks.md quote it)
with the machine, the versions, the load average before and after, and the date.

The experiment is the shipped ``flexible_link_pd_tolerances.yaml`` (Sec. VI.B: the Earth link
and the Moon link designed from it, PD through a 1 rad step of both hub joints, 6 Earth seconds;
Moon links drawn within machining and material tolerances), with both links built either as the
uniform chain of 10 segments (the default before this change) or as the modal chain of 5 (the
default now), from system files written to a temporary folder. In each of ``--rounds`` rounds,
for each layout in turn:

* ``run``: ``equiv_bench.run`` of the nominal pair (both systems, the verdict, no files written);
* ``sensitivity``: ``tolerances.sensitivity`` of the Moon link (every parameter +-, one batch);
* ``sweep``: ``tolerances.sweep`` of ``--samples`` Moon links (same seed, so the same links for
  both layouts), local executor.

Each ratio uniform / modal is taken within its round (a busy machine slows both alike); the
table gives the median ratio, its range, and each layout's best wall time. Beside the cost, each
layout's accuracy against the hub-beam (worst plane of the Moon link: the first three frequency
errors, the third shape's MAC, the static deflection, the step response over ten periods) and
what the sweep concluded (the deviation of each sample from the Earth link: median, 95%, max,
yield), with the per-sample difference between the two layouts' deviations; with
``--reference N`` also the first N samples again on a uniform chain of 30 segments, each as a
``run`` of the Earth link against that Moon link (the sweep's deviation is ``run``'s joint-angle
error), against which each layout's per-sample deviations are compared. (Not as a sweep: a sweep
whose runs are longer than about 520,000 steps reports a nominal deviation of 0.07-0.23 rad where
``run`` finds the pair equivalent; left for its own issue.)
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from flexible_convergence import targets  # noqa: E402
from run import link_system_file  # noqa: E402

from equiv_bench.experiment.files import load_experiment  # noqa: E402
from equiv_bench.experiment.runner import prepare, run  # noqa: E402
from equiv_bench.similitude.system import load_system  # noqa: E402
from equiv_bench.tolerances.sensitivity import sensitivity  # noqa: E402
from equiv_bench.tolerances.sweep import sweep  # noqa: E402

EXPERIMENTS = ROOT / "experiments"
SHIPPED = EXPERIMENTS / "flexible_link_pd_tolerances.yaml"
DESIGN = EXPERIMENTS / "designs" / "flexible_link_moon.yaml"
#: label -> (discretisation, segments)
LAYOUTS: dict[str, tuple[str, int]] = {"uniform, N = 10 (before)": ("uniform", 10), "modal, N = 5 (now)": ("modal", 5)}
REFERENCE = ("uniform", 30)


def experiment_file(discretisation: str, segments: int, folder: Path) -> Path:
    """The shipped tolerance experiment with both links built as ``discretisation`` with ``segments``."""
    earth = link_system_file(segments, folder, discretisation)
    design = yaml.safe_load(DESIGN.read_text())
    design["system"] = str(earth)
    design.pop("output", None)
    design_path = folder / f"moon_design_{discretisation}_{segments}.yaml"
    design_path.write_text(yaml.safe_dump(design, sort_keys=False))
    data = yaml.safe_load(SHIPPED.read_text())
    data["system1"] = str(earth)
    data["system2"] = {"design": str(design_path)}
    path = folder / f"flexible_link_pd_tolerances_{discretisation}_{segments}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def timed(fn, *args, **kwargs):  # type: ignore[no-untyped-def]
    start = time.perf_counter()
    out = fn(*args, **kwargs)
    return time.perf_counter() - start, out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=64, help="Moon links per sweep (default 64)")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    parser.add_argument("--reference", type=int, default=4, metavar="N", help="samples rerun on the uniform 30-segment chain (default 4; 0: none)")
    parser.add_argument("--reference-segments", type=int, default=REFERENCE[1], metavar="N", help=f"the reference's uniform segments (default {REFERENCE[1]})")
    parser.add_argument("--quick", action="store_true", help="a smoke run: 4 samples, one round, no reference (not a measurement)")
    args = parser.parse_args()
    if args.quick:
        args.samples, args.rounds, args.reference = 4, 1, 0
    load_before = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M %Z")
    out: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        files = {label: experiment_file(*layout, folder) for label, layout in LAYOUTS.items()}
        exps = {label: load_experiment(path) for label, path in files.items()}
        steps = {}
        for label, exp in exps.items():
            side = prepare(exp).sides["system2"]
            steps[label] = (round(side.duration / side.timestep), side.timestep)
        wall: dict[str, dict[str, list[float]]] = {what: {label: [] for label in exps} for what in ("run", "sensitivity", "sweep", "sweep runs")}
        sweeps, sens, runs = {}, {}, {}
        for r in range(args.rounds):
            for label, exp in exps.items():
                t, runs[label] = timed(run, exp)
                wall["run"][label].append(t)
                t, sens[label] = timed(sensitivity, exp, system="system2", progress=False)
                wall["sensitivity"][label].append(t)
                t, sweeps[label] = timed(sweep, exp, samples=args.samples, progress=False)
                wall["sweep"][label].append(t)
                wall["sweep runs"][label].append(sweeps[label].wall_seconds)
                print(f"  round {r + 1} {label}: run {wall['run'][label][-1]:.1f} s, sensitivity {wall['sensitivity'][label][-1]:.1f} s, "
                      f"sweep {t:.1f} s", file=sys.stderr)  # fmt: skip
        reference = None
        if args.reference:
            ref_exp = load_experiment(experiment_file(REFERENCE[0], args.reference_segments, folder))
            drawn = sweeps[list(exps)[-1]]  # the draws of the seed, the same for every layout
            start = time.perf_counter()
            deviations = []
            for i in range(args.reference):
                built = {p.name: f"{float(v)!r} {p.unit}" for p, v in zip(drawn.parameters, drawn.values[i], strict=True)}
                side = ref_exp.system2.model_copy(update={"set": built})
                deviations.append(run(ref_exp.model_copy(update={"system2": side})).comparison.errors["q"].max_abs)
                print(f"  reference sample {i}: {deviations[-1]:.6g}", file=sys.stderr)
            reference = np.array(deviations)
            t_ref = time.perf_counter() - start
            ref_step = prepare(ref_exp).sides["system2"].timestep
        accuracy = {label: targets(load_system(Path(exp.system1.file or "")), LAYOUTS[label][1], LAYOUTS[label][0]) for label, exp in exps.items()}
    load_after = os.getloadavg()

    before, now = list(exps)
    out.append(f"# flexible-link layouts: cost and accuracy, {started}")
    out.append("")
    out.append(
        f"Machine: {os.cpu_count()} CPUs (os.cpu_count), {platform.machine()}, Python {platform.python_version()}, "
        f"mujoco {mujoco.__version__}, numpy {np.__version__}; load average {load_before[0]:.2f} before, {load_after[0]:.2f} after."
    )
    out.append(f"Experiment: {SHIPPED.name}; sweep of {args.samples} Moon links (seed {exps[now].tolerances.seed}), local executor; {args.rounds} rounds.")
    out.append("")
    out.append("| layout | Moon link steps per run | step (us) | error 1 | error 2 | error 3 | MAC 3 | static | step response |")
    out.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for label in exps:
        a = accuracy[label]
        out.append(
            f"| {label} | {steps[label][0]:,} | {steps[label][1] * 1e6:.1f} | {a['err1']:+.3%} | {a['err2']:+.3%} | {a['err3']:+.3%} | "
            f"{a['mac3']:.4f} | {a['static']:+.3%} | {a['step']:.2%} |"
        )
    out.append("")
    out.append("| what | uniform, N = 10: best wall s | modal, N = 5: best wall s | uniform / modal (median of rounds, range) |")
    out.append("|---|---:|---:|---:|")
    for what, times in wall.items():
        ratios = [a / b for a, b in zip(times[before], times[now], strict=True)]
        out.append(
            f"| {what} | {min(times[before]):.2f} | {min(times[now]):.2f} | {statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f}) |"
        )
    per = {label: min(wall["sweep"][label]) / args.samples for label in exps}
    sps = {label: sweeps[label].throughput for label in exps}
    out.append("")
    ratios = [a / b for a, b in zip(wall["sweep"][before], wall["sweep"][now], strict=True)]
    out.append(
        f"Per sweep sample (the whole sweep's wall time / samples, best round): {per[before]:.3f} s against {per[now]:.3f} s; "
        f"within a round the modal sweep is {statistics.median(ratios):.2f}x cheaper (median; {min(ratios):.2f}-{max(ratios):.2f}). "
        f"The runs' steps/s: {sps[before]:,.0f} against {sps[now]:,.0f} (a 5-segment step costs {sps[before] / sps[now]:.2f} "
        f"of a 10-segment one), and a run takes {steps[before][0] / steps[now][0]:.2f}x fewer steps."
    )
    out.append("")
    out.append("| layout | deviation median (rad) | 95% | max | yield | verdict yield | nominal deviation |")
    out.append("|---|---:|---:|---:|---:|---:|---:|")
    for label in exps:
        s = sweeps[label]
        dev = s.deviation
        verdict = f"{np.mean(s.passes_verdict):.1%}" if s.passes_verdict is not None else ""
        out.append(
            f"| {label} | {np.median(dev):.4g} | {np.quantile(dev, 0.95):.4g} | {dev.max():.4g} | {np.mean(dev <= s.budget):.1%} | {verdict} | {s.nominal_deviation:.2g} |"
        )
    diff = np.abs(sweeps[before].deviation - sweeps[now].deviation) / sweeps[before].deviation
    out.append("")
    out.append(f"Per sample, |deviation(modal) - deviation(uniform)| / deviation(uniform): median {np.median(diff):.2%}, max {diff.max():.2%}.")
    if reference is not None:
        k = args.reference
        cells = []
        for label in exps:
            rel = np.abs(sweeps[label].deviation[:k] - reference) / reference
            cells.append(f"{label}: median {np.median(rel):.2%}, max {rel.max():.2%}")
        out.append(
            f"Against the first {k} samples on the uniform chain of {args.reference_segments} segments (step {ref_step * 1e6:.1f} us, {t_ref:.0f} s), "
            "|deviation - reference| / reference: " + "; ".join(cells) + "."
        )
    out.append(
        "Run and sensitivity per layout: run() verdicts "
        + ", ".join(f"{label}: {'equivalent' if runs[label].equivalent else 'NOT equivalent'} (q {runs[label].comparison.errors['q'].max_abs:.1e})" for label in exps)
        + "; sensitivity runs "
        + ", ".join(f"{sens[label].runs}" for label in exps)
        + "."
    )
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
