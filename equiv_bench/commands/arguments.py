"""Argument types shared by the subcommands: checked by argparse, one line on a bad value."""

from __future__ import annotations

import argparse


def seed(text: str) -> int:
    """A random seed: a whole number >= 0 (numpy's generators take no negative seed)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0 (a random seed), got {text!r}")
    return value
