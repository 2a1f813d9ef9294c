"""Both systems as dm_control environments: a policy mapped by the scale factors runs in lockstep."""

from __future__ import annotations

import numpy as np
import pytest

from equiv_bench.envs import load_environment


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
