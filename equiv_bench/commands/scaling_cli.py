"""``scale`` and ``check-scaled``: the similitude transform of any MJCF model, and its check.

``equiv-bench scale IN.xml -o OUT.xml --gravity '9.81 m/s^2' --length 0.28 --mass 0.021`` writes
the dynamically equivalent model (any three of ``--length``, ``--mass``, ``--time``,
``--gravity``) and prints the factors by which time, length, mass, force, torque and each
actuator's control scale from IN to OUT. ``equiv-bench check-scaled IN.xml OUT.xml`` simulates
both from the same nondimensional state with scaled controls and reports the largest
nondimensional deviation; exit status 0 if it is within ``--tol``, 1 if not.
See ``docs/scaling_models.md``.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import mujoco
import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.files import atomic_path, check_distinct_outputs, check_output_file, json_text, note_input, staged_files
from equiv_bench.mjcf import (
    SCALE_FIELDS,
    CheckResult,
    ScaleReport,
    check_scaled,
    factors_between,
    load_spec,
    model_gravity,
    parse_gravity,
    parse_numeric_dimensions,
    random_controls,
    resolve_factors,
    spec_actuator_units,
)
from equiv_bench.mjcf.check import ROUNDING_MARGIN
from equiv_bench.mjcf.contact import inexact_settings
from equiv_bench.mjcf.transform import scaled_text
from equiv_bench.output.tables import format_table, print_json
from equiv_bench.similitude.scaling import NAMED_DIMENSIONS


def _choices(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--length", metavar="RATIO", help=f"length scale, {what}")
    p.add_argument("--mass", metavar="RATIO", help=f"mass scale, {what}")
    p.add_argument("--time", metavar="RATIO", help=f"time scale, {what}")
    p.add_argument(
        "--gravity",
        metavar="ACCEL",
        help="target gravity magnitude with units, e.g. '9.81 m/s^2' (sets time from length, or length from time)",
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scale", help="write the dynamically equivalent model of an MJCF file (any three of --length/--mass/--time/--gravity)"
    )
    p.add_argument("model", type=Path, help="input MJCF file")
    p.add_argument("-o", "--output", type=Path, required=True, help="output MJCF file")
    _choices(p, "new/old, e.g. 0.5")
    p.add_argument("--name", help="model name of the output (also its equiv_name text field, if any)")
    p.add_argument(
        "--numeric",
        action="append",
        default=[],
        metavar="NAME=UNIT",
        help="dimension of a <custom><numeric> field the transform does not know, e.g. control_timestep=s (repeatable)",
    )
    p.add_argument("--force", action="store_true", help="overwrite existing output files (-o and --json PATH)")
    p.add_argument(
        "--json",
        nargs="?",
        const="-",
        metavar="PATH",
        help="write the scale factors as JSON to PATH (no PATH: print JSON instead of the table)",
    )
    p.set_defaults(func=cmd_scale)

    p = sub.add_parser(
        "check-scaled",
        help="excite a model and its scaled version from the same nondimensional state and report the deviation",
        description="Both models start from the same nondimensional state, perturbed (--perturb), and are driven by the same "
        "piecewise-constant random controls in each actuator's own units (--random-controls), scaled for model 2. A run in "
        "which the models barely move is 'not exercised', never equivalent. A third run (model 1 from a state 1e-12 away) "
        "shows how much the dynamics alone amplify a small difference, so a bad scale can be told from sensitive dynamics.",
    )
    p.add_argument("model1", type=Path, help="original MJCF file (system 1)")
    p.add_argument("model2", type=Path, help="scaled MJCF file (system 2)")
    _choices(p, "model2/model1 (default: read from the models' equiv_scale_* fields)")
    p.add_argument("--steps", default="1000", help="number of steps (default 1000)")
    p.add_argument("--key", help="start from this keyframe (name or index) instead of qpos0")
    p.add_argument(
        "--perturb", default="0.1", metavar="SIGMA", help="random nondimensional perturbation of the initial state (default 0.1; 0: none)"
    )
    p.add_argument("--seed", default="0", help="seed of the perturbation (default 0)")
    group = p.add_mutually_exclusive_group()
    group.add_argument(
        "--controls", type=Path, metavar="FILE.npy", help="system-1 controls: shape (rows >= steps, nu), or (nu,) held constant"
    )
    group.add_argument(
        "--random-controls",
        default="0",
        metavar="SEED",
        help="random system-1 controls with this seed (default 0): uniform in ctrlrange if limited, else a tenth of the reference "
        "value of each actuator's own unit (a motor's force or torque, a servo's angle or length)",
    )
    group.add_argument("--zero-controls", action="store_true", help="no controls (then --perturb alone must move the models)")
    p.add_argument("--hold", metavar="STEPS", help="steps each random control is held (default steps/20: equal nondimensional time on both)")
    p.add_argument("--tol", default="1e-8", help="largest nondimensional deviation counted as equivalent (default 1e-8)")
    p.add_argument(
        "--ensemble",
        default="6",
        metavar="N",
        help="copies of model 1 started 1e-14 of the state away in random directions: their spread is the rounding floor where "
        "contact makes one direction's growth an underestimate (default 6; 0: none)",
    )
    p.add_argument(
        "--solver-tol",
        metavar="TOL",
        help="override both models' constraint-solver tolerance for the check (0 disables early termination; see docs/scaling_models.md)",
    )
    p.add_argument(
        "--plot",
        type=Path,
        metavar="PNG",
        help="plot the deviation over time, beside the rounding of the state amplified as model 1 amplifies a 1e-12 perturbation, "
        f"into PNG (or {', '.join(PLOT_SUFFIXES[1:])})",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --plot file")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_check_scaled)


# ------------------------------------------------------------------ parsing
def _number(text: str | None, flag: str, *, positive: bool = True, integer: bool = False) -> float | None:
    if text is None:
        return None
    try:
        value = int(text) if integer else float(text)
    except ValueError:
        raise InputError("<argument>", flag, text, "a whole number" if integer else "a number") from None
    if not math.isfinite(value) or (positive and value <= 0) or (not positive and value < 0):
        raise InputError("<argument>", flag, text, "a positive number" if positive else "a number >= 0")
    return value


def _factor_args(args: argparse.Namespace) -> dict[str, float | None]:
    return {
        "length": _number(args.length, "--length"),
        "mass": _number(args.mass, "--mass"),
        "time": _number(args.time, "--time"),
        "gravity": parse_gravity(args.gravity) if args.gravity is not None else None,
    }


# ------------------------------------------------------------------ scale
def factor_table(report: ScaleReport) -> dict[str, object]:
    """The report as JSON-ready data, with the factors both ways."""
    return report.to_dict()


def cmd_scale(args: argparse.Namespace) -> int:
    choices = _factor_args(args)
    numeric = parse_numeric_dimensions(args.numeric)
    json_path = Path(args.json) if args.json not in (None, "-") else None
    # every output checked before the work: distinct, not over an input, not there unless --force, writable
    check_distinct_outputs({"-o": args.output} | ({"--json": json_path} if json_path is not None else {}), {"model": args.model})
    check_output_file(args.output, force=args.force, what="scaled model")
    if json_path is not None:
        check_output_file(json_path, force=args.force, what="JSON of the scale factors")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        xml, report = scaled_text(args.model, args.output, name=args.name, numeric_dimensions=numeric, **choices)  # type: ignore[arg-type]
    # What MuJoCo does not scale exactly (docs/scaling_models.md, "Contact"): warned, not refused.
    inexact = inexact_settings(_load_model(args.model)[1], report.factors.length, str(args.model))
    data = factor_table(report) | {"input": str(args.model), "output": str(args.output), "warnings": inexact}
    outputs = [args.output] + ([json_path] if json_path is not None else [])
    with staged_files(*outputs) as temps:  # the model and its JSON appear together, or neither
        temps[0].write_text(xml)
        if json_path is not None:
            temps[1].write_text(json_text(data))
    for line in inexact:
        print(f"equiv-bench: warning: {line}", file=sys.stderr)
    if args.json == "-":
        print_json(data)
        return 0
    f = report.factors
    rows = [(k, f.factor(d), 1 / f.factor(d), str(d)) for k, d in NAMED_DIMENSIONS.items()]
    rows += [(f"control {n}", c, 1 / c, str(d)) for n, d, c in report.controls]
    print(f"{args.model} -> {args.output}: mass x{f.mass:.9g}, length x{f.length:.9g}, time x{f.time:.9g}")
    print(format_table(["quantity", "new/old", "old/new", "dimension"], rows))
    if report.controls:
        one = report.control
        print(
            f"controls: multiply every ctrl of {args.model} by {one:.9g} for {args.output}"
            if one is not None
            else "controls: each actuator's ctrl scales by its own factor (above)"
        )
    print(f"wrote {args.output}" + (f" and {args.json}" if args.json else ""))
    return 0


# ------------------------------------------------------------ check-scaled
def _load_model(path: Path) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
    spec = load_spec(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return spec, spec.copy().compile()
        except ValueError as exc:
            raise InputError(path, "model", str(exc).splitlines()[0], "an MJCF model MuJoCo compiles") from None


def _has_scale_fields(model: mujoco.MjModel) -> bool:
    return any(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, n) >= 0 for n in SCALE_FIELDS.values())


def _key_index(model: mujoco.MjModel, text: str | None) -> int | None:
    if text is None:
        return None
    idx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, text)
    if idx >= 0:
        return idx
    if text.isdigit() and int(text) < model.nkey:
        return int(text)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, i) or str(i) for i in range(model.nkey)]
    raise InputError("<argument>", "--key", text, f"a keyframe of model 1: {', '.join(names) or '(it has none)'}")


def _controls(args: argparse.Namespace, model: mujoco.MjModel, units: list, steps: int) -> np.ndarray | None:
    if args.zero_controls:
        return None
    if args.controls is None:
        seed = _number(args.random_controls, "--random-controls", positive=False, integer=True)
        hold = _number(args.hold, "--hold", integer=True) if args.hold is not None else max(1, steps // 20)
        return random_controls(model, units, steps, int(seed), hold=int(hold))  # type: ignore[arg-type]
    note_input(args.controls)
    try:
        u = np.load(args.controls, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise InputError(args.controls, "controls", str(args.controls), f"a .npy array of controls ({exc})") from None
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and u.shape[0] == model.nu:
        u = np.broadcast_to(u, (steps, model.nu))
    if u.ndim != 2 or u.shape[1] != model.nu or u.shape[0] < steps or not np.isfinite(u).all():
        raise InputError(args.controls, "shape", list(u.shape), f"finite controls of shape ({steps}, {model.nu}) or ({model.nu},)")
    return u


_SAID = {"equivalent": "equivalent", "not equivalent": "NOT equivalent", "not exercised": "not exercised (NOT equivalent)"}


#: File types ``check-scaled --plot`` writes (matplotlib chooses the format by the suffix).
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def check_plot_path(path: Path, *, force: bool) -> Path:
    """Check ``--plot PATH`` before the work: a suffix matplotlib writes, and a writable destination."""
    if path.suffix.lower() not in PLOT_SUFFIXES:
        raise InputError("<argument>", "--plot", str(path), f"a file ending in {', '.join(PLOT_SUFFIXES)}")
    return check_output_file(path, force=force, what="plot")


def plot_check(result: CheckResult, path: Path, title: str) -> Path:
    """The deviation over time, beside what rounding of the state can grow to as model 1 alone amplifies a
    perturbation (:attr:`CheckResult.rounding`), and ROUNDING_MARGIN times that (the "sensitive dynamics" bound).

    Written through :func:`equiv_bench.files.atomic_path`: complete or not at all; an ``OSError`` is one line.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = np.arange(1, result.steps + 1)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.semilogy(steps, np.maximum(result.deviation, 1e-18), label="|model 2 - model 1|, nondimensional")  # type: ignore[arg-type]
    rounding = np.maximum(result.rounding, 1e-18)  # type: ignore[arg-type]
    ax.semilogy(steps, rounding, "--", label="rounding of the state (eps |x|), amplified as model 1 amplifies a 1e-12 perturbation")
    ax.semilogy(steps, ROUNDING_MARGIN * rounding, ":", color="grey", label=f"{ROUNDING_MARGIN:g} x that: above it, not a scaled copy")
    ax.axhline(result.tol, color="r", ls=":", label=f"tolerance {result.tol:g}")
    ax.set_xlabel("step")
    ax.set_ylabel("largest nondimensional deviation")
    why = " (sensitive dynamics)" if result.exercised and not result.equivalent and result.sensitive else ""
    ax.set_title(f"{title}: {result.verdict}{why}", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:  # the temporary name keeps the suffix, so savefig writes the right format
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path


def cmd_check_scaled(args: argparse.Namespace) -> int:
    steps = int(_number(args.steps, "--steps", integer=True))  # type: ignore[arg-type]
    perturb = float(_number(args.perturb, "--perturb", positive=False))  # type: ignore[arg-type]
    seed = int(_number(args.seed, "--seed", positive=False, integer=True))  # type: ignore[arg-type]
    tol = float(_number(args.tol, "--tol", positive=False))  # type: ignore[arg-type]
    solver_tol = _number(args.solver_tol, "--solver-tol", positive=False)
    ensemble = int(_number(args.ensemble, "--ensemble", positive=False, integer=True))  # type: ignore[arg-type]
    if args.plot is not None:  # before the simulation: a plot that cannot be written fails now, not after it
        check_distinct_outputs({"--plot": args.plot}, {"model1": args.model1, "model2": args.model2})
        check_plot_path(args.plot, force=args.force)
    spec1, m1 = _load_model(args.model1)
    _, m2 = _load_model(args.model2)
    choices = _factor_args(args)
    if any(v is not None for v in choices.values()):
        factors = resolve_factors(**choices, model_gravity=model_gravity(spec1))  # type: ignore[arg-type]
    elif _has_scale_fields(m2) or _has_scale_fields(m1):
        factors = factors_between(m1, m2)
    else:
        raise InputError(
            args.model2, "equiv_scale_*", None, "a model written by 'equiv-bench scale', or three of --length, --mass, --time, --gravity"
        )
    units = spec_actuator_units(spec1)
    controls = _controls(args, m1, units, steps)
    if solver_tol is not None:
        m1.opt.tolerance = m2.opt.tolerance = solver_tol
    result = check_scaled(
        m1, m2, units, factors, steps=steps, key=_key_index(m1, args.key), perturb=perturb, seed=seed, controls=controls, tol=tol,
        names=(f"model 1 ({args.model1})", f"model 2 ({args.model2})"), ensemble=ensemble,
    )  # fmt: skip
    if args.plot is not None:
        plot_check(result, args.plot, f"{args.model1.name} vs {args.model2.name}")
    controls_kind = "file" if args.controls else "zero" if args.zero_controls else "random, piecewise constant"
    if args.json:
        extra = {"model1": str(args.model1), "model2": str(args.model2), "controls": controls_kind, "perturb": perturb}
        print_json(result.to_dict() | extra | ({"plot": str(args.plot)} if args.plot else {}))
    else:
        ref = result.reference
        print(f"{args.model1} -> {args.model2}: mass x{factors.mass:.9g}, length x{factors.length:.9g}, time x{factors.time:.9g}")
        print(
            f"nondimensional with model 1's mass {ref.mass:.6g} kg, length {ref.length:.6g} m, time {ref.time:.6g} s; "
            f"{steps} steps, perturbation {perturb:g}, controls: {controls_kind}, "
            f"max contacts {result.max_contacts}, constraint rows {result.max_constraints}"
        )
        print(f"initial-state deviation {result.initial_deviation:.3e}; largest change of the state {result.excursion:.3g}")
        print(
            f"max nondimensional deviation {result.max_deviation:.3e} ({result.worst or '-'} at step {result.worst_step}); "
            f"tol {tol:g}: {_SAID[result.verdict]}"
        )
        print(f"  {result.explanation()}")
        if args.plot:
            print(f"plot: {args.plot}")
    return 0 if result.equivalent else 1
