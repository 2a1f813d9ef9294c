"""Tolerances of an MJCF arm's fields (issue 22): sweep, sensitivity, Sobol indices and allocation on
the shipped seven-joint arm (experiments/arm7_pd_tolerances.yaml, cut short), on the batched path and
equal to the per-sample loop; the sensitivity ranks an injected dominant field first; each bad input
is one line naming the file, key, value and what was expected."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS, MODELS

from equiv_bench.cli import main
from equiv_bench.experiment.files import Experiment, load_experiment
from equiv_bench.experiment.runner import prepare
from equiv_bench.tolerances.draws import draw_values, sampled_plants, tolerance_specs
from equiv_bench.tolerances.executors import open_executor
from equiv_bench.tolerances.runs import BATCH, LOOP, NATIVE, Chunk, RunContext, run_chunk, run_path, run_plants
from equiv_bench.tolerances.sensitivity import sensitivity

SHIPPED = EXPERIMENTS / "arm7_pd_tolerances.yaml"
#: Largest batch-against-loop difference accepted, relative to the channel's largest value (rounding is 1e-15).
RTOL = 1e-12


def short_yaml(folder: Path, name: str = "arm7_short", **changes: object) -> Path:
    """The shipped seven-joint experiment cut to 0.4 s (a 0.3 s move), the model path absolute, ``changes`` applied."""
    data = yaml.safe_load(SHIPPED.read_text())
    data["name"] = name
    data["system1"] = {"model": str(MODELS / "arm7.xml")} | {k: v for k, v in data["system1"].items() if k != "model"}
    data["reference"]["min_jerk"]["duration"] = {"system1": "0.3 s"}
    data["duration"] = {"system1": "0.4 s"}
    for key, value in changes.items():
        if key == "parameters":
            data["tolerances"]["parameters"] = value
        elif isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = data[key] | value
        else:
            data[key] = value
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory) -> Experiment:
    return load_experiment(short_yaml(tmp_path_factory.mktemp("arm7")))


def test_the_shipped_experiment_is_equivalent_nominally_and_names_its_fields() -> None:
    """Every address resolves, with the dimension and unit the transform gives it."""
    exp = load_experiment(SHIPPED)
    params = {p.name: p for p in tolerance_specs(exp, prepare(exp).sides["system1"])}
    assert len(params) >= 4
    assert params["body.link3.mass"].unit == "kg" and params["body.link3.mass"].nominal == pytest.approx(3.228604)
    assert params["body.link4.ipos[2]"].unit == "m" and params["body.link4.ipos[2]"].width == pytest.approx(2e-3)
    assert params["joint.joint4.frictionloss"].unit == "kg*m^2*s^-2" and not params["joint.joint4.frictionloss"].relative
    assert params["actuator.motor2.gear[0]"].unit == "" and params["actuator.motor2.gear[0]"].nominal == 1.0


def test_a_sampled_plant_is_what_errors_build(short: Experiment) -> None:
    """A drawn sample's model equals the as-built model ``errors:`` makes of the same relative changes."""
    prepared = prepare(short)
    params = tolerance_specs(short, prepared.sides["system1"])
    row = draw_values(params, 2, 5)[1:]
    [plant] = sampled_plants(prepared, "system1", params, row)
    errors = {p.name: float(v) / p.nominal - 1 for p, v in zip(params, row[0], strict=True)}  # a drawn value as a relative error
    built = prepare(short.model_copy(update={"system1": short.system1.model_copy(update={"errors": errors})})).sides["system1"]
    import mujoco

    a, b = mujoco.MjModel.from_xml_string(plant.xml), mujoco.MjModel.from_xml_string(built.xml)  # type: ignore[union-attr]
    for field in ("body_mass", "body_ipos", "dof_damping", "dof_armature", "dof_frictionloss", "actuator_gear"):
        assert np.allclose(getattr(a, field), getattr(b, field), rtol=1e-14, atol=0), field
    assert not np.array_equal(a.body_mass, mujoco.MjModel.from_xml_string(prepared.sides["system1"].xml).body_mass)


def _close(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    for c in ("q", "qd", "torque"):
        scale = float(np.max(np.abs(b[c])))
        assert float(np.max(np.abs(a[c] - b[c]))) <= RTOL * scale, c


@pytest.mark.parametrize("fields", ["no actuator", "with the gear"])
def test_the_batched_path_equals_the_per_sample_loop(short: Experiment, fields: str) -> None:
    """Three sampled arms on mujoco.batch (native PD; the vectorised law when a motor's gear is drawn) against
    each run alone in the Python loop: every channel to rounding, and the arms really differ."""
    exp = short
    if fields == "no actuator":
        exp = exp.model_copy(update={"tolerances": exp.tolerances.model_copy(update={  # type: ignore[union-attr]
            "parameters": {k: v for k, v in exp.tolerances.parameters.items() if not k.startswith("actuator.")}})})  # type: ignore[union-attr]  # fmt: skip
    prepared = prepare(exp)
    params = tolerance_specs(exp, prepared.sides["system1"])
    plants = sampled_plants(prepared, "system1", params, draw_values(params, 3, 11))
    path = run_path(prepared, "system1", [p.name for p in params])
    assert path == (NATIVE if fields == "no actuator" else BATCH)
    batched = run_chunk(Chunk(RunContext(prepared, "system1", path), tuple(plants), threads=2))
    looped = run_chunk(Chunk(RunContext(prepared, "system1", LOOP), tuple(plants)))
    for a, b in zip(batched, looped, strict=True):
        _close(a.trajectory, b.trajectory)  # type: ignore[arg-type]
    assert float(np.max(np.abs(looped[0].q - looped[1].q))) > 1e-6  # type: ignore[operator]


def test_sensitivity_names_each_field_by_its_pi_group(short: Experiment) -> None:
    result = sensitivity(short, system="system1", executor="serial", progress=False, parameters=list(short.tolerances.parameters))  # type: ignore[union-attr]
    forms = {r.parameter: r.form for r in result.rows}
    assert forms["body.link3.mass"] == "body 'link3' mass / M"
    assert forms["body.link4.ipos[2]"] == "body 'link4' ipos[2] / L"
    assert forms["joint.joint2.damping"] == "joint 'joint2' damping / (M L^2 T^-1)"
    assert forms["actuator.motor2.gear[0]"] == "actuator 'motor2' gear[0]"
    M = prepare(short).sides["system1"].model.spec.body("link3").mass  # type: ignore[union-attr]
    total = sum(b.mass for b in prepare(short).sides["system1"].model.spec.bodies)  # type: ignore[union-attr]
    assert result.row("body.link3.mass").pi == pytest.approx(M / total, rel=1e-12)  # M: the model's total mass
    assert all(r.kind == "pi_group" for r in result.rows) and result.path == BATCH  # a gear is perturbed


def test_sensitivity_ranks_an_injected_dominant_field_first(short: Experiment) -> None:
    """joint2's viscous damping made 50 times the model's (as-built errors): its field ranks first; with the
    model's own damping it does not (a negative control), and the linear prediction of a 1% change matches
    the direct run to 5% of the change."""
    names = list(short.tolerances.parameters)  # type: ignore[union-attr]
    plain = sensitivity(short, system="system1", executor="serial", progress=False, parameters=names)
    heavy = short.model_copy(update={"system1": short.system1.model_copy(update={"errors": {"joint.joint2.damping": 49.0}})})
    result = sensitivity(heavy, system="system1", executor="serial", progress=False, parameters=names)
    assert result.rows[0].parameter == "joint.joint2.damping", [r.parameter for r in result.rows]
    assert plain.rows[0].parameter != "joint.joint2.damping"
    assert result.row("joint.joint2.damping").S > 10 * plain.row("joint.joint2.damping").S
    prepared = prepare(heavy)
    side = prepared.sides["system1"]
    from equiv_bench.experiment.arms import model_variant
    from equiv_bench.mjcf.fields import parse_address, read_field

    addr = parse_address("joint.joint2.damping")
    plant = model_variant(side.model, [(addr, read_field(side.model.spec, addr) * 1.01)], "plus1pct")  # type: ignore[arg-type]
    with open_executor("serial") as plan:
        moved = run_plants(RunContext(prepared, "system1", run_path(prepared, "system1")), [plant], plan)[0].q
    actual = moved - result.q  # type: ignore[operator]
    predicted = result.predict({"joint.joint2.damping": 0.01})
    assert float(np.max(np.abs(predicted - actual))) <= 0.05 * float(np.max(np.abs(actual)))


def test_a_visual_only_field_has_no_effect(short: Experiment) -> None:
    """A capsule's radius is drawing only (no contacts, explicit inertials): exactly zero, not noise."""
    result = sensitivity(short, system="system1", executor="serial", progress=False, parameters=["geom.link3_geom.size[0]"])
    assert result.rows[0].S == 0.0 and not result.rows[0].sensitive


def test_cli_sweep_sensitivity_sobol_allocate(short: Experiment, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The four commands on the seven-joint arm, each writing its folder."""
    src, res = short.source, str(tmp_path / "r")
    assert main(["sweep", src, "--samples", "12", "--results", res, "--no-progress", "--no-guidance"]) == 0
    (run_dir,) = (tmp_path / "r" / short.name).glob("sweep-*")
    rows = list(csv.DictReader((run_dir / "samples.csv").open()))
    assert len(rows) == 12 and "body.link4.ipos[2] [m]" in rows[0] and "actuator.motor2.gear[0]" in rows[0]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["path"] == BATCH and summary["nominal_deviation"] < 1e-12
    assert main(["sensitivity", src, "--system", "system1", "--sobol", "2", "--results", res, "--no-progress", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    ranked = [r["parameter"] for r in out["ranking"]]
    assert {"body.link3.mass", "joint.joint2.armature"} <= set(ranked) and len(out["sobol"]["indices"]) == 7
    assert any(r["group"] == "body 'link4' mass / M" for r in out["ranking"])
    rc = main(["allocate", src, "--yield", "0.9", "--budget", "2.2e-3", "--samples", "10", "--rounds", "1", "--results", res, "--no-progress", "--json"])
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rc in (0, 1) and (rc == 0) == data["met"]
    assert {r["parameter"] for r in data["allocation"]} == set(short.tolerances.parameters)  # type: ignore[union-attr]
    assert all(r["allocated_width"] <= r["file_width"] for r in data["allocation"])


def _arm6(folder: Path, name: str, parameters: dict[str, object], **changes: object) -> tuple[object, str, list[object]]:
    """The six-joint arm's experiment ``name`` cut to 0.4 s with tolerances on system 2: prepared, and two sampled arms."""
    data = yaml.safe_load((EXPERIMENTS / f"{name}.yaml").read_text())
    data["system1"]["model"] = str(MODELS / "arm6.xml")
    data |= {"duration": {"system1": "0.4 s"}, "tolerances": {"system": "system2", "samples": 2, "parameters": parameters}} | changes
    path = folder / f"{name}_tol.yaml"
    path.write_text(yaml.safe_dump(data))
    exp = load_experiment(path)
    prepared = prepare(exp)
    params = tolerance_specs(exp, prepared.sides["system2"])
    return prepared, run_path(prepared, "system2", [p.name for p in params]), sampled_plants(prepared, "system2", params, draw_values(params, 2, 3))


def _batch_against_loop(prepared: object, path: str, plants: list[object]) -> list[object]:
    """The plants on mujoco.batch (``path``) and each alone in the Python loop: every channel to rounding; the batch's outputs."""
    batched = run_chunk(Chunk(RunContext(prepared, "system2", path), tuple(plants), threads=2))  # type: ignore[arg-type]
    looped = run_chunk(Chunk(RunContext(prepared, "system2", LOOP), tuple(plants)))  # type: ignore[arg-type]
    for a, b in zip(batched, looped, strict=True):
        _close(a.trajectory, b.trajectory)  # type: ignore[arg-type]
    assert float(np.max(np.abs(looped[0].q - looped[1].q))) > 1e-6  # type: ignore[operator]  # the arms differ
    return batched  # type: ignore[return-value]


def test_the_native_path_drives_added_motors_where_they_are(tmp_path: Path) -> None:
    """The six-joint arm's PD law through motors the runner adds (ctrl 6..11, the model's servos at 0..5
    kept with zero force): the native batch equals the per-sample loop; the motors' place is read, not assumed."""
    parameters = {"body.forearm.mass": {"relative": 0.05}, "joint.elbow.damping": {"relative": 0.2}}
    prepared, path, plants = _arm6(tmp_path, "arm6_pd", parameters, simulation={"loop": "auto"})
    assert prepared.sides["system2"].joints.actuators == (6, 7, 8, 9, 10, 11) and path == NATIVE  # type: ignore[attr-defined]
    batched = _batch_against_loop(prepared, path, plants)
    assert float(np.max(np.abs(batched[0].trajectory["torque"]))) > 1e-3  # type: ignore[attr-defined]  # the added motors act


def test_position_servos_run_on_the_batch_as_in_the_loop(tmp_path: Path) -> None:
    """An arm driven by its own position servos (a servo's gain drawn, a centre of mass moved): the vectorised
    command on mujoco.batch equals the per-sample loop; a servo's kp is a torque per radian."""
    parameters = {"actuator.elbow_servo.gainprm[0]": {"relative": 0.05}, "body.forearm.ipos[0]": {"absolute": "5 mm"}}
    prepared, path, plants = _arm6(tmp_path, "arm6_servo", parameters)
    assert path == BATCH
    assert tolerance_specs(prepared.experiment, prepared.sides["system2"])[0].unit == "kg*m^2*s^-2"  # type: ignore[attr-defined]
    _batch_against_loop(prepared, path, plants)


@pytest.mark.parametrize(
    ("parameters", "words"),
    [
        ({"body.link33.mass": {"relative": 0.01}}, ["tolerances.parameters.body.link33.mass", "got 'body.link33.mass'", "the name of a body", "link3"]),
        ({"body.link3.massx": {"relative": 0.01}}, ["tolerances.parameters.body.link3.massx", "a numeric attribute of a body"]),
        ({"body.link3.mass": {"absolute": "2 mm"}}, ["tolerances.parameters.body.link3.mass.absolute", "dimension M, not L"]),
        ({"joint.joint2.damping": {"distribution": "normal", "relative": 3}}, ["tolerances.parameters.joint.joint2.damping", "sample", ">= 0", "not clipped"]),
        ({"body.link3.mass": {"relative": 1.5}}, ["tolerances.parameters.body.link3.mass", "sample", "mass > 0"]),
        ({"body.link3.ipos[3]": {"absolute": "1 mm"}}, ["tolerances.parameters.body.link3.ipos[3]", "from [0] to [2]"]),
        ({"geom.#99.size[0]": {"absolute": "1 mm"}}, ["tolerances.parameters.geom.#99.size[0]", "#0 to #7"]),
        ({"body.link3.ipos": {"relative": 0.01}, "body.link3.ipos[2]": {"absolute": "1 mm"}}, ["body.link3.ipos[2]", "one address per number"]),
        ({"body.link3.fullinertia": {"distribution": "normal", "relative": 2}}, ["body.link3.fullinertia", "real body's inertia"]),
        ({"m2": {"relative": 0.01}}, ["tolerances.parameters.m2", "element.name.attribute"]),
    ],
)
def test_bad_tolerances_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], parameters: dict[str, object], words: list[str]) -> None:
    path = short_yaml(tmp_path, "arm7_bad", parameters=parameters)
    rc = main(["sweep", str(path), "--samples", "40", "--results", str(tmp_path / "r"), "--no-progress", "--no-guidance"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("equiv-bench: error: ") and "\n" not in err and "Traceback" not in err, err
    assert str(path) in err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "r").exists()

