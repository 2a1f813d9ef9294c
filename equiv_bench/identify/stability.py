"""Is an experiment's closed loop stable on the arm as built, with its controller's delay? How well damped?

The paper's laws (PD and PID, Eq. 32; sliding mode, Eq. 28-31; any law of
:mod:`equiv_bench.control`) run on real hardware at a sample period ``T`` with a transport
delay ``d`` from reading the encoders to the torque acting (:mod:`~equiv_bench.identify.timing`).
A delay the paper never models can make a loop that is stable in simulation unstable on the
prototype: an identified 5 ms delay does so to the Earth arm's PD loop of
``experiments/rigid_arm_prototype_pd.yaml`` (its derivative gain over the mass matrix is a
316 1/s mode, and 316 1/s x 5 ms is past a quarter turn of phase). This module decides it, as
standard sampled-data analysis does (Franklin, Powell & Workman, *Digital Control of Dynamic
Systems*, ch. 4-6; not in the paper):

1. **Plant, linearised** about a point ``q0`` of the reference, at rest, from the arm's own MJCF
   (MuJoCo): ``M ddq = f(q, qd, ctrl)`` with ``f = qfrc_actuator + qfrc_passive - qfrc_bias``,
   ``M = mj_fullM`` (armature included), so ``dx/dt = A x + B du`` with ``x = (dq, dqd)`` and
   ``A = [[0, I], [M^-1 df/dq, M^-1 df/dqd]]``, ``B = [[0], [M^-1 df/dctrl]]`` (central
   differences: gravity's stiffness, the joints' viscous damping, springs, a position servo's
   own gains). Coulomb friction (``frictionloss``) is left out: it only dissipates, so it can
   stop a small oscillation but not one the linear loop grows (the simulation below has it).
2. **Law, linearised**: ``du_k = L dx_k`` with ``L = d u / d x`` of the experiment's own law as
   the runner builds it (its gains on that side, its design model, Eq. 25's compensation
   when on), by central differences at ``q0`` with the reference held there. A PID's integral
   is a state: ``I_{k+1} = I_k + T e_k``, ``u_k = ... + K_I I_{k+1}`` (its rectangle rule).
3. **Sampled, delayed loop** (exact, no Pade approximant): with ``d = m T + delta``
   (``0 <= delta < T``) the command of instant ``j`` acts over ``[jT + d, (j+1)T + d)``, so over a
   period ``x_{k+1} = Phi x_k + Gamma_0 u_{k-m} + Gamma_1 u_{k-m-1}`` with ``Phi = e^{A T}``,
   ``Gamma_0 = int_0^{T-delta} e^{A s} ds B``, ``Gamma_1 = e^{A (T-delta)} int_0^delta e^{A s} ds B``
   (the modified z-transform); the ``m + 1`` past commands are states. The loop is stable iff
   the spectral radius ``rho`` of the closed-loop matrix is below 1. Each eigenvalue ``z`` is a
   continuous mode ``s = ln(z) / T`` with damping ratio ``zeta = -Re(s) / |s|``; the worst
   (smallest) ``zeta`` over the modes says how well damped the loop is (``zeta < 0.1``: poorly
   damped, :data:`POORLY_DAMPED`).
4. The worst over points along the reference (:data:`POINTS`: start, along the move, goal) is
   the verdict, frozen-point as the law's gains are (the mass matrix changes along the path).
5. **Confirmed by simulation**: the experiment run on the arm as built with the delay
   (:func:`~equiv_bench.identify.prototype.run_prototype`, Coulomb friction and every
   nonlinearity in): the peak joint speed against the reference's peak speed (or ``0.1 Omega``
   for a set-point). A peak past :data:`DIVERGED_GROWTH` times it, or a last fifth of the run
   still moving at twice it, is a diverging run (:func:`growth`).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field, replace
from typing import Any

import mujoco
import numpy as np
import scipy.linalg

from equiv_bench.control.base import Controller, Target
from equiv_bench.control.joints import JointMap
from equiv_bench.errors import EquivBenchError
from equiv_bench.experiment.runner import Prepared, RunResult, evaluate, make_controller, plant_model, run, simulate_side
from equiv_bench.experiment.simulate import simulate
from equiv_bench.identify.prototype import run_prototype
from equiv_bench.identify.timing import Timed, Timing

#: A mode whose damping ratio is below this is poorly damped (a tenth of critical: it rings for
#: about 1 / (2 pi 0.1) ~ 1.6 periods per e-fold of decay).
POORLY_DAMPED = 0.1
#: Points along the reference the loop is linearised at (start, along the move, goal).
POINTS = 5
#: Peak simulated joint speed over the reference's peak speed past which the run diverges.
DIVERGED_GROWTH = 10.0
#: The last part of a simulated run (a fraction of it) whose speed says whether the loop settled.
LATE = 0.2
#: Relative step of the central differences (of the angles, in rad; of the velocities, rad/s; of the controls).
FD_STEP = 1e-6


@dataclass(frozen=True)
class Linearised:
    """The sampled, delayed closed loop at one point: its matrix and what its eigenvalues say."""

    q0: np.ndarray
    matrix: np.ndarray
    period: float
    spectral_radius: float
    worst_damping: float  #: the smallest damping ratio of the loop's modes (1 if none oscillates or all are dead-beat)
    worst_mode_Hz: float  #: the frequency of that mode
    parts: tuple[Any, ...] = ()  #: ``(A, B, L, Ki, C)``: the loop again at another delay (:func:`delay_margin`)

    def at_delay(self, delay: float) -> float:
        """The spectral radius of the same loop with ``delay`` instead."""
        A, B, L, Ki, C = self.parts
        return modes(closed_loop(A, B, L, self.period, delay, Ki, C), self.period)[0]


@dataclass
class LoopStability:
    """The verdict on one side's loop (module docstring)."""

    side: str  #: ``system1`` / ``system2`` (or the recipe's arm)
    system: str
    controller: str
    period: float  #: s
    delay: float  #: s
    points: list[Linearised]
    simulation: dict[str, Any] | None = None
    notes: list[str] = field(default_factory=list)
    margin: float | None = None  #: s, the smallest delay that makes the loop unstable (:func:`delay_margin`)

    @property
    def worst(self) -> Linearised:
        return max(self.points, key=lambda p: (p.spectral_radius, -p.worst_damping))

    @property
    def spectral_radius(self) -> float:
        return self.worst.spectral_radius

    @property
    def worst_damping(self) -> float:
        return min(p.worst_damping for p in self.points)

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def status(self) -> str:
        """``unstable``, ``poorly damped`` or ``stable``."""
        if not self.stable:
            return "unstable"
        return "poorly damped" if self.worst_damping < POORLY_DAMPED else "stable"

    def to_dict(self) -> dict[str, Any]:
        w = self.worst
        worst_zeta = min(self.points, key=lambda p: p.worst_damping)
        return {
            "side": self.side, "system": self.system, "controller": self.controller, "status": self.status,
            "stable": self.stable, "spectral_radius": self.spectral_radius, "worst_damping_ratio": self.worst_damping,
            "worst_mode_Hz": worst_zeta.worst_mode_Hz, "at_q_rad": w.q0.tolist(),
            "period_s": self.period, "delay_s": self.delay, "delay_periods": self.delay / self.period,
            "poorly_damped_below": POORLY_DAMPED, "delay_margin_s": self.margin,
            "points": [{"q_rad": p.q0.tolist(), "spectral_radius": p.spectral_radius, "worst_damping_ratio": p.worst_damping} for p in self.points],
            "efold_s": self.efold_seconds, "simulation": self.simulation, "notes": self.notes, "warning": self.warning(),
            "method": "sampled-data loop linearised about the reference (M from mj_fullM, the law's gains by central differences), "
                      "the delay exact by the modified z-transform; confirmed by simulating the experiment with the delay",
        }  # fmt: skip

    @property
    def efold_seconds(self) -> float | None:
        """How long the worst mode takes to grow (unstable) or decay by a factor e: ``T / |ln rho|``."""
        rho = self.spectral_radius
        return self.period / abs(math.log(rho)) if rho > 0 and rho != 1 else None

    def warning(self) -> str | None:
        """One line when the loop is unstable or poorly damped, else ``None``."""
        if self.status == "stable":
            return None
        zeta_at = min(self.points, key=lambda p: p.worst_damping)
        if not self.stable:
            what = f"UNSTABLE (spectral radius {self.spectral_radius:.4f} > 1: it grows e-fold every {self.efold_seconds:.3g} s"
        else:
            what = f"POORLY DAMPED (spectral radius {self.spectral_radius:.4f}"
        margin = f"; stable below a delay of {self.margin * 1e3:.4g} ms" if self.margin else ""
        sim = ""
        if self.simulation is not None:
            s = self.simulation
            if s["diverged"]:
                sim = f"; simulated with the delay, |qd| reaches {s['peak_qd_rad_s']:.3g} rad/s ({s['growth']:.3g} x the reference's)"
            elif not self.stable:
                sim = (f"; the {s.get('seconds_simulated', 0):.3g} s simulated with the delay (Coulomb friction in) do not diverge "
                       f"(peak |qd| {s['peak_qd_rad_s']:.3g} rad/s): friction or the run's length holds the growth there")  # fmt: skip
        return (f"WARNING: {self.system}'s closed loop ({self.controller} every {self.period * 1e3:.3g} ms, delay {self.delay * 1e3:.4g} ms "
                f"= {self.delay / self.period:.2f} periods) is {what}, worst damping ratio {self.worst_damping:.3f} at {zeta_at.worst_mode_Hz:.3g} Hz)"
                f"{margin}{sim}: its results on this arm do not stand for the designed loop")  # fmt: skip


# ------------------------------------------------------------------ the linear algebra
def zoh_gamma(A: np.ndarray, B: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``(e^{A t}, int_0^t e^{A s} ds B)`` by one matrix exponential of ``[[A, B], [0, 0]] t``."""
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    E = scipy.linalg.expm(big * t)
    return E[:n, :n], E[:n, n:]


def closed_loop(A: np.ndarray, B: np.ndarray, L: np.ndarray, period: float, delay: float, Ki: np.ndarray | None = None,
                C: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """The sampled loop's matrix (module docstring, 3): state ``(x_k, [I_k], u_{k-1}, ..., u_{k-m-1})``.

    ``dx/dt = A x + B u``; ``u_k = L x_k (+ Ki I_k)``; with an integral, ``I_{k+1} = I_k - T C x_k``
    (``C`` picks the controlled angles; ``e = -C x``), and ``L`` includes the ``K_I T`` of the
    rectangle rule. ``delay = m T + delta``."""
    T = period
    m = math.floor(delay / T + 1e-9)
    delta = max(delay - m * T, 0.0)
    if delta < 1e-12 * T:
        delta = 0.0
    nx, nu = B.shape
    Phi, G0 = zoh_gamma(A, B, T - delta)
    Phi_d, Gd = zoh_gamma(A, B, delta) if delta > 0 else (np.eye(nx), np.zeros((nx, nu)))
    Phi_full = Phi @ Phi_d
    Gamma0 = G0  # acts on u_{k-m}
    Gamma1 = Phi @ Gd  # acts on u_{k-m-1}
    ni = Ki.shape[1] if Ki is not None else 0
    nz = nx + ni + (m + 1) * nu
    F = np.zeros((nz, nz))
    # u_k as a row block of the state
    U = np.zeros((nu, nz))
    U[:, :nx] = L
    if Ki is not None:
        U[:, nx : nx + ni] = Ki
    past = nx + ni  # u_{k-1} starts here; u_{k-i} at past + (i - 1) nu

    def block(i: int) -> slice:
        return slice(past + (i - 1) * nu, past + i * nu)

    F[:nx, :nx] = Phi_full
    F[:nx] += Gamma0 @ (U if m == 0 else _pick(nz, block(m)))
    F[:nx] += Gamma1 @ _pick(nz, block(m + 1))
    if Ki is not None:
        assert C is not None
        F[nx : nx + ni, nx : nx + ni] = np.eye(ni)
        F[nx : nx + ni, :nx] = -T * C
    F[block(1)] = U
    for i in range(2, m + 2):
        F[block(i), block(i - 1)] = np.eye(nu)
    return F


def _pick(nz: int, s: slice) -> np.ndarray:
    P = np.zeros((s.stop - s.start, nz))
    P[:, s] = np.eye(s.stop - s.start)
    return P


def modes(F: np.ndarray, period: float) -> tuple[float, float, float]:
    """``(rho, worst zeta, its frequency Hz)`` of the loop matrix ``F`` (eigenvalues at 0, the delay line's, skipped)."""
    z = np.linalg.eigvals(F)
    rho = float(np.max(np.abs(z)))
    worst, freq = 1.0, 0.0
    for zi in z:
        if abs(zi) < 1e-9:
            continue
        s = cmath.log(complex(zi)) / period
        zeta = 0.0 if abs(s) < 1e-12 else -s.real / abs(s)
        if zeta < worst:
            worst, freq = zeta, abs(s.imag) / (2 * math.pi)
    return rho, float(worst), float(freq)


# ------------------------------------------------------------------ linearising the arm and the law
def plant_linear(model: mujoco.MjModel, joints: JointMap, q0: np.ndarray, u0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of ``M ddq = f(q, qd, ctrl)`` at ``(q0, 0, u0)`` (module docstring, 1); ``q0, u0`` on the controlled joints."""
    if model.nq != model.nv:
        raise ValueError("a model with ball or free joints (nq != nv) is not linearised here")
    d = mujoco.MjData(model)
    nv = model.nv
    qi, ci = (np.asarray(getattr(joints, a)) for a in ("qpos", "actuators"))
    base_q = model.qpos0.copy()
    base_q[qi] = q0
    base_c = np.zeros(model.nu)
    base_c[ci] = u0

    def f(q: np.ndarray, qd: np.ndarray, c: np.ndarray) -> np.ndarray:
        d.qpos[:], d.qvel[:], d.ctrl[:] = q, qd, c
        mujoco.mj_forward(model, d)
        return d.qfrc_actuator + d.qfrc_passive - d.qfrc_bias

    zero = np.zeros(nv)
    d.qpos[:] = base_q
    mujoco.mj_forward(model, d)
    M = np.zeros((nv, nv))
    mujoco.mj_fullM(model, d, M)
    dq, dv = np.zeros((nv, nv)), np.zeros((nv, nv))
    for k in range(nv):
        e = np.zeros(nv)
        e[k] = FD_STEP
        dq[:, k] = (f(base_q + e, zero, base_c) - f(base_q - e, zero, base_c)) / (2 * FD_STEP)
        dv[:, k] = (f(base_q, e, base_c) - f(base_q, -e, base_c)) / (2 * FD_STEP)
    dc = np.zeros((nv, len(ci)))
    for j, a in enumerate(ci):
        e = np.zeros(model.nu)
        h = FD_STEP * max(1.0, abs(base_c[a]))
        e[a] = h
        dc[:, j] = (f(base_q, zero, base_c + e) - f(base_q, zero, base_c - e)) / (2 * h)
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, :nv] = Minv @ dq
    A[nv:, nv:] = Minv @ dv
    B = np.vstack([np.zeros((nv, len(ci))), Minv @ dc])
    return A, B


def law_linear(law: Controller, joints: JointMap, nv: int, q0: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """``(u0, L)``: the law's output at ``q0`` at rest with the reference held there, and ``du/dx`` (x over every dof)."""
    n = len(q0)
    target = Target(q=np.array(q0, dtype=float), qd=np.zeros(n), qdd=np.zeros(n))

    def u(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        law.reset()
        return np.array(law(0.0, q, qd, target, period), dtype=float)

    q0 = np.asarray(q0, dtype=float)
    u0 = u(q0, np.zeros(n))
    L = np.zeros((n, 2 * nv))
    dofs = list(joints.dofs)
    for j in range(n):
        e = np.zeros(n)
        e[j] = FD_STEP
        L[:, dofs[j]] = (u(q0 + e, np.zeros(n)) - u(q0 - e, np.zeros(n))) / (2 * FD_STEP)
        L[:, nv + dofs[j]] = (u(q0, e) - u(q0, -e)) / (2 * FD_STEP)
    law.reset()
    return u0, L


def linearise(model: mujoco.MjModel, law: Controller, joints: JointMap, q0: np.ndarray, period: float, delay: float,
              Ki: np.ndarray | None = None) -> Linearised:  # fmt: skip
    """The loop at one point (module docstring, 1-3); ``Ki``: a PID's integral gains (per joint)."""
    u0, L = law_linear(law, joints, model.nv, q0, period)
    A, B = plant_linear(model, joints, q0, u0)
    Kmat = C = None
    if Ki is not None and np.any(Ki):
        n = len(q0)
        Kmat = np.diag(np.asarray(Ki, dtype=float))
        C = np.zeros((n, 2 * model.nv))
        C[np.arange(n), list(joints.dofs)] = 1.0
    F = closed_loop(A, B, L, period, delay, Kmat, C)
    rho, zeta, freq = modes(F, period)
    return Linearised(np.asarray(q0, dtype=float), F, period, rho, zeta, freq, (A, B, L, Kmat, C))


def delay_margin(points: list[Linearised], most_periods: float = 40.0) -> float | None:
    """The smallest delay (s) at which any point's loop loses stability (bisection to 0.1% of a period,
    from 0 up to ``most_periods`` periods); ``0`` if unstable without delay, ``None`` if stable up to there."""
    T = points[0].period
    rho = lambda d: max(p.at_delay(d) for p in points)  # noqa: E731
    if rho(0.0) >= 1.0:
        return 0.0
    lo, hi = 0.0, T
    while rho(hi) < 1.0:
        lo, hi = hi, hi * 2
        if hi > most_periods * T:
            return None
    while hi - lo > 1e-3 * T:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rho(mid) < 1.0 else (lo, mid)
    return hi


def path_points(start: np.ndarray, goal: np.ndarray, count: int = POINTS) -> list[np.ndarray]:
    """``count`` points from ``start`` to ``goal`` (one when they are the same)."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if np.allclose(start, goal):
        return [goal]
    return [start + (goal - start) * s for s in np.linspace(0.0, 1.0, count)]


def assess(model: mujoco.MjModel, law: Controller, joints: JointMap, points: list[np.ndarray], period: float, delay: float, *,
           side: str, system: str, controller: str, Ki: np.ndarray | None = None) -> LoopStability:  # fmt: skip
    """The linear verdict over ``points`` (no simulation)."""
    out = LoopStability(side, system, controller, period, delay, [linearise(model, law, joints, q, period, delay, Ki) for q in points])
    out.margin = delay_margin(out.points)
    if np.any(model.dof_frictionloss > 0):
        out.notes.append("Coulomb friction (frictionloss) is not in the linear model (it only dissipates); the simulation has it")
    return out


def _ki(gains: dict[str, np.ndarray]) -> np.ndarray | None:
    return gains.get("Ki")


# ------------------------------------------------------------------ an experiment's side
def side_stability(prepared: Prepared, label: str, delay: float, xml: str | None = None, *, simulate_run: bool = True) -> LoopStability:
    """``label``'s loop in ``prepared`` (an experiment), its plant ``xml`` (default: the side's as-built
    MJCF), its commands ``delay`` s late; confirmed by simulating the experiment so (module docstring)."""
    side = prepared.sides[label]
    built = replace(side, xml=xml) if xml is not None else side
    model = plant_model(built)
    period = side.sample_steps * side.timestep
    law = make_controller(prepared, built)
    ref = prepared.reference
    result = assess(model, law, side.joints, path_points(ref.start, ref.goal), period, delay, side=label, system=side.name,
                    controller=prepared.experiment.controller.kind, Ki=_ki(side.gains))  # fmt: skip
    if simulate_run:
        result.simulation = _simulated(prepared, label, built.xml, delay)
    return result


def _reference_peak_speed(prepared: Prepared, label: str) -> float:
    side = prepared.sides[label]
    ref = prepared.reference
    t = np.linspace(0.0, side.duration, 2001)
    peak = max(float(np.max(np.abs(ref.target(ti, side.Omega).qd))) for ti in t)
    return max(peak, 0.1 * side.Omega)


def _simulated(prepared: Prepared, label: str, xml: str, delay: float) -> dict[str, Any]:
    ref_peak = _reference_peak_speed(prepared, label)
    try:
        r = run_prototype(prepared, xml, Timing(delay=delay), label=label)
    except EquivBenchError as err:
        return {"peak_qd_rad_s": math.inf, "reference_peak_qd_rad_s": ref_peak, "growth": math.inf, "diverged": True, "error": str(err)}
    return growth(r.trajectory.t, r.trajectory.qd, ref_peak)


def growth(t: np.ndarray, qd: np.ndarray, reference_peak: float) -> dict[str, Any]:
    """The simulation's verdict: the peak ``|qd|`` over the reference's peak speed, and over the last
    :data:`LATE` of the run. Diverged when the peak passes :data:`DIVERGED_GROWTH` times the reference's,
    or the last part still moves at more than twice the reference's peak (a loop that settles has stopped)."""
    speed = np.abs(qd)
    late = speed[t >= t[0] + (1 - LATE) * (t[-1] - t[0])]
    peak, late_peak = float(np.max(speed)), float(np.max(late))
    return {"peak_qd_rad_s": peak, "late_peak_qd_rad_s": late_peak, "reference_peak_qd_rad_s": reference_peak,
            "growth": peak / reference_peak, "diverged": bool(peak > DIVERGED_GROWTH * reference_peak or late_peak > 2 * reference_peak),
            "seconds_simulated": float(t[-1] - t[0])}  # fmt: skip


def experiment_stability(prepared: Prepared, delay: float, xml: str | None = None, *, flight: bool = True) -> dict[str, Any]:
    """The prototype's loop (system 2: ``xml`` as built, ``delay``) and, with ``flight``, the flight arm's
    (system 1, its own plant) with the same nondimensional delay ``delay Omega_2 / Omega_1``: the delay the
    flight hardware would need for the two to stay equivalent. Returns ``{"prototype": ..., "flight": ...,
    "warnings": [...]}`` (the ``stability`` of the commands' JSON)."""
    proto = side_stability(prepared, "system2", delay, xml)
    out: dict[str, Any] = {"prototype": proto.to_dict()}
    checked = [proto]
    if flight:
        s1, s2 = prepared.sides["system1"], prepared.sides["system2"]
        fl = side_stability(prepared, "system1", delay * s2.Omega / s1.Omega)
        fl.notes.append("the flight arm with the prototype's delay scaled by Omega (the same Pi_delay)")
        out["flight"] = fl.to_dict()
        checked.append(fl)
    out["warnings"] = [w for w in (c.warning() for c in checked) if w]
    return out


# ------------------------------------------------------------------ the experiment run with the delay (identify --experiment)
class _DelayedLaw(Timed):
    """:class:`Timed` that also logs its inner law's signals (Eq. 25's ``inner`` and ``compensation``)."""

    def __init__(self, inner: Controller, timing: Timing, h: float) -> None:
        self.logged = ("command", *inner.logged)  # type: ignore[misc]
        super().__init__(inner, timing, h)

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        out = super().torque(t, q, qd, target, dt)
        self.last = self.last | dict(getattr(self.inner, "last", {}))
        return out


def run_with_delay(exp: Any, prepared: Prepared, delay: float, label: str = "system2") -> RunResult:
    """``run(exp, prepared=prepared)`` with ``label``'s commands acting ``delay`` s late (the identified
    transport delay), its law at the experiment's own period; the other side as ``run`` simulates it."""
    if delay <= 0:
        return run(exp, prepared=prepared)
    trajectories = {}
    ref = prepared.reference
    for lbl, side in prepared.sides.items():
        if lbl != label:
            trajectories[lbl] = simulate_side(prepared, side)
            continue
        model = plant_model(side)
        timed = _DelayedLaw(make_controller(prepared, side), Timing(period=side.sample_steps * side.timestep, delay=delay), side.timestep)
        Omega = side.Omega
        trajectories[lbl] = simulate(
            model, timed, lambda t, Omega=Omega: ref.target(t, Omega), ref.start, side.duration, sample_steps=1,
            log_stride=side.log_stride, where=f"{exp.source}: {lbl} ({side.name}) with a {delay:.3g} s delay", joints=side.joints,
        )  # fmt: skip
    return evaluate(prepared, trajectories)


# ------------------------------------------------------------------ a make-log recipe
def recipe_stability(plan: Any, trajectory: Any = None) -> LoopStability:
    """The loop a make-log recipe runs (``plan``: :func:`~equiv_bench.identify.synthetic.plan_log`'s): its
    law on the arm as built (``plan.truth``) with the recipe's delay. An experiment's motion is its
    prototype side; an excitation's law is linearised at the excitation's centre and at centre +-
    amplitude. ``trajectory`` (the log's own true states, when it was simulated) is the simulation."""
    from pathlib import Path

    from equiv_bench.control import load_controller_class
    from equiv_bench.experiment.files import load_experiment
    from equiv_bench.experiment.runner import parse_gains, prepare
    from equiv_bench.identify import synthetic as syn
    from equiv_bench.models import build_model, build_xml
    from equiv_bench.similitude.units import TIME

    recipe = plan.recipe
    base = Path(recipe.source).parent
    if recipe.motion.experiment is not None:
        prepared = prepare(load_experiment(base / recipe.motion.experiment))
        side = prepared.sides["system2"]
        truth = plan.truth
        xml = build_xml(truth) if not isinstance(truth, syn.ModelTruth) else truth.design.plant_xml(side, truth.values)
        out = side_stability(prepared, "system2", plan.delay, xml, simulate_run=False)
        ref_peak = _reference_peak_speed(prepared, "system2")
    else:
        exc = recipe.motion.excitation
        truth = plan.truth
        if isinstance(truth, syn.ModelTruth):
            model, joints, design_model = truth.design.plant_model(truth.values), truth.design.joints, truth.design.plant_model({})
        else:
            model, joints, design_model = build_model(truth), JointMap.first(truth.n_joints), build_model(plan.design)
        n = joints.n
        cls = load_controller_class(exc.controller.kind, file=recipe.source, key="motion.excitation.controller.kind")
        gains = parse_gains(cls, syn._GainsView(exc.controller, recipe.source), n)  # type: ignore[arg-type]
        law = cls(gains, n, design_model if cls.NEEDS_MODEL else None, joints=joints)
        h = model.opt.timestep / recipe.substeps
        model.opt.timestep = h
        period = (
            syn._quantity(recipe, "controller_period", recipe.controller_period, TIME, "a period", True) if recipe.controller_period else h
        )
        ms = syn.multisine(recipe, n, np.random.default_rng(recipe.seed))
        amp = np.sum(ms.amplitudes, axis=1)
        points = [ms.center, ms.center + amp, ms.center - amp]
        out = assess(model, law, joints, points, period, plan.delay, side="arm as built", system=getattr(truth, "name", "the arm"),
                     controller=exc.controller.kind, Ki=_ki(gains))  # fmt: skip
        ref_peak = float(np.sum(ms.amplitudes * 2 * np.pi * ms.frequencies, axis=1).max())
    if trajectory is not None:
        out.simulation = growth(trajectory.t, trajectory.qd, ref_peak) | {"what": "the log's own run (the true states)"}
    return out
