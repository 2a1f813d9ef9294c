"""Prototype logs: CSV with units in the headers, other rates in blank cells, a run's own output; every bad log one error line, exit 2."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS

from equiv_bench.cli import main
from equiv_bench.errors import InputError
from equiv_bench.identify.logs import Channel, Log, read_log, write_log

EARTH = EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"
HEADER = "t [s],q1 [rad],q2 [rad],tau1 [N*m],tau2 [N*m]"
GOOD = [HEADER, "0.000,0.10,0.20,1.0,2.0", "0.001,,,1.1,2.1", "0.002,0.11,0.21,1.2,2.2", "0.003,,,1.3,2.3", "0.004,0.12,0.22,1.4,2.4"]


def _write(tmp_path: Path, lines: list[str], name: str = "log.csv") -> Path:
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


def test_rates_units_and_blank_cells(tmp_path: Path) -> None:
    """Angles every 2 ms, torques every 1 ms in one file; degrees, ms and rpm converted to SI."""
    log = read_log(_write(tmp_path, GOOD), 2)
    np.testing.assert_array_equal(log.q.t, [0.0, 0.002, 0.004])
    np.testing.assert_array_equal(log.tau.t, [0.0, 0.001, 0.002, 0.003, 0.004])
    assert log.q.period == pytest.approx(0.002) and log.tau.period == pytest.approx(0.001)
    other = ["# a comment", "t [ms],q1 [deg],q2 [deg],qd1 [rpm],qd2 [rpm],tau1 [N*m],tau2 [N*m]", "0,90,-90,60,0,1,2", "5,45,0,30,0,1,2"]
    log = read_log(_write(tmp_path, other, "deg.csv"))
    np.testing.assert_allclose(log.q.t, [0.0, 0.005])
    np.testing.assert_allclose(log.q.values[0], [math.pi / 2, -math.pi / 2])
    np.testing.assert_allclose(log.qd.values[0], [2 * math.pi, 0.0])  # type: ignore[union-attr]
    assert log.comments == ("a comment",)


def test_write_then_read_is_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    tq, tu = np.sort(rng.uniform(0, 1, 50)), np.sort(rng.uniform(0, 1, 120))
    log = Log("x", Channel(tq, rng.normal(size=(50, 2))), Channel(tu, rng.normal(size=(120, 2))), Channel(tq, rng.normal(size=(50, 2))))
    back = read_log(write_log(tmp_path / "w.csv", log, ("made here",)), 2)
    for a, b in ((log.q, back.q), (log.tau, back.tau), (log.qd, back.qd)):
        np.testing.assert_array_equal(a.t, b.t)  # type: ignore[union-attr]
        np.testing.assert_array_equal(a.values, b.values)  # type: ignore[union-attr]


def _replace(line: int, text: str) -> list[str]:
    lines = list(GOOD)
    lines[line] = text
    return lines


#: (lines, what the one error line must name)
BAD_LOGS = {
    "missing column": ([HEADER.replace(",tau2 [N*m]", "")] + [row.rsplit(",", 1)[0] for row in GOOD[1:]], ["column tau2", "tau2 [N*m]"]),
    "non-monotonic time": (_replace(3, "0.0005,0.11,0.21,1.2,2.2"), ["column t, line 4", "times must increase"]),
    "NaN": (_replace(3, "0.002,nan,0.21,1.2,2.2"), ["column q1, line 4", "finite number"]),
    "wrong dimension": (_replace(0, HEADER.replace("q2 [rad]", "q2 [m]")), ["column q2", "angle unit", "L"]),
    "torque in newtons": (_replace(0, HEADER.replace("tau1 [N*m]", "tau1 [N]")), ["column tau1", "torque unit"]),
    "text in a cell": (_replace(2, "0.001,,,one,2.1"), ["column tau1, line 3", "a number"]),
    "no unit": (_replace(0, HEADER.replace("q1 [rad]", "q1")), ["<header>", "unit in brackets"]),
    "ragged line": (_replace(2, "0.001,,,1.1"), ["line 3", "5 cells"]),
    "joints apart": (_replace(3, "0.002,0.11,,1.2,2.2"), ["column q2, line 4", "sampled together"]),
    "unknown column": (_replace(0, HEADER.replace("tau2", "tua2")), ["column tua2", "t, q<j>, qd<j> or tau<j>"]),
    "time missing": (_replace(2, ",,,1.1,2.1"), ["column t, line 3", "a time on every line"]),
    "three joints": (
        [HEADER + ",q3 [rad],tau3 [N*m]"] + [r + (",0.3,3" if r.split(",")[1] else ",,3") for r in GOOD[1:]],
        ["3 joint angle columns (q1, q2, q3)", "the 2 joints of the system"],
    ),
    "an extra angle only": (  # was "missing tau3": the count of joints is the problem
        [HEADER + ",q3 [rad]"] + [r + (",0.3" if r.split(",")[1] else ",") for r in GOOD[1:]],
        ["3 joint angle columns (q1, q2, q3)", "the 2 joints of the system"],
    ),
    "empty": (["# only a comment"], ["<header>"]),
    "time going back in ms": (  # the line before's time was given in s beside a cell in ms
        ["t [ms],q1 [rad],q2 [rad],tau1 [N*m],tau2 [N*m]", "0,0,0,0,0", "7.00693,0,0,0,0", "6.036737,0,0,0,0"],
        ["column t, line 4", "got '6.036737'", "(7.00693 in the column's unit)"],
    ),
}


@pytest.mark.parametrize("case", BAD_LOGS)
def test_bad_log_is_one_error_line_exit_2(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    lines, must = BAD_LOGS[case]
    log = _write(tmp_path, lines)
    assert main(["identify", str(EARTH), str(log), "--results", str(tmp_path / "res"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("equiv-bench: error: ") and str(log) in err
    for text in must:
        assert text in err, (text, err)
    assert not (tmp_path / "res" / "earth_arm").exists(), "nothing is written for a bad log"


def test_not_a_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A missing file and a folder (a run folder's logs are its system CSVs) are one line each."""
    for path, text in ((tmp_path / "nope.csv", "an existing log file"), (tmp_path, "a log file, or a run folder")):
        assert main(["identify", str(EARTH), str(path), "--results", str(tmp_path / "r"), "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and text in err, err


def test_a_run_folder_is_a_log(tmp_path: Path) -> None:
    """The testbench's own output: a run folder (system 2), or its system1/system2.csv, reads as that run's
    angles, velocities and torques, from the CSV the run wrote or from trajectories.npz."""
    assert main(["run", str(EXPERIMENTS / "rigid_arm_prototype_pd.yaml"), "--csv", "--results", str(tmp_path)]) == 0
    folder = next((tmp_path / "rigid_arm_prototype_pd").iterdir())
    data = np.load(folder / "trajectories.npz")
    from_npz, from_csv = read_log(folder, 2), read_log(folder / "system2.csv", 2)
    (folder / "system1.csv").unlink()
    moon = read_log(folder / "system1.csv", 2)  # no CSV any more: from trajectories.npz
    for log, label in ((from_npz, "system2"), (from_csv, "system2"), (moon, "system1")):
        np.testing.assert_allclose(log.q.t, data[f"{label}/t"], rtol=1e-15)
        np.testing.assert_allclose(log.q.values, data[f"{label}/q"], rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(log.qd.values, data[f"{label}/qd"], rtol=1e-12, atol=1e-12)  # type: ignore[union-attr]
        np.testing.assert_allclose(log.tau.values, data[f"{label}/u"], rtol=1e-15, atol=1e-15)
        assert log.meta["experiment"] == "rigid_arm_prototype_pd" and log.meta["side"] == label
    (folder / "report.json").unlink()
    with pytest.raises(InputError, match=r"report\.json"):
        read_log(folder / "system2.csv")


@pytest.mark.parametrize("case", ["folder is a file", "exists", "results is a file"])
def test_output_path_problems_are_one_line(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    recipe = EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml"
    log = _write(tmp_path, GOOD)
    if case == "folder is a file":
        (tmp_path / "no").write_text("x")
        argv, text = ["make-log", str(recipe), "-o", str(tmp_path / "no" / "log.csv")], "is a file, not a folder"
    elif case == "exists":
        argv, text = ["make-log", str(recipe), "-o", str(log)], "--force"
    else:
        (tmp_path / "file").write_text("x")
        argv, text = ["identify", str(EARTH), str(log), "--results", str(tmp_path / "file")], "is a file, not a folder"
    before = log.read_text()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and text in err, err
    assert log.read_text() == before, "an earlier file is never overwritten without --force"


@pytest.mark.parametrize(
    ("change", "key"),
    [({"delay": "2 m"}, "delay"), ({"seed": "one"}, "seed"), ({"sensor": {}}, "sensor"), ({"duration": None}, "duration")],
)
def test_bad_recipe_is_one_line(change: dict, key: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import yaml

    src = EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml"
    data = yaml.safe_load(src.read_text())
    data["system"] = str(EARTH)
    for k, v in change.items():
        if v is None:
            del data[k]
        else:
            data[k] = v
    recipe = tmp_path / "recipe.yaml"
    recipe.write_text(yaml.safe_dump(data))
    assert main(["make-log", str(recipe), "-o", str(tmp_path / "log.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{recipe}: {key}" in err, err
    assert not (tmp_path / "log.csv").exists()


def test_commands_refuse_what_they_cannot_use(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An MJCF design's joint that is not one of its hinges, a folder that is not identify's output, an unknown --free name: one line each, exit 2."""
    from conftest import MODELS

    log = _write(tmp_path, GOOD)
    cases = [
        (["identify", str(MODELS / "rigid_arm_earth.xml"), str(log), "--joints", "joint1,elbow"], "a named hinge joint of the model"),
        (["predict", str(EXPERIMENTS / "rigid_arm_prototype_pd.yaml"), str(log), "--identified", str(tmp_path)], "identification.json"),
        (["identify", str(EARTH), str(log), "--free", "m2,J1xx"], "planar motion reveals"),
        (["identify", str(EARTH), str(log), "--free", "m9"], "one of m1"),
    ]
    for argv, text in cases:
        assert main([*argv, "--results", str(tmp_path / "r")]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and text in err, (argv, err)


def test_make_log_writes_both_files_readable_by_others(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The log was written with its temporary file's private mode (0600), the truth beside it 0644."""
    from equiv_bench.files import FILE_MODE

    data = yaml.safe_load((EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml").read_text())
    recipe = tmp_path / "recipe.yaml"
    recipe.write_text(yaml.safe_dump(data | {"system": str(EARTH), "duration": "0.5 s"}))
    assert main(["make-log", str(recipe), "-o", str(tmp_path / "logs" / "log.csv")]) == 0
    for name in ("log.csv", "log.truth.yaml"):
        assert (tmp_path / "logs" / name).stat().st_mode & 0o777 == FILE_MODE, name
    assert sorted(p.name for p in (tmp_path / "logs").iterdir()) == ["log.csv", "log.truth.yaml"]


@pytest.mark.parametrize("timestep", ["1", "0.01"])
def test_an_identification_step_longer_than_the_logs_samples_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], timestep: str) -> None:
    """--timestep 1 was a plotly traceback; 0.01 (10 controller periods) gave fc1 0.73 +- 0.3 against a truth of 0.3."""
    data = yaml.safe_load((EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml").read_text())
    recipe = tmp_path / "recipe.yaml"
    recipe.write_text(yaml.safe_dump(data | {"system": str(EARTH), "duration": "0.5 s"}))
    assert main(["make-log", str(recipe), "-o", str(tmp_path / "log.csv")]) == 0
    capsys.readouterr()
    assert main(["identify", str(EARTH), str(tmp_path / "log.csv"), "--timestep", timestep, "--results", str(tmp_path / "r"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--timestep" in err and "fastest sample period (0.001 s)" in err, err
    assert not (tmp_path / "r").exists()
