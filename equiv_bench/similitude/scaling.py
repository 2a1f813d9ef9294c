"""Scale factors between two equivalent systems, and the controller scaling law (Eq. 27).

If ``r_k = b_k(2) / b_k(1)`` are the ratios of the base variables, a quantity of dimension
``D = prod_k D(b_k)^e_k`` scales by ``prod_k r_k^e_k`` from system 1 to system 2. With the
default rigid-arm base ``(m1, k1, Omega)`` time scales by ``1/r_Omega``, length by
``r_k1``, torque by ``r_m1 r_k1^2 r_Omega^2`` (Sec. VI.A). A controller parameter of
dimension ``M^a L^b T^c A^d Theta^e`` has the pi group
``Pi_phi = phi / (m1^a k1^b Omega^-c A0^d theta0^e)`` (Eq. 27), so it scales by the same rule:
sliding mode ``lambda, K, Delta`` by ``r_Omega, r_Omega^2, r_Omega`` (Eq. 31), PD ``Kp, Kd``
by the torque scale and torque scale over ``r_Omega`` (Eq. 32).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from equiv_bench.errors import InputError
from equiv_bench.similitude.pi_groups import Base, exponents_in, pi_groups, system_base
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import (
    FORCE,
    FREQUENCY,
    LENGTH,
    MASS,
    TIME,
    TORQUE,
    Dimension,
)

#: The named scale factors every report lists.
NAMED_DIMENSIONS: dict[str, Dimension] = {
    "time": TIME,
    "length": LENGTH,
    "mass": MASS,
    "force": FORCE,
    "torque": TORQUE,
    "frequency": FREQUENCY,
}


@dataclass(frozen=True, repr=False)
class ScaleFactors:
    """Factors that turn a system-1 quantity into the equivalent system-2 quantity."""

    base_names: tuple[str, ...]
    base_dimensions: tuple[Dimension, ...]
    ratios: tuple[float, ...]  #: ``b_k(2) / b_k(1)``

    @classmethod
    def between(cls, base1: Base, base2: Base) -> ScaleFactors:
        """Scale factors from the base values of two systems (same base names)."""
        if base1.names != base2.names:
            raise ValueError(f"bases differ: {base1.names} vs {base2.names}")
        return cls(base1.names, base1.dimensions, tuple(v2 / v1 for v1, v2 in zip(base1.values, base2.values, strict=True)))

    @classmethod
    def of_systems(cls, system1: System, system2: System, base: Sequence[str] | None = None) -> ScaleFactors:
        names = tuple(base) if base is not None else system1.base
        return cls.between(system_base(system1, names), system_base(system2, names))

    def factor(self, dimension: Dimension) -> float:
        """``q2 / q1`` for a quantity of this dimension (an error if the base cannot express it)."""
        exps = exponents_in(dimension, self.base_dimensions)
        if exps is None:
            raise InputError("<scales>", "dimension", str(dimension), f"a dimension spanned by the base {list(self.base_names)}")
        return math.prod(r ** float(e) for r, e in zip(self.ratios, exps, strict=True))

    @property
    def time(self) -> float:
        return self.factor(TIME)

    @property
    def length(self) -> float:
        return self.factor(LENGTH)

    @property
    def mass(self) -> float:
        return self.factor(MASS)

    @property
    def torque(self) -> float:
        return self.factor(TORQUE)

    def then(self, other: ScaleFactors) -> ScaleFactors:
        """Compose 1 -> 2 with 2 -> 3 into 1 -> 3."""
        if other.base_names != self.base_names:
            raise ValueError("cannot compose scale factors of different bases")
        return ScaleFactors(self.base_names, self.base_dimensions, tuple(a * b for a, b in zip(self.ratios, other.ratios, strict=True)))

    def inverse(self) -> ScaleFactors:
        return ScaleFactors(self.base_names, self.base_dimensions, tuple(1 / r for r in self.ratios))

    def named(self) -> dict[str, float]:
        """``q2 / q1`` of the named quantities (time, length, mass, force, torque, frequency), where the base spans them."""
        return {k: self.factor(d) for k, d in NAMED_DIMENSIONS.items() if exponents_in(d, self.base_dimensions) is not None}

    def __repr__(self) -> str:
        named = ", ".join(f"{k}={v:.6g}" for k, v in self.named().items())
        base = ", ".join(f"{n}={r:.6g}" for n, r in zip(self.base_names, self.ratios, strict=True))
        return f"ScaleFactors(system2/system1: {named}; base ratios {base})"

    def to_dict(self) -> dict[str, object]:
        """Named factors, both ways: ``q2/q1`` and ``q1/q2``."""
        return {
            "system2_over_system1": {k: self.factor(d) for k, d in NAMED_DIMENSIONS.items()},
            "system1_over_system2": {k: 1 / self.factor(d) for k, d in NAMED_DIMENSIONS.items()},
            "base_ratios": dict(zip(self.base_names, self.ratios, strict=True)),
        }


# ------------------------------------------------------------ pi-group check
@dataclass(frozen=True)
class PiMismatch:
    """A pi group whose value differs between two systems."""

    name: str
    value1: float
    value2: float

    @property
    def relative(self) -> float:
        """``(Pi_2 - Pi_1) / |Pi_1|``: system 2's error relative to system 1 (inf if Pi_1 = 0)."""
        if self.value1 == 0:
            return 0.0 if self.value2 == 0 else math.inf
        return (self.value2 - self.value1) / abs(self.value1)

    def to_dict(self) -> dict[str, object]:
        return {"group": f"Pi_{self.name}", "system1": self.value1, "system2": self.value2, "relative_difference": self.relative}


def differing_groups(system1: System, system2: System, base: Sequence[str] | None = None, rtol: float = 1e-9) -> list[PiMismatch]:
    """Pi groups that differ by more than ``rtol`` relative (missing in one system counts as 0)."""
    g1 = {g.name: g.value for g in pi_groups(system1, base)}
    g2 = {g.name: g.value for g in pi_groups(system2, base)}
    out = []
    for name in dict.fromkeys([*g1, *g2]):
        m = PiMismatch(name, g1.get(name, 0.0), g2.get(name, 0.0))
        if abs(m.relative) > rtol:
            out.append(m)
    return out


# --------------------------------------------------------- controller audit
@dataclass(frozen=True)
class GainAudit:
    """One published gain of system 2 against the value equivalence requires (Eq. 27)."""

    gain: str
    joint: int
    dimension: Dimension
    value1: float
    value2: float
    required2: float
    pi1: float
    pi2: float

    @property
    def relative_error(self) -> float:
        return abs(self.value2 - self.required2) / abs(self.required2) if self.required2 else abs(self.value2)

    def to_dict(self) -> dict[str, object]:
        return {
            "gain": self.gain,
            "joint": self.joint,
            "dimension": str(self.dimension),
            "system1": self.value1,
            "system2": self.value2,
            "system2_required": self.required2,
            "pi_system1": self.pi1,
            "pi_system2": self.pi2,
            "relative_error": self.relative_error,
        }


def audit_controllers(system1: System, system2: System, base: Sequence[str] | None = None) -> list[GainAudit]:
    """Compare both systems' published gains through their pi groups (Eq. 27, 31, 32)."""
    for s in (system1, system2):
        if s.controller is None:
            raise InputError(s.source, "controller", None, "a controller section with the published gains")
    c1, c2 = system1.controller, system2.controller
    assert c1 is not None and c2 is not None  # narrowed above
    if set(c1.gains) != set(c2.gains):
        raise InputError(system2.source, "controller.gains", sorted(c2.gains), f"the same gains as {system1.source}: {sorted(c1.gains)}")
    names = tuple(base) if base is not None else system1.base
    b1, b2 = system_base(system1, names), system_base(system2, names)
    scales = ScaleFactors.between(b1, b2)
    rows = []
    for gain, qs1 in c1.gains.items():
        qs2 = c2.gains[gain]
        if qs1[0].dimension != qs2[0].dimension:
            raise InputError(
                system2.source, f"controller.gains.{gain}", qs2[0].text, f"dimension {qs1[0].dimension} as in {system1.source}"
            )
        n = max(len(qs1), len(qs2))
        for j in range(n):
            q1, q2 = qs1[min(j, len(qs1) - 1)], qs2[min(j, len(qs2) - 1)]
            exps = b1.exponents(q1.dimension, file=system1.source, key=f"controller.gains.{gain}")
            rows.append(
                GainAudit(
                    gain=gain,
                    joint=j + 1,
                    dimension=q1.dimension,
                    value1=q1.value,
                    value2=q2.value,
                    required2=q1.value * scales.factor(q1.dimension),
                    pi1=q1.value / b1.reference(exps),
                    pi2=q2.value / b2.reference(exps),
                )
            )
    return rows
