"""Each controller against a closed form, and the scaling law of its parameters (Eq. 27)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import find_peaks

from equiv_bench.control import PD, PID, SlidingMode, scale_gains
from equiv_bench.experiment.reference import JointReference
from equiv_bench.experiment.simulate import simulate
from equiv_bench.models import build_model
from equiv_bench.similitude.system import System, system_from_dict


def one_link(Omega: float = 10.0) -> tuple[System, float]:
    """A single horizontal-axis link with gravity off; returns it and its inertia about the joint."""
    params = {"m1": "1 kg", "J1xx": "0.001 kg*m^2", "J1yy": "0.1 kg*m^2", "J1zz": "0.1 kg*m^2", "l1": "1 m",
              "M1": "0 kg", "Ih1": "0.05 kg*m^2", "g": "0 m/s^2", "Omega": f"{Omega} 1/s"}  # fmt: skip
    return system_from_dict({"kind": "rigid_arm", "name": "one_link", "parameters": params}), 0.1 + 1 * 0.5**2 + 0.05


def test_pd_loop_has_the_designed_damping_ratio_and_natural_frequency() -> None:
    """J qdd + Kd qd + Kp q = Kp q_ref: the step response matches the second-order closed form,
    and zeta, omega_n identified from its peaks match Kd / (2 sqrt(Kp J)) and sqrt(Kp / J) to 0.5%."""
    system, J = one_link()
    wn, zeta = 3.0, 0.15
    Kp, Kd = wn**2 * J, 2 * zeta * wn * J
    model = build_model(system)
    ref = JointReference(np.zeros(1), np.ones(1))
    traj = simulate(model, PD({"Kp": Kp, "Kd": Kd}, 1), lambda t: ref.target(t, 10.0), np.zeros(1), 8.0)
    t, q = traj.t, traj.q[:, 0]
    wd = wn * np.sqrt(1 - zeta**2)
    closed = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    assert np.max(np.abs(q - closed)) < 2e-3  # first-order integrator, wn h = 3e-4
    peaks, _ = find_peaks(q - 1)
    x = q[peaks] - 1
    delta = np.log(x[0] / x[1])
    zeta_id = delta / np.sqrt(4 * np.pi**2 + delta**2)
    wn_id = 2 * np.pi / np.diff(t[peaks]).mean() / np.sqrt(1 - zeta_id**2)
    assert zeta_id == pytest.approx(zeta, rel=5e-3)
    assert wn_id == pytest.approx(wn, rel=5e-3)


def test_pid_integral_removes_a_constant_load() -> None:
    """Under gravity a PD leaves the offset m g lc / Kp; the PID's integral drives it to zero."""
    system, _ = one_link(Omega=2.0)
    data = system.to_dict()
    data["parameters"]["g"] = "9.81 m/s^2"
    system = system_from_dict(data)
    model = build_model(system)
    ref = JointReference(np.zeros(1), np.zeros(1))
    gains = {"Kp": 40.0, "Kd": 8.0}
    pd = simulate(model, PD(gains, 1), lambda t: ref.target(t, 2.0), np.zeros(1), 20.0)
    pid = simulate(build_model(system), PID(gains | {"Ki": 40.0}, 1), lambda t: ref.target(t, 2.0), np.zeros(1), 20.0)
    offset = 0.0
    for _ in range(50):  # Kp q + m g lc cos(q) = 0, by fixed-point iteration
        offset = -9.81 * 0.5 * np.cos(offset) / 40.0
    assert pd.q[-1, 0] == pytest.approx(offset, rel=1e-4)
    assert abs(pid.q[-1, 0]) < 1e-4


@pytest.fixture(scope="module")
def moon() -> System:
    from conftest import EXPERIMENTS

    from equiv_bench.similitude.system import load_system

    return load_system(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml")


def _sliding(plant: System, nominal: System, gains: dict[str, float], duration: float):
    ref = JointReference(np.zeros(2), np.array([np.pi / 2, -np.pi / 2]))
    ctrl = SlidingMode(gains, 2, build_model(nominal))
    traj = simulate(build_model(plant), ctrl, lambda t: ref.target(t, 1.0), np.zeros(2), duration)
    sigma = gains["lambda"] * (traj.q - ref.goal) + traj.qd
    return traj, sigma, ref


def test_sliding_mode_reaches_at_rate_K_on_its_design_model(moon: System) -> None:
    """On its own design model, sigma_dot = -K sgn(sigma) outside the layer: sigma rises at rate K."""
    gains = {"lambda": 1.0, "K": 0.5, "Delta": 0.05}
    traj, sigma, _ = _sliding(moon, moon, gains, 2.0)
    sigma0 = -gains["lambda"] * np.pi / 2
    outside = traj.t < (abs(sigma0) - gains["Delta"]) / gains["K"] - 0.01
    np.testing.assert_allclose(sigma[outside, 0], sigma0 + gains["K"] * traj.t[outside], atol=2e-3)
    np.testing.assert_allclose(sigma[outside, 1], -sigma0 - gains["K"] * traj.t[outside], atol=2e-3)


def test_sliding_mode_stays_in_the_boundary_layer_despite_model_error(moon: System) -> None:
    """Plant with m2 +10% and M2 +30%: once |sigma| <= Delta it stays there, and |q - q_ref| ends below Delta/lambda."""
    data = moon.to_dict()
    data["parameters"]["m2"] = "66 kg"
    data["parameters"]["M2"] = "7.8 kg"
    plant = system_from_dict(data)
    gains = {"lambda": 1.0, "K": 0.5, "Delta": 0.05}
    traj, sigma, ref = _sliding(plant, moon, gains, 25.0)
    inside = np.all(np.abs(sigma) <= gains["Delta"], axis=1)
    first = int(np.argmax(inside))
    assert inside[first], "never reached the boundary layer"
    assert np.max(np.abs(sigma[first:])) <= gains["Delta"] * (1 + 1e-6)
    assert np.max(np.abs(traj.q[-1] - ref.goal)) <= gains["Delta"] / gains["lambda"]


@pytest.mark.parametrize(
    ("cls", "name", "power_of_torque", "power_of_time"),
    [
        (PD, "Kp", 1, 0),
        (PD, "Kd", 1, 1),
        (PID, "Ki", 1, -1),
        (SlidingMode, "lambda", 0, -1),
        (SlidingMode, "K", 0, -2),
        (SlidingMode, "Delta", 0, -1),
    ],
)
def test_gains_scale_by_their_declared_dimension(arm_design, cls, name, power_of_torque, power_of_time) -> None:
    """Eq. 31-32: lambda, Delta ~ Omega; K ~ Omega^2; Kp ~ torque; Kd ~ torque*time; Ki ~ torque/time."""
    s = arm_design.scales
    scaled = scale_gains(cls, {name: np.array([2.0])}, s)[name][0]
    assert scaled == pytest.approx(2.0 * s.torque**power_of_torque * s.time**power_of_time, rel=1e-12)
