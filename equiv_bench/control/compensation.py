"""Double-inverse-dynamics compensation of pi-group errors (Sec. IV.B, Eq. 21-26).

The plant is the as-built (errant) arm, ``Mbar qdd + Cbar = F``; the desired dynamics are
the equivalent system's, ``M qdd + C = w``. With ``w`` the output of any inner controller,

    F = Mbar M^-1 (w - C) + Cbar                                   (Eq. 25, NOTES.md)

makes the plant follow the desired dynamics from ``w`` to ``q``. ``C`` holds Coriolis,
centripetal, gravity and friction terms: MuJoCo's ``qfrc_bias - qfrc_passive``. Both sides
come from MuJoCo models at the current state. The extra effort is
``F_x = F - w`` (Eq. 26); it is logged, and compared with the actuator limits.

Compensation is exact in discrete time only if the plant's damping is integrated explicitly,
like the compensation computed at the start of the step (see ``simulation.integrator``).

Vectorised (``torque_batch``, when the inner law is): ``M``, ``C`` of the desired (design)
model and ``Mbar``, ``Cbar`` of each run's as-built plant come from batches of those models
(:mod:`equiv_bench.control.batch`), and ``np.linalg.solve`` solves every run's system at once
(the same LAPACK call per run as the per-sample law).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import mujoco
import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.control.sliding_mode import matvec

if TYPE_CHECKING:
    from equiv_bench.control.batch import BatchContext


class _Dynamics:
    """``M(q)`` and ``C(q, qd)`` of one MuJoCo model, evaluated on its own MjData."""

    def __init__(self, model: mujoco.MjModel, n: int) -> None:
        self.model, self.data, self.n = model, mujoco.MjData(model), n
        self.M = np.zeros((model.nv, model.nv))

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d, n = self.data, self.n
        d.qpos[:n], d.qvel[:n] = q, qd
        mujoco.mj_forward(self.model, d)
        mujoco.mj_fullM(self.model, d, self.M)
        return self.M[:n, :n], (d.qfrc_bias - d.qfrc_passive)[:n]


class Compensated(Controller):
    """Any controller wrapped in the compensation of Eq. 25; logs ``compensation = F - w`` (Eq. 26)."""

    PARAMS: ClassVar = {}
    logged: ClassVar[tuple[str, ...]] = ("compensation", "inner")

    def __init__(self, inner: Controller, desired_model: mujoco.MjModel, built_model: mujoco.MjModel) -> None:
        self.inner = inner
        n = inner.n_joints
        self.desired = _Dynamics(desired_model, n)
        self.built = _Dynamics(built_model, n)
        super().__init__({}, n)
        self.last = {"compensation": np.zeros(n), "inner": np.zeros(n)}

    def reset(self) -> None:
        if hasattr(self, "inner"):
            self.inner.reset()

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        w = self.inner(t, q, qd, target, dt)
        M, C = self.desired(q, qd)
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

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        w = self.inner.call_batch(t, q, qd, target, dt)
        M, C = self._desired_batch(q, qd)
        Mbar, Cbar = self._built_batch(q, qd)
        F = matvec(Mbar, np.linalg.solve(M, (w - C)[:, :, None])[:, :, 0]) + Cbar
        self.last = {"compensation": F - w, "inner": w}
        return F
