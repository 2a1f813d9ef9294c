"""The model's own position servos driven by the reference: ``ctrl = q_ref``.

A position servo (MuJoCo's ``<position>``: ``force = kp (ctrl - q) - kv qd``) carries its
feedback law and gains in the model itself, so they scale with the model (the MJCF transform
scales ``kp`` as torque per radian and ``kv`` as torque times time). The controller only writes
the reference angle, which is the same on equivalent systems: it has no parameters, and the
scaling law (Eq. 27) has nothing to map.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from equiv_bench.control.base import Controller, Target


class PositionServo(Controller):
    """``ctrl = q_ref`` (rad) on each joint's position servo."""

    PARAMS: ClassVar = {}
    OPTIONAL: ClassVar = {}
    OUTPUT: ClassVar[str] = "position"

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        return target.q

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        return np.broadcast_to(target.q, q.shape)  # the same reference for every run
