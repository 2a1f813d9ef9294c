"""What the controller does not drive: the objects of a scene and its other uncontrolled joints.

A scene with contact is more than the arm: the box it pushes, the part it grasps. Every joint
the controller does not drive is a channel of the verdict of its own (:func:`object_channels`),
nondimensional in the model's reference length ``L`` and time ``1/Omega``:

=================  ===============================================  ================
joint              channels                                         reference
=================  ===============================================  ================
free (an object)   ``B:position`` (3), ``B:orientation`` (quat),    ``L``, angle,
                   ``B:velocity`` (3), ``B:angular velocity`` (3)   ``L Omega``, ``Omega``
ball               ``B:orientation``, ``B:angular velocity``        angle, ``Omega``
hinge              ``J:angle``, ``J:rate``                          1, ``Omega``
slide              ``J:position``, ``J:velocity``                   ``L``, ``L Omega``
=================  ===============================================  ================

(``B`` the body's name, ``J`` the joint's.) An orientation is compared as the angle between the
two systems' orientations (``2 acos |<q1, q2>|``, rad). Contact forces are logged at every row:
``contact:B`` the net contact force on each object (world frame) and ``contact:arm`` on the
arm's bodies, each by the force reference ``M L Omega^2``; they are reported, not judged (an
impulsive force is not a state). Which body is the arm: every body moved by a controlled joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

#: Suffix of an orientation channel (quaternions, compared by angle).
ORIENTATION = "orientation"
#: Prefix of a contact-force channel (reported, not judged).
CONTACT = "contact:"

_KINDS = {
    mujoco.mjtJoint.mjJNT_FREE: "free",
    mujoco.mjtJoint.mjJNT_BALL: "ball",
    mujoco.mjtJoint.mjJNT_HINGE: "hinge",
    mujoco.mjtJoint.mjJNT_SLIDE: "slide",
}


@dataclass(frozen=True)
class ObjectJoint:
    """One joint the controller does not drive."""

    name: str  #: the joint's name (``joint #k`` without one)
    body: str  #: the body it moves
    kind: str  #: ``free``, ``ball``, ``hinge`` or ``slide``
    qpos_adr: int
    dof_adr: int

    @property
    def label(self) -> str:
        """What names its channels: the body for a free or ball joint (an object), else the joint."""
        return self.body if self.kind in ("free", "ball") else self.name


@dataclass(frozen=True)
class Scene:
    """The uncontrolled joints of a model and which bodies are objects and which the arm."""

    joints: tuple[ObjectJoint, ...]
    objects: tuple[str, ...]  #: names of the bodies of free joints (the objects)
    body_object: tuple[int, ...]  #: per body: index into ``objects`` (-1: none)
    arm: tuple[bool, ...]  #: per body: moved by a controlled joint

    @property
    def empty(self) -> bool:
        return not self.joints


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int, what: str) -> str:
    return mujoco.mj_id2name(model, obj, i) or f"{what} #{i}"


def scene_of(model: mujoco.MjModel, controlled_dofs: np.ndarray | slice | list[int]) -> Scene:
    """Every joint of ``model`` whose dofs are not among ``controlled_dofs``; the objects (bodies of
    free joints, with every body below them) and the arm (bodies below a controlled joint)."""
    dofs = set(np.arange(model.nv)[controlled_dofs].tolist())
    joints, arm_roots, objects = [], set(), []
    object_root: dict[int, int] = {}
    for j in range(model.njnt):
        body = int(model.jnt_bodyid[j])
        if int(model.jnt_dofadr[j]) in dofs:
            arm_roots.add(body)
            continue
        kind = _KINDS[mujoco.mjtJoint(int(model.jnt_type[j]))]
        joints.append(ObjectJoint(_name(model, mujoco.mjtObj.mjOBJ_JOINT, j, "joint"), _name(model, mujoco.mjtObj.mjOBJ_BODY, body, "body"),
                                  kind, int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])))  # fmt: skip
        if kind == "free":
            object_root[body] = len(objects)
            objects.append(joints[-1].body)
    body_object, arm = [], []
    for b in range(model.nbody):
        chain, k = [], b
        while k > 0:
            chain.append(k)
            k = int(model.body_parentid[k])
        body_object.append(next((object_root[c] for c in chain if c in object_root), -1))
        arm.append(any(c in arm_roots for c in chain))
    return Scene(tuple(joints), tuple(objects), tuple(body_object), tuple(arm))


def contact_forces(model: mujoco.MjModel, data: mujoco.MjData, scene: Scene, out: np.ndarray, touch: np.ndarray) -> None:
    """Net contact force (world frame, N) on each object (rows of ``out``) and on the arm (its last row),
    and whether the arm touches each object (``touch``), at the state ``data`` holds (after its forward pass)."""
    out[:] = 0.0
    touch[:] = False
    if data.ncon == 0:
        return
    f6 = np.empty(6)
    n_obj = len(scene.objects)
    for i in range(data.ncon):
        c = data.contact[i]
        if c.efc_address < 0:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        world = c.frame.reshape(3, 3).T @ f6[:3]  # the force of geom1 on geom2
        b1, b2 = int(model.geom_bodyid[c.geom[0]]), int(model.geom_bodyid[c.geom[1]])
        for body, sign, other in ((b1, -1.0, b2), (b2, 1.0, b1)):
            k = scene.body_object[body]
            if k >= 0:
                out[k] += sign * world
                if scene.arm[other]:
                    touch[k] = True
            elif scene.arm[body]:
                out[n_obj] += sign * world


def _quat_pos(q: np.ndarray) -> np.ndarray:
    """Quaternions with ``w >= 0`` (the same rotation), rows normalised."""
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def object_channels(scene: Scene, qpos: np.ndarray, qvel: np.ndarray, length: float, Omega: float) -> dict[str, np.ndarray]:
    """The nondimensional channels of every uncontrolled joint (see the module's table), from the logged
    ``qpos (N, nq)`` and ``qvel (N, nv)``."""
    out: dict[str, np.ndarray] = {}
    for j in scene.joints:
        p, v = j.qpos_adr, j.dof_adr
        if j.kind == "free":
            out[f"{j.label}:position"] = qpos[:, p : p + 3] / length
            out[f"{j.label}:{ORIENTATION}"] = _quat_pos(qpos[:, p + 3 : p + 7])
            out[f"{j.label}:velocity"] = qvel[:, v : v + 3] / (length * Omega)
            out[f"{j.label}:angular velocity"] = qvel[:, v + 3 : v + 6] / Omega
        elif j.kind == "ball":
            out[f"{j.label}:{ORIENTATION}"] = _quat_pos(qpos[:, p : p + 4])
            out[f"{j.label}:angular velocity"] = qvel[:, v : v + 3] / Omega
        elif j.kind == "hinge":
            out[f"{j.label}:angle"] = qpos[:, p : p + 1]
            out[f"{j.label}:rate"] = qvel[:, v : v + 1] / Omega
        else:
            out[f"{j.label}:position"] = qpos[:, p : p + 1] / length
            out[f"{j.label}:velocity"] = qvel[:, v : v + 1] / (length * Omega)
    return out


def is_object_channel(name: str) -> bool:
    """A channel of an uncontrolled joint (judged), not a contact force (reported) nor an arm channel."""
    return ":" in name and not name.startswith(CONTACT)


def is_velocity_channel(name: str) -> bool:
    return name.endswith((":velocity", ":angular velocity", ":rate"))


def channel_label(name: str) -> str:
    """``box position``, ``contact force on box``, ``contact force on the arm``."""
    if name.startswith(CONTACT):
        who = name.removeprefix(CONTACT)
        return "contact force on the arm" if who == "arm" else f"contact force on {who}"
    return name.replace(":", " ")


def orientation_error(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """``(N,)`` angle (rad) between two rows of unit quaternions, ``2 atan2(|v|, |w|)`` of ``q1^-1 q2 = (w, v)``
    (the same as ``2 acos |<q1, q2>|``, without its loss of precision near 0)."""
    w1, v1 = q1[:, :1], -q1[:, 1:]
    w2, v2 = q2[:, :1], q2[:, 1:]
    w = w1 * w2 - np.sum(v1 * v2, axis=1, keepdims=True)
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    return 2.0 * np.arctan2(np.linalg.norm(v, axis=1), np.abs(w[:, 0]))
