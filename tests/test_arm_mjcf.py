"""Experiments on any MJCF arm (issue 14): the shipped six-joint arm with its position servos and
with a Python PD law, its negative control, the `scale:` transform and its bad inputs, and a
check-scaled that excites what it checks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import EXPERIMENTS, MODELS

from equiv_bench.cli import main
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import RunResult, run

ARM = MODELS / "arm6.xml"


@pytest.fixture(scope="module")
def arm6() -> dict[str, RunResult]:
    return {n: run(load_experiment(EXPERIMENTS / f"arm6_{n}.yaml")) for n in ("servo", "pd", "negative_control")}


@pytest.mark.parametrize("name", ["servo", "pd"])
def test_six_joint_arm_is_equivalent_to_rounding(arm6: dict[str, RunResult], name: str) -> None:
    """Earth arm and its MJCF transform to the Moon: every channel at rounding level, no field breaks the scale."""
    r = arm6[name]
    assert r.equivalent, r.verdict.text
    assert set(r.verdict.channels) == {"q", "qd", "torque"}
    assert all(v.relative < 1e-12 for v in r.verdict.channels.values()), r.verdict.text
    assert r.prepared.mismatches == []
    assert r.trajectories["system1"].q.shape[1] == 6
    assert r.comparison.errors["q"].scale > 0.5, "the arm must really move"


def test_servo_and_pd_use_the_actuators_they_say(arm6: dict[str, RunResult]) -> None:
    """position_servo writes the model's own servos; pd (actuators: motors) adds torque motors and runs in Python."""
    servo, pd = arm6["servo"].prepared.sides["system1"], arm6["pd"].prepared.sides["system1"]
    assert servo.model.actuation == "model" and servo.joints.actuators == (0, 1, 2, 3, 4, 5)
    assert pd.model.actuation == "motors" and pd.joints.actuators == (6, 7, 8, 9, 10, 11)
    assert arm6["pd"].trajectories["system1"].loop == "python"


def test_six_joint_negative_control_names_the_field(arm6: dict[str, RunResult]) -> None:
    """The Moon forearm 5% heavy: not equivalent, far above rounding, the forearm's mass named."""
    r = arm6["negative_control"]
    assert not r.equivalent
    assert r.comparison.relative_error("q") > 1e-6
    assert [m.label for m in r.prepared.mismatches] == ["body 'forearm' mass"]
    assert r.prepared.mismatches[0].relative == pytest.approx(0.05, rel=1e-9)
    assert "body 'forearm' mass +5.00%" in r.verdict.text


def arm_experiment(tmp_path: Path, name: str = "arm", **changes: object) -> Path:
    data = yaml.safe_load((EXPERIMENTS / "arm6_servo.yaml").read_text())
    data["system1"] = {"model": str(ARM)}
    for key, value in changes.items():
        data[key] = data[key] | value if key == "controller" else value  # a controller change keeps the rest of it
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def one_line(capsys: pytest.CaptureFixture[str], path: Path) -> str:
    rc = main(["run", str(path), "--results", str(path.parent / "results")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and err.startswith("equiv-bench: error: ") and "Traceback" not in err
    assert not (path.parent / "results").exists()
    return err


@pytest.mark.parametrize(
    ("scale", "words"),
    [
        ({"gravity": "1.62 m/s^2", "length": 2, "mass": 8, "time": 3}, ["system2.scale", "exactly three"]),
        ({"gravity": "1.62 m/s^2", "length": 2, "time": 3}, ["system2.scale", "over-determine"]),
        ({"length": 2, "mass": 8}, ["system2.scale", "exactly three"]),
        ({"gravity": "1.62 m", "length": 2, "mass": 8}, ["system2.scale.gravity", "acceleration"]),
    ],
)
def test_over_determined_or_inconsistent_scale_is_one_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], scale: dict[str, object], words: list[str]
) -> None:
    err = one_line(capsys, arm_experiment(tmp_path, system2={"scale": scale}))
    for w in words:
        assert w in err, err


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"system2": {"scale": {"gravity": "1.62 m/s^2", "length": 2, "mass": 8}, "errors": {"body.forarm.mass": 0.1}}}, ["system2.errors.body.forarm.mass", "name of a body"]),
        ({"system2": {"scale": {"gravity": "1.62 m/s^2", "length": 2, "mass": 8}, "errors": {"forearm.mass": 0.1}}}, ["element.name.attribute"]),
        ({"system2": {"scale": {"gravity": "1.62 m/s^2", "length": 2, "mass": 8}, "errors": {"body.forearm.alt": 0.1}}}, ["body.forearm.alt", "numeric attribute", "MjsOrientation"]),
        ({"system2": {"scale": {"gravity": "1.62 m/s^2", "length": 2, "mass": 8}, "errors": {"body.forearm.pos.x": 0.1}}}, ["body.forearm.pos.x", "one attribute", "body.forearm.pos[0]"]),
        ({"controller": {"joints": ["shoulder_pan", "elbo"]}}, ["controller.joints[1]", "elbo"]),
        ({"controller": {"kind": "pd", "actuators": "model", "gains": {"Kp": "1 N*m/rad", "Kd": "1 N*m*s/rad"}}}, ["controller.actuators", "plain torque motor"]),
        ({"controller": {"kind": "sliding_mode", "joints": ["elbow"], "gains": {"lambda": "1 1/s", "K": "1 1/s^2", "Delta": "1 1/s"}}}, ["controller.joints", "every degree of freedom"]),
        ({"system2": str(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml")}, ["system2", "MJCF system too"]),
        ({"system2": {"model": str(ARM)}}, ["system2.scale", "equiv_scale"]),
    ],
)
def test_bad_mjcf_experiments_are_one_error(tmp_path: Path, capsys: pytest.CaptureFixture[str], changes: dict[str, object], words: list[str]) -> None:
    err = one_line(capsys, arm_experiment(tmp_path, **changes))
    for w in words:
        assert w in err, err


def test_position_servo_needs_a_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = yaml.safe_load((EXPERIMENTS / "rigid_arm_sliding_mode.yaml").read_text())
    data |= {"system1": str(EXPERIMENTS / "systems/rigid_arm_moon.yaml"), "system2": str(EXPERIMENTS / "systems/rigid_arm_earth.yaml")}
    data["controller"] = {"kind": "position_servo", "designed_on": "system1"}
    path = tmp_path / "servo_on_files.yaml"
    path.write_text(yaml.safe_dump(data))
    assert "position servos" in one_line(capsys, path)


def test_a_model_written_by_scale_is_system_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """system2: {model: ...} of a file written by `equiv-bench scale`: the factors come from its fields; equivalent."""
    moon = tmp_path / "arm6_moon.xml"
    assert main(["scale", str(ARM), "-o", str(moon), "--gravity", "1.62 m/s^2", "--length", "2", "--mass", "8"]) == 0
    capsys.readouterr()
    r = run(load_experiment(arm_experiment(tmp_path, system2={"model": str(moon)})))
    assert r.equivalent, r.verdict.text
    assert r.prepared.scales.length == pytest.approx(2.0, rel=1e-12)


# ------------------------------------------------------------------ check-scaled
def check(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, dict]:
    rc = main(["check-scaled", *map(str, argv), "--json"])
    return rc, json.loads(capsys.readouterr().out)


def test_check_scaled_does_not_call_unrelated_models_at_rest_equivalent(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Two unrelated models that both rest at equilibrium: excited by default, they differ; unexcited, 'not exercised'."""
    import dm_control

    suite = Path(dm_control.__file__).parent / "suite"
    acrobot_moon = tmp_path / "acrobot_scaled.xml"
    assert main(["scale", str(suite / "acrobot.xml"), "-o", str(acrobot_moon), "--gravity", "1.62 m/s^2", "--length", "0.4", "--mass", "2.5"]) == 0
    capsys.readouterr()
    rc, data = check(capsys, suite / "cartpole.xml", acrobot_moon)
    assert rc == 1 and data["verdict"] == "not equivalent" and data["max_nondimensional_deviation"] > 1
    rc, data = check(capsys, suite / "cartpole.xml", acrobot_moon, "--perturb", 0, "--zero-controls")
    assert rc == 1 and data["verdict"] == "not exercised" and data["max_nondimensional_deviation"] < 1e-8
    # positive control: the acrobot and its own transform, excited the same way
    rc, data = check(capsys, suite / "acrobot.xml", acrobot_moon, "--plot", tmp_path / "dev.png")
    assert rc == 0 and data["verdict"] == "equivalent" and (tmp_path / "dev.png").stat().st_size > 1000
    assert data["excursion"] > 1e-3 and data["amplification_of_1e-12"] > 1


def test_check_scaled_tells_sensitive_dynamics_from_a_bad_scale(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The six-joint arm scaled right but checked with a wrong gravity: the deviation is far above what its (tame)
    dynamics amplify from rounding, so the explanation says it is not a scaled copy."""
    moon = tmp_path / "arm6_moon.xml"
    assert main(["scale", str(ARM), "-o", str(moon), "--gravity", "1.62 m/s^2", "--length", "2", "--mass", "8"]) == 0
    capsys.readouterr()
    rc, good = check(capsys, ARM, moon)
    assert rc == 0 and good["verdict"] == "equivalent"
    rc, bad = check(capsys, ARM, moon, "--gravity", "1.7 m/s^2", "--length", 2, "--mass", 8)
    assert rc == 1 and bad["verdict"] == "not equivalent" and not bad["sensitive_dynamics"]
    assert "not a scaled copy" in bad["explanation"]


def test_a_mass_error_on_a_body_whose_geoms_give_its_mass_points_to_the_geom() -> None:
    """The body's own mass is 0 when its geoms give it (density): the error named 'it is 0 here'; now it names the geom to scale."""
    from types import SimpleNamespace

    import mujoco

    from equiv_bench.errors import InputError
    from equiv_bench.experiment.arms import apply_model_errors

    xml = '<mujoco><worldbody><body name="link"><joint type="hinge"/><geom name="rod" size="0.02 0.2" type="capsule" density="2700"/></body></worldbody></mujoco>'
    exp = SimpleNamespace(source="arm.yaml")
    with pytest.raises(InputError, match=r"its mass comes from its geoms \(rod\): scale a geom's density or mass instead \(e\.g\. geom\.rod\.density\)"):
        apply_model_errors(mujoco.MjSpec.from_string(xml), {"body.link.mass": 0.03}, exp, "system2")  # type: ignore[arg-type]
    spec = mujoco.MjSpec.from_string(xml)
    apply_model_errors(spec, {"geom.rod.density": 0.03}, exp, "system2")  # type: ignore[arg-type]
    assert spec.geom("rod").density == pytest.approx(2700 * 1.03)
