"""The Python API: every stage of the testbench from Python, with or without files.

A thin layer over the stages (the names :mod:`equiv_bench` exports): build or load a system
with units written as text, design its equivalent, build and run an experiment in memory,
read the verdict, the errors, the scale factors and both systems' trajectories as numpy arrays,
write the run folder, sweep the manufacturing tolerances, scale any MJCF model. For a test
suite, :func:`assert_equivalent` fails with the verdict's explanation. ``docs/api.md`` is the
worked example (executed by the test suite).

Everything here reuses the stages' own types (:class:`~equiv_bench.similitude.system.System`,
:class:`~equiv_bench.similitude.design.Design`, :class:`~equiv_bench.experiment.files.Experiment`,
:class:`~equiv_bench.experiment.runner.RunResult`); :class:`Result` and :class:`Sweep` only add
readable accessors to what the runner and the sweep return.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.files import Experiment, experiment_from_dict, load_experiment
from equiv_bench.experiment.outcomes import Chaos
from equiv_bench.experiment.runner import LABELS, RunResult
from equiv_bench.experiment.runner import run as run_experiment
from equiv_bench.experiment.simulate import Trajectory
from equiv_bench.experiment.verdict import Verdict
from equiv_bench.similitude.design import Design, design_equivalent
from equiv_bench.similitude.scaling import PiMismatch
from equiv_bench.similitude.system import System, load_system, system_from_dict
from equiv_bench.similitude.units import Quantity, parse_quantity

SystemLike = System | str | Path | Mapping[str, Any]
ExperimentLike = Experiment | str | Path | Mapping[str, Any]


# ------------------------------------------------------------------ systems and designs
def _expect(value: Any, kind: type | tuple[type, ...], key: str, what: str, *, optional: bool = False) -> None:
    """An :class:`InputError` naming the argument unless ``value`` is a ``kind`` (or None when ``optional``)."""
    if not (isinstance(value, kind) or (optional and value is None)):
        raise InputError("<argument>", key, value if isinstance(value, (str, int, float)) else type(value).__name__, what)


def _number(value: Any, key: str, *, integer: bool = False, least: float | None = None, positive: bool = False, optional: bool = True) -> None:
    """An :class:`InputError` naming the argument unless ``value`` is a finite real number (a whole
    one with ``integer``), ``> 0`` with ``positive``, ``>= least``; ``None`` passes when ``optional``.
    Checked before any work: ``tolerance=math.nan`` made every comparison false, so a negative
    control passed on an equivalent pair, and ``tolerance="x"`` was a TypeError after the whole run."""
    if value is None and optional:
        return
    kind = "a whole number" if integer else "a finite number"
    bounds = " > 0" if positive else (f" >= {least:g}" if least is not None else "")
    ok = not isinstance(value, bool) and isinstance(value, (int, np.integer) if integer else (int, float, np.integer, np.floating))
    ok = ok and bool(np.isfinite(value)) and (not positive or value > 0) and (least is None or value >= least)
    if not ok:
        raise InputError("<argument>", key, value if isinstance(value, (str, int, float)) else type(value).__name__, kind + bounds)


def make_system(
    kind: str,
    name: str,
    parameters: Mapping[str, str | float] | None = None,
    *,
    base: Sequence[str] | None = None,
    options: Mapping[str, Any] | None = None,
    controller: Mapping[str, Any] | None = None,
    description: str = "",
    **more_parameters: str | float,
) -> System:
    """A system from Python values, validated as a system file is.

    Parameters are the paper's symbols with values as text with units (``m1="60 kg"``,
    ``J1xx="0.044 kg*m^2"``), given as a mapping, as keyword arguments, or both. ``base``,
    ``options`` and ``controller`` are what a system file's keys of those names hold.
    A bad value is an :class:`~equiv_bench.errors.InputError` naming the parameter.
    """
    _expect(parameters, Mapping, "parameters", "a mapping of parameter names to values with units, or None", optional=True)
    data: dict[str, Any] = {"kind": kind, "name": name, "parameters": {**(parameters or {}), **more_parameters}}
    if description:
        data["description"] = description
    if base is not None:
        data["base"] = list(base)
    if options is not None:
        data["options"] = dict(options)
    if controller is not None:
        data["controller"] = dict(controller)
    return system_from_dict(data, source=f"<system {name}>")


def as_system(system: SystemLike) -> System:
    """A :class:`System` as it is, a system file's path, or a system-file mapping."""
    if isinstance(system, System):
        return system
    if isinstance(system, (str, Path)):
        return load_system(system)
    _expect(system, Mapping, "system", "a System, a system file's path, or a system-file mapping")
    return system_from_dict(system, source=f"<system {system.get('name', '?')}>")


def design(
    system1: SystemLike, fix: Mapping[str, str | float | Quantity], *, name: str, base: Sequence[str] | None = None, description: str = ""
) -> Design:
    """The system equivalent to ``system1`` with the quantities ``fix`` (text with units) given (Sec. VI).

    As a design file's ``fix``: as many dimensionally independent quantities of system 2 as
    there are base variables, e.g. ``{"g": "9.81 m/s^2", "m1": "1.27 kg", "J1xx": "0.72 kg*cm^2"}``.
    """
    s1 = as_system(system1)
    _expect(fix, Mapping, "fix", "a mapping of system 2's fixed quantities, e.g. {'g': '9.81 m/s^2', 'm1': '1.27 kg', 'J1xx': '0.72 kg*cm^2'}")
    if not isinstance(name, str) or not name.strip():
        raise InputError("<argument>", "name", name, "a non-empty name for the designed system")
    source = f"<design {name}>"
    fixed = {k: v if isinstance(v, Quantity) else parse_quantity(v, file=source, key=f"fix.{k}") for k, v in fix.items()}
    return design_equivalent(s1, fixed, name, base, source=source, description=description)


# ------------------------------------------------------------------ experiments
def _system_ref(value: SystemLike | Design, label: str) -> Any:
    """What ``system1``/``system2`` of an experiment mapping holds for ``value``."""
    if isinstance(value, Design):
        raise InputError(f"<experiment {label}>", label, repr(value), "a System: design.system1 or design.system2, not the design itself")
    if isinstance(value, System):
        return {"system": value.to_dict()}
    if isinstance(value, Path):
        return str(value)
    return value


def make_experiment(
    name: str,
    system1: SystemLike,
    system2: SystemLike,
    *,
    controller: Mapping[str, Any],
    reference: Mapping[str, Any],
    duration: Mapping[str, Any],
    tolerance: float | Mapping[str, float] | None = None,
    simulation: Mapping[str, Any] | None = None,
    expect_equivalent: bool | str | None = None,
    output: Mapping[str, Any] | None = None,
    tolerances: Mapping[str, Any] | None = None,
    description: str = "",
    base_dir: str | Path | None = None,
) -> Experiment:
    """An experiment built in memory, validated as an experiment file is (``docs/files.md``).

    ``system1`` and ``system2`` are :class:`System` objects (carried inline, exactly), paths of
    system files, or what an experiment file's ``system1`` holds (``{"design": "x.yaml"}``,
    with ``errors`` and ``set`` for an as-built system). ``controller``, ``reference``,
    ``duration``, ``simulation``, ``output`` and ``tolerances`` are the mappings an experiment
    file holds under those keys, e.g. ``duration={"system2": "5 s"}``. ``tolerance`` is one
    number for every channel (relative to its scale) or a mapping per channel (default: 1e-8 each).
    Relative paths are resolved against ``base_dir`` (default: the current folder).
    """
    for key, value in (("controller", controller), ("reference", reference), ("duration", duration)):
        _expect(value, Mapping, key, f"a mapping, as an experiment file's {key}: holds (e.g. duration={{'system2': '5 s'}})")
    data: dict[str, Any] = {
        "name": name,
        "system1": _system_ref(system1, "system1"),
        "system2": _system_ref(system2, "system2"),
        "controller": dict(controller),
        "reference": dict(reference),
        "duration": dict(duration),
    }
    optional = {"description": description or None, "simulation": simulation, "expect_equivalent": expect_equivalent}
    optional |= {"tolerance": dict(tolerance) if isinstance(tolerance, Mapping) else tolerance}
    optional |= {"output": output, "tolerances": tolerances}
    data |= {k: v for k, v in optional.items() if v is not None}
    return experiment_from_dict(data, source=f"<experiment {name}>", base_dir=Path.cwd() if base_dir is None else base_dir)


def as_experiment(experiment: ExperimentLike) -> Experiment:
    """An :class:`Experiment` as it is, an experiment file's path, or an experiment mapping."""
    if isinstance(experiment, Experiment):
        return experiment
    if isinstance(experiment, (str, Path)):
        return load_experiment(experiment)
    _expect(experiment, Mapping, "experiment", "an Experiment, an experiment file's path, or an experiment mapping")
    return experiment_from_dict(experiment, source=f"<experiment {experiment.get('name', '?')}>", base_dir=Path.cwd())


# ------------------------------------------------------------------ results
@dataclass(frozen=True, repr=False)
class Result:
    """The outcome of one experiment: verdict, errors, scale factors, trajectories.

    ``raw`` is the runner's :class:`~equiv_bench.experiment.runner.RunResult` (what the report
    and the plots are written from).
    """

    raw: RunResult

    @property
    def experiment(self) -> Experiment:
        return self.raw.prepared.experiment

    @property
    def equivalent(self) -> bool:
        """Whether every channel (joint angles, velocities, torques; deflection) agrees within its tolerance."""
        return self.raw.equivalent

    @property
    def verdict(self) -> Verdict:
        """The verdict: ``.equivalent``, ``.text`` (one sentence with the figures and what differs), ``.channels``."""
        return self.raw.verdict

    @property
    def chaos(self) -> Chaos | None:
        """A scene with objects: its rounding floor (``.floor.chaotic``, ``.floor.onset``) and, when chaotic, the
        outcomes' two-sample test (``.test.p_value``, ``.test.effect``); ``None`` otherwise (docs/equivalence.md, "Contact")."""
        return self.raw.chaos

    @property
    def tolerance(self) -> dict[str, float]:
        """Each channel's tolerance, relative to the channel's scale."""
        return self.experiment.channel_tolerances()

    @property
    def errors(self) -> dict[str, float]:
        """Largest absolute nondimensional error of system 2 against system 1, per channel (``q``, ``qd``, ``torque``, ...)."""
        return {name: err.max_abs for name, err in self.raw.comparison.errors.items()}

    @property
    def relative_errors(self) -> dict[str, float]:
        """Each channel's largest error relative to the channel's scale (what the verdict judges)."""
        return {name: err.relative for name, err in self.raw.comparison.errors.items()}

    @property
    def rms_errors(self) -> dict[str, float]:
        """Root-mean-square nondimensional error per channel."""
        return {name: err.rms for name, err in self.raw.comparison.errors.items()}

    @property
    def scale_factors(self) -> dict[str, float]:
        """``q2 / q1`` of time, length, mass, force, torque and frequency between the nominal systems."""
        return self.raw.prepared.scales.named()

    @property
    def differing(self) -> list[PiMismatch]:
        """The pi groups whose values differ between the two (as-built) systems."""
        return list(self.raw.differing)

    @property
    def systems(self) -> dict[str, System | None]:
        """The two systems as simulated (as built, when the experiment gives errors); ``None`` for an MJCF arm."""
        return {label: side.plant for label, side in self.raw.prepared.sides.items()}

    def trajectory(self, label: str = "system1") -> Trajectory:
        """One system's logged signals in its own SI units: ``t``, ``q``, ``qd``, ``u`` (and ``tip``, ``deflection``, ``qpos``)."""
        return self.raw.trajectories[_label(label)]

    def nondimensional(self, label: str = "system1") -> dict[str, np.ndarray]:
        """One system's nondimensional signals: ``tau``, ``q``, ``qd``, ``torque`` (and ``tip``, ``deflection``)."""
        return self.raw.nondimensional[_label(label)]

    @property
    def explanation(self) -> str:
        """Why the verdict is what it is, in a few lines (the message of :func:`assert_equivalent`)."""
        return "\n".join(explain(self.raw))

    def write(self, results: str | Path = "results", *, csv: bool | None = None) -> Path:
        """Write the run folder ``results/<experiment>/<run-id>/`` (as ``equiv-bench run``); returns it."""
        from equiv_bench.output.report import write_run

        _expect(results, (str, Path), "results", "the results folder (a str or a pathlib.Path)")
        return write_run(self.raw, Path(results), csv=csv)

    def __repr__(self) -> str:
        head = "EQUIVALENT" if self.equivalent else "NOT EQUIVALENT"
        worst = ", ".join(f"{c} {v.relative:.2g}" for c, v in self.verdict.channels.items())
        return (
            f"Result({self.experiment.name}: {head}, relative errors {worst}; "
            f"time x{self.scale_factors['time']:.6g}, torque x{self.scale_factors['torque']:.6g})"
        )


def _label(label: str) -> str:
    if label not in LABELS:
        raise InputError("<argument>", "label", label, "system1 or system2")
    return label


def explain(result: RunResult) -> list[str]:
    """The verdict and why: one line with the verdict's sentence (what agrees, what differs, the
    causes), then every channel against its tolerance and where its largest difference is."""
    from equiv_bench.experiment.verdict import CHANNEL_LABELS

    exp = result.prepared.experiment
    s1, s2 = (result.prepared.sides[k].name for k in LABELS)
    lines = [f"{exp.name}: {s1} vs {s2}: {result.verdict.text}"]
    for c, v in result.verdict.channels.items():
        at = result.comparison.errors[c].at_tau
        relation = "<=" if v.passed else ">"
        lines.append(
            f"  {CHANNEL_LABELS[c]}: max {v.absolute:.3e} nondimensional, {v.relative:.3e} of its scale {relation} tolerance {v.tolerance:g} (at tau = {at:.4g})"
        )
    return lines


def run(experiment: ExperimentLike) -> Result:
    """Run an experiment (an :class:`Experiment`, an experiment file or mapping): both systems
    simulated in MuJoCo from their own MJCF, compared nondimensionally. Nothing is written
    (:meth:`Result.write` writes the run folder)."""
    return Result(run_experiment(as_experiment(experiment)))


def _equivalent(result: Result, tolerance: float | None) -> bool:
    """The run's own verdict, or, with ``tolerance``, whether every judged channel's relative error is within it."""
    if tolerance is None:
        return result.equivalent
    return all(v.relative <= tolerance for v in result.verdict.channels.values())


def assert_equivalent(experiment_or_result: ExperimentLike | Result | RunResult, *, tolerance: float | None = None) -> Result:
    """For a test suite: run (if need be) and raise ``AssertionError`` with the verdict's
    explanation unless the two systems are equivalent (the run's verdict on every channel; with
    ``tolerance``, every channel's relative error within that instead). Returns the result."""
    _number(tolerance, "tolerance", positive=True)
    result = _result_of(experiment_or_result)
    if not _equivalent(result, tolerance):
        note = "" if tolerance is None else f"\n  (asked: every channel within {tolerance:g} of its scale)"
        raise AssertionError(result.explanation + note)
    return result


def assert_not_equivalent(experiment_or_result: ExperimentLike | Result | RunResult, *, tolerance: float | None = None) -> Result:
    """The negative control of :func:`assert_equivalent`: raise unless the verdict is NOT equivalent."""
    _number(tolerance, "tolerance", positive=True)
    result = _result_of(experiment_or_result)
    if _equivalent(result, tolerance):
        raise AssertionError(result.explanation + "\n  (expected NOT equivalent)")
    return result


def _result_of(value: ExperimentLike | Result | RunResult) -> Result:
    if isinstance(value, Result):
        return value
    if isinstance(value, RunResult):
        return Result(value)
    return run(value)


# ------------------------------------------------------------------ many runs
@dataclass(frozen=True, repr=False)
class Sweep:
    """A Monte Carlo tolerance sweep: every sampled arm's deviation and the yield (``raw``: the sweep's own result)."""

    raw: Any  #: :class:`equiv_bench.tolerances.sweep.SweepResult`

    @property
    def deviations(self) -> np.ndarray:
        """Each sampled as-built arm's largest nondimensional joint-angle deviation from the nominal system."""
        return np.asarray(self.raw.deviation)

    @property
    def yield_fraction(self) -> float:
        """The fraction of sampled arms within the experiment's tolerance."""
        return float(self.raw.yield_fraction)

    def summary(self) -> dict[str, Any]:
        return self.raw.summary()

    def write(self, results: str | Path = "results") -> Path:
        """Write the sweep folder (as ``equiv-bench sweep``); returns it."""
        from equiv_bench.tolerances.sweep import write_sweep

        _expect(results, (str, Path), "results", "the results folder (a str or a pathlib.Path)")
        return write_sweep(self.raw, Path(results))

    def __repr__(self) -> str:
        s = self.summary()
        return f"Sweep({s['samples']} arms, seed {s['seed']}: yield {s['yield']:.1%} within {s['tolerance']:g}, max deviation {s['deviation']['max']:.3g})"


def sweep(
    experiment: ExperimentLike, *, samples: int | None = None, seed: int | None = None, executor: str = "local", progress: bool = False
) -> Sweep:
    """Monte Carlo over the experiment's ``tolerances`` section (``equiv-bench sweep``)."""
    from equiv_bench.tolerances.executors import EXECUTOR_KINDS
    from equiv_bench.tolerances.sweep import sweep as run_sweep

    _number(samples, "samples", integer=True, least=1)
    _number(seed, "seed", integer=True, least=0)
    if executor not in EXECUTOR_KINDS:
        raise InputError("<argument>", "executor", executor if isinstance(executor, str) else type(executor).__name__, f"one of {', '.join(EXECUTOR_KINDS)}")
    _expect(progress, bool, "progress", "True or False")
    return Sweep(run_sweep(as_experiment(experiment), samples=samples, seed=seed, executor=executor, progress=progress))


# ------------------------------------------------------------------ any MJCF
def scale_mjcf(
    source: str | Path,
    output: str | Path,
    *,
    length: float | None = None,
    mass: float | None = None,
    time: float | None = None,
    gravity: str | float | None = None,
    name: str | None = None,
    force: bool = False,
) -> Any:
    """Write the dynamically equivalent model of any MJCF file (``equiv-bench scale``).

    Any three of ``length``, ``mass``, ``time`` (ratios new/old) and ``gravity`` (the target
    magnitude, text with units such as ``"9.81 m/s^2"`` or m/s^2). Returns the
    :class:`~equiv_bench.mjcf.ScaleReport` (the factors and each actuator's control factor).
    """
    import warnings

    from equiv_bench.mjcf import parse_gravity, scale_file

    for key, value in (("length", length), ("mass", mass), ("time", time)):
        _number(value, key, positive=True)
    if not isinstance(gravity, str):
        _number(gravity, "gravity", positive=True)
    _expect(source, (str, Path), "source", "the MJCF file to scale (a str or a pathlib.Path)")
    _expect(output, (str, Path), "output", "the MJCF file to write (a str or a pathlib.Path)")
    g = parse_gravity(gravity, key="gravity") if isinstance(gravity, str) else gravity
    with warnings.catch_warnings():  # MuJoCo's compiler warnings on user models are not ours to print
        warnings.simplefilter("ignore")
        return scale_file(source, output, length=length, mass=mass, time=time, gravity=g, name=name, force=force)


def check_mjcf(model1: str | Path, model2: str | Path, *, steps: int = 1000, random_controls: int | None = 0, tol: float = 1e-8) -> Any:
    """Simulate an MJCF model and its scaled version (written by :func:`scale_mjcf`) from the same
    nondimensional state, with random controls (seed ``random_controls``; ``None``: zero controls)
    mapped by each actuator's factor; returns the :class:`~equiv_bench.mjcf.CheckResult` (``equiv-bench check-scaled``)."""
    import warnings

    from equiv_bench.mjcf import check_scaled, factors_between, load_spec, spec_actuator_units
    from equiv_bench.mjcf import random_controls as draw_controls

    _number(random_controls, "random_controls", integer=True, least=0)
    _number(tol, "tol", positive=True, optional=False)
    for key, value in (("model1", model1), ("model2", model2)):
        _expect(value, (str, Path), key, "an MJCF file (a str or a pathlib.Path)")
    spec1, spec2 = load_spec(model1), load_spec(model2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m1, m2 = spec1.copy().compile(), spec2.copy().compile()
    units = spec_actuator_units(spec1)
    controls = None if random_controls is None else draw_controls(m1, units, steps, random_controls)
    return check_scaled(m1, m2, units, factors_between(m1, m2), steps=steps, controls=controls, tol=tol)
