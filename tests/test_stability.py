"""Closed-loop stability with the controller's delay (issue 23, item 5): closed forms, the Earth arm, the hooks.

The sampled, delayed loop of :mod:`equiv_bench.identify.stability` is checked against the
closed-form characteristic polynomial of one joint under PD (a double integrator: no gravity),
with a whole and a fractional delay, and against the continuous damping ratio when the period
is short. Then the paper's Earth arm under the PD law of ``experiments/rigid_arm_prototype_pd.yaml``:
stable without delay, unstable with the 5 ms delay of issue 23 (the negative control of each
other), both confirmed by simulating the experiment with the delay.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS
from numpy.polynomial import polynomial as poly

from equiv_bench.cli import main
from equiv_bench.control.joints import JointMap
from equiv_bench.control.pd import PD, PID
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import prepare
from equiv_bench.identify.stability import assess, run_with_delay, side_stability

PROTOTYPE_PD = EXPERIMENTS / "rigid_arm_prototype_pd.yaml"
INERTIA = 0.5  #: kg m^2, the single joint's inertia about its axis
ONE_JOINT = f"""<mujoco><option gravity="0 0 0" timestep="0.0005"/>
<worldbody><body><joint name="joint1" type="hinge" axis="0 0 1"/><inertial pos="0 0 0" mass="1" diaginertia="{INERTIA} {INERTIA} {INERTIA}"/></body></worldbody>
<actuator><motor joint="joint1" gear="1"/></actuator></mujoco>"""


def _closed_form_radius(Kp: float, Kd: float, T: float, delay: float) -> float:
    """Largest root of ``z^{m+1} (z-1)^2 + k adj(zI - Phi) (z Gamma_0 + Gamma_1) = 0`` for ``I qdd = u``,
    ``u_k = -Kp q_k - Kd qd_k`` acting ``delay = m T + delta`` late (the modified z-transform)."""
    m = math.floor(delay / T + 1e-9)
    d = delay - m * T
    g0 = np.array([(T - d) ** 2 / (2 * INERTIA), (T - d) / INERTIA])  # Gamma(T - delta)
    g1 = np.array([d**2 / (2 * INERTIA) + (T - d) * d / INERTIA, d / INERTIA])  # Phi(T - delta) Gamma(delta)
    v1, v2 = (g1[0], g0[0]), (g1[1], g0[1])  # z Gamma_0 + Gamma_1, lowest power first
    zm1 = (-1.0, 1.0)
    kadj = poly.polyadd(Kp * poly.polyadd(poly.polymul(zm1, v1), T * np.array(v2)), Kd * poly.polymul(zm1, v2))
    lead = poly.polymul(np.r_[np.zeros(m + 1), 1.0], poly.polymul(zm1, zm1))
    return float(np.max(np.abs(poly.polyroots(poly.polyadd(lead, kadj)))))


@pytest.mark.parametrize("delay_periods", [0.0, 1.0, 2.5, 30.0])
def test_one_joint_pd_against_its_characteristic_polynomial(delay_periods: float) -> None:
    model = mujoco.MjModel.from_xml_string(ONE_JOINT)
    Kp, Kd, T = 200.0, 30.0, 1e-3
    law = PD({"Kp": [Kp], "Kd": [Kd]}, 1)
    s = assess(model, law, JointMap.first(1), [np.zeros(1)], T, delay_periods * T, side="joint", system="one joint", controller="pd")
    expected = _closed_form_radius(Kp, Kd, T, delay_periods * T)
    assert s.spectral_radius == pytest.approx(expected, rel=1e-7)
    # its margin is 23.7 periods (ms): 30 are past it, 2.5 are not (the negative control of each other)
    assert s.stable == (delay_periods < 30.0)
    assert s.stable == (expected < 1.0)


def test_one_joint_pid_against_its_characteristic_polynomial() -> None:
    """PID (rectangle rule, the integral updated before use): ``K_q(z) = Kp + Ki T z / (z - 1)`` on the angle, so
    ``(z-1)^3 + T^2/(2I) (z+1) (Kp (z-1) + Ki T z) + Kd T/I (z-1)^2 = 0``."""
    model = mujoco.MjModel.from_xml_string(ONE_JOINT)
    Kp, Ki, Kd, T = 200.0, 2000.0, 30.0, 1e-3
    s = assess(model, PID({"Kp": [Kp], "Ki": [Ki], "Kd": [Kd]}, 1), JointMap.first(1), [np.zeros(1)], T, 0.0, side="joint", system="one",
               controller="pid", Ki=np.array([Ki]))  # fmt: skip
    zm1 = np.array([-1.0, 1.0])
    a = T**2 / (2 * INERTIA)
    charpoly = poly.polyadd(
        poly.polyadd(poly.polypow(zm1, 3), a * poly.polymul([1.0, 1.0], poly.polyadd(Kp * zm1, [0.0, Ki * T]))),
        Kd * T / INERTIA * poly.polypow(zm1, 2),
    )
    assert s.spectral_radius == pytest.approx(float(np.max(np.abs(poly.polyroots(charpoly)))), rel=1e-7)
    assert s.stable


def test_short_period_gives_the_continuous_damping_ratio() -> None:
    """T -> 0 without delay: the loop is ``I s^2 + Kd s + Kp``, damping ratio ``Kd / (2 sqrt(Kp I))``."""
    model = mujoco.MjModel.from_xml_string(ONE_JOINT)
    Kp, Kd = 200.0, 1.5
    s = assess(
        model, PD({"Kp": [Kp], "Kd": [Kd]}, 1), JointMap.first(1), [np.zeros(1)], 1e-5, 0.0, side="joint", system="one", controller="pd"
    )
    zeta = Kd / (2 * math.sqrt(Kp * INERTIA))
    assert s.worst_damping == pytest.approx(zeta, rel=1e-3)
    assert zeta == pytest.approx(0.075) and s.status == "poorly damped"  # below a tenth of critical
    assert s.worst.worst_mode_Hz == pytest.approx(math.sqrt(Kp / INERTIA) * math.sqrt(1 - zeta**2) / (2 * math.pi), rel=1e-3)


@pytest.fixture(scope="module")
def earth_pd() -> object:
    return prepare(load_experiment(PROTOTYPE_PD))


def test_earth_arm_pd_unstable_with_5_ms_stable_without(earth_pd: object) -> None:
    """Issue 23: with the identified 5 ms delay the experiment's PD loop is unstable on the Earth prototype."""
    late = side_stability(earth_pd, "system2", 0.005)  # type: ignore[arg-type]
    on_time = side_stability(earth_pd, "system2", 0.0)  # type: ignore[arg-type]
    assert late.status == "unstable" and late.spectral_radius > 1.01 and late.worst_damping < 0
    assert late.simulation["diverged"] and late.simulation["peak_qd_rad_s"] > 50  # 77.6 rad/s on the design
    assert on_time.status == "stable" and on_time.spectral_radius < 1 and on_time.worst_damping > 0.5
    assert not on_time.simulation["diverged"] and on_time.simulation["growth"] < 1.5
    assert 0.004 < late.margin < 0.005  # 4.35 ms: the delay this loop stands
    assert "UNSTABLE" in late.warning() and on_time.warning() is None


def test_the_compensation_check_runs_with_the_delay(earth_pd: object) -> None:
    """The experiment with system 2's commands 5 ms late is no longer equivalent; on time (nominal vs nominal) it is."""
    exp = load_experiment(PROTOTYPE_PD)
    assert run_with_delay(exp, prepare(exp), 0.0).equivalent
    late = run_with_delay(exp, prepare(exp), 0.005)
    assert not late.verdict.motion_equivalent and late.verdict.channels["qd"].to_dict()["relative"] > 1


def _recipe(tmp_path: Path, delay: str) -> Path:
    src = (EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_pd_run.yaml").read_text()
    text = src.replace("experiment: ../rigid_arm_prototype_pd.yaml", f"experiment: {PROTOTYPE_PD}").replace(
        "delay: 2 ms", f"delay: {delay}"
    )
    path = tmp_path / f"pd_run_{delay.replace(' ', '')}.yaml"
    path.write_text(text)
    return path


def test_make_log_warns_of_an_unstable_recipe(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for delay, warned in (("5 ms", True), ("2 ms", False)):
        rc = main(["make-log", str(_recipe(tmp_path, delay)), "-o", str(tmp_path / f"{delay[0]}.csv"), "--no-progress"])
        err = capsys.readouterr().err
        assert rc == 0
        lines = [line for line in err.splitlines() if "WARNING" in line]
        assert (len(lines) == 1 and "UNSTABLE" in lines[0] and "delay 5 ms" in lines[0]) if warned else not lines, err
