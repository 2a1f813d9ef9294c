"""Joint references in nondimensional time: a set-point, or a minimum-jerk move then hold.

A move may pass through via points (``min_jerk: {via: [...]}``, a pick-and-place's approach, grasp,
lift, carry, release): it is then a chain of minimum-jerk segments of equal duration, each from
rest to rest.

A reference gives ``q_hat(tau)`` (angles are already dimensionless) and its tau-derivatives;
:meth:`JointReference.target` turns them into one system's units with ``qd = Omega dq/dtau``
and ``qdd = Omega^2 d2q/dtau2``, so both systems follow the same nondimensional reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equiv_bench.control.base import Target


@dataclass(frozen=True)
class JointReference:
    """``q(tau)``: from ``start`` to ``goal``; a step at ``tau = 0`` when ``move_tau`` is 0."""

    start: np.ndarray
    goal: np.ndarray
    move_tau: float = 0.0  #: duration of the minimum-jerk move, nondimensional
    via: tuple[np.ndarray, ...] = ()  #: points the move stops at on its way, in order (segments of equal duration)

    def nondimensional(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, dq/dtau, d2q/dtau2)`` at ``tau``."""
        if self.move_tau <= 0 or tau >= self.move_tau:
            z = np.zeros_like(self.goal)
            return self.goal.copy(), z, z.copy()
        points = (self.start, *self.via, self.goal)
        segments = len(points) - 1
        span = self.move_tau / segments
        k = min(int(max(tau, 0.0) / span), segments - 1)
        s = (max(tau, 0.0) - k * span) / span
        start = points[k]
        delta = points[k + 1] - start
        pos = 10 * s**3 - 15 * s**4 + 6 * s**5
        vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / span
        acc = (60 * s - 180 * s**2 + 120 * s**3) / span**2
        return start + delta * pos, delta * vel, delta * acc

    def __post_init__(self) -> None:
        zero = np.zeros_like(self.goal, dtype=float)
        object.__setattr__(self, "_hold", Target(q=np.asarray(self.goal, dtype=float), qd=zero, qdd=zero))

    def target(self, t: float, Omega: float) -> Target:
        """The reference at a system's own time ``t`` (s), in its units (read-only arrays)."""
        tau = Omega * t
        if self.move_tau <= 0 or tau >= self.move_tau:
            return self._hold  # type: ignore[attr-defined]
        q, dq, ddq = self.nondimensional(tau)
        return Target(q=q, qd=Omega * dq, qdd=Omega**2 * ddq)
