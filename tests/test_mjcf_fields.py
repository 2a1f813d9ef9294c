"""Addresses of MJCF fields (issue 22): by name or by index for an element without one, a whole vector
or one component; each field's dimension from the transform's own rules; the physical limits of a
changed value; a spatial vector's change told by magnitude and direction."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS, MODELS
from test_arm_mjcf import arm_experiment, one_line

from equiv_bench.cli import main
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import prepare, run
from equiv_bench.experiment.sources import FieldMismatch, mismatch_causes
from equiv_bench.mjcf.fields import FieldError, field_dimensions, limit_violation, parse_address, read_field, write_field
from equiv_bench.similitude.units import Dimension

#: A small arm: an unnamed geom (#1), an unnamed joint (#1), a body whose geoms give its mass.
SMALL = """<mujoco><worldbody><geom name="floor" type="plane" size="1 1 0.1" contype="0" conaffinity="0"/>
<body name="upper"><joint name="shoulder" damping="0.5" armature="0.01"/><inertial pos="0 0 -0.1" mass="2" diaginertia="0.02 0.02 0.001"/>
<geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.03" contype="0" conaffinity="0"/>
<body name="fore" pos="0 0 -0.2"><joint damping="0.2"/><geom name="rod" type="capsule" size="0.02 0.1" density="2700"/></body>
</body></worldbody><actuator><motor name="m" joint="shoulder" gear="1"/></actuator></mujoco>"""


def spec() -> mujoco.MjSpec:
    return mujoco.MjSpec.from_string(SMALL)


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("body.upper.mass", [2.0]),
        ("body.upper.ipos", [0.0, 0.0, -0.1]),
        ("body.upper.ipos[2]", [-0.1]),
        ("geom.#1.size[0]", [0.03]),
        ("joint.#1.damping", [0.2, 0.0, 0.0]),
        ("joint.shoulder.armature", [0.01]),
        ("actuator.m.gear[0]", [1.0]),
    ],
)
def test_an_address_reads_what_the_file_sets(text: str, value: list[float]) -> None:
    assert read_field(spec(), parse_address(text)).tolist() == value


def test_an_element_without_a_name_is_addressed_the_way_messages_show_it() -> None:
    """``geom #1`` in a message is ``geom.#1`` in an address; the index is the compiled id."""
    s = spec()
    write_field(s, parse_address("geom.#1.size[0]"), 0.04)
    m = s.compile()
    assert m.geom_size[1, 0] == 0.04 and mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, 1) is None
    assert parse_address("geom.#1.size[0]").label == "geom #1 size[0]"
    assert parse_address("body.fore.ipos[2]").label == "body 'fore' ipos[2]"


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("body.uper.mass", "the name of a body of the model (world, upper, fore)"),
        ("geom.1.size", "geom #1 has no name: address it as geom.#1.size"),
        ("geom.#9.size", "an index of a geom of the model: #0 to #2"),
        ("geom.#0.size", "geom #0 is named 'floor' (geom.floor.size)"),
        ("body.upper.mass[0]", "without a component (mass is a number, not a vector)"),
        ("body.upper.ipos[3]", "a component of ipos from [0] to [2]"),
        ("body.upper.ipos[x]", "a component index in brackets"),
        ("body.upper.ipos.z", "one attribute after the body's name, a component in brackets"),
        ("body.fore.mass", "its mass comes from its geoms (rod): scale a geom's density or mass"),
        ("body.upper.nonsense", "a numeric attribute of a body"),
        ("upper.mass", "a key element.name.attribute"),
        ("joint.shoulder.frictionloss", "nonzero value (it is 0 here)"),
    ],
)
def test_a_bad_address_says_what_would_do(text: str, words: str) -> None:
    with pytest.raises(FieldError) as info:
        read_field(spec(), parse_address(text))
    assert words in info.value.expected, info.value.expected


@pytest.mark.parametrize(
    ("text", "dimension"),
    [
        ("body.upper.mass", "M"),
        ("body.upper.ipos[2]", "L"),
        ("body.upper.ipos[0]", "L"),  # a component that is 0: probed at 1
        ("body.upper.inertia", "M L^2"),
        ("joint.shoulder.damping", "M L^2 T^-1"),  # [c, 0, 0]: c's dimension
        ("joint.shoulder.armature", "M L^2"),
        ("geom.rod.density", "M L^-3"),
        ("actuator.m.gear[0]", "1"),
    ],
)
def test_a_fields_dimension_is_the_transforms(text: str, dimension: str) -> None:
    """The same rules scale_spec applies: no second table (elements.py and dimensions.py)."""
    assert field_dimensions(spec(), [parse_address(text)]) == [Dimension.parse(dimension)]


def test_physical_limits_of_a_changed_value() -> None:
    mass, damping, inertia = parse_address("body.upper.mass"), parse_address("joint.shoulder.damping"), parse_address("body.upper.inertia")
    assert limit_violation(mass, np.array([2.0]), np.array([-0.1])) == "mass -0.1 <= 0"
    assert limit_violation(damping, np.array([0.5, 0, 0]), np.array([-0.01, 0, 0])) is not None
    assert limit_violation(damping, np.array([0.5, 0, 0]), np.array([0.0, 0, 0])) is None
    assert limit_violation(inertia, np.array([0.02, 0.02, 0.001]), np.array([0.02, 0.0185, 0.001])) is not None  # 0.0185 + 0.001 < 0.02
    assert limit_violation(inertia, np.array([0.02, 0.02, 0.001]), np.array([0.0205, 0.02, 0.001])) is None
    full = parse_address("body.upper.fullinertia")
    assert limit_violation(full, np.zeros(6), np.array([1.0, 1.0, 1.0, 0.9, 0.9, 0.9])) is not None  # not positive definite


def test_a_vector_field_changes_by_magnitude_and_direction() -> None:
    """-1.64 against -1.62 is a gravity 1.23% stronger, not '-1.23%'; a centre of mass lower and turned."""
    g = FieldMismatch("opt_gravity", "option", 2, -1.62, -1.64, False, (0.0, 0.0, -1.62), (0.0, 0.0, -1.64))
    assert mismatch_causes([g]) == ["gravity 1.23% stronger"]
    ipos = [FieldMismatch("body_ipos", "body 'link3'", k, a, b, False, (0.02, 0.04, -0.06), (0.02, 0.04, -0.07)) for k, a, b in [(2, -0.06, -0.07)]]
    [cause] = mismatch_causes(ipos)
    assert cause.startswith("body 'link3' ipos ") and "longer, turned" in cause and "-" not in cause.split("ipos")[1]


def test_gravity_of_a_hand_built_moon_model_reads_stronger(tmp_path: Path) -> None:
    """system 2 a hand-built model whose gravity is 1.64 m/s^2 where the scale says 1.62: the verdict reads it right."""
    moon = tmp_path / "arm6_moon.xml"
    assert main(["scale", str(MODELS / "arm6.xml"), "-o", str(moon), "--gravity", "1.62 m/s^2", "--length", "2", "--mass", "8"]) == 0
    s = mujoco.MjSpec.from_file(str(moon))
    s.option.gravity = [0.0, 0.0, -1.64]
    s.compiler.savecompiled = False
    moon.write_text(s.to_xml())
    path = arm_experiment(tmp_path, "hand_built", system2={"model": str(moon), "scale": {"gravity": "1.62 m/s^2", "length": 2, "mass": 8}},
                          duration={"system1": "0.3 s"})  # fmt: skip
    verdict = run(load_experiment(path)).verdict
    assert not verdict.equivalent
    assert "gravity 1.23% stronger" in verdict.causes and not any("-1.23%" in c for c in verdict.causes), verdict.causes


def test_errors_take_components_and_unnamed_elements(tmp_path: Path) -> None:
    """``errors:`` takes the addresses a tolerance takes: one component, an element by its index."""
    xml = tmp_path / "small.xml"
    xml.write_text(SMALL)
    data = {
        "name": "small", "system1": {"model": str(xml)},
        "system2": {"scale": {"gravity": "1.62 m/s^2", "length": 2, "mass": 8}, "errors": {"body.upper.ipos[2]": 0.1, "geom.#1.size[0]": 0.05}},
        "controller": {"kind": "pd", "designed_on": "system1", "joints": ["shoulder"], "gains": {"Kp": "10 N*m/rad", "Kd": "1 N*m*s/rad"}},
        "reference": {"setpoint": {"start": [0], "goal": [0.5]}}, "duration": {"system1": "0.2 s"},
    }  # fmt: skip
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(data))
    p = prepare(load_experiment(path))
    labels = {m.label for m in p.mismatches}
    assert "body 'upper' ipos[2]" in labels and "geom #1 size[0]" in labels, labels


@pytest.mark.parametrize(
    ("errors", "words"),
    [
        ({"geom.#4.size": 0.1}, ["system2.errors.geom.#4.size", "geom #4 is named 'wrist1_geom' (geom.wrist1_geom.size)"]),
        ({"body.forearm.ipos[7]": 0.1}, ["system2.errors.body.forearm.ipos[7]", "from [0] to [2]"]),
    ],
)
def test_bad_error_addresses_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], errors: dict[str, float], words: list[str]) -> None:
    data = yaml.safe_load((EXPERIMENTS / "arm6_servo.yaml").read_text())
    scale = data["system2"]["scale"]
    err = one_line(capsys, arm_experiment(tmp_path, "bad", system2={"scale": scale, "errors": errors}))
    for w in words:
        assert w in err, err


def test_the_solver_settings_reach_both_models_and_the_diagnosis(tmp_path: Path) -> None:
    """simulation.solver_tolerance and solver_iterations set MuJoCo's on both systems' models (the runs',
    and the batched runs'); the verdict's last-resort diagnosis names them when a constraint can arise."""
    from equiv_bench.experiment.runner import plant_model
    from equiv_bench.experiment.verdict import diagnose
    from equiv_bench.tolerances.runs import batch_model, own_plant

    data = yaml.safe_load((EXPERIMENTS / "arm7_pd.yaml").read_text())
    data["system1"] = {"model": str(MODELS / "arm7.xml")}
    data["simulation"] = {"solver_tolerance": 0, "solver_iterations": 321}
    path = tmp_path / "arm7_solver.yaml"
    path.write_text(yaml.safe_dump(data))
    prepared = prepare(load_experiment(path))
    for side in prepared.sides.values():
        for model in (plant_model(side), batch_model(side, own_plant(side))):
            assert model.opt.tolerance == 0 and model.opt.iterations == 321
    default = prepare(load_experiment(EXPERIMENTS / "arm7_pd.yaml"))
    assert plant_model(default.sides["system1"]).opt.tolerance == mujoco.MjModel.from_xml_path(str(MODELS / "arm7.xml")).opt.tolerance
    [why] = diagnose(prepared)  # nothing else differs between the two: the diagnosis ends at the simulation itself
    assert "system1: tolerance 0, at most 321 iterations" in why and "system2: tolerance 0" in why, why


@pytest.mark.parametrize(("simulation", "words"), [
    ({"solver_tolerance": -1e-8}, ["simulation.solver_tolerance", "greater than or equal to 0"]),
    ({"solver_iterations": 0}, ["simulation.solver_iterations", "greater than or equal to 1"]),
    ({"solver_tolerence": 0}, ["simulation.solver_tolerence", "solver_tolerance"]),
])  # fmt: skip
def test_bad_solver_settings_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], simulation: dict[str, object], words: list[str]) -> None:
    err = one_line(capsys, arm_experiment(tmp_path, "bad_solver", simulation=simulation))
    for w in words:
        assert w in err, err


def test_the_solver_run_to_its_last_iteration_makes_the_sliding_mode_arms_equivalent() -> None:
    """arm7 under sliding mode: equivalent to rounding with solver_tolerance 0 (the shipped file); with the
    model's own tolerance (1e-8, a stopping test that is not scale-invariant) not, and the diagnosis says so."""
    exp = load_experiment(EXPERIMENTS / "arm7_sliding_mode.yaml")
    exact = run(exp)
    assert exact.equivalent and all(v.relative < 1e-12 for v in exact.verdict.channels.values()), exact.verdict.text
    default = run(exp.model_copy(update={"simulation": exp.simulation.model_copy(update={"solver_tolerance": None})}))
    assert not default.equivalent and default.verdict.channels["qd"].relative > 1e-9, default.verdict.text
    assert "MuJoCo's solver ran with system1: tolerance 1e-08" in default.verdict.text
