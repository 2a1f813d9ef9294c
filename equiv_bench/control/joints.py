"""Which joints a controller drives: their ``qpos`` and ``qvel`` addresses and the actuators it writes.

The generated models put the actuated joints first (``joint1 .. jointn`` at ``qpos[0:n]``,
driven by ``motor1 .. motorn`` at ``ctrl[0:n]``, :func:`JointMap.first`); an arbitrary MJCF
arm names its joints (:func:`JointMap.of_model`). Addresses that form a contiguous range are
kept as slices, so the closed loop reads and writes MjData through views (no copies).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np


def as_index(indices: Sequence[int]) -> slice | np.ndarray:
    """A slice for ``a, a+1, ..., b-1``, else an integer array."""
    idx = [int(i) for i in indices]
    if idx and idx == list(range(idx[0], idx[0] + len(idx))):
        return slice(idx[0], idx[0] + len(idx))
    return np.asarray(idx, dtype=int)


@dataclass(frozen=True)
class JointMap:
    """The controlled joints of a model, in the controller's order."""

    names: tuple[str, ...]
    qpos: tuple[int, ...]  #: ``qpos`` address of each joint
    dofs: tuple[int, ...]  #: ``qvel`` (dof) address of each joint
    actuators: tuple[int, ...]  #: the actuator (``ctrl`` index) that carries each joint's command

    @property
    def n(self) -> int:
        return len(self.names)

    @classmethod
    def first(cls, n: int) -> JointMap:
        """``joint1 .. jointn`` at addresses ``0 .. n-1``, driven by actuators ``0 .. n-1`` (the generated models)."""
        return cls(tuple(f"joint{j + 1}" for j in range(n)), tuple(range(n)), tuple(range(n)), tuple(range(n)))

    @classmethod
    def of_model(cls, model: mujoco.MjModel, names: Sequence[str], actuators: Sequence[int]) -> JointMap:
        """The named joints of ``model`` (each a hinge) with the given actuators."""
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
        return cls(
            tuple(names),
            tuple(int(model.jnt_qposadr[j]) for j in ids),
            tuple(int(model.jnt_dofadr[j]) for j in ids),
            tuple(int(a) for a in actuators),
        )

    @property
    def qpos_index(self) -> slice | np.ndarray:
        return as_index(self.qpos)

    @property
    def dof_index(self) -> slice | np.ndarray:
        return as_index(self.dofs)

    @property
    def ctrl_index(self) -> slice | np.ndarray:
        return as_index(self.actuators)

    def covers_all_dofs(self, model: mujoco.MjModel) -> bool:
        """Whether the joints are every degree of freedom of ``model`` (model-based laws need it)."""
        return sorted(self.dofs) == list(range(model.nv))
