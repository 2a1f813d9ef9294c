"""Random hostile input (issue 13): system and experiment files mutated from the shipped ones.

Whatever hypothesis makes of them (a key deleted, renamed or written twice, a value replaced by
a string, a number of any size or sign, a unit of another dimension, a list, a mapping, null),
the command line answers with exit 0 or 2, at most one line on stderr, no traceback, and leaves
nothing half-written under the results folder.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import EXPERIMENTS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from equiv_bench.cli import main

SYSTEM_FILES = sorted((EXPERIMENTS / "systems").glob("*.yaml"))
EXPERIMENT_FILES = sorted(p for p in EXPERIMENTS.glob("*.yaml") if "model:" not in p.read_text())  # the MJCF systems: tests/test_arm_mjcf.py, test_arm7.py, test_contact.py

VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["60 kg", "-1 kg", "0 kg", "1e300 m", "3 m/s^2", "9**9**9 kg", "pi/2", "90 deg", "1 N*m", "kgg", "", "1e-40 s", "2 s", "1/s"]),
    st.text(max_size=20),
    st.lists(st.sampled_from([0, 1, "1 kg", "x"]), max_size=4),
    st.dictionaries(st.sampled_from(["tau", "a", "file", "system1"]), st.sampled_from([1, "x", "1 s"]), max_size=2),
)


def paths(tree: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path of a nested mapping/list."""
    out = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out.append((*prefix, k))
            out += paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out.append((*prefix, i))
            out += paths(v, (*prefix, i))
    return out


def mutate(data: dict[str, Any], draw: Any) -> tuple[dict[str, Any], str | None]:
    """Up to two random edits; returns the data and, for a duplicated key, the line to add."""
    extra = None
    for _ in range(draw(st.integers(min_value=0, max_value=2))):
        where = paths(data)
        if not where:
            break
        path = draw(st.sampled_from(where))
        *head, last = path
        parent = data
        for k in head:
            parent = parent[k]
        op = draw(st.sampled_from(["delete", "replace", "rename", "duplicate"]))
        if op == "delete" and isinstance(parent, dict):
            del parent[last]
        elif op == "rename" and isinstance(parent, dict) and isinstance(last, str) and last:
            i = draw(st.integers(min_value=0, max_value=len(last) - 1))
            parent[last[:i] + last[i + 1 :] or "x"] = parent.pop(last)
        elif op == "duplicate" and not head and isinstance(last, str):
            extra = f"{last}: {draw(st.sampled_from(['1', 'x', '60 kg']))}\n"
        else:
            parent[last] = draw(VALUES)
    return data, extra


def dump(data: dict[str, Any], extra: str | None) -> str:
    try:
        text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    except yaml.YAMLError:
        text = "not: [valid"
    return text + (extra or "")


def check_cli(capsys: pytest.CaptureFixture[str], results: Path, *argv: object) -> None:
    before = {p for p in results.rglob("*")} if results.exists() else set()
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    assert rc in (0, 2), (rc, out.err)
    assert out.err.count("\n") <= 1 and "Traceback" not in out.err, out.err
    if results.exists():
        new = {p for p in results.rglob("*")} - before
        assert not [p for p in new if ".partial" in p.name], new
        if rc == 2:
            assert not [p for p in new if p.name == "report.json"], new


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_system_files(tmp_path: Path, capsys: pytest.CaptureFixture[str], data: st.DataObject) -> None:
    source = data.draw(st.sampled_from(SYSTEM_FILES))
    mutated, extra = mutate(yaml.safe_load(source.read_text()), data.draw)
    path = tmp_path / "system.yaml"
    path.write_text(dump(mutated, extra))
    check_cli(capsys, tmp_path / "results", "pi-groups", path)
    check_cli(capsys, tmp_path / "results", "build", path, "-o", tmp_path / "model.xml", "--force")


def shortened(source: Path) -> dict[str, Any]:
    """A shipped experiment with absolute paths and a short duration (a tenth of a unit of tau)."""
    data = yaml.safe_load(source.read_text())
    for label in ("system1", "system2"):
        ref = data[label] if isinstance(data[label], dict) else {"file": data[label]}
        for key in ("file", "design"):
            if key in ref:
                ref[key] = str(EXPERIMENTS / ref[key])
        data[label] = ref
    data["duration"] = {"tau": 0.1}
    data.pop("tolerances", None)
    return data


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_mutated_experiment_files(tmp_path: Path, capsys: pytest.CaptureFixture[str], data: st.DataObject) -> None:
    source = data.draw(st.sampled_from(EXPERIMENT_FILES))
    mutated, extra = mutate(shortened(source), data.draw)
    duration = mutated.get("duration")
    if isinstance(duration, dict) and isinstance(duration.get("tau"), (int, float)) and math.isfinite(duration["tau"]):
        duration["tau"] = min(abs(duration["tau"]), 0.5)  # a mutation may make it long, not slow the suite
    path = tmp_path / "experiment.yaml"
    path.write_text(dump(mutated, extra))
    check_cli(capsys, tmp_path / "results", "run", path, "--results", tmp_path / "results")
