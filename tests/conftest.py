"""Shared fixtures: the paper's systems and designs, loaded once per session."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from equiv_bench.similitude.design import Design, load_design
from equiv_bench.similitude.system import System, load_system

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"
MODELS = ROOT / "models"
#: The lock the setup installs (``EQUIV_BENCH_LOCK`` names another: scripts/update_lock.sh tests a new one).
LOCK = Path(os.environ.get("EQUIV_BENCH_LOCK", ROOT / "requirements.lock"))


@pytest.fixture(scope="session")
def moon_arm() -> System:
    return load_system(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml")


@pytest.fixture(scope="session")
def arm_design() -> Design:
    return load_design(EXPERIMENTS / "designs" / "rigid_arm_earth.yaml")


@pytest.fixture(scope="session")
def link_design() -> Design:
    return load_design(EXPERIMENTS / "designs" / "flexible_link_moon.yaml")


def absolute_sides(data: dict) -> dict:
    """An experiment's YAML with its system references made absolute (a copy written elsewhere still finds them)."""
    for label in ("system1", "system2"):
        side = data[label]
        if isinstance(side, str):
            data[label] = str(EXPERIMENTS / side)
        else:
            data[label] = side | {k: str((EXPERIMENTS / side[k]).resolve()) for k in ("design", "model") if k in side}
    return data


def cli_stdout(argv: list[str]) -> tuple[int, str]:
    """``equiv-bench ARGV`` in this process: its exit status and what it printed on stdout."""
    import contextlib
    import io

    from equiv_bench.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = main(argv)
    return rc, out.getvalue()
