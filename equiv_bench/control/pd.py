"""PD and PID joint controllers (Eq. 32 and its PID extension), per sample and vectorised.

The vectorised laws (``torque_batch``) are the same expressions on ``(nsim, n)`` arrays,
elementwise, so each run's torque is computed by the same operations in the same order.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.similitude.units import Dimension

if TYPE_CHECKING:
    from equiv_bench.control.batch import BatchContext

#: ``K_P [M L^2 T^-2]``, ``K_D [M L^2 T^-1]`` (Eq. 32), ``K_I [M L^2 T^-3]``.
KP_DIM = Dimension.of(M=1, L=2, T=-2)
KD_DIM = Dimension.of(M=1, L=2, T=-1)
KI_DIM = Dimension.of(M=1, L=2, T=-3)


class PD(Controller):
    """``u = K_P (q_ref - q) + K_D (qd_ref - qd)``; Pi groups ``K_P/(m l^2 Omega^2)``, ``K_D/(m l^2 Omega)`` (Eq. 32)."""

    PARAMS: ClassVar = {"Kp": KP_DIM, "Kd": KD_DIM}
    SIGNS: ClassVar = {"Kp": "positive", "Kd": "nonnegative", "tau_max": "positive"}

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        return self.gains["Kp"] * (target.q - q) + self.gains["Kd"] * (target.qd - qd)

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        return self.gains["Kp"] * (target.q - q) + self.gains["Kd"] * (target.qd - qd)


class PID(Controller):
    """``u = K_P e + K_I int e dt + K_D de/dt`` with ``e = q_ref - q`` (integral by the rectangle rule).

    ``K_I`` has dimension ``M L^2 T^-3``, so its pi group is ``K_I/(m1 k1^2 Omega^3)`` (Eq. 27).
    """

    PARAMS: ClassVar = {"Kp": KP_DIM, "Ki": KI_DIM, "Kd": KD_DIM}
    SIGNS: ClassVar = {"Kp": "positive", "Ki": "nonnegative", "Kd": "nonnegative", "tau_max": "positive"}

    def reset(self) -> None:
        self._integral = np.zeros(self.n_joints)

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        e = target.q - q
        self._integral += e * dt
        return self.gains["Kp"] * e + self.gains["Ki"] * self._integral + self.gains["Kd"] * (target.qd - qd)

    def reset_batch(self, context: BatchContext) -> None:
        self._integral = np.zeros((context.nsim, self.n_joints))

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        e = target.q - q
        self._integral += e * dt
        return self.gains["Kp"] * e + self.gains["Ki"] * self._integral + self.gains["Kd"] * (target.qd - qd)
