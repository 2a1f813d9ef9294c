"""A flexible-link model against its continuous beam: mode shapes (MAC), static tip deflection, step response.

Everything is read from the compiled model alone: the analytic link from its ``<custom>``
fields (:func:`~equiv_bench.models.flexible_link.hub_beams_from_model`), the joints' positions
from the model at rest.

- **Mode shapes** are compared at the segment nodes ``x_k = k l / N`` (the segments' outer ends,
  the tip last). A chain mode ``v`` (hub angle and joint angles of one plane) displaces a point
  ``x`` laterally by ``u(x) = sum_j v_j (x - a_j)`` over the plane's joints at ``a_j < x`` (the hub
  joint at ``a = 0``); a torsion mode twists it by ``sum_j v_j`` over the twist joints before it.
  The analytic shapes are the hub-beam's (:meth:`HubBeam.mode_shapes`) and the clamped-free
  shaft's. They are compared by the modal assurance criterion
  ``MAC(a, b) = (a . b)^2 / ((a . a) (b . b))`` (1: the same shape up to scale).
- **Static tip deflection** per unit tip force, the hub locked: ``J K^-1 J^T`` over the plane's
  joints, ``J`` the tip site's Jacobian along the plane's lateral axis (the twist about x for
  torsion), against the cantilever's ``l^3 / (3 E I)`` (the shaft's ``l / (G J_t)``).
- **Step response**: gravity and damping off, a step of hub torque on one plane's motor from rest,
  the tip's deflection in the hub's turning frame every step, against the hub-beam's modal
  superposition (:meth:`HubBeam.tip_step_response`, 40 modes), over a number of periods of the
  plane's first mode. The torque is chosen for a peak deflection of ``1e-4 l`` (linear: the
  centrifugal stiffening then changes the first frequency by about 1e-5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from equiv_bench.models.flexible_link import (
    analytic_torsion,
    custom_numeric,
    hub_beams_from_model,
    plane_dofs,
    plane_modes,
)
from equiv_bench.models.hub_beam import torsion_shapes
from equiv_bench.models.modes import stiffness_and_mass

#: The tip's lateral axis of each bending plane (world axes at rest), its motor, and the rotation axis of torsion.
LATERAL_AXIS: dict[str, int] = {"horizontal": 1, "vertical": 2}
MOTOR: dict[str, str] = {"horizontal": "motor1", "vertical": "motor2"}
_TWIST_AXIS = 0
#: Peak tip deflection of the step response, in units of ``l``.
STEP_DEFLECTION = 1e-4
#: Flexible modes summed for the step response's reference.
REFERENCE_MODES = 40


def modal_assurance(a: np.ndarray, b: np.ndarray) -> float:
    """``MAC(a, b) = (a . b)^2 / ((a . a) (b . b))``: 1 for the same shape up to scale, 0 for orthogonal ones."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float((a @ b) ** 2 / ((a @ a) * (b @ b)))


def segment_nodes(model: mujoco.MjModel) -> np.ndarray:
    """The segment nodes ``k l / N``, ``k = 1 .. N`` (m), from the model's ``equiv_l`` and ``equiv_segments``."""
    length, n = custom_numeric(model, "equiv_l"), custom_numeric(model, "equiv_segments")
    if length is None or n is None:
        raise ValueError("model lacks the custom fields equiv_l, equiv_segments")
    return np.arange(1, int(n) + 1) * length / int(n)


def _anchors(model: mujoco.MjModel, dofs: list[int]) -> np.ndarray:
    """x of each dof's joint at rest (m)."""
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    return np.array([d.xanchor[model.dof_jntid[i]][0] for i in dofs])


def nodal_shapes(model: mujoco.MjModel, plane: str, vectors: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Displacement (bending) or twist (torsion) at ``nodes`` of each mode vector (columns of ``vectors``): ``(modes, nodes)``."""
    anchors = _anchors(model, plane_dofs(model)[plane])
    beyond = nodes[:, None] > anchors[None, :]
    lever = np.where(beyond, nodes[:, None] - anchors[None, :], 0.0) if plane != "torsion" else beyond.astype(float)
    return (lever @ vectors).T


def shape_macs(model: mujoco.MjModel, count: int = 3) -> dict[str, np.ndarray]:
    """MAC of each plane's first ``count`` flexible mode shapes against the analytic ones, at the segment nodes."""
    nodes = segment_nodes(model)
    beams = hub_beams_from_model(model)
    length = float(custom_numeric(model, "equiv_l") or 0.0)
    out: dict[str, np.ndarray] = {}
    for plane, (omegas, vectors) in plane_modes(model).items():
        flexible = vectors[:, omegas > 0][:, :count]
        k = flexible.shape[1]
        if plane == "torsion":
            if analytic_torsion(model, 1) is None:
                continue
            exact = torsion_shapes(nodes, length, k)
        else:
            exact = beams[plane].mode_shapes(nodes, k)
        chain = nodal_shapes(model, plane, flexible, nodes)
        out[plane] = np.array([modal_assurance(chain[i], exact[i]) for i in range(k)])
    return out


def static_compliance(model: mujoco.MjModel) -> dict[str, float]:
    """Tip deflection per tip force of each plane, hub locked (m/N; torsion: rad/(N m)), from ``J K^-1 J^T``."""
    K, _ = stiffness_and_mass(model)
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    mujoco.mj_comPos(model, d)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, d, jacp, jacr, model.site("tip").id)
    out = {}
    for plane, dofs in plane_dofs(model).items():
        joints = [i for i in dofs if model.jnt_stiffness[model.dof_jntid[i]] > 0]  # not the hub joints
        J = jacr[_TWIST_AXIS, joints] if plane == "torsion" else jacp[LATERAL_AXIS[plane], joints]
        out[plane] = float(J @ np.linalg.solve(K[np.ix_(joints, joints)], J))
    return out


def analytic_compliance(model: mujoco.MjModel) -> dict[str, float]:
    """The cantilever's ``l^3 / (3 E I)`` of each bending plane, and the shaft's ``l / (G J_t)`` when the model has torsion."""
    out = {plane: beam.static_tip_compliance for plane, beam in hub_beams_from_model(model).items()}
    GJt, length = custom_numeric(model, "equiv_GJt"), custom_numeric(model, "equiv_l")
    if GJt is not None and length is not None:
        out["torsion"] = length / GJt
    return out


@dataclass(frozen=True)
class StepResponse:
    """Tip deflection (m) of the model and of the continuous hub-beam after a step of hub torque."""

    plane: str
    torque: float  #: N m
    t: np.ndarray  #: s, every step
    model: np.ndarray
    reference: np.ndarray

    @property
    def error(self) -> float:
        """``max |model - reference|`` over the run, relative to the reference's peak."""
        return float(np.abs(self.model - self.reference).max() / np.abs(self.reference).max())


def step_response(model: mujoco.MjModel, plane: str, periods: float = 10.0) -> StepResponse:
    """The model's tip deflection after a step of hub torque on ``plane`` (gravity and damping off), beside the hub-beam's."""
    beam = hub_beams_from_model(model)[plane]
    m = model.__copy__()
    m.opt.gravity[:] = 0.0
    m.dof_damping[:] = 0.0
    h = float(m.opt.timestep)
    nstep = math.ceil(periods * 2.0 * math.pi / beam.omegas(1)[0] / h)
    t = np.arange(nstep + 1) * h
    per_torque = beam.tip_step_response(t, 1.0, REFERENCE_MODES)
    torque = STEP_DEFLECTION * beam.length / float(np.abs(per_torque).max())
    d = mujoco.MjData(m)
    d.ctrl[m.actuator(MOTOR[plane]).id] = torque
    hub, tip, axis = m.body("hub").id, m.site("tip").id, LATERAL_AXIS[plane]
    frames = np.empty((nstep + 1, 3, 3))
    arms = np.empty((nstep + 1, 3))
    mujoco.mj_kinematics(m, d)
    for k in range(nstep + 1):
        if k:
            mujoco.mj_step(m, d)
            mujoco.mj_kinematics(m, d)  # positions at the new state, time k h
        frames[k] = d.xmat[hub].reshape(3, 3)
        arms[k] = d.site_xpos[tip] - d.xpos[hub]
    local = np.einsum("kji,kj->ki", frames, arms)  # R^T (tip - hub), in the hub's frame
    return StepResponse(plane, torque, t, local[:, axis], per_torque * torque)
