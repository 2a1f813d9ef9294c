"""Where the video's camera looks, and how much the bending is magnified: one nondimensional
choice for both systems.

**Framing.** Positions divided by a system's reference length ``L`` (the length that makes its
signals nondimensional, :class:`~equiv_bench.experiment.compare.References`) are
nondimensional; two equivalent systems have the same nondimensional geometry at the same
``tau``. The camera is framed once, in those units, from the extent of the motion over the
clip: the corners of every moving geom's bounding box (``geom_aabb``) at every frame, of both
systems, each divided by its own ``L``. It keeps the orientation and field of view of the
model's camera ``side`` (or looks along +y, 20 degrees from above, when the model has none) and
is placed so that the extent spans ``FILL`` of the frame's limiting dimension, centred. Each
system is then seen through that framing times its own ``L``: equivalent systems give the same
picture, and a difference between them is not framed away.

**Magnification.** The elastic joints of a model are its hinges and slides with a stiffness
and no actuator of their own (a flexible link's bend joints; the rigid arms have none). Their
deflection from the spring's rest angle is drawn ``k`` times larger,
``q_drawn = q_spring + k (q - q_spring)`` (the same ``k`` for both systems); the other joints
are drawn as logged. For small angles the drawn deflection of every point is ``k`` times the
simulated one. The automatic ``k`` makes the largest deflection of any geom corner (from its
position with the elastic joints at rest), over the clip and both systems, about
``TARGET_DEFLECTION`` of the motion's size, rounded to 1, 2 or 5 times a power of ten, and
never below 1: the flexible link's 1.7%-of-length tip deflection is drawn ten times larger.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

FILL = 0.88  #: the motion's extent over the frame's limiting dimension
TARGET_DEFLECTION = 0.15  #: the automatic magnification's drawn deflection over the motion's size
MAX_MAGNIFICATION = 1000.0
DEFAULT_VIEW = (90.0, -20.0)  #: (azimuth, elevation), degrees, for a model without the named camera

_JOINT_TRANSMISSIONS = (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
_PLANE = int(mujoco.mjtGeom.mjGEOM_PLANE)


# ------------------------------------------------------------------ magnification
def elastic_joints(model: mujoco.MjModel) -> np.ndarray:
    """Indices of the hinges and slides with ``stiffness > 0`` that no actuator drives directly."""
    kinds = np.isin(model.jnt_type, [int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)])
    driven = np.zeros(model.njnt, dtype=bool)
    for trn, target in zip(model.actuator_trntype, model.actuator_trnid[:, 0], strict=True):
        if int(trn) in _JOINT_TRANSMISSIONS and target >= 0:
            driven[target] = True
    return np.flatnonzero(kinds & (model.jnt_stiffness > 0) & ~driven)


def magnify(model: mujoco.MjModel, qpos: np.ndarray, k: float) -> np.ndarray:
    """``qpos`` (N, nq) with each elastic joint's deflection from ``qpos_spring`` times ``k``."""
    adr = model.jnt_qposadr[elastic_joints(model)]
    out = np.array(qpos, dtype=float, copy=True)
    rest = model.qpos_spring[adr]
    out[:, adr] = rest + k * (out[:, adr] - rest)
    return out


def nice_magnification(raw: float) -> float:
    """``raw`` rounded (in log scale) to 1, 2 or 5 times a power of ten, within ``[1, MAX_MAGNIFICATION]``."""
    if not raw > 1:
        return 1.0
    exponent = math.floor(math.log10(raw))
    steps = [m * 10.0**e for e in (exponent, exponent + 1) for m in (1, 2, 5)]
    best = min(steps, key=lambda s: abs(math.log(s / raw)))
    return min(MAX_MAGNIFICATION, best)


# ------------------------------------------------------------------ what is filmed
#: Geom groups MuJoCo's viewer shows by default (0, 1, 2); 3-5 usually hold collision geometry.
SHOWN_GROUPS = 3


def film_every_body(model: mujoco.MjModel) -> int:
    """Make every body that has geoms visible on film, in place (a copy made for rendering): a body whose
    geoms are all hidden (groups 3-5, MuJoCo's convention for collision geometry, or fully transparent)
    gets them moved to group 0 and made opaque, so an object with collision geoms only (or a model whose
    geoms are all hidden) is filmed, not left out or refused. Returns the number of geoms changed."""
    shown = (model.geom_group < SHOWN_GROUPS) & (model.geom_rgba[:, 3] > 0)
    changed = 0
    for b in range(1, model.nbody):  # the world's own geoms are scenery: left as the model has them
        geoms = np.flatnonzero(model.geom_bodyid == b)
        if len(geoms) and not shown[geoms].any():
            for g in geoms:
                model.geom_group[g] = 0
                if model.geom_rgba[g, 3] <= 0:
                    model.geom_rgba[g, 3] = 1.0
                changed += 1
    return changed


# ------------------------------------------------------------------ the motion's extent
def geometry_points(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(8 G, 3) corners of the bounding boxes of the G moving, visible, non-plane geoms, world frame
    (``data`` after ``mj_kinematics``)."""
    welded = model.body_weldid[model.geom_bodyid] == 0
    visible = (model.geom_group < 3) & (model.geom_rgba[:, 3] > 0) & (model.geom_type != _PLANE)
    ids = np.flatnonzero(~welded & visible)
    if not len(ids):
        return np.empty((0, 3))
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    aabb = model.geom_aabb[ids]  # centre (3), half sizes (3), in the geom's frame
    local = aabb[:, None, :3] + signs[None] * aabb[:, None, 3:]
    rot = data.geom_xmat[ids].reshape(-1, 3, 3)
    return (np.einsum("gij,gkj->gki", rot, local) + data.geom_xpos[ids][:, None, :]).reshape(-1, 3)


def motion_points(model: mujoco.MjModel, poses: np.ndarray, length: float) -> np.ndarray:
    """(frames, 8 G, 3) nondimensional geom corners (world position / ``length``) at each pose."""
    data = mujoco.MjData(model)
    out = []
    for q in poses:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        out.append(geometry_points(model, data) / length)
    return np.array(out)


def deflection(model: mujoco.MjModel, poses: np.ndarray, length: float) -> float:
    """Largest nondimensional displacement of a geom corner between each pose and the same pose
    with the elastic joints at rest (0 for a model without elastic joints)."""
    if not len(elastic_joints(model)):
        return 0.0
    flexed = motion_points(model, poses, length)
    rigid = motion_points(model, magnify(model, poses, 0.0), length)
    return float(np.linalg.norm(flexed - rigid, axis=-1).max()) if flexed.size else 0.0


# ------------------------------------------------------------------ the camera
def orientation(model: mujoco.MjModel, camera: str) -> tuple[float, float, float]:
    """``(azimuth, elevation, fovy)`` in degrees of the model's camera ``camera`` at ``qpos0``
    (:data:`DEFAULT_VIEW` and the model's free-camera fovy when it has no such camera)."""
    cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cam_id < 0:
        return (*DEFAULT_VIEW, float(model.vis.global_.fovy))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    forward = -data.cam_xmat[cam_id].reshape(3, 3)[:, 2]
    azimuth = math.degrees(math.atan2(forward[1], forward[0]))
    elevation = math.degrees(math.asin(float(np.clip(forward[2], -1.0, 1.0))))
    return azimuth, float(np.clip(elevation, -89.0, 89.0)), float(model.cam_fovy[cam_id])


def axes(azimuth: float, elevation: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(right, up, forward)`` unit vectors of MuJoCo's free camera at these angles (degrees)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return right, np.cross(right, forward), forward


@dataclass(frozen=True)
class Framing:
    """A free camera in nondimensional units (lengths over the system's reference length)."""

    lookat: tuple[float, float, float]
    distance: float
    azimuth: float  #: degrees
    elevation: float  #: degrees
    fovy: float  #: degrees, vertical field of view

    def camera(self, length: float) -> mujoco.MjvCamera:
        """The free camera for a system of reference length ``length``."""
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = np.asarray(self.lookat) * length
        cam.distance = self.distance * length
        cam.azimuth = self.azimuth
        cam.elevation = self.elevation
        return cam

    def project(self, points: np.ndarray, aspect: float) -> np.ndarray:
        """(n, 2) image coordinates of nondimensional ``points``: -1..1 across the width and
        across the height of a frame of ``aspect`` = width / height (+1: right, top)."""
        right, up, forward = axes(self.azimuth, self.elevation)
        eye = np.asarray(self.lookat) - self.distance * forward
        rel = np.asarray(points, dtype=float).reshape(-1, 3) - eye
        depth = rel @ forward
        tan_v = math.tan(math.radians(self.fovy) / 2)
        return np.column_stack([(rel @ right) / (depth * tan_v * aspect), (rel @ up) / (depth * tan_v)])


def frame_motion(points: np.ndarray, azimuth: float, elevation: float, fovy: float, aspect: float, fill: float = FILL) -> Framing:
    """The framing at these angles in which nondimensional ``points`` span ``fill`` of the frame's
    limiting dimension, centred, seen in perspective."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    right, up, forward = axes(azimuth, elevation)
    a, b, c = points @ right, points @ up, points @ forward
    tan_b = math.tan(math.radians(fovy) / 2) * fill
    tan_a = tan_b * aspect
    mid = lambda x: 0.5 * (x.min() + x.max())  # noqa: E731
    ca, cb, c0 = mid(a), mid(b), mid(c)
    span = max(float(np.ptp(a)), float(np.ptp(b)), float(np.ptp(c)), 1e-9)
    for _ in range(8):  # perspective: centre the projected extent, then fit the distance again
        d = max(float(np.max(np.abs(a - ca) / tan_a - (c - c0))), float(np.max(np.abs(b - cb) / tan_b - (c - c0))))
        d = max(d, float(c0 - c.min()) + 0.05 * span)
        depth = d + c - c0
        xa, xb = (a - ca) / depth, (b - cb) / depth
        ca, cb = ca + mid(xa) * d, cb + mid(xb) * d
    d = max(float(np.max(np.abs(a - ca) / tan_a - (c - c0))), float(np.max(np.abs(b - cb) / tan_b - (c - c0))))
    d = max(d, float(c0 - c.min()) + 0.05 * span)
    lookat = ca * right + cb * up + c0 * forward
    return Framing(tuple(float(x) for x in lookat), d, azimuth, elevation, fovy)  # type: ignore[arg-type]


def view_span(points: np.ndarray, azimuth: float, elevation: float) -> float:
    """The larger of the extents of ``points`` across and up the view at these angles."""
    right, up, _ = axes(azimuth, elevation)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return max(float(np.ptp(points @ right)), float(np.ptp(points @ up))) if len(points) else 0.0


def auto_magnification(deflections: list[float], span: float) -> float:
    """The automatic ``k``: the largest nondimensional deflection drawn as about
    :data:`TARGET_DEFLECTION` of the motion's nondimensional ``span`` (1 without deflection)."""
    largest = max(deflections, default=0.0)
    if not largest > 0 or not span > 0:
        return 1.0
    return nice_magnification(TARGET_DEFLECTION * span / largest)
