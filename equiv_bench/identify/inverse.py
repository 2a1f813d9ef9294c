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
import scipy.ndimage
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
    #: measured: ``knee -> g * tanh(qd / knee)`` on ``t``, the smooth sign of a lightly smoothed velocity filtered by
    #: the torque's own smoother afterwards (a sign is not linear: filtering it and taking it of a filtered
    #: velocity differ at every reversal)
    sign: Any = None
    #: measured: the lightly smoothed ``(q, qd, qdd)`` on the whole grid, and ``values -> g * values`` on ``t``: the
    #: model's torque is evaluated there and filtered afterwards as the measured torque was (parallel filtering)
    light: Any = None
    filtered: Any = None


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
    if smooth_torque:
        # parallel filtering: the states lightly smoothed, then every signal (the torque, the angles, the model's
        # terms evaluated at the light states) through the one smoother g
        smooth = torque_smoother(width, h)
        short = max(POLYORDER + 2, (width // 9) | 1)
        light = tuple(scipy.signal.savgol_filter(q, short, POLYORDER, deriv=d, delta=h, axis=0) for d in (0, 1, 2))
        qs, qd, qdd = (scipy.ndimage.correlate1d(x, smooth, axis=0, mode="nearest") for x in (q, light[1], light[2]))
        tau_raw = np.stack([np.interp(t, log.tau.t, log.tau.values[:, j]) for j in range(log.n_joints)], axis=1)
        tau = scipy.ndimage.correlate1d(tau_raw, smooth, axis=0, mode="nearest")
        width += 2  # the smoother's zero-padded reach
    else:
        qs = scipy.signal.savgol_filter(q, width, POLYORDER, axis=0)
        qd = scipy.signal.savgol_filter(q, width, POLYORDER, deriv=1, delta=h, axis=0)
        qdd = scipy.signal.savgol_filter(q, width, POLYORDER, deriv=2, delta=h, axis=0)
        k = np.clip(np.searchsorted(log.tau.t, t + 1e-9 * h, side="right") - 1, 0, len(log.tau.t) - 1)
        tau = tau_raw = log.tau.values[k]
    edge = width // 2  # the filter's ends are extrapolations: left out
    keep = slice(edge, len(t) - edge) if len(t) > 2 * edge + 2 else slice(None)
    if not smooth_torque:
        return Kinematics(t[keep], qs[keep], qd[keep], qdd[keep], tau[keep], tau_raw[keep])

    def filtered(values: np.ndarray) -> np.ndarray:
        return scipy.ndimage.correlate1d(values, smooth, axis=0, mode="nearest")[keep]

    def sign(knee: np.ndarray) -> np.ndarray:
        return filtered(np.tanh(light[1] / knee[None, :]))

    return Kinematics(t[keep], qs[keep], qd[keep], qdd[keep], tau[keep], tau_raw[keep], sign, light, filtered)


def torque_smoother(width: int, h: float) -> np.ndarray:
    """The correlation kernel ``g`` (zero-padded to ``width + 2``) that measured torques are filtered by.

    ``g`` is the smoother whose second difference is the Savitzky-Golay second-derivative filter (cubic,
    ``width`` samples): ``g[k-1] - 2 g[k] + g[k+1] = curve[k] h^2``, zero outside the window, a bell of unit
    sum. The measured torque and the model's terms at the lightly smoothed states both go through it
    (parallel filtering), so the inverse dynamics holds after filtering as before it; the Savitzky-Golay
    smoother of the torque beside its second-derivative filter of the angles did not (their responses
    differ in the band, which showed as a rotor inertia of 0.008 kg m^2 that was not there)."""
    curve = scipy.signal.savgol_coeffs(width, POLYORDER, deriv=2, delta=h, use="dot")
    A = np.diag(np.full(width, -2.0)) + np.diag(np.ones(width - 1), 1) + np.diag(np.ones(width - 1), -1)
    return np.concatenate([[0.0], np.linalg.solve(A, curve * h * h), [0.0]])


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
