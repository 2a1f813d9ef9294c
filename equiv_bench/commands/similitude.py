"""``pi-groups``, ``design`` and ``audit``: the similitude core on the command line."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from equiv_bench.errors import InputError
from equiv_bench.output.tables import format_table, print_json
from equiv_bench.similitude.design import Design, load_design
from equiv_bench.similitude.pi_groups import pi_groups, system_base
from equiv_bench.similitude.scaling import NAMED_DIMENSIONS, audit_controllers
from equiv_bench.similitude.system import System, load_system
from equiv_bench.similitude.units import Quantity, display_si, format_si, parse_quantity


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pi-groups", help="print the pi groups of a system file")
    p.add_argument("system", type=Path, help="a system file (YAML)")
    p.add_argument("--base", help="comma-separated base variables (default: the file's, or the paper's)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_pi_groups)

    p = sub.add_parser("design", help="design the equivalent system from a design file")
    p.add_argument("design", type=Path, help="a design file (YAML): a system, the fixed parameters of the other")
    p.add_argument("--write", nargs="?", const="", metavar="PATH", help="write system 2 as a system file (default: the design's output)")
    p.add_argument("-o", "--output", type=Path, metavar="PATH", help="write system 2 as a system file at PATH (as --write PATH)")
    p.add_argument("--force", action="store_true", help="overwrite an existing system file")
    p.add_argument(
        "--factor",
        action="append",
        default=[],
        metavar="UNIT",
        help="also print the scale factor of a quantity with this unit, e.g. 'N*m*s'",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--experiment", type=Path, help="a design with choose/bounds/scales: the experiment whose deviation the design minimises")
    p.add_argument("--results", type=Path, default=Path("results"), help="results root for a design space's search (default: ./results)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=cmd_design)

    p = sub.add_parser("audit", help="check two systems' published controller gains against the scaling law (Eq. 27)")
    p.add_argument("system1", type=Path, help="a system file with its controller gains")
    p.add_argument("system2", type=Path, help="the other system file with its controller gains")
    p.add_argument(
        "--rtol",
        type=float,
        default=1e-2,
        help="relative error above which a gain breaks equivalence (default 1%%: printed values are rounded)",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_audit)


def _base_arg(system: System, text: str | None) -> tuple[str, ...]:
    return tuple(b.strip() for b in text.split(",")) if text else system.base


def pi_table(system: System, base: tuple[str, ...] | None = None) -> dict:
    b = system_base(system, base)
    return {
        "system": system.name,
        "kind": system.kind,
        "base": {n: format_si(v, d) for n, v, d in zip(b.names, b.values, b.dimensions, strict=True)},
        "groups": [g.to_dict() for g in pi_groups(system, b.names)],
    }


def cmd_pi_groups(args: argparse.Namespace) -> int:
    system = load_system(args.system)
    try:
        table = pi_table(system, _base_arg(system, args.base))
    except InputError as exc:
        if args.base and exc.key == "base":  # the option's base, not the file's `base` key
            raise InputError(exc.file, "--base", args.base, exc.expected) from None
        raise
    if args.json:
        print_json(table)
        return 0
    print(f"{system.name} ({system.kind}); base: " + ", ".join(f"{k} = {v}" for k, v in table["base"].items()))
    print(format_table(["group", "form", "value"], [(g["name"], g["form"], g["value"]) for g in table["groups"]]))
    return 0


def design_dict(design: Design, extra: dict[str, str]) -> dict:
    s1, s2 = design.system1, design.system2
    scales = design.scales.to_dict()
    for unit in extra:
        try:
            q = parse_quantity(f"1 {unit}", file="<argument>", key="--factor")  # a unit alone, e.g. N*m*s
        except InputError as exc:
            raise InputError("<argument>", "--factor", unit, exc.expected) from None
        f = design.scales.factor(q.dimension)
        scales["system2_over_system1"][unit] = f  # type: ignore[index]
        scales["system1_over_system2"][unit] = 1 / f  # type: ignore[index]
    return {
        "system1": s1.to_dict(),
        "system2": s2.to_dict(),
        "fixed": {k: q.text for k, q in design.fixed.items()},
        "scales": scales,
        "pi_groups": pi_table(s1)["groups"],
    }


def cmd_design(args: argparse.Namespace) -> int:
    if args.output is not None:
        if args.write:
            raise InputError("<argument>", "--output", str(args.output), "either --output PATH or --write PATH, not both")
        args.write = str(args.output)
    from equiv_bench.similitude.design import is_space_file

    if is_space_file(args.design):
        from equiv_bench.commands.distortion import cmd_design_space

        return cmd_design_space(args)
    if args.experiment is not None:
        raise InputError(args.design, "choose", None, "catalogues, bounds or scales in the design file (--experiment searches a design space)")
    design = load_design(args.design)
    data = design_dict(design, dict.fromkeys(args.factor))
    from equiv_bench.commands.arguments import write_target

    target = write_target(args, design.output)
    if args.json:
        print_json(data)
    else:
        s1, s2 = design.system1, design.system2
        print(f"system 1: {s1.name}    system 2: {s2.name}    fixed: " + ", ".join(f"{k} = {v}" for k, v in data["fixed"].items()))

        def show(q: Quantity) -> str:
            return display_si(q.value, q.dimension)

        rows = [(k, show(s1.parameters[k]), show(q)) for k, q in s2.parameters.items()]
        if s1.controller and s2.controller:
            rows += [
                (f"{g} (system 1's gains, Eq. 27)", ", ".join(show(q) for q in s1.controller.gains[g]), ", ".join(show(q) for q in qs))
                for g, qs in s2.controller.gains.items()
            ]
        print(format_table(["parameter", s1.name, s2.name], rows))
        print("(6 significant digits in SI; --json and --write keep full precision)")
        print()
        sc = data["scales"]
        print(
            format_table(
                ["scale factor", "system2/system1", "system1/system2"],
                [(k, sc["system2_over_system1"][k], sc["system1_over_system2"][k]) for k in [*NAMED_DIMENSIONS, *args.factor]],
            )
        )
    if target is not None:
        design.system2.write(target)
        print(f"wrote {target}")
    return 0


def cmd_audit(args: argparse.Namespace) -> int:
    if not 0 < args.rtol < math.inf:
        raise InputError("<argument>", "--rtol", args.rtol, "a finite relative tolerance > 0")
    s1, s2 = load_system(args.system1), load_system(args.system2)
    rows = audit_controllers(s1, s2)
    broken = [r for r in rows if r.relative_error > args.rtol]
    if args.json:
        print_json({"rtol": args.rtol, "gains": [r.to_dict() | {"breaks_equivalence": r.relative_error > args.rtol} for r in rows]})
    else:
        print(f"{s1.name} -> {s2.name}: published gains against the scaling law (Eq. 27), rtol {args.rtol:g}")
        print(
            format_table(
                ["gain", "joint", s1.name, s2.name, "required", "Pi (1)", "Pi (2)", "rel. error", "verdict"],
                [
                    (
                        r.gain,
                        r.joint,
                        r.value1,
                        r.value2,
                        r.required2,
                        r.pi1,
                        r.pi2,
                        r.relative_error,
                        "BREAKS" if r.relative_error > args.rtol else "ok",
                    )
                    for r in rows
                ],
            )
        )
        print(f"{len(broken)} of {len(rows)} gains break equivalence")
    return 1 if broken else 0
