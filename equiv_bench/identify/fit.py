"""The identification problem: windows of a log replayed open loop in MuJoCo, residuals and their Jacobian.

Output error with multiple shooting. Each log is cut into consecutive windows of ``T_w``
(default 2 units of nondimensional time, ``2 / Omega``). In every window the model starts from
that window's own state ``(q_0, qd_0)`` (unknowns too: a noisy encoder gives no exact start)
and is driven by the logged torque command, delayed by the transport delay ``d``:

    u_k = (1/h) int_{t_k}^{t_k + h} u_cmd(s - d) ds        (zero-order hold of the command, shifted)

which is exact for a command held between its time stamps and smooth in ``d``. The residual is
``q_measured - q_model`` at every angle sample of every window (the model's states linearly
interpolated to the sample instants); its Jacobian is finite differences, organised so that a
window's initial state is perturbed in that window only (``P + 1 + 2n`` rollouts of the whole
log per Jacobian instead of ``P + 1 + 2n W``). Rollouts run on ``mujoco.rollout`` threads.

The model is the design's MJCF with the unknowns in place (:mod:`~equiv_bench.identify.designs`:
a system file's rigid arm or any MJCF arm), stepped at ``h`` (default: the design model's own
step) with the constraint solver tolerance tightened (Coulomb friction is a constraint force;
finite differences need it converged). An encoder offset ``o_j`` is the logged angle minus the
true one: the residual is ``q_measured - o - q_model``, whose derivative in ``o_j`` is ``-1``
on joint ``j``'s samples (no rollout).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import mujoco.rollout
import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.identify.designs import Design, design_of
from equiv_bench.identify.logs import Channel, Log
from equiv_bench.identify.unknowns import DELAY, Unknown
from equiv_bench.models.timestep import disable_autoreset
from equiv_bench.similitude.system import System

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
#: Relative finite-difference step (of each unknown's scale).
FD_STEP = 1e-6
#: Constraint-solver tolerance of the identification model.
SOLVER_TOLERANCE = 1e-12
#: Angle samples used to estimate a window's initial state (a local quadratic fit).
START_FIT_SAMPLES = 7


class CommandHistory:
    """A logged torque command held between its time stamps: averages over any interval, delayed."""

    def __init__(self, tau: Channel) -> None:
        self.t = tau.t
        self.u = tau.values
        steps = np.diff(self.t)[:, None] * self.u[:-1]
        self.cumulative = np.vstack([np.zeros((1, self.u.shape[1])), np.cumsum(steps, axis=0)])

    def integral(self, t: np.ndarray) -> np.ndarray:
        """``int_{t_first}^{t} u_cmd`` (the command before the first stamp is taken as the first one)."""
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 1)
        return self.cumulative[k] + self.u[k] * (t - self.t[k])[..., None]

    def averaged(self, t0: np.ndarray, h: float, nstep: int, delay: float) -> np.ndarray:
        """``(len(t0), nstep, n)``: the command delayed by ``delay``, averaged over each step from each ``t0``."""
        edges = t0[:, None] + h * np.arange(nstep + 1)[None, :] - delay
        c = self.integral(edges)
        return np.diff(c, axis=1) / h


@dataclass(frozen=True)
class Window:
    """One stretch of one log, simulated from its own initial state."""

    log: int
    t0: float  #: s, an angle sample instant
    t: np.ndarray  #: (k,) the angle samples in (t0, t0 + nstep h]
    q: np.ndarray  #: (k, n) measured angles there
    start: np.ndarray  #: (2n,) (q0, qd0) estimated from the samples around t0


def _start_state(q: Channel, i: int) -> np.ndarray:
    """``(q, qd)`` at sample ``i`` from a quadratic least-squares fit of the nearest samples."""
    lo = max(0, i - START_FIT_SAMPLES // 2)
    hi = min(len(q.t), lo + START_FIT_SAMPLES)
    lo = max(0, hi - START_FIT_SAMPLES)
    dt = q.t[lo:hi] - q.t[i]
    A = np.vander(dt, 3)
    coef = np.linalg.lstsq(A, q.values[lo:hi], rcond=None)[0]
    return np.concatenate([coef[2], coef[1]])


def make_windows(logs: Sequence[Log], length: float, h: float, max_delay: float) -> tuple[list[Window], int]:
    """Consecutive windows of ``round(length / h)`` steps over every log's usable span; and that step count."""
    nstep = max(1, round(length / h))
    span = nstep * h
    windows = []
    for k, lg in enumerate(logs):
        first = max(lg.q.t[0], lg.tau.t[0] + max_delay)
        last = min(lg.q.t[-1], lg.tau.t[-1] + lg.tau.period)
        i = int(np.searchsorted(lg.q.t, first - 1e-12))
        while i < len(lg.q.t) and lg.q.t[i] + span <= last + 1e-12:
            t0 = float(lg.q.t[i])
            j = int(np.searchsorted(lg.q.t, t0 + span + 1e-12 * span, side="right"))
            if j - (i + 1) >= 2:
                windows.append(Window(k, t0, lg.q.t[i + 1 : j], lg.q.values[i + 1 : j], _start_state(lg.q, i)))
            i = j - 1 if j - 1 > i else i + 1
    if not windows:
        spans = "; ".join(f"{lg.source}: {lg.span[0]:g} to {lg.span[1]:g} s" for lg in logs)
        raise InputError(
            logs[0].source, "<samples>", spans,
            f"angles and torques over at least one window of {span:g} s with two angle samples in it (--window is shorter)",
        )  # fmt: skip
    return windows, nstep


class Problem:
    """The least-squares problem over the unknowns ``x = [physical..., offsets..., delay?, window starts...]`` (SI)."""

    def __init__(
        self,
        design: Design | System,
        logs: Sequence[Log],
        unknowns: Sequence[Unknown],
        *,
        timestep: float,
        window: float,
        threads: int | None = None,
    ) -> None:
        self.design = design_of(design)
        self.logs = list(logs)
        self.n = self.design.n_joints
        self.joints = self.design.joints
        self.physical = [u for u in unknowns if u.role not in ("delay", "offset")]
        self.offsets = [u for u in unknowns if u.role == "offset"]
        self.delay = next((u for u in unknowns if u.role == "delay"), None)
        self.h = timestep
        max_delay = self.delay.upper if self.delay is not None else 0.0
        self.windows, self.nstep = make_windows(self.logs, window, timestep, max_delay)
        self.history = [CommandHistory(lg.tau) for lg in self.logs]
        self.P = len(self.physical) + len(self.offsets) + (1 if self.delay is not None else 0)
        self.nu = self.model({}).nu
        self.W = len(self.windows)
        self.threads = threads or os.cpu_count() or 1
        self._pool = mujoco.rollout.Rollout(nthread=self.threads if self.threads > 1 else 0)

    kind = "commanded"

    def close(self) -> None:
        self._pool.close()

    # ------------------------------------------------------------ what the fit and its checks ask
    def chunk_sizes(self) -> list[int]:
        """Samples of each stretch of the residual that is one time series (a window)."""
        return [w.q.shape[0] for w in self.windows]

    def noise_floor(self) -> float:
        """The logs' angle noise (rad), what a residual of a right model comes down to."""
        from equiv_bench.identify.identify import angle_noise

        return angle_noise(self.logs)

    def step_shift(self, x: np.ndarray, free: np.ndarray, J: np.ndarray) -> np.ndarray:
        """Twice the Gauss-Newton shift of the optimum when the model's step is halved (Euler: first order in h)."""
        r_half = self.residual(x, h=self.h / 2)
        D = self.scale_vector()[free]
        shift = -np.linalg.lstsq(J * D[None, :], r_half, rcond=None)[0] * D
        return 2 * np.abs(shift)

    def describe(self) -> dict[str, object]:
        return {
            "method": "output error, multiple shooting: windows replayed open loop from the logged torque in MuJoCo (mujoco.rollout), "
            "least squares by mujoco.minimize, intervals by mujoco.sysid.calculate_intervals (95% together) plus the step error",
            "torque": "commanded",
            "windows": self.W,
            "window_s": self.nstep * self.h,
            "timestep_s": self.h,
            "samples": int(sum(w.q.size for w in self.windows)),
        }

    # ------------------------------------------------------------ the vector
    @property
    def names(self) -> list[str]:
        return [u.name for u in self.unknowns]

    @property
    def unknowns(self) -> list[Unknown]:
        return self.physical + self.offsets + ([self.delay] if self.delay is not None else [])

    def offset_vector(self, values: dict[str, float]) -> np.ndarray:
        """``(n,)`` the encoder offsets of ``values`` (0 for a joint without an offset unknown)."""
        out = np.zeros(self.n)
        for u in self.offsets:
            out[u.joint] = values.get(u.name, 0.0)
        return out

    def start_vector(self) -> np.ndarray:
        return np.concatenate([[u.start for u in self.unknowns], np.concatenate([w.start for w in self.windows])])

    def scale_vector(self) -> np.ndarray:
        """Typical magnitudes: the unknowns' scales, and per window an angle of 0.1 rad and its rate over a window."""
        span = self.nstep * self.h
        state = np.concatenate([np.full(self.n, 0.1), np.full(self.n, 0.1 / span)])
        return np.concatenate([[u.scale for u in self.unknowns], np.tile(state, self.W)])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        x0 = self.start_vector()
        s = self.scale_vector()
        lo = np.concatenate([[u.lower for u in self.unknowns], x0[self.P :] - 100 * s[self.P :]])
        hi = np.concatenate([[u.upper for u in self.unknowns], x0[self.P :] + 100 * s[self.P :]])
        return lo, hi

    def values(self, x: np.ndarray) -> dict[str, float]:
        """The physical unknowns and the delay of a vector, by name (SI)."""
        return {name: float(v) for name, v in zip(self.names, x[: self.P], strict=True)}

    def starts(self, x: np.ndarray) -> np.ndarray:
        return x[self.P :].reshape(self.W, 2 * self.n)

    # ------------------------------------------------------------ simulation
    def model(self, values: dict[str, float], h: float | None = None) -> mujoco.MjModel:
        m = self.design.model({k: v for k, v in values.items() if k != DELAY})
        m.opt.timestep = h or self.h
        m.opt.tolerance = SOLVER_TOLERANCE
        disable_autoreset(m)
        return m

    def controls(self, delay: float, h: float, nstep: int) -> np.ndarray:
        """``(W, nstep, nu)``: every window's delayed, step-averaged command, on the joints' actuators."""
        out = np.zeros((self.W, nstep, self.nu))
        act = self.joints.ctrl_index
        for k, hist in enumerate(self.history):
            idx = [i for i, w in enumerate(self.windows) if w.log == k]
            if idx:
                out[np.ix_(idx, range(nstep), np.arange(self.nu)[act])] = hist.averaged(np.array([self.windows[i].t0 for i in idx]), h, nstep, delay)
        return out

    def _initial(self, model: mujoco.MjModel, starts: np.ndarray) -> np.ndarray:
        d = mujoco.MjData(model)
        mujoco.mj_forward(model, d)
        x = np.empty(mujoco.mj_stateSize(model, _STATE))
        mujoco.mj_getState(model, d, x, _STATE)
        init = np.tile(x, (len(starts), 1))
        iq = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME)
        qpos, dofs = np.arange(model.nq)[self.joints.qpos_index], np.arange(model.nv)[self.joints.dof_index]
        init[:, iq + qpos] = starts[:, : self.n]
        init[:, iq + model.nq + dofs] = starts[:, self.n :]
        return init

    def _rollout(self, models: list[mujoco.MjModel], init: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
        """``(batch, nstep + 1, n)`` joint angles, the initial ones first."""
        m0 = models[0]
        datas = [mujoco.MjData(m0) for _ in range(max(1, self.threads))]
        states, _ = self._pool.rollout(models, datas, init, ctrl)
        iq = mujoco.mj_stateSize(m0, mujoco.mjtState.mjSTATE_TIME)
        cols = iq + np.arange(m0.nq)[self.joints.qpos_index]
        return np.concatenate([init[:, None, cols], states[:, :, cols]], axis=1)

    def _sampled(self, q: np.ndarray, w: Window, h: float) -> np.ndarray:
        """Window ``w``'s simulated angles ``(nstep + 1, n)`` at its sample instants."""
        s = (w.t - w.t0) / h
        k = np.minimum(np.floor(s).astype(int), q.shape[0] - 2)
        f = (s - k)[:, None]
        return q[k] * (1 - f) + q[k + 1] * f

    def simulate(self, x: np.ndarray, h: float | None = None) -> list[np.ndarray]:
        """Every window's model angles at its sample instants, for the vector ``x``."""
        h = h or self.h
        nstep = round(self.nstep * self.h / h)
        vals = self.values(x)
        model = self.model(vals, h)
        ctrl = self.controls(vals.get(DELAY, 0.0), h, nstep)
        q = self._rollout([model] * self.W, self._initial(model, self.starts(x)), ctrl)
        return [self._sampled(q[i], w, h) for i, w in enumerate(self.windows)]

    def residual(self, x: np.ndarray, h: float | None = None) -> np.ndarray:
        """``q_measured - offset - q_model`` at every sample of every window, flattened (rad)."""
        pred = self.simulate(x, h)
        off = self.offset_vector(self.values(x))
        return np.concatenate([(w.q - off - p).ravel() for w, p in zip(self.windows, pred, strict=True)])

    def jacobian(self, x: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Forward differences ``d r / d x`` (steps of :data:`FD_STEP` times each scale)."""
        x = np.asarray(x, dtype=float).ravel()
        r = np.asarray(r, dtype=float).ravel()
        s = self.scale_vector()
        hi = self.bounds()[1]
        eps = FD_STEP * s
        eps = np.where(x + eps > hi, -eps, eps)  # step inward at an upper bound
        J = np.zeros((r.size, x.size))
        vals = self.values(x)
        delay = vals.get(DELAY, 0.0)
        base = self.model(vals)
        starts = self.starts(x)
        ctrl0 = self.controls(delay, self.h, self.nstep)
        init0 = self._initial(base, starts)
        offsets = np.cumsum([0] + [w.q.size for w in self.windows])
        off = self.offset_vector(vals)
        # An encoder offset: -1 on its joint's samples, exactly.
        joint_of_row = np.concatenate([np.tile(np.arange(self.n), len(w.t)) for w in self.windows])
        # The physical unknowns and the delay: every window.
        models, inits, ctrls, cols = [], [], [], []
        for c, u in enumerate(self.unknowns):
            if u.role == "offset":
                J[:, c] = -(joint_of_row == u.joint).astype(float)
                continue
            v = dict(vals)
            v[u.name] = vals[u.name] + eps[c]
            if u.name == DELAY:
                models += [base] * self.W
                ctrls.append(self.controls(v[DELAY], self.h, self.nstep))
            else:
                models += [self.model(v)] * self.W
                ctrls.append(ctrl0)
            inits.append(init0)
            cols.append(c)
        if models:
            q = self._rollout(models, np.concatenate(inits), np.concatenate(ctrls))
            for k, c in enumerate(cols):
                rc = np.concatenate([(w.q - off - self._sampled(q[k * self.W + i], w, self.h)).ravel() for i, w in enumerate(self.windows)])
                J[:, c] = (rc - r) / eps[c]
        # Each window's start: that window only.
        two_n = 2 * self.n
        pert = np.repeat(starts, two_n, axis=0)
        cols = np.arange(self.W * two_n)
        pert[cols, cols % two_n] += eps[self.P + cols]
        q = self._rollout([base] * len(pert), self._initial(base, pert), np.repeat(ctrl0, two_n, axis=0))
        for b in range(len(pert)):
            i = b // two_n
            w = self.windows[i]
            rows = slice(offsets[i], offsets[i + 1])
            rc = (w.q - off - self._sampled(q[b], w, self.h)).ravel()
            J[rows, self.P + b] = (rc - r[rows]) / eps[self.P + b]
        return J
