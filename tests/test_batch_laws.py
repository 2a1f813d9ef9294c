"""Vectorised laws on mujoco.batch against the per-sample Python loop: every shipped law, with a
hold, with torque limits binding, on several as-built plants at once; a negative control."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from conftest import EXPERIMENTS
from test_sensitivity import trimmed_yaml

from equiv_bench.control import PD, SlidingMode
from equiv_bench.control.base import Controller, Target
from equiv_bench.control.batch import BatchDynamics
from equiv_bench.experiment.batched import simulate_batch
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import Prepared, prepare
from equiv_bench.models import build_model
from equiv_bench.similitude.system import System, load_system
from equiv_bench.tolerances.draws import as_built
from equiv_bench.tolerances.runs import BATCH, LOOP, Chunk, RunContext, batch_model, run_chunk, run_path

#: Largest difference accepted between the batch and the loop, relative to the channel's largest
#: nondimensional value (at least 1): rounding (1e-16 to 1e-15 seen).
ROUNDING = 1e-12
_RIGID = {"system2": {"design": str(EXPERIMENTS / "designs/rigid_arm_earth.yaml")}}
#: The Earth link's default step (s), so that the flexible hold is a whole number of steps.
_FLEX_STEP = build_model(load_system(EXPERIMENTS / "systems/flexible_link_earth.yaml")).opt.timestep
_SM = {"kind": "sliding_mode", "designed_on": "system2", "gains": {"lambda": "10 1/s", "K": "10 1/s^2", "Delta": "0.17 1/s"}}

#: name -> (shipped experiment, changes, the system whose plants vary, tau_max that binds)
CASES: dict[str, tuple[str, dict[str, object], str, str]] = {
    "pd": ("rigid_arm_pd_tolerances.yaml", {"duration": {"tau": 3}}, "system2", "30 N*m"),
    "pd_hold": ("rigid_arm_pd_tolerances.yaml", {"duration": {"tau": 3}, "period": {"tau": 0.05}}, "system2", "30 N*m"),
    "pid_hold": ("rigid_arm_pid.yaml", {"duration": {"tau": 3}}, "system2", "30 N*m"),
    "sliding_mode": ("rigid_arm_sliding_mode.yaml", {"duration": {"tau": 3}}, "system2", "5 N*m"),
    "sliding_mode_hold": ("rigid_arm_sliding_mode.yaml", {"duration": {"tau": 3}, "period": {"tau": 0.02}}, "system2", "5 N*m"),
    "compensated_pid": ("rigid_arm_friction_compensated.yaml", {"duration": {"tau": 3}}, "system1", "300 N*m"),
    "compensated_coulomb": (  # the as-built plants have friction loss: Eq. 25 through mj_inverse on both paths
        "rigid_arm_friction_compensated.yaml",
        {
            "duration": {"tau": 3},
            "system1": {
                "design": str(EXPERIMENTS / "designs/rigid_arm_moon_friction.yaml"),
                "errors": {"m2": 0.5, "M1": 0.5},
                "set": {"cv1": "50 kg*m^2/s", "cv2": "50 kg*m^2/s", "fc1": "3 N*m", "fc2": "2 N*m"},
            },
        },
        "system1",
        "300 N*m",
    ),
    "compensated_sliding_mode": (
        "rigid_arm_friction_compensated.yaml",
        {"duration": {"tau": 3}, "controller": _SM | {"compensation": True}},
        "system1",
        "3 N*m",
    ),
    "flexible_pd_hold": (
        "flexible_link_pd.yaml",
        {"duration": {"system1": "0.12 s"}, "period": {"tau": 10 * _FLEX_STEP}},  # ten of the Earth link's steps (Omega = 1 1/s)
        "system2",
        "2 N*m",
    ),
    "flexible_sliding_mode": (
        "flexible_link_pd.yaml",
        {
            "duration": {"system1": "0.12 s"},
            "controller": _SM | {"designed_on": "system1", "gains": {"lambda": "5 1/s", "K": "20 1/s^2", "Delta": "1 1/s"}},
        },
        "system2",
        "2 N*m",
    ),
    "flexible_compensated_pd": (
        "flexible_link_pd.yaml",
        {
            "duration": {"system1": "0.12 s"},
            "controller": {
                "kind": "pd",
                "designed_on": "system1",
                "gains": {"Kp": "5.0 N*m/rad", "Kd": "1.0 N*m*s/rad"},
                "compensation": True,
            },
        },
        "system2",
        "2 N*m",
    ),
}


def _experiment(folder: Path, name: str, *, tau_max: bool = True) -> tuple[Prepared, str]:
    shipped, changes, label, limit = CASES[name]
    data = dict(changes)
    base = __import__("yaml").safe_load((EXPERIMENTS / shipped).read_text())
    controller = dict(data.pop("controller", base["controller"]))  # type: ignore[arg-type]
    if "period" in data:
        controller["period"] = data.pop("period")
    if tau_max:
        controller["gains"] = dict(controller["gains"]) | {"tau_max": limit}  # type: ignore[arg-type]
    path = trimmed_yaml(folder, shipped, controller=controller, **data)
    return prepare(load_experiment(path)), label


def _plants(prepared: Prepared, label: str) -> tuple[System, ...]:
    """The side's plant and two as-built variants of three of its parameters (different models in one batch; g an option)."""
    side = prepared.sides[label]
    names = [n for n in ("m2", "l1", "g", "Ih1", "E", "rho_v") if n in side.plant.parameters][:3]
    return (
        side.plant,
        *tuple(as_built(side.plant, side.nominal, {n: side.plant.value(n) * (1 + f) for n in names}) for f in (0.01, -0.02)),
    )


def _difference(prepared: Prepared, label: str, plants: tuple[System, ...], batch_path: str = BATCH) -> dict[str, float]:
    batched = run_chunk(Chunk(RunContext(prepared, label, batch_path), plants, threads=2))
    looped = run_chunk(Chunk(RunContext(prepared, label, LOOP), plants, threads=1))
    worst: dict[str, float] = {}
    for a, b in zip(batched, looped, strict=True):
        assert a.trajectory is not None and b.trajectory is not None
        assert np.array_equal(a.tau, b.tau)  # type: ignore[arg-type]
        assert a.trajectory.keys() == b.trajectory.keys()
        for c in (c for c in b.trajectory if c != "tau"):  # the flexible link's deflection too
            scale = max(1.0, float(np.max(np.abs(b.trajectory[c]))))
            worst[c] = max(worst.get(c, 0.0), float(np.max(np.abs(a.trajectory[c] - b.trajectory[c]))) / scale)
    return worst


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("batch_laws")


@pytest.mark.parametrize("name", list(CASES))
def test_batch_equals_the_python_loop_with_torque_limits_binding(folder: Path, name: str) -> None:
    """Every shipped law (held, compensated, on both arms), three different plants in one batch, the limit active."""
    sub = folder / name
    sub.mkdir()
    prepared, label = _experiment(sub, name)
    unlimited, _ = _experiment(sub, name, tau_max=False)
    plants = _plants(prepared, label)
    limited = run_chunk(Chunk(RunContext(prepared, label, LOOP), plants[:1]))[0]
    free = run_chunk(Chunk(RunContext(unlimited, label, LOOP), plants[:1]))[0]
    assert np.max(np.abs(limited.q - free.q)) > 1e3 * ROUNDING, "the torque limit never binds"  # type: ignore[operator]
    worst = _difference(prepared, label, plants)
    assert max(worst.values()) <= ROUNDING, worst


def test_negative_control_a_batch_without_the_limit_is_caught(folder: Path) -> None:
    """The comparison above detects a batch law that differs: the same sliding-mode runs with the limit left out."""
    sub = folder / "negative"
    sub.mkdir()
    prepared, label = _experiment(sub, "sliding_mode")
    unlimited, _ = _experiment(sub, "sliding_mode", tau_max=False)
    plants = _plants(prepared, label)
    batched = run_chunk(Chunk(RunContext(unlimited, label, BATCH), plants, threads=2))
    looped = run_chunk(Chunk(RunContext(prepared, label, LOOP), plants, threads=1))
    worst = max(float(np.max(np.abs(a.q - b.q))) for a, b in zip(batched, looped, strict=True))  # type: ignore[operator]
    assert worst > 1e3 * ROUNDING


class _GainOff(SlidingMode):
    """Sliding mode whose vectorised law has K off by one part in a million (and nothing else)."""

    def torque_batch(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        K = self.gains["K"]
        self.gains["K"] = K * (1 + 1e-6)
        try:
            return super().torque_batch(t, q, qd, target, dt)
        finally:
            self.gains["K"] = K


def test_negative_control_a_gain_off_by_1e_6_is_caught(folder: Path) -> None:
    sub = folder / "gain"
    sub.mkdir()
    prepared, label = _experiment(sub, "sliding_mode", tau_max=False)  # the limit binds most of the time
    prepared.controller_cls = _GainOff
    worst = _difference(prepared, label, _plants(prepared, label))
    assert worst["q"] > 1e3 * ROUNDING


def test_the_dynamics_batch_gives_each_models_terms_bit_for_bit(folder: Path) -> None:
    """M and qfrc_bias - qfrc_passive of the (lean) batch equal mj_forward and mj_fullM on each model's own MjData."""
    import mujoco

    from equiv_bench.control.batch import terms_model

    sub = folder / "terms"
    sub.mkdir()
    prepared, label = _experiment(sub, "compensated_pid")
    side = prepared.sides[label]
    models = [batch_model(side, p) for p in _plants(prepared, label)]
    assert terms_model(models[0], 2) is not models[0]  # the lean copy passed its check
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-2, 2, (3, 2)), rng.uniform(-3, 3, (3, 2))
    M, C = BatchDynamics(models, 3, 2)(q, qd)
    for i, model in enumerate(models):
        d = mujoco.MjData(model)
        d.qpos[:], d.qvel[:] = q[i], qd[i]
        mujoco.mj_forward(model, d)
        full = np.zeros((2, 2))
        mujoco.mj_fullM(model, d, full)
        assert np.array_equal(M[i], full) and np.array_equal(C[i], d.qfrc_bias - d.qfrc_passive)


def test_the_lean_copy_is_refused_when_its_terms_differ(monkeypatch: pytest.MonkeyPatch) -> None:
    """Negative control of the check: a copy that also drops gravity changes the bias forces, so the model is kept."""
    import mujoco

    from equiv_bench.control import batch

    xml = "<mujoco><worldbody><body><joint axis='0 1 0'/><geom size='.1' pos='.5 0 0' mass='1'/></body></worldbody></mujoco>"
    model = mujoco.MjModel.from_xml_string(xml)
    assert batch.terms_model(model, 1) is not model
    monkeypatch.setattr(batch, "_TERMS_ONLY", batch._TERMS_ONLY | mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    assert batch.terms_model(model, 1) is model


class _Mine(Controller):
    """A user's PD law without a vectorised form."""

    PARAMS: ClassVar = PD.PARAMS

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        return self.gains["Kp"] * (target.q - q) + self.gains["Kd"] * (target.qd - qd)


def test_a_law_without_torque_batch_keeps_the_per_sample_loop(folder: Path) -> None:
    sub = folder / "mine"
    sub.mkdir()
    prepared, label = _experiment(sub, "pd_hold")
    prepared.controller_cls = _Mine
    assert not _Mine.vectorised() and PD.vectorised() and SlidingMode.vectorised()
    assert run_path(prepared, label) == LOOP
    with pytest.raises(ValueError, match="no vectorised law"):
        side = prepared.sides[label]
        simulate_batch(
            [batch_model(side, side.plant)], _Mine(side.gains, 2), lambda t: prepared.reference.target(t, 1.0), np.zeros(2), 0.01
        )


@pytest.mark.parametrize("name", ["pd", "flexible_pd_hold"])
def test_expanded_fields_run_exactly_the_compiled_models(folder: Path, name: str) -> None:
    """load_models' per-simulation fields give bit-identical steps to set_models of the compiled plants."""
    import mujoco.batch

    from equiv_bench.control.batch import load_models

    sub = folder / f"expand_{name}"
    sub.mkdir()
    prepared, label = _experiment(sub, name)
    side = prepared.sides[label]
    models = [batch_model(side, p) for p in _plants(prepared, label)]
    states = []
    for how in ("expand", "set_models"):
        b = mujoco.batch.Batch(models[0], 3, 2)
        if how == "expand":
            assert load_models(b, models).startswith("expand")
        else:
            b.set_models(models)
        b.bind("qpos")[:, :2] = [0.3, -0.2]
        b.forward()
        for _ in range(50):
            b.bind("ctrl")[:] = np.sin(b.bind("qpos")[:, :2])
            b.step()
        states.append(b.state.copy())
    assert np.array_equal(states[0], states[1])


def test_models_that_can_meet_a_constraint_are_not_expanded() -> None:
    """A joint limit (or a contact) would read MjModel.stat, which cannot be expanded: set_models instead."""
    import mujoco
    import mujoco.batch

    from equiv_bench.control.batch import load_models

    xml = "<mujoco><worldbody><body><joint name='j' range='-1 1' limited='{}'/><geom size='.1' mass='{}'/></body></worldbody></mujoco>"
    for limited, how in (("false", "expand"), ("true", "set_models")):
        models = [mujoco.MjModel.from_xml_string(xml.format(limited, m)) for m in (1.0, 2.0)]
        assert load_models(mujoco.batch.Batch(models[0], 2, 1), models).startswith(how)
