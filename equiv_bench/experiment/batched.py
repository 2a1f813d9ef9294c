"""Many closed-loop runs at once: ``nsim`` plant models on ``mujoco.batch``, one vectorised law.

The loop of :func:`equiv_bench.experiment.simulate.simulate`, for ``nsim`` plants in lockstep:
at every sample instant (every ``sample_steps`` physics steps; zero-order hold in between) the
law is computed for every run at once (``Controller.call_batch``, in numpy) and written to the
batch's ``ctrl``; the steps between events run in MuJoCo's C loop (``Batch.step(nstep=...)``,
which is ``nstep`` calls of ``mj_step``, on ``nthread`` threads, bit-identical to one
``MjData`` per run). Rows are logged on the same steps as the per-sample loop: the state of
step ``k`` and the actuator force applied over that step (the force of the step's own forward
pass; the final row's from a forward at the final state).

Every run must share the time step (the nominal one: a sweep's plants do), so the law sees one
time ``t`` and one reference for all of them. A law that needs its plant's own ``M`` and ``C``
(the compensation of Eq. 25) gets them from the plant batch itself when the plant has no
coordinate but the actuated joints: the batch is then persistent and computes the velocity
stage at the end of each step, which its next step reuses (MuJoCo's ``mj_step1``/``mj_step2``
split), so the terms cost nothing extra.

Rows go to ``on_rows`` in blocks (a sweep reduces them to deviations as they come, so memory does
not grow with the run's length), or are kept and returned whole.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import mujoco.batch
import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.control.batch import BatchContext
from equiv_bench.errors import SimulationError
from equiv_bench.experiment.simulate import _CHECK_EVERY_STEPS
from equiv_bench.models.timestep import _BAD_WARNINGS, check_healthy, disable_autoreset, warnings_mark

#: Logged rows handed to ``on_rows`` at once.
BLOCK_ROWS = 512
_VEL = mujoco.mjtStage.mjSTAGE_VEL.value
_NONE = mujoco.mjtStage.mjSTAGE_NONE.value


@dataclass
class RowBlock:
    """Logged rows ``start .. start + len(t)`` of every run, in the systems' own SI units."""

    start: int
    t: np.ndarray  #: (rows,) s, common to every run
    q: np.ndarray  #: (rows, nsim, n) rad
    qd: np.ndarray  #: (rows, nsim, n) rad/s
    u: np.ndarray  #: (rows, nsim, n) N m, the actuator force applied over the step


@dataclass
class BatchRun:
    """What :func:`simulate_batch` returns: every row (``on_rows`` not given), or only the counts."""

    rows: int
    steps: int
    block: RowBlock | None = None  #: all rows, when they were kept


def plant_terms_free(model: mujoco.MjModel, n: int) -> bool:
    """Whether the plant batch's own velocity stage gives each run's ``M``, ``C`` at the law's state.

    True when the actuated joints are all the plant has (the law's state is the whole state)
    and the integrator is split into ``mj_step1``/``mj_step2`` (not RK4, which evaluates the
    forces at intermediate states).
    """
    return model.nq == n and model.nv == n and model.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4


def simulate_batch(
    models: Sequence[mujoco.MjModel],
    controller: Controller,
    reference: Callable[[float], Target],
    q0: np.ndarray,
    duration: float,
    *,
    sample_steps: int = 1,
    log_stride: int = 1,
    nthread: int = 1,
    where: str = "simulation",
    names: Sequence[str] | None = None,
    on_rows: Callable[[RowBlock], object] | None = None,
    block_rows: int = BLOCK_ROWS,
    constant_after: float | None = None,
) -> BatchRun:
    """Run ``duration`` seconds from rest at ``q0`` on every model at once; ``reference(t)`` gives the target.

    ``constant_after``: the law's output is the same at every sample from this time (s) on (the
    command of a native PD law once the reference holds), so it is computed once at or past it
    and then held, as in ``simulate``.

    ``names`` name the runs in errors (default ``run i``). A diverged run raises
    :class:`SimulationError` naming it, as :func:`~equiv_bench.experiment.simulate.simulate` does.
    """
    if sample_steps < 1 or log_stride < 1:
        raise ValueError(f"sample_steps and log_stride must be >= 1, got {sample_steps} and {log_stride}")
    if not controller.vectorised():
        raise ValueError(f"{type(controller).__name__} has no vectorised law (torque_batch)")
    nsim, m0, n = len(models), models[0], controller.n_joints
    h = m0.opt.timestep
    if any(m.opt.timestep != h for m in models):
        raise ValueError("every model of a batch must have the same timestep")
    for m in models:
        disable_autoreset(m)
    names = list(names) if names is not None else [f"run {i}" for i in range(nsim)]
    mark = warnings_mark()
    context = BatchContext(models, n, nthread, plant_terms_free=plant_terms_free(m0, n))
    controller.reset_batch(context)
    persistent = context.wants_plant_terms
    batch = mujoco.batch.Batch(m0, nsim, nthread, persistent)
    batch.set_models(list(models))
    context._plant_batch = batch
    if persistent:  # bound before the first call, so the first forward fills them
        batch.bind("M"), batch.bind("qfrc_bias"), batch.bind("qfrc_passive")
    qpos, qvel, ctrl, clock = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl"), batch.bind("time")
    force = batch.bind("actuator_force")
    q_view, qd_view = qpos[:, :n], qvel[:, :n]
    stage = _VEL if persistent else _NONE

    def call(fn: Callable[..., None], *args: object, **kwargs: object) -> None:
        try:
            fn(*args, **kwargs)
        except mujoco.batch.SimulationError as exc:
            i = int(exc.ids[0])
            raise SimulationError(f"{where}: {names[i]}: MuJoCo error: {batch.error(i)}") from None

    q_view[:] = q0
    call(batch.forward)
    n_steps = round(duration / h)
    n_log = n_steps // log_stride + 2
    keep = on_rows is None
    cap = n_log if keep else min(block_rows, n_log)
    buf = RowBlock(0, np.empty(cap), np.empty((cap, nsim, n)), np.empty((cap, nsim, n)), np.empty((cap, nsim, n)))
    dt = sample_steps * h

    def flush(rows: int) -> None:
        if rows and on_rows is not None:
            on_rows(RowBlock(buf.start, buf.t[:rows], buf.q[:rows], buf.qd[:rows], buf.u[:rows]))
            buf.start += rows

    j = r = k = next_sample = next_log = 0  # j: rows logged, r: rows in the buffer
    next_check = _CHECK_EVERY_STEPS
    while True:
        if k == next_sample:
            t = float(clock[0])
            ctrl[:, :n] = controller.call_batch(t, q_view, qd_view, reference(t), dt)
            next_sample += sample_steps
            if constant_after is not None and t >= constant_after:
                next_sample = n_steps + 1  # held from here to the end
        if k == next_log or k == n_steps:
            buf.t[r] = clock[0]
            buf.q[r] = q_view
            buf.qd[r] = qd_view
            if k < n_steps:
                call(batch.step, nstep=1, stage=stage)  # its forward pass computes the force at state k
            else:
                call(batch.forward)
            buf.u[r] = force[:, :n]
            j += 1
            r += 1
            if k == n_steps:
                break
            if r == cap and not keep:
                flush(r)
                r = 0
            if k >= next_check:
                _check(batch, models, names, where, mark)
                next_check = k + _CHECK_EVERY_STEPS
            next_log += log_stride
            k += 1
        else:
            stop = min(next_sample, next_log, n_steps)
            call(batch.step, nstep=stop - k, stage=stage)
            k = stop
    _check(batch, models, names, where, mark)
    if keep:
        return BatchRun(j, n_steps, RowBlock(0, buf.t[:j], buf.q[:j], buf.qd[:j], buf.u[:j]))
    flush(r)
    return BatchRun(j, n_steps)


def _check(batch: mujoco.batch.Batch, models: Sequence[mujoco.MjModel], names: Sequence[str], where: str, mark: int) -> None:
    """:func:`check_healthy` for the first run that warned of divergence or left the finite states."""
    bad = np.zeros(batch.nsim, dtype=bool)
    for w in _BAD_WARNINGS:
        bad |= batch.warning[:, int(w), 1] > 0
    bad |= ~np.isfinite(batch.bind("qpos")).all(axis=1) | ~np.isfinite(batch.bind("qvel")).all(axis=1)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    data = batch.get_data(i)
    for w in _BAD_WARNINGS:
        data.warning[int(w)].number = int(batch.warning[i, int(w), 1])
    check_healthy(models[i], data, f"{where}: {names[i]}", mark)
