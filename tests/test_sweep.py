"""Monte Carlo tolerance sweeps: seeded, bit-identical on every executor (serial, local, process
pool, dask LocalCluster); the native-PD path equal to the Python loop; yield and files; bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS
from test_sensitivity import trimmed_yaml

from equiv_bench.cli import main
from equiv_bench.experiment.files import Experiment, load_experiment
from equiv_bench.experiment.runner import load_side, prepare
from equiv_bench.models import build_spec, build_xml
from equiv_bench.similitude.system import System
from equiv_bench.tolerances.draws import as_built, draw_values, tolerance_specs
from equiv_bench.tolerances.runs import BATCH, LOOP, NATIVE, Chunk, RunContext, run_chunk, run_path
from equiv_bench.tolerances.sweep import sweep

TOLERANCES = {
    "system": "system2",
    "samples": 200,
    "seed": 1,
    "parameters": {
        "m2": {"distribution": "uniform", "relative": 0.005},
        "M2": {"distribution": "uniform", "absolute": "2 g"},
        "Ih1": {"distribution": "normal", "relative": 0.02},
        "l1": {"distribution": "normal", "absolute": "0.3 mm"},
    },
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("sweep")


@pytest.fixture(scope="module")
def short(folder: Path) -> Experiment:
    """The shipped PD tolerance experiment cut to tau = 1.5 (CI time); 200 samples kept."""
    return load_experiment(trimmed_yaml(folder, duration={"tau": 1.5}, tolerance=1e-4))


@pytest.fixture(scope="module")
def short_sliding(folder: Path) -> Experiment:
    """The sliding-mode tolerance experiment (a vectorised law on the batch) cut to tau = 1.5."""
    sub = folder / "sliding"
    sub.mkdir(exist_ok=True)
    return load_experiment(trimmed_yaml(sub, "rigid_arm_sliding_mode_tolerances.yaml", duration={"tau": 1.5}, tolerance=1e-4))


@pytest.mark.parametrize("which", ["pd", pytest.param("sliding_mode", marks=pytest.mark.slow)])
def test_200_samples_identical_on_every_executor(short: Experiment, short_sliding: Experiment, which: str) -> None:
    """Must-show: a 200-sample sweep gives identical arrays on serial, the local default, a process pool, dask at a
    scheduler and dask with no scheduler (a local cluster): for the native PD path and a vectorised law."""
    distributed = pytest.importorskip("distributed")
    exp = short if which == "pd" else short_sliding
    results = {kind: sweep(exp, samples=200, executor=kind, progress=False) for kind in ("serial", "local", "process")}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        results["dask"] = sweep(exp, samples=200, executor="dask", scheduler=cluster.scheduler_address, progress=False)
    if which == "sliding_mode":
        results["dask, local cluster"] = sweep(exp, samples=200, executor="dask", progress=False)
    ref = results["serial"]
    assert len(ref.deviation) == 200
    assert 0 < ref.yield_fraction < 1
    for kind, r in results.items():
        assert np.array_equal(r.values, ref.values), kind
        assert np.array_equal(r.deviation, ref.deviation), kind
        assert np.array_equal(r.per_joint, ref.per_joint), kind
        for c in ("q", "qd", "torque"):
            assert np.array_equal(r.channels[c], ref.channels[c]), (kind, c)
        assert r.nominal_deviation == ref.nominal_deviation
    assert results["dask"].executor.startswith("dask")
    assert results["local"].executor.startswith("local: this process, mujoco.batch")
    assert ref.path == (NATIVE if which == "pd" else BATCH)
    if which == "sliding_mode":
        assert results["dask, local cluster"].executor.startswith("dask: local cluster")


def test_any_executor_instance_works(short: Experiment) -> None:
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=2) as pool:
        a = sweep(short, samples=12, executor=pool, progress=False)
    b = sweep(short, samples=12, executor="serial", progress=False)
    assert np.array_equal(a.deviation, b.deviation)
    assert a.executor == "custom: ThreadPoolExecutor"


def test_seeded_draws(short: Experiment) -> None:
    """Same seed: the same draws; sample i does not depend on the sweep's size; another seed differs."""
    params = tolerance_specs(short, prepare(short).sides["system2"])
    a, b = draw_values(params, 200, 1), draw_values(params, 200, 1)
    assert np.array_equal(a, b)
    assert np.array_equal(draw_values(params, 50, 1), a[:50])
    assert not np.array_equal(draw_values(params, 200, 2), a)
    nominal = np.array([p.nominal for p in params])
    width = np.array([p.width * (abs(p.nominal) if p.relative else 1) for p in params])
    for j, p in enumerate(params):
        dev = a[:, j] - nominal[j]
        if p.distribution == "uniform":
            assert np.all(np.abs(dev) <= width[j] * (1 + 1e-12))
            assert np.max(np.abs(dev)) > 0.9 * width[j]
        else:
            assert np.std(dev) == pytest.approx(width[j], rel=0.2)


def _models_equal(a: mujoco.MjModel, b: mujoco.MjModel) -> list[str]:
    out = []
    for name in dir(a):
        if name.startswith("_"):
            continue
        x = getattr(a, name)
        if isinstance(x, np.ndarray) and not np.array_equal(x, getattr(b, name)):
            out.append(name)
    return out


def test_sampled_plant_is_what_load_side_builds(short: Experiment) -> None:
    """as_built() equals load_side with ``set`` (values, MJCF); the MjSpec compile equals the MJCF's."""
    prepared = prepare(short)
    side = prepared.sides["system2"]
    params = tolerance_specs(short, side)
    row = draw_values(params, 3, 7)[2]
    values = {p.name: float(v) for p, v in zip(params, row, strict=True)}
    mine = as_built(side.plant, side.nominal, values)
    sets = {n: f"{v!r} {p.unit}" for (n, v), p in zip(values.items(), params, strict=True)}
    _, theirs = load_side(short.system2.model_copy(update={"set": sets}), short, "system2")
    assert mine.values() == theirs.values()
    assert build_xml(mine) == build_xml(theirs)
    assert _models_equal(build_spec(mine).compile(), mujoco.MjModel.from_xml_string(build_xml(theirs))) == []


def _native_vs_loop(exp: Experiment, plants: dict[str, list[System]] | None = None) -> float:
    prepared = prepare(exp)
    worst = 0.0
    for label in ("system1", "system2"):
        assert run_path(prepared, label) == NATIVE
        side = prepared.sides[label]
        ps = tuple((plants or {}).get(label, [side.plant]))
        fast = run_chunk(Chunk(RunContext(prepared, label, NATIVE), ps, 2))
        loop = run_chunk(Chunk(RunContext(prepared, label, LOOP), ps, 1))
        for a, b in zip(fast, loop, strict=True):
            assert np.array_equal(a.tau, b.tau)  # type: ignore[arg-type]
            worst = max(worst, float(np.max(np.abs(a.q - b.q))))  # type: ignore[operator]
    return worst


def test_native_pd_path_equals_the_python_loop(short: Experiment, folder: Path) -> None:
    """The PD law as MuJoCo actuators (on mujoco.batch) reproduces runner.simulate_side to 1e-12 rad."""
    sub = folder / "full"
    sub.mkdir(exist_ok=True)
    full = load_experiment(trimmed_yaml(sub, duration={"system2": "5 s"}))
    side = prepare(full).sides["system2"]
    sample = as_built(side.plant, side.nominal, {"m2": side.plant.value("m2") * 1.01, "l1": side.plant.value("l1") * 0.99})
    assert _native_vs_loop(full, {"system2": [side.plant, sample]}) <= 1e-12


def test_native_pd_with_min_jerk_damping_and_torque_limit(folder: Path) -> None:
    """A moving reference (ctrl = q_ref + Kd/Kp qd_ref), joint damping (implicit in both) and an active torque limit."""
    sub = folder / "mj"
    sub.mkdir(exist_ok=True)
    path = trimmed_yaml(
        sub,
        system2={"design": str(EXPERIMENTS / "designs/rigid_arm_earth.yaml"), "set": {"cv1": "0.5 kg*m^2/s", "cv2": "0.3 kg*m^2/s"}},
        reference={"min_jerk": {"start": [0, 0], "goal": ["pi/2", "-pi/2"], "duration": {"system2": "0.5 s"}}},
        controller={"kind": "pd", "designed_on": "system2", "gains": {"Kp": "400 N*m/rad", "Kd": "60 N*m*s/rad", "tau_max": "30 N*m"}},
        duration={"system2": "1 s"},
    )
    assert _native_vs_loop(load_experiment(path)) <= 1e-12


def test_native_pd_on_the_flexible_link(folder: Path) -> None:
    sub = folder / "flex"
    sub.mkdir(exist_ok=True)
    exp = load_experiment(trimmed_yaml(sub, "flexible_link_pd.yaml", duration={"system1": "0.2 s"}))
    assert _native_vs_loop(exp) <= 1e-12


@pytest.mark.parametrize("name", ["rigid_arm_sliding_mode.yaml", "rigid_arm_pid.yaml", "rigid_arm_friction_compensated.yaml"])
def test_other_shipped_laws_run_vectorised_on_the_batch(name: str) -> None:
    prepared = prepare(load_experiment(EXPERIMENTS / name))
    assert run_path(prepared, "system2") != NATIVE
    assert run_path(prepared, "system2") == BATCH


def test_cli_writes_samples_summary_histogram(short: Experiment, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(
        ["sweep", short.source, "--samples", "20", "--seed", "3", "--executor", "serial", "--results", str(tmp_path), "--no-progress"]
    )
    assert rc == 0
    (run_dir,) = (tmp_path / short.name).glob("sweep-*")
    summary = json.loads((run_dir / "summary.json").read_text())
    rows = list(csv.DictReader((run_dir / "samples.csv").open()))
    assert len(rows) == 20 and summary["samples"] == 20 and summary["seed"] == 3
    dev = np.array([float(r["deviation"]) for r in rows])
    assert summary["yield"] == pytest.approx(np.mean(dev <= short.tolerances.budget)) and summary["budget_rad"] == short.tolerances.budget
    assert summary["verdict_channels"] == ["q", "qd", "torque"]  # every channel the rigid arm logs
    assert summary["verdict_yield"] == pytest.approx(np.mean([r["passes_verdict"] == "True" for r in rows]))
    assert summary["within_tolerance"] == sum(r["within_tolerance"] == "True" for r in rows)
    assert summary["throughput_steps_per_s"] > 0 and summary["executor"].startswith("serial")
    assert summary["nominal_deviation"] < 1e-12  # the undrawn prototype is equivalent to rounding
    assert (run_dir / "histogram.png").stat().st_size > 0
    assert "m2 [kg]" in rows[0]
    assert "yield" in capsys.readouterr().out


def _sweep_error(folder: Path, capsys: pytest.CaptureFixture[str], argv: tuple[str, ...] = (), **changes: object) -> str:
    path = trimmed_yaml(folder, duration={"tau": 0.5}, **changes)
    rc = main(["sweep", str(path), "--samples", "5", "--executor", "serial", "--results", str(folder / "res"), "--no-progress", *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert err.startswith("equiv-bench: error:") and "\n" not in err
    return err


def test_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    def tol(**params: object) -> dict[str, object]:
        return TOLERANCES | {"parameters": params}

    err = _sweep_error(tmp_path, capsys, tolerances=None)
    assert "tolerances" in err
    err = _sweep_error(tmp_path, capsys, tolerances=tol(nope={"relative": 0.01}))
    assert "tolerances.parameters.nope" in err and "m2" in err
    err = _sweep_error(tmp_path, capsys, tolerances=tol(M2={"absolute": "2 mm"}))
    assert "tolerances.parameters.M2.absolute" in err and "dimension" in err
    err = _sweep_error(tmp_path, capsys, tolerances=tol(J1yy={"distribution": "normal", "relative": 0.01}))
    assert "J1yy" in err and "real body" in err  # a thin link's J_yy cannot move alone
    err = _sweep_error(tmp_path, capsys, tolerances=tol(M2={"absolute": "1 kg"}))
    assert "tolerances.parameters.M2" in err and ">= 0" in err  # negative masses are not clipped
    err = _sweep_error(tmp_path, capsys, tolerances=tol(Omega={"relative": 0.01}))
    assert "Omega" in err
    err = _sweep_error(tmp_path, capsys, tolerances=tol(m2={"relative": 0.01, "absolute": "1 g"}))
    assert "relative or absolute" in err
    err = _sweep_error(tmp_path, capsys, ("--scheduler", "tcp://127.0.0.1:1"))
    assert "--scheduler" in err and "--executor dask" in err
    err = _sweep_error(tmp_path, capsys, ("--samples", "0"))
    assert "--samples" in err


def test_batched_runs_travel_as_whole_batches() -> None:
    """Local: up to BATCH_CHUNK runs in one batch on every thread (a sensitivity analysis is one batch); pools: batches per worker."""
    from equiv_bench.tolerances.executors import BATCH_CHUNK, open_executor

    with open_executor("local", threaded=True) as plan:
        assert plan.chunk_sizes(35, threaded=True) == [35]
        assert plan.chunk_sizes(2500, threaded=True) == [BATCH_CHUNK, BATCH_CHUNK, 2500 - 2 * BATCH_CHUNK]
    with open_executor("serial", threaded=True) as plan:
        assert plan.chunk_sizes(35, threaded=True) == [9, 9, 9, 8]


@pytest.mark.parametrize("deflection_tolerance", [1e-6, 1.0])
def test_a_flexible_sweeps_verdict_judges_the_deflection(tmp_path: Path, deflection_tolerance: float) -> None:
    """Earth links (system 1) built with a 5% modulus error, everything but the deflection allowed to
    differ: a 1e-6 deflection tolerance fails every sample (negative control), 1.0 passes every one."""
    tolerance = {"q": 1.0, "qd": 1.0, "torque": 1.0, "deflection": deflection_tolerance}
    tolerances = {"system": "system1", "samples": 3, "seed": 2, "budget": 1.0, "parameters": {"E": {"relative": 0.05}}}
    path = trimmed_yaml(tmp_path, "flexible_link_pd_tolerances.yaml", duration={"system1": "0.2 s"}, tolerance=tolerance, tolerances=tolerances)
    result = sweep(load_experiment(path), executor="serial", progress=False)
    summary = result.summary()
    assert summary["verdict_channels"] == ["q", "qd", "torque", "deflection"] and summary["yield"] == 1.0
    relative = result.channels["deflection"].max(axis=1) / result.scales["deflection"]
    assert np.all(relative > 1e-4)  # the modulus error bends the link differently
    assert summary["verdict_yield"] == (0.0 if deflection_tolerance < 1e-4 else 1.0)


def test_the_yield_has_its_interval_and_one_sample_no_correlation(short: Experiment) -> None:
    """A sweep's yield came without uncertainty (12 samples: '83.3%'), and one sample gave every
    parameter a correlation of 0 where it is undefined."""
    from equiv_bench.tolerances.guidance import guidance
    from equiv_bench.tolerances.metric import clopper_pearson

    result = sweep(short, samples=12, seed=1, progress=False)
    k = int(result.within.sum())
    s = result.summary()
    assert s["yield_interval"] == list(clopper_pearson(k, 12)) and s["yield_interval"][0] <= s["yield"] <= s["yield_interval"][1]
    assert s["yield_interval"][1] - s["yield_interval"][0] > 0.2  # twelve samples say little
    one = sweep(short, samples=1, seed=1, progress=False)
    assert one.summary()["yield_interval"][1] - one.summary()["yield_interval"][0] > 0.9
    assert all(p.correlation is None for p in guidance(one, 0.95, progress=False).parameters)
