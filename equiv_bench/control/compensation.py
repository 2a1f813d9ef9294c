"""Double-inverse-dynamics compensation of pi-group errors (Sec. IV.B, Eq. 21-26).

The plant is the as-built (errant) arm, ``Mbar qdd + Cbar = F``; the desired dynamics are
the equivalent system's, ``M qdd + C = w``. With ``w`` the output of any inner controller,

    F = Mbar M^-1 (w - C) + Cbar                                   (Eq. 25, docs/paper_errata.md)

makes the plant follow the desired dynamics from ``w`` to ``q``. ``C`` holds Coriolis,
centripetal, gravity and friction terms: MuJoCo's ``qfrc_bias - qfrc_passive``. Both sides
come from MuJoCo models at the current state. The extra effort is
``F_x = F - w`` (Eq. 26); it is logged, and compared with the actuator limits.

Compensation is exact in discrete time only if the plant's damping is integrated explicitly,
like the compensation computed at the start of the step (see ``simulation.integrator``).

Coulomb friction (``frictionloss``) is a constraint force in MuJoCo, not a passive one, so
``C`` cannot hold it. When the as-built model has any, the second inverse dynamics is MuJoCo's
own: ``F = mj_inverse(built, q, qd, qacc = M^-1 (w - C))``, the force that gives the desired
acceleration with the constraint forces included (the same ``Mbar qdd + Cbar`` otherwise).
Vectorised (``torque_batch``, when the inner law is): ``M``, ``C`` of the desired (design)
model and ``Mbar``, ``Cbar`` of each run's as-built plant come from batches of those models
(:mod:`equiv_bench.control.batch`), and ``np.linalg.solve`` solves every run's system at once
(the same LAPACK call per run as the per-sample law). A run whose as-built plant has friction
loss gets its ``F`` from ``mj_inverse`` of that plant, as the per-sample law does (one call per
such run and step, on its own ``MjData``: ``mujoco.batch`` has no inverse dynamics).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import mujoco
import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.control.joints import JointMap
from equiv_bench.control.sliding_mode import matvec

if TYPE_CHECKING:
    from equiv_bench.control.batch import BatchContext


class _Dynamics:
    """``M(q)`` and ``C(q, qd)`` of one MuJoCo model at the controlled joints, evaluated on its own MjData."""

    def __init__(self, model: mujoco.MjModel, joints: JointMap) -> None:
        self.model, self.data = model, mujoco.MjData(model)
        self.qi, self.di = joints.qpos_index, joints.dof_index
        self.block = (self.di, self.di) if isinstance(self.di, slice) else np.ix_(self.di, self.di)
        self.M = np.zeros((model.nv, model.nv))
        self.has_friction = bool(np.any(model.dof_frictionloss > 0))

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        d.qpos[self.qi], d.qvel[self.di] = q, qd
        mujoco.mj_forward(self.model, d)
        mujoco.mj_fullM(self.model, d, self.M)
        return self.M[self.block], (d.qfrc_bias - d.qfrc_passive)[self.di]

    def inverse(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """MuJoCo's inverse dynamics, constraint forces (friction loss) included: the force that gives ``qdd``."""
        d = self.data
        d.qpos[self.qi], d.qvel[self.di], d.qacc[self.di] = q, qd, qdd
        mujoco.mj_inverse(self.model, d)
        return d.qfrc_inverse[self.di].copy()


class Compensated(Controller):
    """Any controller wrapped in the compensation of Eq. 25; logs ``compensation = F - w`` (Eq. 26)."""

    PARAMS: ClassVar = {}
    logged: ClassVar[tuple[str, ...]] = ("compensation", "inner")

    def __init__(self, inner: Controller, desired_model: mujoco.MjModel, built_model: mujoco.MjModel) -> None:
        self.inner = inner
        n = inner.n_joints
        self.desired = _Dynamics(desired_model, inner.joints)
        self.built = _Dynamics(built_model, inner.joints)
        super().__init__({}, n, joints=inner.joints)
        self.last = {"compensation": np.zeros(n), "inner": np.zeros(n)}

    def reset(self) -> None:
        if hasattr(self, "inner"):
            self.inner.reset()

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        w = self.inner(t, q, qd, target, dt)
        M, C = self.desired(q, qd)
        if self.built.has_friction:
            F = self.built.inverse(q, qd, np.linalg.solve(M, w - C))
        else:
            Mbar, Cbar = self.built(q, qd)
            F = Mbar @ np.linalg.solve(M, w - C) + Cbar
        self.last = {"compensation": F - w, "inner": w}
        return F

    def reset_batch(self, context: BatchContext) -> None:
        if not self.inner.vectorised():
            raise ValueError(f"{type(self.inner).__name__} has no vectorised law (torque_batch)")
        self.inner.reset_batch(context)
        self._desired_batch = context.dynamics(self.desired.model)
        self._built_batch = context.plant_dynamics()
        self._inverse_runs = [
            (i, _Dynamics(plant, self.inner.joints)) for i, plant in enumerate(context.plants) if np.any(plant.dof_frictionloss > 0)
        ]

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        w = self.inner.call_batch(t, q, qd, target, dt)
        M, C = self._desired_batch(q, qd)
        Mbar, Cbar = self._built_batch(q, qd)
        qdd = np.linalg.solve(M, (w - C)[:, :, None])[:, :, 0]
        F = matvec(Mbar, qdd) + Cbar
        for i, built in self._inverse_runs:  # Coulomb friction: MuJoCo's inverse dynamics of that plant
            F[i] = built.inverse(q[i], qd[i], qdd[i])
        self.last = {"compensation": F - w, "inner": w}
        return F
