"""Realistic prototype logs without hardware: an as-built arm that differs from its design, simulated.

A log recipe (YAML, strict like experiment files) says which design, how the built arm differs,
how it moves, and what its controller hardware and sensors do::

    system: ../systems/rigid_arm_earth.yaml      # the design (relative to this file), or
    # model: ../../models/arm7.xml               # an MJCF model of any arm (its named hinges are driven)
    as_built:                                    # the truth identification must find
      errors: {m2: 0.07, J2yy: -0.05, J2zz: -0.05}   # relative, as in experiment files
      set: {cv1: 0.15 N*m*s, fc1: 0.3 N*m, q2_offset: 2 mrad}  # values the design lacks, with units
    motion:
      excitation:                                # a multi-sine reference tracked by a law
        controller: {kind: pd, gains: {Kp: 400 N*m/rad, Kd: 40 N*m*s/rad}}
        center: [0.6, -0.5]                      # rad (or '30 deg', pi/4)
        amplitude: [1.0, 1.2]                    # the reference stays within center +- amplitude
        band: [0.1 Hz, 1.5 Hz]
        components: 5
      # or  experiment: ../rigid_arm_prototype_pd.yaml  (its system2 side runs the experiment)
    duration: 20 s                               # excitation only (an experiment has its own)
    controller_period: 1 ms                      # excitation only (an experiment has its own)
    delay: 2 ms                                  # transport delay of the commands
    sensors:
      q: {rate: 500 Hz, noise: 5e-5 rad, resolution: 9.5874e-5 rad}   # 16-bit encoder
      qd: {noise: 2e-3 rad/s}                    # read with q, used by the law, logged
    substeps: 4                                  # physics steps of "reality" per model step
    seed: 1

The as-built names are identification's unknowns (:mod:`~equiv_bench.identify.designs`): a system
file's parameters (and ``q<j>_offset``, an encoder zeroed off), or an MJCF model's addresses
(``body.link4.mass: 0.05``, ``joint.joint2.damping: 0.8 N*m*s``, ``joint.joint2.offset: 2 mrad``).
The reality is the as-built arm's own MJCF stepped ``substeps`` times finer than the design
model's default step (the model identification uses), the law reading the sensors (the latest
reading, held, with the encoder's offset) at its own period, its command acting after the delay
(:mod:`~equiv_bench.identify.timing`). Everything random comes from ``default_rng(seed)``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from equiv_bench.control import load_controller_class
from equiv_bench.control.base import Target
from equiv_bench.errors import InputError
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import parse_gains, prepare
from equiv_bench.experiment.simulate import Trajectory, simulate
from equiv_bench.identify.designs import ModelDesign, offset_name
from equiv_bench.identify.logger import Logger, link_torques
from equiv_bench.identify.logs import Log
from equiv_bench.identify.prototype import run_prototype
from equiv_bench.identify.timing import Sensor, Timed, Timing
from equiv_bench.models import build_model, build_xml
from equiv_bench.similitude.system import System, load_system, read_yaml, system_from_dict
from equiv_bench.similitude.units import DIMENSIONLESS, FREQUENCY, TIME, TORQUE, Dimension, format_si, parse_quantity


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class AsBuilt(_Strict):
    errors: dict[str, float] = Field(default_factory=dict)
    """Relative errors: the built value is ``(1 + e)`` times the design's."""
    set: dict[str, str] = Field(default_factory=dict)
    """Built values with units (replacing, or adding to, the design's)."""


class ExcitationController(_Strict):
    kind: str
    gains: dict[str, str | float | list[str | float]]


class Excitation(_Strict):
    controller: ExcitationController
    center: list[str | float]
    amplitude: list[str | float]
    band: list[str] = Field(min_length=2, max_length=2)
    components: int = Field(default=5, ge=1, le=50)


class Motion(_Strict):
    excitation: Excitation | None = None
    experiment: str | None = None


class SensorSpec(_Strict):
    rate: str | None = None
    noise: str | float = 0.0
    resolution: str | float = 0.0


class Sensors(_Strict):
    q: SensorSpec
    qd: SensorSpec | None = None


class LoggerSpec(_Strict):
    """A real data logger's imperfections (:mod:`~equiv_bench.identify.logger`): without this section the
    log is what the controller read and commanded, at its sensors' own instants."""

    rate: str
    """Median row rate, e.g. '1 kHz'."""
    jitter: float = Field(default=0.0, ge=0, lt=1)
    """Each period +- this share of itself."""
    late: float = Field(default=0.0, ge=0, le=1)
    """Probability that a row comes late, after up to ``late_max``."""
    late_max: str = "0 s"
    stale: float = Field(default=0.0, ge=0, lt=1)
    """Probability that a row repeats the previous row's values under its new time stamp."""
    gaps: list[str] = Field(default_factory=list)
    """Where a gap starts (nothing written for ``gap``)."""
    gap: str = "0 s"
    torque: Literal["commanded", "measured"] = "commanded"
    """The controller's latest command, or what joint torque sensors measure (the link-side torque)."""
    torque_noise: str | float = 0.0
    torque_resolution: str | float = 0.0
    torque_bias: list[str | float] = Field(default_factory=list)
    """Measured torque: the sensors' bias per joint."""
    friction_seen: bool = False
    """Measured torque: the sensors sit before the joints' bearings, so they see the joints' damping and
    Coulomb friction (the applied torque less the rotor's inertia); else the rigid links' torque only."""
    velocities: bool = False


class Recipe(_Strict):
    system: str | None = None
    model: str | None = None
    """An MJCF model of any arm as the design (instead of ``system``)."""
    as_built: AsBuilt = AsBuilt()
    motion: Motion
    duration: str | None = None
    controller_period: str | None = None
    delay: str = "0 s"
    sensors: Sensors
    logger: LoggerSpec | None = None
    substeps: int = Field(default=4, ge=1, le=100)
    seed: int = Field(default=0, ge=0)
    max_steps: int = Field(default=20_000_000, ge=1)
    """Budget of physics steps: a longer log is refused before it starts, with its estimate (as an
    experiment's ``simulation.max_steps``)."""
    source: str = Field(default="<memory>", exclude=True)


def load_recipe(path: str | Path) -> Recipe:
    p = Path(path)
    data = read_yaml(p)
    try:
        recipe = Recipe.model_validate(data)
    except ValidationError as exc:
        err = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")[0]
        key = ".".join(str(x) for x in err["loc"]) or "<top level>"
        expected = "no such key" if err["type"] == "extra_forbidden" else err["msg"].removeprefix("Value error, ")
        raise InputError(p, key, err.get("input") if err["type"] != "missing" else None, expected) from None
    m = recipe.motion
    if (m.excitation is None) == (m.experiment is None):
        raise InputError(p, "motion", data.get("motion"), "exactly one of excitation or experiment")
    if m.experiment is not None:
        for key in ("duration", "controller_period", "system", "model"):
            if getattr(recipe, key) is not None:
                raise InputError(p, key, getattr(recipe, key), f"no {key} with motion.experiment (the experiment's own is used)")
    else:
        if recipe.system is None and recipe.model is None:
            raise InputError(p, "system", None, "the key 'system' (a system file) or 'model' (an MJCF file): an excitation needs the design")
        if recipe.system is not None and recipe.model is not None:
            raise InputError(p, "model", recipe.model, "either system or model, not both")
        if recipe.duration is None:
            raise InputError(p, "duration", None, "the key 'duration' (an excitation needs a duration)")
    return recipe.model_copy(update={"source": str(p)})


def _quantity(recipe: Recipe, key: str, value: object, dim: Dimension, what: str, positive: bool = False) -> float:
    if not positive and isinstance(value, (int, float)) and not isinstance(value, bool) and value == 0:
        return 0.0  # a bare 0 (no noise, no quantisation) has every dimension
    q = parse_quantity(value, file=recipe.source, key=key)
    if q.dimension != dim:
        raise InputError(recipe.source, key, value, f"{what} (dimension {dim}, not {q.dimension})")
    if q.value < 0 or (positive and q.value == 0):
        raise InputError(recipe.source, key, value, f"{what} {'> 0' if positive else '>= 0'}")
    return q.value


def true_system(recipe: Recipe, design: System) -> System:
    """The design with the recipe's ``as_built`` errors and values: what identification must find
    (an encoder offset, ``q<j>_offset``, is the sensors', not the system's)."""
    data = design.to_dict()
    params = data["parameters"]
    for name, e in recipe.as_built.errors.items():
        if name not in design.parameters:
            raise InputError(recipe.source, f"as_built.errors.{name}", e, f"a parameter of {design.name}: {', '.join(design.parameters)}")
        q = design.parameters[name]
        params[name] = format_si(q.value * (1 + e), q.dimension)
    params.update({k: v for k, v in recipe.as_built.set.items() if not _is_offset(k)})
    return system_from_dict(data | {"name": f"{design.name}_true"}, source=f"{recipe.source} (as_built)")


def _is_offset(name: str) -> bool:
    return name.endswith("_offset") or name.endswith(".offset")


@dataclass(frozen=True)
class ModelTruth:
    """The as-built MJCF arm a recipe describes: the design's values with the recipe's changes, by address."""

    design: ModelDesign
    values: dict[str, float]  #: every address the recipe changed (SI), offsets included
    source: str

    @property
    def name(self) -> str:
        return f"{self.design.name}_true"

    def get(self, name: str, default: float = 0.0) -> float:
        return self.values.get(name, self.design.values().get(name, default))

    def value(self, name: str) -> float:
        return self.get(name)

    def write(self, path: str | Path) -> None:
        import yaml

        data = {"model": self.design.source, "name": self.name, "as_built": {k: float(v) for k, v in self.values.items()}}
        Path(path).write_text("# the as-built arm a make-log recipe describes (SI values by address): what identify must find\n" + yaml.safe_dump(data, sort_keys=False))


def true_values(recipe: Recipe, design: ModelDesign) -> dict[str, float]:
    """The recipe's ``as_built`` changes of an MJCF design, by address, in SI (units checked)."""
    table = design.candidates([])
    out: dict[str, float] = {}
    for name, e in recipe.as_built.errors.items():
        u = table.get(name)
        if u is None or u.role in ("delay",):
            raise InputError(recipe.source, f"as_built.errors.{name}", e, f"an address of {design.name}'s unknowns, e.g. {', '.join(list(table)[:4])}")
        if u.design == 0:
            raise InputError(recipe.source, f"as_built.errors.{name}", e, f"a value with units under as_built.set ({name} is 0 in the design: a relative error does nothing)")
        out[name] = u.design * (1 + e)
    for name, text in recipe.as_built.set.items():
        u = table.get(name)
        if u is None or u.role in ("delay",):
            raise InputError(recipe.source, f"as_built.set.{name}", text, f"an address of {design.name}'s unknowns, e.g. {', '.join(list(table)[:4])} (the delay is the recipe's own key)")
        out[name] = _quantity(recipe, f"as_built.set.{name}", text, u.dimension, f"a value of {name}", False) if u.zero_is_absence else _signed(recipe, name, text, u.dimension)
    return out


def _signed(recipe: Recipe, name: str, text: object, dim: Dimension) -> float:
    q = parse_quantity(text, file=recipe.source, key=f"as_built.set.{name}")
    if q.dimension != dim:
        raise InputError(recipe.source, f"as_built.set.{name}", text, f"a value of {name} (dimension {dim}, not {q.dimension})")
    return q.value


def system_offsets(recipe: Recipe, n: int) -> tuple[float, ...]:
    """The encoder offsets ``q<j>_offset`` of a system-file recipe (rad), or none."""
    out = [0.0] * n
    for name, text in recipe.as_built.set.items():
        if not _is_offset(name):
            continue
        m = re.fullmatch(r"q([1-9][0-9]*)_offset", name)
        if m is None or int(m.group(1)) > n:
            raise InputError(recipe.source, f"as_built.set.{name}", text, f"an encoder offset q1_offset .. q{n}_offset")
        out[int(m.group(1)) - 1] = _signed(recipe, name, text, DIMENSIONLESS)
    return tuple(out) if any(out) else ()


@dataclass(frozen=True)
class MultiSine:
    """``q(t) = c + s(t/T) sum_k a_k sin(2 pi f_k t + phi_k)`` per joint, ``s`` a smoothstep over ``T`` (starts at rest)."""

    center: np.ndarray  #: (n,)
    amplitudes: np.ndarray  #: (n, K)
    frequencies: np.ndarray  #: (n, K) Hz
    phases: np.ndarray  #: (n, K)
    ramp: float  #: s

    def target(self, t: float) -> Target:
        w = 2 * np.pi * self.frequencies
        arg = w * t + self.phases
        s = np.sum(self.amplitudes * np.sin(arg), axis=1)
        sd = np.sum(self.amplitudes * w * np.cos(arg), axis=1)
        sdd = -np.sum(self.amplitudes * w**2 * np.sin(arg), axis=1)
        x = min(max(t / self.ramp, 0.0), 1.0)
        e = x * x * (3 - 2 * x)
        ed = 6 * x * (1 - x) / self.ramp
        edd = (6 - 12 * x) / self.ramp**2 if x < 1 else 0.0
        return Target(q=self.center + e * s, qd=ed * s + e * sd, qdd=edd * s + 2 * ed * sd + e * sdd)


def multisine(recipe: Recipe, n: int, rng: np.random.Generator) -> MultiSine:
    exc = recipe.motion.excitation
    assert exc is not None
    center = _angles(recipe, exc.center, n, "motion.excitation.center")
    amplitude = _angles(recipe, exc.amplitude, n, "motion.excitation.amplitude")
    lo, hi = (_quantity(recipe, f"motion.excitation.band[{i}]", b, FREQUENCY, "a frequency in Hz, e.g. '0.1 Hz'", True) for i, b in enumerate(exc.band))
    if not lo < hi:
        raise InputError(recipe.source, "motion.excitation.band", exc.band, "a band [low, high] with low < high")
    K = exc.components
    base = np.geomspace(lo, hi, K) if K > 1 else np.array([lo])
    freqs = np.stack([base * (1 + 0.07 * j) for j in range(n)])  # Hz (pint's Hz is 1/s); the joints detuned
    phases = rng.uniform(0, 2 * np.pi, (n, K))
    amps = np.repeat((np.abs(amplitude) / K)[:, None], K, axis=1)
    return MultiSine(center, amps, freqs, phases, ramp=2.0 / hi)


def _angles(recipe: Recipe, values: list[str | float], n: int, key: str) -> np.ndarray:
    if len(values) != n:
        raise InputError(recipe.source, key, values, f"{n} angles (one per joint)")
    return np.array([_quantity_any(recipe, f"{key}[{i}]", v) for i, v in enumerate(values)])


def _quantity_any(recipe: Recipe, key: str, value: object) -> float:
    q = parse_quantity(value, file=recipe.source, key=key)
    if q.dimension != DIMENSIONLESS:
        raise InputError(recipe.source, key, value, "an angle (rad, deg, or a number such as pi/4)")
    return q.value


def sensors(recipe: Recipe) -> tuple[Sensor, Sensor | None]:
    s = recipe.sensors
    rate = _quantity(recipe, "sensors.q.rate", s.q.rate, FREQUENCY, "a sample rate, e.g. '500 Hz'", True) if s.q.rate else 0.0
    q = Sensor(
        rate=rate,
        noise=_quantity(recipe, "sensors.q.noise", s.q.noise, DIMENSIONLESS, "an angle noise (std), e.g. '5e-5 rad'"),
        resolution=_quantity(recipe, "sensors.q.resolution", s.q.resolution, DIMENSIONLESS, "an encoder resolution, e.g. '9.6e-5 rad'"),
    )
    qd = None
    if s.qd is not None:
        if s.qd.rate is not None:
            raise InputError(recipe.source, "sensors.qd.rate", s.qd.rate, "no rate: velocities are read with the angles")
        qd = Sensor(noise=_quantity(recipe, "sensors.qd.noise", s.qd.noise, FREQUENCY, "a velocity noise (std), e.g. '2e-3 rad/s'"))
    return q, qd


@dataclass
class Synthetic:
    """A generated log, the true as-built system behind it, and the noise-free states."""

    log: Log
    truth: Any  #: a System (a system-file design) or a :class:`ModelTruth` (an MJCF one)
    design: Any  #: a System or a :class:`~equiv_bench.identify.designs.ModelDesign`
    delay: float
    trajectory: Trajectory
    info: dict[str, Any]


@dataclass
class LogPlan:
    """A recipe made ready to simulate: every file read and every value checked, the cost known
    (:func:`plan_log`); :meth:`run` simulates it."""

    recipe: Recipe
    design: Any
    truth: Any
    delay: float  #: s
    steps: int  #: physics steps the log takes
    step: float  #: s, the physics step of the reality
    _simulate: Any  #: () -> (Timed, Trajectory, description); the trajectory at every physics step when there is a logger
    logger: Logger | None = None
    plant: Any = None  #: () -> (the true plant's MjModel, its JointMap): what a torque sensor measures
    rng: Any = None

    def run(self) -> Synthetic:
        """Simulate the as-built arm and record what its sensors and controller (or its data logger) logged."""
        timed, traj, describe = self._simulate()
        if self.logger is None:
            log = replace(timed.log(self.recipe.source), source=self.recipe.source)
        else:
            link = None
            if self.logger.torque == "measured":
                model, joints = self.plant()
                qdd = np.vstack([np.diff(traj.qd, axis=0) / self.step, np.zeros((1, traj.qd.shape[1]))])
                if self.logger.friction_seen:  # the applied torque less what the rotor's inertia takes
                    link = traj.u - qdd * model.dof_armature[joints.dof_index][None, :]
                else:
                    link = link_torques(model, joints, traj.q, traj.qd, qdd)
            sensor = timed.timing.q or Sensor()
            log = self.logger.write(traj.t, traj.q, traj.qd, np.array(timed.cmd_t), np.array(timed.cmd_u), link, sensor, self.rng, self.recipe.source)
        q_sensor, qd_sensor = timed.timing.q, timed.timing.qd
        info = {
            "recipe": self.recipe.source,
            "seed": self.recipe.seed,
            "motion": describe,
            "delay_s": self.delay,
            "physics_step_s": traj.timestep,
            "controller_period_s": timed.timing.period,
            "sensors": {"q": vars(q_sensor) if q_sensor else None, "qd": vars(qd_sensor) if qd_sensor else None},
        }
        return Synthetic(log, self.truth, self.design, self.delay, traj, info)


def _check_rates(recipe: Recipe, h: float, period: float | None, q_sensor: Sensor) -> None:
    """A law or a sensor faster than the physics step cannot be simulated (each step would run it many times)."""
    if period is not None and period < h * (1 - 1e-9):
        raise InputError(recipe.source, "controller_period", recipe.controller_period, f"a period of at least the physics step {h:.4g} s (the law runs at most once a step)")
    if q_sensor.rate * h > 1 + 1e-9:
        raise InputError(recipe.source, "sensors.q.rate", recipe.sensors.q.rate, f"a rate of at most {1 / h:.4g} Hz, one reading per physics step of {h:.4g} s")


def _check_budget(recipe: Recipe, steps: int, h: float) -> None:
    if steps > recipe.max_steps:
        raise InputError(
            recipe.source, "duration", recipe.duration or "the experiment's",
            f"a log within the budget of max_steps = {recipe.max_steps:.3g} physics steps; this one needs {steps:.3g} "
            f"(steps of {h:.3g} s): shorten it, or raise max_steps if you mean it",
        )  # fmt: skip


def _with_offsets(sensor: Sensor, offsets: tuple[float, ...]) -> Sensor:
    return replace(sensor, offset=offsets) if offsets else sensor


def plan_log(recipe: Recipe) -> LogPlan:
    """Read and check everything the recipe names, and what the log will cost, before any simulation."""
    rng = np.random.default_rng(recipe.seed)
    base = Path(recipe.source).parent
    delay = _quantity(recipe, "delay", recipe.delay, TIME, "a delay, e.g. '2 ms'")
    q_sensor, qd_sensor = sensors(recipe)
    motion = recipe.motion
    if motion.experiment is not None:
        exp = load_experiment(base / motion.experiment)
        prepared = prepare(exp)
        side = prepared.sides["system2"]
        if side.nominal is not None:
            design: Any = side.nominal
            truth: Any = true_system(recipe, design)
            plant: Any = truth
            offsets = system_offsets(recipe, design.n_joints)
        else:
            from equiv_bench.identify.flight import experiment_design

            design = experiment_design(side)
            values = true_values(recipe, design)
            truth = ModelTruth(design, values, recipe.source)
            plant = design.plant_xml(side, values)
            offsets = tuple(values.get(offset_name(design, j), 0.0) for j in range(design.n_joints))
            offsets = offsets if any(offsets) else ()
        q_sensor = _with_offsets(q_sensor, offsets)
        h = side.timestep / recipe.substeps
        _check_rates(recipe, h, None, q_sensor)
        steps = round(side.duration / side.timestep) * recipe.substeps
        _check_budget(recipe, steps, h)

        logger = make_logger(recipe, design.n_joints)

        def simulate_experiment() -> tuple[Timed, Trajectory, str]:
            run = run_prototype(prepared, plant, Timing(None, delay, q_sensor, qd_sensor), substeps=recipe.substeps, rng=rng,
                                every_step=logger is not None)  # fmt: skip
            return run.controller, run.trajectory, f"experiment {exp.name} ({exp.source}), system2 side"

        def experiment_plant() -> tuple[Any, Any]:
            from equiv_bench.experiment.runner import plant_model

            built = replace(side, xml=plant if isinstance(plant, str) else build_xml(plant))
            return plant_model(built), side.joints

        return LogPlan(recipe, design, truth, delay, steps, h, simulate_experiment, logger, experiment_plant, rng)
    if recipe.model is not None:
        mdesign = ModelDesign.load(base / recipe.model)
        values = true_values(recipe, mdesign)
        design, truth = mdesign, ModelTruth(mdesign, values, recipe.source)
        offsets = tuple(values.get(offset_name(mdesign, j), 0.0) for j in range(mdesign.n_joints))
        offsets = offsets if any(offsets) else ()
        model = mdesign.plant_model(values)
        joints = mdesign.joints
        n = mdesign.n_joints

        def design_model() -> Any:
            return mdesign.plant_model({})
    else:
        design = load_system(base / str(recipe.system))
        truth = true_system(recipe, design)
        offsets = system_offsets(recipe, design.n_joints)
        model = build_model(truth)
        joints = None
        n = design.n_joints

        def design_model() -> Any:
            return build_model(design)

    q_sensor = _with_offsets(q_sensor, offsets)
    reference = multisine(recipe, n, rng)
    exc = motion.excitation
    assert exc is not None
    cls = load_controller_class(exc.controller.kind, file=recipe.source, key="motion.excitation.controller.kind")
    try:
        gains = parse_gains(cls, _GainsView(exc.controller, recipe.source), n)  # type: ignore[arg-type]
    except InputError as err:  # its keys are an experiment's: name them as the recipe writes them
        raise InputError(err.file, f"motion.excitation.{err.key}", err.value, err.expected) from None
    h = model.opt.timestep / recipe.substeps
    model.opt.timestep = h
    period = _quantity(recipe, "controller_period", recipe.controller_period, TIME, "a period", True) if recipe.controller_period else None
    duration = _quantity(recipe, "duration", recipe.duration, TIME, "a duration, e.g. '20 s'", True)
    _check_rates(recipe, h, period, q_sensor)
    steps = math.ceil(duration / h) if math.isfinite(duration / h) else recipe.max_steps + 1
    _check_budget(recipe, steps, h)

    logger = make_logger(recipe, n)

    def simulate_excitation() -> tuple[Timed, Trajectory, str]:
        inner = cls(gains, n, design_model() if cls.NEEDS_MODEL else None, **({"joints": joints} if joints is not None else {}))
        timed = Timed(inner, Timing(period, delay, q_sensor, qd_sensor), h, rng)
        stride = 1 if logger is not None else max(1, math.ceil(duration / h / 20000))  # a logger samples the true run anywhere
        traj = simulate(
            model, timed, reference.target, reference.target(0.0).q, duration,
            log_stride=stride, where=f"{recipe.source}: {truth.name}", joints=joints,
        )  # fmt: skip
        return timed, traj, f"multi-sine excitation under {exc.controller.kind}"

    def excitation_plant() -> tuple[Any, Any]:
        from equiv_bench.control.joints import JointMap

        return model, joints if joints is not None else JointMap.first(n)

    return LogPlan(recipe, design, truth, delay, steps, h, simulate_excitation, logger, excitation_plant, rng)


def make_logger(recipe: Recipe, n: int) -> Logger | None:
    """The recipe's ``logger:`` section, checked (units, lengths), or ``None``."""
    spec = recipe.logger
    if spec is None:
        return None
    key = "logger"
    rate = _quantity(recipe, f"{key}.rate", spec.rate, FREQUENCY, "a row rate, e.g. '1 kHz'", True)
    gaps = tuple(_quantity(recipe, f"{key}.gaps[{i}]", g, TIME, "a time, e.g. '4.2 s'") for i, g in enumerate(spec.gaps))
    bias = tuple(_signed_any(recipe, f"{key}.torque_bias[{j}]", b, TORQUE) for j, b in enumerate(spec.torque_bias))
    if bias and len(bias) != n:
        raise InputError(recipe.source, f"{key}.torque_bias", spec.torque_bias, f"{n} biases (one per joint)")
    return Logger(
        rate=rate, jitter=spec.jitter, late=spec.late, late_max=_quantity(recipe, f"{key}.late_max", spec.late_max, TIME, "a time, e.g. '8.8 ms'"),
        stale=spec.stale, gaps=gaps, gap=_quantity(recipe, f"{key}.gap", spec.gap, TIME, "a time, e.g. '50 ms'"),
        torque=spec.torque, torque_noise=_quantity(recipe, f"{key}.torque_noise", spec.torque_noise, TORQUE, "a torque noise (std), e.g. '0.05 N*m'"),
        torque_resolution=_quantity(recipe, f"{key}.torque_resolution", spec.torque_resolution, TORQUE, "a torque resolution, e.g. '0.01 N*m'"),
        torque_bias=bias, friction_seen=spec.friction_seen, velocities=spec.velocities,
    )  # fmt: skip


def _signed_any(recipe: Recipe, key: str, value: object, dim: Dimension) -> float:
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value == 0:
        return 0.0
    q = parse_quantity(value, file=recipe.source, key=key)
    if q.dimension != dim:
        raise InputError(recipe.source, key, value, f"a value of dimension {dim}, not {q.dimension}")
    return q.value


def make_log(recipe: Recipe) -> Synthetic:
    """Simulate the recipe's as-built arm and record what its sensors and controller would have logged."""
    return plan_log(recipe).run()


class _GainsView:
    """The slice of an experiment that :func:`~equiv_bench.experiment.runner.parse_gains` reads."""

    def __init__(self, controller: ExcitationController, source: str) -> None:
        self.controller = controller
        self.source = source
