"""The runs of sweeps and sensitivity analyses: many as-built plants of one system, each closed loop.

How a run is computed depends on the experiment only (never on the executor, nor on how the
runs are cut into chunks), by :func:`run_path`:

* **native PD**: a plain PD law applied every step runs as MuJoCo actuators
  (:mod:`equiv_bench.control.native_pd`, as ``run`` runs it); a chunk's plants step together on
  ``mujoco.batch``, Python writing only the command while the reference moves.
* **batch**: any law with a vectorised form (``Controller.torque_batch``: PD, PID, sliding mode,
  each with a zero-order hold, and the compensation of Eq. 25 around any of them) computes its
  torque for the whole chunk at once in numpy, between ``mujoco.batch`` steps
  (:func:`equiv_bench.experiment.batched.simulate_batch`).
* **python loop**: anything else (a law of your own without ``torque_batch``, or
  ``simulation.loop: python``), :func:`equiv_bench.experiment.runner.simulate_side` per run.

All three reproduce the per-sample Python loop to rounding (tested for every shipped law).
A run returns either its nondimensional trajectory (sensitivity) or its deviation from the
other system on every channel (:mod:`equiv_bench.tolerances.metric`; sweeps), which batched
runs measure block by block as their rows are logged.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import mujoco
import numpy as np

from equiv_bench import signals
from equiv_bench.control.native_pd import NativePDCommand, make_native
from equiv_bench.errors import InputError
from equiv_bench.experiment.batched import RowBlock, simulate_batch
from equiv_bench.experiment.compare import nondimensionalize
from equiv_bench.experiment.runner import (
    LABELS,
    Prepared,
    SideSetup,
    apply_integrator,
    apply_solver,
    make_controller,
    native_pd_reason,
    simulate_side,
)
from equiv_bench.experiment.sources import ModelPlant
from equiv_bench.models import build_spec, build_xml
from equiv_bench.models.timestep import disable_autoreset
from equiv_bench.similitude.system import System
from equiv_bench.tolerances.executors import ExecutorPlan, SerialExecutor
from equiv_bench.tolerances.metric import CHANNELS, DeviationMeter, deviation, nondimensional_rows

NATIVE = "native PD (mujoco.batch)"
BATCH = "batch (mujoco.batch, vectorised law)"
LOOP = "python loop (runner.simulate_side)"
PATHS: tuple[str, ...] = (NATIVE, BATCH, LOOP)
#: What a run simulates: a system's as-built plant, or an MJCF side's (:class:`~equiv_bench.experiment.sources.ModelPlant`).
Plant = System | ModelPlant


# ================================================================== which path
def batch_reason(prepared: Prepared) -> str | None:
    """Why the experiment's law cannot run on a batch, or ``None``."""
    exp = prepared.experiment
    if exp.simulation.loop != "auto":
        return f"simulation.loop is {exp.simulation.loop}"
    if not prepared.controller_cls.vectorised():
        return f"controller {exp.controller.kind} has no vectorised law (torque_batch)"
    return None


def run_path(prepared: Prepared, label: str, fields: Sequence[str] = ()) -> str:
    """The path of every run of ``label`` (decided by the experiment alone): :data:`NATIVE`, :data:`BATCH` or :data:`LOOP`.

    ``fields``: the MJCF fields the runs change (addresses). The native path turns the controlled
    joints' motors into the PD law, so runs that change an actuator (its gear, gain, ...) take
    the batch path, where the law acts through the actuator as built.
    """
    side = prepared.sides[label]
    actuators = side.model is not None and any(f.startswith("actuator.") for f in fields)
    if not actuators and native_pd_reason(prepared, side) is None:
        return NATIVE
    return BATCH if batch_reason(prepared) is None else LOOP


# ================================================================== what travels to a worker
@dataclass(frozen=True)
class RunContext:
    """What every run of one system shares (pickled to the workers with each chunk)."""

    prepared: Prepared
    label: str
    path: str  #: one of :data:`PATHS` (see :func:`run_path`)
    reference: dict[str, np.ndarray] | None = None
    """The other system's nondimensional ``tau`` and channels: runs return their deviation from it. ``None``: runs return their trajectory."""

    @property
    def side(self) -> SideSetup:
        return self.prepared.sides[self.label]

    @property
    def threaded(self) -> bool:
        """Whether a chunk's runs step together on threads of one process (``mujoco.batch``)."""
        return self.path != LOOP


@dataclass(frozen=True)
class Chunk:
    context: RunContext
    plants: tuple[Plant, ...]
    threads: int = 1  #: threads of the chunk's batch (native and batch paths)
    first: int = 0  #: the run number of the chunk's first plant (for error messages)


@dataclass(frozen=True)
class RunOutput:
    """One run: its nondimensional trajectory, or its deviation from the other system."""

    q: np.ndarray | None = None  #: ``(N, n)`` q_hat on the nominal tau grid
    tau: np.ndarray | None = None  #: ``(N,)`` that grid
    deviation: float | None = None  #: :func:`~equiv_bench.tolerances.metric.deviation` of the channels below
    per_joint: tuple[float, ...] = ()  #: max over tau of |q_hat - q_hat_other|, per joint
    channels: dict[str, tuple[float, ...]] = field(default_factory=dict)  #: the same for every channel of CHANNELS logged
    scales: dict[str, float] = field(default_factory=dict)  #: each channel's scale, as compare() takes it (system 1's)
    trajectory: dict[str, np.ndarray] | None = None  #: every nondimensional channel (with ``q`` and ``tau``)


# ================================================================== building a chunk's runs
def own_plant(side: SideSetup) -> Plant:
    """The side's own as-built plant, as a run takes it (a system, or the MJCF side's model)."""
    if side.plant is not None:
        return side.plant
    return ModelPlant(side.name, side.xml)  # type: ignore[union-attr]


def _is_own(side: SideSetup, plant: Plant) -> bool:
    if isinstance(plant, ModelPlant):
        return not plant.values and plant.xml == side.xml
    return plant is side.plant


def side_for(context: RunContext, plant: Plant) -> SideSetup:
    """The context's side with ``plant`` as built: nominal step, grid, gains and design model."""
    side = context.side
    if _is_own(side, plant):
        return side
    compensate = context.prepared.experiment.controller.compensation
    if isinstance(plant, ModelPlant):
        return replace(side, xml=plant.xml, model=replace(side.model, xml=plant.xml, name=plant.name), compensate=compensate)  # type: ignore[type-var]
    return replace(side, plant=plant, xml=build_xml(plant), compensate=compensate)


def compensates(context: RunContext, plant: Plant) -> bool:
    """Whether ``plant``'s run wraps the law in Eq. 25 (as :func:`side_for` decides, without its MJCF)."""
    side = context.side
    return side.compensate if _is_own(side, plant) else context.prepared.experiment.controller.compensation


def batch_model(side: SideSetup, plant: Plant) -> mujoco.MjModel:
    """``plant`` compiled (a system from its MjSpec, equal to its MJCF, tested; an MJCF variant from its
    MJCF) with the side's step, integrator and solver settings."""
    if isinstance(plant, ModelPlant):
        try:
            model = mujoco.MjModel.from_xml_string(plant.xml)
        except ValueError as exc:
            drawn = ", ".join(f"{k} = {v!r}" for k, v in plant.values)
            raise InputError(
                "<tolerances>", f"{side.label} ({plant.name})", drawn, f"values MuJoCo compiles ({' '.join(str(exc).split())[:160]})"
            ) from None
    else:
        model = build_spec(plant).compile()
    model.opt.timestep = side.timestep
    apply_integrator(model, side.integrator)
    apply_solver(model, side)
    disable_autoreset(model)
    return model


def native_pd_model(side: SideSetup, plant: Plant) -> mujoco.MjModel:
    """The model of ``plant`` with its motors turned into the PD law of ``side.gains``."""
    model = batch_model(side, plant)
    make_native(model, side.gains, side.joints)
    return model


def log_steps(n_steps: int, stride: int) -> np.ndarray:
    """The steps the loops log: every ``stride``-th, and the last."""
    ks = np.arange(0, n_steps + 1, stride)
    return ks if ks[-1] == n_steps else np.append(ks, n_steps)


def tau_grid(side: SideSetup) -> np.ndarray:
    """The logged tau of every run of ``side``: ``Omega`` times MuJoCo's time, ``h`` added once per step."""
    n_steps = round(side.duration / side.timestep)
    t = np.concatenate([[0.0], np.cumsum(np.full(n_steps, side.timestep))])  # sequential sums, as d.time += h
    return t[log_steps(n_steps, side.log_stride)] * side.Omega


# ================================================================== running a chunk
def _outputs_of(meter: DeviationMeter) -> list[RunOutput]:
    errors, scales = meter.errors(), meter.scales()
    out = []
    for i in range(len(errors["q"])):
        channels = {c: tuple(float(x) for x in errors[c][i]) for c in errors}
        scale = {c: float(v[i]) for c, v in scales.items()}
        out.append(RunOutput(deviation=float(deviation({c: errors[c][i] for c in errors})), per_joint=channels["q"], channels=channels, scales=scale))
    return out


def _logged(nd: dict[str, np.ndarray]) -> list[str]:
    """The channels of :data:`CHANNELS` a nondimensional trajectory has."""
    return [c for c in CHANNELS if c in nd]


def _trajectory_outputs(nd: dict[str, np.ndarray]) -> list[RunOutput]:
    """Runs of a batch (channels ``(rows, nsim, n)``) as trajectories."""
    nsim = nd["q"].shape[1]
    out = []
    for i in range(nsim):
        traj = {"tau": nd["tau"]} | {c: np.ascontiguousarray(nd[c][:, i]) for c in _logged(nd)}
        out.append(RunOutput(q=traj["q"], tau=traj["tau"], trajectory=traj))
    return out


def _batch_group(
    context: RunContext, plants: Sequence[Plant], threads: int, first: int, progress: Callable[[float], object] | None
) -> list[RunOutput]:
    """One batch: ``plants`` (runs ``first ..``) that share whether they compensate."""
    prepared, side = context.prepared, context.side
    refs = side.refs
    reference = prepared.reference
    if context.path == NATIVE:
        models = [native_pd_model(side, p) for p in plants]
        controller: Any = NativePDCommand(side.gains, side.n_joints, joints=side.joints)
        constant_after = max(reference.move_tau, 0.0) / side.Omega * (1 + 1e-12)
    else:
        models = [batch_model(side, p) for p in plants]
        controller = make_controller(prepared, replace(side, compensate=compensates(context, plants[0])))
        constant_after = None
    grid = tau_grid(side)
    meter = DeviationMeter(context.reference, context.label, grid, len(plants)) if context.reference is not None else None

    def on_rows(block: RowBlock) -> None:
        rows = nondimensional_rows(block.t, block.channels(), refs)
        meter.add(rows, final=block.start + len(block.t) == len(grid))  # type: ignore[union-attr]
        if progress is not None:
            progress(len(plants) * len(block.t) / len(grid))

    run = simulate_batch(
        models,
        controller,
        lambda t: reference.target(t, side.Omega),
        reference.start,
        side.duration,
        sample_steps=side.sample_steps,
        log_stride=side.log_stride,
        nthread=threads,
        where=f"{prepared.experiment.source}: {side.label}",
        names=[f"run {first + i} ({p.name})" for i, p in enumerate(plants)],
        on_rows=on_rows if meter is not None else None,
        constant_after=constant_after,
        joints=side.joints,
    )
    if meter is not None:
        return _outputs_of(meter)
    block = run.block
    assert block is not None
    if progress is not None:
        progress(len(plants))
    return _trajectory_outputs(nondimensional_rows(block.t, block.channels(), refs))


def _batch_runs(chunk: Chunk, progress: Callable[[float], object] | None) -> list[RunOutput]:
    """The chunk's plants on ``mujoco.batch``, grouped (in order) by whether they compensate."""
    ctx = chunk.context
    out: list[RunOutput] = []
    start = 0
    plants = chunk.plants
    while start < len(plants):
        flag = compensates(ctx, plants[start])
        stop = start + 1
        while stop < len(plants) and compensates(ctx, plants[stop]) == flag:
            stop += 1
        out.extend(_batch_group(ctx, plants[start:stop], chunk.threads, chunk.first + start, progress))
        start = stop
    return out


def _loop_runs(chunk: Chunk, progress: Callable[[float], object] | None) -> list[RunOutput]:
    ctx = chunk.context
    refs = ctx.side.refs
    out = []
    for plant in chunk.plants:
        nd = nondimensionalize(simulate_side(ctx.prepared, side_for(ctx, plant), loop="python"), refs)
        traj = {"tau": nd["tau"]} | {c: nd[c] for c in _logged(nd)}
        if ctx.reference is None:
            out.append(RunOutput(q=traj["q"], tau=traj["tau"], trajectory=traj))
        else:
            meter = DeviationMeter(ctx.reference, ctx.label, traj["tau"], 1)
            meter.add({"tau": traj["tau"]} | {c: traj[c][:, None] for c in _logged(traj)}, final=True)
            out.extend(_outputs_of(meter))
        if progress is not None:
            progress(1)
    return out


def run_chunk(chunk: Chunk, progress: Callable[[float], object] | None = None) -> list[RunOutput]:
    """Run every plant of the chunk closed loop (in a worker): its trajectory, or its deviation from the reference.

    ``progress(runs)`` is told the (fractional) runs done as they advance, in this process.
    """
    if chunk.context.path == LOOP:
        return _loop_runs(chunk, progress)
    return _batch_runs(chunk, progress)


def run_plants(
    context: RunContext,
    plants: Sequence[Plant],
    plan: ExecutorPlan,
    *,
    progress: Callable[[float], object] | None = None,
) -> list[RunOutput]:
    """Run ``plants`` on the executor in chunks (``executor.map``: results in the order given)."""
    chunks, start = [], 0
    for size in plan.chunk_sizes(len(plants), threaded=context.threaded):
        chunks.append(Chunk(context, tuple(plants[start : start + size]), plan.threads_per_chunk, start))
        start += size
    out: list[RunOutput] = []
    if isinstance(plan.executor, SerialExecutor):  # in this process: progress within each chunk
        for chunk in chunks:
            out.extend(run_chunk(chunk, progress))
        return out
    # every chunk submitted (and the pool's workers started from its server) whole: a signal in the middle of a
    # worker's start cut the server's hand-over short, and the server printed its EOFError traceback
    with signals.held():
        results = plan.executor.map(run_chunk, chunks)
    for chunk, result in zip(chunks, results, strict=True):
        out.extend(result)
        if progress is not None:
            progress(len(chunk.plants))
    return out


def reference_of(prepared: Prepared, label: str) -> dict[str, np.ndarray]:
    """The other system's nondimensional ``tau`` and the :data:`CHANNELS` it logs, as the experiment builds it (one Python-loop run)."""
    other = next(k for k in LABELS if k != label)
    side = prepared.sides[other]
    nd = nondimensionalize(simulate_side(prepared, side), side.refs)
    return {"tau": nd["tau"]} | {c: nd[c] for c in _logged(nd)}
