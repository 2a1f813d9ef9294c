"""The sweep's deviation metric fed block by block equals compare() on whole trajectories, bit for bit
(differences and scales), on one grid and on two (either system sampled); the yield's metric reads
the joint angles, the verdict every judged channel against its own scale."""

from __future__ import annotations

import numpy as np
import pytest

from equiv_bench.experiment.compare import compare
from equiv_bench.tolerances.metric import CHANNELS, DeviationMeter, deviation


def _trajectory(tau: np.ndarray, rng: np.random.Generator, nsim: int) -> dict[str, np.ndarray]:
    """Smooth channels ``(rows, nsim, 2)`` with a per-run wobble."""
    phase = rng.uniform(0, 1, (1, nsim, 2))
    out = {"tau": tau}
    for k, c in enumerate(CHANNELS):
        out[c] = np.sin((k + 1) * tau[:, None, None] + phase) + 1e-3 * rng.standard_normal((len(tau), nsim, 2))
    return out


def _run(traj: dict[str, np.ndarray], i: int) -> dict[str, np.ndarray]:
    return {"tau": traj["tau"]} | {c: traj[c][:, i] for c in CHANNELS}


GRIDS = {
    "same": (np.linspace(0, 10, 1001), np.linspace(0, 10, 1001) * (1 + 1e-15)),
    "finer runs": (np.linspace(0, 10, 701), np.linspace(0, 10, 1301)),
    "coarser runs, shorter": (np.linspace(0, 10, 1301), np.linspace(0, 9.7, 433)),
    "runs outlast the reference": (np.linspace(0, 9.5, 951), np.linspace(0, 10, 1001)),
}


@pytest.mark.parametrize("grids", list(GRIDS))
@pytest.mark.parametrize("label", ["system1", "system2"])
@pytest.mark.parametrize("block", [1, 37, 512, 100000])
def test_meter_equals_compare(grids: str, label: str, block: int) -> None:
    rng = np.random.default_rng(3)
    tau_ref, tau_run = GRIDS[grids]
    reference = _run(_trajectory(tau_ref, rng, 1), 0)
    runs = _trajectory(tau_run, rng, 4)
    meter = DeviationMeter(reference, label, tau_run, 4)
    for start in range(0, len(tau_run), block):
        stop = min(start + block, len(tau_run))
        meter.add({"tau": tau_run[start:stop]} | {c: runs[c][start:stop] for c in CHANNELS}, final=stop == len(tau_run))
    errors, scales = meter.errors(), meter.scales()
    assert meter.same == (grids == "same")
    for i in range(4):
        c = compare(reference, _run(runs, i)) if label == "system2" else compare(_run(runs, i), reference)
        for name in CHANNELS:
            assert np.array_equal(errors[name][i], c.errors[name].per_component_max), (name, i)
            assert scales[name][i] == c.errors[name].scale, (name, i)  # system 1's: each run's own when it is system 1
        assert deviation({k: v[i] for k, v in errors.items()}) == c.errors["q"].max_abs


def test_meter_refuses_rows_off_its_grid() -> None:
    tau = np.linspace(0, 1, 11)
    meter = DeviationMeter({"tau": tau, "q": np.zeros((11, 2))}, "system2", tau, 1)
    with pytest.raises(ValueError, match="grid"):
        meter.add({"tau": tau[:5] + 1e-3, "q": np.zeros((5, 1, 2))})
    with pytest.raises(ValueError, match="rows fed"):
        meter.errors()


def test_the_verdict_reads_the_joint_angles_only() -> None:
    errors = {"q": np.array([[1e-4, 3e-4]]), "qd": np.array([[1.0, 2.0]]), "torque": np.array([[5.0, 5.0]])}
    assert deviation(errors)[0] == 3e-4


def test_the_verdict_judges_every_channel_against_each_samples_scale() -> None:
    """A sample whose deflection differs by 2e-8 of its own scale fails a 1e-8 tolerance; with the
    scale ten times larger it passes; under expect_equivalent: motion the torques are not judged."""
    from types import SimpleNamespace

    from equiv_bench.tolerances.metric import verdict_channels, verdict_passes

    exp = SimpleNamespace(expect_equivalent=None, channel_tolerances=lambda: dict.fromkeys(("q", "qd", "torque", "deflection"), 1e-8))
    channels = {c: np.array([[1e-12, 1e-12, 0.0]] * 2) for c in ("q", "qd", "torque")} | {"deflection": np.array([[2e-8, 0.0, 0.0]] * 2)}
    scales = {c: np.array([1.0, 1.0]) for c in ("q", "qd", "torque")} | {"deflection": np.array([1.0, 10.0])}
    assert verdict_channels(exp, channels) == ["q", "qd", "torque", "deflection"]  # type: ignore[arg-type]
    assert verdict_passes(exp, channels, scales).tolist() == [False, True]  # type: ignore[arg-type]
    channels["torque"] = np.array([[0.5, 0.0, 0.0]] * 2)
    assert verdict_passes(exp, channels, scales).tolist() == [False, False]  # type: ignore[arg-type]
    exp.expect_equivalent = "motion"
    assert verdict_channels(exp, channels) == ["q", "qd", "deflection"]  # type: ignore[arg-type]
    assert verdict_passes(exp, channels, scales).tolist() == [False, True]  # type: ignore[arg-type]
    zero = {c: np.zeros(2) for c in scales}
    assert verdict_passes(exp, channels, zero).tolist() == [False, False]  # a difference on a channel of zero scale: inf
