"""The controller interface, and the scaling law that maps a controller between systems.

A controller declares the dimension of each of its parameters in ``PARAMS``. The scaling
law (Eq. 27) then maps any controller designed on one system to the equivalent system with
no hand-written conversion: ``phi_2 = phi_1 * prod_k r_k^e_k`` for ``phi`` of dimension
``prod_k D(b_k)^e_k`` (:meth:`ScaleFactors.factor`).

To add a controller of your own, subclass :class:`Controller`, declare ``PARAMS`` and write
:meth:`Controller.torque`; name it in an experiment as ``kind: "package.module:ClassName"``
(or register it in :data:`equiv_bench.control.CONTROLLERS`).

Sweeps and sensitivity analyses run many as-built plants at once on ``mujoco.batch``; a law
takes part by also writing :meth:`Controller.torque_batch` (the same law on ``(nsim, n)``
arrays, in numpy) and, if it keeps state or needs model terms, :meth:`Controller.reset_batch`.
A law without ``torque_batch`` keeps the per-sample Python loop, with the same results.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import mujoco
import numpy as np

from equiv_bench.control.joints import JointMap
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import TORQUE, Dimension

if TYPE_CHECKING:
    from equiv_bench.control.batch import BatchContext


@dataclass(frozen=True)
class Target:
    """The reference at one instant, in the system's own units: rad, rad/s, rad/s^2."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


class Controller(ABC):
    """A joint-torque feedback law ``u = torque(t, q, qd, target)``.

    Parameters
    ----------
    gains
        Every name in ``PARAMS`` (and any of ``OPTIONAL``), SI values, one per actuated joint.
    design_model
        The nominal MuJoCo model of the system the controller runs on (model-based laws use
        its ``M(q)`` and bias forces); it need not be the plant.
    joints
        Where the controlled joints are in ``design_model`` (default: the first ``n_joints``
        joints and dofs, as in the generated models).
    """

    #: Parameter name -> dimension (Eq. 27). Every one is required.
    PARAMS: ClassVar[dict[str, Dimension]] = {}
    #: Optional parameter name -> dimension. ``tau_max`` clips the torque of every law.
    OPTIONAL: ClassVar[dict[str, Dimension]] = {"tau_max": TORQUE}
    #: Sign each parameter must have, ``"positive"`` (> 0) or ``"nonnegative"`` (>= 0); a
    #: parameter not listed may have any sign. Checked when an experiment file is read.
    SIGNS: ClassVar[dict[str, str]] = {"tau_max": "positive"}
    #: Whether the law needs ``design_model``.
    NEEDS_MODEL: ClassVar[bool] = False
    #: Names of internal signals (each ``(n_joints,)``) in ``self.last`` that runs log.
    logged: ClassVar[tuple[str, ...]] = ()
    #: What the output is: ``torque`` (N m, for torque motors) or ``position`` (rad, the
    #: command of position servos, :class:`~equiv_bench.control.servo.PositionServo`).
    OUTPUT: ClassVar[str] = "torque"

    def __init__(
        self,
        gains: Mapping[str, np.ndarray],
        n_joints: int,
        design_model: mujoco.MjModel | None = None,
        *,
        joints: JointMap | None = None,
    ) -> None:
        self.gains = {k: np.broadcast_to(np.asarray(v, dtype=float), (n_joints,)).copy() for k, v in gains.items()}
        self.n_joints = n_joints
        self.design_model = design_model
        self.joints = joints if joints is not None else JointMap.first(n_joints)
        self._tau_max = self.gains.get("tau_max")
        self.reset()

    @classmethod
    def dimensions(cls) -> dict[str, Dimension]:
        return cls.PARAMS | cls.OPTIONAL

    def reset(self) -> None:  # noqa: B027 - stateless laws need no reset
        """Clear internal state (integrators) before a run."""

    @abstractmethod
    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        """Joint torques (N m) at time ``t``; ``dt`` is the time since the previous call.

        ``q``, ``qd`` and the target's arrays are read-only views, valid during the call only.
        """

    def __call__(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        u = self.torque(t, q, qd, target, dt)
        if self._tau_max is not None:
            u = np.clip(u, -self._tau_max, self._tau_max)
        return u

    # ------------------------------------------------------------ many runs at once (optional)
    def reset_batch(self, context: BatchContext) -> None:  # noqa: B027 - stateless, model-free laws need nothing
        """Prepare to drive ``context.nsim`` runs at once (before every batched run).

        Allocate per-run state here as ``(context.nsim, n_joints)`` arrays (a PID's integral),
        and ask ``context`` for the model terms the law needs: ``context.dynamics(self.design_model)``
        gives ``M(q)`` and ``C(q, qd) = qfrc_bias - qfrc_passive`` of the design model at every
        run's state, by one ``mujoco.batch`` call per evaluation (:mod:`equiv_bench.control.batch`).
        """

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        """Joint torques of ``nsim`` runs at once, ``(nsim, n_joints)`` N m: the law of :meth:`torque`, vectorised.

        ``q`` and ``qd`` are ``(nsim, n_joints)`` read-only views of the runs' states, valid during
        the call only; ``t``, ``dt`` and ``target`` (``(n_joints,)`` arrays) are common to every
        run. The result must equal :meth:`torque` run by run to rounding (the sweeps' tests check
        every shipped law). Not implemented by default: such a law runs per sample.
        """
        raise NotImplementedError(f"{type(self).__name__} has no vectorised law (torque_batch)")

    def call_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        """:meth:`torque_batch` clipped to ``tau_max``, as :meth:`__call__` clips :meth:`torque`."""
        u = self.torque_batch(t, q, qd, target, dt)
        if self._tau_max is not None:
            u = np.minimum(np.maximum(u, -self._tau_max), self._tau_max)
        return u

    @classmethod
    def vectorised(cls) -> bool:
        """Whether the law runs on a batch (it defines :meth:`torque_batch`)."""
        return cls.torque_batch is not Controller.torque_batch


def scale_gains(cls: type[Controller], gains: Mapping[str, np.ndarray], scales: ScaleFactors) -> dict[str, np.ndarray]:
    """Gains for the equivalent system: each times the factor of its declared dimension (Eq. 27)."""
    dims = cls.dimensions()
    return {k: np.asarray(v, dtype=float) * scales.factor(dims[k]) for k, v in gains.items()}
