"""Measured joint torques (``identify --torque measured``): a seven-joint arm's log as a real logger writes it
(jittered stamps, late and stale rows, a gap, quantised torques with a bias per sensor), the truth known.

Two logs of the shipped seven-joint arm (models/arm7.xml) as built (four link masses 5-8% off; armature,
damping and friction below the model's):

- torque sensors on the link side (the rigid links' torque only): every quantity the log resolves holds
  the truth within its interval (95% together), the sensors' biases included;
- torque sensors before the bearings (damping and friction seen too), the model's armature and damping
  overstated as a public model's are: on the held-out 30% the identified model beats the nominal one on
  every joint, and explains the measured torque to within 6% overall (the issue's floor).
"""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from conftest import MODELS

from equiv_bench.cli import main
from equiv_bench.identify.measured import PHYSICAL, body_pi, physical_of

ARM7 = MODELS / "arm7.xml"
RECIPE = """
model: {model}
as_built:
  errors:
    body.link2.mass: 0.05
    body.link4.mass: 0.06
    body.link6.mass: -0.05
    body.link7.mass: 0.08
    joint.joint1.armature: -0.5
    joint.joint2.armature: -0.6
    joint.joint4.armature: -0.4
    joint.joint1.damping: -0.5
    joint.joint2.damping: -0.3
    joint.joint4.damping: -0.6
    joint.joint3.frictionloss: 0.3
motion:
  excitation:
    controller:
      kind: pd
      gains:
        Kp: [300 N*m/rad, 300 N*m/rad, 250 N*m/rad, 250 N*m/rad, 40 N*m/rad, 40 N*m/rad, 20 N*m/rad]
        Kd: [30 N*m*s/rad, 30 N*m*s/rad, 25 N*m*s/rad, 25 N*m*s/rad, 3 N*m*s/rad, 3 N*m*s/rad, 1.5 N*m*s/rad]
    center: [0, -0.5, 0, -2.0, 0, 1.6, 0.5]
    amplitude: [0.6, 0.5, 0.6, 0.5, 0.6, 0.5, 0.6]
    band: [0.15 Hz, 1.2 Hz]
    components: 5
duration: 10 s
controller_period: 1 ms
delay: 1 ms
sensors:
  q: {{rate: 1 kHz, noise: 2e-5 rad, resolution: 1e-5 rad}}
logger:
  rate: 1 kHz
  jitter: 0.3
  late: 0.01
  late_max: 8.8 ms
  stale: 0.02
  gaps: [6 s]
  gap: 120 ms
  torque: measured
  friction_seen: {seen}
  torque_noise: 0.05 N*m
  torque_resolution: 0.01 N*m
  torque_bias: [0.3 N*m, -0.5 N*m, 0.2 N*m, 0.4 N*m, -0.1 N*m, 0.05 N*m, 0.02 N*m]
substeps: 4
seed: {seed}
"""


def _identify(tmp: Path, seen: bool, seed: int) -> tuple[dict, dict]:
    """make-log then identify --json of the recipe (module-scoped: stdout captured here, not by capsys)."""
    import contextlib
    import io

    recipe = tmp / "recipe.yaml"
    recipe.write_text(RECIPE.format(model=ARM7, seen=str(seen).lower(), seed=seed))
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["make-log", str(recipe), "-o", str(tmp / "log.csv")]) == 0
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["identify", str(ARM7), str(tmp / "log.csv"), "--torque", "measured", "--validate", "0.3",
                     "--results", str(tmp / "results"), "--json", "--no-progress"])  # fmt: skip
    assert code == 0, out.getvalue()
    truth = yaml.safe_load((tmp / "log.truth.yaml").read_text())["as_built"]
    return json.loads(out.getvalue()), truth


@pytest.fixture(scope="module")
def link_side(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict]:
    return _identify(tmp_path_factory.mktemp("link"), seen=False, seed=11)


@pytest.fixture(scope="module")
def friction_seen(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict]:
    return _identify(tmp_path_factory.mktemp("seen"), seen=True, seed=5)


def _true_value(name: str, truth: dict, model: mujoco.MjModel, biases: list[float]) -> float:
    """The value a link-side torque sensor's log holds for ``name``: the as-built masses, the design's other
    inertial quantities; armature, damping and friction 0 (they act before the sensor); the sensors' biases."""
    kind, owner, what = name.split(".", 2)
    if kind == "body":
        if name in truth:
            return float(truth[name])
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, owner)
        return float(physical_of(body_pi(model, b))[PHYSICAL.index(what)])
    if what == "torque_bias":
        return biases[int(owner.removeprefix("joint")) - 1]
    return 0.0


def test_link_side_sensors_hold_the_truth_within_the_intervals(link_side: tuple[dict, dict]) -> None:
    data, truth = link_side
    model = mujoco.MjModel.from_xml_path(str(ARM7))
    biases = [0.3, -0.5, 0.2, 0.4, -0.1, 0.05, 0.02]
    resolved = [p for p in data["parameters"] if p["identified"] is not None]
    assert len(resolved) >= 40  # the base parameters a 7-joint excitation resolves
    missed = [(p["parameter"], p["identified"], _true_value(p["parameter"], truth, model, biases), p["interval"])
              for p in resolved if abs(p["identified"] - _true_value(p["parameter"], truth, model, biases)) > p["interval"]]  # fmt: skip
    assert not missed, missed
    # the negative control: the design itself is far outside what the log says (its armature and damping, which a
    # link-side sensor does not see, and the changed masses): a fit that returned the design would fail above
    design_out = [p["parameter"] for p in resolved if abs(p["design"] - _true_value(p["parameter"], truth, model, biases)) > p["interval"]
                  and abs(p["identified"] - p["design"]) > p["interval"]]  # fmt: skip
    assert len(design_out) >= 5, design_out
    # the four mass errors are among what the log resolves, or explicitly flagged as not resolved
    by_name = {p["parameter"]: p for p in data["parameters"]}
    for name in ("body.link2.mass", "body.link4.mass", "body.link6.mass", "body.link7.mass"):
        assert by_name[name]["identified"] is not None or "not resolved" in by_name[name]["note"]
    assert data["assessment"]["explained"], data["assessment"]


def test_the_logger_s_imperfections_are_reported(link_side: tuple[dict, dict]) -> None:
    data, _ = link_side
    (report,) = data["logs_as_read"]
    assert report["stale_rows_dropped"] > 50  # 2% of ~10,000 rows
    assert len(report["gaps_s"]) == 1 and report["gaps_s"][0][0] == pytest.approx(6.0, abs=0.01)
    assert report["jittered"] and report["angle_period_s"]["max"] > 5e-3  # the late rows, up to 8.8 ms
    assert report["quantisation"]


def test_sensors_that_see_friction_validate_on_held_out_data(friction_seen: tuple[dict, dict]) -> None:
    """The model's armature and damping are above the arm's (as a public model's): identification beats the
    nominal model on every joint of the held-out 30%, and reaches 6% of the measured torque overall."""
    data, _ = friction_seen
    v = data["validation"]
    assert v["fraction"] == pytest.approx(0.3)
    nominal, identified = v["relative"]["nominal"], v["relative"]["identified"]
    assert all(i < n for i, n in zip(identified, nominal, strict=True)), (nominal, identified)
    assert v["relative"]["overall"]["identified"] <= 0.06
    assert v["relative"]["overall"]["identified"] < 0.5 * v["relative"]["overall"]["nominal"]
    by_name = {p["parameter"]: p for p in data["parameters"]}
    # what the sensor sees of the joints: damping and friction near the arm's, the rotor's inertia not at all
    armature = by_name["joint.joint3.armature"]
    assert (armature["identified"] if armature["identified"] is not None else armature["estimate_near_prior"]) < 0.03  # the design says 0.12
    assert data["assessment"]["explained"], data["assessment"]


def test_a_log_sampled_too_seldom_for_the_smoothing_derivative_is_one_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rows = ["t [s]," + ",".join(f"q{j} [rad]" for j in range(1, 8)) + "," + ",".join(f"tau{j} [N*m]" for j in range(1, 8))]
    for k in range(200):  # 50 Hz
        t = 0.02 * k
        rows.append(f"{t:.3f}," + ",".join(f"{0.1 * np.sin(t + j):.6f}" for j in range(7)) + "," + ",".join("1.0" for _ in range(7)))
    log = tmp_path / "slow.csv"
    log.write_text("\n".join(rows) + "\n")
    code = main(["identify", str(ARM7), str(log), "--torque", "measured", "--results", str(tmp_path / "r"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "50 Hz" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists() or not any((tmp_path / "r").rglob("identification.json"))


def test_a_gripper_the_log_does_not_record_is_held_and_prefixed_names_match(friction_seen: tuple[dict, dict], tmp_path: Path) -> None:
    """A public model often carries a gripper whose fingers the arm's log does not record, and names its
    joints with the robot's prefix: the fingers are held at the model's qpos0 (measured torques need no more),
    the log's ``q_panda_joint1`` columns are the model's ``joint1``."""
    import contextlib
    import io

    xml = ARM7.read_text().replace(
        '<site name="flange" pos="0 0 0.107" size="0.01"/>',
        '<site name="flange" pos="0 0 0.107" size="0.01"/>\n'
        '<body name="finger" pos="0 0 0.12"><joint name="finger_joint" type="slide" axis="1 0 0" range="0 0.04"/>'
        '<geom type="box" size="0.01 0.01 0.02" mass="0.02"/></body>',
    )
    model = tmp_path / "arm7_gripper.xml"
    model.write_text(xml)
    folder = Path(friction_seen[0]["run_dir"])  # the friction-seen run's folder: its log is beside the results
    log = folder.parents[2] / "log.csv"
    lines = log.read_text().splitlines()
    header_at = next(i for i, line in enumerate(lines) if line.startswith("t ["))
    header = lines[header_at]
    for j in range(7, 0, -1):
        header = header.replace(f"q{j} [", f"q_panda_joint{j} [").replace(f"tau{j} [", f"tau_panda_joint{j} [")
    renamed = tmp_path / "prefixed.csv"
    renamed.write_text("\n".join([*lines[:header_at], header, *lines[header_at + 1 :]]) + "\n")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["identify", str(model), str(renamed), "--torque", "measured", "--results", str(tmp_path / "r"), "--json", "--no-progress"])
    assert code == 0, out.getvalue()
    data = json.loads(out.getvalue())
    assert data["validation"]["joints"] == [f"joint{j}" for j in range(1, 8)]
    overall = data["validation"]["relative"]["overall"]
    assert overall["identified"] < 0.5 * overall["nominal"]


def test_the_same_log_as_a_ros2_bag_gives_the_same_figures(friction_seen: tuple[dict, dict], tmp_path: Path) -> None:
    """The measured log written as a ROS 2 bag (effort = the torque sensors): the same validation figures and
    parameters as its CSV (to the bag's nanosecond stamps)."""
    import contextlib
    import io

    from equiv_bench.identify.bags import write_bag
    from equiv_bench.identify.logs import read_log

    data, _ = friction_seen
    log_csv = Path(data["run_dir"]).parents[2] / "log.csv"
    names = [f"joint{j}" for j in range(1, 8)]
    bag = write_bag(tmp_path / "measured_bag", read_log(log_csv, 7, names), [f"panda_{n}" for n in names], storage="sqlite3")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["identify", str(ARM7), str(bag), "--torque", "measured", "--topic", "/joint_states",
                     "--results", str(tmp_path / "r"), "--json", "--no-progress"])  # fmt: skip
    assert code == 0, out.getvalue()
    from_bag = json.loads(out.getvalue())
    # to three significant digits: the bag's whole-nanosecond stamps move the uniform resampling grid (its start and
    # median period) by under a nanosecond, which moves where the noisy samples are interpolated
    np.testing.assert_allclose(from_bag["validation"]["relative"]["identified"], data["validation"]["relative"]["identified"], rtol=3e-3)
    csv_values = {p["parameter"]: (p["identified"], p["interval"]) for p in data["parameters"] if p["identified"] is not None}
    bag_values = {p["parameter"]: p["identified"] for p in from_bag["parameters"] if p["identified"] is not None}
    assert csv_values.keys() == bag_values.keys()
    for k, (v, interval) in csv_values.items():  # the same estimate: within a twentieth of its interval (weak directions
        assert abs(bag_values[k] - v) <= 0.05 * interval, (k, bag_values[k], v, interval)  # move with the grid's sub-ns shift)


def test_a_recipe_that_gives_a_body_both_inertia_forms_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``inertia[k]`` (log-Cholesky: mass, centre of mass and inertia together) beside the same body's ``mass``: one
    would silently drop the other from the truth (it did: link4's mass error never reached the simulation)."""
    recipe = tmp_path / "both.yaml"
    text = RECIPE.format(model=ARM7, seen="false", seed=1).replace("    body.link4.mass: 0.06\n", "    body.link4.mass: 0.06\n    body.link4.inertia[3]: 0.05\n")
    recipe.write_text(text)
    code = main(["make-log", str(recipe), "-o", str(tmp_path / "log.csv")])
    err = capsys.readouterr().err
    assert code == 2 and "body.link4" in err and "not both" in err and "Traceback" not in err, err
    assert not (tmp_path / "log.csv").exists()
