"""The PD law (Eq. 32) as MuJoCo actuators, so the closed loop runs inside MuJoCo's C loop.

``u = K_P (q_ref - q) + K_D (qd_ref - qd) = K_P c - K_P q - K_D qd`` with the command
``c = q_ref + (K_D / K_P) qd_ref``: MuJoCo's general actuator with gain ``K_P`` and affine
bias ``(0, -K_P, -K_D)`` on each joint computes exactly this force at every step, from the
state of that step. Python only writes ``c``, and only while the reference moves; for a
set-point it writes it once. The law and its gains are unchanged (the same Eq. 27 scaling);
only where it is evaluated moves.

What MuJoCo integrates differs from the Python loop in one place, and :func:`make_native`
compensates it: under ``implicitfast`` MuJoCo would integrate the actuator's velocity gain
implicitly, while the Python loop's ``K_D`` term is explicit (computed from the step's
state). ``Euler`` treats joint damping implicitly exactly as ``implicitfast`` does and the
actuator's velocity gain explicitly, so an ``implicitfast`` model is switched to ``Euler``.
The torque limit ``tau_max`` (the law's clip) and the motor's ``ctrlrange`` (the plant's
clip) both become the actuator's ``forcerange``. The result equals the Python loop to
rounding (1e-15 rad on the shipped experiments, tested).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import mujoco
import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.control.joints import JointMap
from equiv_bench.control.pd import KD_DIM, KP_DIM


def _joint_map(joints: JointMap | int) -> JointMap:
    return JointMap.first(joints) if isinstance(joints, int) else joints


def actuator_reason(model: mujoco.MjModel, joints: JointMap | int) -> str | None:
    """Why the model's motors cannot carry the PD law, or ``None``: one plain torque motor per joint.

    Plain: on its joint, gear 1, force = ctrl (fixed gain 1, no bias, no activation dynamics).
    ``joints``: the controlled joints and their actuators (an int ``n``: ``motor1..n`` on ``joint1..n``).
    """
    if model.opt.integrator not in (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_IMPLICITFAST):
        return f"integrator {mujoco.mjtIntegrator(model.opt.integrator).name} (native PD reproduces Euler and implicitfast only)"
    jm = _joint_map(joints)
    for j, (name, a) in enumerate(zip(jm.names, jm.actuators, strict=True)):
        if isinstance(joints, int):
            a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor{j + 1}")
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        label = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) if 0 <= a < model.nu else f"motor{j + 1}"
        if a < 0 or a >= model.nu or model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or model.actuator_trnid[a, 0] != joint:
            return f"no {label} on {name}"
        if not is_plain_motor(model, a):
            return f"{label} is not a plain torque motor"
    return None


def is_plain_motor(model: mujoco.MjModel, a: int) -> bool:
    """Actuator ``a`` is a torque motor with force = ctrl: gear 1, fixed gain 1, no bias, no activation dynamics."""
    return bool(
        model.actuator_gear[a, 0] == 1
        and model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE
        and model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
        and model.actuator_gainprm[a, 0] == 1
        and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE
    )


def make_native(model: mujoco.MjModel, gains: Mapping[str, np.ndarray], joints: JointMap | int) -> None:
    """Turn the controlled joints' motors of ``model`` (in place) into the PD law of ``gains`` (``Kp``, ``Kd``, optional ``tau_max``).

    ``joints``: as in :func:`actuator_reason` (an int ``n``: ``motor1..n``)."""
    if model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST:
        model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER  # actuator kv explicit, joint damping implicit
    jm = _joint_map(joints)
    n_joints = jm.n
    kp, kd = np.broadcast_to(gains["Kp"], (n_joints,)), np.broadcast_to(gains["Kd"], (n_joints,))
    limit = np.broadcast_to(gains["tau_max"], (n_joints,)) if "tau_max" in gains else None
    for j in range(n_joints):
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor{j + 1}") if isinstance(joints, int) else jm.actuators[j]
        # The Python loop clips the law's torque (tau_max), the motor clips ctrl = torque (the
        # plant's ctrlrange), and MuJoCo clips the force (forcerange): clips of one scalar, so
        # here one clip of the force to their intersection.
        lows, highs = [], []
        if limit is not None:
            lows.append(-float(limit[j]))
            highs.append(float(limit[j]))
        for limited, (lo, hi) in (
            (model.actuator_ctrllimited[a], model.actuator_ctrlrange[a]),
            (model.actuator_forcelimited[a], model.actuator_forcerange[a]),
        ):
            if limited:
                lows.append(float(lo))
                highs.append(float(hi))
        model.actuator_gaintype[a] = mujoco.mjtGain.mjGAIN_FIXED
        model.actuator_gainprm[a] = 0.0
        model.actuator_gainprm[a, 0] = kp[j]
        model.actuator_biastype[a] = mujoco.mjtBias.mjBIAS_AFFINE
        model.actuator_biasprm[a] = 0.0
        model.actuator_biasprm[a, 1] = -kp[j]
        model.actuator_biasprm[a, 2] = -kd[j]
        model.actuator_ctrllimited[a] = 0
        if lows:
            model.actuator_forcelimited[a] = 1
            model.actuator_forcerange[a] = (max(lows), min(highs))


class NativePDCommand(Controller):
    """The command ``c = q_ref + (K_D / K_P) qd_ref`` of a :func:`make_native` model (rad, not N m).

    It reads the reference only (the feedback is in the actuators), so it is constant while
    the reference is. A joint with ``K_P = 0`` gets ``c = q_ref`` (its gain multiplies ``c`` by 0).
    """

    PARAMS: ClassVar = {"Kp": KP_DIM, "Kd": KD_DIM}
    SIGNS: ClassVar = {"Kp": "positive", "Kd": "nonnegative"}
    OPTIONAL: ClassVar = {}

    def __init__(self, gains: Mapping[str, np.ndarray], n_joints: int, *, joints: JointMap | None = None) -> None:
        # Only the gains: the torque limit is the actuator's forcerange, and the command (rad)
        # must not be clipped by it.
        super().__init__({k: gains[k] for k in self.PARAMS}, n_joints, joints=joints)

    def reset(self) -> None:
        kp, kd = self.gains["Kp"], self.gains["Kd"]
        self._ratio = np.divide(kd, kp, out=np.zeros_like(kd), where=kp != 0)

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        return target.q + self._ratio * target.qd

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        return target.q + self._ratio * target.qd  # the same command for every run (broadcast to (nsim, n))
