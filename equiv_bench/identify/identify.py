"""Identification of an as-built prototype from its logs, with ``mujoco.sysid``: values, intervals, flags.

1. Least squares over the unknowns and every window's start (:class:`~equiv_bench.identify.fit.Problem`),
   solved by ``mujoco.minimize.least_squares`` (the solver ``mujoco.sysid.optimize`` uses; called
   directly because ``sysid.optimize``'s mujoco backend keeps every iteration's Jacobian, tens of
   MB here) from the design values, scaled by the unknowns' magnitudes, within physical bounds.
2. Confidence intervals: ``mujoco.sysid.calculate_intervals`` at the optimum (Student t, noise
   variance from the residual), on the column-scaled Jacobian, each at the level that makes all
   of them hold together with 95% (Šidák: ``1 - 0.95^(1/P)`` for P parameters; "every
   identified parameter is within its interval" is one claim about all of them), widened by the long-run
   variance of the residual (quantisation makes it correlated: :func:`correlation_inflation`).
   Window starts are unknowns too, so each interval already allows for them.
3. The model's own step error: the fit is repeated, to first order (one Gauss-Newton step from
   the optimum), with the step halved; Euler's error is first order in ``h``, so the step
   error of the identified values is about twice that shift, and it is added to each interval.
4. Before the fit, parameters the motion sees only in a fixed combination (correlation above
   0.9999 in the Jacobian at the design: ``J1yy`` and ``Ih1`` both only add to the inertia
   about joint 1) are found, and one of each such pair is held at its design value.
5. A parameter whose interval is wider than its value is **unidentifiable** from these logs (its
   value is not reported): it is held at its design value (0 for friction or a delay the design
   lacks, i.e. the logs cannot tell it from 0) and the fit is repeated, worst first, until every
   free parameter's interval is narrower than the parameter. A held parameter is listed with
   the parameters its estimate was correlated with (they absorb its share).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco.minimize
import numpy as np
import scipy.optimize
from mujoco import sysid

from equiv_bench.errors import InputError
from equiv_bench.identify.fit import Problem
from equiv_bench.identify.logs import Log
from equiv_bench.identify.unknowns import DELAY, NOT_SEEN, Unknown, as_built, relative_change
from equiv_bench.similitude.system import System

#: The intervals hold *together* with probability 1 - ALPHA (each at the Šidák level, :func:`each_alpha`).
ALPHA = 0.05
MAX_ITERATIONS = 60
#: Residual lags (samples) in the long-run variance of :func:`correlation_inflation`.
MAX_LAG = 50
#: Correlation above which a held parameter is said to be confounded with another.
CONFOUNDED = 0.9
#: Correlation (at the start, from the design) above which two parameters are the same to the motion.
STRUCTURAL = 0.9999


@dataclass
class Estimate:
    """One identified unknown."""

    unknown: Unknown
    value: float  #: SI (the design value when unidentifiable)
    statistical: float  #: half-width from the noise (the intervals of all parameters hold together with 95%)
    step_error: float  #: the identification model's step error (twice the shift when h is halved)
    identifiable: bool
    note: str = ""

    @property
    def interval(self) -> float:
        """The stated half-width: statistical plus step error."""
        return self.statistical + self.step_error

    def to_dict(self) -> dict[str, Any]:
        u = self.unknown
        out: dict[str, Any] = {
            "parameter": u.name,
            "unit": u.unit,
            "design": u.design,
            "scale": u.scale,
            "identifiable": self.identifiable,
        }
        if self.identifiable:
            out |= {
                "identified": self.value,
                "interval": self.interval,
                "interval_statistical": self.statistical,
                "interval_step_error": self.step_error,
                "relative_change": _finite(relative_change(u.design, self.value)),
                "relative_interval": self.interval / abs(self.value) if self.value else None,
            }
        else:
            out |= {"identified": None, "held_at": self.value, "interval_when_free": _finite(self.interval)}
        return out | ({"note": self.note} if self.note else {})


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


@dataclass
class Identification:
    design: System
    as_built: System
    logs: list[Log]
    estimates: list[Estimate]
    problem: Problem
    x: np.ndarray  #: the final vector (physical, delay, window starts)
    covariance: np.ndarray  #: statistical covariance of the free unknowns (SI), in :attr:`free` order
    free: list[str]  #: the unknowns free in the final fit
    residual_rms: np.ndarray  #: (n,) per joint, rad
    inflation: float  #: the long-run variance factor of correlated residuals (:func:`correlation_inflation`)
    iterations: int
    fits: int
    seconds: float
    trace: dict[str, list[Any]] = field(default_factory=dict)
    predicted: list[np.ndarray] = field(default_factory=list)  #: every window's identified-model angles at its samples
    predicted_design: list[np.ndarray] = field(default_factory=list)  #: the same for the design (the fit's start)

    def estimate(self, name: str) -> Estimate:
        return next(e for e in self.estimates if e.unknown.name == name)

    @property
    def identified(self) -> list[Estimate]:
        return [e for e in self.estimates if e.identifiable]

    @property
    def delay(self) -> float:
        return next((e.value for e in self.estimates if e.unknown.name == DELAY), 0.0)

    def values(self) -> dict[str, float]:
        """The as-built values of every estimated unknown (identified or held), SI."""
        return {e.unknown.name: e.value for e in self.estimates}

    def to_dict(self) -> dict[str, Any]:
        n = self.design.n_joints
        not_seen = {}
        for pattern, why in NOT_SEEN.items():
            names = [pattern.format(i=i) for i in range(1, self.design.n_links + 1)] if "{i}" in pattern else [pattern]
            for name in names:
                if self.design.has(name):
                    not_seen[name] = why
        return {
            "design": self.design.source,
            "as_built_name": self.as_built.name,
            "logs": [lg.summary() for lg in self.logs],
            "parameters": [e.to_dict() for e in self.estimates],
            "free_in_final_fit": self.free,
            "covariance_statistical": {"order": self.free, "matrix": self.covariance.tolist()},
            "not_identifiable_from_planar_motion": not_seen,
            "held_at_design": [
                name for name in self.design.parameters if name not in self.free and name not in not_seen and name not in ("g", "Omega")
            ],
            "fit": {
                "method": "output error, multiple shooting: windows replayed open loop from the logged torque in MuJoCo (mujoco.rollout), "
                "least squares by mujoco.minimize, intervals by mujoco.sysid.calculate_intervals (95% together) plus the step error",
                "windows": self.problem.W,
                "window_s": self.problem.nstep * self.problem.h,
                "timestep_s": self.problem.h,
                "samples": int(sum(w.q.size for w in self.problem.windows)),
                "residual_rms_rad": {f"q{j + 1}": float(self.residual_rms[j]) for j in range(n)},
                "residual_correlation_inflation": self.inflation,
                "iterations": self.iterations,
                "fits": self.fits,
                "seconds": self.seconds,
                "confidence": 1 - ALPHA,
                "confidence_meaning": "simultaneous: every identified parameter within its interval together (Sidak), plus the step error",
            },
        }


# ------------------------------------------------------------------ solving
#: Default wall-time budget of one identification (s): ``--max-seconds``.
MAX_SECONDS = 1800.0


@dataclass
class WallBudget:
    """The wall time an identification may take; checked at every iteration of the fit."""

    seconds: float
    start: float = field(default_factory=time.perf_counter)

    def check(self) -> None:
        elapsed = time.perf_counter() - self.start
        if elapsed > self.seconds:
            raise InputError(
                "<argument>", "--max-seconds", self.seconds,
                f"a fit that ends within it: stopped after {elapsed:.0f} s, not converged (a log of another arm or design, "
                "or too many windows: --window longer, a shorter log; or raise --max-seconds if you mean it)",
            )  # fmt: skip

    def estimate(self, problem: Problem, free: int) -> str:
        """One line: the measured cost of a Jacobian and what the fit may take at most, against the budget."""
        t0 = time.perf_counter()
        x = problem.start_vector()
        problem.jacobian(x, problem.residual(x))
        per = time.perf_counter() - t0
        worst = per * MAX_ITERATIONS * max(free, 1)
        if per * 3 > self.seconds:  # not even three iterations fit
            raise InputError("<argument>", "--max-seconds", self.seconds, f"at least {per * 3:.0f} s: one iteration of this fit takes {per:.1f} s "
                             f"({problem.W} windows, {free} unknowns)")  # fmt: skip
        return (f"identify: {problem.W} windows, {free} unknowns; an iteration takes {per:.2g} s, at most {MAX_ITERATIONS} per fit "
                f"(at worst about {worst:.0f} s with every refit; budget --max-seconds {self.seconds:g})")  # fmt: skip


def _solve(
    problem: Problem, x0: np.ndarray, free: np.ndarray, trace: dict[str, list[Any]], progress: Any = None, budget: WallBudget | None = None
) -> tuple[np.ndarray, int]:
    """Least squares over the ``free`` entries of the vector (the others fixed at ``x0``)."""
    scale = problem.scale_vector()[free]
    lo, hi = (b[free] for b in problem.bounds())
    full = x0.copy()

    def expand(z: np.ndarray) -> np.ndarray:
        x = full.copy()
        x[free] = z
        return x

    def residual(z: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        if z.ndim == 1:
            return problem.residual(expand(z))
        return np.stack([problem.residual(expand(z[:, c])) for c in range(z.shape[1])], axis=1)

    def jacobian(z: np.ndarray, r: np.ndarray) -> np.ndarray:
        x = expand(np.asarray(z, dtype=float).ravel())
        return problem.jacobian(x, r)[:, free]

    trace.clear()  # the report shows the last fit's trace

    def record(logs: list[Any]) -> None:
        trace.setdefault("objective", []).append(float(logs[-1].objective))
        trace.setdefault("candidate", []).append(np.asarray(logs[-1].candidate).ravel()[: int(np.sum(free[: problem.P]))].copy())
        if progress is not None:
            progress(1)
        if budget is not None:
            budget.check()

    z0 = np.clip(x0[free], lo + 1e-12 * (hi - lo), hi - 1e-12 * (hi - lo))
    z, log = mujoco.minimize.least_squares(
        z0,
        residual,
        bounds=[lo, hi],
        jacobian=jacobian,
        x_scale=scale,
        max_iter=MAX_ITERATIONS,
        verbose=mujoco.minimize.Verbosity.SILENT,
        iter_callback=record,
    )
    return expand(np.asarray(z).ravel()), len(log)


def each_alpha(count: int, alpha: float = ALPHA) -> float:
    """Šidák: the level of each of ``count`` intervals so that all hold together with ``1 - alpha``."""
    return 1.0 - (1.0 - alpha) ** (1.0 / max(count, 1))


def correlation_inflation(problem: Problem, r: np.ndarray, lags: int = MAX_LAG) -> float:
    """``1 + 2 sum_k (1 - k/(L+1)) rho_k``: how much correlated residuals widen the variance (Bartlett weights).

    ``sysid.calculate_intervals`` takes the residuals as independent; an encoder's quantisation
    error is not (it stays put while a joint barely moves), so the variance is multiplied by
    this long-run factor (the effective sample count is N over it; largest over the joints),
    estimated from the residual's autocorrelation inside the windows. At least 1."""
    n = problem.n
    sizes = [w.q.shape[0] for w in problem.windows]
    chunks = np.split(r.reshape(-1, n), np.cumsum(sizes)[:-1])
    var = np.mean(r.reshape(-1, n) ** 2, axis=0)
    worst = 1.0
    for j in range(n):
        total = 1.0
        for k in range(1, lags + 1):
            pairs = [(c[:-k, j], c[k:, j]) for c in chunks if len(c) > k]
            if not pairs or var[j] == 0:
                break
            rho = sum(float(a @ b) for a, b in pairs) / sum(len(a) for a, _ in pairs) / var[j]
            total += 2 * (1 - k / (lags + 1)) * rho
        worst = max(worst, total)
    return worst


def _intervals(problem: Problem, x: np.ndarray, free: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """``(statistical half-widths, covariance, Jacobian, inflation)`` of the free entries: ``sysid.calculate_intervals``,
    widened for correlated residuals (:func:`correlation_inflation`)."""
    J = problem.jacobian(x, r)[:, free]
    D = problem.scale_vector()[free]
    cov_z, half_z = sysid.calculate_intervals([r], J * D[None, :], alpha=each_alpha(int(np.sum(free[: problem.P]))))
    f = correlation_inflation(problem, r)
    return half_z * D * np.sqrt(f), cov_z * np.outer(D, D) * f, J, f


def _structural(problem: Problem, x: np.ndarray, free: np.ndarray, partners: dict[str, list[str]]) -> dict[str, str]:
    """Hold (in ``free``, in place) one of every pair the motion cannot tell apart at the design; why, by name.

    ``partners`` gets, for each kept parameter, those held because of it."""
    held: dict[str, str] = {}
    J = problem.jacobian(x, problem.residual(x))
    D = problem.scale_vector()
    while True:
        idx = np.flatnonzero(free)
        phys = [i for i in idx if i < problem.P]
        Js = J[:, idx] * D[idx][None, :]
        H = Js.T @ Js
        H += np.eye(len(H)) * 1e-10 * np.trace(H) / len(H)
        C = np.linalg.inv(H)[: len(phys), : len(phys)]
        d = np.sqrt(np.diag(C))
        corr = C / np.outer(d, d)
        np.fill_diagonal(corr, 0.0)
        a, b = np.unravel_index(int(np.argmax(np.abs(corr))), corr.shape) if len(phys) > 1 else (0, 0)
        if len(phys) < 2 or abs(corr[a, b]) <= STRUCTURAL:
            return held
        rel = [d[k] * D[phys[k]] / max(abs(x[phys[k]]), 1e-300) for k in (a, b)]
        drop, keep = (a, b) if rel[0] >= rel[1] else (b, a)
        name, other = problem.names[phys[drop]], problem.names[phys[keep]]
        held[name] = f"the motion sees it only together with {other} (correlation {corr[drop, keep]:+.5f} at the design)"
        partners.setdefault(other, []).append(name)
        free[phys[drop]] = False
        x[phys[drop]] = problem.unknowns[phys[drop]].design


def _correlations(J: np.ndarray, D: np.ndarray, k: int) -> np.ndarray:
    """Correlations of entry ``k``'s estimate with the others', from a slightly regularised inverse of J^T J.

    (Where J^T J is singular, e.g. two parameters only their sum is seen of, the plain inverse
    gives no usable sign; the regularised one shows the direction the data cannot see.)"""
    Js = J * D[None, :]
    H = Js.T @ Js
    H += np.eye(len(H)) * 1e-10 * np.trace(H) / len(H)
    C = np.linalg.inv(H)
    d = np.sqrt(np.diag(C))
    return C[k] / (d[k] * d)


def _step_error(problem: Problem, x: np.ndarray, free: np.ndarray, J: np.ndarray) -> np.ndarray:
    """Twice the Gauss-Newton shift of the optimum when the model's step is halved (Euler: first order in h)."""
    r_half = problem.residual(x, h=problem.h / 2)
    D = problem.scale_vector()[free]
    shift = -np.linalg.lstsq(J * D[None, :], r_half, rcond=None)[0] * D
    return 2 * np.abs(shift)


def identify(
    design: System,
    logs: Sequence[Log],
    unknowns: Sequence[Unknown],
    *,
    timestep: float | None = None,
    window: float | None = None,
    threads: int | None = None,
    progress: Any = None,
    max_seconds: float | None = None,
    say: Any = None,
) -> Identification:
    """Identify ``unknowns`` of ``design`` from ``logs`` (see the module docstring); ``progress(1)`` per iteration.

    The fit stops with an :class:`InputError` past ``max_seconds`` of wall time (default
    :data:`MAX_SECONDS`); ``say(line)`` gets the up-front estimate of what it costs."""
    from equiv_bench.models import build_model

    start_time = time.perf_counter()
    h = timestep or build_model(design).opt.timestep
    w = window or 2.0 / design.value("Omega")
    fastest = min(min(lg.tau.period, lg.q.period) for lg in logs)
    if h > fastest * (1 + 1e-9):  # the model would skip commands and samples: biased, with intervals that do not say so
        raise InputError(
            "<argument>", "--timestep", h,
            f"a step no longer than the logs' fastest sample period ({fastest:.4g} s), so that the model sees every command and sample",
        )  # fmt: skip
    if not w > 2 * h:
        raise InputError("<argument>", "--window", w * design.value("Omega"), f"a window of several steps ({h:g} s each)")
    max_seconds = MAX_SECONDS if max_seconds is None else max_seconds
    if not (max_seconds > 0 and math.isfinite(max_seconds)):
        raise InputError("<argument>", "--max-seconds", max_seconds, "a positive number of seconds")
    budget = WallBudget(max_seconds, start_time)
    problem = Problem(design, logs, unknowns, timestep=h, window=w, threads=threads)
    try:
        line = budget.estimate(problem, len(unknowns))
        if say is not None:
            say(line)
        return _identify(problem, design, start_time, progress, budget)
    finally:
        problem.close()


def _identify(problem: Problem, design: System, start_time: float, progress: Any, budget: WallBudget | None = None) -> Identification:
    P = problem.P
    x = problem.start_vector()
    x_design = x.copy()
    free = np.ones(x.size, dtype=bool)
    trace: dict[str, list[Any]] = {}
    iterations = fits = 0
    partners: dict[str, list[str]] = {}
    held = _structural(problem, x, free, partners)
    while True:
        x, its = _solve(problem, x, free, trace, progress, budget)
        iterations += its
        fits += 1
        r = problem.residual(x)
        stat, cov, J, inflation = _intervals(problem, x, free, r)
        step = _step_error(problem, x, free, J)
        names = [n for n, f in zip(problem.names, free[:P], strict=True) if f]
        total = (stat + step)[: len(names)]
        values = x[:P][free[:P]]
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(values != 0, total / np.abs(values), np.inf)
        rel = np.where(np.isfinite(total), rel, np.inf)
        worst = int(np.argmax(rel)) if len(rel) else -1
        if worst < 0 or rel[worst] <= 1:
            break
        name = names[worst]
        corr = _correlations(J, problem.scale_vector()[free], worst)[: len(names)]
        confounded = [names[k] for k in np.flatnonzero(np.abs(corr) > CONFOUNDED) if k != worst]
        width = f"{total[worst]:.3g}" if np.isfinite(total[worst]) else "unbounded"
        why = f"interval {width}, wider than the value {values[worst]:.3g}"
        if confounded:
            why += f"; correlated with {', '.join(f'{p} ({corr[names.index(p)]:+.3f})' for p in confounded)}"
        held[name] = why
        for p in confounded:
            partners.setdefault(p, []).append(name)
        idx = problem.names.index(name)
        free[idx] = False
        x[idx] = problem.unknowns[idx].design
    estimates = []
    k = 0
    for i, u in enumerate(problem.unknowns):
        if free[i]:
            others = partners.get(u.name, [])
            note = f"identified with {', '.join(others)} held at its design value (they act together)" if others else ""
            estimates.append(Estimate(u, float(x[i]), float(stat[k]), float(step[k]), True, note=note))
            k += 1
        else:
            estimates.append(Estimate(u, u.design, math.inf, 0.0, False, note=f"unidentifiable ({held[u.name]}); held at its design value"))
    free_names = [n for n, f in zip(problem.names, free[:P], strict=True) if f]
    n_free = len(free_names)
    values = {e.unknown.name: e.value for e in estimates}
    system = as_built(
        design,
        values,
        name=f"{design.name}_as_built",
        description=f"{design.name} as built, identified by equiv-bench identify from {', '.join(lg.source for lg in problem.logs)}",
    )
    res = r.reshape(-1, problem.n)
    return Identification(
        design=design,
        as_built=system,
        logs=problem.logs,
        estimates=estimates,
        problem=problem,
        x=x,
        covariance=cov[:n_free, :n_free],
        free=free_names,
        residual_rms=np.sqrt(np.mean(res**2, axis=0)),
        inflation=inflation,
        iterations=iterations,
        fits=fits,
        seconds=time.perf_counter() - start_time,
        trace=trace,
        predicted=problem.simulate(x),
        predicted_design=problem.simulate(x_design),
    )


def optimize_result(ident: Identification) -> scipy.optimize.OptimizeResult:
    """The fit as the ``OptimizeResult`` ``mujoco.sysid``'s report sections read (trace of objective and candidates)."""
    return scipy.optimize.OptimizeResult(x=ident.x[: ident.problem.P], extras=ident.trace)
