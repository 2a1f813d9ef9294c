"""The experiment runner: both systems built from their own MJCF, simulated, compared.

Stages, in order (data flows one way):

1. :func:`prepare`: load each system (nominal, and as built with the experiment's errors),
   the scale factors between the nominal systems, the controller gains on both sides
   (designed on one, mapped by Eq. 27 to the other), steps and sample periods in each
   system's seconds.
2. :func:`simulate_side`: compile each as-built system's MJCF text and run it in MuJoCo
   (a plain PD law as MuJoCo actuators, :func:`native_pd_reason`; anything else in Python).
3. :func:`evaluate`: nondimensionalise, compare on a common tau grid, decide.

:mod:`equiv_bench.output.report` writes what this returns.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from equiv_bench.control import Controller, load_controller_class, scale_gains
from equiv_bench.control.compensation import Compensated
from equiv_bench.control.native_pd import NativePDCommand, actuator_reason, make_native
from equiv_bench.control.pd import PD
from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import Comparison, References, compare, nondimensionalize
from equiv_bench.experiment.files import Duration, Experiment, SystemRef
from equiv_bench.experiment.reference import JointReference
from equiv_bench.experiment.simulate import Trajectory, simulate
from equiv_bench.models import build_xml
from equiv_bench.similitude.design import load_design
from equiv_bench.similitude.scaling import PiMismatch, ScaleFactors, differing_groups
from equiv_bench.similitude.system import System, load_system, system_from_dict
from equiv_bench.similitude.units import TIME, format_si, parse_quantity

LABELS = ("system1", "system2")


@dataclass
class SideSetup:
    """One system of an experiment, ready to simulate."""

    label: str
    nominal: System
    plant: System
    xml: str  #: MJCF of the as-built plant
    design_xml: str  #: MJCF of the nominal system (the controller's design model)
    gains: dict[str, np.ndarray]
    duration: float  #: s
    timestep: float  #: s
    sample_steps: int
    log_stride: int
    integrator: str = "model"  #: as in ``simulation.integrator``
    compensate: bool = False  #: wrap the controller in Eq. 25 (plant differs from nominal)

    @property
    def Omega(self) -> float:
        return self.nominal.value("Omega")


@dataclass
class Prepared:
    experiment: Experiment
    controller_cls: type[Controller]
    scales: ScaleFactors  #: nominal system 1 -> nominal system 2
    reference: JointReference
    sides: dict[str, SideSetup]


@dataclass
class RunResult:
    prepared: Prepared
    trajectories: dict[str, Trajectory]
    nondimensional: dict[str, dict[str, np.ndarray]]
    comparison: Comparison
    equivalent: bool
    differing: list[PiMismatch]
    wall_seconds: dict[str, float] = field(default_factory=dict)


# ------------------------------------------------------------------ prepare
def load_side(ref: SystemRef, exp: Experiment, label: str) -> tuple[System, System]:
    """``(nominal, as built)`` for one system reference of an experiment (a file, a design, or inline)."""
    base = exp.folder
    if ref.file:
        nominal = load_system(base / ref.file)
    elif ref.system is not None:
        nominal = system_from_dict(ref.system, source=f"{exp.source} ({label}.system)")
    else:
        design = load_design(base / str(ref.design))
        nominal = design.system1 if ref.side == "system1" else design.system2
    if not ref.errors and not ref.set:
        return nominal, nominal
    data = nominal.to_dict()
    params = data["parameters"]
    for name, err in ref.errors.items():
        if name not in nominal.parameters:
            raise InputError(exp.source, f"{label}.errors.{name}", err, f"a parameter of {nominal.name}: {', '.join(nominal.parameters)}")
        q = nominal.parameters[name]
        params[name] = format_si(q.value * (1 + err), q.dimension)
    params.update(ref.set)
    plant = system_from_dict(data | {"name": f"{nominal.name}_as_built"}, source=f"{exp.source} ({label} as built)")
    return nominal, plant


def _seconds(value: str, exp: Experiment, key: str) -> float:
    q = parse_quantity(value, file=exp.source, key=key)
    if q.dimension != TIME or not q.value > 0:
        raise InputError(exp.source, key, value, "a positive time, e.g. '5 s'")
    return q.value


def to_tau(d: Duration, exp: Experiment, Omegas: dict[str, float], key: str) -> float:
    """A duration as nondimensional time ``tau = Omega t``."""
    if d.tau is not None:
        return d.tau
    label = "system1" if d.system1 is not None else "system2"
    return _seconds(getattr(d, label), exp, f"{key}.{label}") * Omegas[label]


def _angles(values: list[str | float], n: int, exp: Experiment, key: str) -> np.ndarray:
    if len(values) != n:
        raise InputError(exp.source, key, values, f"{n} joint angles (one per actuated joint)")
    out = []
    for i, v in enumerate(values):
        q = parse_quantity(v, file=exp.source, key=f"{key}[{i}]")
        if not q.dimension.dimensionless:
            raise InputError(exp.source, f"{key}[{i}]", v, "an angle (rad, deg, or a number such as pi/2)")
        out.append(q.value)
    return np.array(out)


def parse_gains(cls: type[Controller], exp: Experiment, n: int) -> dict[str, np.ndarray]:
    """The controller gains of the experiment file, in SI, checked against the declared dimensions."""
    dims = cls.dimensions()
    raw = exp.controller.gains
    for name, value in raw.items():  # a misspelt gain is reported as unknown, not as the one missing
        if name not in dims:
            raise InputError(exp.source, f"controller.gains.{name}", value, f"a gain of {exp.controller.kind}: {', '.join(dims)}")
    for name in cls.PARAMS:
        if name not in raw:
            raise InputError(
                exp.source, f"controller.gains.{name}", None, f"the gain {name} of {exp.controller.kind} ({', '.join(cls.PARAMS)})"
            )
    gains = {}
    for name, value in raw.items():
        key = f"controller.gains.{name}"
        if name not in dims:
            raise InputError(exp.source, key, value, f"a gain of {exp.controller.kind}: {', '.join(dims)}")
        items = value if isinstance(value, list) else [value]
        if len(items) not in (1, n):
            raise InputError(exp.source, key, value, f"one value or {n} (one per joint)")
        vals = []
        for item in items:
            q = parse_quantity(item, file=exp.source, key=key)
            if q.dimension != dims[name]:
                raise InputError(exp.source, key, item, f"a value of dimension {dims[name]}, not {q.dimension}")
            vals.append(q.value)
        gains[name] = np.broadcast_to(np.array(vals), (n,)).copy()
    return gains


#: With ``log_between_samples: auto``, the rows fall on the sample instants only when there are at least this many.
MIN_SAMPLE_ROWS = 1000


def log_stride(n_steps: int, hold: int, log_samples: int, between: bool | str = "auto") -> int:
    """Steps between logged rows: at most ``log_samples`` rows; with a hold of ``hold`` steps, every
    sample instant a row.

    ``between`` false: a whole number of sample periods (rows at the sample instants only);
    true: the smallest divisor of the hold at least the plain stride (rows between the samples
    too, and on each of them); ``auto``: the first when it gives at least
    ``min(MIN_SAMPLE_ROWS, log_samples)`` rows.
    """
    stride = max(1, math.ceil(n_steps / log_samples))
    if hold <= 1:
        return stride
    on_samples = math.ceil(stride / hold) * hold
    if between == "auto":
        between = n_steps // on_samples < min(MIN_SAMPLE_ROWS, log_samples)
    if not between or stride >= hold:
        return on_samples
    return next(d for d in range(stride, hold + 1) if hold % d == 0)


def prepare(exp: Experiment) -> Prepared:
    """Resolve everything a run needs, before any simulation (so bad input fails fast)."""
    systems = {label: load_side(getattr(exp, label), exp, label) for label in LABELS}
    nom1, nom2 = systems["system1"][0], systems["system2"][0]
    if nom1.kind != nom2.kind or nom1.n_joints != nom2.n_joints:
        raise InputError(
            exp.source,
            "system2",
            nom2.name,
            f"a system of the same kind and joint count as {nom1.name} ({nom1.kind}, {nom1.n_joints} joints)",
        )
    scales = ScaleFactors.of_systems(nom1, nom2)
    n = nom1.n_joints
    cls = load_controller_class(exp.controller.kind, file=exp.source, search_dir=exp.folder)
    gains_on = parse_gains(cls, exp, n)
    to_other = scales if exp.controller.designed_on == "system1" else scales.inverse()
    gains = {exp.controller.designed_on: gains_on}
    other = "system2" if exp.controller.designed_on == "system1" else "system1"
    gains[other] = scale_gains(cls, gains_on, to_other)

    Omegas = {"system1": nom1.value("Omega"), "system2": nom2.value("Omega")}
    ref_cfg = exp.reference.setpoint or exp.reference.min_jerk
    start = _angles(ref_cfg.start, n, exp, "reference.start")  # type: ignore[union-attr]
    goal = _angles(ref_cfg.goal, n, exp, "reference.goal")  # type: ignore[union-attr]
    move_tau = to_tau(exp.reference.min_jerk.duration, exp, Omegas, "reference.min_jerk.duration") if exp.reference.min_jerk else 0.0
    reference = JointReference(start, goal, move_tau)
    tau_end = to_tau(exp.duration, exp, Omegas, "duration")
    period_tau = to_tau(exp.controller.period, exp, Omegas, "controller.period") if exp.controller.period else None

    sides, steps = {}, {}
    for label, (nominal, plant) in systems.items():
        Omega = Omegas[label]
        xml = build_xml(plant)
        model_step = mujoco.MjModel.from_xml_string(xml).opt.timestep
        ts = exp.simulation.timestep
        if ts == "model":
            h = model_step
        elif hasattr(ts, "tau"):
            h = ts.tau / Omega  # type: ignore[union-attr]
        else:
            h = _seconds(ts.seconds, exp, "simulation.timestep.seconds")  # type: ignore[union-attr]
        if h > model_step * (1 + 1e-9):
            raise InputError(
                exp.source, "simulation.timestep", h, f"a step no larger than {plant.name}'s stable default {model_step:.4g} s"
            )
        sample_steps = 1
        if period_tau is not None:
            ratio = period_tau / Omega / h
            sample_steps = round(ratio)
            if sample_steps < 1 or abs(ratio - sample_steps) > 1e-6 * ratio:
                raise InputError(exp.source, "controller.period", period_tau / Omega, f"a whole number of {plant.name}'s steps ({h:.6g} s)")
        duration = tau_end / Omega
        steps[label] = round(duration / h)
        sides[label] = SideSetup(
            label=label,
            nominal=nominal,
            plant=plant,
            xml=xml,
            design_xml=build_xml(nominal) if plant is not nominal else xml,
            gains=gains[label],
            duration=duration,
            timestep=h,
            sample_steps=sample_steps,
            log_stride=1,  # replaced below by the stride common to both systems
        )
    # The same logging instants on both systems when their steps scale (then the holds agree
    # too; holds that differ, from an unscaled step in seconds, get the plain stride).
    holds = {s.sample_steps for s in sides.values()}
    hold = holds.pop() if len(holds) == 1 else 1
    stride = log_stride(max(steps.values()), hold, exp.simulation.log_samples, exp.simulation.log_between_samples)
    integrator = exp.simulation.integrator
    if integrator == "model" and exp.controller.compensation:
        integrator = "euler_explicit"  # Eq. 25 cancels the damping only if it is explicit too
    sides = {
        k: replace(s, log_stride=stride, integrator=integrator, compensate=exp.controller.compensation and s.plant is not s.nominal)
        for k, s in sides.items()
    }
    return Prepared(exp, cls, scales, reference, sides)


# ------------------------------------------------------------------ simulate
def make_controller(prepared: Prepared, side: SideSetup) -> Controller:
    """The side's controller; wrapped in the compensation of Eq. 25 when the side asks for it."""
    needs_design = prepared.controller_cls.NEEDS_MODEL or side.compensate
    design_model = mujoco.MjModel.from_xml_string(side.design_xml) if needs_design else None
    law = prepared.controller_cls(side.gains, side.nominal.n_joints, design_model)
    if not side.compensate:
        return law
    return Compensated(law, desired_model=design_model, built_model=mujoco.MjModel.from_xml_string(side.xml))  # type: ignore[arg-type]


_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "euler_explicit": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}


def apply_integrator(model: mujoco.MjModel, integrator: str) -> None:
    """Set the integrator; ``euler_explicit`` also integrates joint damping explicitly."""
    if integrator == "model":
        return
    model.opt.integrator = _INTEGRATORS[integrator]
    if integrator == "euler_explicit":
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP


def plant_model(side: SideSetup) -> mujoco.MjModel:
    """The side's own MJCF compiled, with the experiment's step and integrator."""
    model = mujoco.MjModel.from_xml_string(side.xml)
    model.opt.timestep = side.timestep
    apply_integrator(model, side.integrator)
    return model


def native_pd_reason(prepared: Prepared, side: SideSetup, model: mujoco.MjModel | None = None) -> str | None:
    """Why the side's law cannot run as MuJoCo actuators (:mod:`~equiv_bench.control.native_pd`), or ``None``.

    It can when it is the plain PD law applied every step (no hold, no compensation), its
    reference is a set-point or ``K_P > 0`` on every joint, the plant has one torque motor per
    joint, the integrator is Euler or implicitfast, and ``simulation.loop`` is ``auto``.
    """
    exp = prepared.experiment
    if exp.simulation.loop != "auto":
        return f"simulation.loop is {exp.simulation.loop}"
    if prepared.controller_cls is not PD:
        return f"controller {exp.controller.kind} is not the plain PD law"
    if exp.controller.compensation or side.compensate:
        return "compensation (Eq. 25) needs the Python loop"
    if side.sample_steps != 1:
        return "a zero-order hold longer than one step"
    if exp.reference.min_jerk is not None and np.any(side.gains["Kp"] <= 0):
        return "a moving reference needs Kp > 0 on every joint"
    return actuator_reason(model if model is not None else plant_model(side), side.nominal.n_joints)


def simulate_side(prepared: Prepared, side: SideSetup, *, loop: str | None = None) -> Trajectory:
    """Compile the side's own MJCF and run it closed loop.

    ``loop``: ``None`` decides by :func:`native_pd_reason`; ``"python"`` forces the law into Python.
    """
    if loop not in (None, "python"):
        raise ValueError(f"loop must be None or 'python', not {loop!r}")
    model = plant_model(side)
    Omega = side.Omega
    ref = prepared.reference
    native = loop != "python" and native_pd_reason(prepared, side, model) is None
    if native:
        make_native(model, side.gains, side.nominal.n_joints)
        controller: Controller = NativePDCommand(side.gains, side.nominal.n_joints)
        # The command is constant once the reference holds (tau >= move_tau; the margin keeps
        # the first held call past the move in floating point too).
        constant_after = max(ref.move_tau, 0.0) / Omega * (1 + 1e-12)
    else:
        controller = make_controller(prepared, side)
        constant_after = None
    return simulate(
        model,
        controller,
        lambda t: ref.target(t, Omega),
        ref.start,
        side.duration,
        sample_steps=side.sample_steps,
        log_stride=side.log_stride,
        where=f"{prepared.experiment.source}: {side.label} ({side.plant.name})",
        constant_after=constant_after,
        loop="native_pd" if native else "python",
    )


def evaluate(prepared: Prepared, trajectories: dict[str, Trajectory], wall: dict[str, float] | None = None) -> RunResult:
    """Nondimensionalise both runs, compare them, and decide."""
    nd = {label: nondimensionalize(trajectories[label], References.of(prepared.sides[label].nominal)) for label in LABELS}
    comparison = compare(nd["system1"], nd["system2"])
    equivalent = comparison.max_error("q") <= prepared.experiment.tolerance
    s1, s2 = prepared.sides["system1"], prepared.sides["system2"]
    differing = differing_groups(s1.plant, s2.plant, base=s1.nominal.base)
    return RunResult(prepared, trajectories, nd, comparison, equivalent, differing, wall or {})


def run(exp: Experiment) -> RunResult:
    """Prepare, simulate both systems, evaluate."""
    prepared = prepare(exp)
    trajectories, wall = {}, {}
    for label in LABELS:
        start = time.perf_counter()
        trajectories[label] = simulate_side(prepared, prepared.sides[label])
        wall[label] = time.perf_counter() - start
    return evaluate(prepared, trajectories, wall)
