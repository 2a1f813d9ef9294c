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
only the actuated joints are set (at their addresses, :class:`~equiv_bench.control.joints.JointMap`;
the generated models' first ``n``); every other coordinate stays at the model's ``qpos0`` and
rests (a flexible link's design model is evaluated with the beam straight).

A law that needs each run's as-built plant terms (the compensation of Eq. 25: ``Mbar``,
``Cbar``) gets them from a batch of the plants. (A persistent plant batch stepped with
``stage=mjSTAGE_VEL`` would give them at no extra forward, but its one ``MjData`` per run made
every step 30-90% dearer than the forward it saves, on the rigid arm at 1,024 runs: measured
2026-12-14, docs/tolerances.md.)

The batch evaluates a copy of the model with constraints, contacts and sensors switched off
(none of them enters ``M``, the bias or the passive forces; a fifth of a forward's cost on the
rigid arm), after checking that the copy gives the model's terms bit for bit at random states;
a model for which it does not (a fluid model, say) is evaluated as it is.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import mujoco.batch
import numpy as np

from equiv_bench.control.joints import JointMap

_VEL = mujoco.mjtStage.mjSTAGE_VEL
#: Switched off in the copy that evaluates the terms: what only constraint rows and sensors need.
_TERMS_ONLY = (
    mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    | mujoco.mjtDisableBit.mjDSBL_CONTACT
    | mujoco.mjtDisableBit.mjDSBL_SENSOR
    | mujoco.mjtDisableBit.mjDSBL_MIDPHASE
)
#: Random states at which the lean copy is checked against the model.
_CHECK_STATES = 8
#: Model arrays that only name things (never read by the physics).
_METADATA = ("name_", "text_", "names", "paths", "numeric_")


def constraint_free(model: mujoco.MjModel) -> bool:
    """Whether no step of ``model`` can ever have a constraint row (so the solver, and ``stat``, are never used).

    Conservative: no equality, limit, friction loss, flex or contact pair, and no two geoms
    of different bodies whose ``contype``/``conaffinity`` let them collide.
    """
    off = model.opt.disableflags
    if off & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT:
        return True
    if model.neq or model.npair or model.nflex or model.jnt_limited.any() or model.tendon_limited.any():
        return False
    if (model.dof_frictionloss > 0).any() or (model.tendon_frictionloss > 0).any():
        return False
    if off & mujoco.mjtDisableBit.mjDSBL_CONTACT:
        return True
    collides = (model.geom_contype[:, None] & model.geom_conaffinity[None, :]) | (
        model.geom_conaffinity[:, None] & model.geom_contype[None, :]
    )
    same_body = model.geom_bodyid[:, None] == model.geom_bodyid[None, :]
    return not (collides.astype(bool) & ~same_body).any()


def _option_names(model: mujoco.MjModel) -> list[str]:
    return [n for n in dir(model.opt) if not n.startswith("_") and not callable(getattr(model.opt, n))]


def load_models(batch: mujoco.batch.Batch, models: Sequence[mujoco.MjModel]) -> str:
    """Run simulation ``i`` of ``batch`` (made on ``models[0]``) on ``models[i]``; say how.

    ``expand``: every model array and option (``opt.gravity``, ...) that differs from ``models[0]`` becomes a per-simulation field
    holding each model's values, so every simulation runs on an exact copy of its model that
    shares everything else with the batch's (much faster than ``set_models`` for many models:
    one model in cache instead of ``nsim``). Used when the models have one layout, every differing
    array can be expanded, and no constraint can arise (``MjModel.stat``, which cannot be
    expanded, then never enters the physics). Otherwise ``set_models``, the models themselves.
    """
    base = models[0]
    if len(models) == 1 or all(m is base for m in models):
        return "one model"
    names = [f for f in dir(base) if not f.startswith(("_", *_METADATA)) and isinstance(getattr(base, f, None), np.ndarray)]
    differing: dict[str, np.ndarray] = {}
    expandable = constraint_free(base)
    for name in names:
        ref = getattr(base, name)
        values = [getattr(m, name) for m in models]
        if any(v.shape != ref.shape for v in values):
            expandable = False
            break
        stacked = np.stack(values)
        if not np.array_equal(stacked, np.broadcast_to(ref, stacked.shape), equal_nan=True):
            differing[name] = stacked
    for name in _option_names(base) if expandable else ():  # MjOption: gravity, wind, density, ... as 'opt.<name>'
        ref = np.asarray(getattr(base.opt, name))
        stacked = np.stack([np.asarray(getattr(m.opt, name)) for m in models])
        if not np.array_equal(stacked, np.broadcast_to(ref, stacked.shape), equal_nan=True):
            differing[f"opt.{name}"] = stacked
    if expandable and all(name in mujoco.batch.MODEL_FIELDS for name in differing):
        for name, stacked in differing.items():
            batch.expand(name)[:] = stacked
        return f"expand ({len(differing)} fields)"
    batch.set_models(list(models))
    return "set_models"


def dense_index(model: mujoco.MjModel, n: int, dofs: Sequence[int] | None = None) -> np.ndarray:
    """Indices into ``MjData.M`` (CSR) of the dense ``n x n`` block of the controlled dofs (default the
    first ``n``, in the controller's order), ``model.nM`` for a structural zero.

    ``M_rowadr``, ``M_rownnz`` and ``M_colind`` hold the lower triangle row by row; ``mj_fullM``
    mirrors it, and so does this index.
    """
    order = list(dofs) if dofs is not None else list(range(n))
    where = {d: k for k, d in enumerate(order)}
    idx = np.full((n, n), model.nM, dtype=np.intp)
    for i in range(model.nv):
        start = model.M_rowadr[i]
        for a in range(model.M_rownnz[i]):
            j = model.M_colind[start + a]
            if i in where and j in where:
                idx[where[i], where[j]] = idx[where[j], where[i]] = start + a
    return idx


def _terms_of(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
    n = len(q)
    mujoco.mj_resetData(model, data)
    data.qpos[:n], data.qvel[:n] = q, qd
    mujoco.mj_forward(model, data)
    return data.M.copy(), data.qfrc_bias.copy(), data.qfrc_passive.copy()


def terms_model(model: mujoco.MjModel, n: int) -> mujoco.MjModel:
    """A copy of ``model`` with constraints, contacts and sensors off, if it gives the same ``M``, bias and passive forces.

    Checked bit for bit at :data:`_CHECK_STATES` random states of the ``n`` actuated joints
    (angles in +-pi, rates of a few rad/s); otherwise ``model`` itself.
    """
    lean = copy.copy(model)
    lean.opt.disableflags |= _TERMS_ONLY
    if lean.opt.disableflags == model.opt.disableflags:
        return model
    rng = np.random.default_rng(0)
    d_model, d_lean = mujoco.MjData(model), mujoco.MjData(lean)
    for _ in range(_CHECK_STATES):
        q, qd = rng.uniform(-np.pi, np.pi, n), rng.normal(0.0, 3.0, n)
        a, b = _terms_of(model, d_model, q, qd), _terms_of(lean, d_lean, q, qd)
        if not all(np.array_equal(x, y) for x, y in zip(a, b, strict=True)):
            return model
    return lean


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

    def __init__(
        self, models: mujoco.MjModel | Sequence[mujoco.MjModel], nsim: int, n: int, nthread: int = 1, joints: JointMap | None = None
    ) -> None:
        per_run = not isinstance(models, mujoco.MjModel)
        first = models[0] if per_run else models  # type: ignore[index]
        self.n, self.nsim = n, nsim
        self.joints = joints if joints is not None else JointMap.first(n)
        self.batch = mujoco.batch.Batch(terms_model(first, n), nsim, nthread)  # per-run models: their fields on it
        if per_run:
            if len(models) != nsim:  # type: ignore[arg-type]
                raise ValueError(f"{len(models)} models for {nsim} runs")  # type: ignore[arg-type]
            load_models(self.batch, models)  # type: ignore[arg-type]
        self.batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)  # qpos0, at rest: as a new MjData
        self._qpos, self._qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        self._M, self._bias, self._passive = self.batch.bind("M"), self.batch.bind("qfrc_bias"), self.batch.bind("qfrc_passive")
        self._qi, self._di = self.joints.qpos_index, self.joints.dof_index
        self._flat = dense_index(first, n, self.joints.dofs).ravel()
        self._padded = np.zeros((nsim, first.nM + 1))  # a trailing zero for the structural zeros

    def __call__(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(M, C)``: ``(nsim, n, n)`` and ``(nsim, n)`` at the states ``q``, ``qd`` (each ``(nsim, n)``)."""
        self._qpos[:, self._qi] = q
        self._qvel[:, self._di] = qd
        self.batch.forward(stage=_VEL)
        return self._terms()

    def _terms(self) -> tuple[np.ndarray, np.ndarray]:
        n, padded, di = self.n, self._padded, self._di
        padded[:, :-1] = self._M
        M = padded[:, self._flat].reshape(self.nsim, n, n)
        return M, self._bias[:, di] - self._passive[:, di]


@dataclass
class BatchContext:
    """The runs a vectorised law is about to drive: handed to ``Controller.reset_batch``.

    ``plants`` are the ``nsim`` as-built plant models, in run order. A law asks for the model
    terms it needs: :meth:`dynamics` of its design model, :meth:`plant_dynamics` of the plants.
    """

    plants: Sequence[mujoco.MjModel]
    n_joints: int
    nthread: int = 1
    joints: JointMap | None = None  #: the controlled joints (default the first ``n_joints``, as in the generated models)

    @property
    def nsim(self) -> int:
        return len(self.plants)

    def dynamics(self, model: mujoco.MjModel | Sequence[mujoco.MjModel]) -> BatchDynamics:
        """``M`` and ``C`` of ``model`` (one for all runs, or one per run) at the runs' states."""
        return BatchDynamics(model, self.nsim, self.n_joints, self.nthread, self.joints)

    def plant_dynamics(self) -> BatchDynamics:
        """``M`` and ``C`` of each run's as-built plant at its state (what Eq. 25 calls ``Mbar``, ``Cbar``)."""
        return self.dynamics(self.plants)
