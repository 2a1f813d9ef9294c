"""The catalogue's Coulomb friction and payload: in the generated model, validated, and compensated (Eq. 25)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS

from equiv_bench.control import PD
from equiv_bench.control.base import Target
from equiv_bench.control.compensation import Compensated
from equiv_bench.errors import InputError
from equiv_bench.models import build_model
from equiv_bench.similitude.system import load_system, system_from_dict

EARTH = EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"


def _earth(**params: str) -> dict:
    data = load_system(EARTH).to_dict()
    data["parameters"] |= params
    return data


def test_friction_and_payload_in_the_model() -> None:
    system = system_from_dict(_earth(fc1="0.3 N*m", fc2="200 N*mm", mp="300 g", Jp="20 kg*cm^2"))
    m = build_model(system)
    np.testing.assert_allclose(m.dof_frictionloss[:2], [0.3, 0.2])
    payload = m.body("payload")
    assert payload.mass[0] == pytest.approx(0.3) and np.allclose(payload.inertia, 0.002)
    assert payload.parentid[0] == m.body("link2").id and np.allclose(m.body_pos[payload.id], [system.value("l2"), 0, 0])
    plain = build_model(load_system(EARTH))
    assert plain.dof_frictionloss.sum() == 0 and mujoco.mj_name2id(plain, mujoco.mjtObj.mjOBJ_BODY, "payload") == -1


@pytest.mark.parametrize(
    ("params", "key", "expected"),
    [({"fc1": "-0.1 N*m"}, "parameters.fc1", ">= 0"), ({"fc2": "0.1 N"}, "parameters.fc2", "dimension"), ({"Jp": "1 kg*m^2"}, "parameters.Jp", "payload mass mp")],
)
def test_bad_friction_or_payload(params: dict, key: str, expected: str) -> None:
    with pytest.raises(InputError) as err:
        system_from_dict(_earth(**params), source="f.yaml")
    assert err.value.key == key and expected in err.value.expected


def test_compensation_cancels_coulomb_friction_exactly() -> None:
    """With frictionloss (a constraint force) in the built arm, F = mj_inverse(built, M^-1 (w - C)) gives
    the built arm the design's acceleration under w, at any state (moving or not); the plain Eq. 25 does not."""
    design = build_model(load_system(EARTH))
    built = build_model(system_from_dict(_earth(m2="1.4 kg", fc1="0.3 N*m", fc2="0.2 N*m", cv1="0.1 N*m*s")))
    law = Compensated(PD({"Kp": np.full(2, 400.0), "Kd": np.full(2, 40.0)}, 2), design, built)
    rng = np.random.default_rng(1)
    dd, db = mujoco.MjData(design), mujoco.MjData(built)
    for qd_scale in (1.0, 0.0):  # sliding, and at rest (friction sticks)
        q, qd = rng.uniform(-1, 1, 2), qd_scale * rng.uniform(-1, 1, 2)
        F = law(0.0, q, qd, Target(q.copy(), np.zeros(2), np.zeros(2)), 1e-3)  # w = -Kd qd: friction is not small beside it
        w = law.last["inner"]
        for d, model, u in ((dd, design, w), (db, built, F)):
            d.qpos[:2], d.qvel[:2], d.ctrl[:2] = q, qd, u
            mujoco.mj_forward(model, d)
        np.testing.assert_allclose(db.qacc, dd.qacc, rtol=1e-6, atol=1e-6 * np.abs(dd.qacc).max())
        # Negative control: without the friction term (the plain formula) the accelerations differ.
        Mbar, Cbar = law.built(q, qd)
        M, C = law.desired(q, qd)
        db.ctrl[:2] = Mbar @ np.linalg.solve(M, w - C) + Cbar
        mujoco.mj_forward(built, db)
        assert np.abs(db.qacc - dd.qacc).max() > 0.1  # rad/s^2: about f_c / M_22, against 1e-4 above
