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
4. Before the fit, in seconds, what the logs cannot see at all: the Jacobian at the design,
   column-scaled, goes through a QR factorisation with column pivoting (rank-revealing); a
   parameter whose column lies in the span of the others' (the sine of its angle to them below
   :data:`STRUCTURAL_SINE`, the old pairwise correlation of 0.9999) is seen only in a fixed
   combination (``J1yy`` and ``Ih1`` both only add to the inertia about joint 1; a vertical
   joint's encoder offset is a shift of every window's start) and is held at its design value,
   named with the parameters it moves with; one the motion does not depend on at all is held too.
5. A parameter whose interval is wider than its value is **unidentifiable** from these logs (its
   value is not reported): it is held at its design value (0 for friction or a delay the design
   lacks, i.e. the logs cannot tell it from 0) and the fit is repeated, worst first (with it every
   parameter whose interval is ten times wider than its value), until every free parameter's
   interval is narrower than the parameter. A held parameter is listed with the parameters its
   estimate was correlated with (they absorb its share). A coordinate (a centre of mass on an
   axis, a pseudo-inertia parameter) is compared with its typical magnitude instead of its value.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco.minimize
import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.stats
from mujoco import sysid

from equiv_bench.errors import InputError
from equiv_bench.identify.designs import Design, SystemDesign, design_of
from equiv_bench.identify.fit import Problem
from equiv_bench.identify.logs import Log
from equiv_bench.identify.unknowns import DELAY, Unknown, relative_change
from equiv_bench.similitude.system import System

#: The intervals hold *together* with probability 1 - ALPHA (each at the Šidák level, :func:`each_alpha`).
ALPHA = 0.05
MAX_ITERATIONS = 60
#: Residual lags (samples) in the long-run variance of :func:`correlation_inflation`.
MAX_LAG = 50
#: Correlation above which a held parameter is said to be confounded with another.
CONFOUNDED = 0.9
#: Below this sine of the angle between a parameter's (scaled) Jacobian column and the span of the
#: others', at the design, the motion sees it only in a fixed combination with them: an exact
#: dependence shows as the finite differences' own error, 1e-5 to 1e-4 (a base link's mass and its
#: joint's armature); a real but weak one, 1e-3 and up, is the noise's to decide (below).
STRUCTURAL_SINE = 1e-3
#: An interval this many times wider than its parameter's magnitude is dropped with the worst one.
HOPELESS = 10.0


@dataclass
class Estimate:
    """One identified unknown."""

    unknown: Unknown
    value: float  #: SI (the design value when unidentifiable)
    statistical: float  #: half-width from the noise (the intervals of all parameters hold together with 95%)
    step_error: float  #: the identification model's step error (twice the shift when h is halved)
    identifiable: bool
    note: str = ""
    from_prior: bool = False  #: measured torques: the estimate of a quantity the log does not resolve (its prior holds it near the design)

    @property
    def interval(self) -> float:
        """The stated half-width: statistical plus step error."""
        return self.statistical + self.step_error

    def to_dict(self) -> dict[str, Any]:
        u = self.unknown
        out: dict[str, Any] = {
            "parameter": u.name,
            "unit": u.unit,
            "dimension": str(u.dimension),
            "design": u.design,
            "scale": u.scale,
            "lower": u.lower,
            "upper": u.upper,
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
        elif self.from_prior:
            out |= {"identified": None, "estimate_near_prior": self.value, "interval": _finite(self.interval)}
        else:
            out |= {"identified": None, "held_at": self.value, "interval_when_free": _finite(self.interval)}
        return out | ({"note": self.note} if self.note else {})


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


@dataclass
class Identification:
    design: Design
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
    predicted: list[np.ndarray] = field(default_factory=list)  #: every window's identified-model angles at its samples (measured: torques per piece)
    predicted_design: list[np.ndarray] = field(default_factory=list)  #: the same for the design (the fit's start)
    reports: list[Any] = field(default_factory=list)  #: what cleaning did to each log (:class:`~equiv_bench.identify.cleaning.LogReport`)
    validation: Any = None  #: on the held-out data (:class:`~equiv_bench.identify.validation.Validation`), or None
    validation_skipped: str | None = None  #: why there is no validation though one was asked for
    assessment: Any = None  #: whether the model explains the log (:class:`~equiv_bench.identify.validation.Assessment`)

    @property
    def explained(self) -> bool:
        return self.assessment is None or self.assessment.explained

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

    @property
    def as_built_name(self) -> str:
        return f"{self.design.name}_as_built"

    @property
    def as_built(self) -> Any:
        """The identified prototype: a :class:`System` for a system-file design, an ``MjSpec`` for an MJCF one."""
        if isinstance(self.design, SystemDesign):
            return self.design.as_built(self.values(), name=self.as_built_name)
        return self.design.as_built_spec(self.values())

    def to_dict(self) -> dict[str, Any]:
        n = self.design.n_joints
        return {
            "design": self.design.source,
            "design_kind": self.design.kind,
            "joints": self.design.joint_names,
            "as_built_name": self.as_built_name,
            "logs": [lg.summary() for lg in self.logs],
            "parameters": [e.to_dict() for e in self.estimates],
            "free_in_final_fit": self.free,
            "covariance_statistical": {"order": self.free, "matrix": self.covariance.tolist()},
            "not_identifiable_from_planar_motion": self.design.not_seen_parameters(),
            "logs_as_read": [r.to_dict() for r in self.reports],
            "validation": self.validation.to_dict() if self.validation is not None else None,
            "validation_skipped": self.validation_skipped,
            "assessment": self.assessment.to_dict() if self.assessment is not None else None,
            "held_at_design": self.design.held_at_design([e.unknown.name for e in self.estimates]),
            "fit": self.problem.describe() | {
                ("residual_rms_rad" if self.problem.kind == "commanded" else "residual_rms_relative"): {f"q{j + 1}": float(self.residual_rms[j]) for j in range(n)},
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
                             f"({_size(problem)}, {free} unknowns)")  # fmt: skip
        return (f"identify: {_size(problem)}, {free} unknowns; an iteration takes {per:.2g} s, at most {MAX_ITERATIONS} per fit "
                f"(at worst about {worst:.0f} s with every refit; budget --max-seconds {self.seconds:g})")  # fmt: skip


def _size(problem: Any) -> str:
    return f"{problem.W} windows" if problem.kind == "commanded" else f"{sum(problem.chunk_sizes())} samples of measured torque"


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


def _validated(ident: Identification, held: list[Log], fraction: float) -> tuple[Any, str | None]:
    """``(validation, why skipped)``: the held-out data's residuals, or why they cannot be had (a held-out part
    too short for one window of the fit: the identification stands, unvalidated, and says so)."""
    from equiv_bench.errors import InputError
    from equiv_bench.identify.validation import validate

    if not held:
        return None, None
    try:
        return validate(ident, held, fraction), None
    except InputError as e:
        return None, f"the held-out {fraction:.0%} of the log cannot be validated on ({e.expected}); a longer log, or --validate 0"


def correlation_inflation(problem: Problem, r: np.ndarray, lags: int = MAX_LAG) -> float:
    """``1 + 2 sum_k (1 - k/(L+1)) rho_k``: how much correlated residuals widen the variance (Bartlett weights).

    ``sysid.calculate_intervals`` takes the residuals as independent; an encoder's quantisation
    error is not (it stays put while a joint barely moves), so the variance is multiplied by
    this long-run factor (the effective sample count is N over it; largest over the joints),
    estimated from the residual's autocorrelation inside the windows. At least 1."""
    rows = r.reshape(-1, problem.n)
    return long_run_inflation(np.split(rows, np.cumsum(problem.chunk_sizes())[:-1]), lags)


def long_run_inflation(chunks: Sequence[np.ndarray], lags: int = MAX_LAG) -> float:
    """:func:`correlation_inflation` of residual pieces ``(N_i, n)`` (lags taken inside each piece)."""
    var = np.mean(np.concatenate(chunks) ** 2, axis=0)
    worst = 1.0
    for j in range(len(var)):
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
    """Hold (in ``free``, in place) every parameter the logs see only in a combination with others, or not at
    all, at the design (rank-revealing QR of the scaled Jacobian, module docstring); why, by name.

    ``partners`` gets, for each kept parameter, those held because of it."""
    held: dict[str, str] = {}
    J = problem.jacobian(x, problem.residual(x))
    D = problem.scale_vector()
    idx = np.flatnonzero(free)
    Js = J[:, idx] * D[idx][None, :]
    norms = np.linalg.norm(Js, axis=0)
    seen = norms > 1e-300
    for k in np.flatnonzero(~seen):
        i = idx[k]
        if i < problem.P:
            held[problem.names[i]] = "the logs do not depend on it at all (its Jacobian column is zero)"
            free[i] = False
            x[i] = problem.unknowns[i].design
    # Gram-Schmidt in order of preference: the window starts first (always free), then the parameters
    # by the effect of a 100% change of each (|J_k| times its magnitude): of two that act together, the
    # one the design has (J2yy) is kept, the one it lacks (a payload's Jp, at 0) is held.
    cols = idx[seen]
    effect = np.array([norms[seen][k] / D[i] * (problem.unknowns[i].magnitude(x[i]) if i < problem.P else np.inf) for k, i in enumerate(cols)])
    order = np.argsort(-effect, kind="stable")
    A = Js[:, seen][:, order] / norms[seen][order][None, :]
    G = A.T @ A  # Gram-Schmidt in this order, done on the Gram matrix (the columns are long, they are few)
    kept: list[int] = []
    L = np.zeros((len(order), len(order)))  # Cholesky factor of the kept columns' Gram matrix
    for k, c in enumerate(order):
        i = cols[c]
        g = G[kept, k]
        w = scipy.linalg.solve_triangular(L[: len(kept), : len(kept)], g, lower=True) if kept else np.zeros(0)
        sine = math.sqrt(max(G[k, k] - float(w @ w), 0.0))
        if sine > STRUCTURAL_SINE or i >= problem.P:  # a window's start stays free whatever
            L[len(kept), : len(kept)] = w
            L[len(kept), len(kept)] = max(sine, 1e-12)
            kept.append(k)
            continue
        coef = scipy.linalg.solve_triangular(L[: len(kept), : len(kept)].T, w, lower=False) if kept else np.zeros(0)
        top = np.argsort(-np.abs(coef))[:3]
        names = [problem.names[cols[order[kept[j]]]] if cols[order[kept[j]]] < problem.P else "the windows' start states" for j in top if abs(coef[j]) > 1e-3]
        names = list(dict.fromkeys(names))
        name = problem.names[i]
        held[name] = (f"the logs see it only in a combination with {', '.join(names)}" if names else "the logs see it only in a combination with others") + (
            f" (sine {sine:.1e} to their span at the design)"
        )
        for other in names:
            if other in problem.names:
                partners.setdefault(other, []).append(name)
        free[i] = False
        x[i] = problem.unknowns[i].design
    _unresolvable(problem, x, free, J, held)
    return held


def angle_noise(logs: Sequence[Log]) -> float:
    """The logs' angle noise (rad, RMS over the joints): white noise from second differences (robust),
    at least the encoder's quantisation (the smallest step a reading makes, over sqrt 12)."""
    sigmas = []
    for lg in logs:
        q = lg.q.values
        if len(q) < 3:
            continue
        d2 = q[2:] - 2 * q[1:-1] + q[:-2]
        white = np.median(np.abs(d2), axis=0) / (0.6745 * math.sqrt(6))
        steps = [np.min(np.abs(d)[np.abs(d) > 0], initial=np.inf) for d in np.diff(q, axis=0).T]
        quant = np.array([s / math.sqrt(12) if math.isfinite(s) else 0.0 for s in steps])
        sigmas.append(np.maximum(white, quant))
    return float(np.sqrt(np.mean(np.square(sigmas)))) if sigmas else 0.0


def _unresolvable(problem: Problem, x: np.ndarray, free: np.ndarray, J: np.ndarray, held: dict[str, str]) -> None:
    """Hold, before the fit, every parameter whose interval at the logs' own noise floor would be over
    :data:`HOPELESS` times its magnitude (first order at the design): the fit could only report it
    unidentifiable after a refit per parameter."""
    sigma = problem.noise_floor()
    if sigma <= 0:
        return
    D = problem.scale_vector()
    for _ in range(3):  # holding some sharpens the others: at most three rounds
        idx = np.flatnonzero(free)
        phys = [k for k, i in enumerate(idx) if i < problem.P]
        if not phys:
            return
        Js = J[:, idx] * D[idx][None, :]
        H = Js.T @ Js
        H += np.eye(len(H)) * 1e-12 * np.trace(H) / len(H)
        C = np.linalg.inv(H)
        z = float(scipy.stats.norm.ppf(1 - each_alpha(len(phys)) / 2))
        drop = []
        for k in phys:
            i = idx[k]
            half = z * sigma * math.sqrt(max(C[k, k], 0.0)) * D[i]
            u = problem.unknowns[i]
            # Before the fit an unknown the design lacks (friction at 0) has no value yet: its typical magnitude stands in.
            magnitude = max(u.magnitude(x[i]), u.scale) if u.design == 0 else u.magnitude(x[i])
            if half > HOPELESS * magnitude:
                drop.append(i)
                held[problem.names[i]] = (
                    f"the logs cannot resolve it: at their noise floor ({sigma:.2g}{' rad' if problem.kind == 'commanded' else ' of the torque'}) its interval would be {half:.3g}, "
                    f"{half / magnitude:.3g} times its {'value' if u.zero_is_absence and u.design != 0 else 'typical magnitude'}"
                )
        if not drop:
            return
        for i in drop:
            free[i] = False
            x[i] = problem.unknowns[i].design


def _regularised_inverse(J: np.ndarray, D: np.ndarray) -> np.ndarray:
    """A slightly regularised inverse of the scaled ``J^T J`` (where it is singular, e.g. two parameters only
    their sum is seen of, the plain inverse gives no usable sign; the regularised one shows the direction the
    data cannot see)."""
    Js = J * D[None, :]
    H = Js.T @ Js
    H += np.eye(len(H)) * 1e-10 * np.trace(H) / len(H)
    return np.linalg.inv(H)


def _correlations(C: np.ndarray, k: int) -> np.ndarray:
    """Correlations of entry ``k``'s estimate with the others', from :func:`_regularised_inverse`."""
    d = np.sqrt(np.diag(C))
    return C[k] / (d[k] * d)




def identify(
    design: Design | System,
    logs: Sequence[Log],
    unknowns: Sequence[Unknown],
    *,
    timestep: float | None = None,
    window: float | None = None,
    threads: int | None = None,
    progress: Any = None,
    max_seconds: float | None = None,
    say: Any = None,
    torque: str = "commanded",
    validate: float = 0.0,
    candidates: dict[str, Unknown] | None = None,
) -> Identification:
    """Identify ``unknowns`` of ``design`` from ``logs`` (see the module docstring); ``progress(1)`` per iteration.

    The logs are cleaned first (:mod:`~equiv_bench.identify.cleaning`: stale rows, gaps, what cannot
    be its unit), the last ``validate`` of each held out (:mod:`~equiv_bench.identify.validation`).
    ``torque``: ``commanded`` (output error, rollouts) or ``measured`` (joint torque sensors: the
    inverse-dynamics residual, :mod:`~equiv_bench.identify.measured`). ``candidates``: every unknown
    the design has (the fit's checks try those it lacks as the cause of a residual it cannot explain).
    The fit stops with an :class:`InputError` past ``max_seconds`` of wall time (default
    :data:`MAX_SECONDS`); ``say(line)`` gets the up-front estimate of what it costs."""
    from equiv_bench.identify.cleaning import check_rate, clean_all
    from equiv_bench.identify.validation import split

    design = design_of(design)
    if torque not in ("commanded", "measured"):
        raise InputError("<argument>", "--torque", torque, "commanded (the controller's commands, the default) or measured (joint torque sensors)")
    start_time = time.perf_counter()
    pieces, reports = clean_all(list(logs))
    fit_logs, held_logs = split(pieces, validate)
    if say is not None:
        for rep in reports:
            for line in rep.lines():
                say(line)
    max_seconds = MAX_SECONDS if max_seconds is None else max_seconds
    if not (max_seconds > 0 and math.isfinite(max_seconds)):
        raise InputError("<argument>", "--max-seconds", max_seconds, "a positive number of seconds")
    budget = WallBudget(max_seconds, start_time)
    if torque == "measured":
        from equiv_bench.identify.cleaning import check_rate_measured
        from equiv_bench.identify.inverse import SMOOTHING_SECONDS
        from equiv_bench.identify.measured import TorqueProblem, identify_measured

        for lg in fit_logs:
            check_rate_measured(lg, SMOOTHING_SECONDS)
        problem: Any = TorqueProblem(design, fit_logs, unknowns)
        check_log_of_design(problem)
        ident = identify_measured(problem, unknowns, start_time)
        return _checked(ident, reports, held_logs, validate, candidates, start_time)
    for lg in fit_logs:
        check_rate(lg)
    problem = _commanded_problem(design, fit_logs, unknowns, timestep, window, threads)
    try:
        check_log_of_design(problem)
        line = budget.estimate(problem, len(unknowns))
        if say is not None:
            say(line)
        ident = _identify(problem, design, start_time, progress, budget)
        return _checked(ident, reports, held_logs, validate, candidates, start_time)
    finally:
        problem.close()


def _checked(ident: Identification, reports: list[Any], held: list[Log], validate: float, candidates: dict[str, Any] | None,
             start_time: float) -> Identification:  # fmt: skip
    """The identification with what cleaning did, its validation on the held-out logs and whether it explains the log."""
    from equiv_bench.identify.validation import assess

    ident.reports = reports
    ident.validation, ident.validation_skipped = _validated(ident, held, validate)
    ident.assessment = assess(ident, ident.validation, candidates or {})
    ident.seconds = time.perf_counter() - start_time
    return ident


def _commanded_problem(design: Design, logs: Sequence[Log], unknowns: Sequence[Unknown], timestep: float | None, window: float | None,
                       threads: int | None) -> Problem:  # fmt: skip
    h = timestep or design.timestep()
    w = window or 2.0 / design.Omega
    fastest = min(min(lg.tau.period, lg.q.period) for lg in logs)
    if h > fastest * (1 + 1e-9):  # the model would skip commands and samples: biased, with intervals that do not say so
        raise InputError(
            "<argument>", "--timestep", h,
            f"a step no longer than the logs' fastest sample period ({fastest:.4g} s), so that the model sees every command and sample",
        )  # fmt: skip
    if not w > 2 * h:
        raise InputError("<argument>", "--window", w * design.Omega, f"a window of several steps ({h:g} s each)")
    return Problem(design, logs, unknowns, timestep=h, window=w, threads=threads)


#: Past this share of the logged torque unexplained by the design's inverse dynamics of the logged motion,
#: the log is not of this design (a prototype some percent off: 0.02-0.3; an arm with twice the link masses: 0.9).
WRONG_DESIGN = 0.5


def check_log_of_design(problem: Problem) -> None:
    """One error, in a second and before the fit, when the logs cannot be of the design: the torque the
    design needs for the logged motion (:func:`~equiv_bench.identify.inverse.torque_mismatch`) is unlike the logged one."""
    from equiv_bench.identify.inverse import torque_mismatch

    try:
        mismatch = torque_mismatch(problem.design.model({}), problem.joints, problem.logs)
    except ValueError:  # a log too short to differentiate: the windows' own checks speak for it
        return
    if mismatch > WRONG_DESIGN:
        design = problem.design
        raise InputError(
            problem.logs[0].source, "<log>", f"torques {mismatch:.3g} times off what {design.name} needs for the logged motion",
            f"a log of {design.name} ({design.source}): its inverse dynamics explains the logged torques to within {WRONG_DESIGN:.0%} "
            "for a prototype some percent off; a log of another arm, or the wrong design file?",
        )  # fmt: skip


def _identify(problem: Problem, design: Design, start_time: float, progress: Any, budget: WallBudget | None = None) -> Identification:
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
        step = problem.step_shift(x, free, J)
        names = [n for n, f in zip(problem.names, free[:P], strict=True) if f]
        total = (stat + step)[: len(names)]
        values = x[:P][free[:P]]
        unknowns = [u for u, f in zip(problem.unknowns, free[:P], strict=True) if f]
        magnitude = np.array([u.magnitude(v) for u, v in zip(unknowns, values, strict=True)])
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(magnitude != 0, total / magnitude, np.inf)
        rel = np.where(np.isfinite(total), rel, np.inf)
        worst = int(np.argmax(rel)) if len(rel) else -1
        if worst < 0 or rel[worst] <= 1:
            break
        D_free = problem.scale_vector()[free]  # J's columns, before any of this round's parameters is held
        C = _regularised_inverse(J, D_free)
        for k in [worst, *(k for k in np.flatnonzero(rel > HOPELESS) if k != worst)]:
            name = names[k]
            corr = _correlations(C, k)[: len(names)]
            confounded = [names[c] for c in np.flatnonzero(np.abs(corr) > CONFOUNDED) if c != k]
            width = f"{total[k]:.3g}" if np.isfinite(total[k]) else "unbounded"
            what = "value" if unknowns[k].zero_is_absence else "typical magnitude"
            why = f"interval {width}, wider than the {what} {magnitude[k]:.3g}"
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
    res = r.reshape(-1, problem.n)
    return Identification(
        design=design,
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
