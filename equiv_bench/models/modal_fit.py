"""Modal-matched segments: the hinge chain's joint stiffnesses fitted to the hub-beam's modes (Eq. 4-5).

Everything here is nondimensional, so that two dynamically equivalent links get the same factors
and therefore exactly scaled stiffnesses: lengths in ``l``, masses in ``rho l``, bending stiffness
in ``E I / l``, time in ``sqrt(rho l^4 / (E I))``. The hub-beam's frequencies are then
``omega_k = beta_k^2`` (Eq. 4) with ``beta_k`` the roots of Eq. 5 for the hub ratio
``eta = I_h / (rho l^3)``, and the cantilever's static tip compliance (hub locked) is ``1/3``.

**The chain.** ``N`` segments of length ``1/N``; segment ``k`` has its joint at
``s_k = (k - 1 + f) / N``, a fraction ``f`` of the way along it (``f = 1/2``: the uniform
"midpoint" layout; ``f = MODAL_HINGE_FRACTION`` for the modal layout). The rigid pieces lie between
the joints: a stub ``[0, s_1]`` fixed to the hub, ``[s_k, s_{k+1}]``, and the tip piece
``[s_N, 1]``; each is a thin rod of mass ``L`` and inertia ``L^3 / 12`` about its centre. With the hub
angle ``theta`` and the joint angles ``phi_k`` the small lateral displacement is
``u(x) = theta x + sum_{s_k < x} phi_k (x - s_k)``, so

    M = eta e_0 e_0^T + A^T diag(L) A + B^T diag(L^3/12 + r L) B,   K = diag(0, N c_1, ..., N c_N)

with ``A[j, i] = du(x_j)/dq_i`` at piece ``j``'s centre ``x_j``, ``B[j, i] = d(rotation of j)/dq_i``, and
``c_k`` the joint's stiffness in units of the uniform ``E I / dl``. ``r = I / (A l^2)`` is the
section's rotary inertia (``rho_v I`` per length, in ``rho l^2``), which the model has and the
Euler-Bernoulli beam leaves out: a ``(d/l)^2`` effect that lowers the third mode of the Earth link
by 0.04% (docs/flexible_link.md). The fit is made on the chain with it, so that the model's
frequencies are the Euler-Bernoulli hub-beam's.

**The fit** (an inverse eigenvalue problem). Unknowns ``z_k = ln c_k``; equations: the first
``K = min(MODAL_MODES, N - 1)`` flexible frequencies equal ``beta_k^2``, and the static tip
compliance with the hub locked, ``sum_k (1 - s_k)^2 / (N c_k)``, equals ``1/3``. With ``N > K + 1``
unknowns many stiffness sets solve them; the one taken is the nearest to uniform (smallest
``|z|``): ``scipy.optimize.least_squares`` (Levenberg-Marquardt) on ``[r(z), MU z]``, then
Gauss-Newton steps ``z <- J^+ (J z - r(z))``, whose fixed points are exactly the critical points of
``|z|^2`` on the solution set, until the equations hold to rounding. The Jacobian is analytic: ``d omega_k / d z_i = N c_i v_ki^2 / (2 omega_k)`` for
``M``-normalised eigenvectors ``v_k`` (first-order eigenvalue perturbation, ``K`` diagonal).

Torsion is the same problem on the clamped-free shaft (the hub has no torsion joint): a piece
turns by the sum of the twists before it, its polar inertia is ``L`` (in ``j_x l``), stiffness in
``G J_t / l``, target ``omega_k = (2k - 1) pi / 2`` and static twist compliance ``1``; only the
first mode is matched (:data:`MODAL_TORSION_MODES`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg
import scipy.optimize

from equiv_bench.models.hub_beam import hub_beam_roots

#: Where a segment's joint sits in the modal layout, as a fraction of the segment from its hub end
#: (the uniform layout's midpoint is 1/2). Chosen, not fitted, from a scan over hub ratios 0.1,
#: 1 and 10 at N = 5 and 6 (``benchmarks/flexible_convergence.py --hinge-scan``): the worst MAC of
#: the third mode shape is 0.9952 at N = 5 (the scan's best, 0.9966 at 0.40; 0.980 at the
#: midpoint), the chain's step response is within 0.1% of its peak (the least of the scan, with
#: 0.34) and the fitted stiffnesses within 0.97-1.19 of uniform.
MODAL_HINGE_FRACTION = 0.36
#: The uniform layout's joints sit at the segments' midpoints (the midpoint rule, second order).
UNIFORM_HINGE_FRACTION = 0.5
#: Flexible modes per plane the modal fit matches (with the static tip compliance).
MODAL_MODES = 3
#: Torsion modes it matches (with the static twist): the first. Matching more by the stiffnesses
#: alone bends the shapes the joints' position suits to bending: at 5 segments two modes give
#: the third shape a MAC of 0.81, three of 0.33, against 0.92 with one (docs/flexible_link.md).
MODAL_TORSION_MODES = 1
#: Weight of ``|z|`` in the first (regularised) stage of the fit.
MU = 1e-2
_POLISH_STEPS = 40
#: Significant digits the fit keeps of its pi groups: two equivalent links, whose pi groups agree
#: to rounding, then get the same stiffness factors bit for bit (the fit's own answer is
#: determined to about 1e-12 only, the eigensolver's rounding amplified).
PI_DIGITS = 12


def fit_tolerance(n: int) -> float:
    """The equations hold when every relative residual is below this: ``max(1e-12, 1e-15 n^4)``.

    The lowest eigenvalues of an ``n``-joint chain are known to about ``eps (omega_max / omega_1)^2
    ~ eps n^4`` (reached: 1e-14 at 5 segments, 2e-11 at 40, 4e-8 at 200).
    """
    return max(1e-12, 1e-15 * float(n) ** 4)


def fitted_modes(n: int) -> int:
    """Modes the fit matches at ``n`` segments: ``min(MODAL_MODES, n - 1)`` (``n`` unknowns, one static equation)."""
    return max(0, min(MODAL_MODES, n - 1))


def hinge_positions(n: int, fraction: float) -> np.ndarray:
    """``s_k = (k - 1 + fraction) / n``, ``k = 1 .. n`` (in units of ``l``)."""
    return (np.arange(n) + fraction) / n


def segment_nodes(n: int) -> np.ndarray:
    """The segments' outer ends ``k / n``, ``k = 1 .. n`` (the tip last): where mode shapes are compared."""
    return np.arange(1, n + 1) / n


def _pieces(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lengths and centres of the rigid pieces ``[0, s_1], [s_1, s_2], ..., [s_n, 1]``."""
    ends = np.concatenate([[0.0], s, [1.0]])
    return np.diff(ends), 0.5 * (ends[:-1] + ends[1:])


def bending_matrices(eta: float, n: int, fraction: float, factors: np.ndarray, rotary: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Nondimensional ``(K, M)`` of one bending plane, dofs ``(theta, phi_1 .. phi_n)`` (module docstring)."""
    s = hinge_positions(n, fraction)
    L, centre = _pieces(s)
    after = np.tri(n + 1, n, -1, dtype=bool)  # piece j lies beyond joint i when i < j
    A = np.hstack([centre[:, None], np.where(after, centre[:, None] - s[None, :], 0.0)])
    B = np.hstack([np.ones((n + 1, 1)), after.astype(float)])
    M = A.T @ (L[:, None] * A) + B.T @ ((L**3 / 12.0 + rotary * L)[:, None] * B)
    M[0, 0] += eta
    K = np.zeros((n + 1, n + 1))
    K[np.arange(1, n + 1), np.arange(1, n + 1)] = n * np.asarray(factors, dtype=float)
    return K, M


def torsion_matrices(n: int, fraction: float, factors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nondimensional ``(K, M)`` of the torsion, dofs ``(psi_1 .. psi_n)``: piece ``j`` turns by ``psi_1 + ... + psi_j``."""
    L, _ = _pieces(hinge_positions(n, fraction))
    B = np.tri(n + 1, n, -1)[1:]  # pieces 1..n (the stub is clamped)
    return np.diag(n * np.asarray(factors, dtype=float)), B.T @ (L[1:, None] * B)


#: The stiffness factors ``c`` -> ``(K, M)`` of a chain.
_Chain = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class ModalFit:
    """Fitted joint stiffnesses (in units of the uniform ``E I / dl`` or ``G J_t / dl``) and the modes they match."""

    factors: tuple[float, ...]
    modes: int  #: flexible modes matched exactly (with the static compliance)


def _fit(chain: _Chain, sprung: np.ndarray, arms: np.ndarray, targets: np.ndarray, static: float, rigid: int) -> ModalFit:
    """The stiffness factors nearest uniform that give the ``targets`` frequencies and the ``static`` compliance.

    ``sprung``: the dofs of the joints, in order; ``arms``: each joint's lever arm to the tip (the
    compliance is ``sum_k arm_k^2 / (n c_k)``); ``rigid``: the chain's rigid-body modes (skipped).
    Where no stiffnesses near uniform meet every target (seen only at four segments, as many
    unknowns as equations), the highest mode is dropped, and so on.
    """
    n = len(arms)
    for count in range(len(targets), -1, -1):
        z, r = _solve(chain, sprung, arms, targets[:count], static, rigid)
        if np.abs(r).max() <= fit_tolerance(n):
            return ModalFit(tuple(float(c) for c in np.exp(z)), count)
    raise ValueError(f"the modal fit found no stiffnesses for {n} segments: use discretisation: uniform")


def _solve(chain: _Chain, sprung: np.ndarray, arms: np.ndarray, targets: np.ndarray, static: float, rigid: int) -> tuple[np.ndarray, np.ndarray]:
    """``(z, r(z))`` at the solution nearest ``z = 0``: regularised Levenberg-Marquardt, then minimum-norm Gauss-Newton."""
    n, count = len(arms), len(targets)
    last: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def residuals(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = z.tobytes()
        if key in last:
            return last[key]
        c = np.exp(z)
        stiffness = n * c
        r = np.empty(count + 1)
        J = np.empty((count + 1, n))
        if count:
            K, M = chain(c)
            lam, V = scipy.linalg.eigh(K, M, subset_by_index=[0, rigid + count - 1])
            omega = np.sqrt(np.clip(lam[rigid:], 1e-300, None))
            v = V[sprung, rigid:]  # M-normalised mode k at the joints
            r[:count] = omega / targets - 1.0
            J[:count] = (stiffness[None, :] * v.T**2) / (2.0 * omega[:, None] * targets[:, None])
        r[count] = np.sum(arms**2 / stiffness) / static - 1.0
        J[count] = -(arms**2 / stiffness) / static
        last.clear()
        last[key] = (r, J)
        return r, J

    z = scipy.optimize.least_squares(
        lambda z: np.append(residuals(z)[0], MU * z),
        np.zeros(n),
        jac=lambda z: np.vstack([residuals(z)[1], MU * np.eye(n)]),
        method="lm",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    ).x
    r, J = residuals(z)
    # The fit's answer is the critical point of |z|^2 on the solution set: r(z) = 0 with z in the
    # row space of J(z). z <- J^+ (J z - r) has exactly these fixed points; from the regularised
    # start it converges to them (five steps to 1e-12 at 5 segments), wherever the first stage
    # stopped. Once the equations hold it stops when a step no longer shrinks: what is left is the
    # eigensolver's rounding, amplified by J^+ (1e-12 at 5 segments, 1e-11 at 10).
    previous = math.inf
    for _ in range(_POLISH_STEPS):
        step = z - np.linalg.lstsq(J, J @ z - r, rcond=None)[0]
        size = float(np.abs(step).max())
        if np.abs(r).max() <= fit_tolerance(n) and (size > 0.5 * previous or size <= 1e-15):
            break
        t = 1.0
        while t > 1e-3:
            r_new, J_new = residuals(z - t * step)
            if np.abs(r_new).max() <= max(np.abs(r).max(), fit_tolerance(n)):
                break
            t *= 0.5
        else:
            break
        z, r, J, previous = z - t * step, r_new, J_new, t * size
    return z, r


def _significant(x: float) -> float:
    """``x`` to :data:`PI_DIGITS` significant digits."""
    return float(f"{x:.{PI_DIGITS}g}")


def bending_fit(eta: float, rotary: float, n: int, fraction: float = MODAL_HINGE_FRACTION) -> ModalFit:
    """Joint stiffnesses of one bending plane of the modal layout: hub ratio ``eta = I_h / (rho l^3)``,
    rotary-inertia ratio ``rotary = I / (A l^2)``, ``n`` segments (joints ``fraction`` along them).

    A function of these two pi groups (to :data:`PI_DIGITS` digits), ``n`` and
    :data:`MODAL_MODES` only: two equivalent links get the same factors, whatever their size.
    """
    return _bending_fit(_significant(eta), _significant(rotary), n, fraction)


@lru_cache(maxsize=4096)
def _bending_fit(eta: float, rotary: float, n: int, fraction: float) -> ModalFit:
    s = hinge_positions(n, fraction)
    targets = hub_beam_roots(eta, fitted_modes(n)) ** 2

    def chain(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return bending_matrices(eta, n, fraction, c, rotary)

    return _fit(chain, np.arange(1, n + 1), 1.0 - s, targets, 1.0 / 3.0, rigid=1)


@lru_cache(maxsize=256)
def torsion_fit(n: int, fraction: float = MODAL_HINGE_FRACTION) -> ModalFit:
    """Torsion joint stiffnesses of the modal layout, ``n`` segments: the clamped-free shaft's first
    :data:`MODAL_TORSION_MODES` modes and its static twist ``l / (G J_t)``."""
    targets = (2.0 * np.arange(1, min(MODAL_TORSION_MODES, fitted_modes(n)) + 1) - 1.0) * math.pi / 2.0

    def chain(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return torsion_matrices(n, fraction, c)

    return _fit(chain, np.arange(n), np.ones(n), targets, 1.0, rigid=0)
