"""The experiment runner: both systems built from their own MJCF, simulated, compared.

Stages, in order (data flows one way):

1. :func:`prepare`: load each system (nominal, and as built with the experiment's errors)
   from its system file or MJCF model (:mod:`~equiv_bench.experiment.sources`), the scale
   factors between the nominal systems, the controller gains on both sides (designed on one,
   mapped by Eq. 27 to the other), steps and sample periods in each system's seconds.
2. :func:`simulate_side`: compile each as-built system's MJCF text and run it in MuJoCo
   (a plain PD law as MuJoCo actuators, :func:`native_pd_reason`; anything else in Python).
3. :func:`evaluate`: nondimensionalise, compare on a common tau grid, decide on every channel
   (:mod:`~equiv_bench.experiment.verdict`).

:mod:`equiv_bench.output.report` writes what this returns.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from equiv_bench.control import Controller, load_controller_class, scale_gains
from equiv_bench.control.native_pd import NativePDCommand, actuator_reason, make_native
from equiv_bench.control.pd import PD
from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import Comparison, channel_scales, compare, nondimensionalize
from equiv_bench.experiment.files import Duration, Experiment
from equiv_bench.experiment.objects import CONTACT, Scene, is_object_channel, scene_of
from equiv_bench.experiment.outcomes import Chaos, compare_outcomes, floor_of, outcomes, perturbation
from equiv_bench.experiment.reference import JointReference
from equiv_bench.experiment.setup import Prepared, SideSetup, apply_integrator, apply_solver, make_controller, plant_model  # noqa: F401 (the integrator and solver settings re-exported for callers of the runner)
from equiv_bench.experiment.simulate import Trajectory, simulate
from equiv_bench.experiment.sources import LABELS, FieldMismatch, load_side
from equiv_bench.experiment.verdict import VERDICT_CHANNELS, Verdict, decide
from equiv_bench.models import build_xml
from equiv_bench.progress import progress_bar
from equiv_bench.similitude.scaling import PiMismatch, ScaleFactors, differing_groups
from equiv_bench.similitude.units import TIME, parse_quantity


@dataclass
class RunResult:
    prepared: Prepared
    trajectories: dict[str, Trajectory]
    nondimensional: dict[str, dict[str, np.ndarray]]
    comparison: Comparison
    verdict: Verdict
    differing: list[PiMismatch]
    wall_seconds: dict[str, float] = field(default_factory=dict)
    chaos: Chaos | None = None  #: a scene with objects: the rounding floor and, when chaotic, the outcomes' test

    @property
    def equivalent(self) -> bool:
        """Every channel within its tolerance (:class:`~equiv_bench.experiment.verdict.Verdict`)."""
        return self.verdict.equivalent


# ------------------------------------------------------------------ prepare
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
        items = value if isinstance(value, list) else [value]
        if len(items) not in (1, n):
            raise InputError(exp.source, key, value, f"one value or {n} (one per joint)")
        vals = []
        for item in items:
            q = parse_quantity(item, file=exp.source, key=key)
            if q.dimension != dims[name]:
                raise InputError(exp.source, key, item, f"a value of dimension {dims[name]}, not {q.dimension}")
            sign = getattr(cls, "SIGNS", {}).get(name)
            if (sign == "positive" and not q.value > 0) or (sign == "nonnegative" and not q.value >= 0):
                raise InputError(exp.source, key, item, f"{'> 0' if sign == 'positive' else '>= 0'} (the {sign} {name} of {exp.controller.kind})")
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


def _sources(exp: Experiment) -> tuple[dict[str, SideSetup], ScaleFactors, list[FieldMismatch]]:
    """Both systems' plants and design models (gains and steps still unset), the scale factors, field mismatches."""
    blank = {"gains": {}, "duration": 0.0, "timestep": 0.0, "sample_steps": 1, "log_stride": 1}
    if exp.system1.is_model or exp.system2.is_model:
        if not (exp.system1.is_model and exp.system2.is_model):
            which = "system2" if exp.system1.is_model else "system1"
            raise InputError(exp.source, which, "...", "an MJCF system too ({model: ...} or {scale: ...}): both systems are models, or both system files")
        from equiv_bench.experiment.arms import model_pair  # the MJCF machinery, only for an MJCF experiment

        pair = model_pair(exp)
        sides = {
            label: SideSetup(label=label, nominal=None, plant=None, xml=m.xml, design_xml=m.design_xml, model=m, **blank)  # type: ignore[arg-type]
            for label, m in pair.sides.items()
        }
        return sides, pair.factors, pair.mismatches
    systems = {label: load_side(getattr(exp, label), exp, label) for label in LABELS}
    nom1, nom2 = systems["system1"][0], systems["system2"][0]
    if nom1.kind != nom2.kind or nom1.n_joints != nom2.n_joints:
        raise InputError(
            exp.source,
            "system2",
            nom2.name,
            f"a system of the same kind and joint count as {nom1.name} ({nom1.kind}, {nom1.n_joints} joints)",
        )
    sides = {}
    for label, (nominal, plant) in systems.items():
        xml = build_xml(plant)
        design_xml = build_xml(nominal) if plant is not nominal else xml
        sides[label] = SideSetup(label=label, nominal=nominal, plant=plant, xml=xml, design_xml=design_xml, **blank)  # type: ignore[arg-type]
    return sides, ScaleFactors.of_systems(nom1, nom2), []


def _check_controller(exp: Experiment, cls: type[Controller], sides: dict[str, SideSetup]) -> None:
    """What the law needs of the systems: position servos (MJCF), every dof for a model-based law."""
    if cls.OUTPUT == "position" and any(s.model is None for s in sides.values()):
        raise InputError(exp.source, "controller.kind", exp.controller.kind, "a torque law for system files (position servos are a model's own actuators: use MJCF systems)")
    if cls.NEEDS_MODEL or exp.controller.compensation:
        for s in sides.values():
            if s.model is None:  # a generated model: the law sets the hub joints, the rest of its design model at rest
                continue
            design = mujoco.MjModel.from_xml_string(s.design_xml)
            if not s.joints.covers_all_dofs(design):
                raise InputError(
                    exp.source,
                    "controller.joints",
                    list(s.joints.names),
                    f"every degree of freedom of the model ({exp.controller.kind}{' with compensation' if exp.controller.compensation else ''} "
                    f"uses its full dynamics; {design.nv} dofs, {s.joints.n} controlled)",
                )


def prepare(exp: Experiment) -> Prepared:
    """Resolve everything a run needs, before any simulation (so bad input fails fast)."""
    cls = load_controller_class(exp.controller.kind, file=exp.source, search_dir=exp.folder)
    sides, scales, mismatches = _sources(exp)
    _check_controller(exp, cls, sides)
    n = sides["system1"].n_joints
    gains_on = parse_gains(cls, exp, n)
    to_other = scales if exp.controller.designed_on == "system1" else scales.inverse()
    gains = {exp.controller.designed_on: gains_on}
    other = "system2" if exp.controller.designed_on == "system1" else "system1"
    gains[other] = scale_gains(cls, gains_on, to_other)

    Omegas = {label: s.Omega for label, s in sides.items()}
    ref_cfg = exp.reference.setpoint or exp.reference.min_jerk
    start = _angles(ref_cfg.start, n, exp, "reference.start")  # type: ignore[union-attr]
    goal = _angles(ref_cfg.goal, n, exp, "reference.goal")  # type: ignore[union-attr]
    move_tau = to_tau(exp.reference.min_jerk.duration, exp, Omegas, "reference.min_jerk.duration") if exp.reference.min_jerk else 0.0
    via = tuple(_angles(v, n, exp, f"reference.min_jerk.via[{i}]") for i, v in enumerate(exp.reference.min_jerk.via)) if exp.reference.min_jerk else ()
    reference = JointReference(start, goal, move_tau, via)
    tau_end = to_tau(exp.duration, exp, Omegas, "duration")
    period_tau = to_tau(exp.controller.period, exp, Omegas, "controller.period") if exp.controller.period else None

    steps = {}
    for label, side in sides.items():
        Omega = Omegas[label]
        model_step = mujoco.MjModel.from_xml_string(side.xml).opt.timestep
        ts = exp.simulation.timestep
        if ts == "model":
            h = model_step
        elif hasattr(ts, "tau"):
            h = ts.tau / Omega  # type: ignore[union-attr]
        else:
            h = _seconds(ts.seconds, exp, "simulation.timestep.seconds")  # type: ignore[union-attr]
        if h > model_step * (1 + 1e-9):
            raise InputError(exp.source, "simulation.timestep", h, f"a step no larger than {side.name}'s stable default {model_step:.4g} s")
        sample_steps = 1
        if period_tau is not None:
            ratio = period_tau / Omega / h
            sample_steps = round(ratio)
            if sample_steps < 1 or abs(ratio - sample_steps) > 1e-6 * ratio:
                raise InputError(exp.source, "controller.period", period_tau / Omega, f"a whole number of {side.name}'s steps ({h:.6g} s)")
        duration = tau_end / Omega
        steps[label] = round(duration / h)
        sides[label] = replace(side, gains=gains[label], duration=duration, timestep=h, sample_steps=sample_steps)
    total = sum(steps.values())
    if total > exp.simulation.max_steps:
        each = ", ".join(f"{label} {n:.3g}" for label, n in steps.items())
        raise InputError(
            exp.source,
            "duration",
            exp.duration.model_dump(exclude_none=True),
            f"a run within the budget of simulation.max_steps = {exp.simulation.max_steps:.3g} physics steps; this one needs "
            f"{total:.3g} ({each}; {_human_time(total * SECONDS_PER_STEP)} at {SECONDS_PER_STEP * 1e6:g} us a step): shorten the "
            "duration, or raise simulation.max_steps if you mean it",
        )
    # The same logging instants on both systems when their steps scale (then the holds agree
    # too; holds that differ, from an unscaled step in seconds, get the plain stride).
    holds = {s.sample_steps for s in sides.values()}
    hold = holds.pop() if len(holds) == 1 else 1
    stride = log_stride(max(steps.values()), hold, exp.simulation.log_samples, exp.simulation.log_between_samples)
    integrator = exp.simulation.integrator
    if integrator == "model" and exp.controller.compensation:
        integrator = "euler_explicit"  # Eq. 25 cancels the damping only if it is explicit too
    sim = exp.simulation
    sides = {
        k: replace(s, log_stride=stride, integrator=integrator, compensate=exp.controller.compensation and s.as_built_differs,
                   solver_tolerance=sim.solver_tolerance, solver_iterations=sim.solver_iterations)
        for k, s in sides.items()
    }  # fmt: skip
    return Prepared(exp, cls, scales, reference, sides, mismatches)


# ------------------------------------------------------------------ simulate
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
    return actuator_reason(model if model is not None else plant_model(side), side.joints)


def side_scene(side: SideSetup, model: mujoco.MjModel | None = None) -> Scene | None:
    """An MJCF side's uncontrolled joints and objects (:mod:`~equiv_bench.experiment.objects`); ``None`` for a
    system file's generated model, or a model whose every joint the controller drives."""
    if side.model is None:
        return None
    scene = scene_of(model if model is not None else plant_model(side), side.joints.dof_index)
    return None if scene.empty else scene


def simulate_side(
    prepared: Prepared,
    side: SideSetup,
    *,
    loop: str | None = None,
    progress: Callable[[int], object] | None = None,
    perturbation: tuple[np.ndarray, np.ndarray] | None = None,
) -> Trajectory:
    """Compile the side's own MJCF and run it closed loop.

    ``loop``: ``None`` decides by :func:`native_pd_reason`; ``"python"`` forces the law into Python.
    ``perturbation``: ``(dqpos, dqvel)`` added to the starting state (a member of an ensemble).
    """
    if loop not in (None, "python"):
        raise ValueError(f"loop must be None or 'python', not {loop!r}")
    model = plant_model(side)
    Omega = side.Omega
    ref = prepared.reference
    native = loop != "python" and native_pd_reason(prepared, side, model) is None
    if native:
        make_native(model, side.gains, side.joints)
        controller: Controller = NativePDCommand(side.gains, side.n_joints, joints=side.joints)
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
        where=f"{prepared.experiment.source}: {side.label} ({side.name})",
        constant_after=constant_after,
        loop="native_pd" if native else "python",
        joints=side.joints,
        progress=progress,
        scene=side_scene(side, model),
        perturbation=perturbation,
    )


def evaluate(prepared: Prepared, trajectories: dict[str, Trajectory], wall: dict[str, float] | None = None, chaos: Chaos | None = None) -> RunResult:
    """Nondimensionalise both runs, compare them, and decide on every channel; with a chaotic ``chaos``
    (:func:`measure_chaos`), the channels before its window's end and the outcomes."""
    command = any(s.compensate for s in prepared.sides.values())
    nd = {label: nondimensionalize(trajectories[label], prepared.sides[label].refs, command=command) for label in LABELS}
    comparison = compare(nd["system1"], nd["system2"])
    judged = comparison
    if chaos is not None and chaos.floor.chaotic:
        end = chaos.floor.window_end
        cut = [{k: v[tau <= end] for k, v in d.items()} for d in nd.values() for tau in [d["tau"]]]
        judged = compare(cut[0], cut[1], scales=channel_scales(nd["system1"]))
    s1, s2 = prepared.sides["system1"], prepared.sides["system2"]
    differing = differing_groups(s1.plant, s2.plant, base=s1.nominal.base) if s1.plant is not None and s2.plant is not None else []
    verdict = decide(prepared, judged, differing, chaos)
    return RunResult(prepared, trajectories, nd, comparison, verdict, differing, wall or {}, chaos)


def wants_ensemble(prepared: Prepared, trajectories: dict[str, Trajectory]) -> bool:
    """Whether the run measures its rounding floor: ``ensemble.enabled`` true, or ``auto`` and a scene with objects."""
    enabled = prepared.experiment.ensemble.enabled
    if enabled is False:
        return False
    return trajectories["system1"].scene is not None


def measure_chaos(prepared: Prepared, trajectories: dict[str, Trajectory], progress: Callable[[int], object] | None = None) -> Chaos:
    """The rounding floor of system 1 (perturbed runs of it alone) and, when it passes a tolerance, the
    outcomes of perturbed runs of both systems compared (:mod:`~equiv_bench.experiment.outcomes`).
    ``progress`` is called with 1 after each run."""
    exp = prepared.experiment
    cfg = exp.ensemble
    s1 = prepared.sides["system1"]
    nd1 = nondimensionalize(trajectories["system1"], s1.refs)
    scales = channel_scales(nd1)
    tols = exp.channel_tolerances()
    judged = {c: tols[c] for c in VERDICT_CHANNELS if c in nd1} | {c: tols["objects"] for c in nd1 if is_object_channel(c)}
    models = {label: plant_model(s) for label, s in prepared.sides.items()}

    def member(label: str, k: int) -> dict[str, np.ndarray]:
        side = prepared.sides[label]
        seed = cfg.seed + (1 if label == "system1" else 100_001) + k
        delta = perturbation(models[label], side.refs.length, side.Omega, cfg.perturbation, seed)
        nd = nondimensionalize(simulate_side(prepared, side, perturbation=delta), side.refs)
        if progress is not None:
            progress(1)
        return nd

    runs1 = [member("system1", k) for k in range(cfg.directions)]
    floor = floor_of(nd1, runs1, judged, scales, cfg.perturbation, trajectories["system1"].touch)
    if not floor.chaotic:
        return Chaos(floor)
    runs1 += [member("system1", k) for k in range(cfg.directions, cfg.runs)]
    runs2 = [member("system2", k) for k in range(cfg.runs)]
    scene = trajectories["system1"].scene
    assert scene is not None
    first, second = [outcomes(nd, scene) for nd in runs1], [outcomes(nd, scene) for nd in runs2]
    impulse = scales.get(f"{CONTACT}arm", 1.0) * float(nd1["tau"][-1])
    out_scales = {k: scales[f"{k.split(' final ')[0]}:position"] if " final " in k and "rotation" not in k else (impulse if k.startswith("impulse") else 1.0)
                  for k in first[0]}  # fmt: skip
    return Chaos(floor, compare_outcomes(first, second, tols["objects"], cfg.alpha, out_scales, seed=cfg.seed))



#: A rough cost of one physics step with its control law (docs/benchmarks.md: 3-8 us on these models).
SECONDS_PER_STEP = 5e-6


def _human_time(seconds: float) -> str:
    for unit, size in (("years", 3.15e7), ("days", 86400.0), ("hours", 3600.0), ("minutes", 60.0)):
        if seconds >= size:
            return f"about {seconds / size:.3g} {unit}"
    return f"about {seconds:.2g} s"


#: Runs of more physics steps than this show a progress bar (on the command line).
PROGRESS_STEPS = 2_000_000


def run(exp: Experiment, *, progress: bool = False, prepared: Prepared | None = None) -> RunResult:
    """Prepare (unless ``prepared`` is given: :func:`prepare` of ``exp``), simulate both systems,
    evaluate. ``progress``: a bar on stderr for runs of more than :data:`PROGRESS_STEPS` physics steps."""
    prepared = prepared if prepared is not None else prepare(exp)
    steps = {label: round(s.duration / s.timestep) for label, s in prepared.sides.items()}
    trajectories, wall = {}, {}
    with progress_bar(sum(steps.values()), exp.name, progress and sum(steps.values()) > PROGRESS_STEPS,
                      unit="step", unit_scale=True, mininterval=1.0) as bar:  # fmt: skip
        for label in LABELS:
            start = time.perf_counter()
            trajectories[label] = simulate_side(prepared, prepared.sides[label], progress=bar.update)
            wall[label] = time.perf_counter() - start
    chaos = None
    if wants_ensemble(prepared, trajectories):
        cfg = exp.ensemble
        start = time.perf_counter()
        shown = progress and (cfg.directions + 2 * cfg.runs) * sum(steps.values()) / 2 > PROGRESS_STEPS
        with progress_bar(cfg.directions + 2 * cfg.runs, f"{exp.name}: ensemble", shown, unit="run", mininterval=1.0) as bar:
            chaos = measure_chaos(prepared, trajectories, progress=bar.update)
        wall["ensemble"] = time.perf_counter() - start
    return evaluate(prepared, trajectories, wall, chaos)
