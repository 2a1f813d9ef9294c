"""The catalogue of physical parameters of each system kind, named by the paper's symbols.

Each entry gives the dimension a value must have, whether it must be positive or may be
zero, whether it is required, and what it means. Indexed names (``m1``, ``J2yy``, ``Ih2``)
carry the link or joint number. Derived quantities (the radius of gyration
``k1 = sqrt(J1/m1)`` of Eq. 1, the linear density ``rho = rho_v A`` of Eq. 9, the link mass
``m = rho l``) are computed from the parameters and may serve as base variables.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

from equiv_bench.similitude.units import (
    ACCELERATION,
    DIMENSIONLESS,
    FREQUENCY,
    INERTIA,
    LENGTH,
    MASS,
    TORQUE,
    Dimension,
)

Constraint = Literal["positive", "nonnegative"]
Kind = Literal["rigid_arm", "flexible_link"]
KINDS: tuple[str, ...] = ("rigid_arm", "flexible_link")

VISCOUS_FRICTION = Dimension.of(M=1, L=2, T=-1)  # Eq. 18: H = c_v theta_dot
MODULUS = Dimension.of(M=1, L=-1, T=-2)
AREA_MOMENT = Dimension.of(L=4)
VOLUME_DENSITY = Dimension.of(M=1, L=-3)
LINEAR_DENSITY = Dimension.of(M=1, L=-1)
VISCOSITY = Dimension.of(M=1, L=-1, T=-1)

#: Dimension of every numeric ``<custom>`` field ``equiv_<key>`` a flexible-link model may have
#: (``GJt`` only with torsion): what each scales by between two equivalent models.
FLEXIBLE_LINK_CUSTOM_FIELDS: dict[str, Dimension] = {
    "Omega": FREQUENCY,
    "l": LENGTH,
    "rho": LINEAR_DENSITY,
    "E": MODULUS,
    "Ix": AREA_MOMENT,
    "Iy": AREA_MOMENT,
    "Ih1": INERTIA,
    "Ih2": INERTIA,
    "jx": Dimension.of(M=1, L=1),
    "eta": VISCOSITY,
    "segments": DIMENSIONLESS,
    "GJt": Dimension.of(M=1, L=3, T=-2),
}


@dataclass(frozen=True)
class ParamSpec:
    """One parameter (or family ``m{i}``) of a system kind."""

    pattern: str  #: e.g. ``"m{i}"``; ``{i}`` is a link index, ``{j}`` a joint index
    dimension: Dimension
    constraint: Constraint
    required: bool
    description: str

    @property
    def indexed(self) -> bool:
        return "{" in self.pattern

    def regex(self) -> re.Pattern[str]:
        return re.compile("^" + re.sub(r"\{[ij]\}", r"([1-9][0-9]*)", self.pattern) + "$")


RIGID_ARM: tuple[ParamSpec, ...] = (
    ParamSpec("m{i}", MASS, "positive", True, "mass of link i"),
    ParamSpec("J{i}xx", INERTIA, "positive", True, "inertia of link i about its long (x) axis, at its COM"),
    ParamSpec("J{i}yy", INERTIA, "positive", True, "inertia of link i about the joint-parallel (y) axis, at its COM"),
    ParamSpec("J{i}zz", INERTIA, "positive", True, "inertia of link i about its z axis, at its COM"),
    ParamSpec("l{i}", LENGTH, "positive", True, "length of link i, joint i to joint i+1"),
    ParamSpec("lc{i}", LENGTH, "nonnegative", False, "COM offset of link i from joint i (default l_i/2)"),
    ParamSpec("r{i}", LENGTH, "positive", False, "radius of link i (visual; default sqrt(2 J_i^xx / m_i))"),
    ParamSpec("M{j}", MASS, "nonnegative", True, "mass of joint j, a point mass at joint j"),
    ParamSpec("Ih{j}", INERTIA, "nonnegative", True, "rotor inertia of joint j about its axis"),
    ParamSpec("cv{j}", VISCOUS_FRICTION, "nonnegative", False, "viscous friction of joint j, Eq. 18 (default 0)"),
    ParamSpec("fc{j}", TORQUE, "nonnegative", False, "Coulomb (dry) friction torque of joint j, MuJoCo's frictionloss (default 0)"),
    ParamSpec("tau_max{j}", TORQUE, "positive", False, "torque limit of joint j's actuator (default unlimited)"),
    ParamSpec("mp", MASS, "nonnegative", False, "payload mass, its centre at the tip of the last link (default: no payload)"),
    ParamSpec("Jp", INERTIA, "nonnegative", False, "payload inertia about every axis through its centre (with mp; default 0, a point mass)"),
    ParamSpec("g", ACCELERATION, "nonnegative", True, "acceleration due to gravity"),
    ParamSpec("Omega", FREQUENCY, "positive", True, "time scaling frequency"),
)

FLEXIBLE_LINK: tuple[ParamSpec, ...] = (
    ParamSpec("l", LENGTH, "positive", True, "link length"),
    ParamSpec("rho_v", VOLUME_DENSITY, "positive", False, "volume mass density (with A or d), Eq. 9"),
    ParamSpec("rho", LINEAR_DENSITY, "positive", False, "linear mass density, Eq. 2 (instead of rho_v)"),
    ParamSpec("A", Dimension.of(L=2), "positive", False, "cross-section area (or give d)"),
    ParamSpec("d", LENGTH, "positive", False, "side of the square cross section (instead of A)"),
    ParamSpec("E", MODULUS, "positive", True, "Young's modulus"),
    ParamSpec("Ix", AREA_MOMENT, "positive", True, "area moment for bending in the horizontal plane (hub joint 1)"),
    ParamSpec("Iy", AREA_MOMENT, "positive", True, "area moment for bending in the vertical plane (hub joint 2)"),
    ParamSpec("Ih{j}", INERTIA, "nonnegative", True, "rotor inertia of hub joint j (1: horizontal, 2: vertical)"),
    ParamSpec("G", MODULUS, "positive", False, "shear modulus, for torsion (with Jt)"),
    ParamSpec("Jt", AREA_MOMENT, "positive", False, "torsion constant of the section (with G)"),
    ParamSpec("eta", VISCOSITY, "nonnegative", False, "Kelvin-Voigt structural damping (default 0)"),
    ParamSpec("tau_max{j}", TORQUE, "positive", False, "torque limit of hub joint j (default unlimited)"),
    ParamSpec("g", ACCELERATION, "nonnegative", True, "acceleration due to gravity"),
    ParamSpec("Omega", FREQUENCY, "positive", True, "time scaling frequency"),
)

CATALOGUE: dict[str, tuple[ParamSpec, ...]] = {"rigid_arm": RIGID_ARM, "flexible_link": FLEXIBLE_LINK}

#: Default base variables (Eq. 1 for rigid arms; Eq. 2 and 9 for flexible links).
DEFAULT_BASE: dict[str, tuple[str, ...]] = {
    "rigid_arm": ("m1", "k1", "Omega"),
    "flexible_link": ("rho_v", "l", "Omega"),
}

#: How a flexible link's beam is cut into hinged segments (docs/flexible_link.md): ``modal``
#: fits the joint stiffnesses so that the first bending modes of each plane are the hub-beam's
#: (Eq. 4-5); ``uniform`` gives every joint the beam's own ``E I / dl``.
DISCRETISATIONS: tuple[str, ...] = ("modal", "uniform")
#: Default segment count of each discretisation: the smallest count that meets the accuracy
#: targets of docs/flexible_link.md (modal: the first three modes of each plane to 1e-12, every
#: mode shape's MAC >= 0.99, the static and step responses within 0.5% and 1%), and the
#: uniform chain's long-standing default (first mode +0.22%).
DEFAULT_SEGMENTS: dict[str, int] = {"modal": 5, "uniform": 10}

#: Settings that are not physical parameters, with their defaults (a flexible link's
#: ``segments`` defaults to ``DEFAULT_SEGMENTS`` of its discretisation).
OPTION_DEFAULTS: dict[str, dict[str, object]] = {
    "rigid_arm": {"J1": "J1xx"},
    "flexible_link": {"discretisation": "modal", "segments": DEFAULT_SEGMENTS["modal"]},
}


def find_spec(kind: str, name: str) -> tuple[ParamSpec, int | None] | None:
    """The spec a parameter name belongs to and its index, or ``None`` if unknown."""
    for spec in CATALOGUE[kind]:
        match = spec.regex().match(name)
        if match:
            return spec, (int(match.group(1)) if spec.indexed else None)
    return None


@dataclass(frozen=True)
class Derived:
    """A quantity computed from the parameters, usable as a base variable."""

    name: str
    dimension: Dimension
    description: str
    compute: Callable[[Mapping[str, float], Mapping[str, object]], float]


def _k1(p: Mapping[str, float], options: Mapping[str, object]) -> float:
    """Radius of gyration of link 1, ``k1 = sqrt(J1 / m1)`` (Sec. II)."""
    return math.sqrt(p[str(options["J1"])] / p["m1"])


def _rho(p: Mapping[str, float], options: Mapping[str, object]) -> float:
    """Linear density ``rho = rho_v A`` (Eq. 9 vs Eq. 2)."""
    return p["rho"] if "rho" in p else p["rho_v"] * area(p)


def area(p: Mapping[str, float]) -> float:
    """Cross-section area of a flexible link: ``A``, or ``d^2`` for a square of side ``d``."""
    return p["A"] if "A" in p else p["d"] ** 2


DERIVED: dict[str, tuple[Derived, ...]] = {
    "rigid_arm": (Derived("k1", LENGTH, "radius of gyration of link 1, sqrt(J1/m1)", _k1),),
    "flexible_link": (
        Derived("rho", LINEAR_DENSITY, "linear density rho_v A", _rho),
        Derived("m", MASS, "link mass rho l", lambda p, o: _rho(p, o) * p["l"]),
    ),
}
