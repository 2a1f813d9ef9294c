"""What a vectorised law sees when many plants run at once on ``mujoco.batch``.

A controller that implements :meth:`~equiv_bench.control.base.Controller.torque_batch` computes
its law for ``nsim`` runs at once, from ``(nsim, n)`` arrays of joint angles and rates, in
numpy. A model-based law gets its model terms from a :class:`BatchDynamics`: a second
``mujoco.batch.Batch`` of the model it needs (the design model, or each run's as-built plant),
set to the ``nsim`` states and evaluated by one velocity-stage ``forward`` (positions and
velocities only: the mass matrix and the bias and passive forces, no accelerations):

    M(q) = the n x n block of the actuated joints of MuJoCo's mass matrix (``MjData.M``, CSR)
    C(q, qd) = qfrc_bias - qfrc_passive (Coriolis, centripetal, gravity, springs, damping)

exactly what the per-sample laws compute with ``mj_forward`` and ``mj_fullM`` on their own
``MjData`` (the values are copied, not recomputed: every entry is bit-identical). As there,
only the actuated joints are set; every other coordinate stays at the model's ``qpos0`` and
rests (a flexible link's design model is evaluated with the beam straight).

Where the plant's own terms are the ones wanted (the compensation of Eq. 25 needs the as-built
plant's ``Mbar``, ``Cbar``) and the plant has no coordinate other than the actuated joints, the
runner can hand over the plant batch's own velocity stage, computed at the end of each step of
a persistent batch at no extra cost (:meth:`BatchContext.plant_dynamics`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import mujoco.batch
import numpy as np

_VEL = mujoco.mjtStage.mjSTAGE_VEL


def dense_index(model: mujoco.MjModel, n: int) -> np.ndarray:
    """Indices into ``MjData.M`` (CSR) of the dense ``n x n`` block, ``model.nM`` for a structural zero.

    ``M_rowadr``, ``M_rownnz`` and ``M_colind`` hold the lower triangle row by row; ``mj_fullM``
    mirrors it, and so does this index.
    """
    idx = np.full((n, n), model.nM, dtype=np.intp)
    for i in range(min(n, model.nv)):
        start = model.M_rowadr[i]
        for a in range(model.M_rownnz[i]):
            j = model.M_colind[start + a]
            if j < n:
                idx[i, j] = idx[j, i] = start + a
    return idx


class BatchDynamics:
    """``M(q)`` and ``C(q, qd)`` of one model (or one model per run) at ``nsim`` states at once.

    Parameters
    ----------
    models
        One ``MjModel`` for every run (a design model), or one per run (``set_models``; each
        must have the layout of the first).
    nsim, n
        Runs, and actuated joints (the first ``n`` coordinates).
    nthread
        Threads of the batch (the caller's included).
    """

    def __init__(self, models: mujoco.MjModel | Sequence[mujoco.MjModel], nsim: int, n: int, nthread: int = 1) -> None:
        per_run = not isinstance(models, mujoco.MjModel)
        first = models[0] if per_run else models  # type: ignore[index]
        self.n, self.nsim = n, nsim
        self.batch = mujoco.batch.Batch(first, nsim, nthread)
        if per_run:
            if len(models) != nsim:  # type: ignore[arg-type]
                raise ValueError(f"{len(models)} models for {nsim} runs")  # type: ignore[arg-type]
            self.batch.set_models(list(models))  # type: ignore[arg-type]
        self.batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)  # qpos0, at rest: as a new MjData
        self._qpos, self._qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self._M, self._bias, self._passive = self.batch.bind("M"), self.batch.bind("qfrc_bias"), self.batch.bind("qfrc_passive")
        self._flat = dense_index(first, n).ravel()
        self._padded = np.zeros((nsim, first.nM + 1))  # a trailing zero for the structural zeros

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M, C)``: ``(nsim, n, n)`` and ``(nsim, n)`` at the states ``q``, ``qd`` (each ``(nsim, n)``)."""
        n = self.n
        self._qpos[:, :n] = q
        self._qvel[:, :n] = qd
        self.batch.forward(stage=_VEL)
        return self._terms()

    def _terms(self) -> tuple[np.ndarray, np.ndarray]:
        n, padded = self.n, self._padded
        padded[:, :-1] = self._M
        M = padded[:, self._flat].reshape(self.nsim, n, n)
        return M, self._bias[:, :n] - self._passive[:, :n]


class PlantDynamics(BatchDynamics):
    """The plant batch's own ``M`` and ``C``, from the velocity stage it computed at the end of its last step.

    Equal to a :class:`BatchDynamics` of the plants when the plant has no coordinate but the
    actuated joints (tested); the runner checks that the states it is called with are the
    plant's own.
    """

    def __init__(self, plant: mujoco.batch.Batch, model: mujoco.MjModel, n: int) -> None:
        self.n, self.nsim, self.batch = n, plant.nsim, plant
        self._qpos, self._qvel = plant.bind("qpos"), plant.bind("qvel")
        self._M, self._bias, self._passive = plant.bind("M"), plant.bind("qfrc_bias"), plant.bind("qfrc_passive")
        self._flat = dense_index(model, n).ravel()
        self._padded = np.zeros((plant.nsim, model.nM + 1))

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._terms()


@dataclass
class BatchContext:
    """The runs a vectorised law is about to drive: handed to ``Controller.reset_batch``.

    ``plants`` are the ``nsim`` as-built plant models, in run order. A law asks for the model
    terms it needs: :meth:`dynamics` of its design model, :meth:`plant_dynamics` of the plants.
    """

    plants: Sequence[mujoco.MjModel]
    n_joints: int
    nthread: int = 1
    #: Whether the plant batch can give its own terms (no coordinate but the actuated joints; set by the runner).
    plant_terms_free: bool = False
    wants_plant_terms: bool = field(default=False, init=False)
    _plant_batch: Any = field(default=None, init=False, repr=False)

    @property
    def nsim(self) -> int:
        return len(self.plants)

    def dynamics(self, model: mujoco.MjModel | Sequence[mujoco.MjModel]) -> BatchDynamics:
        """``M`` and ``C`` of ``model`` (one for all runs, or one per run) at the runs' states."""
        return BatchDynamics(model, self.nsim, self.n_joints, self.nthread)

    def plant_dynamics(self) -> BatchDynamics:
        """``M`` and ``C`` of each run's as-built plant at its state (what Eq. 25 calls ``Mbar``, ``Cbar``)."""
        if not self.plant_terms_free:
            return self.dynamics(self.plants)
        self.wants_plant_terms = True
        return _Deferred(self)  # type: ignore[return-value]


class _Deferred:
    """The plant's own terms, bound once the runner has made the (persistent) plant batch."""

    def __init__(self, context: BatchContext) -> None:
        self._context = context
        self._dynamics: PlantDynamics | None = None

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._dynamics is None:
            ctx = self._context
            self._dynamics = PlantDynamics(ctx._plant_batch, ctx.plants[0], ctx.n_joints)
        return self._dynamics(q, qd)
