"""The prototype in the loop, end to end, on synthetic logs whose truth is known.

A log of the Earth arm as built (m2 +7%, J2yy -5%, viscous and Coulomb friction the design
lacks, encoder noise and quantisation, a 2 ms transport delay, angles at 500 Hz and torques at
1 kHz) is identified from the design; the identified values must hold the truth within their
intervals, and must differ from the design by far more than the intervals (the negative
control: a fit that returned the design would fail). The identified model's compensation and
the predicted Moon trajectory are checked by simulation, each with its negative control.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import EXPERIMENTS, cli_stdout

from equiv_bench.cli import main
from equiv_bench.experiment.files import load_experiment
from equiv_bench.identify.identify import identify
from equiv_bench.identify.logs import Channel, Log, write_log
from equiv_bench.identify.predict import Prediction, load_identified, measured_against_flight, predict
from equiv_bench.identify.synthetic import Sensors, SensorSpec, Synthetic, load_recipe, make_log
from equiv_bench.identify.unknowns import parse_free
from equiv_bench.similitude.system import load_system

pytestmark = pytest.mark.slow

RECIPES = EXPERIMENTS / "prototype_logs"
EARTH = EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"
PROTOTYPE_PD = EXPERIMENTS / "rigid_arm_prototype_pd.yaml"
TRUE_DELAY = 0.002
#: The shipped 20 s excitation, shortened to keep the suite quick (docs/identify.md has the 20 s figures).
DURATION = "8 s"


@pytest.fixture(scope="module")
def excitation(tmp_path_factory: pytest.TempPathFactory) -> tuple[Synthetic, Path]:
    recipe = load_recipe(RECIPES / "rigid_arm_earth_excitation.yaml").model_copy(update={"duration": DURATION})
    syn = make_log(recipe)
    path = write_log(tmp_path_factory.mktemp("logs") / "excitation.csv", syn.log, ("test",))
    return syn, path


@pytest.fixture(scope="module")
def identified(excitation: tuple[Synthetic, Path], tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """``identify EARTH LOG --experiment rigid_arm_prototype_pd.yaml`` through the command line."""
    _, log = excitation
    results = tmp_path_factory.mktemp("results")
    rc, out = cli_stdout(["identify", str(EARTH), str(log), "--experiment", str(PROTOTYPE_PD), "--results", str(results), "--json", "--no-progress"])
    assert rc == 0
    folder = Path(json.loads(out)["run_dir"])
    return folder, json.loads((folder / "identification.json").read_text())


def _truth(syn: Synthetic, name: str) -> float:
    return TRUE_DELAY if name == "delay" else syn.truth.get(name, 0.0)


def test_identified_parameters_hold_the_truth_within_their_intervals(excitation: tuple[Synthetic, Path], identified: tuple[Path, dict]) -> None:
    syn, _ = excitation
    rows = {r["parameter"]: r for r in identified[1]["parameters"]}
    found = {name: r for name, r in rows.items() if r["identifiable"]}
    assert {"m1", "m2", "J2yy", "Ih2", "cv1", "cv2", "fc1", "fc2", "delay"} <= set(found)
    for name, r in found.items():
        assert abs(r["identified"] - _truth(syn, name)) <= r["interval"], (name, r, _truth(syn, name))
        assert r["interval"] < abs(r["identified"]), name
    # Negative control: each deviation the design lacks is found, far outside its interval.
    for name in ("m2", "J2yy", "cv1", "cv2", "fc1", "fc2", "delay"):
        r = found[name]
        assert abs(r["identified"] - r["design"]) > 10 * r["interval"], (name, r)
    assert found["m2"]["relative_change"] == pytest.approx(0.07, abs=found["m2"]["relative_interval"] * 1.07 + 1e-12)


def test_what_the_motion_cannot_separate_is_flagged_not_reported(identified: tuple[Path, dict]) -> None:
    """J1yy and Ih1 both add only to the inertia about joint 1: one is held, the other carries the sum."""
    data = identified[1]
    rows = {r["parameter"]: r for r in data["parameters"]}
    held = [n for n in ("J1yy", "Ih1") if not rows[n]["identifiable"]]
    assert len(held) == 1
    assert rows[held[0]]["identified"] is None and "unidentifiable" in rows[held[0]]["note"]
    kept = ({"J1yy", "Ih1"} - set(held)).pop()
    assert held[0] in rows[kept]["note"]
    for name in ("J1xx", "J1zz", "J2xx", "J2zz", "M1", "r1"):
        assert name in data["not_identifiable_from_planar_motion"] and name not in rows


def test_the_as_built_system_file(identified: tuple[Path, dict]) -> None:
    folder, data = identified
    built, design = load_system(folder / "as_built.yaml"), load_system(folder / "design.yaml")
    rows = {r["parameter"]: r for r in data["parameters"]}
    assert built.value("m2") == rows["m2"]["identified"]
    assert built.value("fc1") == rows["fc1"]["identified"] and not design.has("fc1")
    # Physically consistent: J2zz moved by exactly what J2yy did (the mass moved along the link).
    assert built.value("J2zz") - design.value("J2zz") == pytest.approx(built.value("J2yy") - design.value("J2yy"), rel=1e-12)
    assert built.value("J1xx") == design.value("J1xx")
    html = (folder / "sysid_report.html").read_text()
    assert '<script src="plotly.min.js"></script>' in html and "cdn.plot.ly" not in html
    assert (folder / "plotly.min.js").stat().st_size > 1e6 and (folder / "fit.png").exists()
    assert data["fit"]["seconds"] > 0 and data["fit"]["residual_rms_rad"]["q1"] < 2e-4


def test_pi_groups_against_the_flight_arm_ranked_by_effect(identified: tuple[Path, dict]) -> None:
    flight = identified[1]["flight"]
    rows = {r["group"]: r for r in flight["pi_groups"]}
    ranked = [r for r in flight["pi_groups"] if r["rank"]]
    assert ranked[0]["group"] == "Pi_m2", [r["group"] for r in ranked[:3]]
    assert [r["effect_q_hat_rad"] for r in ranked] == sorted((r["effect_q_hat_rad"] for r in ranked), reverse=True)
    assert abs(rows["Pi_m2"]["relative_deviation"] - 0.07) * abs(rows["Pi_m2"]["flight"]) <= rows["Pi_m2"]["interval"] + 1e-9
    assert rows["Pi_fc1"]["flight"] == 0 and rows["Pi_fc1"]["as_built"] > 0  # friction the flight arm lacks
    assert "Pi_delay" in rows and rows["Pi_delay"]["effect_q_hat_rad"] > 0


def test_compensation_from_the_identified_model(identified: tuple[Path, dict]) -> None:
    """Eq. 25 from the identified model makes the identified prototype move as the flight arm; without it, it does not.
    The check runs with the identified delay (issue 23), which Eq. 25 does not remove; without it, Eq. 25 is exact."""
    comp = identified[1]["flight"]["compensation"]
    exact, held, none = comp["compensated_every_step_without_delay"], comp["compensated"], comp["uncompensated"]
    assert comp["delay_s"] == pytest.approx(TRUE_DELAY, rel=0.2)
    assert exact["channels"]["q"]["relative"] < 1e-8 and exact["channels"]["qd"]["relative"] < 1e-8
    assert not none["motion_equivalent"] and none["channels"]["q"]["relative"] > 1e-3
    assert held["channels"]["q"]["relative"] < 0.5 * none["channels"]["q"]["relative"]
    assert comp["compensated_every_step"]["channels"]["q"]["relative"] > 1e3 * exact["channels"]["q"]["relative"]  # the delay's part
    # The actuators deliver the compensation effort: the torques differ, and the verdict says so.
    assert not exact["equivalent"] and "compensation effort" in exact["verdict"]


@pytest.fixture(scope="module")
def prediction(identified: tuple[Path, dict], tmp_path_factory: pytest.TempPathFactory) -> tuple[Prediction, Synthetic]:
    recipe = load_recipe(RECIPES / "rigid_arm_earth_pd_run.yaml")
    syn = make_log(recipe)
    pred = predict(load_experiment(PROTOTYPE_PD), syn.log, load_identified(identified[0]), samples=8, seed=0)
    return pred, syn


def test_predicted_moon_trajectory_within_its_bound(prediction: tuple[Prediction, Synthetic], tmp_path: Path) -> None:
    from equiv_bench.identify.output import write_prediction

    pred, _ = prediction
    assert all(pred.within.values()), {c: float((pred.error[c] / pred.bound[c]).max()) for c in pred.bound}
    assert not pred.result.equivalent, "the built prototype is not an exact copy: the verdict must say so"
    assert "Pi_m2" in pred.result.verdict.text
    assert pred.error["q"].max() > 1e-3, "the deviation is real, not noise"
    folder = write_prediction(pred, tmp_path)
    data = json.loads((folder / "prediction.json").read_text())
    assert data["prediction"]["within_bound"] is True and (folder / "prediction.png").exists()
    header = next(line for line in (folder / "prediction.csv").read_text().splitlines() if not line.startswith("#"))
    assert header.startswith("t [s],q1 [rad],q1_bound [rad],q1_simulated [rad]")


def test_a_different_prototype_falls_outside_the_bound(prediction: tuple[Prediction, Synthetic]) -> None:
    """Negative control: the log of an arm built otherwise (m2 +14%) against the bound of the identified one."""
    pred, _ = prediction
    recipe = load_recipe(RECIPES / "rigid_arm_earth_pd_run.yaml")
    other = recipe.model_copy(update={"as_built": recipe.as_built.model_copy(update={"errors": {"m2": 0.14, "J2yy": -0.05, "J2zz": -0.05}})})
    syn = make_log(other)
    _, error = measured_against_flight(pred.prepared, pred.result.trajectories["system1"], syn.log, pred.identified)
    assert np.any(error["q"] > pred.bound["q"])


def test_a_noisy_log_flags_friction_unidentifiable(excitation: tuple[Synthetic, Path], identified: tuple[Path, dict]) -> None:
    """With 10 mrad of encoder noise a short log cannot tell the joint-2 friction from 0: flagged, held at the design's 0, no number."""
    recipe = load_recipe(RECIPES / "rigid_arm_earth_excitation.yaml")
    noisy = recipe.model_copy(update={"duration": "2 s", "sensors": Sensors(q=SensorSpec(rate="500 Hz", noise="1e-2 rad"), qd=SensorSpec(noise="2e-3 rad/s"))})
    syn = make_log(noisy)
    result = identify(syn.design, [syn.log], parse_free("cv2,fc2", syn.design, [syn.log]))
    flagged = [e for e in result.estimates if not e.identifiable]
    assert flagged and {e.unknown.name for e in flagged} <= {"cv2", "fc2"}
    for e in flagged:
        row = e.to_dict()
        assert row["identified"] is None and row["held_at"] == 0.0
        assert result.as_built.get(e.unknown.name, 0.0) == 0.0
        assert "wider than the value" in e.note
    good = {r["parameter"]: r for r in identified[1]["parameters"]}
    assert all(good[e.unknown.name]["identifiable"] for e in flagged), "the well-excited, low-noise log identifies them"


def test_a_payload_is_identified_and_its_inertia_flagged_with_the_link_s() -> None:
    """A 0.3 kg payload at the tip the design lacks: its mass is found; its inertia and link 2's J_yy
    act only together (both add to the inertia about joint 2 alone), so one is held and the other carries the sum."""
    recipe = load_recipe(RECIPES / "rigid_arm_earth_excitation.yaml")
    built = recipe.as_built.model_copy(update={"errors": {"m2": 0.07}, "set": {"mp": "0.3 kg", "Jp": "0.002 kg*m^2"}})
    syn = make_log(recipe.model_copy(update={"duration": "2 s", "as_built": built}))
    result = identify(syn.design, [syn.log], parse_free("m2,mp,J2yy,Jp,delay", syn.design, [syn.log]))
    est = {e.unknown.name: e for e in result.estimates}
    for name in ("m2", "mp", "delay"):
        assert est[name].identifiable and abs(est[name].value - _truth(syn, name)) <= est[name].interval, name
    assert not est["Jp"].identifiable and "J2yy" in est["Jp"].note and "Jp" in est["J2yy"].note
    together = est["J2yy"].value + est["Jp"].value
    assert abs(together - (syn.truth.value("J2yy") + syn.truth.value("Jp"))) <= est["J2yy"].interval


# ------------------------------------------------------------------ the pages (issue 16)
@pytest.fixture(scope="module")
def browser() -> object:
    from pages import browser_fixture

    yield from browser_fixture()


@pytest.mark.browser
def test_identify_and_predict_pages_render(browser: object, identified: tuple[Path, dict], prediction: tuple[Prediction, Synthetic], tmp_path: Path) -> None:
    """Each folder's report.html in Chromium: the headline, the unidentifiable flag, images loaded, no JS error, 1280 px."""
    from pages import assert_rendered, open_page

    from equiv_bench.identify.output import write_prediction

    folder, _ = identified
    r = open_page(browser, folder / "report.html")
    assert_rendered(r, words=["IDENTIFIED", "unidentifiable", "Pi_m2", "Compensation (Eq. 25)"])
    assert all((folder / link).is_file() for link in r.links), r.links
    pred_folder = write_prediction(prediction[0], tmp_path)
    r = open_page(browser, pred_folder / "report.html")
    assert_rendered(r, words=["BOUND HOLDS", "PROTOTYPE NOT EQUIVALENT", "max error / bound"])
    index = open_page(browser, tmp_path / "index.html")
    assert "predict" in index.text and index.errors == []


def _cut(log: Log, start: float, end: float) -> Log:
    def part(c: Channel) -> Channel:
        keep = (c.t >= start) & (c.t <= end)
        return Channel(c.t[keep], c.values[keep])

    return dataclasses.replace(log, q=part(log.q), tau=part(log.tau), qd=None if log.qd is None else part(log.qd))


@pytest.mark.parametrize("case", ["short", "long", "another experiment", "another start"])
def test_a_log_that_is_not_of_the_experiment_is_one_error(prediction: tuple[Prediction, Synthetic], identified: tuple[Path, dict], case: str) -> None:
    """A log shorter than the experiment, much longer (another motion), or a run of another experiment
    was judged and written ("OUTSIDE the bound, ratio 1664"): now one error naming the log."""
    from equiv_bench.errors import InputError

    exp = load_experiment(PROTOTYPE_PD)
    log = prediction[1].log
    duration = log.q.t[-1]
    if case == "short":
        log, words = _cut(log, 0.0, 0.6 * duration), "a log that covers the experiment"
    elif case == "long":
        longer = Channel(np.concatenate([log.q.t, log.q.t[1:] + duration]), np.concatenate([log.q.values, log.q.values[1:]]))
        torque = Channel(np.concatenate([log.tau.t, log.tau.t[1:] + duration]), np.concatenate([log.tau.values, log.tau.values[1:]]))
        log, words = dataclasses.replace(log, q=longer, tau=torque, qd=None), "a different motion"
    elif case == "another experiment":
        log, words = dataclasses.replace(log, meta={"experiment": "rigid_arm_sliding_mode"}), "a log of the experiment rigid_arm_prototype_pd"
    else:  # the same span, started elsewhere: judged before, its gap blamed on the identified pi groups
        moved = Channel(log.q.t, log.q.values + np.array([0.4, -0.3]))
        log, words = dataclasses.replace(log, q=moved, qd=None), "the experiment's start"
    with pytest.raises(InputError, match=words):
        predict(exp, log, load_identified(identified[0]), samples=2, seed=0)


def test_predict_check_fails_a_log_outside_the_bound(identified: tuple[Path, dict], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`predict` exited 0 with 'OUTSIDE the bound'; with --check (as run's) a script can tell: exit 1."""
    recipe = load_recipe(RECIPES / "rigid_arm_earth_pd_run.yaml")
    other = recipe.model_copy(update={"as_built": recipe.as_built.model_copy(update={"errors": {"m2": 0.14, "J2yy": -0.05, "J2zz": -0.05}})})
    log = tmp_path / "other.csv"
    write_log(log, make_log(other).log)
    argv = ["predict", str(PROTOTYPE_PD), str(log), "--identified", str(identified[0]), "--samples", "2", "--results", str(tmp_path / "r"), "--no-progress", "--json"]
    assert main([*argv, "--check"]) == 1
    assert json.loads(capsys.readouterr().out)["prediction"]["within_bound"] is False


@pytest.fixture(scope="module")
def offset_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The excitation with joint 2's encoder zeroed 2 mrad off (the issue's case), 4 s."""
    recipe = load_recipe(RECIPES / "rigid_arm_earth_excitation.yaml")
    built = recipe.as_built.model_copy(update={"set": {**recipe.as_built.set, "q2_offset": "2 mrad"}})
    syn = make_log(recipe.model_copy(update={"duration": "4 s", "as_built": built}))
    return write_log(tmp_path_factory.mktemp("offset") / "offset.csv", syn.log, ("test",))


def test_an_offset_the_fit_lacks_is_named_not_reported_as_identified(offset_log: Path, tmp_path: Path) -> None:
    """Without the offset among the unknowns the model cannot explain the log, and the banner says why."""
    rc, out = cli_stdout(["identify", str(EARTH), str(offset_log), "--results", str(tmp_path), "--json", "--no-progress"])
    assert rc == 0
    a = json.loads(out)["assessment"]
    assert not a["explained"], a
    assert "encoder offset" in a["likely_cause"], a


def test_an_offset_among_the_unknowns_is_identified(offset_log: Path, tmp_path: Path) -> None:
    """The negative control of the one above: with q2_offset free the same log is explained and the offset found."""
    rc, out = cli_stdout(["identify", str(EARTH), str(offset_log), "--unknowns", "auto,q2_offset", "--results", str(tmp_path), "--json", "--no-progress"])
    assert rc == 0
    data = json.loads(out)
    assert data["assessment"]["explained"], data["assessment"]
    (off,) = [p for p in data["parameters"] if p["parameter"] == "q2_offset"]
    assert abs(off["identified"] - 0.002) <= off["interval"] and off["interval"] < 0.001


def test_a_log_in_degrees_labelled_radians_is_one_error_at_once(excitation: tuple[Synthetic, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, log = excitation
    text = log.read_text().splitlines()
    header_at = next(i for i, line in enumerate(text) if line.startswith("t ["))
    rows = [",".join(f"{float(c) * 57.29578:.6f}" if 1 <= k <= 2 and c else c for k, c in enumerate(line.split(","))) for line in text[header_at + 1 :]]
    bad = tmp_path / "degrees.csv"
    bad.write_text("\n".join([text[header_at], *rows]) + "\n")
    rc = main(["identify", str(EARTH), str(bad), "--results", str(tmp_path / "r"), "--no-progress"])
    captured = capsys.readouterr()
    assert rc == 2 and "column q" in captured.err and "[deg]" in captured.err and "Traceback" not in captured.err, captured.err
    assert "iteration" not in captured.out + captured.err  # refused before the fit, not after it


def test_a_50_hz_log_is_refused_before_the_fit(excitation: tuple[Synthetic, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's 50 Hz log: its commands, held between stamps 20 ms apart, are not what the arm got."""
    syn, _ = excitation
    lg = syn.log
    every_q = round(0.02 / lg.q.period)  # every 20 ms: 50 Hz
    every_u = round(0.02 / lg.tau.period)
    slow = Log(lg.source, Channel(lg.q.t[::every_q], lg.q.values[::every_q]), Channel(lg.tau.t[::every_u], lg.tau.values[::every_u]))
    path = write_log(tmp_path / "slow.csv", slow, ("50 Hz",))
    rc = main(["identify", str(EARTH), str(path), "--results", str(tmp_path / "r"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and "50 Hz" in err and "Traceback" not in err, err


# ------------------------------------------------------------------ the prediction's page (issue 26)
@pytest.mark.browser
def test_prediction_page_shows_both_badges(browser: object, prediction: tuple[Prediction, Synthetic], identified: tuple[Path, dict], tmp_path: Path) -> None:
    """Two findings apart: the bound holds (green, with its margin) and the prototype is not equivalent (neutral, Pi_m2 named);
    the compared strip with both gravities and the versions; the identification used named and linked; sysid's report offline."""
    import mujoco

    from equiv_bench.identify.output import write_prediction

    folder = write_prediction(prediction[0], tmp_path / "results", identified[0])
    page = browser.new_page(viewport={"width": 1280, "height": 900})  # type: ignore[attr-defined]
    page.goto((folder / "report.html").as_uri(), wait_until="load")
    badges = page.eval_on_selector_all("#verdict .badge", "bs => bs.map(b => [b.innerText, getComputedStyle(b).backgroundColor])")
    assert len(badges) == 2, badges
    (bound, bound_colour), (proto, proto_colour) = badges
    assert bound.startswith("BOUND HOLDS") and "margin 0.9" in bound and bound_colour == "rgb(27, 127, 59)", badges
    assert proto.startswith("PROTOTYPE NOT EQUIVALENT") and "Pi_m2 +7" in proto and proto_colour not in ("rgb(27, 127, 59)", "rgb(179, 38, 30)"), badges
    strip = page.inner_text("#compared")
    assert "g = 1.640 m/s²" in strip and "g = 9.810 m/s²" in strip and f"MuJoCo {mujoco.__version__}" in strip
    links = page.eval_on_selector_all("#compared a", "as => as.map(a => a.getAttribute('href'))")
    assert any("identify-" in link for link in links), links
    assert (folder / links[0]).resolve() == (identified[0] / "report.html").resolve()
    page.close()
    data = json.loads((folder / "prediction.json").read_text())
    assert data["identification"]["run_id"] == identified[0].name and data["outcome"]["bound"]["head"] == "BOUND HOLDS"
    assert 0.9 < data["outcome"]["largest_error_over_bound"] < 1.0
    index = (tmp_path / "results" / "index.html").read_text()
    assert "bound holds" in index
    sysid = (identified[0] / "sysid_report.html").read_text()
    assert "fonts.googleapis.com" not in sysid and "designed at 0" in sysid  # offline at once; no 1e9 % change of a friction designed at 0
