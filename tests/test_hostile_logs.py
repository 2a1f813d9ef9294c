"""Random hostile logs (issue 21): whatever a log CSV holds, identify succeeds or says one line.

hypothesis edits a short real log (a make-log of the paper's Earth arm): columns dropped, renamed
or given other units, cells made empty, NaN, text or huge, rows repeated, shuffled or cut, time
stamps scaled, a BOM, CRLF or another separator. ``identify`` must exit 0 or 2 with at most one
stderr line and no traceback (a bug's exception escapes the CLI and fails the test), and write
nothing but a complete result folder. ``--max-seconds`` bounds each fit.
"""

from __future__ import annotations

import contextlib
import functools
import io
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml
from conftest import EXPERIMENTS
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from equiv_bench.cli import main

EARTH = EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"
CELLS = st.sampled_from(["", "nan", "inf", "-inf", "x", "1e308", "-1e308", "0", "1,5", "0x10", " 2 ", "1e-320"])
UNITS = st.sampled_from(["[rad]", "[deg]", "[s]", "[ms]", "[N*m]", "[kg]", "[m/s]", "", "[]", "[rad/s]", "[mN*m]", "[1/s]"])


@functools.cache
def base_log() -> list[str]:
    """A short log (1 s: two windows) of the paper's Earth arm as built, by make-log (once per session)."""
    folder = Path(tempfile.mkdtemp(prefix="equiv-bench-base-log-"))
    data = yaml.safe_load((EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml").read_text())
    data |= {"system": str(EARTH), "duration": "1 s"}
    (folder / "r.yaml").write_text(yaml.safe_dump(data))
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["make-log", str(folder / "r.yaml"), "-o", str(folder / "log.csv")]) == 0
    lines = (folder / "log.csv").read_text().splitlines()
    shutil.rmtree(folder)
    return lines


EDITS = st.tuples(
    st.sampled_from(["drop", "rename", "unit", "cell", "repeat", "shuffle", "cut", "scale_t", "swap"]),
    st.integers(0, 10**6),  # which row or column (taken modulo their count)
    st.integers(0, 10**6),
    st.one_of(CELLS, UNITS, st.sampled_from(["q3", "t", "tau", "q1", "Q1", "time", "", "qd9"]), st.sampled_from([1e-6, 1e-3, 1e3, -1.0, 0.0])),
)
FORMS = st.tuples(st.sampled_from([",", ",", ";", "\t"]), st.booleans(), st.booleans())  # separator, CRLF, BOM


def edited(lines: list[str], edits: list[tuple[str, int, int, object]], form: tuple[str, bool, bool]) -> str:
    """The log after ``edits`` (each an operation, two indices and a value), written with ``form``."""
    comments = [ln for ln in lines if ln.startswith("#")]
    header = lines[len(comments)].split(",")
    rows = [ln.split(",") for ln in lines[len(comments) + 1 :]]
    for op, a, b, value in edits:
        k, i = a % len(header), (b % len(rows)) if rows else 0
        if op == "drop" and len(header) > 1:
            header.pop(k)
            rows = [r[:k] + r[k + 1 :] for r in rows]
        elif op == "rename" and isinstance(value, str) and "[" not in value:
            header[k] = value + " " + header[k].partition(" ")[2]
        elif op == "unit" and isinstance(value, str) and (value.startswith("[") or value == ""):
            header[k] = header[k].partition(" ")[0] + " " + value
        elif op == "cell" and rows and isinstance(value, str) and k < len(rows[i]):
            rows[i][k] = value
        elif op == "repeat" and rows:
            rows[i:i] = [rows[i]] * (1 + a % 5)
        elif op == "shuffle" and len(rows) > 2:
            i = min(i, len(rows) - 2)
            rows[i], rows[i + 1] = rows[i + 1], rows[i]
        elif op == "cut":
            rows = rows[: b % (len(rows) + 1)]
        elif op == "scale_t" and isinstance(value, float):
            rows = [[repr(float(r[0]) * value) if r and r[0] else "", *r[1:]] for r in rows]
        elif op == "swap" and len(header) > 2:
            header[1], header[2] = header[2], header[1]
    sep, crlf, bom = form
    text = "\n".join([*comments, sep.join(header), *(sep.join(r) for r in rows)]) + "\n"
    return ("\ufeff" if bom else "") + (text.replace("\n", "\r\n") if crlf else text)


# No shrinking in the suite (a failing case is printed as drawn; shrinking one took minutes): CI time stays bounded.
@settings(max_examples=20, deadline=None, derandomize=True, phases=[Phase.explicit, Phase.generate],
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])  # fmt: skip
@given(edits=st.lists(EDITS, max_size=3), form=FORMS)
def test_identify_of_any_log_succeeds_or_says_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], edits: list, form: tuple) -> None:
    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    log = folder / "log.csv"
    log.write_text(edited(base_log(), edits, form), newline="")
    rc = main(["identify", str(EARTH), str(log), "--results", str(folder / "r"), "--no-progress", "--max-seconds", "20", "--json"])
    err = capsys.readouterr().err
    assert rc in (0, 2), (rc, err)
    assert "Traceback" not in err and err.count("\n") <= 1, err
    written = list((folder / "r").rglob("identification.json")) if (folder / "r").exists() else []
    assert (rc == 0) == bool(written), (rc, err, written)
    assert not [p for p in folder.rglob("*") if ".partial" in p.name]


def test_the_unedited_log_identifies(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The positive control: the property's base log is identified (so its success path is exercised)."""
    log = tmp_path / "log.csv"
    log.write_text("\n".join(base_log()) + "\n")
    rc = main(["identify", str(EARTH), str(log), "--results", str(tmp_path / "r"), "--no-progress", "--json"])
    assert rc == 0, capsys.readouterr().err
    assert list((tmp_path / "r").rglob("identification.json"))
