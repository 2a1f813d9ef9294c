"""The buildable design of least predicted deviation: a small linear programme per catalogue combination.

With the distortions affine in ``x`` (:func:`equiv_bench.similitude.catalogue.linear_map`,
``delta = A x + c``) and the experiment's first-order response to them (Sec. IV.A, Eq. 12-17)

    y_hat(2) - y_hat(1) ~ sum_j X_j(tau) delta_j,     X_j = d y_hat / d ln Pi_j,

the predicted deviation of a channel is ``max_tau |sum_j X_j delta_j| / scale`` (``run``'s relative
error). For each combination of catalogue values the search solves

    minimise  t + eps sum_j s_j
    subject to  -t <= W (A x + c) <= t          (every channel, instant and joint; W = X / scale)
                -s <= A x + c <= s               (eps: among designs of equal deviation, the least distorted)
                E (B x + d) = ln s_fixed         (fixed scale factors)
                ln low <= x_bounded <= ln high,  x_chosen = ln(catalogue value)

with ``scipy.optimize.linprog`` (HiGHS). Without an experiment ``W`` is the identity: the
largest distortion of any group is minimised. A chosen parameter whose only effect is its own
group and whose group the experiment does not see (``W`` column 0: a motor on the base axis, a
link's radius) is *separable*: it is not enumerated but set afterwards to the catalogue value
nearest its matched one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.similitude.catalogue import DesignSpace, LinearMap, scale_rows

#: Weight of the total distortion beside the deviation (a tie-break, not a trade).
TIE_BREAK = 1e-6
#: Rows of W below this (relative to the largest) are taken as zero: a group the experiment does not see.
UNSEEN = 1e-9


@dataclass
class Found:
    """One design of the search: the variables, its distortions and its predicted deviation."""

    x: np.ndarray
    choice: dict[str, float]  #: chosen parameter -> SI value
    delta: np.ndarray  #: per group
    predicted: float  #: max over channels of the predicted relative deviation
    per_channel: dict[str, float] = field(default_factory=dict)

    def values(self, lm: LinearMap) -> dict[str, float]:
        """Every bounded and chosen parameter's SI value."""
        return {n: math.exp(self.x[i]) for i, n in enumerate(lm.variables) if i >= lm.k} | self.choice


def _channel_deviation(W: dict[str, np.ndarray], delta: np.ndarray) -> dict[str, float]:
    return {c: float(np.max(np.abs(w @ delta))) if w.size else 0.0 for c, w in W.items()}


def separable(lm: LinearMap, space: DesignSpace, W: dict[str, np.ndarray]) -> list[str]:
    """Chosen parameters that move only their own group, one the experiment does not see."""
    out = []
    weight = np.concatenate([np.abs(w).max(axis=0, keepdims=True) for w in W.values()]).max(axis=0) if W else None
    top = float(weight.max()) if weight is not None and weight.size else 0.0
    for name in space.choose:
        col = lm.A[:, lm.index(name)]
        moved = np.flatnonzero(np.abs(col) > 1e-9)
        if len(moved) != 1 or lm.groups[moved[0]] != name or np.any(np.abs(lm.B[:, lm.index(name)]) > 1e-9):
            continue
        if weight is not None and weight[moved[0]] > UNSEEN * max(top, 1e-300):
            continue
        out.append(name)
    return out


def search(space: DesignSpace, lm: LinearMap, W: dict[str, np.ndarray] | None, *, keep: int = 6, progress: Any = None) -> list[Found]:
    """Every catalogue combination's best design, ranked by predicted deviation (the first is the design)."""
    from scipy.optimize import linprog

    identity = W is None
    if W is None:
        W = {"distortion": np.eye(len(lm.groups))}
    nv, ng = len(lm.variables), len(lm.groups)
    sep = [] if identity else separable(lm, space, W)  # without an experiment every group counts: none is unseen
    rows = np.concatenate([w for w in W.values()])
    R = rows @ lm.A
    r0 = rows @ lm.c
    # z = [x, t, s]
    ones_r = np.ones((len(R), 1))
    A_ub = np.block([
        [R, -ones_r, np.zeros((len(R), ng))],
        [-R, -ones_r, np.zeros((len(R), ng))],
        [lm.A, np.zeros((ng, 1)), -np.eye(ng)],
        [-lm.A, np.zeros((ng, 1)), -np.eye(ng)],
    ])  # fmt: skip
    b_ub = np.concatenate([-r0, r0, -lm.c, lm.c])
    E, lns = scale_rows(space)
    # The free parameters are matched to the base system 2 actually has: B x + d = x_base - ln b(1).
    own = lm.B.copy()
    own[:, : lm.k] -= np.eye(lm.k)
    eq_rows = [own, E @ lm.B] if len(E) else [own]
    eq_rhs = [-lm.d - lm.log_b1, lns - E @ lm.d] if len(E) else [-lm.d - lm.log_b1]
    A_eq = np.hstack([np.concatenate(eq_rows), np.zeros((sum(len(r) for r in eq_rows), 1 + ng))])
    b_eq = np.concatenate(eq_rhs)
    cost = np.concatenate([np.zeros(nv), [1.0], np.full(ng, TIE_BREAK)])
    base_bounds = [(None, None)] * lm.k
    bounded = [(math.log(lo.value), math.log(hi.value)) for lo, hi in space.bounds.values()]
    enumerated = [n for n in space.choose if n not in sep]
    found: list[Found] = []
    sizes = [len(space.choose[n]) for n in enumerated]
    for flat in range(math.prod(sizes)):
        choice, rest = {}, flat
        for n, size in zip(enumerated, sizes, strict=True):
            choice[n] = space.choose[n][rest % size].value
            rest //= size
        chosen = []
        for n in space.choose:
            if n in choice:
                v = math.log(choice[n])
                chosen.append((v, v))
            else:
                chosen.append((None, None))  # separable: matched now, snapped to its catalogue below
        res = linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=[*base_bounds, *bounded, *chosen, (0, None), *([(0, None)] * ng)], method="highs")
        if progress is not None:
            progress(1)
        if res.status == 2:
            continue  # infeasible: this combination cannot meet the fixed scale factors
        if res.status != 0:
            raise InputError(space.source, "choose", choice, f"a design space the linear programme can solve ({res.message})")
        x = res.x[:nv].copy()
        full = dict(choice)
        for n in sep:  # the catalogue value nearest the matched one (its group is unseen: only its own distortion)
            i = lm.index(n)
            full[n] = min((q.value for q in space.choose[n]), key=lambda v, i=i: abs(math.log(v) - x[i]))
            x[i] = math.log(full[n])
        delta = lm.A @ x + lm.c
        dev = _channel_deviation(W, delta)
        found.append(Found(x, full, delta, max(dev.values()), {} if identity else dev))
    if not found:
        raise InputError(space.source, "scales", space.scales, "scale factors some catalogue combination can meet (none can: each is infeasible with fix, bounds and choose)")
    found.sort(key=lambda f: (f.predicted, float(np.sum(np.abs(f.delta)))))
    return found[:keep]
