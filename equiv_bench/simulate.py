"""One closed-loop MuJoCo run of one system: the plant model, a controller, a reference.

The loop is the plain MuJoCo loop: at every sample instant (every ``sample_steps`` physics
steps; zero-order hold in between) the controller reads ``q, qd`` and writes ``ctrl``;
states are logged every ``log_stride`` steps. MuJoCo's silent auto-reset is switched off, and
a diverged run raises :class:`SimulationError` (:func:`check_healthy`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from equiv_bench.controllers.base import Controller, Target
from equiv_bench.models.timestep import check_healthy, disable_autoreset

#: Logged samples between divergence checks inside the loop (a diverged run stops early).
_CHECK_EVERY_LOGS = 500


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
    timestep: float = 0.0
    sample_steps: int = 1
    steps: int = 0


def _rigid_tip_local(model: mujoco.MjModel) -> tuple[int, int, np.ndarray] | None:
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
) -> Trajectory:
    """Run ``duration`` seconds from rest at ``q0``; ``reference(t)`` gives the target."""
    disable_autoreset(model)
    d = mujoco.MjData(model)
    n = controller.n_joints
    d.qpos[:n] = q0
    mujoco.mj_forward(model, d)
    h = model.opt.timestep
    n_steps = round(duration / h)
    n_log = n_steps // log_stride + 2  # every log_stride-th step, and the final state
    t_log = np.empty(n_log)
    q_log, qd_log, u_log = (np.empty((n_log, n)) for _ in range(3))
    qpos_log = np.empty((n_log, model.nq))
    extra_log = {name: np.zeros((n_log, n)) for name in controller.logged}
    tip_info = _rigid_tip_local(model)
    tip_log = np.empty((n_log, 3)) if tip_info else None
    defl_log = np.empty((n_log, 3)) if tip_info and tip_info[1] >= 0 else None
    controller.reset()
    dt = sample_steps * h
    # Views into MjData stay valid for its lifetime; binding them once keeps the loop lean.
    q_view, qd_view, ctrl_view = d.qpos[:n], d.qvel[:n], d.ctrl[:n]
    step, forward = mujoco.mj_step, mujoco.mj_forward
    j = 0
    for k in range(n_steps + 1):
        if k % sample_steps == 0 and k < n_steps:
            ctrl_view[:] = controller(d.time, q_view, qd_view, reference(d.time), dt)
        logging = k % log_stride == 0 or k == n_steps
        if logging:
            t_log[j] = d.time
            q_log[j] = q_view
            qd_log[j] = qd_view
            qpos_log[j] = d.qpos
            for name, arr in extra_log.items():
                arr[j] = controller.last[name]
        if k < n_steps:
            step(model, d)  # its forward pass computes forces and positions at state k
        else:
            forward(model, d)
        if logging:
            u_log[j] = d.actuator_force[:n]
            if tip_info is not None:
                site, hub, local = tip_info
                tip_log[j] = d.site_xpos[site]  # type: ignore[index]
                if defl_log is not None:
                    R = d.xmat[hub].reshape(3, 3)
                    defl_log[j] = R.T @ (d.site_xpos[site] - d.xpos[hub]) - local
            j += 1
            if j % _CHECK_EVERY_LOGS == 0:
                check_healthy(model, d, where)
    check_healthy(model, d, where)
    return Trajectory(
        t=t_log[:j], q=q_log[:j], qd=qd_log[:j], u=u_log[:j],
        tip=None if tip_log is None else tip_log[:j],
        deflection=None if defl_log is None else defl_log[:j],
        qpos=qpos_log[:j],
        extra={k: v[:j] for k, v in extra_log.items()},
        timestep=h, sample_steps=sample_steps, steps=n_steps,
    )  # fmt: skip
