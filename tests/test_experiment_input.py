"""Bad experiment files: one clear line naming the file, key and what was expected; exit 2."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from conftest import EXPERIMENTS

from equiv_bench.cli import main

BASE = yaml.safe_load((EXPERIMENTS / "rigid_arm_pid.yaml").read_text())
BASE["system1"] = str(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml")
BASE["system2"] = {"design": str(EXPERIMENTS / "designs" / "rigid_arm_earth.yaml")}


def _with(path: list[str], value: object) -> dict:
    data = yaml.safe_load(yaml.safe_dump(BASE))
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


_DELETE = object()
CASES = [
    (["tolerence"], 1e-6, r"tolerence: .*expected one of the keys name, description, system1"),
    (["controller", "gain"], {"Kp": "1 N*m"}, r"controller\.gain: .*one of the keys kind, designed_on, gains, period"),
    (["controller", "kind"], "lqr", r"controller\.kind: got 'lqr'; expected one of pd, pid, sliding_mode"),
    (["controller", "designed_on"], "system3", r"controller\.designed_on: got 'system3'"),
    (
        ["controller", "gains", "Kp"],
        "20000 N*m/s",
        r"controller\.gains\.Kp: got '20000 N\*m/s'; expected a value of dimension M L\^2 T\^-2",
    ),
    (["controller", "gains", "Kq"], "1 N*m", r"controller\.gains\.Kq: .*expected a gain of pid: Kp, Ki, Kd, tau_max"),
    (["controller", "gains", "Ki"], _DELETE, r"controller\.gains\.Ki: got None; expected the gain Ki of pid"),
    (["controller", "period"], {"tau": 0.0105}, r"controller\.period: .*a whole number of moon_arm's steps"),
    (["duration"], {"tau": 5, "system1": "5 s"}, r"duration: .*exactly one of tau, system1, system2"),
    (["duration"], {"system1": "5 kg"}, r"duration\.system1: got '5 kg'; expected a positive time"),
    (["reference", "setpoint", "goal"], [1.0], r"reference\.goal: .*expected 2 joint angles"),
    (["reference", "setpoint", "goal"], ["1 m", 0], r"reference\.goal\[0\]: got '1 m'; expected an angle"),
    (["system2", "errors"], {"M9": 0.1}, r"system2\.errors\.M9: .*a parameter of earth_arm"),
    (["simulation", "timestep"], {"seconds": "1 s"}, r"simulation\.timestep: .*no larger than moon_arm's stable default"),
    (["simulation", "loop"], "pyhton", r"simulation\.loop: got 'pyhton'; expected 'auto' or 'python'"),
    (["simulation", "log_between_samples"], "maybe", r"simulation\.log_between_samples: got 'maybe'; expected auto, true or false"),
    (["simulation", "log_between_samples"], 1, r"simulation\.log_between_samples: got 1; expected auto, true or false"),
    (["simulation", "log_between_sample"], True, r"simulation\.log_between_sample: .*expected one of the keys timestep, integrator"),
    (["system1"], {"file": "x.yaml", "side": "system1"}, r"system1: .*'side' only with 'design'"),
]


@pytest.mark.parametrize(("path", "value", "pattern"), CASES, ids=[".".join(c[0]) for c in CASES])
def test_bad_experiment_is_one_clear_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], path, value, pattern) -> None:
    exp = tmp_path / "bad.yaml"
    exp.write_text(yaml.safe_dump(_with(path, value)))
    rc = main(["run", str(exp), "--results", str(tmp_path / "results")])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1, err
    assert str(exp) in err
    assert re.search(pattern, err), err
    assert not (tmp_path / "results").exists() or not any((tmp_path / "results").rglob("report.json"))


def test_diverging_simulation_is_an_error_with_no_result(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A loop that blows up (huge gains, coarse hold) stops with the step used; nothing is written."""
    data = _with(["controller", "gains"], {"Kp": "1e9 N*m/rad", "Ki": "0 N*m/(rad*s)", "Kd": "0 N*m*s/rad"})
    data["controller"]["period"] = {"tau": 0.5}
    exp = tmp_path / "diverge.yaml"
    exp.write_text(yaml.safe_dump(data))
    rc = main(["run", str(exp), "--results", str(tmp_path / "results")])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1, err
    assert "diverged" in err and "timestep" in err
    assert not any((tmp_path / "results").rglob("*")) if (tmp_path / "results").exists() else True


def test_misspelt_key_is_reported_not_the_missing_one(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """'durration' is named as unknown (with the allowed keys), not 'duration' as missing."""
    data = _with(["duration"], _DELETE)
    data["durration"] = {"tau": 5}
    exp = tmp_path / "typo.yaml"
    exp.write_text(yaml.safe_dump(data))
    assert main(["run", str(exp)]) == 2
    err = capsys.readouterr().err.strip()
    assert re.search(r"durration: got \{'tau': 5\}; expected one of the keys name, .*duration", err), err


def test_misspelt_gain_is_reported_as_unknown(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = _with(["controller", "gains", "Ki"], _DELETE)
    data["controller"]["gains"]["Kii"] = "1 N*m/(rad*s)"
    exp = tmp_path / "gain.yaml"
    exp.write_text(yaml.safe_dump(data))
    assert main(["run", str(exp)]) == 2
    assert re.search(r"controller\.gains\.Kii: .*expected a gain of pid", capsys.readouterr().err)


@pytest.mark.parametrize(
    ("file", "pattern"),
    [("systems/rigid_arm_moon.yaml", "this is a system file"), ("designs/rigid_arm_earth.yaml", "this is a design file")],
)
def test_run_on_a_system_or_design_file_says_so(capsys: pytest.CaptureFixture[str], file: str, pattern: str) -> None:
    assert main(["run", str(EXPERIMENTS / file)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and pattern in err, err


@pytest.mark.parametrize("gl", ["foo", "osmesa"])
def test_unusable_mujoco_gl_is_one_line(gl: str) -> None:
    """`import mujoco` fails on a bad MUJOCO_GL; a command that needs MuJoCo says so in one line, exit 2 (osmesa: only where it is missing)."""
    import os
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "equiv_bench.cli", "run", "--help"], env=os.environ | {"MUJOCO_GL": gl}, capture_output=True, text=True
    )
    if gl == "osmesa" and proc.returncode == 0:
        pytest.skip("osmesa is installed here: nothing to report")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "MUJOCO_GL" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("args", [["--help"], ["pi-groups", str(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml")]])
def test_commands_without_mujoco_ignore_mujoco_gl(args: list[str]) -> None:
    """`--help` and `pi-groups` never import MuJoCo, so a bad MUJOCO_GL does not stop them (the negative control is the test above)."""
    import os
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "equiv_bench.cli", *args], env=os.environ | {"MUJOCO_GL": "foo"}, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout and not proc.stderr
