"""``build``: write the MJCF model of a system file."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from equiv_bench.errors import InputError, OutputExistsError
from equiv_bench.files import check_output_file, write_text
from equiv_bench.models import build_xml
from equiv_bench.similitude.parameters import DISCRETISATIONS
from equiv_bench.similitude.system import MAX_SEGMENTS, load_system


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("build", help="write the MJCF model of a system file")
    p.add_argument("system", type=Path, help="a system file (YAML)")
    p.add_argument("-o", "--output", type=Path, help="output .xml (default: print to stdout)")
    p.add_argument("--segments", type=int, metavar="N", help="flexible link: number of segments (default: the file's option)")
    p.add_argument("--discretisation", choices=DISCRETISATIONS, help="flexible link: modal or uniform (default: the file's option)")
    p.add_argument("--force", action="store_true", help="overwrite an existing, different file")
    p.set_defaults(func=cmd_build)


def cmd_build(args: argparse.Namespace) -> int:
    system = load_system(args.system)
    if args.segments is not None:
        if system.kind != "flexible_link" or not 1 <= args.segments <= MAX_SEGMENTS:
            raise InputError("<argument>", "--segments", args.segments, f"a whole number from 1 to {MAX_SEGMENTS}, for a flexible_link system")
        system = replace(system, options=system.options | {"segments": args.segments})
    if args.discretisation is not None:
        if system.kind != "flexible_link":
            raise InputError("<argument>", "--discretisation", args.discretisation, f"a flexible_link system ({args.system} is a {system.kind})")
        system = replace(system, options=system.options | {"discretisation": args.discretisation})
    if args.output is not None:
        check_output_file(args.output, force=True, what="model")  # before the work; overwriting is decided below
    xml = build_xml(system)
    if args.output is None:
        print(xml, end="")
        return 0
    out: Path = args.output
    if out.is_file() and not args.force:
        try:
            same = out.read_text() == xml
        except (OSError, UnicodeDecodeError):
            same = False
        if not same:
            raise OutputExistsError(f"{out} exists and differs from the model of {args.system}; pass --force to overwrite it")
    write_text(out, xml)
    print(f"wrote {out}")
    return 0
