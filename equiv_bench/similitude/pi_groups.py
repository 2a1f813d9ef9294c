"""Buckingham pi groups with exact rational exponents (Eq. 1, 2, 9, 18, 27).

For base variables ``b_1 .. b_k`` (default ``m1, k1, Omega`` for a rigid arm), every other
quantity ``p`` of dimension ``D(p)`` is written ``D(p) = sum_k e_k D(b_k)`` with exact
fractions ``e_k``, and its pi group is ``Pi_p = p / prod_k b_k^e_k``. The base must be
dimensionally independent (the columns ``D(b_k)`` have full rank) and must span every
dimension present; otherwise :class:`InputError` says which.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

from equiv_bench.errors import InputError
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import Dimension, Quantity, format_si

Exponents = tuple[Fraction, ...]


def solve_exact(columns: Sequence[Sequence[Fraction]], rhs: Sequence[Fraction] | None = None) -> tuple[int, list[Fraction] | None]:
    """Solve ``B e = rhs`` exactly; return ``(rank of B, e or None if inconsistent)``."""
    n_rows, n_cols = len(columns[0]), len(columns)
    a = [[Fraction(columns[c][r]) for c in range(n_cols)] + [Fraction(rhs[r]) if rhs is not None else Fraction(0)] for r in range(n_rows)]
    pivots: list[int] = []
    row = 0
    for col in range(n_cols):
        pivot = next((r for r in range(row, n_rows) if a[r][col] != 0), None)
        if pivot is None:
            continue
        a[row], a[pivot] = a[pivot], a[row]
        p = a[row][col]
        a[row] = [x / p for x in a[row]]
        for r in range(n_rows):
            if r != row and a[r][col] != 0:
                f = a[r][col]
                a[r] = [x - f * y for x, y in zip(a[r], a[row], strict=True)]
        pivots.append(col)
        row += 1
    rank = len(pivots)
    if any(a[r][n_cols] != 0 for r in range(rank, n_rows)):
        return rank, None
    solution = [Fraction(0)] * n_cols
    for r, col in enumerate(pivots):
        solution[col] = a[r][n_cols]
    return rank, solution


def matrix_rank(vectors: Sequence[Sequence[Fraction]]) -> int:
    """Exact rank of a list of exponent vectors."""
    return solve_exact(vectors)[0] if vectors else 0


def rank(dimensions: Sequence[Dimension]) -> int:
    """Rank of the dimension matrix (how many of the dimensions are independent)."""
    return matrix_rank([d.exponents for d in dimensions])


def exponents_in(dimension: Dimension, base: Sequence[Dimension]) -> Exponents | None:
    """Exact ``e`` with ``dimension = prod base_k^e_k``, or ``None`` if the base does not span it."""
    _, solution = solve_exact([d.exponents for d in base], dimension.exponents)
    return tuple(solution) if solution is not None else None


def format_exponent(e: Fraction) -> str:
    return str(e) if e.denominator == 1 else f"({e})"


def format_form(name: str, base: Sequence[str], exps: Exponents) -> str:
    """``J1yy / (m1 k1^2)``: the written form of a pi group."""

    def term(b: str, e: Fraction) -> str:
        return b if e == 1 else f"{b}^{format_exponent(e)}"

    num = [name] + [term(b, -e) for b, e in zip(base, exps, strict=True) if e < 0]
    den = [term(b, e) for b, e in zip(base, exps, strict=True) if e > 0]
    text = " ".join(num)
    if den:
        text += " / " + (den[0] if len(den) == 1 else "(" + " ".join(den) + ")")
    return text


@dataclass(frozen=True, repr=False)
class PiGroup:
    """``Pi_name = name / prod_k base_k^exponents_k``."""

    name: str
    dimension: Dimension
    exponents: Exponents
    value: float
    form: str

    def __repr__(self) -> str:
        return f"PiGroup(Pi_{self.name} = {self.form} = {self.value:.6g})"

    def to_dict(self) -> dict[str, object]:
        return {
            "name": f"Pi_{self.name}",
            "parameter": self.name,
            "form": self.form,
            "exponents": [str(e) for e in self.exponents],
            "value": self.value,
            "dimension": str(self.dimension),
        }


@dataclass(frozen=True, repr=False)
class Base:
    """The base variables of a system: names, SI values and dimensions."""

    names: tuple[str, ...]
    values: tuple[float, ...]
    dimensions: tuple[Dimension, ...]

    def exponents(self, dimension: Dimension, *, file: str = "<input>", key: str = "base", what: str = "") -> Exponents:
        """Exponents of ``dimension`` in this base; InputError if the base does not span it."""
        exps = exponents_in(dimension, self.dimensions)
        if exps is None:
            raise InputError(file, key, list(self.names), f"a base that spans {dimension}{' (' + what + ')' if what else ''}")
        return exps

    def __repr__(self) -> str:
        return "Base(" + ", ".join(f"{n} = {v:.6g} ({d})" for n, v, d in zip(self.names, self.values, self.dimensions, strict=True)) + ")"

    def reference(self, exps: Exponents) -> float:
        """``prod_k b_k^e_k``: the reference value that nondimensionalises a quantity."""
        return math.prod(v ** float(e) for v, e in zip(self.values, exps, strict=True))


def system_base(system: System, names: Sequence[str] | None = None) -> Base:
    """The base of a system (its own ``base`` unless ``names`` is given), checked independent."""
    names = tuple(names) if names is not None else system.base
    quantities = system.quantities()
    for n in names:
        if n not in quantities:
            raise InputError(system.source, "base", n, f"a parameter or derived quantity of this system ({', '.join(quantities)})")
    dims = tuple(quantities[n][1] for n in names)
    if rank(dims) < len(names):
        detail = ", ".join(f"{n}: {d}" for n, d in zip(names, dims, strict=True))
        raise InputError(system.source, "base", list(names), f"dimensionally independent base variables ({detail} are not)")
    return Base(names, tuple(quantities[n][0] for n in names), dims)


def pi_groups(system: System, base: Sequence[str] | None = None) -> list[PiGroup]:
    """Pi groups of every parameter and derived quantity that is not a base variable."""
    if not isinstance(system, System):
        raise InputError("<argument>", "system", type(system).__name__, "a System (load_system(path) or make_system(...))")
    b = system_base(system, base)
    groups = []
    for name, (value, dim) in system.quantities().items():
        if name in b.names:
            continue
        exps = b.exponents(dim, file=system.source, key="base", what=f"the dimension of {name}")
        groups.append(PiGroup(name, dim, exps, value / b.reference(exps), format_form(name, b.names, exps)))
    return groups


def parameters_of(system1: System, groups: Mapping[str, PiGroup], base_names: Sequence[str], b2: Sequence[float],
                  given: Mapping[str, float]) -> dict[str, Quantity]:  # fmt: skip
    """System 2's parameters from its base values ``b2``: a given value as it is, a base parameter its own, any
    other ``Pi_j(1) * prod b2^e`` (Eq. 1: each group's value kept, ``groups`` by parameter name)."""
    out: dict[str, Quantity] = {}
    for pname, q in system1.parameters.items():
        if pname in given:
            value = float(given[pname])
        elif pname in base_names:
            value = b2[list(base_names).index(pname)]
        else:
            g = groups[pname]
            value = g.value * math.prod(b ** float(e) for b, e in zip(b2, g.exponents, strict=True))
        out[pname] = Quantity(value, q.dimension, format_si(value, q.dimension))
    return out
