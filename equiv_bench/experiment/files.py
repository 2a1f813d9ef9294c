"""Experiment files: typed, frozen, strict (an unknown key is an error that lists the allowed ones).

An experiment names the two systems, the controller and the system it is designed on, the
reference, the duration, the step and sample settings, the equivalence tolerance and what to
write::

    name: rigid_arm_sliding_mode
    system1: systems/rigid_arm_moon.yaml            # a system file, or {design: ..., errors: ..., set: ...}
    system2: {design: designs/rigid_arm_earth.yaml} # system 2 of a design file
    controller:
      kind: sliding_mode                            # pd, pid, sliding_mode or "module:Class"
      designed_on: system2                          # its gains are in that system's units
      gains: {lambda: 10 1/s, K: 10 1/s^2, Delta: 0.17 1/s}
      period: {tau: 0.01}                           # optional zero-order-hold sample period
    reference:
      setpoint: {start: [0, 0], goal: [pi/2, -pi/2]}
    duration: {system2: 5 s}                        # or {system1: ...} or {tau: ...}
    simulation: {timestep: model}                   # or {tau: 1e-3} or {seconds: 1e-4}
    tolerance: 1e-6                                 # max nondimensional joint-angle error
    output: {plots: true, trajectories: true}

Paths are relative to the experiment file. Durations and periods with units are in the
named system's own seconds; ``tau`` is nondimensional time ``Omega t``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from equiv_bench.errors import InputError
from equiv_bench.similitude.system import read_yaml

SystemLabel = Literal["system1", "system2"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SystemRef(_Strict):
    """Where a system comes from, and how the as-built one deviates from it."""

    file: str | None = None
    """A system file (YAML)."""
    design: str | None = None
    """A design file: the system is its designed system 2."""
    errors: dict[str, float] = Field(default_factory=dict)
    """As-built relative errors: parameter -> e, the built value is ``(1 + e)`` times nominal."""
    set: dict[str, str] = Field(default_factory=dict)
    """As-built values that replace nominal ones, with units (e.g. ``cv1: 50 kg*m^2/s``)."""
    side: SystemLabel | None = None
    """With ``design``: which system of the design file this is (default its designed system 2)."""

    @model_validator(mode="after")
    def _one_source(self) -> SystemRef:
        if (self.file is None) == (self.design is None):
            raise ValueError("exactly one of 'file' or 'design'")
        if self.side is not None and self.design is None:
            raise ValueError("'side' only with 'design' (which system of the design file)")
        return self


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
    seed: int = 0
    parameters: dict[str, ToleranceSpec]
    costs: dict[str, float] = Field(default_factory=dict)
    """For ``equiv-bench allocate``: the cost of halving a parameter's tolerance, relative to the
    others' (a parameter not named costs 1)."""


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
    """``pd``, ``pid``, ``sliding_mode``, or ``"package.module:ClassName"``."""
    designed_on: SystemLabel
    """The system whose units the gains are in; the other system's gains follow from Eq. 27."""
    gains: dict[str, str | float | list[str | float]]
    """Gain name -> value with units (one, or one per joint)."""
    period: Duration | None = None
    """Zero-order-hold sample period (default: every physics step). Scales with ``1/Omega``."""
    compensation: bool = False
    """Wrap the law in the double-inverse-dynamics compensation (Eq. 25) on every system whose
    as-built parameters differ from its nominal ones (Sec. IV.B)."""


class Setpoint(_Strict):
    start: list[str | float]
    """Initial joint angles (rad, or with a unit such as ``90 deg``; ``pi/2`` is understood)."""
    goal: list[str | float]


class MinJerk(_Strict):
    start: list[str | float]
    goal: list[str | float]
    duration: Duration
    """Duration of the move (a minimum-jerk profile), then it holds the goal."""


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
    loop: Literal["auto", "python"] = "auto"
    """``auto``: a plain PD law applied every step runs as MuJoCo actuators (the closed loop in
    MuJoCo's C loop, equal to the Python loop to rounding); ``python``: every law in Python."""

    @field_validator("log_between_samples", mode="before")
    @classmethod
    def _auto_or_bool(cls, value: object) -> object:
        if value == "auto" or value is True or value is False:  # not 1, 0 or 'yes'
            return value
        raise ValueError("auto, true or false")


class Output(_Strict):
    plots: bool = True
    trajectories: bool = True
    video: bool = False


class Experiment(_Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    system1: SystemRef
    system2: SystemRef
    controller: ControllerConfig
    reference: Reference
    duration: Duration
    simulation: Simulation = Simulation()
    tolerance: float = Field(default=1e-6, gt=0)
    """Two systems are equivalent when their nondimensional joint angles differ by at most this."""
    expect_equivalent: bool | None = None
    """What the experiment is expected to show (for CI assertions); ``None``: no expectation."""
    output: Output = Output()
    tolerances: Tolerances | None = None
    """Manufacturing tolerances for ``equiv-bench sweep``."""
    # Set by the loader, not the file:
    source: str = Field(default="<memory>", exclude=True)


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
    return [k for k in current.model_fields if k != "source"]


def _plain(msg: str) -> str:
    """pydantic's wording made to read after 'expected' ("Input should be > 0" -> "> 0")."""
    msg = msg.removeprefix("Value error, ")
    for prefix in ("Input should be ", "Input should "):
        if msg.startswith(prefix):
            msg = msg.removeprefix(prefix)
            break
    return msg.replace("a valid dictionary or instance of Duration", "a duration such as {tau: 10} or {system1: 10 s}")


def load_experiment(path: str | Path) -> Experiment:
    """Load and validate an experiment file into an :class:`Experiment`."""
    p = Path(path)
    data = read_yaml(p)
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
        # An unknown key first: a misspelt key also shows up as a missing one.
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
        err = errors[0]
        loc = tuple(x for x in err["loc"] if not (isinstance(x, str) and x.startswith("function-")))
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
    return exp.model_copy(update={"source": str(p)})
