"""One closed-loop MuJoCo run of one system: the plant model, a controller, a reference.

The loop is the plain MuJoCo loop: at every sample instant (every ``sample_steps`` physics
steps; zero-order hold in between) the controller reads ``q, qd`` and writes ``ctrl``;
states are logged every ``log_stride`` steps. MuJoCo's silent auto-reset is switched off, and
a diverged run raises :class:`SimulationError` (:func:`check_healthy`).

A controller whose output depends on time only from some instant on (the command of a PD law
run as MuJoCo actuators, :mod:`equiv_bench.control.native_pd`, once the reference holds)
is called no more after that instant (``constant_after``): the steps between logged rows
then run entirely in MuJoCo's C loop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.control.joints import JointMap
from equiv_bench.errors import SimulationError
from equiv_bench.experiment.objects import Scene, contact_forces
from equiv_bench.models.timestep import check_healthy, disable_autoreset, stepped_with, warnings_mark

#: Physics steps between divergence checks inside the loop, made at logged rows (a diverged run stops early).
CHECK_EVERY_STEPS = 2000


@dataclass
class Trajectory:
    """Logged signals of one run, in the system's own SI units."""

    t: np.ndarray  #: (N,) s
    q: np.ndarray  #: (N, n) rad
    qd: np.ndarray  #: (N, n) rad/s
    u: np.ndarray  #: (N, n) N m, the actuator torque applied over the step
    tip: np.ndarray | None = None  #: (N, 3) m, tip site position
    deflection: np.ndarray | None = None  #: (N, 3) m, tip minus a rigid link's tip, in the hub frame (axial, horizontal, vertical)
    qpos: np.ndarray | None = None  #: (N, nq) the whole configuration (for rendering)
    extra: dict[str, np.ndarray] = field(default_factory=dict)  #: the controller's logged signals
    qvel: np.ndarray | None = None  #: (N, nv) every velocity (a scene with uncontrolled joints)
    contact: np.ndarray | None = None  #: (N, objects + 1, 3) N, net contact force on each object and on the arm (world frame)
    touch: np.ndarray | None = None  #: (N, objects) whether the arm touches each object
    scene: Scene | None = None  #: the uncontrolled joints (what the channels of ``qvel`` and ``contact`` are)
    timestep: float = 0.0
    sample_steps: int = 1
    steps: int = 0
    loop: str = "python"  #: ``python`` (the law in Python at every sample) or ``native_pd`` (the law in MuJoCo's actuators)
    integrator: str = ""  #: what MuJoCo stepped with, e.g. ``Euler`` or ``Euler (damping explicit)``


def rigid_tip_local(model: mujoco.MjModel) -> tuple[int, int, np.ndarray] | None:
    """(tip site id, hub body id, tip in the hub frame at rest) when the model has both."""
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
    hub = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hub")
    if site < 0:
        return None
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    if hub < 0:
        return site, -1, np.zeros(3)
    local = d.xmat[hub].reshape(3, 3).T @ (d.site_xpos[site] - d.xpos[hub])
    return site, hub, local


def check_output(label: str, u: object, n: int, t: float, where: str) -> None:
    """A controller's output must be ``n`` finite numbers: one line naming the controller otherwise."""
    try:
        arr = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise SimulationError(f"{where}: controller {label} returned {str(u)[:80]!r} at t = {t:.6g} s; expected {n} numbers") from None
    if arr.shape != (n,):
        raise SimulationError(f"{where}: controller {label} returned {arr.size} values (shape {arr.shape}) at t = {t:.6g} s; expected {n}, one per joint")
    if not np.isfinite(arr).all():
        raise SimulationError(f"{where}: controller {label} returned {np.array2string(arr, precision=4)} at t = {t:.6g} s; expected finite values")


def check_controls(label: str, data: mujoco.MjData, where: str) -> None:
    """MuJoCo replaces a non-finite control by zero and only counts a warning: make it an error naming the controller."""
    bad = data.warning[mujoco.mjtWarning.mjWARN_BADCTRL]
    if bad.number > 0:
        raise SimulationError(
            f"{where}: controller {label} returned a non-finite control (actuator {bad.lastinfo}) by t = {data.time:.6g} s; "
            "MuJoCo would have applied zero instead"
        )


def simulate(
    model: mujoco.MjModel,
    controller: Controller,
    reference: Callable[[float], Target],
    q0: np.ndarray,
    duration: float,
    *,
    sample_steps: int = 1,
    log_stride: int = 1,
    where: str = "simulation",
    constant_after: float | None = None,
    loop: str = "python",
    joints: JointMap | None = None,
    progress: Callable[[int], object] | None = None,
    scene: Scene | None = None,
    perturbation: tuple[np.ndarray, np.ndarray] | None = None,
) -> Trajectory:
    """Run ``duration`` seconds from rest at ``q0``; ``reference(t)`` gives the target.

    ``constant_after``: the controller's output is the same at every sample from this time (s)
    on, so it is called once at or past it and then held. ``loop`` is recorded in the result.
    ``progress`` is called with the number of steps done since its last call, every few
    thousand steps. The controller's output is checked (one finite value per joint) at its first
    call, and through MuJoCo's bad-control warning at every divergence check: a law that returns
    NaN would otherwise be replaced by zero torque, silently.
    ``joints``: the controlled joints and their actuators (default: the controller's). The
    logged torque is the generalised actuator force on each controlled joint
    (``qfrc_actuator``: the motor's force times its gear, summed over the joint's actuators).
    ``scene``: the model's uncontrolled joints (:mod:`~equiv_bench.experiment.objects`); with one,
    every velocity and the contact forces on each object and the arm are logged too.
    ``perturbation``: ``(dqpos, dqvel)`` added to the starting state (an ensemble's member).
    """
    if sample_steps < 1 or log_stride < 1:
        raise ValueError(f"sample_steps and log_stride must be >= 1, got {sample_steps} and {log_stride}")
    disable_autoreset(model)
    mark = warnings_mark()
    d = mujoco.MjData(model)
    n = controller.n_joints
    jm = joints if joints is not None else controller.joints
    qi, di, ci = jm.qpos_index, jm.dof_index, jm.ctrl_index
    d.qpos[qi] = q0
    if perturbation is not None:
        d.qpos[:] += perturbation[0]
        d.qvel[:] += perturbation[1]
    mujoco.mj_forward(model, d)
    h = model.opt.timestep
    n_steps = round(duration / h)
    n_log = n_steps // log_stride + 2  # every log_stride-th step, and the final state
    t_log = np.empty(n_log)
    qd_log, u_log = np.empty((n_log, n)), np.empty((n_log, n))
    qpos_log = np.empty((n_log, model.nq))
    extra_log = {name: np.zeros((n_log, n)) for name in controller.logged}
    tip_info = rigid_tip_local(model)
    logged_scene = scene is not None and not scene.empty
    qvel_log = np.empty((n_log, model.nv)) if logged_scene else None
    n_obj = len(scene.objects) if scene is not None else 0
    contact_log = np.zeros((n_log, n_obj + 1, 3)) if logged_scene else None
    touch_log = np.zeros((n_log, n_obj), dtype=bool) if logged_scene else None
    tip_log = np.empty((n_log, 3)) if tip_info else None
    # The deflection needs the hub's pose at each logged state; it is computed after the loop.
    hub_R_log = np.empty((n_log, 9)) if tip_info and tip_info[1] >= 0 else None
    hub_x_log = np.empty((n_log, 3)) if hub_R_log is not None else None
    controller.reset()
    dt = sample_steps * h
    # Views into MjData stay valid for its lifetime; binding them once keeps the loop lean.
    # Views where the addresses are contiguous (the generated models: 0 .. n-1); copies otherwise.
    views = isinstance(qi, slice) and isinstance(di, slice) and isinstance(ci, slice)
    q_view, qd_view, ctrl_view = (d.qpos[qi], d.qvel[di], d.ctrl[ci]) if views else (None, None, None)
    qpos_view, force_view = d.qpos, d.qfrc_actuator[di] if isinstance(di, slice) else None
    if tip_info is not None:
        site, hub, _ = tip_info
        site_view, hub_x_view, hub_R_view = d.site_xpos[site], d.xpos[hub], d.xmat[hub]
    step, forward = mujoco.mj_step, mujoco.mj_forward
    # Control every sample_steps steps and log every log_stride steps, as a plain per-step loop
    # would; the steps in between run in MuJoCo's C loop (mj_step with nstep is exactly nstep
    # calls of mj_step), so a zero-order hold or a sparse log costs no Python per step.
    j = k = next_sample = next_log = reported = 0
    next_check = CHECK_EVERY_STEPS
    label = type(controller).__name__
    while True:
        if k == next_sample:  # the final state too when it is a sample instant (always without a hold)
            t = d.time
            try:
                if k == 0:  # the first output is checked whole: shape and values
                    u = controller(t, d.qpos[qi], d.qvel[di], reference(t), dt)
                    check_output(label, u, n, t, where)
                    d.ctrl[ci] = u
                elif views:
                    ctrl_view[:] = controller(t, q_view, qd_view, reference(t), dt)
                else:
                    d.ctrl[ci] = controller(t, d.qpos[qi], d.qvel[di], reference(t), dt)
            except ValueError as exc:  # an output that does not fit the controls
                raise SimulationError(f"{where}: controller {label} returned an output that does not fit its {n} controls at t = {t:.6g} s ({exc})") from None
            next_sample += sample_steps
            if constant_after is not None and t >= constant_after:
                next_sample = n_steps + 1  # held from here to the end
        if k == next_log or k == n_steps:
            t_log[j] = d.time
            qd_log[j] = qd_view if views else d.qvel[di]
            qpos_log[j] = qpos_view
            if qvel_log is not None:
                qvel_before = d.qvel.copy()
            if extra_log:
                last = controller.last
                for name, arr in extra_log.items():
                    arr[j] = last[name]
            if k < n_steps:
                step(model, d)  # its forward pass computes forces and positions at state k
            else:
                forward(model, d)
            u_log[j] = force_view if force_view is not None else d.qfrc_actuator[di]
            if qvel_log is not None:
                qvel_log[j] = d.qvel if k == n_steps else qvel_before  # the state of row j
                contact_forces(model, d, scene, contact_log[j], touch_log[j])  # type: ignore[arg-type,index]
            if tip_log is not None:
                tip_log[j] = site_view
                if hub_R_log is not None:
                    hub_R_log[j] = hub_R_view
                    hub_x_log[j] = hub_x_view  # type: ignore[index]
            j += 1
            if k == n_steps:
                break
            if k >= next_check:  # a diverged plant first: its NaN state makes any law's output NaN
                check_healthy(model, d, where, mark)
                check_controls(label, d, where)
                next_check = k + CHECK_EVERY_STEPS
                if progress is not None:
                    progress(k - reported)
                    reported = k
            next_log += log_stride
            k += 1
        else:
            stop = next_sample if next_sample < next_log else next_log
            if stop > n_steps:
                stop = n_steps
            if stop == k + 1:
                step(model, d)
            else:
                step(model, d, stop - k)
            k = stop
    check_healthy(model, d, where, mark)
    check_controls(label, d, where)
    if progress is not None:
        progress(n_steps - reported)
    deflection = None
    if hub_R_log is not None and tip_log is not None and hub_x_log is not None:
        # Tip minus the rigid tip, in the hub frame: R^T (tip - hub) - local, row by row. The
        # stacked matmul makes the same BLAS gemv call per row as ``R.T @ v`` does for one row.
        R_T = hub_R_log[:j].reshape(j, 3, 3).transpose(0, 2, 1)
        deflection = np.matmul(R_T, (tip_log[:j] - hub_x_log[:j])[:, :, None])[:, :, 0] - tip_info[2]  # type: ignore[index]
    return Trajectory(
        t=t_log[:j], q=qpos_log[:j, qi].copy(), qd=qd_log[:j], u=u_log[:j],
        tip=None if tip_log is None else tip_log[:j],
        deflection=deflection,
        qpos=qpos_log[:j],
        extra={k: v[:j] for k, v in extra_log.items()},
        timestep=h, sample_steps=sample_steps, steps=n_steps, loop=loop, integrator=stepped_with(model),
        qvel=None if qvel_log is None else qvel_log[:j],
        contact=None if contact_log is None else contact_log[:j],
        touch=None if touch_log is None else touch_log[:j],
        scene=scene if logged_scene else None,
    )  # fmt: skip
