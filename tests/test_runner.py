"""The experiment runner on the shipped experiments: equivalence to rounding, the paper's
figures in shape, the negative control, and the run folder."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS

from equiv_bench.cli import main
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import RunResult, run
from equiv_bench.output.report import write_run

RIGID_EQUIVALENT = ["rigid_arm_sliding_mode", "rigid_arm_pid"]


@pytest.fixture(scope="module")
def results() -> dict[str, RunResult]:
    names = [*RIGID_EQUIVALENT, "rigid_arm_negative_control"]
    return {n: run(load_experiment(EXPERIMENTS / f"{n}.yaml")) for n in names}


@pytest.mark.parametrize("name", RIGID_EQUIVALENT)
def test_rigid_experiments_agree_to_rounding(results: dict[str, RunResult], name: str) -> None:
    """With steps and sample periods scaled by the time scale, q_hat agrees to 1e-9 max abs."""
    r = results[name]
    assert r.comparison.max_error("q") <= 1e-9
    assert r.equivalent
    assert r.differing == []


def test_negative_control_fails_by_a_wide_margin(results: dict[str, RunResult]) -> None:
    """M2 10% off: not equivalent, the error is orders of magnitude above the tolerance, Pi_M2 named."""
    r = results["rigid_arm_negative_control"]
    assert not r.equivalent
    assert r.comparison.max_error("q") > 1e4 * r.prepared.experiment.tolerance
    assert [m.name for m in r.differing] == ["M2"]
    assert r.differing[0].relative == pytest.approx(0.10, rel=1e-9)  # relative to system 1


def test_fig3_moon_run_lasts_4_66_times_the_earth_run(results: dict[str, RunResult]) -> None:
    """Fig. 3: the joints reach (pi/2, -pi/2); the Moon run lasts 1/time-scale (about 4.66) times longer."""
    r = results["rigid_arm_sliding_mode"]
    t1, t2 = r.trajectories["system1"].t, r.trajectories["system2"].t
    np.testing.assert_allclose(r.trajectories["system2"].q[-1], [np.pi / 2, -np.pi / 2], atol=1e-3)
    assert t2[-1] == pytest.approx(5.0, abs=r.prepared.sides["system2"].timestep)
    assert t1[-1] / t2[-1] == pytest.approx(1 / r.prepared.scales.time, rel=1e-9)
    assert t1[-1] / t2[-1] == pytest.approx(4.66, rel=0.01)  # paper rounding, docs/paper_errata.md


def test_fig4_moon_torque_is_28_46_times_earth_torque(results: dict[str, RunResult]) -> None:
    """Fig. 4: at matching tau the Moon torque is the torque scale (about 28.46) times the Earth torque."""
    r = results["rigid_arm_sliding_mode"]
    u1, u2 = r.trajectories["system1"].u, r.trajectories["system2"].u
    big = np.abs(u2) > 1e-3 * np.abs(u2).max()
    ratio = u1[big] / u2[big]
    np.testing.assert_allclose(ratio, 1 / r.prepared.scales.torque, rtol=1e-8)
    assert 1 / r.prepared.scales.torque == pytest.approx(28.46, rel=0.01)


def test_unscaled_step_error_is_set_by_the_integrator(tmp_path: Path) -> None:
    """The same step in seconds on both systems: the error is integrator error, first order in h."""
    base = yaml.safe_load((EXPERIMENTS / "rigid_arm_sliding_mode.yaml").read_text())
    errors = []
    for h in ("2e-4 s", "1e-4 s"):
        data = base | {"simulation": {"timestep": {"seconds": h}}, "system1": str(EXPERIMENTS / "systems/rigid_arm_moon.yaml"),
                       "system2": {"design": str(EXPERIMENTS / "designs/rigid_arm_earth.yaml")}}  # fmt: skip
        path = tmp_path / f"unscaled_{h[:4]}.yaml"
        path.write_text(yaml.safe_dump(data))
        errors.append(run(load_experiment(path)).comparison.max_error("q"))
    assert errors[0] > 1e-6, "an unscaled step should not reproduce the scaled-step agreement"
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.15), errors  # (semi-implicit) Euler is first order


def test_run_folder_contents_and_no_overwrite(results: dict[str, RunResult], tmp_path: Path) -> None:
    """report.json holds the verdict, errors, scales and pi groups; a second run gets a new folder."""
    r = results["rigid_arm_negative_control"]
    first, second = write_run(r, tmp_path), write_run(r, tmp_path)
    assert first != second and first.exists() and second.exists()
    report = json.loads((first / "report.json").read_text())
    assert report["equivalent"] is False and report["expectation_met"] is True
    assert {"q", "qd", "torque"} <= set(report["errors"])
    assert report["differing_groups"][0]["group"] == "Pi_M2"
    assert report["scale_factors"]["system1_over_system2"]["time"] == pytest.approx(4.638, rel=1e-3)
    assert {g["name"] for g in report["pi_groups"]["system1"]} >= {"Pi_g", "Pi_M2"}
    assert "mujoco" in report["versions"]
    assert report["systems"]["system2"]["gain_units"] == {"lambda": "s^-1", "K": "s^-2", "Delta": "s^-1"}
    for f in ("trajectories.npz", "angles.svg", "torques.svg", "torques_dimensional.svg", "error.svg", "system1.xml", "system2.xml"):
        assert (first / f).is_file(), f
    assert not list(first.glob("*.csv")), "CSV files are opt-in (output.csv or run --csv)"
    on_disk = {p.name: p.stat().st_size for p in first.iterdir() if p.name != "report.json"}
    assert {k: v for k, v in report["written"].items() if k != "report.json"} == on_disk  # the report lists what was written
    npz = np.load(first / "trajectories.npz")
    np.testing.assert_array_equal(npz["system1/q"], r.trajectories["system1"].q)
    assert not list(tmp_path.rglob("*.partial"))


def test_csv_files_are_opt_in(results: dict[str, RunResult], tmp_path: Path) -> None:
    """`write_run(csv=True)` (run --csv, or output.csv) adds one CSV per system whose angle column is the run's q."""
    r = results["rigid_arm_negative_control"]
    folder = write_run(r, tmp_path, csv=True)
    assert sorted(p.name for p in folder.glob("*.csv")) == ["system1.csv", "system2.csv"]
    with (folder / "system2.csv").open() as f:
        header = f.readline().strip().split(",")
        first_row = [float(x) for x in f.readline().split(",")]
    assert header[:3] == ["t_s", "tau", "q_hat_1"]
    assert first_row[2] == r.trajectories["system2"].q[0, 0]
    assert set(json.loads((folder / "report.json").read_text())["written"]) >= {"system1.csv", "system2.csv"}


def test_cli_run_prints_paths_and_checks_expectation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`equiv-bench run --check` prints the verdict and the report path; exit 0 when as expected."""
    rc = main(["run", str(EXPERIMENTS / "rigid_arm_negative_control.yaml"), "--results", str(tmp_path), "--check"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "NOT EQUIVALENT" in out and "Pi_M2" in out and "report.json" in out


@pytest.fixture(scope="module")
def flexible() -> RunResult:
    return run(load_experiment(EXPERIMENTS / "flexible_link_pd.yaml"))


def test_flexible_link_pair_agrees_to_1e_7(flexible: RunResult) -> None:
    """VI.B with scaled steps: joint angles, tip position and deflection agree to 1e-7 nondimensional."""
    errors = flexible.comparison.errors
    assert errors["q"].max_abs <= 1e-7
    assert errors["tip"].max_abs <= 1e-7 and errors["deflection"].max_abs <= 1e-7
    assert flexible.equivalent and flexible.differing == []


def test_figs_5_to_7_scale_time_length_torque(flexible: RunResult) -> None:
    """Figs. 5-7: Moon time = 5.85 x Earth time, lengths x 5.70, torques x 32.51 at matching tau."""
    t1, t2 = flexible.trajectories["system1"], flexible.trajectories["system2"]
    sc = flexible.prepared.scales
    assert t2.t[-1] / t1.t[-1] == pytest.approx(sc.time, rel=1e-9)
    assert sc.time == pytest.approx(5.85, rel=5e-3)
    assert sc.length == pytest.approx(5.70, rel=5e-3)
    assert sc.torque == pytest.approx(32.51, rel=5e-3)
    np.testing.assert_allclose(t2.tip, t1.tip * sc.length, atol=1e-9 * sc.length)
    np.testing.assert_allclose(t2.deflection, t1.deflection * sc.length, atol=1e-9 * sc.length)
    np.testing.assert_allclose(t2.u, t1.u * sc.torque, atol=1e-8 * np.abs(t2.u).max())
    assert np.abs(t1.deflection[:, 1:]).max() > 1e-3, "the step should excite visible bending in both planes"
