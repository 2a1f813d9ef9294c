"""Sliding-mode control with a saturation boundary layer (Eq. 28-31, sign as in docs/paper_errata.md).

With ``x = (q, qd)``, ``xdot = f(x) + B u``, ``f = (qd, M^-1 (qfrc_passive - qfrc_bias))``,
``B = (0, M^-1)`` and ``S = [diag(lambda), I]``, the sliding variable is
``sigma = lambda (q - q_ref) + (qd - qd_ref)`` and the law

    u = (S B)^-1 (-S f + S xdot_ref - K sat(sigma / Delta))
      = qfrc_bias - qfrc_passive + M (qdd_ref - lambda (qd - qd_ref) - K sat(sigma / Delta))

gives ``sigma_dot = -K sat(sigma/Delta)`` on the design model. ``lambda [T^-1]``,
``K [T^-2]``, ``Delta [T^-1]``: their pi groups are ``lambda/Omega``, ``K/Omega^2``,
``Delta/Omega`` (Eq. 31). ``M`` and the bias forces come from the *design model*.

Vectorised (``torque_batch``), ``M`` and ``C`` of the design model come from one
velocity-stage ``forward`` of a batch of it at every run's state
(:class:`equiv_bench.control.batch.BatchDynamics`), and ``M acc`` is summed over the columns
in order (the per-sample ``M @ acc`` may round differently in the last bit).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import mujoco
import numpy as np

from equiv_bench.control.base import Controller, Target
from equiv_bench.similitude.units import Dimension

if TYPE_CHECKING:
    from equiv_bench.control.batch import BatchContext


def sat(x: np.ndarray) -> np.ndarray:
    """The saturation of Eq. 30: ``x`` clipped to ``[-1, 1]``.

    ``minimum(maximum(x, -1), 1)`` is what ``np.clip`` computes, without its Python-level
    dispatch (about 3 us of a 2-element call).
    """
    return np.minimum(np.maximum(x, -1.0), 1.0)


class SlidingMode(Controller):
    """Sliding mode with boundary layer; model terms from the design model."""

    PARAMS: ClassVar = {"lambda": Dimension.of(T=-1), "K": Dimension.of(T=-2), "Delta": Dimension.of(T=-1)}
    #: The surface's slope, the switching gain and the boundary layer's width are all > 0 (Sec. V.A).
    SIGNS: ClassVar = {"lambda": "positive", "K": "positive", "Delta": "positive", "tau_max": "positive"}
    NEEDS_MODEL: ClassVar[bool] = True

    def reset(self) -> None:
        if self.design_model is None:
            raise ValueError("SlidingMode needs the design model of the system it runs on")
        self._data = mujoco.MjData(self.design_model)
        self._M = np.zeros((self.design_model.nv, self.design_model.nv))
        # Views into the design data, bound once (they stay valid for its lifetime).
        d, qi, di = self._data, self.joints.qpos_index, self.joints.dof_index
        self._qi, self._di = qi, di
        self._q, self._qd = d.qpos[qi], d.qvel[di]
        self._bias, self._passive = d.qfrc_bias[di], d.qfrc_passive[di]
        self._Mn = self._M[di, di] if isinstance(di, slice) else None
        self._views = isinstance(qi, slice) and isinstance(di, slice)

    def sliding_variable(self, q: np.ndarray, qd: np.ndarray, target: Target) -> np.ndarray:
        """``sigma = lambda (q - q_ref) + (qd - qd_ref)``."""
        return self.gains["lambda"] * (q - target.q) + (qd - target.qd)

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        m, d = self.design_model, self._data
        if self._views:
            self._q[:] = q
            self._qd[:] = qd
        else:
            d.qpos[self._qi] = q
            d.qvel[self._di] = qd
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, self._M)
        lam = self.gains["lambda"]
        qd_err = qd - target.qd
        sigma = lam * (q - target.q) + qd_err  # sliding_variable(), sharing qd - qd_ref with acc
        acc = target.qdd - lam * qd_err - self.gains["K"] * sat(sigma / self.gains["Delta"])
        if self._views:
            return (self._bias - self._passive) + self._Mn @ acc
        di = self._di
        return (d.qfrc_bias[di] - d.qfrc_passive[di]) + self._M[np.ix_(di, di)] @ acc

    def reset_batch(self, context: BatchContext) -> None:
        if self.design_model is None:
            raise ValueError("SlidingMode needs the design model of the system it runs on")
        self._design = context.dynamics(self.design_model)

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        M, C = self._design(q, qd)
        lam = self.gains["lambda"]
        qd_err = qd - target.qd
        sigma = lam * (q - target.q) + qd_err
        acc = target.qdd - lam * qd_err - self.gains["K"] * sat(sigma / self.gains["Delta"])
        return C + matvec(M, acc)


def matvec(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``M x`` for stacked ``(nsim, n, n)`` and ``(nsim, n)``: the columns summed in order, elementwise."""
    out = M[:, :, 0] * x[:, 0:1]
    for j in range(1, x.shape[1]):
        out += M[:, :, j] * x[:, j : j + 1]
    return out
