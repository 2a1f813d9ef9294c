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
time ``t`` and one reference for all of them. The runs' models are loaded into the batch as
per-simulation fields where possible (:func:`~equiv_bench.control.batch.load_models`).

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
from equiv_bench.control.batch import BatchContext, load_models
from equiv_bench.errors import SimulationError
from equiv_bench.experiment.simulate import _CHECK_EVERY_STEPS
from equiv_bench.models.timestep import _BAD_WARNINGS, check_healthy, disable_autoreset, warnings_mark

#: Logged rows handed to ``on_rows`` at once.
BLOCK_ROWS = 512
#: Most memory a span's rollout records into (every substep's state and force, for every run).
_SPAN_BYTES = 64 * 2**20
_TIME = int(mujoco.mjtState.mjSTATE_TIME)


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
    models: str  #: how the batch holds the runs' models (:func:`~equiv_bench.control.batch.load_models`)
    block: RowBlock | None = None  #: all rows, when they were kept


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
    batch = mujoco.batch.Batch(m0, nsim, nthread)
    loaded = load_models(batch, models)
    controller.reset_batch(BatchContext(models, n, nthread))
    qpos, qvel, ctrl, clock = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl"), batch.bind("time")
    force = batch.bind("actuator_force")
    q_view, qd_view = qpos[:, :n], qvel[:, :n]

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
    cap = n_log if keep else max(min(block_rows, n_log), 1)
    buf = RowBlock(0, np.empty(cap), np.empty((cap, nsim, n)), np.empty((cap, nsim, n)), np.empty((cap, nsim, n)))
    dt = sample_steps * h
    r = 0  # rows in the buffer

    def flush() -> None:
        nonlocal r
        if r and on_rows is not None:
            on_rows(RowBlock(buf.start, buf.t[:r], buf.q[:r], buf.qd[:r], buf.u[:r]))
            buf.start += r
            r = 0

    def add(t: np.ndarray, q: np.ndarray, qd: np.ndarray, u: np.ndarray) -> None:
        """Rows ``(c,)``, ``(c, nsim, n)``..., through the buffer."""
        nonlocal r
        done = 0
        while done < len(t):
            if r == cap:
                flush()
            c = min(cap - r, len(t) - done)
            buf.t[r : r + c], buf.q[r : r + c], buf.qd[r : r + c], buf.u[r : r + c] = (
                t[done : done + c], q[done : done + c], qd[done : done + c], u[done : done + c],
            )  # fmt: skip
            r += c
            done += c

    # A span runs to the next sample instant in one call; its rows come from the rollout's records
    # (the state after each substep, the force of each substep's forward pass).
    span_max = max(1, _SPAN_BYTES // (8 * nsim * (m0.nq + m0.nv + m0.nu + 1)))
    records: dict[int, dict[str | int, np.ndarray]] = {}
    warned = 0
    k = next_sample = 0
    next_check = _CHECK_EVERY_STEPS
    while True:
        if k == next_sample:
            t = float(clock[0])
            ctrl[:, :n] = controller.call_batch(t, q_view, qd_view, reference(t), dt)
            next_sample += sample_steps
            if constant_after is not None and t >= constant_after:
                next_sample = n_steps + 1  # held from here to the end
        if k == n_steps:  # the final row: the force of a forward at the final state
            t_k, q_k, qd_k = clock[:1].copy(), q_view[None].copy(), qd_view[None].copy()
            call(batch.forward)
            add(t_k, q_k, qd_k, force[None, :, :n])
            break
        stop = min(next_sample, n_steps, k + span_max)
        first = -(-k // log_stride) * log_stride  # the first logged step at or after k
        if first >= stop:  # no row in the span
            call(batch.step, nstep=stop - k)
        elif stop == k + 1:  # one step, whose row is k
            t_k, q_k, qd_k = clock[:1].copy(), q_view[None].copy(), qd_view[None].copy()
            call(batch.step, nstep=1)  # its forward pass computes the force at state k
            add(t_k, q_k, qd_k, force[None, :, :n])
        else:
            m = stop - k
            rows = np.arange(first, stop, log_stride) - k  # offsets of the span's rows
            now = (clock[:1].copy(), q_view[None].copy(), qd_view[None].copy()) if rows[0] == 0 else None
            rec = records.get(m)
            if rec is None:
                rec = records[m] = {
                    _TIME: np.empty((nsim, m, 1)), "qpos": np.empty((nsim, m, m0.nq)),
                    "qvel": np.empty((nsim, m, m0.nv)), "actuator_force": np.empty((nsim, m, m0.nu)),
                }  # fmt: skip
            call(batch.rollout, m, record=tuple(rec), out=rec)
            warned = _check_rollout(batch, models, names, where, mark, warned)
            later = rows[rows > 0] - 1  # rows after k: the state after substep (row - 1)
            t_r = rec[_TIME][0, later, 0]
            q_r = rec["qpos"][:, later, :n].transpose(1, 0, 2)
            qd_r = rec["qvel"][:, later, :n].transpose(1, 0, 2)
            if now is not None:
                t_r, q_r, qd_r = np.concatenate([now[0], t_r]), np.concatenate([now[1], q_r]), np.concatenate([now[2], qd_r])
            add(t_r, q_r, qd_r, rec["actuator_force"][:, rows, :n].transpose(1, 0, 2))
        k = stop
        if k >= next_check:
            _check(batch, models, names, where, mark)
            next_check = k + _CHECK_EVERY_STEPS
    _check(batch, models, names, where, mark)
    rows_logged = buf.start + r
    if keep:
        return BatchRun(rows_logged, n_steps, loaded, RowBlock(0, buf.t[:r], buf.q[:r], buf.qd[:r], buf.u[:r]))
    flush()
    return BatchRun(rows_logged, n_steps, loaded)


def _check_rollout(
    batch: mujoco.batch.Batch, models: Sequence[mujoco.MjModel], names: Sequence[str], where: str, mark: int, before: int
) -> int:
    """After a rollout: a run that warned stopped stepping there (``Batch.rollout``), unlike the per-sample loop; say so."""
    total = int(batch.warning[:, :, 1].sum())
    if total == before:
        return total
    _check(batch, models, names, where, mark)  # a divergence: its own message
    i = int(np.argmax(batch.warning[:, :, 1].sum(axis=1) > 0))
    kinds = [mujoco.mjtWarning(w).name for w in range(batch.warning.shape[1]) if batch.warning[i, w, 1] > 0]
    raise SimulationError(f"{where}: {names[i]}: MuJoCo warned ({', '.join(kinds)}); a batched run stops at a warning, so it cannot go on")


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
