"""Identification from measured joint torques: the inverse-dynamics residual, linear in the inertial parameters.

A collaborative arm's torque sensors measure the torque each joint transmits to its link: gravity
included, the rotor's inertia and the gearbox's friction not (they act before the sensor). Such a
log poses a linear least-squares problem, without any simulation (``--torque measured``):

    tau_measured(t) = tau_0 + Y(q, qd, qdd) d_pi  +  I_a qdd  +  c_v qd  +  f_c tanh(qd / v_0)  +  b

- ``q``, ``qd``, ``qdd`` are the log's angles lightly smoothed and differentiated on a uniform grid
  (:mod:`~equiv_bench.identify.inverse`); every term of the model is evaluated there and then
  filtered by the smoother the measured torque is filtered by (parallel filtering: both sides of
  the equation see the same filter, the nonlinear ones (the sign of the velocity) included);
- ``d_pi`` is every moving body's change of its ten inertial parameters (mass, first moments
  ``m c``, inertia about its origin) from the design's, ``tau_0`` the design's rigid-body inverse
  dynamics and ``Y`` the rigid-body regressor: the inverse dynamics is linear in them, so ``Y``'s
  columns are differences of ``mj_inverse`` (armature, damping and friction at 0), computed once;
- the joint terms: armature ``I_a`` (rotor inertia, which a link-side sensor does not see: 0 is
  expected), viscous ``c_v`` and Coulomb ``f_c`` friction (a smooth sign, ``v_0`` = 1% of the
  joint's 99th-percentile speed), and the sensor's bias ``b``.

**Estimator.** Maximum a posteriori: the weighted residual (over the measured torque's overall RMS)
is reduced once by a QR decomposition of the column-normalised regressor (``|c - R x|^2`` plus what
no parameter can explain), with a prior per unknown (the design's value, of width :data:`PRIOR_WIDTH`
of the quantity's own magnitude): the directions the log cannot see (a base link's mass, the base
parameters' null space) stay near the design, the others are the data's. It is solved by bounded
Levenberg-Marquardt steps (:func:`_gauss_newton`, each a ``scipy.optimize.lsq_linear`` problem:
armature and friction >= 0), in each body's ten inertial parameters (the model is linear in them);
a body whose estimate is no real body (its pseudo-inertia not positive definite) is refit over
``mujoco.sysid``'s log-Cholesky parameters, which are one for any value (physically consistent).
The noise variance comes from the full linear model's residual, widened by its correlation
(:func:`~equiv_bench.identify.identify.correlation_inflation`); the Laplace approximation at the
estimate gives the covariance of the physical quantities and the intervals (95% together, Šidák).

**Reported** per moving body: mass, centre of mass ``ipos[0..2]`` and inertia about it in the body
frame ``fullinertia[0..5]`` (``Ixx Iyy Izz Ixy Ixz Iyz``, as MJCF writes it), their intervals by
first-order propagation; per joint the armature, damping, frictionloss and torque bias. A quantity
the log leaves near its prior (posterior width over half the prior's) is flagged unidentifiable.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np
import scipy.optimize
import scipy.stats

from equiv_bench.identify.designs import Design, theta_pi
from equiv_bench.identify.inverse import SMOOTHING_SECONDS, filter_width, kinematics
from equiv_bench.identify.logs import Channel, Log
from equiv_bench.identify.unknowns import Unknown
from equiv_bench.similitude.units import DIMENSIONLESS, INERTIA, LENGTH, MASS, TORQUE

#: Relative size of the smooth sign's knee: ``tanh(qd / v_0)`` with ``v_0`` this share of the joint's 99th-percentile speed.
SIGN_KNEE = 0.01
#: Relative step of the regressor's differences (linear: the step only sets the rounding).
REGRESSOR_STEP = 1e-3
#: The prior's width, relative to each unknown's magnitude: wide (the data decide), finite (what they cannot see stays put).
PRIOR_WIDTH = 1.0
#: A quantity whose posterior width is over this share of its prior's is not resolved by the log.
RESOLVED = 0.5
JOINT_TERMS = ("armature", "damping", "frictionloss", "torque_bias")
FULLINERTIA = ("xx", "yy", "zz", "xy", "xz", "yz")


def body_pi(model: mujoco.MjModel, b: int) -> np.ndarray:
    """Body ``b``'s ten inertial parameters in its own frame: ``[m, m c, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` about its origin."""
    m = float(model.body_mass[b])
    c = np.array(model.body_ipos[b], dtype=float)
    return pi_of(m, c, com_inertia(model, b))


def com_inertia(model: mujoco.MjModel, b: int) -> np.ndarray:
    """Body ``b``'s 3x3 inertia about its centre of mass, in the body frame."""
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.array(model.body_iquat[b], dtype=float))
    R = R.reshape(3, 3)
    return R @ np.diag(model.body_inertia[b]) @ R.T


def pi_of(m: float, c: np.ndarray, I_com: np.ndarray) -> np.ndarray:
    I_o = I_com + m * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([m, *(m * c), I_o[0, 0], I_o[1, 1], I_o[2, 2], I_o[0, 1], I_o[0, 2], I_o[1, 2]])


def physical_of(pi: np.ndarray) -> np.ndarray:
    """``[m, c (3), I_com (Ixx Iyy Izz Ixy Ixz Iyz)]`` of ten inertial parameters (the MJCF quantities)."""
    m = float(pi[0])
    c = pi[1:4] / m
    I_o = np.array([[pi[4], pi[7], pi[8]], [pi[7], pi[5], pi[9]], [pi[8], pi[9], pi[6]]])
    I_c = I_o - m * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([m, *c, I_c[0, 0], I_c[1, 1], I_c[2, 2], I_c[0, 1], I_c[0, 2], I_c[1, 2]])


def consistent(pi: np.ndarray) -> bool:
    """Whether ten inertial parameters are a real body: positive mass, positive definite pseudo-inertia."""
    m, h = pi[0], pi[1:4]
    I_o = np.array([[pi[4], pi[7], pi[8]], [pi[7], pi[5], pi[9]], [pi[8], pi[9], pi[6]]])
    sigma = 0.5 * np.trace(I_o) * np.eye(3) - I_o
    J = np.block([[sigma, h[:, None]], [h[None, :], np.array([[m]])]])
    return bool(m > 0 and np.linalg.eigvalsh(J).min() > 0)


def set_body_pi(model: mujoco.MjModel, b: int, pi: np.ndarray) -> None:
    """Write ten inertial parameters into body ``b`` of a compiled model (principal axes by eigendecomposition)."""
    phys = physical_of(pi)
    m, c = float(phys[0]), phys[1:4]
    I_c = _matrix(phys[4:])
    w, V = np.linalg.eigh(I_c)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, V.ravel())
    model.body_mass[b] = m
    model.body_ipos[b] = c
    model.body_inertia[b] = w
    model.body_iquat[b] = q


def _matrix(six: np.ndarray) -> np.ndarray:
    """``Ixx Iyy Izz Ixy Ixz Iyz`` as a symmetric matrix."""
    return np.array([[six[0], six[3], six[4]], [six[3], six[1], six[5]], [six[4], six[5], six[2]]])


def _copy(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)


@dataclass
class Data:
    """A set of logs made ready: the kinematics on their grids, the measured torque, the regressor."""

    kin: list[Any]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tau0: np.ndarray  #: the design's rigid-body torque
    Y: np.ndarray  #: (N, n, 10 B)
    friction: np.ndarray | None = None  #: the Coulomb friction's column: the smooth sign, filtered (Kinematics.sign)


class TorqueProblem:
    """The linear problem of measured joint torques (module docstring), and what the fit's checks and outputs ask of it."""

    kind = "measured"

    def __init__(self, design: Design, logs: Sequence[Log], unknowns: Sequence[Unknown], *, smoothing: float = SMOOTHING_SECONDS) -> None:
        self.design = design
        self.logs = list(logs)
        self.n = design.n_joints
        self.joints = design.joints
        self.smoothing = smoothing
        base = design.model({})
        self._base = base
        self.dof = np.arange(base.nv)[self.joints.dof_index]
        self.bodies = [b for b in range(1, base.nbody) if base.body_weldid[b] != 0 and base.body_mass[b] > 0]
        self.body_names = [mujoco.mj_id2name(base, mujoco.mjtObj.mjOBJ_BODY, b) or f"{b}" for b in self.bodies]
        self.I_com = [com_inertia(base, b) for b in self.bodies]
        self.pi0 = np.concatenate([body_pi(base, b) for b in self.bodies])
        self.data = self.prepare(self.logs)
        self.contacts = self._contacts()
        grid = [float(k.t[1] - k.t[0]) for k in self.data.kin if len(k.t) > 1]
        #: samples of the smoothing window: the residual's correlation length from the filter alone
        self.filter_stride = filter_width(smoothing, float(np.median(grid))) if grid else 1
        self.q, self.qd, self.qdd, self.tau, self.kin = self.data.q, self.data.qd, self.data.qdd, self.data.tau, self.data.kin
        overall = float(np.sqrt(np.mean(self.tau**2)))
        # One weight for every joint: the residual is the torque error over the torque's overall RMS, so the fit
        # minimises the overall relative residual (weighting each joint by its own RMS let a wrist's small, noisy
        # torque set the noise floor).
        self.weights = np.full(self.n, 1.0 / max(overall, 1e-300))
        self.knee = np.maximum(SIGN_KNEE * np.percentile(np.abs(self.qd), 99, axis=0), 1e-9)
        self.data.friction = self._friction(self.data)
        self.unknowns_ = list(unknowns)
        self.P = len(self.unknowns_)
        self.W = 0

    # ------------------------------------------------------------ data
    def _contacts(self, samples: int = 200) -> dict[str, Any]:
        """Whether the design's geoms touch along the logged motion (at up to ``samples`` instants): contact
        forces are not in the measured-torque model, so a design whose links touch explains the log wrongly."""
        m = _copy(self._base)
        d = mujoco.MjData(m)
        qi = np.arange(m.nq)[self.joints.qpos_index]
        q = self.data.q
        at = np.unique(np.linspace(0, len(q) - 1, min(samples, len(q))).astype(int))
        touching, pairs = 0, set()
        for k in at:
            d.qpos[qi] = q[k]
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            if d.ncon:
                touching += 1
                for c in d.contact[: d.ncon]:
                    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or str(int(m.geom_bodyid[g])) for g in (c.geom1, c.geom2)]
                    pairs.add(" - ".join(sorted(names)))
        return {"share": touching / max(len(at), 1), "pairs": sorted(pairs)[:6]}

    def contact_warning(self) -> str | None:
        """One line when the design's geoms touch along the log (:meth:`_contacts`), else None."""
        if not self.contacts["share"]:
            return None
        return (f"WARNING: the design's geoms touch at {self.contacts['share']:.0%} of the logged instants ({', '.join(self.contacts['pairs'])}): "
                "contact forces are not in the measured-torque model; check the design's collision geometry (contype/conaffinity, exclude)")  # fmt: skip

    def prepare(self, logs: Sequence[Log]) -> Data:
        """The logs' kinematics, and the model's rigid-body torque and regressor on them: evaluated at the lightly
        smoothed states and filtered as the measured torque was (parallel filtering, :mod:`inverse`), so that
        the smoothing does not bias what is proportional to the acceleration or the velocity."""
        kin = [kinematics(lg, self.smoothing, smooth_torque=True) for lg in logs]
        q, qd, qdd, tau = (np.concatenate([getattr(k, a) for k in kin]) for a in ("q", "qd", "qdd", "tau"))  # qd, qdd: filtered light ones
        m = _copy(self._base)
        m.dof_armature[:] = 0.0
        m.dof_damping[:] = 0.0
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT  # friction loss, contacts, limits: not the link's dynamics
        d = mujoco.MjData(m)
        tau0s, Ys = [], []
        for k in kin:
            lq, lqd, lqdd = k.light
            t0 = self._link_torque(m, d, lq, lqd, lqdd)
            cols = []
            for i, b in enumerate(self.bodies):
                pi = self.pi0[10 * i : 10 * i + 10]
                for c in range(10):
                    step = REGRESSOR_STEP * max(abs(pi[c]), abs(pi[0]) * (1e-2 if c < 4 else 1e-4), 1e-9)
                    moved = pi.copy()
                    moved[c] += step
                    set_body_pi(m, b, moved)
                    cols.append(k.filtered((self._link_torque(m, d, lq, lqd, lqdd) - t0) / step))
                set_body_pi(m, b, pi)
            tau0s.append(k.filtered(t0))
            Ys.append(np.stack(cols, axis=-1) if cols else np.zeros((len(k.t), self.n, 0)))
        tau0, Y = np.concatenate(tau0s), np.concatenate(Ys)
        data = Data(kin, q, qd, qdd, tau, tau0, Y)
        if hasattr(self, "knee"):
            data.friction = self._friction(data)
        return data

    def _friction(self, data: Data) -> np.ndarray:
        return np.concatenate([k.sign(self.knee) for k in data.kin])

    def _link_torque(self, model: mujoco.MjModel, d: mujoco.MjData, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        qi = np.arange(model.nq)[self.joints.qpos_index]
        out = np.empty_like(q)
        for k in range(len(q)):
            d.qpos[qi], d.qvel[self.dof], d.qacc[self.dof] = q[k], qd[k], qdd[k]
            mujoco.mj_inverse(model, d)
            out[k] = d.qfrc_inverse[self.dof]
        return out

    # ------------------------------------------------------------ the model's torque for values by address
    def parameters(self, values: dict[str, float]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """``(pi, joint terms)`` of ``values``: each body's pi from its addresses (pseudo-inertia, or mass, centre of
        mass and fullinertia over the design's), the joints' armature, damping, frictionloss, torque bias."""
        base = self._base
        pis = []
        for i, b in enumerate(self.bodies):
            name = self.body_names[i]
            if any(f"body.{name}.inertia[{k}]" in values for k in range(10)):
                theta = self.design.theta0(name).copy()
                for k in range(10):
                    theta[k] = values.get(f"body.{name}.inertia[{k}]", theta[k])
                pis.append(theta_pi(theta))
                continue
            m = values.get(f"body.{name}.mass", float(base.body_mass[b]))
            c = np.array([values.get(f"body.{name}.ipos[{k}]", float(base.body_ipos[b][k])) for k in range(3)])
            I_c = self.I_com[i]
            if any(f"body.{name}.fullinertia[{k}]" in values for k in range(6)):
                six = [values.get(f"body.{name}.fullinertia[{k}]", I_c[idx]) for k, idx in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)))]
                I_c = _matrix(np.array(six))
            pis.append(pi_of(m, c, I_c))
        joint = {}
        for a in JOINT_TERMS:
            # a link-side sensor sees no rotor inertia and no bias by design: both 0 unless given
            design = np.zeros(self.n) if a in ("torque_bias", "armature") else getattr(base, f"dof_{a}")[self.dof]
            joint[a] = np.array([values.get(f"joint.{j}.{a}", values.get(f"tau{k + 1}_bias", float(design[k])) if a == "torque_bias" else float(design[k]))
                                 for k, j in enumerate(self.design.joint_names)])  # fmt: skip
        return np.concatenate(pis), joint

    def nominal_values(self, estimates: Sequence[Any]) -> dict[str, float]:
        """The design as the sensors see it: every unknown at its design value but the armature (a link-side
        sensor does not see the rotor's inertia: 0, as :meth:`parameters` takes it when not given)."""
        return {e.unknown.name: e.unknown.design for e in estimates if not e.unknown.name.endswith(".armature")}

    def predicted(self, values: dict[str, float], data: Data | None = None) -> np.ndarray:
        """``(N, n)`` the model's joint torque for ``values`` (addresses, SI)."""
        data = self.data if data is None else data
        pi, joint = self.parameters(values)
        tau = data.tau0 + data.Y @ (pi - self.pi0)
        return tau + joint["armature"] * data.qdd + joint["damping"] * data.qd + joint["frictionloss"] * data.friction + joint["torque_bias"]

    def held_out_torque(self, logs: Sequence[Log], values: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """``(measured, model)`` torques ``(N, n)`` on other logs (held-out data) for ``values``."""
        if not hasattr(self, "_held") or self._held[0] is not logs:
            self._held = (logs, self.prepare(logs))
        data = self._held[1]
        return data.tau, self.predicted(values, data)

    # ------------------------------------------------------------ the linear problem
    def columns(self, data: Data | None = None) -> tuple[np.ndarray, list[str]]:
        """``(A, names)``: the design matrix ``(N n, 10 B + 4 n)`` of the linear model and its unknowns' names
        (``pi:<body>:<k>`` for the inertial parameters, ``joint.NAME.<term>`` for the joint terms)."""
        data = self.data if data is None else data
        N, n = data.tau.shape
        cols = [data.Y.reshape(N * n, -1)]
        names = [f"pi:{b}:{k}" for b in self.body_names for k in range(10)]
        for a in JOINT_TERMS:
            signal = {"armature": data.qdd, "damping": data.qd, "frictionloss": data.friction, "torque_bias": np.ones_like(data.qd)}[a]
            block = np.zeros((N, n, n))
            for j in range(n):
                block[:, j, j] = signal[:, j]
            cols.append(block.reshape(N * n, n))
            names += [f"joint.{j}.{a}" for j in self.design.joint_names]
        return np.hstack(cols), names

    # ------------------------------------------------------------ what the fit's checks and outputs ask
    @property
    def unknowns(self) -> list[Unknown]:
        return self.unknowns_

    @property
    def names(self) -> list[str]:
        return [u.name for u in self.unknowns_]

    def residual_of(self, values: dict[str, float]) -> np.ndarray:
        return ((self.tau - self.predicted(values)) * self.weights).ravel()

    def chunk_sizes(self) -> list[int]:
        return [len(k.t) for k in self.kin]

    def noise_floor(self) -> float:
        """The measured torques' noise in the residual's units (robust second differences, at least the quantisation)."""
        sig = []
        for k in self.kin:
            d2 = k.tau_raw[2:] - 2 * k.tau_raw[1:-1] + k.tau_raw[:-2]
            white = np.median(np.abs(d2), axis=0) / (0.6745 * math.sqrt(6))
            steps = [np.min(np.abs(d)[np.abs(d) > 0], initial=np.inf) for d in np.diff(k.tau_raw, axis=0).T]
            quant = np.array([s / math.sqrt(12) if math.isfinite(s) else 0.0 for s in steps])
            sig.append(np.maximum(white, quant) * self.weights)
        return float(np.sqrt(np.mean(np.square(sig)))) if sig else 0.0

    def angle_noise(self) -> list[float]:
        """Per joint, the logs' angle noise: what predict takes for the angles' measurement error (no angle residual here)."""
        from equiv_bench.identify.identify import angle_noise

        return [angle_noise([replace(lg, q=Channel(lg.q.t, lg.q.values[:, [j]])) for lg in self.logs]) for j in range(self.n)]

    def simulate_values(self, values: dict[str, float]) -> list[np.ndarray]:
        """Every piece's model torque for ``values`` (the plots show it beside the measured one)."""
        tau = self.predicted(values)
        out, start = [], 0
        for k in self.kin:
            out.append(tau[start : start + len(k.t)])
            start += len(k.t)
        return out

    def describe(self) -> dict[str, Any]:
        return {
            "method": "inverse-dynamics residual of measured joint torques: Savitzky-Golay derivatives, the rigid-body regressor "
            "linear in the inertial parameters, armature, viscous and Coulomb friction, sensor bias; maximum a posteriori by bounded "
            f"Levenberg-Marquardt (scipy lsq_linear steps) with a prior of {PRIOR_WIDTH:.0%} of each unknown at the design; physically "
            "consistent bodies (mujoco.sysid's pseudo-inertia where needed); intervals from the posterior covariance (95% together)",
            "torque": "measured",
            "pieces": len(self.kin),
            "smoothing_s": self.smoothing,
            "grid_period_s": [float(k.t[1] - k.t[0]) for k in self.kin],
            "samples": int(self.q.size),
            "contacts_along_log": self.contacts,
            "angle_noise_rad": {f"q{j + 1}": v for j, v in enumerate(self.angle_noise())},
        }

    def close(self) -> None:
        return None


# ================================================================== the estimate
PHYSICAL = ("mass", "ipos[0]", "ipos[1]", "ipos[2]", *(f"fullinertia[{k}]" for k in range(6)))


@dataclass
class Reduced:
    """The weighted least-squares problem ``|b - A x|^2`` reduced by a QR decomposition of ``A``: ``|c - R x|^2 + rest``."""

    R: np.ndarray  #: (K, K)
    c: np.ndarray  #: (K,)
    rest: float  #: the part of ``|b|^2`` outside the columns' span
    rows: int


def reduce(A: np.ndarray, b: np.ndarray) -> Reduced:
    Q, R = np.linalg.qr(A, mode="reduced")
    c = Q.T @ b
    return Reduced(R, c, max(float(b @ b - c @ c), 0.0), len(b))


class Parameterisation:
    """The unknowns as the fit moves them, and the linear model's vector ``x`` (``d_pi`` per body, then the joint
    terms, absolute) they give. A body whose ten quantities are all unknown moves by ``mujoco.sysid``'s log-Cholesky
    parameters of its pseudo-inertia (a real body for any value: physically consistent by construction); a body
    with some of them unknown, by those quantities (the others at the design); a joint term by its value."""

    def __init__(self, problem: TorqueProblem, chosen: set[str], theta_bodies: frozenset[str] = frozenset()) -> None:
        self.problem = problem
        base = problem._base
        extent = float(base.stat.extent)
        self.blocks: list[tuple[str, int, list[str]]] = []  # (kind, body index or joint-term column, addresses)
        v0: list[float] = []
        lower: list[float] = []
        upper: list[float] = []
        for i, name in enumerate(problem.body_names):
            addresses = [f"body.{name}.{a}" for a in PHYSICAL]
            mine = [a for a in addresses if a in chosen]
            if not mine:
                continue
            pi = problem.pi0[10 * i : 10 * i + 10]
            if len(mine) == 10 and name not in theta_bodies:
                # a fully free body moves by its ten inertial parameters: the model is linear in them
                self.blocks.append(("pi", i, addresses))
                v0 += [0.0] * 10
                lower += [-np.inf] * 10
                upper += [np.inf] * 10
            elif len(mine) == 10:
                self.blocks.append(("theta", i, addresses))
                theta = _nearest_theta(pi)
                v0 += list(theta)
                # log-Cholesky: e^5 either way in the factor's scale and diagonal, shears and translations within
                # twice the arm's size (bounds that keep exp finite; no real body is near them)
                reach = np.array([5.0] * 4 + [2.0 * max(extent, 0.1)] * 6)
                lower += list(theta - reach)
                upper += list(theta + reach)
            else:
                phys = physical_of(pi)
                self.blocks.append(("physical", i, mine))
                for a in mine:
                    k = addresses.index(a)
                    v0.append(float(phys[k]))
                    lower.append(1e-6 * float(phys[0]) if k == 0 else -np.inf)
                    upper.append(np.inf)
        n_pi = 10 * len(problem.bodies)
        self.joint_columns: list[int] = []
        self.joint_addresses: list[str] = []
        x0 = np.zeros(n_pi + len(JOINT_TERMS) * problem.n)
        for t, a in enumerate(JOINT_TERMS):
            design = np.zeros(problem.n) if a == "torque_bias" else getattr(base, f"dof_{a}")[problem.dof]
            for j, jn in enumerate(problem.design.joint_names):
                col = n_pi + t * problem.n + j
                x0[col] = float(design[j])
                address = f"joint.{jn}.{a}"
                if address in chosen:
                    self.joint_columns.append(col)
                    self.joint_addresses.append(address)
                    v0.append(float(design[j]))
                    lower.append(-np.inf if a == "torque_bias" else 0.0)
                    upper.append(np.inf)
        self.x0 = x0
        self.v0 = np.array(v0)
        self.lower, self.upper = np.array(lower), np.array(upper)
        self.v0 = np.clip(self.v0, self.lower, self.upper)
        # finite-difference steps: of each parameter's own size (a body's ten parameters: of its mass, first
        # moments and moments; log-Cholesky parameters and joint terms: of their value, at least 1e-3 absolute)
        steps: list[float] = []
        for kind, i, addresses in self.blocks:
            pi = np.abs(problem.pi0[10 * i : 10 * i + 10])
            if kind == "pi":
                floor = [pi[0]] + [pi[0] * extent * 0.01] * 3 + [max(float(pi[4:7].max()), 1e-9)] * 6
                steps += [1e-7 * max(float(p), f) for p, f in zip(pi, floor, strict=True)]
            else:
                steps += [0.0] * (10 if kind == "theta" else len(addresses))
        steps += [0.0] * len(self.joint_columns)
        self.steps = np.array(steps)
        fallback = 1e-6 * np.maximum(np.abs(self.v0), 1e-3)
        self.steps[self.steps == 0] = fallback[self.steps == 0]

    def from_x(self, x: np.ndarray) -> np.ndarray:
        """The parameters ``v`` that give the linear model's vector ``x`` (a body made real where it is not)."""
        v: list[float] = []
        for kind, i, addresses in self.blocks:
            pi = self.problem.pi0[10 * i : 10 * i + 10] + x[10 * i : 10 * i + 10]
            if kind == "pi":
                v += list(x[10 * i : 10 * i + 10])
            elif kind == "theta":
                v += list(_nearest_theta(pi))
            else:
                phys = physical_of(pi)
                v += [float(phys[PHYSICAL.index(a.split(".", 2)[2])]) for a in addresses]
        v += list(x[self.joint_columns])
        return np.clip(np.array(v), self.lower, self.upper)

    def jacobians(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(x, q, dx/dv, dq/dv)`` at ``v`` by forward differences of :data:`steps`."""
        x = self.x(v)
        _, q = self.quantities(v)
        Jx = np.empty((len(x), len(v)))
        Jq = np.empty((len(q), len(v)))
        for k, h in enumerate(self.steps):
            moved = v.copy()
            moved[k] += h
            Jx[:, k] = (self.x(moved) - x) / h
            Jq[:, k] = (self.quantities(moved)[1] - q) / h
        return x, q, Jx, Jq

    def bad_bodies(self, v: np.ndarray) -> list[str]:
        """The bodies moved by their ten parameters whose estimate is no real body."""
        x = self.x(v)
        return [self.problem.body_names[i] for kind, i, _ in self.blocks
                if kind == "pi" and not consistent(self.problem.pi0[10 * i : 10 * i + 10] + x[10 * i : 10 * i + 10])]  # fmt: skip

    def split(self, v: np.ndarray) -> list[np.ndarray]:
        out, at = [], 0
        for _kind, _i, addresses in self.blocks:
            k = 10 if _kind in ("theta", "pi") else len(addresses)
            out.append(v[at : at + k])
            at += k
        out.append(v[at:])
        return out

    def body_pi(self, kind: str, i: int, addresses: list[str], part: np.ndarray) -> np.ndarray:
        pi0 = self.problem.pi0[10 * i : 10 * i + 10]
        if kind == "theta":
            return theta_pi(part)
        if kind == "pi":
            return pi0 + part
        phys = physical_of(pi0)
        for a, value in zip(addresses, part, strict=True):
            phys[PHYSICAL.index(a.split(".", 2)[2])] = value
        return pi_of(float(phys[0]), phys[1:4], _matrix(phys[4:]))

    def x(self, v: np.ndarray) -> np.ndarray:
        """The linear model's vector for ``v``."""
        x = self.x0.copy()
        parts = self.split(v)
        for (kind, i, addresses), part in zip(self.blocks, parts, strict=False):
            x[10 * i : 10 * i + 10] = self.body_pi(kind, i, addresses, part) - self.problem.pi0[10 * i : 10 * i + 10]
        x[self.joint_columns] = parts[-1]
        return x

    def quantities(self, v: np.ndarray) -> tuple[list[str], np.ndarray]:
        """``(addresses, values)``: every unknown's physical value for ``v`` (a body's mass, centre of mass and
        inertia about it; the joint terms)."""
        names: list[str] = []
        values: list[float] = []
        x = self.x(v)
        for _kind, i, addresses in self.blocks:
            phys = physical_of(self.problem.pi0[10 * i : 10 * i + 10] + x[10 * i : 10 * i + 10])
            for a in addresses:
                names.append(a)
                values.append(float(phys[PHYSICAL.index(a.split(".", 2)[2])]))
        return names + self.joint_addresses, np.concatenate([values, x[self.joint_columns]])


def _prior(problem: TorqueProblem, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(mean, width)`` of each unknown's prior, in its physical quantity: the design's value, of width
    :data:`PRIOR_WIDTH` of its typical size (a body's mass; its size for the centre of mass; its largest
    moment, or mass times size squared, for the inertia; a joint term's from the log's torque, speed and
    acceleration where the design's is smaller)."""
    base = problem._base
    extent = float(base.stat.extent)
    tau_s = np.sqrt(np.mean(problem.tau**2, axis=0))
    speed = np.percentile(np.abs(problem.qd), 99, axis=0)
    accel = np.percentile(np.abs(problem.qdd), 99, axis=0)
    mean, width = [], []
    for address in names:
        kind, owner, what = address.split(".", 2)
        if kind == "body":
            i = problem.body_names.index(owner)
            phys = physical_of(problem.pi0[10 * i : 10 * i + 10])
            m = float(phys[0])
            size = max(float(np.linalg.norm(phys[1:4])), 0.05 * extent)
            k = PHYSICAL.index(what)
            # an inertia component's own size: a thin link's small moment has a small prior, so what the log sees only
            # in a sum (a base link's moment about its joint with the joint's armature) moves where the prior is wide
            big = max(float(np.max(phys[4:7])), 1e-12)
            if 4 <= k < 7:
                typical = max(abs(float(phys[k])), 0.01 * big)
            elif k >= 7:
                a, b = {7: (4, 5), 8: (4, 6), 9: (5, 6)}[k]
                typical = max(abs(float(phys[k])), 0.1 * min(float(phys[a]), float(phys[b])), 1e-3 * big)
            else:
                typical = [m, size, size, size][k]
            mean.append(float(phys[k]))
        else:
            j = problem.design.joint_names.index(owner)
            design = 0.0 if what == "torque_bias" else float(getattr(base, f"dof_{what}")[problem.dof[j]])
            model_value = design
            if what == "armature":  # a link-side sensor sees none of the rotor's inertia: the prior's mean is 0
                design = 0.0
            typical = {"armature": tau_s[j] / max(accel[j], 1e-9), "damping": tau_s[j] / max(speed[j], 1e-9),
                       "frictionloss": tau_s[j], "torque_bias": tau_s[j]}[what]  # fmt: skip
            typical = max(abs(model_value), 0.1 * float(typical))
            mean.append(design)
        width.append(PRIOR_WIDTH * typical)
    return np.array(mean), np.array(width)


@dataclass
class LinearFit:
    names: list[str]  #: the unknowns' addresses
    values: np.ndarray  #: their estimates (physical quantities, SI)
    covariance: np.ndarray  #: their posterior covariance
    prior_width: np.ndarray
    x: np.ndarray  #: the linear model's vector
    sigma: float  #: the residual's noise (residual units), widened by the correlation
    inflation: float


def fit_linear(problem: TorqueProblem, chosen: set[str]) -> LinearFit:
    """The MAP estimate and its posterior covariance (module docstring)."""
    from equiv_bench.identify.identify import correlation_inflation

    A, _ = problem.columns()
    w = problem.weights[0]
    b = ((problem.tau - problem.data.tau0) * w).ravel()
    Aw = A * w
    scale = np.linalg.norm(Aw, axis=0)
    scale[scale == 0] = 1.0
    red = reduce(Aw / scale[None, :], b)  # columns normalised: the QR of a matrix whose columns differ by decades
    par = Parameterisation(problem, chosen)
    names, _ = par.quantities(par.v0)
    mean, width = _prior(problem, names)
    K = red.R.shape[1]
    dof = max(red.rows - K, 1)
    sigma = math.sqrt(red.rest / dof) if red.rest > 0 else 1e-12  # the full linear model's residual: the noise

    Rs = red.R * scale[None, :]
    v = par.v0
    inflation = 1.0
    for _ in range(2):  # the noise from the first fit, widened by its correlation; the second fit weighs the data by it
        v = _gauss_newton(par, v, red.c, Rs, sigma, mean, width)
        while bad := par.bad_bodies(v):  # a body that is no real body: refit it over log-Cholesky parameters (real for any value)
            x_now = par.x(v)
            par = Parameterisation(problem, chosen, frozenset(bad) | par_theta(par))
            v = _gauss_newton(par, par.from_x(x_now), red.c, Rs, sigma, mean, width)
        x = par.x(v)
        r = b - Aw @ x
        inflation = correlation_inflation(problem, r)
        sigma = math.sqrt(float(r @ r) / dof * inflation)
    _, q = par.quantities(v)
    # the posterior covariance of the physical quantities: the Gauss-Newton Hessian in them (Laplace)
    J = _quantity_jacobian(par, v, red, scale, sigma, width)
    H = J.T @ J
    d = 1.0 / np.sqrt(np.maximum(np.diag(H), 1e-300))  # equilibrated: one stiff column must not set the cutoff for all
    cov = d[:, None] * np.linalg.pinv(d[:, None] * H * d[None, :], rcond=1e-12, hermitian=True) * d[None, :]
    return LinearFit(names, q, cov, width, x, sigma, inflation)


def par_theta(par: Parameterisation) -> frozenset[str]:
    """The bodies ``par`` already moves by log-Cholesky parameters."""
    return frozenset(par.problem.body_names[i] for kind, i, _ in par.blocks if kind == "theta")


def _gauss_newton(par: Parameterisation, v: np.ndarray, c: np.ndarray, Rs: np.ndarray, sigma: float,
                  mean: np.ndarray, width: np.ndarray, iterations: int = 100) -> np.ndarray:  # fmt: skip
    """The MAP ``v``: minimises ``|(c - Rs x(v)) / sigma|^2 + |(q(v) - mean) / width|^2`` within the bounds, by
    Levenberg-Marquardt steps, each a bounded linear least-squares problem (``scipy.optimize.lsq_linear``)
    damped by ``lambda`` in the columns' own scale. Linear in the joint terms and a body's ten parameters
    (one step there); a few dozen where a body moves by log-Cholesky parameters."""

    def cost(x: np.ndarray, q: np.ndarray) -> float:
        return float(np.sum(((c - Rs @ x) / sigma) ** 2) + np.sum(((q - mean) / width) ** 2))

    x, q, Jx, Jq = par.jacobians(v)
    now = cost(x, q)
    lam = 0.0 if all(kind != "theta" for kind, _, _ in par.blocks) else 1e-3
    for _ in range(iterations):
        M = np.vstack([Rs @ Jx / sigma, Jq / width[:, None]])
        rhs = np.concatenate([(c - Rs @ x) / sigma, (mean - q) / width])
        col = np.linalg.norm(M, axis=0)
        col[col == 0] = 1.0
        lo, hi = np.minimum((par.lower - v) * col, 0.0), np.maximum((par.upper - v) * col, 0.0)
        while True:
            A = M / col if lam == 0 else np.vstack([M / col, math.sqrt(lam) * np.eye(len(v))])
            r = rhs if lam == 0 else np.concatenate([rhs, np.zeros(len(v))])
            step = scipy.optimize.lsq_linear(A, r, bounds=(lo, hi), method="bvls").x / col
            trial = np.clip(v + step, par.lower, par.upper)
            new = cost(par.x(trial), par.quantities(trial)[1])
            if np.isfinite(new) and new <= now:
                lam = lam / 3 if lam > 1e-9 else 0.0
                break
            lam = max(lam * 4, 1e-6)
            if lam > 1e8:
                return v
        done = now - new <= 1e-10 * max(now, 1e-300)
        v, now = trial, new
        if done:
            break
        x, q, Jx, Jq = par.jacobians(v)
    return v


def _quantity_jacobian(par: Parameterisation, v: np.ndarray, red: Reduced, scale: np.ndarray, sigma: float, width: np.ndarray) -> np.ndarray:
    """The whitened residual's Jacobian with respect to the physical quantities (data rows, then the prior's
    identity rows): the linear model's ``x`` moves with them as the chain rule through ``v`` says."""
    _, _, Jx, Jq = par.jacobians(v)
    rows = 1.0 / np.maximum(np.linalg.norm(Jq, axis=1), 1e-300)  # equilibrated, as the covariance's inverse
    cols = 1.0 / np.maximum(np.linalg.norm(Jq, axis=0), 1e-300)
    inverse = cols[:, None] * np.linalg.pinv(rows[:, None] * Jq * cols[None, :], rcond=1e-12) * rows[None, :]
    dx_dq = Jx @ inverse  # the quantities are a reparameterisation of v
    data = -(red.R @ (dx_dq * scale[:, None])) / sigma
    return np.vstack([data, np.diag(1.0 / width)])


def _nearest_theta(pi: np.ndarray) -> np.ndarray:
    """``mujoco.sysid``'s log-Cholesky parameters of the real body nearest ten inertial parameters (the
    pseudo-inertia's eigenvalues clipped to a small positive floor)."""
    from mujoco import sysid

    m, h = pi[0], pi[1:4]
    I_o = np.array([[pi[4], pi[7], pi[8]], [pi[7], pi[5], pi[9]], [pi[8], pi[9], pi[6]]])
    sigma = 0.5 * np.trace(I_o) * np.eye(3) - I_o
    J = np.block([[sigma, h[:, None]], [h[None, :], np.array([[m]])]])
    w, V = np.linalg.eigh(J)
    J = V @ np.diag(np.maximum(w, 1e-6 * max(float(w.max()), 1e-12))) @ V.T
    return sysid.model_modifier.theta_from_pseudoinertia(J)


def _each_alpha(count: int) -> float:
    from equiv_bench.identify.identify import each_alpha

    return each_alpha(count)


def measured_unknowns(design: Design, logs: Sequence[Log], text: str | None) -> list[Unknown]:
    """The unknowns of a measured-torque identification: by address, per moving body ``mass``, ``ipos[k]`` and
    ``fullinertia[k]`` (or ``body.NAME.inertia``: all ten), per joint the four joint terms; ``auto``: all of them."""
    import fnmatch

    from equiv_bench.errors import InputError
    from equiv_bench.identify.designs import bias_unknown
    from equiv_bench.identify.unknowns import log_scales

    base = design.model({})
    logged = {mujoco.mj_name2id(base, mujoco.mjtObj.mjOBJ_JOINT, j) for j in design.joint_names}

    def held_below(b: int) -> bool:
        """Whether a joint the log does not record (a gripper's finger) moves body ``b``: held at qpos0 it is
        rigid with its parent, which the log sees only in their sum (its own quantities stay at the design)."""
        while b > 0:
            if any(int(base.body_jntadr[b]) + k not in logged for k in range(int(base.body_jntnum[b]))):
                return True
            b = int(base.body_parentid[b])
        return False

    names = []
    for b in range(1, base.nbody):
        if base.body_weldid[b] != 0 and base.body_mass[b] > 0 and not held_below(b):
            body = mujoco.mj_id2name(base, mujoco.mjtObj.mjOBJ_BODY, b) or f"{b}"
            names += [f"body.{body}.{a}" for a in ("mass", "ipos[0]", "ipos[1]", "ipos[2]", *(f"fullinertia[{k}]" for k in range(6)))]
    tau_s = log_scales(logs)[0] if logs else np.ones(design.n_joints)
    joints: dict[str, Unknown] = {}
    table = design.candidates(logs)
    for j, name in enumerate(design.joint_names):
        for a in JOINT_TERMS:
            address = f"joint.{name}.{a}"
            joints[address] = table.get(address) or (bias_unknown(address, j, float(tau_s[j])) if a == "torque_bias" else
                                                     Unknown(address, TORQUE if a == "frictionloss" else DIMENSIONLESS, 0.0, 0.0, 1.0, 0.0, math.inf, a))  # fmt: skip
    everything = names + list(joints)
    words = ["auto"] if text is None else [w.strip() for w in text.split(",") if w.strip()]
    chosen: list[str] = []
    for word in words:
        remove = word.startswith("-")
        pattern = word[1:] if remove else word
        if pattern == "auto":
            hits = everything
        elif pattern.endswith(".inertia"):
            hits = [n for n in everything if n.startswith(pattern[: -len("inertia")])]
        else:
            hits = [n for n in everything if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            raise InputError("<argument>", "--unknowns", pattern, f"a measured-torque unknown, e.g. {', '.join(everything[:3])}, joint.*.damping (or auto)")
        chosen = [n for n in chosen if n not in hits] if remove else chosen + [n for n in hits if n not in chosen]
    bodies = [Unknown(n, DIMENSIONLESS, 0.0, 0.0, 1.0, -math.inf, math.inf, "") for n in names if n in chosen]
    return bodies + [joints[n] for n in joints if n in chosen]


def identify_measured(problem: TorqueProblem, unknowns: Sequence[Unknown], start_time: float) -> Any:
    """The identification of measured joint torques (module docstring) as an :class:`~equiv_bench.identify.identify.Identification`.

    Every unknown's value is the estimate (the maximum a posteriori); one the log does not resolve
    (its posterior interval over :data:`RESOLVED` of its prior's) is flagged, its value the prior's
    pull near the design: the model as a whole is the one that fits the log."""
    import time

    from equiv_bench.identify.identify import Estimate, Identification

    by_name = {u.name: u for u in unknowns}
    fit = fit_linear(problem, set(by_name))
    z = float(scipy.stats.norm.ppf(1 - _each_alpha(len(fit.names)) / 2))
    estimates, keep = [], []
    for k, name in enumerate(fit.names):
        u = _reported_unknown(problem, name, by_name[name])
        value = float(fit.values[k])
        half = z * math.sqrt(max(float(fit.covariance[k, k]), 0.0))
        prior = z * float(fit.prior_width[k])
        at_bound = u.lower == 0.0 and value <= 1e-9 * max(u.scale, 1e-300)
        # a magnitude (a mass, a principal moment, a joint term) whose interval is wider than itself is not a measurement
        magnitude = name.endswith((".mass", "fullinertia[0]", "fullinertia[1]", "fullinertia[2]", ".armature", ".damping", ".frictionloss"))
        if half < RESOLVED * prior and (at_bound or not magnitude or half < abs(value)):
            note = f"at its bound 0 (a value up to {half:.3g} is within the interval)" if at_bound else ""
            if name.endswith(".armature"):
                note = (note + "; " if note else "") + "what a link-side torque sensor sees of the rotor's inertia (0 expected); as_built keeps the design's"
            estimates.append(Estimate(u, value, half, 0.0, True, note=note))
            keep.append(k)
        else:
            why = f"interval {half:.3g} against the prior's {prior:.3g}" if half >= RESOLVED * prior else f"interval {half:.3g} wider than the value"
            estimates.append(Estimate(u, value, half, 0.0, False, from_prior=True,
                                      note=f"not resolved by the log ({why}): its estimate {value:.4g} is the prior's and the data's "
                                           "compromise, not a measurement"))  # fmt: skip
    values = {e.unknown.name: e.value for e in estimates}
    design_values = problem.nominal_values(estimates)
    r = problem.residual_of(values).reshape(-1, problem.n)
    return Identification(
        design=problem.design,
        logs=problem.logs,
        estimates=estimates,
        problem=problem,
        x=fit.x,
        covariance=fit.covariance[np.ix_(keep, keep)],
        free=[fit.names[k] for k in keep],
        residual_rms=np.sqrt(np.mean(r**2, axis=0)),
        inflation=fit.inflation,
        iterations=1,
        fits=2,
        seconds=time.perf_counter() - start_time,
        predicted=problem.simulate_values(values),
        predicted_design=problem.simulate_values(design_values),
    )


def _reported_unknown(problem: TorqueProblem, name: str, given: Unknown) -> Unknown:
    """The unknown as reported: a body's quantity with its design value, dimension and meaning; a joint term as given."""
    if not name.startswith("body."):
        return given
    _, body, what = name.split(".", 2)
    i = problem.body_names.index(body)
    phys = physical_of(problem.pi0[10 * i : 10 * i + 10])
    k = PHYSICAL.index(what)
    dim = [MASS, LENGTH, LENGTH, LENGTH, *([INERTIA] * 6)][k]
    scale = max(abs(float(phys[k])), float(phys[0]) * 1e-3 if k == 0 else 0.0, 1e-9)
    meaning = f"{what} of {body} ({'about the centre of mass, body frame' if k >= 4 else 'body frame'})"
    return Unknown(name, dim, float(phys[k]), float(phys[k]), scale, 1e-6 * float(phys[0]) if k == 0 else -math.inf, math.inf,
                   meaning, zero_is_absence=k == 0)  # fmt: skip


__all__ = ["TorqueProblem", "body_pi", "fit_linear", "identify_measured", "measured_unknowns", "physical_of", "set_body_pi"]
