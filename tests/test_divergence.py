"""A diverging run is an error that names the step, the fastest mode and a stable step."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS

from equiv_bench.controllers import PD
from equiv_bench.errors import SimulationError
from equiv_bench.models import build_model
from equiv_bench.modes import natural_frequencies
from equiv_bench.reference import JointReference
from equiv_bench.simulate import simulate
from equiv_bench.system import load_system


def test_too_large_step_on_the_flexible_link_is_reported_not_reset() -> None:
    """Three times the explicit stability limit 2/omega_max: MuJoCo would auto-reset; we stop with advice."""
    model = build_model(load_system(EXPERIMENTS / "systems" / "flexible_link_earth.yaml"))
    omega_max = natural_frequencies(model).max()
    model.opt.timestep = 3 * 2 / omega_max
    ref = JointReference(np.zeros(2), np.ones(2))
    with pytest.raises(SimulationError) as info:
        simulate(model, PD({"Kp": 5.0, "Kd": 1.0}, 2), lambda t: ref.target(t, 1.0), np.zeros(2), 1.0, where="flex")
    msg = str(info.value)
    assert "diverged" in msg and f"timestep {model.opt.timestep:.3g} s" in msg
    fastest = float(re.search(r"fastest mode is ([0-9.e+]+) rad/s", msg).group(1))
    assert fastest == pytest.approx(omega_max, rel=1e-5)
    stable = float(re.search(r"use timestep ([0-9.e+-]+) s", msg).group(1))
    assert stable < 2 / omega_max


def test_default_step_is_stable_and_a_quarter_of_the_limit() -> None:
    """The generated default is 0.25 x 2 / omega_max (or 1e-3/Omega when nothing is stiff)."""
    model = build_model(load_system(EXPERIMENTS / "systems" / "flexible_link_earth.yaml"))
    omega_max = natural_frequencies(model).max()
    assert model.opt.timestep == pytest.approx(0.25 * 2 / omega_max, rel=1e-9)
    rigid = mujoco.MjModel.from_xml_path(str(EXPERIMENTS.parent / "models" / "rigid_arm_moon.xml"))
    assert rigid.opt.timestep == pytest.approx(1e-3 / 1.0)
