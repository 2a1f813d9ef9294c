"""Sec. VI.C: the as-built Moon arm, without and with the compensation of Eq. 25 (Figs. 8-10)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import EXPERIMENTS

from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import RunResult, run


@pytest.fixture(scope="module")
def vi_c() -> dict[str, RunResult]:
    return {m: run(load_experiment(EXPERIMENTS / f"rigid_arm_friction_{m}.yaml")) for m in ("uncompensated", "compensated")}


def test_moon_arm_needs_6630_friction(vi_c: dict[str, RunResult]) -> None:
    """The nominal Moon arm of the design carries c_v = Pi_cv m1 k1^2 Omega, about 6630 (paper, 1%)."""
    nominal = vi_c["compensated"].prepared.sides["system1"].nominal
    assert nominal.value("cv1") == pytest.approx(6630, rel=0.01)


def test_uncompensated_errant_arm_is_not_equivalent(vi_c: dict[str, RunResult]) -> None:
    """Fig. 8: with the injected errors the joint error is far above the tolerance; the groups are named."""
    r = vi_c["uncompensated"]
    assert not r.equivalent
    assert r.comparison.max_error("q") > 1e3 * r.prepared.experiment.tolerance
    assert {m.name for m in r.differing} == {"m2", "J1yy", "J1zz", "J2yy", "J2zz", "M1", "Ih2", "cv1", "cv2"}


def test_compensated_errant_arm_moves_like_the_earth_arm_below_1e_6(vi_c: dict[str, RunResult]) -> None:
    """Fig. 9: Eq. 25 around the same PID makes the errant arm follow the Earth arm to < 1e-6, and the
    controller's command agrees; its actuators deliver the compensation effort on top, so the torques
    differ and the verdict is 'motion' (not equivalent), saying why."""
    r = vi_c["compensated"]
    assert r.comparison.max_error("q") < 1e-6
    assert r.verdict.motion_equivalent and not r.equivalent
    assert r.verdict.failing == ["torque"] and r.comparison.relative_error("torque") > 0.1
    assert r.comparison.relative_error("command") < 1e-12
    assert "compensation effort" in r.verdict.text and "Eq. 25" in r.verdict.text
    assert r.verdict.meets(r.prepared.experiment.expect_equivalent)
    assert r.differing, "the pi groups still differ: the compensation, not the hardware, makes the motion agree"


def test_compensation_torques_are_logged_and_obey_eq_26(vi_c: dict[str, RunResult]) -> None:
    """Fig. 10: F_x = F - w is logged; F (applied) = w + F_x; F_x is large where the errors act."""
    tr = vi_c["compensated"].trajectories["system1"]
    fx, w = tr.extra["compensation"], tr.extra["inner"]
    np.testing.assert_allclose(tr.u[:-1], (w + fx)[:-1], rtol=1e-9, atol=1e-9 * np.abs(tr.u).max())
    assert np.abs(fx).max() > 0.1 * np.abs(w).max()
    assert "compensation" not in vi_c["compensated"].trajectories["system2"].extra  # nominal side: no wrapper


def test_compensation_is_a_no_op_on_a_correct_arm() -> None:
    """Positive control: on an arm built exactly as designed the wrapper changes nothing (F_x ~ 0)."""
    import mujoco

    from equiv_bench.control import PID
    from equiv_bench.control.base import Target
    from equiv_bench.control.compensation import Compensated
    from equiv_bench.models import build_model
    from equiv_bench.similitude.system import load_system

    moon = build_model(load_system(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml"))
    ctrl = Compensated(PID({"Kp": 100.0, "Ki": 10.0, "Kd": 50.0}, 2), moon, moon)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)
        F = ctrl(0.0, q, qd, Target(np.ones(2), np.zeros(2), np.zeros(2)), 1e-3)
        np.testing.assert_allclose(F, ctrl.last["inner"], rtol=1e-12, atol=1e-9)
    assert isinstance(moon, mujoco.MjModel)
