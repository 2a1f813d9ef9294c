"""Many closed-loop runs at once: ``nsim`` plant models on ``mujoco.batch``, one vectorised law.

The loop of :func:`equiv_bench.experiment.simulate.simulate`, for ``nsim`` plants in lockstep:
at every sample instant (every ``sample_steps`` physics steps; zero-order hold in between) the
law is computed for every run at once (``Controller.call_batch``, in numpy) and written to the
batch's ``ctrl``; the steps between events run in MuJoCo's C loop (``Batch.step(nstep=...)``,
which is ``nstep`` calls of ``mj_step``, on ``nthread`` threads, bit-identical to one
``MjData`` per run). Rows are logged on the same steps as the per-sample loop: the state of
step ``k`` and the actuator force applied over that step (the force of the step's own forward
pass, ``qfrc_actuator`` at the controlled dofs, as the per-sample loop logs it; the final row's
from a forward at the final state).

Every run must share the time step (the nominal one: a sweep's plants do), so the law sees one
time ``t`` and one reference for all of them. The runs' models are loaded into the batch as
per-simulation fields where possible (:func:`~equiv_bench.control.batch.load_models`).

A model with a ``tip`` site and a ``hub`` body (the flexible link) also logs the tip
deflection of every row, as the per-sample loop does: the tip minus the rigid link's tip, in the
hub frame, ``R_hub^T (x_tip - x_hub) - local`` with each run's own ``local`` (the tip at rest),
from the kinematics of the row's state (the positions of the step's forward pass, as the force).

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
from equiv_bench.control.joints import JointMap
from equiv_bench.errors import SimulationError
from equiv_bench.experiment.simulate import CHECK_EVERY_STEPS, rigid_tip_local
from equiv_bench.models.timestep import BAD_WARNINGS, check_healthy, disable_autoreset, warnings_mark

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
    deflection: np.ndarray | None = None  #: (rows, nsim, 3) m, the tip deflection in the hub frame (models with a tip and a hub)

    def channels(self) -> dict[str, np.ndarray]:
        """The logged channels by the names ``run`` compares: ``q``, ``qd``, ``torque`` (and ``deflection``)."""
        out = {"q": self.q, "qd": self.qd, "torque": self.u}
        return out if self.deflection is None else out | {"deflection": self.deflection}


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
    joints: JointMap | None = None,
) -> BatchRun:
    """Run ``duration`` seconds from rest at ``q0`` on every model at once; ``reference(t)`` gives the target.

    ``constant_after``: the law's output is the same at every sample from this time (s) on (the
    command of a native PD law once the reference holds), so it is computed once at or past it
    and then held, as in ``simulate``.

    ``names`` name the runs in errors (default ``run i``). A diverged run raises
    :class:`SimulationError` naming it, as :func:`~equiv_bench.experiment.simulate.simulate` does.
    ``joints``: the controlled joints and their actuators (default: the controller's); the logged
    torque is the generalised actuator force on each (``qfrc_actuator``), as ``simulate`` logs it.
    """
    if sample_steps < 1 or log_stride < 1:
        raise ValueError(f"sample_steps and log_stride must be >= 1, got {sample_steps} and {log_stride}")
    if not controller.vectorised():
        raise ValueError(f"{type(controller).__name__} has no vectorised law (torque_batch)")
    nsim, m0, n = len(models), models[0], controller.n_joints
    jm = joints if joints is not None else controller.joints
    qi, di, ci = jm.qpos_index, jm.dof_index, jm.ctrl_index
    h = m0.opt.timestep
    if any(m.opt.timestep != h for m in models):
        raise ValueError("every model of a batch must have the same timestep")
    for m in models:
        disable_autoreset(m)
    names = list(names) if names is not None else [f"run {i}" for i in range(nsim)]
    mark = warnings_mark()
    batch = mujoco.batch.Batch(m0, nsim, nthread)
    loaded = load_models(batch, models)
    controller.reset_batch(BatchContext(models, n, nthread, jm))
    qpos, qvel, ctrl, clock = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl"), batch.bind("time")
    force = batch.bind("qfrc_actuator")
    views = isinstance(qi, slice) and isinstance(di, slice)  # the generated models: 0 .. n-1

    def q_now() -> np.ndarray:
        return qpos[:, qi]

    def qd_now() -> np.ndarray:
        return qvel[:, di]

    q_view, qd_view = (qpos[:, qi], qvel[:, di]) if views else (None, None)
    tips = [rigid_tip_local(m) for m in models]
    tip = tips[0] if all(t is not None and t[1] >= 0 for t in tips) else None
    if tip is not None:
        site, hub = tip[0], tip[1]
        local = np.stack([t[2] for t in tips])  # type: ignore[index]  # (nsim, 3): each run's rigid tip
        site_x, hub_x, hub_R = batch.bind("site_xpos"), batch.bind("xpos"), batch.bind("xmat")

    def bent(tip_x: np.ndarray, x: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Deflections ``(c, nsim, 3)`` from the tip's and hub's positions ``(c, nsim, 3)`` and the hub's frame ``(c, nsim, 9)``."""
        R_T = R.reshape(*R.shape[:-1], 3, 3).swapaxes(-1, -2)
        return np.matmul(R_T, (tip_x - x)[..., None])[..., 0] - local

    def now_bent() -> np.ndarray | None:
        """The deflection ``(1, nsim, 3)`` of the batch's current kinematics."""
        return None if tip is None else bent(site_x[None, :, site], hub_x[None, :, hub], hub_R[None, :, hub])

    def call(fn: Callable[..., None], *args: object, **kwargs: object) -> None:
        try:
            fn(*args, **kwargs)
        except mujoco.batch.SimulationError as exc:
            i = int(exc.ids[0])
            raise SimulationError(f"{where}: {names[i]}: MuJoCo error: {batch.error(i)}") from None

    qpos[:, qi] = q0
    call(batch.forward)
    n_steps = round(duration / h)
    n_log = n_steps // log_stride + 2
    keep = on_rows is None
    cap = n_log if keep else max(min(block_rows, n_log), 1)
    buf = RowBlock(0, np.empty(cap), np.empty((cap, nsim, n)), np.empty((cap, nsim, n)), np.empty((cap, nsim, n)))
    if tip is not None:
        buf.deflection = np.empty((cap, nsim, 3))
    dt = sample_steps * h
    r = 0  # rows in the buffer

    def flush() -> None:
        nonlocal r
        if r and on_rows is not None:
            on_rows(_head(buf, r))
            buf.start += r
            r = 0

    def add(t: np.ndarray, q: np.ndarray, qd: np.ndarray, u: np.ndarray, deflection: np.ndarray | None) -> None:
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
            if buf.deflection is not None:
                buf.deflection[r : r + c] = deflection[done : done + c]  # type: ignore[index]
            r += c
            done += c

    # A span runs to the next sample instant in one call; its rows come from the rollout's records
    # (the state after each substep, the force of each substep's forward pass).
    per_substep = m0.nq + 2 * m0.nv + 1 + (3 * m0.nsite + 12 * m0.nbody if tip is not None else 0)
    span_max = max(1, _SPAN_BYTES // (8 * nsim * per_substep))
    records: dict[int, dict[str | int, np.ndarray]] = {}
    warned = 0
    k = next_sample = 0
    next_check = CHECK_EVERY_STEPS
    while True:
        if k == next_sample:
            t = float(clock[0])
            q_k, qd_k = (q_view, qd_view) if views else (q_now(), qd_now())
            ctrl[:, ci] = controller.call_batch(t, q_k, qd_k, reference(t), dt)
            next_sample += sample_steps
            if constant_after is not None and t >= constant_after:
                next_sample = n_steps + 1  # held from here to the end
        if k == n_steps:  # the final row: the force of a forward at the final state
            t_k, q_k, qd_k = clock[:1].copy(), q_now()[None].copy(), qd_now()[None].copy()
            call(batch.forward)
            add(t_k, q_k, qd_k, force[None][..., di], now_bent())
            break
        stop = min(next_sample, n_steps, k + span_max)
        first = -(-k // log_stride) * log_stride  # the first logged step at or after k
        if first >= stop:  # no row in the span
            call(batch.step, nstep=stop - k)
        elif stop == k + 1:  # one step, whose row is k
            t_k, q_k, qd_k = clock[:1].copy(), q_now()[None].copy(), qd_now()[None].copy()
            call(batch.step, nstep=1)  # its forward pass computes the force (and the positions) at state k
            add(t_k, q_k, qd_k, force[None][..., di], now_bent())
        else:
            m = stop - k
            rows = np.arange(first, stop, log_stride) - k  # offsets of the span's rows
            now = (clock[:1].copy(), q_now()[None].copy(), qd_now()[None].copy()) if rows[0] == 0 else None
            rec = records.get(m)
            if rec is None:
                rec = records[m] = {
                    _TIME: np.empty((nsim, m, 1)), "qpos": np.empty((nsim, m, m0.nq)),
                    "qvel": np.empty((nsim, m, m0.nv)), "qfrc_actuator": np.empty((nsim, m, m0.nv)),
                }  # fmt: skip
                if tip is not None:  # the positions of each substep's forward pass: its state's kinematics
                    rec |= {"site_xpos": np.empty((nsim, m, m0.nsite, 3)), "xpos": np.empty((nsim, m, m0.nbody, 3)), "xmat": np.empty((nsim, m, m0.nbody, 9))}
            call(batch.rollout, m, record=tuple(rec), out=rec)
            warned = _check_rollout(batch, models, names, where, mark, warned)
            later = rows[rows > 0] - 1  # rows after k: the state after substep (row - 1)
            t_r = rec[_TIME][0, later, 0]
            q_r = rec["qpos"][:, later][..., qi].transpose(1, 0, 2)
            qd_r = rec["qvel"][:, later][..., di].transpose(1, 0, 2)
            if now is not None:
                t_r, q_r, qd_r = np.concatenate([now[0], t_r]), np.concatenate([now[1], q_r]), np.concatenate([now[2], qd_r])
            deflection = None
            if tip is not None:
                deflection = bent(
                    rec["site_xpos"][:, rows, site].transpose(1, 0, 2),
                    rec["xpos"][:, rows, hub].transpose(1, 0, 2),
                    rec["xmat"][:, rows, hub].transpose(1, 0, 2),
                )
            add(t_r, q_r, qd_r, rec["qfrc_actuator"][:, rows][..., di].transpose(1, 0, 2), deflection)
        k = stop
        if k >= next_check:
            _check(batch, models, names, where, mark)
            next_check = k + CHECK_EVERY_STEPS
    _check(batch, models, names, where, mark)
    rows_logged = buf.start + r
    if keep:
        return BatchRun(rows_logged, n_steps, loaded, _head(buf, r))
    flush()
    return BatchRun(rows_logged, n_steps, loaded)


def _head(buf: RowBlock, rows: int) -> RowBlock:
    """The buffer's first ``rows`` rows (views)."""
    bent = None if buf.deflection is None else buf.deflection[:rows]
    return RowBlock(buf.start, buf.t[:rows], buf.q[:rows], buf.qd[:rows], buf.u[:rows], bent)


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
    for w in BAD_WARNINGS:
        bad |= batch.warning[:, int(w), 1] > 0
    bad |= ~np.isfinite(batch.bind("qpos")).all(axis=1) | ~np.isfinite(batch.bind("qvel")).all(axis=1)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    data = batch.get_data(i)
    for w in BAD_WARNINGS:
        data.warning[int(w)].number = int(batch.warning[i, int(w), 1])
    check_healthy(models[i], data, f"{where}: {names[i]}", mark)
