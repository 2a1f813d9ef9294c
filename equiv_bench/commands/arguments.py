"""Argument types shared by the subcommands: checked by argparse, one line on a bad value; and the checks of
output arguments several subcommands share."""

from __future__ import annotations

import argparse
from pathlib import Path


def seed(text: str) -> int:
    """A random seed: a whole number >= 0 (numpy's generators take no negative seed)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0 (a random seed), got {text!r}")
    return value


def write_target(args: argparse.Namespace, output: Path | None) -> Path | None:
    """Where ``design --write`` writes the system file (its path, else the design file's ``output:``), checked
    before any work; ``None`` without ``--write``."""
    from equiv_bench.errors import InputError
    from equiv_bench.files import check_output_file

    if args.write is None:
        return None
    target = Path(args.write) if args.write else output
    if target is None:
        raise InputError(args.design, "output", None, "an output path in the design file, or --write PATH")
    check_output_file(target, force=args.force, what="system file")
    return target
