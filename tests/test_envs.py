"""Both systems as dm_control environments: what they accept, their action bounds, and one policy driving both."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS
from dm_control.rl.control import PhysicsError

from equiv_bench.envs import ScaledEnvironment, load_environment, paired_environments
from equiv_bench.similitude.design import Design, load_design
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.system import System, load_system, system_from_dict

RIGID_DESIGN = EXPERIMENTS / "designs" / "rigid_arm_earth.yaml"
LINK_DESIGN = EXPERIMENTS / "designs" / "flexible_link_moon.yaml"
_BAD = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL)


def _pd_policy(kp: float, kd: float):
    return lambda obs: kp * obs["error"] - kd * obs["velocity"]


def test_scaled_policy_gives_the_same_nondimensional_episode(arm_design) -> None:
    """Observations map as documented (position equal, velocity x 1/time), actions x torque, steps x time."""
    s1, s2, sc = arm_design.system1, arm_design.system2, arm_design.scales
    start, goal = np.zeros(2), np.array([np.pi / 2, -np.pi / 2])
    env1 = load_environment(s1, start, goal, time_limit_tau=5.0)
    env2 = load_environment(s2, start, goal, time_limit_tau=5.0)
    assert env2.control_timestep() == pytest.approx(env1.control_timestep() * sc.time, rel=1e-9)
    kp, kd = 8000.0, 6000.0  # N m / rad and N m s / rad on system 1
    pol1 = _pd_policy(kp, kd)
    pol2 = _pd_policy(kp * sc.torque, kd * sc.torque * sc.time)
    ts1, ts2 = env1.reset(), env2.reset()
    steps = 0
    while not ts1.last():
        np.testing.assert_allclose(ts2.observation["position"], ts1.observation["position"], atol=1e-10)
        np.testing.assert_allclose(ts2.observation["velocity"], ts1.observation["velocity"] / sc.time, atol=1e-9)
        assert ts2.reward == pytest.approx(ts1.reward, abs=1e-9) if steps else True
        ts1, ts2 = env1.step(pol1(ts1.observation)), env2.step(pol2(ts2.observation))
        steps += 1
    assert ts2.last()
    assert steps == 500
    assert ts1.observation["position"][0] > 0.5  # the policy really moved the arm


# ------------------------------------------------------------------ what load_environment accepts
@pytest.mark.parametrize(
    "source",
    [
        pytest.param(lambda: load_system(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"), id="System"),
        pytest.param(lambda: EXPERIMENTS / "systems" / "rigid_arm_earth.yaml", id="system-file"),
        pytest.param(lambda: str(RIGID_DESIGN), id="design-file"),
        pytest.param(lambda: load_design(RIGID_DESIGN), id="Design"),
    ],
)
def test_load_environment_accepts_a_system_a_path_or_a_design(source) -> None:
    """All four give the Earth arm (a design gives its designed system 2): the same model, step and bounds."""
    env = load_environment(source(), time_limit_tau=0.1)
    reference = load_environment(load_design(RIGID_DESIGN).system2, time_limit_tau=0.1)
    assert env.physics.model.opt.timestep == pytest.approx(reference.physics.model.opt.timestep, rel=1e-12)
    np.testing.assert_allclose(env.action_spec().maximum, reference.action_spec().maximum, rtol=1e-12)
    assert env.reset().observation["position"].shape == (2,)


def test_a_design_gives_system1_when_asked() -> None:
    env = load_environment(RIGID_DESIGN, which="system1", time_limit_tau=0.1)
    moon = load_system(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml")
    assert env.control_timestep() == pytest.approx(0.01 / moon.value("Omega"), rel=1e-9)


# ------------------------------------------------------------------ action bounds
def _with_tau_max(system: System, limits: tuple[float, float]) -> System:
    data = system.to_dict()
    data["parameters"] |= {f"tau_max{j + 1}": f"{v} N*m" for j, v in enumerate(limits)}
    return system_from_dict(data)


def test_action_spec_is_the_actuators_torque_limits(moon_arm: System) -> None:
    """With tau_max the spec is exactly +-tau_max, and an action beyond it reaches the actuator clipped."""
    env = load_environment(_with_tau_max(moon_arm, (900.0, 300.0)), time_limit_tau=0.1)
    spec = env.action_spec()
    np.testing.assert_array_equal(spec.maximum, [900.0, 300.0])
    np.testing.assert_array_equal(spec.minimum, [-900.0, -300.0])
    env.reset()
    env.step(np.array([5000.0, -5000.0]))
    np.testing.assert_array_equal(env.physics.data.ctrl, [900.0, -300.0])


@pytest.mark.parametrize("design_file", [RIGID_DESIGN, LINK_DESIGN], ids=["rigid_arm", "flexible_link"])
def test_default_bounds_scale_by_the_torque_factor(design_file) -> None:
    """Without tau_max the bound (twice the holding or Omega^2-accelerating torque) of system 2 is system 1's x torque scale."""
    d = load_design(design_file)
    b1 = load_environment(d.system1, time_limit_tau=0.1).action_spec().maximum
    b2 = load_environment(d.system2, time_limit_tau=0.1).action_spec().maximum
    assert np.all(b1 > 0) and np.all(np.isfinite(b1))
    np.testing.assert_allclose(b2, b1 * d.scales.torque, rtol=1e-9)


def test_default_bound_of_the_moon_arm_is_twice_its_inertia_torque(moon_arm: System) -> None:
    """Closed form at q = 0 (links stretched): joint 1's inertia about its axis, sum of J_yy + m r^2 + Ih1, times Omega^2 = 1, times 2."""
    p = moon_arm.values()
    l1, l2 = p["l1"], p["l2"]
    inertia1 = p["Ih1"] + p["J1yy"] + p["m1"] * (l1 / 2) ** 2 + p["M2"] * l1**2 + p["J2yy"] + p["m2"] * (l1 + l2 / 2) ** 2
    hold1 = p["g"] * (p["m1"] * l1 / 2 + p["M2"] * l1 + p["m2"] * (l1 + l2 / 2))
    bound = load_environment(moon_arm, time_limit_tau=0.1).action_spec().maximum[0]
    assert bound == pytest.approx(2 * max(inertia1, hold1), rel=1e-9)


# ------------------------------------------------------------------ a random policy
def _random_episode(env, seed: int) -> np.ndarray:
    """Uniform actions over the spec for a whole episode; returns the positions."""
    rng = np.random.default_rng(seed)
    spec = env.action_spec()
    ts, rows = env.reset(), []
    while not ts.last():
        ts = env.step(rng.uniform(spec.minimum, spec.maximum))
        rows.append(ts.observation["position"])
    return np.array(rows)


@pytest.mark.parametrize(
    "system",
    [
        pytest.param(lambda: load_design(RIGID_DESIGN).system1, id="moon_arm"),
        pytest.param(lambda: load_design(RIGID_DESIGN).system2, id="earth_arm"),
        pytest.param(lambda: load_design(LINK_DESIGN).system1, id="earth_link"),
        pytest.param(lambda: load_design(LINK_DESIGN).system2, id="moon_link"),
    ],
)
def test_a_random_policy_from_the_spec_does_not_diverge(system) -> None:
    """A whole episode (25 tau) of uniform random torques within the spec: no MuJoCo warning, finite state."""
    env = load_environment(system())
    positions = _random_episode(env, seed=1)
    assert len(positions) == pytest.approx(25 / (env.control_timestep() * system().value("Omega")), abs=1)
    assert np.isfinite(positions).all()
    assert all(env.physics.data.warning[w].number == 0 for w in _BAD)
    assert np.ptp(positions, axis=0).max() > 0.05  # the torques really moved the arm


def test_random_torques_far_beyond_the_spec_do_diverge() -> None:
    """Negative control for the test above: the same check fails when the bound is lifted and the torques are huge."""
    env = load_environment(load_design(LINK_DESIGN).system1, time_limit_tau=5.0)
    env.task.bounds = np.full(2, 1e12)  # N m, a trillion times the spec's
    with pytest.raises(PhysicsError):
        _random_episode(env, seed=1)


# ------------------------------------------------------------------ one policy drives both
def _lockstep(env1, env2, policy) -> tuple[np.ndarray, np.ndarray]:
    """Both environments driven by the same policy of system 1's observations; returns both observation histories."""
    ts1, ts2 = env1.reset(), env2.reset()
    obs1, obs2 = [], []
    while not ts1.last():
        assert not ts2.last()
        action = policy(ts1.observation)
        ts1, ts2 = env1.step(action), env2.step(action)
        obs1.append(np.concatenate([ts1.observation["position"], ts1.observation["velocity"], [ts1.reward]]))
        obs2.append(np.concatenate([ts2.observation["position"], ts2.observation["velocity"], [ts2.reward]]))
    assert ts2.last()
    return np.array(obs1), np.array(obs2)


def _random_policy(env, seed: int):
    rng = np.random.default_rng(seed)
    spec = env.action_spec()
    return lambda obs: rng.uniform(spec.minimum, spec.maximum)


def _nondimensional_gap(design: Design, obs1: np.ndarray, obs2: np.ndarray) -> float:
    """Largest difference of positions, velocities / Omega_1 (both in system-1 units) and rewards."""
    n = design.system1.n_joints
    scale = np.concatenate([np.ones(n), np.full(n, 1 / design.system1.value("Omega")), [1.0]])
    return float(np.max(np.abs(obs2 - obs1) * scale))


@pytest.mark.parametrize("design_file", [RIGID_DESIGN, LINK_DESIGN], ids=["rigid_arm", "flexible_link"])
@pytest.mark.parametrize("policy", ["random", "pd"])
def test_one_policy_drives_both_systems_to_the_same_nondimensional_trajectory(design_file, policy: str) -> None:
    """paired_environments: the same actions (system-1 units) give the same observations at every step, to rounding."""
    d = load_design(design_file)
    env1, env2 = paired_environments(d, time_limit_tau=5.0)
    assert isinstance(env2, ScaledEnvironment)
    np.testing.assert_allclose(env2.action_spec().maximum, env1.action_spec().maximum, rtol=1e-9)
    assert env2.control_timestep() == pytest.approx(env1.control_timestep(), rel=1e-9)
    bound = env1.action_spec().maximum
    act = (
        _random_policy(env1, seed=3)
        if policy == "random"
        else (lambda obs: np.clip(bound * obs["error"] - 0.5 * bound * obs["velocity"], -bound, bound))
    )
    obs1, obs2 = _lockstep(env1, env2, act)
    assert len(obs1) == pytest.approx(5 / (env1.control_timestep() * d.system1.value("Omega")), abs=1)
    assert np.ptp(obs1[:, : d.system1.n_joints], axis=0).max() > 0.05, "the policy should move the arm"
    assert _nondimensional_gap(d, obs1, obs2) < 1e-9


def test_a_non_equivalent_pair_gives_a_different_trajectory() -> None:
    """Negative control: the Earth arm with M2 10% heavy (Pi_M2 broken), the same random policy: positions differ by > 1e-3."""
    d = load_design(RIGID_DESIGN)
    data = d.system2.to_dict()
    m2 = d.system2.parameters["M2"]
    data["parameters"]["M2"] = f"{m2.value * 1.10!r} kg"
    off = replace(d, system2=system_from_dict(data))
    env1, env2 = paired_environments((off.system1, off.system2), time_limit_tau=5.0)
    env2 = ScaledEnvironment(env2.environment, ScaleFactors.of_systems(d.system1, d.system2))  # the nominal map
    obs1, obs2 = _lockstep(env1, env2, _random_policy(env1, seed=3))
    assert _nondimensional_gap(d, obs1, obs2) > 1e-3


@pytest.mark.parametrize(("kwargs", "key"), [
    ({"goal": [0.3]}, "goal"), ({"start": [0, 0, 0]}, "start"), ({"control_tau": 0}, "control_tau"),
    ({"control_tau": -1}, "control_tau"), ({"time_limit_tau": -1}, "time_limit_tau"), ({"which": "system3"}, "which"),
])  # fmt: skip
def test_bad_environment_arguments_are_input_errors(kwargs: dict, key: str) -> None:
    """They were broadcast (a goal of one angle for two joints), clamped to one step, or taken as system 2."""
    from equiv_bench.errors import InputError

    with pytest.raises(InputError, match=rf"^<argument>: {key}: got "):
        load_environment(RIGID_DESIGN, **kwargs)


@pytest.mark.parametrize("action", [[1.0], 1.0, [np.nan, 0.0], [1.0, 2.0, 3.0]])
def test_an_action_of_the_wrong_shape_is_refused_on_both_environments(action: object) -> None:
    """A scalar or a one-element action was broadcast to every joint."""
    from equiv_bench.errors import InputError

    env1, env2 = paired_environments(str(RIGID_DESIGN))  # a design file works as a design does
    for env in (env1, env2):
        env.reset()
        with pytest.raises(InputError, match="finite joint torques"):
            env.step(action)
        assert env.step(np.zeros(2)).observation["position"].shape == (2,)
