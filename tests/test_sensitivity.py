"""Sensitivity of q_hat to the pi groups (Sec. IV.A, Eq. 12-17): the linear prediction against
directly perturbed runs, the groups that cannot matter, the controller left nominal, the CLI."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS

from equiv_bench.cli import main
from equiv_bench.experiment.files import Experiment, load_experiment
from equiv_bench.experiment.runner import load_side, prepare
from equiv_bench.models import build_xml
from equiv_bench.tolerances.executors import open_executor
from equiv_bench.tolerances.runs import RunContext, run_path, run_plants
from equiv_bench.tolerances.sensitivity import SensitivityResult, sensitivity

SHIPPED = EXPERIMENTS / "rigid_arm_pd_tolerances.yaml"


def trimmed_yaml(folder: Path, name: str = "rigid_arm_pd_tolerances.yaml", **changes: object) -> Path:
    """A copy of a shipped experiment with absolute system paths and ``changes`` applied."""
    data = yaml.safe_load((EXPERIMENTS / name).read_text())
    for key in ("system1", "system2"):
        ref = data[key]
        if isinstance(ref, str):
            data[key] = str(EXPERIMENTS / ref)
        else:
            data[key] = {k: (str(EXPERIMENTS / v) if k in ("file", "design") else v) for k, v in ref.items()}
    data.update(changes)
    if isinstance(changes.get("tolerance"), float | int) and "tolerances" not in changes and isinstance(data.get("tolerances"), dict):
        # the sweep's joint-angle budget (rad) follows a scalar tolerance
        data["tolerances"]["budget"] = changes["tolerance"]
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory) -> Experiment:
    """The shipped PD experiment, 1.5 Earth seconds (most of the move)."""
    return load_experiment(trimmed_yaml(tmp_path_factory.mktemp("sens"), duration={"system2": "1.5 s"}))


@pytest.fixture(scope="module")
def result(short: Experiment) -> SensitivityResult:
    return sensitivity(short, executor="serial", progress=False)


def _direct(exp: Experiment, errors: dict[str, float]) -> np.ndarray:
    """q_hat of system 2 built with relative ``errors``, run as the analysis runs it."""
    prepared = prepare(exp)
    plant = load_side(exp.system2.model_copy(update={"errors": errors}), exp, "system2")[1]
    with open_executor("serial") as plan:
        return run_plants(RunContext(prepared, "system2", run_path(prepared, "system2")), [plant], plan)[0].q  # type: ignore[return-value]


def test_linear_prediction_matches_1pct_runs_of_the_top_three_groups(short: Experiment, result: SensitivityResult) -> None:
    """Must-show: X_j dPi_j against a run with Pi_j 1% off, for the three most sensitive groups,
    one at a time and all three at once: max|pred - actual| <= 5% of max|actual|."""
    top = [r.parameter for r in result.groups[:3]]
    assert len(top) == 3 and all(r.sensitive for r in result.groups[:3])
    cases = [{p: 0.01} for p in top] + [dict.fromkeys(top, 0.01)]
    for changes in cases:
        actual = _direct(short, changes) - result.q
        predicted = result.predict(changes)
        assert np.max(np.abs(actual)) > 1e-4  # a real deviation, far above rounding
        assert np.max(np.abs(predicted - actual)) <= 0.05 * np.max(np.abs(actual)), changes


def test_ranking_is_by_normalised_sensitivity(result: SensitivityResult) -> None:
    s = [r.S for r in result.groups]
    assert s == sorted(s, reverse=True)
    table = result.table()
    assert [row["rank"] for row in table if row["kind"] == "pi_group"] == list(range(1, len(result.groups) + 1))
    for row, r in zip(table, result.rows, strict=True):
        if r.sensitive:
            assert row["allowed_relative"] == pytest.approx(result.budget / r.S)
            assert row["allowed_absolute"] == pytest.approx(result.budget / r.S * r.value)
    # X_j = d q_hat / d Pi_j and Pi_j X_j are consistent
    for r in result.groups:
        np.testing.assert_allclose(r.X * r.pi, r.normalised, rtol=1e-12, atol=0)  # type: ignore[operator]


def test_groups_that_cannot_matter_give_exactly_zero(result: SensitivityResult) -> None:
    """Visual-only radii, and inertias about axes a planar arm never turns about, give X = 0."""
    for name in ("r1", "r2", "J2xx", "J1zz", "J2zz"):
        row = result.row(name)
        assert row.kind == "pi_group"
        assert np.all(row.normalised == 0), name
        assert not row.sensitive
    # and the real ones are far above rounding
    for name in ("l1", "m2", "g"):
        assert result.row(name).S > 1e-3


def test_base_parameters_are_apart_and_derived_ones_skipped(result: SensitivityResult) -> None:
    kinds = {r.parameter: r.kind for r in result.rows}
    assert kinds["m1"] == "base" and kinds["J1xx"] == "base"  # m1 is a base variable; J1xx sets k1
    assert "Omega" not in kinds and "k1" not in kinds
    assert {s["parameter"] for s in result.skipped} == {"Omega", "k1"}
    assert result.rows[: len(result.groups)] == result.groups  # groups ranked first


def test_thin_link_inertia_gets_a_smaller_physical_step(result: SensitivityResult) -> None:
    """J_yy of a thin link can move by only J_xx/J_yy = 3.5e-4 (real-body inertias): step 1e-4."""
    assert result.row("J1yy").step == pytest.approx(1e-4)
    assert result.row("l1").step == pytest.approx(1e-3)


def test_errors_change_the_plant_only(short: Experiment) -> None:
    """load_side applies SystemRef errors to the plant; the controller keeps its gains and nominal design model."""
    nominal, plant = load_side(short.system2.model_copy(update={"errors": {"m2": 0.01}}), short, "system2")
    assert plant.value("m2") == pytest.approx(1.01 * nominal.value("m2"), rel=1e-15)
    assert nominal.value("m2") == load_side(short.system2, short, "system2")[0].value("m2")
    perturbed = prepare(short.model_copy(update={"system2": short.system2.model_copy(update={"errors": {"m2": 0.01}})}))
    side, ref = perturbed.sides["system2"], prepare(short).sides["system2"]
    assert side.design_xml == build_xml(nominal) == ref.xml
    assert side.xml != side.design_xml
    for k in ref.gains:
        np.testing.assert_array_equal(side.gains[k], ref.gains[k])


def test_cli_writes_the_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    short = load_experiment(trimmed_yaml(tmp_path, duration={"tau": 1.0}))
    rc = main(["sensitivity", short.source, "--results", str(tmp_path), "--executor", "serial", "--no-progress", "--budget", "1e-3"])
    assert rc == 0
    (folder,) = (tmp_path / short.name).glob("sensitivity-*")
    for f in (
        "sensitivity.json",
        "sensitivity.csv",
        "sensitivity.npz",
        "sensitivity_joint1.png",
        "sensitivity_joint2.png",
        "sensitivity_ranking.png",
    ):
        assert (folder / f).stat().st_size > 0, f
    report = json.loads((folder / "sensitivity.json").read_text())
    assert report["budget_rad"] == 1e-3
    rows = list(csv.DictReader((folder / "sensitivity.csv").open()))
    assert rows[0]["rank"] == "1" and rows[0]["kind"] == "pi_group"
    assert rows[0]["parameter"] == report["ranking"][0]["parameter"]
    assert not list((tmp_path / short.name).glob(".*partial"))
    assert "written:" in capsys.readouterr().out
    # a second run never overwrites the first
    assert main(["sensitivity", short.source, "--results", str(tmp_path), "--executor", "serial", "--no-progress"]) == 0
    assert len(list((tmp_path / short.name).glob("sensitivity-*"))) == 2


@pytest.mark.parametrize(
    "argv",
    [
        ["--budget", "-1"],
        ["--executor", "dask", "--scheduler", "nonsense://x"],
        ["--scheduler", "tcp://127.0.0.1:1"],
    ],
)
def test_bad_arguments_are_one_line_exit_2(short: Experiment, tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    rc = main(["sensitivity", short.source, "--results", str(tmp_path), "--no-progress", *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.startswith("equiv-bench: error:") and "\n" not in err


def test_bad_experiment_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = trimmed_yaml(tmp_path, system2={"design": str(EXPERIMENTS / "designs/rigid_arm_earth.yaml"), "errors": {"nope": 0.1}})
    assert main(["sensitivity", str(bad), "--results", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "system2.errors.nope" in err and "\n" not in err


def test_equivalent_systems_have_the_same_nondimensional_sensitivities(short: Experiment, result: SensitivityResult) -> None:
    """In pi-group terms the Moon arm's sensitivities are the Earth arm's (similitude), to rounding."""
    moon = sensitivity(short, system="system1", executor="serial", progress=False)
    assert [r.parameter for r in moon.rows] == [r.parameter for r in result.rows]
    for r in result.rows:
        m = moon.row(r.parameter)
        assert m.step == r.step
        np.testing.assert_allclose(m.normalised, r.normalised, rtol=0, atol=1e-9)


def test_cli_adds_sobol_indices(short: Experiment, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--sobol N: the global method over the file's tolerance ranges, with its run count and confidences, in the same folder."""
    path = trimmed_yaml(
        tmp_path,
        duration={"tau": 1.0},
        tolerances={"system": "system2", "samples": 10, "seed": 2, "parameters": {"m2": {"relative": 0.01}, "l1": {"absolute": "1 mm"}}},
    )
    argv = ["sensitivity", str(path), "--results", str(tmp_path / "r"), "--executor", "serial", "--no-progress", "--sobol", "4", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["sobol"]["runs"] == 4 * (2 + 2) and out["sobol"]["base_samples"] == 4
    assert {r["parameter"] for r in out["sobol"]["indices"]} == {"m2", "l1"}
    assert all("ST_conf" in r for r in out["sobol"]["indices"])
    run_dir = Path(out["run_dir"])
    assert (run_dir / "sobol.csv").exists() and (run_dir / "sobol.png").stat().st_size > 0
    assert json.loads((run_dir / "sensitivity.json").read_text())["sobol"]["runs"] == 16
    assert main([*argv[:-3], "--sobol", "6"]) == 2
    assert "power of 2" in capsys.readouterr().err
