"""``sensitivity``, ``sweep`` and ``allocate``: what each pi group does to the trajectory, what manufacturing
tolerances do to the yield, and which tolerances buy a target yield."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from equiv_bench.commands.arguments import seed
from equiv_bench.experiment.files import load_experiment
from equiv_bench.files import json_line
from equiv_bench.tolerances.executors import EXECUTOR_KINDS


def _executor_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--executor",
        choices=EXECUTOR_KINDS,
        default="local",
        help="where the runs execute: local (every core, the faster way measured), process (process pool), serial, dask",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="the dask scheduler, e.g. tcp://10.0.0.5:8786 (with --executor dask; without it, a local cluster of every core)",
    )
    p.add_argument("--results", type=Path, default=Path("results"), help="results root (default: ./results)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sensitivity", help="sensitivity of the nondimensional trajectory to every pi group, ranked, with allowed tolerances"
    )
    p.add_argument("experiment", type=Path, help="an experiment file (YAML)")
    p.add_argument(
        "--system", choices=("system1", "system2"), default="system2", help="the system whose plant is perturbed (default system2)"
    )
    p.add_argument(
        "--budget",
        type=float,
        metavar="RAD",
        help="joint-angle error budget (rad) for the allowed tolerances (default: tolerances.budget, else the experiment's joint-angle tolerance times the joint angles' scale on the nominal run)",
    )
    p.add_argument(
        "--sobol",
        type=int,
        metavar="N",
        help="also Sobol indices of the sweep metric over the file's tolerance ranges, from N (P + 2) runs (N a power of 2)",
    )
    p.add_argument("--seed", type=seed, metavar="S", help="seed of the Sobol sequence (default: tolerances.seed)")
    _executor_options(p)
    p.set_defaults(func=cmd_sensitivity)

    p = sub.add_parser("sweep", help="Monte Carlo sweep of the experiment's manufacturing tolerances: deviation distribution and yield")
    p.add_argument("experiment", type=Path, help="an experiment file (YAML) with a tolerances section")
    p.add_argument("--samples", type=int, metavar="N", help="number of sampled arms (default: tolerances.samples)")
    p.add_argument("--seed", type=seed, metavar="S", help="random seed (default: tolerances.seed)")
    p.add_argument("--target-yield", type=float, default=0.95, metavar="Y", help="the yield the page's advice aims at (default 0.95)")
    p.add_argument("--no-guidance", action="store_true", help="skip the advice (its first-order model costs one batch of sensitivity runs)")
    _executor_options(p)
    p.set_defaults(func=cmd_sweep)
    register_allocate(sub)


def register_allocate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("allocate", help="manufacturing tolerances that meet a target yield at least cost, verified by a fresh sweep")
    p.add_argument("experiment", type=Path, help="an experiment file (YAML) with a tolerances section")
    p.add_argument("--yield", dest="target", type=float, default=0.95, metavar="Y", help="target yield (default 0.95)")
    p.add_argument("--budget", type=float, metavar="RAD", help="joint-angle deviation budget (rad) a sampled arm may have (default: tolerances.budget, else the experiment's joint-angle tolerance times the joint angles' scale on the nominal run)")
    p.add_argument("--samples", type=int, default=1000, metavar="N", help="arms in each verifying sweep (default 1000)")
    p.add_argument("--seed", type=seed, metavar="S", help="seed of the verifying sweeps, plus 1 (default: tolerances.seed)")
    p.add_argument("--rounds", type=int, default=3, metavar="R", help="most verifying sweeps (default 3)")
    _executor_options(p)
    p.set_defaults(func=cmd_allocate)


def _check_scheduler(args: argparse.Namespace) -> None:
    """Arguments checked before any work: ``--scheduler`` only with dask, a writable ``--results``."""
    from equiv_bench.errors import InputError
    from equiv_bench.output.report import check_results_root

    if args.executor != "dask" and args.scheduler:
        raise InputError("<argument>", "--scheduler", args.scheduler, "no --scheduler unless --executor dask")
    check_results_root(args.results)


def _fmt(x: float | None, spec: str = ".3g") -> str:
    if x is None:
        return "-"
    return "inf" if not math.isfinite(x) else format(x, spec)


def cmd_sensitivity(args: argparse.Namespace) -> int:
    from equiv_bench.tolerances.sensitivity import sensitivity, write_sensitivity

    _check_scheduler(args)
    exp = load_experiment(args.experiment)
    if args.sobol is not None:  # before the local analysis: a bad --sobol ends in one error, not after minutes
        from equiv_bench.tolerances.sobol import check_sobol

        check_sobol(exp, args.sobol)
    result = sensitivity(
        exp, system=args.system, budget=args.budget, executor=args.executor, scheduler=args.scheduler, progress=not args.no_progress
    )
    global_ = None
    if args.sobol is not None:
        from equiv_bench.tolerances.sobol import sobol

        global_ = sobol(exp, args.sobol, seed=args.seed, executor=args.executor, scheduler=args.scheduler, progress=not args.no_progress)
    folder = write_sensitivity(result, args.results, global_)
    if args.json:
        out = {"run_dir": str(folder), "ranking": result.to_dict()["ranking"], "skipped": result.skipped}
        if global_ is not None:
            out["sobol"] = global_.to_dict()
        print(json_line(out))
        return 0
    print(f"{exp.name}: sensitivity of q_hat to the pi groups of {result.label} ({result.runs} runs, {result.path}, {result.executor})")
    print(f"  budget {result.budget:g} rad; S = max |X_j| |Pi_j| (rad per 100% change); allowed = budget / S (parameter alone)")
    table = result.table()
    wp = max([10, *(len(r["parameter"]) for r in table)])  # an MJCF arm's addresses are longer than a system's names
    wg = max([30, *(len(r["group"]) for r in table)])
    print(f"  {'rank':>4}  {'parameter':<{wp}} {'group':<{wg}} {'Pi':>10} {'S':>10} {'allowed':>9} {'abs. allowed':>20}  step")
    for row in table:
        rank = f"{row['rank']}" if row["kind"] == "pi_group" else f"b{row['rank']}"
        absolute = f"{_fmt(row['allowed_absolute'])} {row['unit']}".strip()
        print(
            f"  {rank:>4}  {row['parameter']:<{wp}} {row['group']:<{wg}} {_fmt(row['Pi'], '.4g'):>10} {_fmt(row['S_rad_per_100pct']):>10} "
            f"{_fmt(row['allowed_relative'] * 100 if row['allowed_relative'] is not None else None, '.3g'):>8}% {absolute:>20}  {row['step']:g}"
        )
    if result.skipped:
        print("  not analysed: " + "; ".join(f"{s['parameter']} ({s['reason']})" for s in result.skipped))
    if global_ is not None:
        print(
            f"  Sobol indices of the sweep metric over the tolerance ranges: {global_.runs} runs (N = {global_.base_samples}, "
            f"{global_.wall_seconds:.1f} s); +- the {100 * 0.95:.0f}% bootstrap half-width"
        )
        ws = max([10, *(len(r["parameter"]) for r in global_.table())])
        for row in global_.table():
            print(f"    {row['parameter']:<{ws}} S1 {row['S1']:7.3f} +- {row['S1_conf']:.3f}   ST {row['ST']:7.3f} +- {row['ST_conf']:.3f}")
    print(f"  written: {folder}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from equiv_bench.tolerances.metric import CONFIDENCE
    from equiv_bench.tolerances.sweep import sweep, write_sweep

    _check_scheduler(args)
    if not 0 < args.target_yield < 1:
        from equiv_bench.errors import InputError

        raise InputError("<argument>", "--target-yield", args.target_yield, "a yield between 0 and 1, e.g. 0.95")
    exp = load_experiment(args.experiment)
    result = sweep(
        exp, samples=args.samples, seed=args.seed, executor=args.executor, scheduler=args.scheduler, progress=not args.no_progress
    )
    guide = None
    if not args.no_guidance:
        from equiv_bench.tolerances.guidance import guidance

        guide = guidance(result, args.target_yield, executor=args.executor if args.executor != "dask" else "local", progress=not args.no_progress)
    folder = write_sweep(result, args.results, guide)
    s = result.summary()
    if args.json:
        keys = (
            "yield",
            "yield_interval",
            "within_tolerance",
            "samples",
            "seed",
            "tolerance",
            "deviation",
            "executor",
            "path",
            "throughput_steps_per_s",
            "wall_seconds",
        )
        print(json_line({"run_dir": str(folder)} | {k: s[k] for k in keys}))
        return 0
    q = s["deviation"]["quantiles"]
    print(f"{exp.name}: {s['samples']} as-built {result.label} arms (seed {s['seed']}): yield {s['yield']:.1%} within {s['tolerance']:g} "
          f"({CONFIDENCE:.0%} interval {s['yield_interval'][0]:.1%} to {s['yield_interval'][1]:.1%})")  # fmt: skip
    print(
        f"  deviation: median {q['0.5']:.3e}, 95% {q['0.95']:.3e}, max {s['deviation']['max']:.3e} (nominal {s['nominal_deviation']:.1e})"
    )
    print(
        f"  {s['total_steps']} steps in {s['wall_seconds']:.2f} s: {s['throughput_steps_per_s']:.4g} steps/s ({result.path}; {result.executor})"
    )
    if guide is not None:
        worst = guide.parameters[0]
        print(
            f"  what to do (first-order model: {guide.predicted_yield:.1%} at the file's widths): {worst.name} costs the most yield "
            f"({100 * worst.explained:+.1f} points); "
            + ", ".join(f"{g.name} alone needs {g.needed:.3g}" if g.needed is not None else f"{g.name} alone cannot reach {guide.target:.0%}" for g in guide.parameters[:3])
        )
    print(f"  written: {folder} (report.html)")
    return 0


def cmd_allocate(args: argparse.Namespace) -> int:
    from equiv_bench.tolerances.allocate import allocate, write_allocation
    from equiv_bench.tolerances.metric import CONFIDENCE

    _check_scheduler(args)
    exp = load_experiment(args.experiment)
    result = allocate(
        exp,
        target=args.target,
        budget=args.budget,
        samples=args.samples,
        seed=args.seed,
        rounds=args.rounds,
        executor=args.executor,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    folder = write_allocation(result, args.results)
    d = result.to_dict()
    if args.json:
        print(
            json_line(
                {"run_dir": str(folder)}
                | {k: d[k] for k in ("target_yield", "budget_rad", "allocation", "total_cost", "verification", "met", "guaranteed")}
            )
        )
        return 0 if result.met else 1
    print(f"{exp.name}: tolerances for yield {result.target:g} within {result.budget:g} rad (cost = sum c log2(file width / width))")
    wa = max([10, *(len(r["parameter"]) for r in d["allocation"])])
    print(f"  {'parameter':<{wa}} {'file width':>14} {'allocated':>14} {'tightened':>9} {'cost':>6}")
    for row in d["allocation"]:
        unit = "" if row["width_kind"] == "relative" else " " + row["width_kind"].removeprefix("absolute (").removesuffix(")")
        rel = "rel" if row["width_kind"] == "relative" else ""
        print(
            f"  {row['parameter']:<{wa}} {row['file_width']:>10.4g}{unit or ' ' + rel:>4} {row['allocated_width']:>10.4g}{unit or ' ' + rel:>4} "
            f"{row['tightened_by']:>8.2f}x {row['cost']:>6.2f}"
        )
    print(f"  predicted yield (first-order surrogate) {d['surrogate']['predicted_yield']:.3f}; total cost {result.cost:.2f}")
    for v in d["verification"]:
        lo, hi = v["interval"]
        within = "target within" if v["target_within_interval"] else "target outside"
        print(
            f"  verifying sweep {v['round']}: {v['samples']} arms (seed {v['seed']}): yield {v['yield']:.3f}, "
            f"{100 * v['confidence_level']:.0f}% interval [{lo:.3f}, {hi:.3f}] ({within}; {v['wall_seconds']:.0f} s)"
        )
    final = result.final
    if not result.met:
        verdict = f"NOT met: the verifying yield {final.measured:.1%} is below the target {result.target:.1%}"
    elif result.guaranteed:
        verdict = f"met: yield {final.measured:.1%} >= {result.target:.1%}, the whole {100 * CONFIDENCE:.0f}% interval at or above it"
    else:
        verdict = (
            f"met: yield {final.measured:.1%} >= {result.target:.1%} (not guaranteed: the {100 * CONFIDENCE:.0f}% interval reaches down to "
            f"{final.interval[0]:.1%}; more --samples narrow it)"
        )
    print(f"  {verdict}; written: {folder}")
    return 0 if result.met else 1
