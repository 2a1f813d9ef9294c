"""Bounded work everywhere: what would run without end, recurse or hang is one line before the work;
and MuJoCo's own words when a model does not compile.

Each case ran without end, printed a 3,000-line RecursionError or hid MuJoCo's reason before."""

from __future__ import annotations

import re
import shutil
import time
from pathlib import Path

import pytest
import yaml
from conftest import EXPERIMENTS, ROOT

from equiv_bench.cli import main

RECIPE = EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml"
EARTH = EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"


def one_line(capsys: pytest.CaptureFixture[str], *argv: object, within: float = 10.0) -> str:
    start = time.monotonic()
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, (rc, err)
    assert time.monotonic() - start < within, f"took {time.monotonic() - start:.1f} s"
    return err


# ------------------------------------------------------------------ nesting
@pytest.mark.parametrize("text", ["[" * 100_000, "{a: " * 50_000, "a:\n" + "".join(" " * i + "b:\n" for i in range(1, 1000))])
@pytest.mark.parametrize("command", ["pi-groups", "run", "make-log", "design"])
def test_yaml_nested_deeper_than_the_limit_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, text: str) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text(text)
    err = one_line(capsys, command, path)
    assert "nested over 50 deep" in err and "deep.yaml" in err


def test_the_shipped_files_are_well_within_the_nesting_limit() -> None:
    from equiv_bench.similitude.yamlfile import MAX_DEPTH

    def depth(x: object) -> int:
        if isinstance(x, dict):
            return 1 + max((depth(v) for v in x.values()), default=0)
        if isinstance(x, list):
            return 1 + max((depth(v) for v in x), default=0)
        return 0

    deepest = max(depth(yaml.safe_load(p.read_text())) for p in EXPERIMENTS.rglob("*.yaml"))
    assert deepest * 5 <= MAX_DEPTH, deepest


# ------------------------------------------------------------------ make-log
def _recipe(tmp_path: Path, **changes: object) -> Path:
    data = yaml.safe_load(RECIPE.read_text()) | {"system": str(EARTH)} | changes
    path = tmp_path / "r.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"duration": "1e9 s"}, "max_steps"),
        ({"controller_period": "1 ns"}, "at least the physics step"),
        ({"sensors": {"q": {"rate": "1 GHz", "noise": 0, "resolution": 0}}}, "at most"),
    ],
)
def test_make_log_that_would_run_without_end_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], changes: dict, words: str) -> None:
    err = one_line(capsys, "make-log", _recipe(tmp_path, **changes), "-o", tmp_path / "log.csv")
    assert words in err and not (tmp_path / "log.csv").exists()


# ------------------------------------------------------------------ allocate
def test_allocate_to_a_budget_below_the_nominal_deviation_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--budget 1e-30 ran without end and printed nothing: no width can beat the nominal pair's rounding."""
    err = one_line(capsys, "allocate", EXPERIMENTS / "rigid_arm_pd_tolerances.yaml", "--budget", "1e-30", "--results", tmp_path, "--no-progress", within=60)
    assert "--budget" in err and "nominal pair's own deviation" in err and not any(tmp_path.iterdir())


# ------------------------------------------------------------------ identify
@pytest.fixture(scope="module")
def short_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("log")
    assert main(["make-log", str(_recipe(folder, duration="2 s")), "-o", str(folder / "log.csv")]) == 0
    return folder / "log.csv"


def test_identify_past_its_wall_time_budget_is_one_line(short_log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    err = one_line(capsys, "identify", EARTH, short_log, "--results", tmp_path, "--no-progress", "--max-seconds", "0.5", within=60)
    assert "--max-seconds" in err and not list(tmp_path.rglob("identification.json"))


def test_identify_under_a_name_that_cannot_be_a_folder_fails_before_the_fit(
    short_log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A design named 'earth/arm' was refused only when the result was written, after the fit (~40 s)."""
    system = tmp_path / "s.yaml"
    system.write_text(EARTH.read_text().replace("name: earth_arm", "name: earth/arm"))
    assert "earth/arm" in system.read_text()
    monkeypatch.setattr("equiv_bench.identify.identify.identify", lambda *a, **k: pytest.fail("the fit started"))
    capsys.readouterr()
    err = one_line(capsys, "identify", system, short_log, "--results", tmp_path / "r", "--no-progress")
    assert "earth/arm" in err


# ------------------------------------------------------------------ MuJoCo's own compile error
@pytest.fixture
def servo_on_no_joint(tmp_path: Path) -> Path:
    """arm6 with its first servo on a joint that does not exist (and no keyframe, whose ctrl size would be blamed first)."""
    text = (ROOT / "models" / "arm6.xml").read_text().replace('joint="shoulder_pan" class="large"', 'joint="no_such_joint" class="large"', 1)
    text = re.sub(r"<keyframe>.*?</keyframe>", "", text, flags=re.S)
    path = tmp_path / "bad.xml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("command", ["run", "scale", "check-scaled"])
def test_a_model_that_does_not_compile_shows_mujocos_reason(tmp_path: Path, capsys: pytest.CaptureFixture[str], servo_on_no_joint: Path, command: str) -> None:
    """A servo on a missing joint got the message for a model without actuators (a copied MjSpec drops it)."""
    if command == "run":
        data = yaml.safe_load((EXPERIMENTS / "arm6_servo.yaml").read_text()) | {"system1": {"model": str(servo_on_no_joint)}}
        (tmp_path / "e.yaml").write_text(yaml.safe_dump(data))
        argv: list[object] = ["run", tmp_path / "e.yaml", "--results", tmp_path / "r"]
    elif command == "scale":
        argv = ["scale", servo_on_no_joint, "-o", tmp_path / "s.xml", "--length", "2", "--mass", "8", "--time", "1"]
    else:
        shutil.copy(servo_on_no_joint, tmp_path / "other.xml")
        argv = ["check-scaled", servo_on_no_joint, tmp_path / "other.xml"]
    err = one_line(capsys, *argv)
    assert "unknown transmission target 'no_such_joint'" in err and "bad.xml" in err
