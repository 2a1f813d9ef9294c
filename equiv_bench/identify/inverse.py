"""Inverse dynamics of a log: the torque a model needs for the logged motion.

The angles of a log are smoothed and differentiated by a Savitzky-Golay filter (a local cubic
least-squares fit over a window of :data:`SMOOTHING_SECONDS`, evaluated with its first and second
derivatives: the smoothing derivative that noisy encoder readings need) on a uniform grid at the
angles' own mean rate (linear interpolation between the samples). At every grid instant the
model's inverse dynamics (``mj_inverse``: ``M(q) qdd + c(q, qd)``, with its armature and joint
damping; Coulomb friction left out, since MuJoCo's frictionloss is a constraint force) is the
torque the motion needs; the log's torque is taken there too (held between its stamps).

This is what checks, in a second and before any fit, that a log belongs to a design at all
(:func:`torque_mismatch`: another arm's log, or the wrong design file, needs torques unlike the
logged ones), and what identification from measured joint torques builds on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import scipy.signal

from equiv_bench.identify.logs import Log

#: Width of the Savitzky-Golay window (s): a tenth of a second smooths encoder noise, keeps motion of a few Hz.
SMOOTHING_SECONDS = 0.1
POLYORDER = 3


@dataclass(frozen=True)
class Kinematics:
    """A log's smoothed motion on a uniform grid: ``t`` (s), ``q``, ``qd``, ``qdd`` (SI), and the logged torque there."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray  #: the logged torque at ``t`` (held; or, measured, interpolated and smoothed as ``q`` is)
    tau_raw: np.ndarray  #: the same before smoothing


def kinematics(log: Log, smoothing: float = SMOOTHING_SECONDS, *, smooth_torque: bool = False) -> Kinematics:
    """The log's angles smoothed and differentiated (module docstring) on a uniform grid inside its span.

    ``smooth_torque``: the torque is a measured signal (interpolated, then filtered as the angles are, so
    both have the filter's phase); else a command, held between its stamps."""
    t0, t1 = log.span
    h = log.q.period
    n = max(3, math.floor((t1 - t0) / h) + 1)
    t = t0 + h * np.arange(n)
    t = t[t <= t1 + 1e-12]
    q = np.stack([np.interp(t, log.q.t, log.q.values[:, j]) for j in range(log.n_joints)], axis=1)
    width = filter_width(smoothing, h)
    if width > len(t):
        width = len(t) if len(t) % 2 else len(t) - 1
    if width <= POLYORDER:
        raise ValueError("a log too short to differentiate")
    qs = scipy.signal.savgol_filter(q, width, POLYORDER, axis=0)
    qd = scipy.signal.savgol_filter(q, width, POLYORDER, deriv=1, delta=h, axis=0)
    qdd = scipy.signal.savgol_filter(q, width, POLYORDER, deriv=2, delta=h, axis=0)
    if smooth_torque:
        tau_raw = np.stack([np.interp(t, log.tau.t, log.tau.values[:, j]) for j in range(log.n_joints)], axis=1)
        tau = scipy.signal.savgol_filter(tau_raw, width, POLYORDER, axis=0)
    else:
        k = np.clip(np.searchsorted(log.tau.t, t + 1e-9 * h, side="right") - 1, 0, len(log.tau.t) - 1)
        tau = tau_raw = log.tau.values[k]
    edge = width // 2  # the filter's ends are extrapolations: left out
    keep = slice(edge, len(t) - edge) if len(t) > 2 * edge + 2 else slice(None)
    return Kinematics(t[keep], qs[keep], qd[keep], qdd[keep], tau[keep], tau_raw[keep])


def filter_width(smoothing: float, h: float) -> int:
    """The Savitzky-Golay window (samples, odd) of ``smoothing`` seconds on a grid of period ``h``."""
    return max(POLYORDER + 2, round(smoothing / h) | 1)


def inverse_torque(model: mujoco.MjModel, joints: Any, kin: Kinematics) -> np.ndarray:
    """``(N, n)`` the torque ``model`` needs on its controlled joints for the motion ``kin`` (``mj_inverse``,
    without Coulomb friction)."""
    m = model
    saved = m.opt.disableflags
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    d = mujoco.MjData(m)
    qi, vi = np.arange(m.nq)[joints.qpos_index], np.arange(m.nv)[joints.dof_index]
    out = np.empty_like(kin.q)
    try:
        for k in range(len(kin.t)):
            d.qpos[qi], d.qvel[vi], d.qacc[vi] = kin.q[k], kin.qd[k], kin.qdd[k]
            mujoco.mj_inverse(m, d)
            out[k] = d.qfrc_inverse[vi]
    finally:
        m.opt.disableflags = saved
    return out


def torque_mismatch(model: mujoco.MjModel, joints: Any, logs: list[Log]) -> float:
    """``|tau_model - tau_log| / |tau_log|`` (Frobenius, every joint and sample of every log): how far the
    design's inverse dynamics of the logged motion is from the logged torque (0.1-0.3 for a prototype
    whose parameters are some percent off; of order 1 and above for another arm)."""
    num = den = 0.0
    for lg in logs:
        kin = kinematics(lg)
        tau = inverse_torque(model, joints, kin)
        num += float(np.sum((tau - kin.tau) ** 2))
        den += float(np.sum(kin.tau**2))
    return math.sqrt(num / den) if den > 0 else math.inf
