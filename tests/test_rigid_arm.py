"""The rigid-arm generator against the closed-form elbow-manipulator dynamics."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from equiv_bench.models import build_model
from equiv_bench.similitude.system import System, system_from_dict


def elbow_dynamics(p: dict[str, float], q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form ``M(q)`` and ``C(q, qd) + G(q) + c_v qd`` of the planar elbow arm.

    Links of mass m_i, COM offset lc_i, inertia J_i^yy about the (horizontal) joint axis,
    rotor inertias I_h added to the diagonal, joint-2 mass M2 a point at the elbow, gravity
    in the plane, q = 0 horizontal and positive angles raising the links.
    """
    m1, m2, l1 = p["m1"], p["m2"], p["l1"]
    lc1, lc2 = p["lc1"], p["lc2"]
    J1, J2 = p["J1yy"], p["J2yy"]
    c2 = math.cos(q[1])
    s2 = math.sin(q[1])
    M11 = p["Ih1"] + J1 + m1 * lc1**2 + J2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + p["M2"] * l1**2
    M12 = J2 + m2 * (lc2**2 + l1 * lc2 * c2)
    M22 = J2 + m2 * lc2**2 + p["Ih2"]
    M = np.array([[M11, M12], [M12, M22]])
    h = -m2 * l1 * lc2 * s2
    coriolis = np.array([h * (2 * qd[0] * qd[1] + qd[1] ** 2), -h * qd[0] ** 2])
    g = p["g"]
    G2 = g * m2 * lc2 * math.cos(q[0] + q[1])
    G1 = g * (m1 * lc1 + (m2 + p["M2"]) * l1) * math.cos(q[0]) + G2
    friction = np.array([p["cv1"] * qd[0], p["cv2"] * qd[1]])
    return M, coriolis + np.array([G1, G2]) + friction


def _random_arm(rng: np.random.Generator) -> tuple[System, dict[str, float]]:
    p = {
        "m1": rng.uniform(0.5, 80), "m2": rng.uniform(0.5, 80),
        "l1": rng.uniform(0.2, 6), "l2": rng.uniform(0.2, 6),
        "M1": rng.uniform(0, 20), "M2": rng.uniform(0, 20),
        "Ih1": rng.uniform(0, 5), "Ih2": rng.uniform(0, 5),
        "cv1": rng.uniform(0, 50), "cv2": rng.uniform(0, 50),
        "g": rng.uniform(0.5, 25), "Omega": rng.uniform(0.2, 10),
    }  # fmt: skip
    for i in (1, 2):
        p[f"lc{i}"] = rng.uniform(0.1, 0.9) * p[f"l{i}"]
        p[f"J{i}yy"] = rng.uniform(0.01, 100)
        p[f"J{i}zz"] = p[f"J{i}yy"] * rng.uniform(0.8, 1.2)
        p[f"J{i}xx"] = rng.uniform(0.0, 1.0) * min(p[f"J{i}yy"], p[f"J{i}zz"])
    units = {"m": "kg", "l": "m", "M": "kg", "I": "kg*m^2", "c": "kg*m^2/s", "J": "kg*m^2", "g": "m/s^2", "O": "1/s"}
    params = {k: f"{v!r} {units[k[0]]}" for k, v in p.items()}
    return system_from_dict({"kind": "rigid_arm", "name": "random_arm", "parameters": params}), p


@pytest.mark.parametrize("seed", range(5))
def test_mass_matrix_and_bias_match_closed_form(seed: int) -> None:
    """M(q) and C + G + c_v qd from MuJoCo equal the closed form at random states, 1e-9 relative."""
    rng = np.random.default_rng(seed)
    system, p = _random_arm(rng)
    model = build_model(system)
    data = mujoco.MjData(model)
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(model, data)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(model, data, M)
        bias = data.qfrc_bias - data.qfrc_passive
        M_ref, bias_ref = elbow_dynamics(p, q, qd)
        np.testing.assert_allclose(M, M_ref, rtol=1e-9, atol=1e-9 * np.abs(M_ref).max())
        np.testing.assert_allclose(bias, bias_ref, rtol=1e-9, atol=1e-9 * np.abs(bias_ref).max())


def test_parameters_reach_the_compiled_model(moon_arm: System) -> None:
    """Masses, inertias, armature, damping and gravity compile to the file's values exactly."""
    m = build_model(moon_arm)
    link1 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "link1")
    np.testing.assert_array_equal(m.body_mass[link1], 60.0)
    np.testing.assert_array_equal(m.body_inertia[link1], [0.044, 125.02, 125.02])
    np.testing.assert_array_equal(m.body_ipos[link1], [2.5, 0, 0])
    np.testing.assert_array_equal(m.dof_armature, [3.0, 3.0])
    np.testing.assert_array_equal(m.dof_damping, [0.0, 0.0])
    np.testing.assert_array_equal(m.opt.gravity, [0, 0, -1.64])
    jm2 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "joint2_mass")
    assert m.body_mass[jm2] == 6.0
    assert m.body_parentid[jm2] == link1
    assert m.actuator_ctrllimited.tolist() == [0, 0]


def test_torque_limits_become_ctrlrange(moon_arm: System) -> None:
    """tau_max_j limits motor j to +-tau_max_j; without it the motor is unlimited."""
    data = moon_arm.to_dict()
    data["parameters"]["tau_max1"] = "300 N*m"
    m = build_model(system_from_dict(data))
    assert m.actuator_ctrllimited.tolist() == [1, 0]
    np.testing.assert_array_equal(m.actuator_ctrlrange[0], [-300, 300])


def test_n_link_arm_builds() -> None:
    """A three-link arm builds with three joints, motors and the tip at the sum of lengths."""
    params = {"g": "9.81 m/s^2", "Omega": "1 1/s"}
    for i in (1, 2, 3):
        params |= {f"m{i}": "1 kg", f"J{i}xx": "0.001 kg*m^2", f"J{i}yy": "0.1 kg*m^2", f"J{i}zz": "0.1 kg*m^2",
                   f"l{i}": f"{0.5 * i} m", f"M{i}": "0.1 kg", f"Ih{i}": "0.01 kg*m^2"}  # fmt: skip
    m = build_model(system_from_dict({"kind": "rigid_arm", "name": "three", "parameters": params}))
    assert (m.njnt, m.nu) == (3, 3)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.site("tip").xpos, [3.0, 0, 0], atol=1e-12)
