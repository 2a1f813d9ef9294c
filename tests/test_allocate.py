"""Global sensitivity (Sobol indices, SALib) and tolerance allocation for a target yield: on a shortened
shipped experiment; the indices rank the parameters and a visual-only one gets none; allocation
tightens what matters, is verified by a fresh sweep, and bad input is one line, exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_sensitivity import trimmed_yaml

from equiv_bench.cli import main
from equiv_bench.experiment.files import Experiment, load_experiment
from equiv_bench.tolerances.allocate import allocate
from equiv_bench.tolerances.metric import clopper_pearson
from equiv_bench.tolerances.sobol import SobolResult, sobol

PARAMS = {
    "m2": {"distribution": "uniform", "relative": 0.01},
    "Ih1": {"distribution": "normal", "relative": 0.02},
    "r1": {"distribution": "uniform", "relative": 0.1},  # visual only: no effect on the motion
}


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory) -> Experiment:
    folder = tmp_path_factory.mktemp("alloc")
    tolerances = {"system": "system2", "samples": 50, "seed": 4, "parameters": PARAMS, "costs": {"Ih1": 2}}
    return load_experiment(trimmed_yaml(folder, duration={"tau": 1.5}, tolerance=3e-4, tolerances=tolerances))


@pytest.fixture(scope="module")
def indices(short: Experiment) -> SobolResult:
    return sobol(short, 32, executor="serial", progress=False)


def test_sobol_runs_and_confidences(indices: SobolResult) -> None:
    assert indices.runs == 32 * (3 + 2) and indices.base_samples == 32
    rows = {r["parameter"]: r for r in indices.table()}
    assert set(rows) == {"m2", "Ih1", "r1"}
    assert all(np.isfinite(r["S1_conf"]) and np.isfinite(r["ST_conf"]) for r in rows.values())
    assert rows["m2"]["S1_conf"] > 0 and rows["m2"]["ST_conf"] > 0
    assert rows["m2"]["ST"] > 0.5  # the link mass dominates the deviation
    assert rows["m2"]["ST"] > rows["Ih1"]["ST"] + rows["Ih1"]["ST_conf"]


def test_sobol_gives_a_visual_only_parameter_nothing(indices: SobolResult) -> None:
    """Negative control: r1 changes only the drawn radius, so its total index is zero (to the estimator's noise)."""
    r1 = next(r for r in indices.table() if r["parameter"] == "r1")
    assert abs(r1["ST"]) < 1e-6 and abs(r1["S1"]) <= r1["S1_conf"] + 1e-6


def test_sobol_needs_a_power_of_two(short: Experiment) -> None:
    from equiv_bench.errors import InputError

    with pytest.raises(InputError, match="power of 2"):
        sobol(short, 24, executor="serial", progress=False)


def test_clopper_pearson() -> None:
    lo, hi = clopper_pearson(95, 100)
    assert lo == pytest.approx(0.8872, abs=1e-4) and hi == pytest.approx(0.9836, abs=1e-4)
    assert clopper_pearson(0, 10)[0] == 0.0 and clopper_pearson(10, 10)[1] == 1.0


@pytest.mark.slow
def test_allocation_tightens_what_matters_and_is_verified(short: Experiment) -> None:
    result = allocate(short, target=0.9, samples=200, rounds=2, executor="serial", progress=False)
    widths = {p.name: (w, w0) for p, w, w0 in zip(result.parameters, result.widths, result.file_widths, strict=True)}
    assert all(w <= w0 * (1 + 1e-12) for w, w0 in widths.values())  # never wider than the file
    assert widths["m2"][0] < widths["m2"][1]  # the sensitive parameter is tightened
    assert widths["r1"][0] == widths["r1"][1]  # the visual-only one is not
    final = result.final
    assert final.seed != short.tolerances.seed  # a fresh sweep, not the file's draws  # type: ignore[union-attr]
    assert final.interval == clopper_pearson(int(final.result.within.sum()), 200)
    assert result.met == (final.measured >= 0.9) and result.guaranteed == (final.interval[0] >= 0.9)
    assert result.met  # the allocated widths reach the target on fresh arms
    assert result.to_dict()["tolerances"]["parameters"]["m2"]["relative"] == pytest.approx(widths["m2"][0], rel=1e-3)


def test_allocate_cli_and_bad_input(short: Experiment, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = ["allocate", short.source, "--results", str(tmp_path), "--no-progress", "--executor", "serial"]
    for argv, key in ((["--yield", "1.5"], "--yield"), (["--budget", "-1"], "--budget"), (["--samples", "3"], "--samples")):
        assert main([*base, *argv]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("equiv-bench: error:") and key in err and "\n" not in err
    (tmp_path / "file").write_text("")
    assert main(["allocate", short.source, "--results", str(tmp_path / "file"), "--no-progress"]) == 2
    assert "--results" in capsys.readouterr().err
    rc = main([*base, "--yield", "0.8", "--samples", "40", "--rounds", "1", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["verification"][0]["samples"] == 40
    assert out["met"] == (out["verification"][-1]["yield"] >= 0.8) and rc == (0 if out["met"] else 1)
    run_dir = Path(out["run_dir"])
    assert {p.name for p in run_dir.iterdir()} >= {"allocation.json", "tolerances.yaml", "samples.csv", "histogram.png", "summary.json"}


def test_costs_must_name_toleranced_parameters(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tolerances = {"system": "system2", "samples": 50, "seed": 4, "parameters": PARAMS, "costs": {"l1": 2}}
    path = trimmed_yaml(tmp_path, duration={"tau": 0.5}, tolerances=tolerances)
    assert main(["allocate", str(path), "--results", str(tmp_path / "r"), "--no-progress", "--executor", "serial"]) == 2
    err = capsys.readouterr().err
    assert "tolerances.costs.l1" in err and "m2" in err


def test_the_allocated_section_sweeps_as_it_was_verified(short: Experiment, tmp_path: Path) -> None:
    """tolerances.yaml dropped the budget: pasted into the experiment, a sweep judged against another
    budget than the allocation's. With it, sweeping the section with the verifying seed gives the
    verification's own yield."""
    import yaml

    from equiv_bench.experiment.files import experiment_from_dict
    from equiv_bench.tolerances.allocate import write_allocation
    from equiv_bench.tolerances.sweep import sweep

    result = allocate(short, target=0.8, budget=2e-3, samples=40, rounds=1, executor="serial", progress=False)
    section = yaml.safe_load((write_allocation(result, tmp_path) / "tolerances.yaml").read_text())["tolerances"]
    assert section["budget"] == 2e-3 and section["costs"] == {"Ih1": 2}
    pasted = experiment_from_dict(short.model_dump(mode="json") | {"tolerances": section}, source=short.source)
    again = sweep(pasted, progress=False)
    assert again.budget == result.budget and again.yield_fraction == result.final.measured
