"""Analytic natural frequencies of an Euler-Bernoulli beam clamped to a free hub (Eq. 4-5).

A uniform beam of length ``l``, linear density ``rho`` and bending stiffness ``E I``, clamped
to a hub of rotor inertia ``I_h`` that turns freely about the bending axis, vibrates at

    omega_k = beta_k^2 sqrt(E I / (rho l^4))                                  (Eq. 4, corrected)

where ``beta_k`` are the positive roots of the frequency equation, with ``eta = I_h / (rho l^3)``,

    eta beta^3 (1 + cos b cosh b) + (sin b cosh b - cos b sinh b) = 0         (Eq. 5)

(docs/paper_errata.md). ``eta -> inf`` is the clamped-free beam (``1 + cos b cosh b = 0``,
``beta_1 = 1.8751``), ``eta -> 0`` the pinned-free beam (``tan b = tanh b``, ``beta_1 = 3.9266``).
The root ``beta = 0`` is the hub's rigid rotation and is not returned. The equation is solved
divided by ``cosh b`` (which overflows beyond ``b ~ 710``), so high roots stay accurate.

Mode shapes. With ``xi = x / l`` the lateral displacement of mode ``k`` (hub rotation included) is

    phi(xi) = a cos(b xi) + c sin(b xi) + e exp(-b xi) + f exp(b (xi - 1))

(exponentials instead of ``cosh``, ``sinh``: bounded at any ``b``), with ``(a, c, e, f)`` the null
vector of the boundary conditions: ``phi(0) = 0``; the hub, ``I_h theta'' = E I u_xx(0, t)`` with
``theta = u_x(0, t)``, i.e. ``phi_xixi(0) = -eta b^4 phi_xi(0)``; and the free tip,
``phi_xixi(1) = phi_xixixi(1) = 0``. Their determinant vanishes exactly on the roots of Eq. 5
(tested). A step of hub torque ``tau`` from rest moves the tip, relative to the hub's turning
frame, by the modal superposition

    w(l, t) = sum_k tau theta_k (phi_k(1) - l theta_k) / (m_k omega_k^2) (1 - cos omega_k t),

``theta_k = phi_k_xi(0) / l``, ``m_k = rho l int phi_k^2 dxi + I_h theta_k^2`` (the modes are orthogonal
in this inner product; the rigid mode ``phi = x`` does not deflect the tip). The cantilever's
static tip deflection under a tip force ``F`` (hub locked) is ``F l^3 / (3 E I)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize

#: Step of the sign-change scan in beta. Root k lies between the k-th clamped-free root and
#: the k-th pinned-free root, so successive roots are at least 4.694 - 3.927 = 0.77 apart and
#: a step of 0.05 cannot step over a pair.
SCAN_STEP = 0.05
_BETA_MIN = 1e-3

if TYPE_CHECKING:
    from equiv_bench.similitude.system import System


def _sech(b: np.ndarray | float) -> np.ndarray | float:
    """``1 / cosh b`` without overflow (``2 e^-b / (1 + e^-2b)``)."""
    e = np.exp(-np.abs(b))
    return 2.0 * e / (1.0 + e * e)


def frequency_function(beta: np.ndarray | float, eta: float) -> np.ndarray | float:
    """Left side of Eq. 5 divided by ``cosh beta`` (for ``eta = inf``: Eq. 5 divided by ``eta beta^3 cosh beta``).

    ``eta beta^3 (sech b + cos b) + (sin b - cos b tanh b)``; same roots as Eq. 5, bounded in ``b``.
    """
    b = np.asarray(beta, dtype=float)
    sech = _sech(b)
    clamp_free = sech + np.cos(b)
    pinned_free = np.sin(b) - np.cos(b) * np.tanh(b)
    if math.isinf(eta):
        out = clamp_free
    else:
        out = eta * b**3 * clamp_free + pinned_free
    return out if isinstance(beta, np.ndarray) else float(out)


def hub_beam_roots(eta: float, count: int = 3) -> np.ndarray:
    """The first ``count`` positive roots ``beta_k`` of Eq. 5 for the inertia ratio ``eta``.

    ``eta = I_h / (rho l^3)`` may be ``0`` (pinned-free) or ``math.inf`` (clamped-free).
    Roots are bracketed by a sign-change scan and refined with ``scipy.optimize.brentq``.
    """
    if not eta >= 0:
        raise ValueError(f"eta must be >= 0, got {eta}")
    if count < 1:
        return np.zeros(0)
    roots: list[float] = []
    lo = _BETA_MIN
    # Root k lies below the k-th pinned-free root, about (k + 1/4) pi, for every eta.
    hi = (count + 1.0) * math.pi
    while len(roots) < count:
        grid = np.arange(lo, hi + SCAN_STEP, SCAN_STEP)
        vals = frequency_function(grid, eta)
        for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
            if fa == 0.0:
                roots.append(float(a))
            elif fa * fb < 0:
                roots.append(float(scipy.optimize.brentq(frequency_function, a, b, args=(eta,), xtol=1e-15, rtol=4 * np.finfo(float).eps)))
            if len(roots) == count:
                break
        lo, hi = grid[-1], grid[-1] + math.pi * count
    return np.array(roots)


def inertia_ratio(Ih: float, rho: float, length: float) -> float:
    """``eta = I_h / (rho l^3)`` of Eq. 5."""
    return Ih / (rho * length**3)


def hub_beam_frequencies(E: float, I_area: float, rho: float, length: float, Ih: float, count: int = 3) -> np.ndarray:
    """``omega_k = beta_k^2 sqrt(E I / (rho l^4))`` (Eq. 4) with ``beta_k`` from Eq. 5, in rad/s.

    ``I_area`` is the area moment ``I`` of the bending plane, ``length`` the beam length ``l``.
    """
    beta = hub_beam_roots(inertia_ratio(Ih, rho, length), count)
    return beta**2 * math.sqrt(E * I_area / (rho * length**4))


def boundary_matrix(beta: float, eta: float) -> np.ndarray:
    """The hub-beam's boundary conditions on ``(a, c, e, f)`` of a mode shape (module docstring), rows of order 1."""
    E0, cb, sb = math.exp(-beta), math.cos(beta), math.sin(beta)
    if math.isinf(eta):
        hub = [0.0, 1.0, -1.0, E0]  # clamped: phi_xi(0) = 0
    else:
        eb = eta * beta**3
        hub = [-1.0 / (1.0 + eb), eb / (1.0 + eb), (1.0 - eb) / (1.0 + eb), E0]
    return np.array([[1.0, 0.0, 1.0, E0], hub, [-cb, -sb, E0, 1.0], [sb, -cb, -E0, 1.0]])


def mode_shape_coefficients(eta: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """``(beta_k, (a, c, e, f)_k)`` of the first ``count`` flexible modes, each shape's tip displacement positive."""
    betas = hub_beam_roots(eta, count)
    coefs = np.empty((count, 4))
    for k, beta in enumerate(betas):
        v = np.linalg.svd(boundary_matrix(float(beta), eta))[2][-1]
        coefs[k] = v if _shape(float(beta), v, np.ones(1))[0] >= 0 else -v
    return betas, coefs


def _shape(beta: float, v: np.ndarray, xi: np.ndarray) -> np.ndarray:
    a, c, e, f = v
    return a * np.cos(beta * xi) + c * np.sin(beta * xi) + e * np.exp(-beta * xi) + f * np.exp(beta * (xi - 1.0))


def _slope0(beta: float, v: np.ndarray) -> float:
    """``d phi / d xi`` at the hub."""
    _, c, e, f = v
    return float(beta * (c - e + f * math.exp(-beta)))


def torsion_frequencies(GJt: float, jx: float, length: float, count: int = 3) -> np.ndarray:
    """Clamped-free shaft: ``omega_k = (2k - 1) pi / 2 sqrt(G Jt / (j_x l^2))``, ``j_x`` = polar mass moment per length."""
    k = np.arange(1, count + 1)
    return (2 * k - 1) * math.pi / 2 * math.sqrt(GJt / (jx * length**2))


@dataclass(frozen=True)
class HubBeam:
    """One bending plane of a flexible link on its hub (SI): ``E``, area moment ``I``, ``rho``, ``l``, ``I_h``."""

    E: float
    I_area: float
    rho: float
    length: float
    Ih: float

    @property
    def eta(self) -> float:
        return inertia_ratio(self.Ih, self.rho, self.length)

    def betas(self, count: int = 3) -> np.ndarray:
        return hub_beam_roots(self.eta, count)

    def omegas(self, count: int = 3) -> np.ndarray:
        return hub_beam_frequencies(self.E, self.I_area, self.rho, self.length, self.Ih, count)

    def mode_shapes(self, x: np.ndarray, count: int = 3) -> np.ndarray:
        """Lateral displacement of the first ``count`` flexible modes at the points ``x`` (m), ``(count, len(x))``, tip positive."""
        betas, coefs = mode_shape_coefficients(self.eta, count)
        xi = np.asarray(x, dtype=float) / self.length
        return np.array([_shape(float(b), v, xi) for b, v in zip(betas, coefs, strict=True)]).reshape(count, xi.size)

    def mode_slopes(self, count: int = 3) -> np.ndarray:
        """The hub's rotation ``theta_k = phi_k'(0)`` (1/m) in each of the first ``count`` mode shapes of :meth:`mode_shapes`."""
        betas, coefs = mode_shape_coefficients(self.eta, count)
        return np.array([_slope0(float(b), v) for b, v in zip(betas, coefs, strict=True)]) / self.length

    @property
    def static_tip_compliance(self) -> float:
        """Tip deflection per tip force of the cantilever (hub locked), ``l^3 / (3 E I)`` in m/N."""
        return self.length**3 / (3.0 * self.E * self.I_area)

    def tip_step_terms(self, torque: float, modes: int = 40) -> tuple[np.ndarray, np.ndarray]:
        """``(omega_k, w_k)``: the step response is ``sum_k w_k (1 - cos omega_k t)`` (module docstring).

        ``sum_k w_k`` is the quasi-static deflection of the beam clamped to the accelerating hub,
        ``-11 rho alpha l^5 / (120 E I)`` with ``alpha = tau / (I_h + rho l^3 / 3)`` (tested).
        """
        betas, coefs = mode_shape_coefficients(self.eta, modes)
        xi, weights = np.polynomial.legendre.leggauss(4 * modes + 40)
        xi, weights = 0.5 * (xi + 1.0), 0.5 * weights
        omegas = betas**2 * math.sqrt(self.E * self.I_area / (self.rho * self.length**4))
        amplitudes = np.empty(modes)
        for k, (beta, v, omega) in enumerate(zip(betas, coefs, omegas, strict=True)):
            theta = _slope0(float(beta), v) / self.length
            mass = self.rho * self.length * float(weights @ _shape(float(beta), v, xi) ** 2) + self.Ih * theta**2
            tip = float(_shape(float(beta), v, np.ones(1))[0]) - self.length * theta
            amplitudes[k] = torque * theta * tip / (mass * omega**2)
        return omegas, amplitudes

    def tip_step_response(self, t: np.ndarray, torque: float, modes: int = 40) -> np.ndarray:
        """Tip deflection (m) in the hub's turning frame after a step of hub torque (N m) at ``t = 0``, from rest.

        The modal superposition of the module docstring over ``modes`` flexible modes (mode ``k``
        enters about as ``1 / k^4``: 40 modes are converged to 1e-9 of the peak).
        """
        omegas, amplitudes = self.tip_step_terms(torque, modes)
        return amplitudes @ (1.0 - np.cos(np.outer(omegas, np.asarray(t, dtype=float))))


def torsion_shapes(x: np.ndarray, length: float, count: int = 3) -> np.ndarray:
    """Twist of the first ``count`` modes of the clamped-free shaft at ``x`` (m): ``sin((2k - 1) pi x / (2 l))``."""
    k = np.arange(1, count + 1)[:, None]
    return np.sin((2 * k - 1) * math.pi * np.asarray(x, dtype=float)[None, :] / (2.0 * length))


def hub_beams(system: System) -> dict[str, HubBeam]:
    """The two bending planes of a flexible-link system: horizontal (joint1, Ix, Ih1), vertical (joint2, Iy, Ih2)."""
    v = system.value
    return {
        "horizontal": HubBeam(E=v("E"), I_area=v("Ix"), rho=v("rho"), length=v("l"), Ih=v("Ih1")),
        "vertical": HubBeam(E=v("E"), I_area=v("Iy"), rho=v("rho"), length=v("l"), Ih=v("Ih2")),
    }
