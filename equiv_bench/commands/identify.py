"""``make-log``, ``identify`` and ``predict``: the prototype in the loop (:mod:`equiv_bench.identify`)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from equiv_bench.commands.arguments import seed
from equiv_bench.errors import InputError
from equiv_bench.files import check_distinct_outputs, check_output_dir, check_output_file, check_results_folder, json_line, staged_files
from equiv_bench.progress import progress_bar


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("make-log", help="a realistic prototype log from a simulated as-built arm (a log recipe: docs/identify.md)")
    p.add_argument("recipe", type=Path, help="a log recipe (YAML): the design, the as-built errors, the motion, the sensors")
    p.add_argument("-o", "--output", type=Path, help="the log CSV to write (default: <recipe name>.csv here); the truth goes beside it")
    p.add_argument("--seed", type=seed, help="random seed (default: the recipe's)")
    p.add_argument("--force", action="store_true", help="replace an existing log")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=cmd_make_log)

    p = sub.add_parser("identify", help="the as-built parameters of a prototype from its logs (mujoco.sysid), with intervals")
    p.add_argument("system", type=Path, metavar="DESIGN", help="the prototype's design: a rigid_arm system file, or an MJCF model of any arm (.xml)")
    p.add_argument("logs", type=Path, nargs="+", metavar="LOG", help="log CSVs (columns 't [s]', 'q1 [rad]' or 'q_<joint> [rad]', 'tau1 [N*m]', ...), a run's system CSV, or ROS 2 bags (--topic)")
    p.add_argument("--unknowns", "--free", dest="free", metavar="LIST",
                   help="comma-separated unknowns or patterns to identify (joint.*.damping; -NAME removes; default auto: a system file's m_i, J_iyy, Ih_i, "
                        "cv_i, fc_i, payload, delay; an MJCF arm's joint armature, damping, frictionloss, encoder offset, body mass and centre of mass, delay)")  # fmt: skip
    p.add_argument("--joints", metavar="LIST", help="an MJCF design's joints the log names, in its column order (default: every named hinge)")
    p.add_argument("--torque", choices=("commanded", "measured"), default="commanded",
                   help="what the log's torque columns are: the controller's commands (default; output error by simulation) or measured joint "
                        "torques (torque sensors: the inverse-dynamics residual, linear in the inertial parameters)")  # fmt: skip
    p.add_argument("--validate", metavar="FRACTION", type=float, default=0.3,
                   help="hold out the last FRACTION of each log's time and report both models' residual on it (default 0.3; 0: none)")
    p.add_argument("--experiment", type=Path, help="an experiment whose system 1 is the flight arm: pi groups against it, ranked by effect, and the compensation check")
    p.add_argument("--timestep", metavar="SECONDS", type=float, help="the identification model's step (default: the design model's)")
    p.add_argument("--window", metavar="TAU", type=float,
                   help="window length in nondimensional time (default 2, i.e. 2 / Omega seconds, for a system file; 0.5 for an MJCF arm, whose many joints drift apart sooner)")
    p.add_argument("--max-seconds", metavar="S", type=float, help="wall-time budget of the fit (default 1800 s): past it, one line and no result")
    p.add_argument("--results", type=Path, default=Path("results"), help="results root (default: ./results)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--topic", metavar="TOPIC", help="a ROS 2 bag log's sensor_msgs/msg/JointState topic (default /joint_states)")
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("predict", help="the flight arm's motion predicted from a prototype log, with a bound, judged as run judges")
    p.add_argument("experiment", type=Path, help="system 1: the flight arm; system 2: the prototype's design; the log is system 2 running it")
    p.add_argument("log", type=Path, help="the prototype's log of the experiment (a CSV with units in its header, a run folder of system 2, or a ROS 2 bag: --topic)")
    p.add_argument("--identified", type=Path, required=True, metavar="FOLDER", help="an identify output folder (the deviations the bound comes from)")
    p.add_argument("--samples", type=int, default=32, metavar="N", help="Monte Carlo prototypes (default 32)")
    p.add_argument("--check", action="store_true", help="exit 1 unless every channel's prediction error is within its bound (for CI)")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--results", type=Path, default=Path("results"), help="results root (default: ./results)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--topic", metavar="TOPIC", help="a ROS 2 bag log's sensor_msgs/msg/JointState topic (default /joint_states)")
    p.set_defaults(func=cmd_predict)


# ------------------------------------------------------------------ make-log
def cmd_make_log(args: argparse.Namespace) -> int:
    from equiv_bench.identify.logs import write_log
    from equiv_bench.identify.synthetic import load_recipe, plan_log

    recipe = load_recipe(args.recipe)
    if args.seed is not None:
        recipe = recipe.model_copy(update={"seed": args.seed})
    out = args.output or Path(f"{args.recipe.stem}.csv")
    if out.suffix.lower() != ".csv":  # so --force replaces a log, never a recipe, a truth or a model
        raise InputError("<argument>", "--output", str(out), "a log file name ending in .csv (the truth goes beside it as NAME.truth.yaml)")
    truth_path = out.with_name(out.stem + ".truth.yaml")
    plan = plan_log(recipe)  # every input read and checked, the cost within budget
    check_output_file(out, force=args.force, what="log (--output)")
    check_output_file(truth_path, force=args.force, what="truth file beside the log")
    check_distinct_outputs({"the log (--output)": out, "the truth file": truth_path})
    syn = plan.run()
    comments = (
        f"generated by equiv-bench make-log from {args.recipe} (seed {recipe.seed}): {syn.info['motion']}",
        f"the arm as built (the truth identification must find): {truth_path.name}",
        f"transport delay {syn.delay:g} s; physics step {syn.info['physics_step_s']:.4g} s; controller period {syn.info['controller_period_s']:.4g} s",
    )
    with staged_files(out, truth_path) as (tmp_log, tmp_truth):  # both files whole, or neither
        write_log(tmp_log, syn.log, comments)
        syn.truth.write(tmp_truth)
    _recipe_stability(plan, syn)
    lg = syn.log
    print(f"{out}: {lg.q.t[-1] - lg.q.t[0]:.3g} s; angles at {1 / lg.q.period:.4g} Hz, torques at {1 / lg.tau.period:.4g} Hz; {syn.info['motion']}")
    print(f"  truth: {truth_path} ({', '.join(_differences(syn.design, syn.truth))}; delay {syn.delay:g} s)")
    return 0


def _recipe_stability(plan: Any, syn: Any) -> None:
    """One warning line on stderr when the recipe's delay or gains make its loop unstable or poorly damped."""
    from equiv_bench.identify.stability import recipe_stability

    line = recipe_stability(plan, syn.trajectory).warning()
    if line:
        print(line, file=sys.stderr)


def _differences(design: Any, truth: Any) -> list[str]:
    if hasattr(truth, "parameters"):  # a system file's truth
        changed = {name: (q.value, design.get(name, 0.0)) for name, q in truth.parameters.items()}
    else:
        designed = design.values()
        changed = {name: (v, designed.get(name, 0.0)) for name, v in truth.values.items()}
    out = []
    for name, (v, d) in changed.items():
        if v != d:
            out.append(f"{name} {(v - d) / d:+.1%}" if d else f"{name} = {v:.4g} (design 0)")
    return out


# ------------------------------------------------------------------ identify
def _fmt(x: float | None, spec: str = ".6g") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, spec)


def cmd_identify(args: argparse.Namespace) -> int:
    from equiv_bench.experiment.files import load_experiment
    from equiv_bench.identify.designs import expand, load_design
    from equiv_bench.identify.identify import identify
    from equiv_bench.identify.output import write_identification

    joints = [j.strip() for j in args.joints.split(",") if j.strip()] if args.joints else None
    design = load_design(args.system, joints, others_held=args.torque == "measured")
    if args.torque == "measured" and design.kind == "system":  # measured torques: the generated model's bodies and joints
        from equiv_bench.identify.designs import ModelDesign
        from equiv_bench.models import build_xml

        design = ModelDesign.from_xml(build_xml(design.system), design.name, design.joint_names)
    root = check_output_dir(args.results, what="results folder (--results)")
    check_results_folder(root, design.name)  # where the identification goes, before the fit
    if args.timestep is not None and not args.timestep > 0:
        raise InputError("<argument>", "--timestep", args.timestep, "a positive step in seconds")
    window = design.default_window if args.window is None else args.window
    if not window > 0:
        raise InputError("<argument>", "--window", args.window, "a positive window length in nondimensional time")
    logs = [_read(p, design, args.topic) for p in args.logs]
    table = design.candidates(logs)
    if args.torque == "measured":
        from equiv_bench.identify.measured import measured_unknowns

        unknowns = measured_unknowns(design, logs, args.free)
    else:
        unknowns = expand(args.free, table, design.default_unknowns(args.torque), "<argument>", design.not_seen())
    exp = load_experiment(args.experiment) if args.experiment else None
    if exp is not None:
        _check_experiment_prototype(exp, design)  # before the fit: the experiment's system 2 is this design
    with progress_bar(None, "identify", not args.no_progress, unit="iteration") as bar:
        say = (lambda line: bar.write(line, file=sys.stderr)) if not args.no_progress else None
        ident = identify(design, logs, unknowns, timestep=args.timestep, window=window / design.Omega, progress=bar.update,
                         max_seconds=args.max_seconds, say=say, torque=args.torque, validate=args.validate, candidates=table)  # fmt: skip
    warn = getattr(ident.problem, "contact_warning", None)
    if warn is not None and (line := warn()):
        print(line, file=sys.stderr)
    flight = _flight(exp, ident, not args.no_progress) if exp is not None else None
    folder = write_identification(ident, root, flight)
    data = ident.to_dict()
    if args.json:
        print(json_line({"run_dir": str(folder), "seconds": ident.seconds, "parameters": data["parameters"], "validation": data["validation"], "validation_skipped": data.get("validation_skipped"),
                         "assessment": data["assessment"], "logs_as_read": data["logs_as_read"]} | ({"flight": flight} if flight else {})))  # fmt: skip
        return 0
    print(ident.assessment.banner)
    unit = "rad" if ident.problem.kind == "commanded" else "of the torque"
    size = f"{ident.problem.W} windows" if ident.problem.kind == "commanded" else f"{sum(ident.problem.chunk_sizes())} samples"
    print(f"{design.name}: identified from {len(logs)} log{'s' if len(logs) > 1 else ''} in {ident.seconds:.1f} s "
          f"({ident.iterations} iterations, {size}, RMS residual {', '.join(f'{x:.3g}' for x in ident.residual_rms)} {unit})")  # fmt: skip
    width = max(9, *(len(e.unknown.name) for e in ident.estimates))
    print(f"  {'parameter':<{width}} {'design':>12} {'identified':>13} {'+-':>10} {'change':>9}  unit")
    for e in ident.estimates:
        u = e.unknown
        if e.identifiable:
            change = f"{(e.value - u.design) / u.design:+.2%}" if u.design else "(new)"
            note = f"  ({e.note})" if e.note else ""
            print(f"  {u.name:<{width}} {_fmt(u.design):>12} {_fmt(e.value):>13} {_fmt(e.interval, '.2g'):>10} {change:>9}  {u.unit}{note}")
        else:
            print(f"  {u.name:<{width}} {_fmt(u.design):>12} {'unidentifiable':>13} {'':>10} {'':>9}  {e.note}")
    print("  (+-: every identified parameter within its interval together with 95%, plus the model's step error)")
    if ident.validation is not None:
        for line in ident.validation.lines():
            print(line)
    elif ident.validation_skipped:
        print(f"  validation skipped: {ident.validation_skipped}")
    seen = ident.to_dict()["not_identifiable_from_planar_motion"]
    if seen:
        print(f"  not seen by planar motion (kept at design): {', '.join(seen)}")
    if flight is not None:
        print(f"  pi groups against {flight['flight_arm']}, ranked by effect on q_hat (first order, Sec. IV.A):")
        for row in [r for r in flight["pi_groups"] if r.get("rank")][:8]:
            rel, flight_value = row["relative_deviation"], row["flight"]
            if rel is not None and flight_value:
                dev = f"{rel:+.3%} +- {row['interval'] / abs(flight_value):.2g}"
            else:
                dev = f"{row['deviation']:+.4g} +- {_fmt(row['interval'], '.2g')} (flight 0)"
            print(f"    {row['rank']:>2}. {row['group']:<10} {dev:>30}   effect on q_hat {row['effect_q_hat_rad']:.3g} rad (+- {row['effect_interval_rad']:.2g})")
        comp = flight["compensation"]
        print(f"  compensation (Eq. 25) from the identified model, with its delay ({comp.get('delay_s', 0) * 1e3:.3g} ms): {comp['compensated']['verdict']}")
        if "compensated_every_step" in comp:
            print(f"    applied every step (no hold): {comp['compensated_every_step']['verdict']}")
        print(f"    without it: {comp['uncompensated']['verdict']}")
    print(f"  written: {folder} ({design.as_built_file}, identification.json, sysid_report.html)")
    return 0


def _read(path: Path, design: Any, topic: str | None) -> Any:
    """The log at ``path`` (a CSV, a run, a ROS 2 bag) for ``design``'s joints; what a bag's log left out, one line on stderr."""
    from equiv_bench.identify.bags import bag_note
    from equiv_bench.identify.logs import read_log

    log = read_log(path, design.n_joints, design.joint_names, topic=topic)
    note = bag_note(log)
    if note:
        print(note, file=sys.stderr)
    return log


def _check_experiment_prototype(exp: Any, design: Any) -> None:
    """The experiment's system 2 must be the design identified (checked before the fit, in a second)."""
    from equiv_bench.experiment.runner import prepare
    from equiv_bench.identify.flight import experiment_design

    side = prepare(exp).sides["system2"]
    odd = design.same_as(experiment_design(side))
    if odd:
        shown = ", ".join(odd[:6]) + (f" and {len(odd) - 6} more" if len(odd) > 6 else "")
        raise InputError(exp.source, "system2", side.name, f"the design identified ({design.source}; differs in {shown})")


def _flight(exp: Any, ident: Any, progress: bool) -> dict[str, Any]:
    from equiv_bench.experiment.runner import prepare
    from equiv_bench.identify.flight import compensation_check, pi_group_table, sensitivities
    from equiv_bench.identify.predict import identified_of

    prepared = prepare(exp)
    flight_side = prepared.sides["system1"]
    known = identified_of(ident)
    known.check_design(prepared.sides["system2"], exp.source)
    with progress_bar(2 * len(known.intervals), "sensitivity", progress) as bar:
        sens = sensitivities(prepared, known, progress=bar.update)
    stability = _stability(prepared, known)
    return {
        "experiment": exp.name,
        "experiment_source": exp.source,
        "flight_arm": flight_side.name,
        "pi_groups": pi_group_table(flight_side.nominal, known, sens, prepared),
        "sensitivity_runs": sens.runs,
        "compensation": compensation_check(exp, known),
        "stability": stability,
    }


def _stability(prepared: Any, known: Any, label: str = "system2") -> dict[str, Any]:
    """The experiment's loop on the identified prototype with the identified delay (and the flight arm's):
    :func:`~equiv_bench.identify.stability.experiment_stability`; each warning one line on stderr."""
    from equiv_bench.identify.stability import experiment_stability

    out = experiment_stability(prepared, known.delay, known.plant_xml(prepared.sides[label]))
    for line in out["warnings"]:
        print(line, file=sys.stderr)
    return out


# ------------------------------------------------------------------ predict
def cmd_predict(args: argparse.Namespace) -> int:
    from equiv_bench.experiment.files import load_experiment
    from equiv_bench.identify.output import write_prediction
    from equiv_bench.identify.predict import load_identified, predict

    exp = load_experiment(args.experiment)
    ident = load_identified(args.identified)
    log = _read(args.log, ident.design, args.topic)
    root = check_output_dir(args.results, what="results folder (--results)")
    if args.samples < 1:
        raise InputError("<argument>", "--samples", args.samples, "at least 1 Monte Carlo sample")
    with progress_bar(2 * len(ident.intervals) + args.samples, "predict", not args.no_progress) as bar:
        pred = predict(exp, log, ident, samples=args.samples, seed=args.seed, progress=bar.update)
    stability = _stability(pred.prepared, ident)  # a warning line when the identified delay makes the loop unstable
    folder = write_prediction(pred, root, args.identified)
    d = pred.to_dict()
    if args.json:
        from equiv_bench.identify.corrected_output import report_corrected

        corr: dict = {}
        within = report_corrected(pred, root, samples=args.samples, seed=args.seed, out=corr)
        print(json_line({"run_dir": str(folder)} | {k: d[k] for k in ("verdict", "prediction", "seconds")} | {"stability": stability} | corr))
        return 1 if args.check and not (d["prediction"]["within_bound"] if within is None else within) else 0
    p = d["prediction"]
    print(f"{exp.name}: the flight arm {p['flight_arm']} predicted from {args.log} (time x {p['time_scale_flight_over_prototype']:.6g}, torque x {p['torque_scale_flight_over_prototype']:.6g})")
    print(f"  measured prototype vs the flight arm's simulation: {pred.result.verdict.text}")
    for c, ch in p["channels"].items():
        mark = "within" if ch["within_bound"] else "OUTSIDE"
        print(f"  {c:<7} max |predicted - simulated| {ch['max_error']:.3e}  bound {ch['max_bound']:.3e} "
              f"(first order {ch['max_first_order_bound']:.2e}, Monte Carlo {ch['max_monte_carlo_bound']:.2e}): {mark} the bound "
              f"(max ratio {ch['max_error_over_bound']:.2f})")  # fmt: skip
    print(f"  {pred.samples} Monte Carlo prototypes, {d['sensitivity_runs']} sensitivity runs, {pred.seconds:.1f} s")
    print(f"  written: {folder} (prediction.json, prediction.csv, prediction.png)")
    from equiv_bench.identify.corrected_output import report_corrected  # a distorted pair: the corrected prediction beside

    within = report_corrected(pred, root, samples=args.samples, seed=args.seed)
    return 1 if args.check and not (p["within_bound"] if within is None else within) else 0
