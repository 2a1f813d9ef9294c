"""Design of the dynamically equivalent system (Sec. VI.A, Tables 2-3; Sec. VI.B, Tables 5-6).

Given system 1 and the values of ``k`` dimensionally independent quantities ``f`` of
system 2 (``k`` = number of base variables: the paper fixes ``g, m1, J1`` for the Earth arm,
``E, rho_v, g`` for the moon link), equivalence requires ``Pi_f(2) = Pi_f(1)``, i.e.

    log f(2) - log Pi_f(1) = sum_k e_fk log b_k(2)

a ``k x k`` linear system in the base values of system 2, solvable exactly when the fixed
quantities are independent. Every parameter of system 2 is then ``Pi_p(1) prod b_k(2)^e_pk``.

A design file looks like::

    system: rigid_arm_moon.yaml      # system 1, relative to this file
    name: earth_arm                  # name of system 2
    fix: {g: 9.81 m/s^2, m1: 1.27 kg, J1xx: 0.72 kg*cm^2}
    base: [m1, k1, Omega]            # optional (default: system 1's)
    output: rigid_arm_earth.yaml     # optional: where `design --write` puts system 2
    add: {cv1: 50 kg*m^2/s}          # optional: parameters added to system 1 before designing
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

from equiv_bench.errors import InputError, article
from equiv_bench.similitude.catalogue import SPACE_KEYS, DesignSpace, is_space, parse_space
from equiv_bench.similitude.pi_groups import matrix_rank, parameters_of, pi_groups, solve_exact, system_base
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.system import ControllerGains, System, check_keys, load_system, system_from_dict
from equiv_bench.similitude.units import Quantity, format_si, parse_quantity
from equiv_bench.similitude.yamlfile import file_kind, read_yaml

DESIGN_KEYS = ("system", "name", "fix", "add", "base", "output", "description", *SPACE_KEYS)


@dataclass(frozen=True, repr=False)
class Design:
    """System 1, the designed system 2, and the scale factors from 1 to 2."""

    system1: System
    system2: System
    scales: ScaleFactors
    fixed: dict[str, Quantity]
    output: Path | None = None

    def __repr__(self) -> str:
        fixed = ", ".join(f"{k}={q.text}" for k, q in self.fixed.items())
        return f"Design({self.system1.name} -> {self.system2.name}, fixed {fixed}; {self.scales!r})"


def design_equivalent(
    system1: System,
    fixed: Mapping[str, Quantity],
    name: str,
    base: Sequence[str] | None = None,
    *,
    source: str = "<design>",
    description: str = "",
) -> Design:
    """Compute every parameter of the system equivalent to ``system1`` with ``fixed`` values."""
    b1 = system_base(system1, base)
    k = len(b1.names)
    quantities = system1.quantities()
    for fname, q in fixed.items():  # a misspelt name first: it would otherwise read as a count
        if fname not in quantities:
            raise InputError(source, f"fix.{fname}", q.text, f"a parameter of {system1.source}: {', '.join(quantities)}")
    if len(fixed) != k:
        raise InputError(source, "fix", sorted(fixed), f"exactly {k} quantities of system 2 (as many as base variables {list(b1.names)})")
    groups = {g.name: g for g in pi_groups(system1, b1.names)}
    rows, rhs = [], []
    for fname, q in fixed.items():
        dim = quantities[fname][1]
        if q.dimension != dim:
            raise InputError(source, f"fix.{fname}", q.text, f"a value of dimension {dim}, not {q.dimension}")
        if not q.value > 0:
            raise InputError(source, f"fix.{fname}", q.text, "a positive value (a fixed quantity sets a scale)")
        if fname in b1.names:
            exps = tuple(Fraction(int(n == fname)) for n in b1.names)
            pi = 1.0
        else:
            exps, pi = groups[fname].exponents, groups[fname].value
        if pi <= 0:
            raise InputError(source, f"fix.{fname}", q.text, f"a quantity that is not zero in system 1 ({fname} = 0 there)")
        rows.append(exps)
        rhs.append(math.log(q.value) - math.log(pi))
    if matrix_rank(rows) < k:
        detail = ", ".join(f"{n}: {quantities[n][1]}" for n in fixed)
        raise InputError(source, "fix", sorted(fixed), f"dimensionally independent quantities ({detail} are not)")
    # Exact inverse of the exponent matrix, column by column: log b2 = E^-1 rhs.
    log_b2 = [0.0] * k
    for f in range(k):
        unit = [Fraction(int(i == f)) for i in range(k)]
        _, col = solve_exact([[rows[i][c] for i in range(k)] for c in range(k)], unit)
        for c in range(k):
            log_b2[c] += float(col[c]) * rhs[f]  # type: ignore[index]
    b2 = [math.exp(x) for x in log_b2]

    params2 = parameters_of(system1, groups, b1.names, b2, {n: q.value for n, q in fixed.items()})
    ratios = tuple(v2 / v1 for v1, v2 in zip(b1.values, b2, strict=True))
    scales = ScaleFactors(b1.names, b1.dimensions, ratios)
    controller = None
    if system1.controller is not None:
        controller = ControllerGains(
            system1.controller.kind,
            {g: tuple(_scaled(q, scales) for q in qs) for g, qs in system1.controller.gains.items()},
        )
    system2 = System(
        kind=system1.kind,
        name=name,
        parameters=params2,
        options=dict(system1.options),
        base=b1.names,
        controller=controller,
        description=description or f"dynamically equivalent to {system1.name}, designed by equiv-bench",
        source=f"{source} (designed)",
    )
    return Design(system1, system2, scales, dict(fixed))


def _scaled(q: Quantity, scales: ScaleFactors) -> Quantity:
    value = q.value * scales.factor(q.dimension)
    return Quantity(value, q.dimension, format_si(value, q.dimension))


def _read_design(path: str | Path) -> tuple[Path, dict, System, dict[str, Quantity]]:
    """A design file read: its path, mapping, system 1 (with ``add`` and ``base``) and fixed quantities."""
    p = Path(path)
    data = read_yaml(p)
    kind = file_kind(data)
    if kind in ("system", "experiment"):
        raise InputError(p, "<file>", str(p), f"a design file (system, name, fix); this is {article(kind)} {kind} file")
    check_keys(data, DESIGN_KEYS, p)
    for key in ("system", "name", "fix"):
        if key not in data:
            raise InputError(p, key, None, f"the key '{key}' (a design needs system, name and fix)")
    system_path = p.parent / str(data["system"])
    system1 = load_system(system_path)
    add = data.get("add")
    if add is not None:
        if not isinstance(add, dict):
            raise InputError(p, "add", add, "a mapping of parameters to add to system 1, with units")
        merged = system1.to_dict()
        for k in add:
            if k in merged["parameters"]:
                raise InputError(p, f"add.{k}", add[k], f"a parameter that {system_path} does not already have")
        merged["parameters"] |= add
        system1 = system_from_dict(merged, source=f"{p} (system 1 with add)")
    fix_raw = data["fix"]
    if not isinstance(fix_raw, dict):
        raise InputError(p, "fix", fix_raw, "a mapping of system-2 quantities to values with units")
    fixed = {str(k): parse_quantity(v, file=p, key=f"fix.{k}") for k, v in fix_raw.items()}
    base = data.get("base")
    if base is not None and (not isinstance(base, list) or not all(isinstance(b, str) for b in base)):
        raise InputError(p, "base", base, "a list of parameter names, e.g. [m1, k1, Omega]")
    if base is not None:
        system1 = replace(system1, base=tuple(base))
    return p, data, system1, fixed


def is_space_file(path: str | Path) -> bool:
    """A design file with catalogues, bounds or fixed scale factors (``equiv-bench design --experiment``)."""
    data = read_yaml(Path(path))
    return isinstance(data, dict) and is_space(data)


def load_space(path: str | Path) -> DesignSpace:
    """Load a design file with ``choose``, ``bounds`` or ``scales``: the design space it states."""
    p, data, system1, fixed = _read_design(path)
    output = p.parent / str(data["output"]) if data.get("output") else None
    return parse_space(data, p, system1, fixed, str(data["name"]), str(data.get("description", "")), output)


def load_design(path: str | Path) -> Design:
    """Load a design file, load its system 1, and design system 2."""
    p, data, system1, fixed = _read_design(path)
    if is_space(data):
        raise InputError(p, "choose" if "choose" in data else "bounds" if "bounds" in data else "scales", "...",
                         "a design without catalogues here: search it with `equiv-bench design FILE --experiment EXP --write` "
                         "and name the written system file")  # fmt: skip
    base = data.get("base")
    design = design_equivalent(system1, fixed, str(data["name"]), base, source=str(p), description=str(data.get("description", "")))
    output = p.parent / str(data["output"]) if data.get("output") else None
    return replace(design, output=output)
