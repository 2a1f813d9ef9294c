"""How ``simulate_side`` runs a law: PD as MuJoCo actuators, anything else in Python; the log grid.

The native-PD run must give the Python loop's whole trajectory (every logged signal) to
rounding, on a set-point, on a moving reference with joint damping and an active torque limit,
and on the flexible link; laws it cannot carry must stay in Python. With a zero-order hold the
rows fall on the controller's sample instants unless the file asks otherwise.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest
from test_sensitivity import trimmed_yaml

from equiv_bench.control.base import Controller, Target
from equiv_bench.control.native_pd import NativePDCommand, make_native
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.reference import JointReference
from equiv_bench.experiment.runner import log_stride, native_pd_reason, plant_model, prepare, run, simulate_side
from equiv_bench.experiment.simulate import simulate
from equiv_bench.models import build_model
from equiv_bench.output.report import report_dict
from equiv_bench.similitude.system import load_system

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"

#: Rounding: the native and the Python loop differ only in the order of a few floating-point operations.
ROUNDING = 1e-12


def _worst_difference(path: Path) -> dict[str, float]:
    """Largest |native - python| of every logged signal over both systems, each relative to its own scale."""
    prepared = prepare(load_experiment(path))
    worst: dict[str, float] = {}
    for label, side in prepared.sides.items():
        assert native_pd_reason(prepared, side) is None, label
        fast = simulate_side(prepared, side)
        slow = simulate_side(prepared, side, loop="python")
        assert (fast.loop, slow.loop) == ("native_pd", "python")
        assert np.array_equal(fast.t, slow.t)
        for name in ("q", "qd", "u", "tip", "deflection", "qpos"):
            a, b = getattr(fast, name), getattr(slow, name)
            if b is None:
                assert a is None, name
                continue
            scale = max(float(np.max(np.abs(b))), 1e-300)
            worst[name] = max(worst.get(name, 0.0), float(np.max(np.abs(a - b))) / scale)
    return worst


def test_native_pd_equals_the_python_loop_on_a_set_point(tmp_path: Path) -> None:
    path = trimmed_yaml(tmp_path, duration={"system2": "2 s"}, reference={"setpoint": {"start": [0, 0], "goal": ["pi/2", "-pi/2"]}})
    worst = _worst_difference(path)
    assert set(worst) == {"q", "qd", "u", "tip", "qpos"}
    assert max(worst.values()) <= ROUNDING, worst


def test_native_pd_with_min_jerk_damping_and_torque_limit(tmp_path: Path) -> None:
    """ctrl = q_ref + Kd/Kp qd_ref while the reference moves; the torque limit binds at the start."""
    path = trimmed_yaml(
        tmp_path,
        system2={"design": str(EXPERIMENTS / "designs/rigid_arm_earth.yaml"), "set": {"cv1": "0.5 kg*m^2/s", "cv2": "0.3 kg*m^2/s"}},
        reference={"min_jerk": {"start": [0, 0], "goal": ["pi/2", "-pi/2"], "duration": {"system2": "0.5 s"}}},
        controller={"kind": "pd", "designed_on": "system2", "gains": {"Kp": "400 N*m/rad", "Kd": "60 N*m*s/rad", "tau_max": "30 N*m"}},
        duration={"system2": "1 s"},
    )
    prepared = prepare(load_experiment(path))
    slow = simulate_side(prepared, prepared.sides["system2"], loop="python")
    assert np.isclose(np.abs(slow.u).max(), 30.0, rtol=1e-12)  # the limit is reached, so it is tested
    worst = _worst_difference(path)
    assert max(worst.values()) <= ROUNDING, worst


@pytest.mark.parametrize(
    ("gains", "plant"),
    [
        ({"tau_max": "5 N*m"}, {}),  # the law's limit, far below Kp |goal| (and below |goal| in rad x 1 N m)
        ({}, {"tau_max1": "20 N*m", "tau_max2": "0.5 N*m"}),  # the plant's motors' ctrlrange
        ({"tau_max": "0.8 N*m"}, {"tau_max1": "20 N*m", "tau_max2": "0.5 N*m"}),  # both
    ],
    ids=["law_limit", "motor_ctrlrange", "both"],
)
def test_native_pd_clips_the_torque_as_the_python_loop_does(tmp_path: Path, gains: dict[str, str], plant: dict[str, str]) -> None:
    """Torque limits become the actuator's forcerange; the command (rad) itself is never clipped."""
    controller = _pd_controller()
    controller["gains"] = dict(controller["gains"]) | gains  # type: ignore[arg-type]
    system2 = {"design": str(EXPERIMENTS / "designs/rigid_arm_earth.yaml"), "set": plant} if plant else None
    changes: dict[str, object] = {"controller": controller, "duration": {"system2": "1 s"}}
    if system2:
        changes["system2"] = system2
    path = trimmed_yaml(tmp_path, **changes)
    prepared = prepare(load_experiment(path))
    side = prepared.sides["system2"]
    slow = simulate_side(prepared, side, loop="python")
    law = float(gains["tau_max"].split()[0]) if gains else np.inf
    limits = [min(law, float(plant.get(f"tau_max{j}", "inf N*m").split()[0])) for j in (1, 2)]
    np.testing.assert_allclose(np.abs(slow.u).max(axis=0), limits, rtol=1e-12)  # each joint's limit binds
    fast = simulate_side(prepared, side)
    assert fast.loop == "native_pd"
    for name in ("q", "qd", "u"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert np.max(np.abs(a - b)) <= ROUNDING * np.max(np.abs(b)), name


def test_native_pd_does_not_clip_the_command_at_tau_max(tmp_path: Path) -> None:
    """A limit below the goal in rad (0.5 N m, goal 1 rad): the hub still reaches the goal, natively too."""
    exp = load_experiment(trimmed_yaml(tmp_path, "flexible_link_pd.yaml", duration={"system1": "3 s"}))
    controller = exp.controller.model_copy(update={"gains": exp.controller.gains | {"tau_max": "0.5 N*m"}})
    prepared = prepare(exp.model_copy(update={"controller": controller}))
    side = prepared.sides["system1"]
    slow, fast = simulate_side(prepared, side, loop="python"), simulate_side(prepared, side)
    assert fast.loop == "native_pd"
    assert np.isclose(np.abs(slow.u[:, 0]).max(), 0.5, rtol=1e-12)  # the limit binds
    assert fast.q[-1, 0] > 0.9  # the hub gets near its 1 rad goal (a clipped command would stop it at 0.5)
    assert np.max(np.abs(fast.q - slow.q)) <= ROUNDING


def test_the_final_row_holds_the_law_at_the_final_state(tmp_path: Path) -> None:
    prepared = prepare(load_experiment(trimmed_yaml(tmp_path, duration={"system2": "0.3 s"})))
    side = prepared.sides["system2"]
    traj = simulate_side(prepared, side, loop="python")
    goal = prepared.reference.target(traj.t[-1], side.Omega)
    law = side.gains["Kp"] * (goal.q - traj.q[-1]) + side.gains["Kd"] * (goal.qd - traj.qd[-1])
    assert np.array_equal(traj.u[-1], law)
    assert not np.array_equal(traj.u[-1], traj.u[-2])


def test_native_pd_left_on_implicitfast_differs_from_the_python_loop(tmp_path: Path) -> None:
    """Negative control of the equality tests: without the switch to Euler, implicitfast integrates Kd implicitly."""
    path = trimmed_yaml(tmp_path, duration={"system2": "2 s"}, simulation={"integrator": "implicitfast"})
    prepared = prepare(load_experiment(path))
    side = prepared.sides["system2"]
    model = plant_model(side)
    make_native(model, side.gains, side.nominal.n_joints)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # undo make_native's switch
    ref = prepared.reference
    command = NativePDCommand(side.gains, side.nominal.n_joints)
    wrong = simulate(model, command, lambda t: ref.target(t, side.Omega), ref.start, side.duration, log_stride=side.log_stride)
    slow = simulate_side(prepared, side, loop="python")
    assert np.max(np.abs(wrong.q - slow.q)) > 1e-6, "implicitfast must differ (docs: 2.3e-3 rad on the sweep experiment)"


def test_simulate_side_rejects_an_unknown_loop(tmp_path: Path) -> None:
    prepared = prepare(load_experiment(trimmed_yaml(tmp_path, duration={"system2": "0.1 s"})))
    with pytest.raises(ValueError, match="loop must be None or 'python'"):
        simulate_side(prepared, prepared.sides["system2"], loop="Python")


def test_native_pd_on_the_flexible_link(tmp_path: Path) -> None:
    worst = _worst_difference(trimmed_yaml(tmp_path, "flexible_link_pd.yaml", duration={"system1": "0.3 s"}))
    assert set(worst) == {"q", "qd", "u", "tip", "deflection", "qpos"}
    assert max(worst.values()) <= ROUNDING, worst


@pytest.mark.parametrize(
    ("name", "why"),
    [
        ("rigid_arm_sliding_mode.yaml", "not the plain PD law"),
        ("rigid_arm_pid.yaml", "not the plain PD law"),
        ("rigid_arm_friction_compensated.yaml", "not the plain PD law"),
    ],
)
def test_other_laws_stay_in_python(name: str, why: str) -> None:
    prepared = prepare(load_experiment(EXPERIMENTS / name))
    for side in prepared.sides.values():
        assert why in (native_pd_reason(prepared, side) or "")


def test_a_held_or_compensated_pd_law_and_loop_python_stay_in_python(tmp_path: Path) -> None:
    held = prepare(load_experiment(trimmed_yaml(tmp_path, controller=_pd_controller(period={"system1": "10 ms"}))))
    assert "zero-order hold" in (native_pd_reason(held, held.sides["system2"]) or "")
    compensated = prepare(load_experiment(trimmed_yaml(tmp_path, controller=_pd_controller(compensation=True))))
    assert "compensation" in (native_pd_reason(compensated, compensated.sides["system2"]) or "")
    forced = prepare(load_experiment(trimmed_yaml(tmp_path, simulation={"loop": "python"})))
    side = forced.sides["system2"]
    assert "simulation.loop is python" in (native_pd_reason(forced, side) or "")
    assert simulate_side(forced, replace(side, duration=0.05)).loop == "python"


def _pd_controller(**extra: object) -> dict[str, object]:
    data = load_experiment(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml").controller.model_dump(mode="json", exclude_none=True)
    return data | extra


def test_report_names_the_loop_of_each_system(tmp_path: Path) -> None:
    result = run(load_experiment(trimmed_yaml(tmp_path, duration={"system2": "0.2 s"})))
    systems = report_dict(result)["systems"]
    assert {label: s["loop"] for label, s in systems.items()} == {"system1": "native_pd", "system2": "native_pd"}
    assert systems["system2"]["rows_on"] == "physics steps" and systems["system2"]["integrator"] == "Euler"
    pid = report_dict(run(load_experiment(trimmed_yaml(tmp_path, "rigid_arm_pid.yaml", duration={"system2": "0.5 s"}))))["systems"]
    assert pid["system2"]["loop_why"] == "the law in Python: controller pid is not the plain PD law"
    assert pid["system2"]["rows_on"] == "physics steps between the samples, and every sample instant"  # 232 samples: too few


class _Counting(Controller):
    """Zero torque; counts its calls."""

    calls = 0

    def torque(self, t: float, q: np.ndarray, qd: np.ndarray, target: Target, dt: float) -> np.ndarray:
        type(self).calls += 1
        return np.zeros(self.n_joints)


def test_constant_after_stops_calling_the_controller() -> None:
    model = build_model(load_system(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"))
    ref = JointReference(np.zeros(2), np.ones(2))
    h = model.opt.timestep
    for after, expected in [(None, 1001), (0.0, 1), (10.5 * h, 12)]:  # 1000 steps and the final state
        _Counting.calls = 0
        simulate(model, _Counting({}, 2), lambda t: ref.target(t, 1.0), np.zeros(2), 1000 * h, log_stride=7, constant_after=after)
        assert _Counting.calls == expected, after


def test_rows_fall_on_the_sample_instants_of_a_hold(tmp_path: Path) -> None:
    """rigid_arm_pid.yaml holds for 10 steps and has 2,500 samples: rows on them (auto); true: between them too."""
    shipped = prepare(load_experiment(EXPERIMENTS / "rigid_arm_pid.yaml"))
    for side in shipped.sides.values():
        assert (side.sample_steps, side.log_stride) == (10, 10)
    traj = simulate_side(shipped, shipped.sides["system2"])
    k = np.round(traj.t / traj.timestep).astype(int)
    assert np.all(k % 10 == 0) and len(k) == 2501
    between = prepare(load_experiment(trimmed_yaml(tmp_path, "rigid_arm_pid.yaml", simulation={"log_between_samples": True})))
    assert between.sides["system2"].log_stride == 2  # ceil(25000 / 20000), a divisor of 10


@pytest.mark.parametrize(
    ("n_steps", "hold", "log_samples", "between", "stride"),
    [
        (25000, 1, 20000, "auto", 2),  # no hold: the plain stride
        (25000, 10, 20000, "auto", 10),  # 2,500 sample instants: rows on them
        (25000, 10, 20000, True, 2),
        (25000, 1000, 20000, "auto", 2),  # 25 sample instants are too few: between them too
        (25000, 1000, 20000, False, 1000),
        (25000, 7, 20000, True, 7),  # no divisor of 7 from 2 but 7 itself
        (200000, 7, 20000, True, 14),  # the plain stride 10 passes the hold: whole periods
        (25000, 10, 100, "auto", 250),  # log_samples caps the rows in every case
    ],
)
def test_log_stride(n_steps: int, hold: int, log_samples: int, between: bool | str, stride: int) -> None:
    got = log_stride(n_steps, hold, log_samples, between)
    assert got == stride
    assert n_steps // got + 1 <= log_samples + 1
    assert hold % got == 0 or got % hold == 0  # every sample instant is a row, or rows only at sample instants
