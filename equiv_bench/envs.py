"""Each system as a dm_control ``Environment``: a set-point task over its own MJCF.

A dm_env agent or policy runs on either system. Between two equivalent systems (scale
factors from :class:`~equiv_bench.similitude.scaling.ScaleFactors`, system 1 -> system 2):

- observations ``position`` (rad) and ``error`` are equal; ``velocity`` scales by
  ``1 / time`` (``Omega_2 / Omega_1``);
- actions (joint torques, N m) scale by ``torque``;
- the control step, physics step and time limit scale by ``time`` (they are set in
  nondimensional time ``tau``, so equivalent environments step in lockstep);
- rewards are functions of the angle error only, so they are equal.
"""

from __future__ import annotations

import os
from collections import OrderedDict

os.environ.setdefault("MUJOCO_GL", "egl")  # before dm_control imports a GL backend

import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_control.suite import base

from equiv_bench.models import build_xml
from equiv_bench.similitude.system import System


class SetPointTask(base.Task):
    """Drive the actuated joints from ``start`` to ``goal``; reward ``exp(-|goal - q|^2 / 0.1)``."""

    def __init__(self, n_joints: int, start: np.ndarray, goal: np.ndarray, random: int | None = None) -> None:
        super().__init__(random=random)
        self.n = n_joints
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)

    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        physics.data.qpos[:] = 0.0
        physics.data.qvel[:] = 0.0
        physics.data.qpos[: self.n] = self.start
        super().initialize_episode(physics)

    def get_observation(self, physics: dm_mujoco.Physics) -> OrderedDict:
        q = physics.data.qpos[: self.n].copy()
        return OrderedDict(position=q, velocity=physics.data.qvel[: self.n].copy(), error=self.goal - q)

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        e = self.goal - physics.data.qpos[: self.n]
        return float(np.exp(-np.dot(e, e) / 0.1))


def load_environment(
    system: System,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    control_tau: float = 0.01,
    time_limit_tau: float = 25.0,
    random: int | None = None,
) -> control.Environment:
    """A dm_control Environment for ``system`` whose control step is ``control_tau / Omega``.

    The physics step is the model's default; the control step is rounded to a whole number of
    physics steps (exactly ``control_tau / (Omega h)`` for the generated models, whose
    ``Omega h`` is the same on equivalent systems).
    """
    physics = dm_mujoco.Physics.from_xml_string(build_xml(system))
    Omega = system.value("Omega")
    h = physics.model.opt.timestep
    n_sub = max(1, round(control_tau / Omega / h))
    task = SetPointTask(system.n_joints, start, goal, random=random)
    return control.Environment(physics, task, time_limit=time_limit_tau / Omega, n_sub_steps=n_sub)
