"""A diverging run is an error that names the step, the fastest mode and a stable step."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS

from equiv_bench.control import PD
from equiv_bench.errors import SimulationError
from equiv_bench.experiment.reference import JointReference
from equiv_bench.experiment.simulate import simulate
from equiv_bench.models import build_model
from equiv_bench.models.modes import natural_frequencies
from equiv_bench.similitude.system import load_system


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


def test_cli_divergence_is_one_line_quoting_mujoco_and_writes_no_log_file(tmp_path: Path) -> None:
    """A PID held for 0.1 tau diverges near t = 6.79 s: one stderr line with MuJoCo's time, no MUJOCO_LOG.TXT."""
    text = (EXPERIMENTS / "rigid_arm_pid.yaml").read_text()
    text = re.sub(r"period: .*", "period: {tau: 0.1}", text)
    text = text.replace("systems/", f"{EXPERIMENTS}/systems/").replace("designs/", f"{EXPERIMENTS}/designs/")
    path = tmp_path / "diverging.yaml"
    path.write_text(text)
    exe = Path(sys.executable).parent / "equiv-bench"
    cli = [str(exe)] if exe.exists() else [sys.executable, "-m", "equiv_bench.cli"]
    proc = subprocess.run(
        [*cli, "run", str(path), "--results", str(tmp_path / "r")], capture_output=True, text=True, cwd=tmp_path, timeout=120
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "diverged, seen by the check at t =" in proc.stderr and "MuJoCo, at the step it went unstable: Nan, Inf or huge value" in proc.stderr, proc.stderr
    when = float(re.search(r"Time = ([0-9]+\.[0-9]+)", proc.stderr).group(1))  # type: ignore[union-attr]
    assert 0 < when < 25.0
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert not (tmp_path / "r").exists() or not any((tmp_path / "r").rglob("report.json"))
