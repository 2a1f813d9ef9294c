"""Equivalence of outcomes when contact makes the motion chaotic.

Two exactly scaled systems follow the same discrete-time map in nondimensional variables, so they
differ by floating-point rounding only; contact can amplify that rounding until trajectories
part (a box pushed by a corner, a grasp that slips). Whether it does is measured, not assumed:

1. **The rounding floor.** System 1 alone is run again from its own start perturbed by a
   relative ``perturbation`` (1e-14: a few dozen roundings) in several random directions
   (:func:`perturbation`). Its spread from the unperturbed run, channel by channel and relative to
   each channel's scale (:func:`floor_of`), is what rounding alone can do. Where it passes the
   tolerance the motion is **chaotic** from that ``tau`` on (:attr:`Floor.onset`), and no
   trajectory comparison can mean more than the floor there.
2. **What is judged then.** The channels where rounding stays ``FLOOR_MARGIN`` below the
   tolerance (before :attr:`Floor.window_end`), each against its tolerance as usual; and the
   **task outcomes** (:func:`outcomes`: each object's final position by ``L`` and rotation from its
   start as a rotation vector, the contact impulse on the arm by ``M L Omega``) over ensembles of
   perturbed runs of both systems (each from its own start, perturbed alike in its own
   nondimensional variables). An outcome that does not spread (all runs within the tolerance of
   its scale) must agree within it; those that spread are compared by a two-sample permutation
   test of the energy distance (Szekely and Rizzo 2004, ``E = 2 E|X-Y| - E|X-X'| - E|Y-Y'|``, on
   the outcomes standardised by their pooled spread; exact over every split for 8 + 8 runs) with
   its p-value; the effect size of each is Cohen's ``d = (mean_2 - mean_1) / s_pooled``.

The outcomes agree when ``p >= alpha`` (0.01 by default) and every outcome that does not spread
agrees; a correct Moon copy then passes and a box with 20% more friction fails
(docs/equivalence.md, "Contact").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from equiv_bench.experiment.objects import CONTACT, ORIENTATION, Scene, orientation_error

#: The channels are judged where the rounding floor stays this far below their tolerance.
FLOOR_MARGIN = 100.0


def perturbation(model: mujoco.MjModel, length: float, Omega: float, size: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``(dqpos, dqvel)``: a random start perturbation of nondimensional size ``size`` (standard normal
    per entry): hinge angles by ``size`` rad, slide and free positions by ``size L``, angular rates
    by ``size Omega``, linear velocities by ``size L Omega`` (quaternions are left alone)."""
    rng = np.random.default_rng(seed)
    dq, dv = np.zeros(model.nq), np.zeros(model.nv)
    for j in range(model.njnt):
        kind = mujoco.mjtJoint(int(model.jnt_type[j]))
        p, v = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            dq[p : p + 3] = length * rng.standard_normal(3)
            dv[v : v + 3] = length * Omega * rng.standard_normal(3)
            dv[v + 3 : v + 6] = Omega * rng.standard_normal(3)
        elif kind == mujoco.mjtJoint.mjJNT_BALL:
            dv[v : v + 3] = Omega * rng.standard_normal(3)
        elif kind == mujoco.mjtJoint.mjJNT_HINGE:
            dq[p] = rng.standard_normal()
            dv[v] = Omega * rng.standard_normal()
        else:
            dq[p] = length * rng.standard_normal()
            dv[v] = length * Omega * rng.standard_normal()
    return size * dq, size * dv


def row_errors(nd1: dict[str, np.ndarray], nd2: dict[str, np.ndarray], channels: dict[str, float], scales: dict[str, float]) -> dict[str, np.ndarray]:
    """Per logged row, each channel's difference (largest over components; an orientation's angle)
    relative to its scale and divided by its tolerance (``channels``: name -> tolerance); both runs on one grid."""
    out = {}
    n = min(len(nd1["tau"]), len(nd2["tau"]))
    for name, tol in channels.items():
        a, b = nd1[name][:n], nd2[name][:n]
        if name.endswith(ORIENTATION):
            diff = orientation_error(a, b / np.linalg.norm(b, axis=1, keepdims=True))
        else:
            diff = np.max(np.abs((b - a).reshape(n, -1)), axis=1)
        scale = scales[name]
        out[name] = diff / (scale * tol) if scale > 0 else np.where(diff > 0, np.inf, 0.0)
    return out


@dataclass(frozen=True)
class Floor:
    """What rounding alone does: the spread of perturbed runs of system 1 from its own unperturbed run."""

    directions: int
    size: float  #: the relative perturbation
    tau: np.ndarray  #: system 1's grid
    ratio: np.ndarray  #: (N,) largest spread over runs and channels, in units of each channel's tolerance
    worst: dict[str, float]  #: per channel: largest spread relative to its scale
    first_contact: float | None  #: tau of the arm's first touch of an object (``None``: it never touches one)

    @property
    def chaotic(self) -> bool:
        return bool(np.any(self.ratio > 1.0))

    @property
    def onset(self) -> float | None:
        """The first ``tau`` at which rounding alone spreads past a channel's tolerance."""
        above = np.nonzero(self.ratio > 1.0)[0]
        return float(self.tau[above[0]]) if len(above) else None

    @property
    def window_end(self) -> float:
        """The channels are judged before this ``tau``: where the floor is still ``FLOOR_MARGIN`` below the tolerance."""
        above = np.nonzero(self.ratio > 1.0 / FLOOR_MARGIN)[0]
        return float(self.tau[above[0]]) if len(above) else float(self.tau[-1])

    @property
    def largest(self) -> tuple[str, float]:
        name = max(self.worst, key=lambda c: self.worst[c])
        return name, self.worst[name]

    def to_dict(self) -> dict[str, object]:
        return {
            "directions": self.directions,
            "perturbation": self.size,
            "chaotic": self.chaotic,
            "onset_tau": self.onset,
            "window_end_tau": self.window_end,
            "first_contact_tau": self.first_contact,
            "spread_relative": self.worst,
        }


def first_touch(tau: np.ndarray, touch: np.ndarray | None, before: float | None = None) -> float | None:
    """The ``tau`` at which the arm first touches any object (with ``before``: ``None`` unless that is at or before it)."""
    if touch is None or not touch.size:
        return None
    any_touch = touch.any(axis=1)
    starts = np.nonzero(any_touch & ~np.concatenate(([False], any_touch[:-1])))[0]
    if before is not None:
        starts = starts[tau[starts] <= before]  # none before it: the chaos is not the arm's touch
    return float(tau[starts[0]]) if len(starts) else None


def floor_of(nominal: dict[str, np.ndarray], perturbed: list[dict[str, np.ndarray]], channels: dict[str, float], scales: dict[str, float],
             size: float, touch: np.ndarray | None) -> Floor:  # fmt: skip
    """The rounding floor of system 1 from its unperturbed run and perturbed runs (:class:`Floor`)."""
    n = len(nominal["tau"])
    ratio = np.zeros(n)
    worst = dict.fromkeys(channels, 0.0)
    for run in perturbed:
        for name, r in row_errors(nominal, run, channels, scales).items():
            ratio[: len(r)] = np.maximum(ratio[: len(r)], r)
            worst[name] = max(worst[name], float(np.max(r)) * channels[name])
    floor = Floor(len(perturbed), size, nominal["tau"], ratio, worst, None)
    return Floor(floor.directions, size, floor.tau, ratio, worst, first_touch(nominal["tau"], touch, floor.onset))


# ------------------------------------------------------------------ outcomes
def _rotation_vector(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """The rotation from unit quaternion ``q0`` to ``q1`` as a rotation vector (world frame), rad."""
    w0, v0 = q0[0], -q0[1:]
    w1, v1 = q1[0], q1[1:]
    w = w1 * w0 - float(v1 @ v0)
    v = w1 * v0 + w0 * v1 + np.cross(v1, v0)  # q1 q0^-1
    if w < 0:
        w, v = -w, -v
    s = float(np.linalg.norm(v))
    return v * (2.0 * math.atan2(s, w) / s) if s > 0 else 2.0 * v


def outcomes(nd: dict[str, np.ndarray], scene: Scene) -> dict[str, float]:
    """The task's outcomes of one run: each object's final position (``/ L``) and rotation from its start
    (a rotation vector, rad), and the contact impulse on the arm (``int F dt / (M L Omega)``)."""
    out: dict[str, float] = {}
    for name in scene.objects:
        pos, quat = nd.get(f"{name}:position"), nd.get(f"{name}:{ORIENTATION}")
        if pos is not None:
            out |= {f"{name} final {a}": float(x) for a, x in zip("xyz", pos[-1], strict=True)}
        if quat is not None:
            rot = _rotation_vector(quat[0], quat[-1])
            out |= {f"{name} final rotation {a}": float(x) for a, x in zip("xyz", rot, strict=True)}
    arm = nd.get(f"{CONTACT}arm")
    if arm is not None and len(arm) > 1:
        impulse = np.trapezoid(arm, nd["tau"], axis=0)
        out |= {f"impulse on the arm {a}": float(x) for a, x in zip("xyz", impulse, strict=True)}
    return out


def energy_test(x: np.ndarray, y: np.ndarray, resamples: int = 20000, seed: int = 0) -> float:
    """p-value of the two-sample permutation test of the energy distance between the rows of ``x`` and ``y``
    (Szekely and Rizzo 2004): ``E = 2 mean|X-Y| - mean|X-X'| - mean|Y-Y'|`` over the pooled distance matrix,
    against every split of the pooled rows into groups of the two sizes when there are at most
    ``resamples`` of them (exact: ``p = #(E_split >= E) / #splits``), else ``resamples`` random splits
    (``p = (1 + #) / (1 + resamples)``). The same p-value as :func:`scipy.stats.permutation_test` over the
    rows' indices (``tests/test_contact.py`` compares them), about a hundred times faster here: every
    split's sums at once, as matrix products with the pooled distance matrix."""
    from itertools import combinations

    pooled = np.vstack([x, y])
    n, m = len(pooled), len(x)
    dist = np.linalg.norm(pooled[:, None, :] - pooled[None, :, :], axis=-1)
    exact = math.comb(n, m) <= resamples
    if exact:
        groups = np.zeros((math.comb(n, m), n))
        for k, idx in enumerate(combinations(range(n), m)):
            groups[k, list(idx)] = 1.0
    else:
        rng = np.random.default_rng(seed)
        groups = np.zeros((resamples + 1, n))
        groups[0, :m] = 1.0
        for k in range(1, resamples + 1):
            groups[k, rng.permutation(n)[:m]] = 1.0
    other = 1.0 - groups
    sxx = np.einsum("ki,ij,kj->k", groups, dist, groups) / m**2
    syy = np.einsum("ki,ij,kj->k", other, dist, other) / (n - m) ** 2
    sxy = np.einsum("ki,ij,kj->k", groups, dist, other) / (m * (n - m))
    stat = 2 * sxy - sxx - syy
    observed = 2 * float(dist[:m, m:].mean()) - float(dist[:m, :m].mean()) - float(dist[m:, m:].mean())
    hits = int(np.sum(stat >= observed * (1 - 1e-12)))
    return hits / len(stat)  # the observed split is among them (exact), or the first of the random ones


@dataclass(frozen=True)
class OutcomeTest:
    """The outcomes of both ensembles compared."""

    runs: tuple[int, int]  #: ensemble sizes of system 1 and system 2
    names: tuple[str, ...]  #: every outcome
    random: tuple[str, ...]  #: those that spread (judged by the test)
    p_value: float | None  #: of the energy test over ``random`` (``None`` when nothing spreads)
    effect: dict[str, float]  #: Cohen's d of each outcome that spreads
    fixed_differing: dict[str, float]  #: outcomes that do not spread but differ: relative difference
    alpha: float
    means: dict[str, tuple[float, float]] = field(default_factory=dict)  #: per outcome, each system's mean

    @property
    def agree(self) -> bool:
        return not self.fixed_differing and (self.p_value is None or self.p_value >= self.alpha)

    @property
    def largest_effect(self) -> tuple[str, float] | None:
        if not self.effect:
            return None
        name = max(self.effect, key=lambda k: abs(self.effect[k]))
        return name, self.effect[name]

    def summary(self) -> str:
        """``outcomes agree, p = 0.24 (...)`` or ``the outcomes differ, p = 1.6e-04 (...)``."""
        parts = []
        if self.p_value is not None:
            eff = self.largest_effect
            named = f"; largest effect {eff[0]}, d = {eff[1]:+.2f}" if eff else ""
            parts.append(f"p = {self.p_value:.2g} (two-sample energy test over {self.runs[0]} + {self.runs[1]} perturbed runs of "
                         f"{len(self.random)} outcomes that spread{named})")  # fmt: skip
        if self.fixed_differing:
            parts.append("outcomes that do not spread differ: " + ", ".join(f"{k} {v:.2e}" for k, v in self.fixed_differing.items()))
        elif len(self.random) < len(self.names):
            parts.append(f"{len(self.names) - len(self.random)} outcomes that do not spread agree")
        head = "outcomes agree" if self.agree else "the outcomes differ"
        return f"{head}, " + "; ".join(parts) if parts else head

    def to_dict(self) -> dict[str, object]:
        return {
            "runs": list(self.runs),
            "outcomes": list(self.names),
            "spreading": list(self.random),
            "p_value": self.p_value,
            "alpha": self.alpha,
            "effect_size_cohens_d": self.effect,
            "not_spreading_but_differing": self.fixed_differing,
            "means": {k: list(v) for k, v in self.means.items()},
            "agree": self.agree,
            "summary": self.summary(),
        }


def compare_outcomes(first: list[dict[str, float]], second: list[dict[str, float]], tol: float, alpha: float,
                     scales: dict[str, float] | None = None, resamples: int = 20000, seed: int = 0) -> OutcomeTest:  # fmt: skip
    """Both ensembles' outcomes: those that do not spread (every run of each ensemble within ``tol`` of the
    outcome's scale, ``scales``: per outcome, default 1) must agree within it; the rest go to the energy permutation test (exact when the
    number of splits is at most ``resamples``) and get their Cohen's d."""
    names = tuple(first[0])
    x = np.array([[r[k] for k in names] for r in first])
    y = np.array([[r[k] for k in names] for r in second])
    scale = np.array([max((scales or {}).get(k, 1.0), 1e-300) for k in names])
    spread = np.maximum(x.max(axis=0) - x.min(axis=0), y.max(axis=0) - y.min(axis=0)) / scale  # within each ensemble
    random = spread > tol
    fixed_differing = {
        k: float(abs(y[:, i].mean() - x[:, i].mean()) / scale[i])
        for i, k in enumerate(names)
        if not random[i] and abs(y[:, i].mean() - x[:, i].mean()) / scale[i] > tol
    }
    means = {k: (float(x[:, i].mean()), float(y[:, i].mean())) for i, k in enumerate(names)}
    if not random.any():
        return OutcomeTest((len(x), len(y)), names, (), None, {}, fixed_differing, alpha, means)
    xs, ys = x[:, random], y[:, random]
    pooled = np.sqrt(((len(xs) - 1) * xs.var(axis=0, ddof=1) + (len(ys) - 1) * ys.var(axis=0, ddof=1)) / (len(xs) + len(ys) - 2))
    pooled = np.where(pooled > 0, pooled, 1.0)
    spreading = tuple(k for k, r in zip(names, random, strict=True) if r)
    effect = {k: float((ys[:, i].mean() - xs[:, i].mean()) / pooled[i]) for i, k in enumerate(spreading)}
    p = energy_test(xs / pooled, ys / pooled, resamples, seed)
    return OutcomeTest((len(x), len(y)), names, spreading, p, effect, fixed_differing, alpha, means)


@dataclass(frozen=True)
class Chaos:
    """The rounding floor, and when the motion is chaotic, the window judged and the outcomes' test."""

    floor: Floor
    test: OutcomeTest | None = None

    def to_dict(self) -> dict[str, object]:
        return {"floor": self.floor.to_dict(), "outcomes": self.test.to_dict() if self.test is not None else None}
