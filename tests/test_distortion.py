"""Distorted prototypes: design spaces (catalogues, bounds, fixed scales), the search, and the corrected prediction.

- The distortions are an affine map of the log variables (checked against a candidate built and
  its pi groups computed directly), and a catalogue that holds the exact values gives the exact
  design (Table 3's Earth arm, every group within 1e-9); without them the same search distorts
  (the negative control).
- The shipped catalogue design of the paper's Earth arm for ``rigid_arm_distorted_pd.yaml``: its
  first-order predicted deviation within 20% of the simulated one on every channel, and the
  compensation of Eq. 25 removing most of the motion's deviation.
- From a log of that prototype as built (J2yy +2.5%, Ih2 -2%, joint friction, none of it in the
  design), the corrected prediction of the Moon arm's angles is at least 10 times closer to the
  Moon arm's own simulation than the uncorrected scaling, within its bound; the log of a
  prototype built otherwise (m2 +5%) falls outside that bound (the negative control).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS

from equiv_bench.errors import InputError
from equiv_bench.experiment.files import load_experiment
from equiv_bench.similitude.catalogue import candidate, distortions, linear_map
from equiv_bench.similitude.design import load_design, load_space
from equiv_bench.similitude.distortion_search import search
from equiv_bench.similitude.system import load_system

CATALOGUE = EXPERIMENTS / "designs" / "rigid_arm_earth_catalogue.yaml"
EXACT = EXPERIMENTS / "designs" / "rigid_arm_earth.yaml"
DISTORTED_PD = EXPERIMENTS / "rigid_arm_distorted_pd.yaml"
RECIPES = EXPERIMENTS / "prototype_logs"


def _space_file(tmp_path: Path, **sections: object) -> Path:
    data = {"system": str(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml"), "name": "probe",
            "fix": {"g": "9.81 m/s^2", "m1": "1.27 kg", "J1xx": "0.72 kg*cm^2"}} | sections  # fmt: skip
    path = tmp_path / "space.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_distortions_are_the_linear_map_of_the_log_variables() -> None:
    space = load_space(CATALOGUE)
    lm = linear_map(space)
    rng = np.random.default_rng(3)
    x = np.concatenate([lm.log_b1 + rng.normal(0, 0.3, lm.k), rng.normal(0, 0.3, len(lm.variables) - lm.k) + [math.log(space.system1.value(n)) for n in lm.variables[lm.k:]]])
    values = {n: q.value for n, q in space.fixed.items()} | {n: math.exp(v) for n, v in zip(lm.variables[lm.k:], x[lm.k:], strict=True)}
    built = candidate(space, x[: lm.k], values)
    direct = distortions(space.system1, built, lm.groups)
    np.testing.assert_allclose(lm.A @ x + lm.c, [direct[g] for g in lm.groups], atol=1e-12)
    assert max(abs(d) for d in direct.values()) > 0.1  # a point far from matched: the check is not of zeros


def test_a_catalogue_holding_the_exact_values_gives_the_exact_design(tmp_path: Path) -> None:
    exact = load_design(EXACT).system2
    v = {n: exact.value(n) for n in ("M1", "M2", "r1", "r2", "l1", "l2")}
    path = _space_file(tmp_path,
                       choose={"M1": ["0.2 kg", f"{v['M1']!r} kg", "0.3 kg"], "M2": ["0.1 kg", f"{v['M2']!r} kg", "0.2 kg"],
                               "r1": ["8 mm", f"{v['r1']!r} m", "12.5 mm"], "r2": ["8 mm", f"{v['r2']!r} m"]},
                       bounds={"l1": ["0.5 m", "2 m"], "l2": ["0.5 m", "2 m"]})  # fmt: skip
    space = load_space(path)
    lm = linear_map(space)
    best = search(space, lm, None)[0]
    assert np.max(np.abs(best.delta)) < 1e-9
    built = candidate(space, best.x[: lm.k], {n: q.value for n, q in space.fixed.items()} | best.values(lm))
    for name, q in exact.parameters.items():
        assert built.value(name) == pytest.approx(q.value, rel=1e-9), name
    # Negative control: without the exact sizes the same search must distort the motors' groups.
    path = _space_file(tmp_path, choose={"M1": ["0.2 kg", "0.3 kg"], "M2": ["0.1 kg", "0.2 kg"]})
    space = load_space(path)
    off = search(space, linear_map(space), None)[0]
    assert np.max(np.abs(off.delta)) > 0.1


@pytest.mark.parametrize(
    ("sections", "key", "expected"),
    [
        ({"choose": {"M2": ["0.1 kg", "3 m"]}}, "choose.M2[1]", "dimension"),
        ({"choose": {"M9": ["0.1 kg"]}}, "choose.M9[0]", "a parameter of"),
        ({"bounds": {"l1": ["1.2 m", "0.5 m"]}}, "bounds.l1", "low < high"),
        ({"bounds": {"l1": ["1.2 m"]}}, "bounds.l1", "a list of 2"),
        ({"scales": {"speed": 1}}, "scales.speed", "one of time"),
        ({"scales": {"time": -1}}, "scales.time", "positive"),
        ({"choose": {"g": ["9.81 m/s^2"]}}, "choose.g", "not also in fix"),
    ],
)
def test_bad_design_space_is_one_clear_error(tmp_path: Path, sections: dict, key: str, expected: str) -> None:
    with pytest.raises(InputError) as err:
        load_space(_space_file(tmp_path, **sections))
    assert err.value.key == key and expected in err.value.expected


def test_scale_factors_the_fixed_values_cannot_meet_are_one_clear_error(tmp_path: Path) -> None:
    space = load_space(_space_file(tmp_path, scales={"mass": 1}))  # m1 is fixed at 1.27 kg: the mass scale is 1.27 / 60
    with pytest.raises(InputError) as err:
        search(space, linear_map(space), None)
    assert err.value.key == "scales" and "infeasible" in err.value.expected


def test_a_design_space_is_not_read_as_an_exact_design() -> None:
    with pytest.raises(InputError) as err:
        load_design(CATALOGUE)
    assert "--experiment" in err.value.expected


@pytest.fixture(scope="module")
def catalogue_design() -> object:
    from equiv_bench.distortion.design import design_distorted

    return design_distorted(load_space(CATALOGUE), load_experiment(DISTORTED_PD))


def test_the_catalogue_design_of_the_earth_arm(catalogue_design: object, tmp_path: Path) -> None:
    from equiv_bench.distortion.page import write_design_page

    d = catalogue_design.to_dict()  # type: ignore[attr-defined]
    parts = d["chosen_parts"]
    assert parts["M2"] == "0.15 kg" and parts["l1"] == "1.3 m" and parts["l2"] == "1.3 m"
    distorted = {r["group"] for r in d["distorted_groups"]}
    assert {"Pi_l1", "Pi_l2", "Pi_M2"} <= distorted and "Pi_m2" not in distorted  # free parameters stay matched
    for c, sim in d["simulated"].items():
        assert 0.8 <= d["predicted"]["per_channel"][c] / sim <= 1.2, (c, d["predicted"]["per_channel"][c], sim)
    assert d["simulated"]["q"] > 1e-3  # distorted for real: the test of the prediction is not of rounding
    comp = d["compensation"]
    assert comp["motion_removed"]["q"] > 0.99 and comp["with"]["torque"] > comp["with"]["q"] * 10  # motion restored; torques pay for it
    shipped = load_system(EXPERIMENTS / "systems" / "rigid_arm_earth_catalogue.yaml")  # what `design --write` wrote, and the experiment runs
    for name, v in catalogue_design.system2.values().items():  # type: ignore[attr-defined]
        assert shipped.value(name) == pytest.approx(v, rel=1e-9), name
    page = write_design_page(catalogue_design, tmp_path / "report.html").read_text()
    assert "Pi_l1" in page and "Compensation" in page


@pytest.mark.slow
def test_corrected_prediction_from_the_as_built_distorted_prototype() -> None:
    from equiv_bench.identify.corrected import corrected_prediction, is_distorted
    from equiv_bench.identify.identify import identify
    from equiv_bench.identify.predict import identified_of, measured_against_flight, predict
    from equiv_bench.identify.synthetic import load_recipe, make_log
    from equiv_bench.identify.unknowns import parse_free

    exc = make_log(load_recipe(RECIPES / "rigid_arm_catalogue_excitation.yaml").model_copy(update={"duration": "4 s"}))
    ident = identified_of(identify(exc.design, [exc.log], parse_free("J2yy,Ih2,cv1,cv2,fc1,fc2", exc.design, [exc.log])))
    recipe = load_recipe(RECIPES / "rigid_arm_catalogue_pd_run.yaml")
    run = make_log(recipe)
    pred = predict(load_experiment(DISTORTED_PD), run.log, ident, samples=3, seed=0)
    assert is_distorted(pred)
    corr = corrected_prediction(pred, samples=3, seed=0, sensitivities=False)  # the sensitivity source: the CLI
    d = corr.to_dict()
    q = d["channels"]["q"]
    assert q["max_error_uncorrected"] > 2e-3 and q["improvement"] >= 10, q
    assert q["within_bound"], q
    # Negative control: a prototype built otherwise (m2 +5%) is outside the corrected bound.
    other = recipe.model_copy(update={"as_built": recipe.as_built.model_copy(update={"errors": {"m2": 0.05, "J2yy": 0.025, "J2zz": 0.025, "Ih2": -0.02}})})
    res, _ = measured_against_flight(pred.prepared, pred.result.trajectories["system1"], make_log(other).log, pred.identified)
    assert np.any(np.abs(res.comparison.system2_on_grid["q"] - corr.design["q"]) > corr.bound["q"])


def test_run_of_the_distorted_pair_corrects_to_first_order() -> None:
    from equiv_bench.distortion.run_correction import run_correction
    from equiv_bench.experiment.runner import run

    info = run_correction(run(load_experiment(DISTORTED_PD)))
    assert info is not None and "Pi_l1" in info["distorted_groups"]
    q = info["channels"]["q"]
    assert q["max_error_uncorrected"] > 2e-3 and q["max_error_corrected"] < q["max_error_uncorrected"] / 4
    # Negative control: an equivalent pair has nothing to correct.
    assert run_correction(run(load_experiment(EXPERIMENTS / "rigid_arm_prototype_pd.yaml"))) is None


def test_the_real_time_design_through_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from equiv_bench.cli import main

    """Without --experiment (the least distortion, in seconds): the time scale is held at 1 and, under Earth gravity with links of
    at most 1.3 m instead of 29.9, Pi_g and the lengths share a distortion of ln(29.9 / 1.3) = 3.1 (the experiment's search is in the docs)."""
    rc = main(["design", str(EXPERIMENTS / "designs" / "rigid_arm_earth_realtime.yaml"), "--results", str(tmp_path), "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["scales"]["time"] == pytest.approx(1.0, rel=1e-12)
    distorted = {r["group"]: r["log_distortion"] for r in d["distorted_groups"]}
    assert distorted["Pi_g"] - distorted["Pi_l1"] == pytest.approx(math.log(5.0 * 9.81 / 1.64 / 1.3), rel=1e-6)
    assert distorted["Pi_g"] > 1 and distorted["Pi_l1"] < -1
    folder = Path(d["run_dir"])
    assert {p.name for p in folder.iterdir()} >= {"design.json", "prototype.yaml", "report.html"}


def test_an_experiment_stated_on_the_prototype_is_refused_for_a_search() -> None:
    from equiv_bench.distortion.design import design_distorted

    with pytest.raises(InputError) as err:  # its gains are in the exact prototype's units: a searched prototype has others
        design_distorted(load_space(CATALOGUE), load_experiment(EXPERIMENTS / "rigid_arm_prototype_pd.yaml"))
    assert err.value.key == "controller.designed_on" and "system1" in err.value.expected
