"""Each system as a dm_control ``Environment``: a set-point task over its own MJCF.

A dm_env agent or policy runs on either system. Between two equivalent systems (scale
factors from :class:`~equiv_bench.similitude.scaling.ScaleFactors`, system 1 -> system 2):

- observations ``position`` (rad) and ``error`` are equal; ``velocity`` scales by
  ``1 / time`` (``Omega_2 / Omega_1``);
- actions (joint torques, N m) scale by ``torque``, and so do the action bounds;
- the control step, physics step and time limit scale by ``time`` (they are set in
  nondimensional time ``tau``, so equivalent environments step in lockstep);
- rewards are functions of the angle error only, so they are equal.

:class:`ScaledEnvironment` applies exactly that map to one environment, so a policy written
for system 1 drives system 2 unchanged (:func:`paired_environments` builds both), and equivalent
systems then produce the same observations at every step, to rounding.

Action bounds (:func:`torque_bounds`): each actuator's ``tau_max`` where the system gives one.
Where it does not, the bound is twice the larger of the torque that holds the arm stretched
out at ``q = 0`` against gravity (every link horizontal) and the torque that accelerates the
arm's inertia about the joint at ``Omega^2`` (one radian per unit of nondimensional time
squared): an actuator sized to lift the arm with a margin of two, and not zero for an arm
without gravity. Both are torques of the system's own parameters, so the bound scales by the
torque factor between equivalent systems. Actions are clipped to the bounds.
"""

from __future__ import annotations

import math
import os
from collections import OrderedDict
from pathlib import Path
from typing import Any, Literal

os.environ.setdefault("MUJOCO_GL", "egl")  # before dm_control imports a GL backend

import dm_env
import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from equiv_bench.errors import InputError
from equiv_bench.models import build_xml
from equiv_bench.similitude.design import Design, load_design
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.system import System, read_yaml, system_from_dict

#: The margin of the default action bound over the holding (or accelerating) torque.
BOUND_MARGIN = 2.0


def torque_bounds(system: System, physics: dm_mujoco.Physics) -> np.ndarray:
    """Per actuated joint: ``tau_max_j``, or ``BOUND_MARGIN * max(|G_j(0)|, M_jj(0) Omega^2)`` where
    the system has no limit (``G`` the gravity torques and ``M`` the mass matrix at ``q = 0``)."""
    n = system.n_joints
    model = physics.model.ptr
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # at qpos0, at rest: qfrc_bias holds the gravity torques only
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    Omega = system.value("Omega")
    default = BOUND_MARGIN * np.maximum(np.abs(data.qfrc_bias[:n]), np.diag(M)[:n] * Omega**2)
    return np.array([system.get(f"tau_max{j + 1}", float(default[j])) for j in range(n)])


def default_goal(system: System) -> np.ndarray:
    """The paper's moves: ``(pi/2, -pi/2, ...)`` for a rigid arm (Sec. VI.A), 1 rad on each hub joint of a flexible link (Sec. VI.B)."""
    if system.kind == "flexible_link":
        return np.ones(system.n_joints)
    return np.array([np.pi / 2 * (-1) ** j for j in range(system.n_joints)])


def per_joint(value: Any, n: int, where: str, key: str, what: str) -> np.ndarray:
    """``value`` as ``n`` finite numbers, one per actuated joint; anything else (a scalar
    broadcast to every joint, the wrong length, NaN) is an :class:`InputError`, not a guess."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(where, key, value, f"{n} {what} (numbers)") from None
    if a.shape != (n,) or not np.isfinite(a).all():
        raise InputError(where, key, a.tolist(), f"{n} finite {what}, one per actuated joint (shape ({n},))")
    return a


def check_action(action: Any, n: int) -> np.ndarray:
    """An action: ``n`` finite joint torques (:func:`per_joint`)."""
    return per_joint(action, n, "<action>", "action", "joint torques")


class SetPointTask(base.Task):
    """Drive the actuated joints from ``start`` to ``goal``; reward ``exp(-|goal - q|^2 / 0.1)``."""

    def __init__(self, n_joints: int, start: np.ndarray, goal: np.ndarray, bounds: np.ndarray, random: int | None = None) -> None:
        super().__init__(random=random)
        self.n = n_joints
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.bounds = np.asarray(bounds, dtype=float)

    def initialize_episode(self, physics: dm_mujoco.Physics) -> None:
        physics.data.qpos[:] = 0.0
        physics.data.qvel[:] = 0.0
        physics.data.qpos[: self.n] = self.start
        super().initialize_episode(physics)

    def action_spec(self, physics: dm_mujoco.Physics) -> specs.BoundedArray:
        """Joint torques in N m, bounded by :func:`torque_bounds`."""
        return specs.BoundedArray((self.n,), np.float64, -self.bounds, self.bounds, name="torque")

    def before_step(self, action: np.ndarray, physics: dm_mujoco.Physics) -> None:
        physics.set_control(np.clip(check_action(action, self.n), -self.bounds, self.bounds))

    def get_observation(self, physics: dm_mujoco.Physics) -> OrderedDict:
        q = physics.data.qpos[: self.n].copy()
        return OrderedDict(position=q, velocity=physics.data.qvel[: self.n].copy(), error=self.goal - q)

    def get_reward(self, physics: dm_mujoco.Physics) -> float:
        e = self.goal - physics.data.qpos[: self.n]
        return float(np.exp(-np.dot(e, e) / 0.1))


def system_of(source: System | Design | str | Path, which: Literal["system1", "system2"] = "system2") -> System:
    """A system as it is, a design's system (``which``, default the designed system 2), or a
    system or design file (told apart by a design's ``fix`` key)."""
    if isinstance(source, System):
        return source
    if isinstance(source, Design):
        return source.system1 if which == "system1" else source.system2
    if not isinstance(source, (str, os.PathLike)):
        raise InputError("<argument>", "system", type(source).__name__, "a System, a Design, or the path of a system or design file")
    path = Path(source)
    data = read_yaml(path)
    if "fix" in data and "system" in data:
        return system_of(load_design(path), which)
    return system_from_dict(data, source=str(path))


def load_environment(
    system: System | Design | str | Path,
    start: np.ndarray | None = None,
    goal: np.ndarray | None = None,
    *,
    which: Literal["system1", "system2"] = "system2",
    control_tau: float = 0.01,
    time_limit_tau: float = 25.0,
    random: int | None = None,
) -> control.Environment:
    """A dm_control Environment for a system, a design (its ``which`` system) or a system or design file.

    The control step is ``control_tau / Omega``, rounded to a whole number of the model's
    physics steps (exactly ``control_tau / (Omega h)`` for the generated models, whose
    ``Omega h`` is the same on equivalent systems); the episode lasts ``time_limit_tau / Omega``.
    ``start`` defaults to zeros, ``goal`` to :func:`default_goal`. The action spec is bounded
    by :func:`torque_bounds`.
    """
    if which not in ("system1", "system2"):
        raise InputError("<argument>", "which", which, "system1 or system2")
    for key, value in (("control_tau", control_tau), ("time_limit_tau", time_limit_tau)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < math.inf:
            raise InputError("<argument>", key, value, "a positive, finite nondimensional time")
    s = system_of(system, which)
    physics = dm_mujoco.Physics.from_xml_string(build_xml(s))
    Omega = s.value("Omega")
    h = physics.model.opt.timestep
    n_sub = round(control_tau / Omega / h)
    if n_sub < 1:
        raise InputError("<argument>", "control_tau", control_tau, f"at least one physics step ({Omega * h:.3g} in tau)")
    if time_limit_tau < control_tau:
        raise InputError("<argument>", "time_limit_tau", time_limit_tau, f"at least one control step (control_tau {control_tau:g})")
    start = np.zeros(s.n_joints) if start is None else per_joint(start, s.n_joints, "<argument>", "start", "joint angles in rad")
    goal = default_goal(s) if goal is None else per_joint(goal, s.n_joints, "<argument>", "goal", "joint angles in rad")
    task = SetPointTask(s.n_joints, start, goal, torque_bounds(s, physics), random=random)
    return control.Environment(physics, task, time_limit=time_limit_tau / Omega, n_sub_steps=n_sub)


class ScaledEnvironment(dm_env.Environment):
    """An environment of system 2 in system 1's units, for the scale factors ``scales`` (1 -> 2).

    Actions (system-1 torques) are multiplied by ``scales.torque`` before they reach system 2;
    the observed ``velocity`` is multiplied by ``scales.time`` (``position`` and ``error`` are
    angles, the reward is dimensionless: both pass unchanged). The action spec is system 2's
    bounds divided by the torque factor. A policy written for system 1 thus drives system 2.
    """

    def __init__(self, environment: control.Environment, scales: ScaleFactors) -> None:
        self.environment = environment
        self.scales = scales
        self._torque = scales.torque
        self._time = scales.time

    def _map(self, step: dm_env.TimeStep) -> dm_env.TimeStep:
        obs = OrderedDict(step.observation)
        obs["velocity"] = obs["velocity"] * self._time
        return step._replace(observation=obs)

    def reset(self) -> dm_env.TimeStep:
        return self._map(self.environment.reset())

    def step(self, action: Any) -> dm_env.TimeStep:
        return self._map(self.environment.step(check_action(action, self.environment.action_spec().shape[0]) * self._torque))

    def observation_spec(self) -> Any:
        return self.environment.observation_spec()

    def action_spec(self) -> specs.BoundedArray:
        spec = self.environment.action_spec()
        return specs.BoundedArray(spec.shape, spec.dtype, spec.minimum / self._torque, spec.maximum / self._torque, name=spec.name)

    def control_timestep(self) -> float:
        """System 2's control step expressed in system-1 seconds."""
        return self.environment.control_timestep() / self._time

    @property
    def physics(self) -> dm_mujoco.Physics:
        return self.environment.physics


def paired_environments(
    pair: Design | str | Path | tuple[System, System], start: np.ndarray | None = None, goal: np.ndarray | None = None, **kwargs: Any
) -> tuple[control.Environment, ScaledEnvironment]:
    """System 1's environment, and system 2's seen in system 1's units (:class:`ScaledEnvironment`).

    ``pair`` is a design (or a design file) or two systems (the scale factors are those between their nominal base
    values). Both environments take the same actions and, for equivalent systems, give the same
    observations and rewards at every step to rounding. ``kwargs`` go to :func:`load_environment`.
    """
    if isinstance(pair, (str, Path)):
        pair = load_design(pair)
    if isinstance(pair, Design):
        s1, s2 = pair.system1, pair.system2
    elif isinstance(pair, tuple) and len(pair) == 2 and all(isinstance(s, System) for s in pair):
        s1, s2 = pair
    else:
        raise InputError("<argument>", "pair", type(pair).__name__, "a design, a design file, or two systems (system1, system2)")
    scales = ScaleFactors.of_systems(s1, s2)
    env1 = load_environment(s1, start, goal, **kwargs)
    env2 = load_environment(s2, start, goal, **kwargs)
    return env1, ScaledEnvironment(env2, scales)
