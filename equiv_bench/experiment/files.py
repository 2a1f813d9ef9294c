"""Experiment files: typed, frozen, strict (an unknown key is an error that lists the allowed ones).

An experiment names the two systems, the controller and the system it is designed on, the
reference, the duration, the step and sample settings, the equivalence tolerance and what to
write::

    name: rigid_arm_sliding_mode
    system1: systems/rigid_arm_moon.yaml            # a system file, or {design: ...} or {system: {...}}, with errors: and set:
    system2: {design: designs/rigid_arm_earth.yaml} # system 2 of a design file
    controller:
      kind: sliding_mode                            # pd, pid, sliding_mode or "module:Class"
      designed_on: system2                          # its gains are in that system's units
      gains: {lambda: 10 1/s, K: 10 1/s^2, Delta: 0.17 1/s}
      period: {tau: 0.01}                           # optional zero-order-hold sample period
    reference:
      setpoint: {start: [0, 0], goal: [pi/2, -pi/2]}
    duration: {system2: 5 s}                        # or {system1: ...} or {tau: ...}
    simulation: {timestep: model}                   # or {tau: 1e-3} or {seconds: 1e-4}; solver_tolerance, solver_iterations
    tolerance: 1e-9                                 # every channel, relative to its scale (or {q: .., torque: .., objects: ..})
    output: {plots: true, trajectories: true, csv: false}
    ensemble: {directions: 4, runs: 8}              # MJCF scenes with objects: rounding floor, outcomes when chaotic

Paths are relative to the experiment file (an experiment built in memory with
:func:`experiment_from_dict` has ``base_dir``, default the current folder). Durations and
periods with units are in the named system's own seconds; ``tau`` is nondimensional time
``Omega t``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from equiv_bench.errors import InputError
from equiv_bench.similitude.yamlfile import read_yaml

SystemLabel = Literal["system1", "system2"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ScaleChoice(_Strict):
    """Three independent choices that fix the MJCF similitude transform (system 2 over system 1).

    Any three of ``length``, ``mass``, ``time`` (ratios) and ``gravity`` (system 2's gravity
    with units); gravity scales as ``L / T^2``, so length, time and gravity together are
    dependent and an error (:func:`equiv_bench.mjcf.dimensions.resolve_factors`).
    """

    length: float | None = Field(default=None, gt=0)
    mass: float | None = Field(default=None, gt=0)
    time: float | None = Field(default=None, gt=0)
    gravity: str | None = None


class SystemRef(_Strict):
    """Where a system comes from, and how the as-built one deviates from it.

    Exactly one source: ``file`` (a system file), ``design`` (a design file), ``model`` (an
    MJCF file of any arm) or, for system 2 only, ``scale`` alone (system 1's model transformed
    by the MJCF similitude transform). ``model`` with ``scale`` on system 2 states the factors a
    hand-built model is meant to have (without them, they are read from the model's
    ``equiv_scale_*`` fields written by ``equiv-bench scale``).
    """

    file: str | None = None
    """A system file (YAML)."""
    design: str | None = None
    """A design file: the system is its designed system 2."""
    model: str | None = None
    """An MJCF model file (any arm): the controller acts on its named hinge joints."""
    scale: ScaleChoice | None = None
    """System 2 only: the MJCF transform from system 1's model (alone: system 2 is that transform)."""
    system: dict[str, Any] | None = None
    """A system given inline: the mapping a system file holds (kind, name, parameters with units, ...)."""
    errors: dict[str, float] = Field(default_factory=dict)
    """As-built relative errors: parameter -> e, the built value is ``(1 + e)`` times nominal.
    For a model: ``element.name.attribute`` keys, e.g. ``body.forearm.mass: 0.05``."""
    set: dict[str, str] = Field(default_factory=dict)
    """As-built values that replace nominal ones, with units (e.g. ``cv1: 50 kg*m^2/s``); system files only."""
    side: SystemLabel | None = None
    """With ``design``: which system of the design file this is (default its designed system 2)."""

    @model_validator(mode="after")
    def _one_source(self) -> SystemRef:
        sources = [k for k in ("file", "design", "model", "system") if getattr(self, k) is not None]
        if len(sources) > 1 or (not sources and self.scale is None):
            raise ValueError("exactly one of 'file', 'design', 'system', 'model' (or 'scale' alone, for system 2)")
        if self.scale is not None and sources and sources != ["model"]:
            raise ValueError("'scale' only alone or with 'model' (an MJCF transform), not with a system or design file")
        if self.side is not None and self.design is None:
            raise ValueError("'side' only with 'design' (which system of the design file)")
        if self.set and self.file is None and self.design is None and self.system is None:
            raise ValueError("'set' only with a system or design file (give a model's as-built changes as 'errors')")
        return self

    @property
    def is_model(self) -> bool:
        """An MJCF source (``model`` and/or ``scale``) rather than a system or design file."""
        return self.model is not None or self.scale is not None

    def as_written(self) -> dict[str, Any]:
        """The keys the file set (for an error message that shows the entry)."""
        return {k: v for k, v in self.model_dump(mode="json", exclude_defaults=True).items() if v not in (None, {}, [])}


class ToleranceSpec(_Strict):
    """A manufacturing tolerance on one parameter: ``uniform`` in +-width, or ``normal`` with sigma = width."""

    distribution: Literal["uniform", "normal"] = "uniform"
    relative: float | None = Field(default=None, ge=0)
    """Width as a fraction of the nominal value."""
    absolute: str | None = None
    """Width with units (same dimension as the parameter)."""

    @model_validator(mode="after")
    def _one_width(self) -> ToleranceSpec:
        if (self.relative is None) == (self.absolute is None):
            raise ValueError("exactly one of relative or absolute")
        return self


class Tolerances(_Strict):
    """Monte Carlo tolerance sweep: which system is built with errors, how many samples, which seed."""

    system: SystemLabel = "system2"
    samples: int = Field(default=200, ge=1)
    seed: int = Field(default=0, ge=0)
    parameters: dict[str, ToleranceSpec]
    costs: dict[str, float] = Field(default_factory=dict)
    """For ``equiv-bench allocate``: the cost of halving a parameter's tolerance, relative to the
    others' (a parameter not named costs 1)."""
    budget: float | None = Field(default=None, gt=0)
    """The joint-angle deviation (rad, nondimensional) a sampled arm may have from the other
    system to count towards the yield; the budget of ``sensitivity`` and ``allocate`` (Sec. IV.A).
    Default: the experiment's joint-angle tolerance times the joint angles' scale on the other
    system's run (what ``run`` allows)."""


class Duration(_Strict):
    """A span of time in one system's seconds (with units) or in nondimensional ``tau``."""

    tau: float | None = Field(default=None, gt=0)
    system1: str | None = None
    system2: str | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> Duration:
        given = [k for k in ("tau", "system1", "system2") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("exactly one of tau, system1, system2")
        return self


class ControllerConfig(_Strict):
    kind: str
    """``pd``, ``pid``, ``sliding_mode``, ``position_servo`` or ``"package.module:ClassName"``."""
    designed_on: SystemLabel
    """The system whose units the gains are in; the other system's gains follow from Eq. 27."""
    gains: dict[str, str | float | list[str | float]] = Field(default_factory=dict)
    """Gain name -> value with units (one, or one per joint)."""
    period: Duration | None = None
    """Zero-order-hold sample period (default: every physics step). Scales with ``1/Omega``."""
    compensation: bool = False
    """Wrap the law in the double-inverse-dynamics compensation (Eq. 25) on every system whose
    as-built parameters differ from its nominal ones (Sec. IV.B)."""
    joints: list[str] | None = None
    """MJCF systems: the hinge joints the controller drives, in order (default: every hinge joint)."""
    actuators: Literal["auto", "motors", "model"] = "auto"
    """MJCF systems: ``model`` drives the model's own actuators on the joints (plain torque motors
    for a torque law, position servos for ``position_servo``); ``motors`` replaces whatever acts
    on the joints by torque motors (gear 1, ctrl = torque); ``auto``: the model's own where they
    suit the law, else motors."""


class Setpoint(_Strict):
    start: list[str | float]
    """Initial joint angles (rad, or with a unit such as ``90 deg``; ``pi/2`` is understood)."""
    goal: list[str | float]


class MinJerk(_Strict):
    start: list[str | float]
    goal: list[str | float]
    duration: Duration
    """Duration of the move (a minimum-jerk profile), then it holds the goal."""
    via: list[list[str | float]] = Field(default_factory=list)
    """Joint angles the move stops at on its way, in order: the move is then a chain of minimum-jerk
    segments of equal duration, rest to rest (a pick-and-place: approach, grasp, lift, carry, release)."""


class Reference(_Strict):
    setpoint: Setpoint | None = None
    min_jerk: MinJerk | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> Reference:
        if (self.setpoint is None) == (self.min_jerk is None):
            raise ValueError("exactly one of setpoint or min_jerk")
        return self


class TimestepTau(_Strict):
    tau: float = Field(gt=0)
    """The same nondimensional step ``Omega h`` on both systems (steps scale by the time scale)."""


class TimestepSeconds(_Strict):
    seconds: str
    """The same step in seconds on both systems (not scaled: shows the integrator's effect)."""


class Simulation(_Strict):
    timestep: Literal["model"] | TimestepTau | TimestepSeconds = "model"
    """``model``: each model's default step (which scales with ``1/Omega``)."""
    integrator: Literal["model", "Euler", "euler_explicit", "implicit", "implicitfast", "RK4"] = "model"
    """``model``: the model's (Euler, which equals implicitfast on these models); ``euler_explicit``: Euler with damping explicit too
    (what compensation needs, and what it gets when this is ``model``)."""
    log_samples: int = Field(default=20000, ge=10)
    """At most this many logged samples per run (decimated from the physics steps)."""
    log_between_samples: Literal["auto", True, False] = "auto"
    """With a zero-order hold (``controller.period``): ``false`` logs rows at the controller's
    sample instants only (what a digital controller reads), ``true`` between them too (every
    sample instant is still a row); ``auto`` (default) does the first when the sample instants
    alone give at least 1000 rows (or ``log_samples``, if fewer), else the second."""
    max_steps: int = Field(default=20_000_000, ge=1)
    """Budget of physics steps of one run (both systems): a longer run is refused before it starts,
    with its estimate (a duration of 1e9 s would otherwise run for days)."""
    loop: Literal["auto", "python"] = "auto"
    """``auto``: a plain PD law applied every step runs as MuJoCo actuators (the closed loop in
    MuJoCo's C loop, equal to the Python loop to rounding); ``python``: every law in Python."""
    solver_tolerance: float | None = Field(default=None, ge=0)
    """MuJoCo's constraint-solver tolerance (``<option tolerance>``), the same on both models
    (default: each model's own). Its stopping test is not scale-invariant, so two scaled models with
    contacts or limits can stop at different iterates; ``0`` runs every iteration."""
    solver_iterations: int | None = Field(default=None, ge=1)
    """MuJoCo's most constraint-solver iterations (``<option iterations>``), the same on both models
    (default: each model's own)."""

    @field_validator("log_between_samples", mode="before")
    @classmethod
    def _auto_or_bool(cls, value: object) -> object:
        if value == "auto" or value is True or value is False:  # not 1, 0 or 'yes'
            return value
        raise ValueError("auto, true or false")


class Ensemble(_Strict):
    """Rounding floor and outcome ensembles of a scene with objects (docs/equivalence.md, "Contact")."""

    enabled: Literal["auto", True, False] = "auto"
    """``auto``: for MJCF systems with a joint the controller does not drive (an object); ``false``: never."""
    directions: int = Field(default=4, ge=2, le=64)
    """Perturbed runs of system 1 alone that measure the rounding floor (several random directions)."""
    runs: int = Field(default=8, ge=4, le=256)
    """When the motion is chaotic: perturbed runs of each system whose outcomes are compared (the first
    ``directions`` of system 1's are the floor's)."""
    perturbation: float = Field(default=1e-14, gt=0, le=1e-6)
    """Relative size of each start perturbation (in each system's own nondimensional variables)."""
    alpha: float = Field(default=0.01, gt=0, lt=1)
    """The outcomes differ when the two-sample test's p-value is below this."""
    seed: int = 0

    @model_validator(mode="after")
    def _floor_within_runs(self) -> Ensemble:
        if self.directions > self.runs:
            raise ValueError("directions at most runs (the floor's runs are the first of system 1's ensemble)")
        return self


class Output(_Strict):
    """What a run writes besides ``report.json`` and both systems' MJCF."""

    plots: bool = True
    """PNG overlays of the nondimensional signals."""
    trajectories: bool = True
    """``trajectories.npz``: every logged signal of both systems, full resolution."""
    csv: bool = False
    """One CSV per system as well (nondimensional channels and torques; large: opt in, or ``run --csv``)."""
    video: bool = False


#: Default tolerance of each channel, relative to the channel's scale (docs/equivalence.md:
#: equivalent runs reach 1e-15 (rigid arm) to 2e-10 (the flexible link's deflection)).
DEFAULT_TOLERANCES: dict[str, float] = {"q": 1e-8, "qd": 1e-8, "torque": 1e-8, "deflection": 1e-8, "objects": 1e-8}


class ChannelTolerances(_Strict):
    """Per-channel tolerances, each relative to the channel's scale (max of range and peak)."""

    q: float = Field(default=DEFAULT_TOLERANCES["q"], gt=0, allow_inf_nan=False)
    """Joint angles."""
    qd: float = Field(default=DEFAULT_TOLERANCES["qd"], gt=0, allow_inf_nan=False)
    """Joint velocities."""
    torque: float = Field(default=DEFAULT_TOLERANCES["torque"], gt=0, allow_inf_nan=False)
    """Actuator torques (the generalised actuator force on each controlled joint)."""
    deflection: float = Field(default=DEFAULT_TOLERANCES["deflection"], gt=0, allow_inf_nan=False)
    """Tip deflection (flexible link)."""
    objects: float = Field(default=DEFAULT_TOLERANCES["objects"], gt=0, allow_inf_nan=False)
    """MJCF systems: every channel of a joint the controller does not drive (an object's position,
    orientation and velocities; a passive joint's angle and rate), each relative to its scale."""


class Experiment(_Strict):
    """An experiment: two systems, a controller designed on one of them, a reference, a duration,
    simulation settings, the equivalence tolerance and what to write (the keys of an experiment file)."""

    name: str
    """Names the results folder of the experiment: letters, digits, ``_ . -``, not ``.`` or ``..``."""
    description: str = ""
    system1: SystemRef
    system2: SystemRef
    controller: ControllerConfig
    reference: Reference
    duration: Duration
    simulation: Simulation = Simulation()
    tolerance: Annotated[float, Field(gt=0, allow_inf_nan=False)] | ChannelTolerances = Field(default_factory=lambda: ChannelTolerances())
    """Largest error of each channel relative to its scale over the run (one number: every
    channel; a mapping: per channel, the rest at their defaults, :data:`DEFAULT_TOLERANCES`)."""
    expect_equivalent: bool | Literal["motion"] | None = None
    """What the experiment is expected to show (for CI assertions): ``true`` (every channel agrees),
    ``false``, or ``motion`` (the motion agrees while the actuator torques do not: a compensated or
    model-based controller making an errant arm move like the equivalent one); ``None``: no expectation."""
    output: Output = Output()
    ensemble: Ensemble = Ensemble()
    """Scenes with objects: the rounding floor, and the outcomes when the motion is chaotic."""
    tolerances: Tolerances | None = None
    """Manufacturing tolerances for ``equiv-bench sweep``."""
    paper_figures: dict[Literal["angles", "torques", "torques_dimensional", "error", "compensation", "tip_deflection", "tip_position"], str] = Field(
        default_factory=dict
    )
    """Plots of this run that reproduce a paper's figures, by plot name (``angles``, ``torques``,
    ``torques_dimensional``, ``error``, ``compensation``, ``tip_deflection``, ``tip_position``):
    the figure is named in the plot's caption in the report (never in its title)."""
    @field_validator("name")
    @classmethod
    def _a_folder_name(cls, v: str) -> str:
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", v) or set(v) == {"."}:
            raise ValueError("a name of letters, digits, '_', '.' and '-' (it names the results folder, inside --results; not '.' or '..')")
        return v

    # Set by the loader, not the file:
    source: str = Field(default="<memory>", exclude=True)
    base_dir: str | None = Field(default=None, exclude=True)
    """The folder relative paths are resolved against; ``None``: the folder of ``source``."""

    @property
    def folder(self) -> Path:
        """The folder relative paths (system and design files, a controller module) are resolved against."""
        return Path(self.base_dir) if self.base_dir is not None else Path(self.source).parent

    def channel_tolerances(self) -> dict[str, float]:
        """The tolerance of every channel the verdict checks (relative to the channel's scale)."""
        if isinstance(self.tolerance, ChannelTolerances):
            return self.tolerance.model_dump()
        return dict.fromkeys(DEFAULT_TOLERANCES, float(self.tolerance))


def _as_ref(value: Any) -> Any:
    return {"file": value} if isinstance(value, str) else value


def _allowed_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str] | None:
    """The field names of the model reached by following ``loc`` (for unknown-key errors)."""
    current: Any = model
    for part in loc[:-1]:
        if isinstance(part, int) or current is None:
            continue
        fields = getattr(current, "model_fields", {})
        if part not in fields:
            return None
        ann = fields[part].annotation
        candidates = [a for a in getattr(ann, "__args__", (ann,)) if isinstance(a, type) and issubclass(a, BaseModel)]
        current = candidates[0] if candidates else None
    if current is None:
        return None
    return [k for k in current.model_fields if k not in ("source", "base_dir")]


def _union_tag(part: object) -> bool:
    """A part of pydantic's error location that names a union member, not a key of the file
    (``function-after[...]``, ``constrained-float``, ``str``, a model class such as ``ChannelTolerances``)."""
    if not isinstance(part, str):
        return False
    models = {c.__name__ for c in _Strict.__subclasses__()}
    return part in models or part in {"str", "float", "int", "bool", "list", "dict"} or "-" in part or "[" in part


def _plain(msg: str) -> str:
    """pydantic's wording made to read after 'expected' ("Input should be > 0" -> "> 0")."""
    msg = msg.removeprefix("Value error, ")
    for prefix in ("Input should be ", "Input should "):
        if msg.startswith(prefix):
            msg = msg.removeprefix(prefix)
            break
    for pydantic_words, ours in _PLAIN.items():
        msg = msg.replace(pydantic_words, ours)
    return msg


#: pydantic's wording of common type errors, as a user of the file would say it.
_PLAIN: dict[str, str] = {
    "a valid dictionary or instance of Duration": "a duration such as {tau: 10} or {system1: 10 s}",
    "a valid boolean, unable to interpret input": "true or false",
    "a valid number, unable to parse string as a number": "a number",
    "a valid integer, unable to parse string as an integer": "a whole number",
    "a valid integer, got a number with a fractional part": "a whole number",
    "a valid string": "text",
    "a valid dictionary": "a mapping (key: value lines)",
    "a valid list": "a list",
}


def load_experiment(path: str | Path) -> Experiment:
    """Load and validate an experiment file into an :class:`Experiment`."""
    data = read_yaml(path)  # checks that path is one
    return experiment_from_dict(data, source=Path(path))


def experiment_from_dict(data: dict[str, Any], *, source: str | Path = "<memory>", base_dir: str | Path | None = None) -> Experiment:
    """Validate an experiment mapping (what an experiment file holds) into an :class:`Experiment`.

    ``source`` names it in error messages; relative paths in it are resolved against
    ``base_dir``, by default the folder of ``source`` (the current folder for ``<memory>``).
    Errors are :class:`InputError` naming the key, as for a file.
    """
    p = Path(source)
    if not isinstance(data, Mapping):
        raise InputError(p, "<top level>", type(data).__name__, "a mapping of keys to values (name, system1, system2, controller, ...)")
    data = dict(data)
    for key in ("system1", "system2"):
        if key in data:
            data[key] = _as_ref(data[key])
    if "kind" in data and "parameters" in data:
        raise InputError(p, "kind", data["kind"], "an experiment file (this is a system file: use it as system1/system2 of an experiment)")
    if "fix" in data and "system" in data:
        raise InputError(p, "fix", "...", "an experiment file (this is a design file: use it as {design: ...} in an experiment)")
    try:
        exp = Experiment.model_validate(data)
    except ValidationError as exc:
        # An unknown key first: a misspelt key also shows up as a missing one; then the deepest
        # location (of a union, the member the value was meant for).
        errors = sorted(exc.errors(), key=lambda e: (e["type"] != "extra_forbidden", -len(e["loc"])))  # the most specific first
        err = errors[0]
        loc = tuple(x for x in err["loc"] if not _union_tag(x))
        key = ".".join(str(x) for x in loc) or "<top level>"
        if err["type"] == "extra_forbidden":
            allowed = _allowed_keys(Experiment, loc)
            expected = f"one of the keys {', '.join(allowed)}" if allowed else "no such key"
            raise InputError(p, key, err.get("input"), expected) from None
        value = err.get("input")
        if err["type"] == "missing":
            raise InputError(p, key, None, f"the key '{loc[-1]}'") from None
        if isinstance(value, dict):
            value = yaml.safe_dump(value, default_flow_style=True, width=10**6).strip()
            value = value if len(value) <= 120 else value[:117] + "..."
        raise InputError(p, key, value, _plain(err["msg"])) from None
    return exp.model_copy(update={"source": str(source), "base_dir": None if base_dir is None else str(base_dir)})
