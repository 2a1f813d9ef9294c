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


def hub_beams(system: System) -> dict[str, HubBeam]:
    """The two bending planes of a flexible-link system: horizontal (joint1, Ix, Ih1), vertical (joint2, Iy, Ih2)."""
    v = system.value
    return {
        "horizontal": HubBeam(E=v("E"), I_area=v("Ix"), rho=v("rho"), length=v("l"), Ih=v("Ih1")),
        "vertical": HubBeam(E=v("E"), I_area=v("Iy"), rho=v("rho"), length=v("l"), Ih=v("Ih2")),
    }
