"""A design space of buildable prototypes: catalogues, bounds and fixed scale factors (distorted similitude).

A design file may constrain system 2 beyond ``fix:``::

    system: ../systems/rigid_arm_moon.yaml
    name: earth_arm_catalogue
    fix: {g: 9.81 m/s^2, m1: 1.27 kg, J1xx: 0.72 kg*cm^2}
    choose:                       # a parameter from a catalogue of values (with units)
      M2: [0.1 kg, 0.2 kg, 0.35 kg]
      r1: [6 mm, 8 mm, 10 mm, 12 mm]
    bounds:                       # a parameter within [low, high]
      l1: [0.5 m, 1.2 m]
    scales: {time: 1}             # a scale factor fixed (system 2 over system 1): real time

Every other parameter of system 2 is *free*: it is set to match its pi group exactly,
``p(2) = Pi_p(1) prod_k b_k(2)^e_pk`` for a chosen base ``b(2)``. Where a constrained parameter
cannot match, its group is *distorted* by

    delta_p = ln Pi_p(2) - ln Pi_p(1)                       (the paper's Pi_p(2) = Pi_p(1), Eq. 2, broken)

Every ``ln Pi_p(2)`` is linear in the logarithms of system 2's parameters and of its base
(``ln k1 = (ln J1xx - ln m1) / 2``), so the distortions are an affine map of

    x = (ln b(2) [the base the free parameters are matched to], ln p for every bounded parameter,
         ln p for every chosen parameter)

which :func:`linear_map` returns (exact: the map is linear, its columns are differences at unit
steps). A fixed scale factor ``s_D = prod_k (b_k(2) / b_k(1))^e_Dk`` is a linear equality on the
base system 2 actually has (:attr:`LinearMap.base_rows`). The search over ``x`` is
:mod:`equiv_bench.similitude.distortion_search`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.similitude.pi_groups import parameters_of, pi_groups, system_base
from equiv_bench.similitude.scaling import NAMED_DIMENSIONS, ScaleFactors
from equiv_bench.similitude.system import ControllerGains, System
from equiv_bench.similitude.units import Quantity, format_si, parse_quantity

#: Keys a design file may add to ``fix`` to make a design space.
SPACE_KEYS = ("choose", "bounds", "scales")
#: Most catalogue combinations searched (each a small linear programme).
MAX_COMBINATIONS = 20_000


@dataclass(frozen=True)
class DesignSpace:
    """System 1 and what constrains system 2: fixed values, catalogues, bounds, fixed scale factors."""

    system1: System
    name: str
    fixed: dict[str, Quantity]
    choose: dict[str, tuple[Quantity, ...]] = field(default_factory=dict)
    bounds: dict[str, tuple[Quantity, Quantity]] = field(default_factory=dict)
    scales: dict[str, float] = field(default_factory=dict)
    description: str = ""
    source: str = "<design>"
    output: Path | None = None

    @property
    def constrained(self) -> list[str]:
        return [*self.fixed, *self.choose, *self.bounds]

    @property
    def combinations(self) -> int:
        return math.prod(len(v) for v in self.choose.values())

    def each_choice(self) -> Any:
        """Every combination of catalogue values: ``{name: Quantity}``."""
        names = list(self.choose)
        for combo in itertools.product(*(self.choose[n] for n in names)):
            yield dict(zip(names, combo, strict=True))


def is_space(data: Mapping[str, Any]) -> bool:
    """A design file that constrains system 2 beyond ``fix`` (catalogues, bounds or fixed scales)."""
    return any(k in data for k in SPACE_KEYS)


def _quantity_list(raw: object, file: Path, key: str, n: int | None) -> list[Quantity]:
    if not isinstance(raw, list) or not raw or (n is not None and len(raw) != n):
        what = f"a list of {n} values with units" if n else "a non-empty list of values with units"
        raise InputError(file, key, raw, what)
    return [parse_quantity(v, file=file, key=f"{key}[{i}]") for i, v in enumerate(raw)]


def parse_space(data: Mapping[str, Any], file: Path, system1: System, fixed: dict[str, Quantity], name: str, description: str, output: Path | None) -> DesignSpace:
    """The design space a design file states (one clear error for a bad entry)."""
    quantities = system1.quantities()

    def check(section: str, pname: str, q: Quantity, i: int | None = None) -> None:
        key = f"{section}.{pname}" + (f"[{i}]" if i is not None else "")
        if pname not in system1.parameters:
            raise InputError(file, key, q.text, f"a parameter of {system1.source}: {', '.join(system1.parameters)}")
        dim = quantities[pname][1]
        if q.dimension != dim:
            raise InputError(file, key, q.text, f"a value of dimension {dim}, not {q.dimension}")
        if not (q.value > 0 and math.isfinite(q.value)):
            raise InputError(file, key, q.text, "a positive, finite value")

    for section in ("choose", "bounds", "scales"):
        if section in data and not isinstance(data[section], dict):
            raise InputError(file, section, data[section], f"a mapping ({section}: {{name: ...}})")
    seen: dict[str, str] = {k: "fix" for k in fixed}
    choose: dict[str, tuple[Quantity, ...]] = {}
    for pname, raw in (data.get("choose") or {}).items():
        values = _quantity_list(raw, file, f"choose.{pname}", None)
        for i, q in enumerate(values):
            check("choose", str(pname), q, i)
        if pname in seen:
            raise InputError(file, f"choose.{pname}", raw, f"a parameter not also in {seen[pname]}")
        seen[str(pname)] = "choose"
        choose[str(pname)] = tuple(values)
    bounds: dict[str, tuple[Quantity, Quantity]] = {}
    for pname, raw in (data.get("bounds") or {}).items():
        lo, hi = _quantity_list(raw, file, f"bounds.{pname}", 2)
        check("bounds", str(pname), lo, 0)
        check("bounds", str(pname), hi, 1)
        if not lo.value < hi.value:
            raise InputError(file, f"bounds.{pname}", raw, "[low, high] with low < high")
        if pname in seen:
            raise InputError(file, f"bounds.{pname}", raw, f"a parameter not also in {seen[pname]}")
        seen[str(pname)] = "bounds"
        bounds[str(pname)] = (lo, hi)
    scales: dict[str, float] = {}
    for sname, raw in (data.get("scales") or {}).items():
        if sname not in NAMED_DIMENSIONS:
            raise InputError(file, f"scales.{sname}", raw, f"one of {', '.join(NAMED_DIMENSIONS)} (a scale factor, system 2 over system 1)")
        try:
            v = float(raw)
        except (TypeError, ValueError):
            raise InputError(file, f"scales.{sname}", raw, "a positive number (system 2 over system 1)") from None
        if not (v > 0 and math.isfinite(v)):
            raise InputError(file, f"scales.{sname}", raw, "a positive, finite number (system 2 over system 1)")
        scales[str(sname)] = v
    for fname, q in fixed.items():
        check("fix", fname, q)
    space = DesignSpace(system1, name, dict(fixed), choose, bounds, scales, description, str(file), output)
    if space.combinations > MAX_COMBINATIONS:
        raise InputError(file, "choose", {k: len(v) for k, v in choose.items()}, f"at most {MAX_COMBINATIONS} combinations of catalogue values ({space.combinations})")
    return space


# ------------------------------------------------------------------ candidates
def groups_of(system1: System) -> list[str]:
    """The parameters whose pi groups can distort: every parameter that is not a base variable and is not 0 in system 1."""
    base = system_base(system1).names
    return [g.name for g in pi_groups(system1) if g.name in system1.parameters and g.name not in base and g.value != 0]


def candidate(space: DesignSpace, log_base: Sequence[float], values: Mapping[str, float]) -> System:
    """System 2 with the free parameters matched to the base ``exp(log_base)`` and the constrained ones at ``values`` (SI)."""
    s1 = space.system1
    b1 = system_base(s1)
    groups = {g.name: g for g in pi_groups(s1)}
    b2 = [math.exp(x) for x in log_base]
    params = parameters_of(s1, groups, b1.names, b2, values)
    system2 = System(kind=s1.kind, name=space.name, parameters=params, options=dict(s1.options), base=s1.base, controller=None,
                     description=space.description or f"distorted prototype of {s1.name}, designed by equiv-bench from catalogues and bounds",
                     source=f"{space.source} (designed)")  # fmt: skip
    if s1.controller is not None:
        scales = ScaleFactors.of_systems(s1, system2)
        gains = {g: tuple(Quantity(q.value * scales.factor(q.dimension), q.dimension, format_si(q.value * scales.factor(q.dimension), q.dimension)) for q in qs)
                 for g, qs in s1.controller.gains.items()}  # fmt: skip
        system2 = replace(system2, controller=ControllerGains(s1.controller.kind, gains))
    return system2


def distortions(system1: System, system2: System, names: Sequence[str] | None = None) -> dict[str, float]:
    """``delta_p = ln Pi_p(2) - ln Pi_p(1)`` on system 1's base, for every group that can distort (or ``names``)."""
    names = list(names) if names is not None else groups_of(system1)
    g1 = {g.name: g.value for g in pi_groups(system1)}
    g2 = {g.name: g.value for g in pi_groups(system2, system1.base)}
    return {n: math.log(g2[n] / g1[n]) for n in names}


@dataclass(frozen=True)
class LinearMap:
    """``delta = A x + c`` and ``ln b(2) - ln b(1) = B x + d`` (the base system 2 actually has)."""

    variables: list[str]  #: ``base:m1``, ..., then bounded and chosen parameter names
    groups: list[str]
    A: np.ndarray
    c: np.ndarray
    B: np.ndarray
    d: np.ndarray
    k: int  #: number of base variables (the first k of x)
    log_b1: np.ndarray  #: ln b(1)

    def index(self, name: str) -> int:
        return self.variables.index(name)


def _evaluate(space: DesignSpace, x: np.ndarray, names: list[str], groups: list[str]) -> tuple[np.ndarray, np.ndarray]:
    k = len(system_base(space.system1).names)
    values = {n: q.value for n, q in space.fixed.items()} | {n: math.exp(v) for n, v in zip(names[k:], x[k:], strict=True)}
    s2 = candidate(space, x[:k], values)
    delta = distortions(space.system1, s2, groups)
    b1, b2 = system_base(space.system1), system_base(s2, space.system1.base)
    return np.array([delta[g] for g in groups]), np.log(np.array(b2.values) / np.array(b1.values))


def linear_map(space: DesignSpace) -> LinearMap:
    """The affine map from ``x`` to the distortions and to the base (module docstring); exact."""
    b1 = system_base(space.system1)
    k = len(b1.names)
    names = [f"base:{n}" for n in b1.names] + list(space.bounds) + list(space.choose)
    groups = groups_of(space.system1)
    x0 = np.concatenate([np.log(b1.values), [math.log(space.system1.value(n)) for n in names[k:]]])
    d0, e0 = _evaluate(space, x0, names, groups)
    A = np.zeros((len(groups), len(names)))
    B = np.zeros((k, len(names)))
    for i in range(len(names)):
        xi = x0.copy()
        xi[i] += 1.0
        di, ei = _evaluate(space, xi, names, groups)
        A[:, i], B[:, i] = di - d0, ei - e0
    return LinearMap(names, groups, A, d0 - A @ x0, B, e0 - B @ x0, k, np.log(np.array(b1.values)))


def scale_rows(space: DesignSpace) -> tuple[np.ndarray, np.ndarray]:
    """The fixed scale factors as ``E (ln b(2) - ln b(1)) = ln s``: rows ``E`` (exponents in the base) and ``ln s``."""
    b1 = system_base(space.system1)
    rows, rhs = [], []
    for sname, v in space.scales.items():
        exps = b1.exponents(NAMED_DIMENSIONS[sname], file=space.source, key=f"scales.{sname}")
        rows.append([float(e) for e in exps])
        rhs.append(math.log(v))
    return np.array(rows).reshape(len(rows), len(b1.names)), np.array(rhs)
