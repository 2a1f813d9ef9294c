"""The Python API (equiv_bench.api, exported lazily from equiv_bench): systems, designs and experiments in memory."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import EXPERIMENTS, ROOT

import equiv_bench as eb
from equiv_bench import _EXPORTS
from equiv_bench.experiment.runner import prepare

MOON_FILE = EXPERIMENTS / "systems" / "rigid_arm_moon.yaml"
SLIDING = {"kind": "sliding_mode", "designed_on": "system2", "gains": {"lambda": "10 1/s", "K": "10 1/s^2", "Delta": "0.17 1/s"}}
MOVE = {"setpoint": {"start": [0, 0], "goal": ["pi/2", "-pi/2"]}}


def test_import_is_cheap() -> None:
    """`import equiv_bench` (what the command line imports) loads none of the heavy libraries."""
    code = "import equiv_bench, sys; print(sorted(m for m in ('numpy', 'pint', 'mujoco', 'pydantic', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


@pytest.mark.parametrize("name", sorted(_EXPORTS))
def test_every_export_resolves_and_is_documented(name: str) -> None:
    value = getattr(eb, name)
    assert value.__doc__ and value.__doc__.strip(), name
    assert name in dir(eb)


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no_such_thing"):
        eb.no_such_thing  # noqa: B018


def _moon_parameters() -> dict[str, str]:
    return {k: q.text for k, q in eb.load_system(MOON_FILE).parameters.items()}


def test_make_system_from_keywords_or_a_dict_is_the_file_system() -> None:
    params = _moon_parameters()
    by_kwargs = eb.make_system("rigid_arm", "moon_arm", **params)
    by_dict = eb.make_system("rigid_arm", "moon_arm", params)
    shipped = eb.load_system(MOON_FILE)
    for s in (by_kwargs, by_dict):
        assert s.values() == shipped.values()
    assert "moon_arm" in repr(by_kwargs) and "m1=60 kg" in repr(by_kwargs)


def test_make_system_reports_the_bad_parameter() -> None:
    with pytest.raises(eb.InputError, match=r"parameters\.m2: got '-1 kg'; expected a positive value"):
        eb.make_system("rigid_arm", "bad", {**_moon_parameters(), "m2": "-1 kg"})


def test_design_scale_factors_print_as_named_numbers() -> None:
    d = eb.design(MOON_FILE, {"g": "9.81 m/s^2", "m1": "1.27 kg", "J1xx": "0.72 kg*cm^2"}, name="earth_arm")
    text = repr(d)
    assert "Fraction" not in text and "time=0.215598" in text and "torque=0.0352039" in text
    assert repr(d.scales).startswith("ScaleFactors(system2/system1: time=")
    assert d.scales.named()["frequency"] == pytest.approx(4.638, rel=1e-3)


def test_a_wrong_design_is_an_input_error() -> None:
    with pytest.raises(eb.InputError, match=r"fix: .*dimensionally independent"):
        eb.design(MOON_FILE, {"m1": "1 kg", "m2": "1 kg", "g": "9.81 m/s^2"}, name="x")


@pytest.fixture(scope="module")
def earth() -> eb.Design:
    return eb.load_design(EXPERIMENTS / "designs" / "rigid_arm_earth.yaml")


@pytest.fixture(scope="module")
def in_memory(earth: eb.Design) -> eb.Result:
    exp = eb.make_experiment(
        "in_memory", earth.system1, earth.system2, controller=SLIDING, reference=MOVE, duration={"system2": "5 s"}, tolerance=1e-9
    )
    return eb.run(exp)


def test_an_experiment_in_memory_is_the_file_experiment_exactly(in_memory: eb.Result) -> None:
    """Systems carried inline (System.to_dict, full precision) give bit-identical runs to the shipped files."""
    from_file = eb.run(EXPERIMENTS / "rigid_arm_sliding_mode.yaml")
    for label in ("system1", "system2"):
        np.testing.assert_array_equal(in_memory.trajectory(label).q, from_file.trajectory(label).q)
        np.testing.assert_array_equal(in_memory.trajectory(label).u, from_file.trajectory(label).u)
    assert in_memory.equivalent and in_memory.errors == from_file.errors


def test_result_reads_as_numbers_and_arrays(in_memory: eb.Result) -> None:
    r = in_memory
    assert r.verdict.equivalent and r.verdict.text.startswith("EQUIVALENT") and r.errors["q"] <= 1e-9
    assert set(r.relative_errors) >= {"q", "qd", "torque"} and max(r.relative_errors[c] for c in ("q", "qd", "torque")) <= 1e-9
    assert set(r.scale_factors) == {"time", "length", "mass", "force", "torque", "frequency"}
    t1, t2 = r.trajectory("system1"), r.trajectory("system2")
    assert isinstance(t1.q, np.ndarray) and t1.q.shape == t2.q.shape
    assert t2.t[-1] == pytest.approx(t1.t[-1] * r.scale_factors["time"], rel=1e-12)
    np.testing.assert_allclose(r.nondimensional("system2")["tau"], r.nondimensional("system1")["tau"], rtol=1e-12)
    assert "EQUIVALENT" in repr(r) and "torque x0.0352039" in repr(r)
    with pytest.raises(eb.InputError, match="system1 or system2"):
        r.trajectory("system3")


def test_result_writes_the_run_folder(in_memory: eb.Result, tmp_path: Path) -> None:
    folder = in_memory.write(tmp_path, csv=True)
    assert (folder / "report.json").is_file() and (folder / "system1.csv").is_file()
    assert folder.parent.name == "in_memory"


def test_assert_equivalent_passes_and_its_negative_control_fails(in_memory: eb.Result, earth: eb.Design) -> None:
    """The failure message is the verdict's explanation: the error, the tolerance, the pi group that differs."""
    assert eb.assert_equivalent(in_memory) is in_memory
    heavy = eb.make_experiment(
        "heavy_elbow",
        earth.system1,
        {"system": earth.system2.to_dict(), "errors": {"M2": 0.10}},
        controller=SLIDING,
        reference=MOVE,
        duration={"system2": "5 s"},
        tolerance=1e-9,
    )
    with pytest.raises(AssertionError) as failure:
        eb.assert_equivalent(heavy)
    message = str(failure.value)
    assert message.startswith("heavy_elbow: moon_arm vs earth_arm_as_built: NOT EQUIVALENT")
    assert "> tolerance 1e-09" in message and "Pi_M2 +10.00%" in message and "actuator torques" in message
    eb.assert_not_equivalent(heavy)
    with pytest.raises(AssertionError, match="expected NOT equivalent"):
        eb.assert_not_equivalent(in_memory)


def test_assert_equivalent_takes_a_tighter_tolerance(in_memory: eb.Result) -> None:
    with pytest.raises(AssertionError, match="asked: every channel within 1e-20"):
        eb.assert_equivalent(in_memory, tolerance=1e-20)


def test_relative_paths_of_an_in_memory_experiment_follow_base_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Paths resolve against base_dir (default: the current folder); a wrong folder is one InputError naming the file."""
    data = {
        "name": "paths",
        "system1": "systems/rigid_arm_moon.yaml",
        "system2": {"design": "designs/rigid_arm_earth.yaml"},
        "controller": SLIDING,
        "reference": MOVE,
        "duration": {"system2": "5 s"},
    }
    assert prepare(eb.experiment_from_dict(data, base_dir=EXPERIMENTS)).sides["system1"].plant.name == "moon_arm"
    monkeypatch.chdir(EXPERIMENTS)
    assert prepare(eb.experiment_from_dict(data)).sides["system2"].plant.name == "earth_arm"
    monkeypatch.chdir(tmp_path)
    with pytest.raises(eb.InputError, match=r"<memory>: system1: got 'systems/rigid_arm_moon\.yaml'; expected an existing system file \(there is no file systems/rigid_arm_moon\.yaml\)"):
        prepare(eb.experiment_from_dict(data))


def test_an_experiment_needs_exactly_one_source_per_system(earth: eb.Design) -> None:
    with pytest.raises(eb.InputError, match=r"system2: .*exactly one of 'file', 'design', 'system', 'model'"):
        eb.make_experiment(
            "x",
            earth.system1,
            {"file": "a.yaml", "system": earth.system2.to_dict()},
            controller=SLIDING,
            reference=MOVE,
            duration={"system2": "5 s"},
        )


CUSTOM_LAW = '''
from typing import ClassVar

from equiv_bench.control import Controller
from equiv_bench.similitude.units import Dimension


class SpringDamper(Controller):
    """u = Kp (q_ref - q) - Kd qd: a PD law of the user's own."""

    PARAMS: ClassVar = {"Kp": Dimension.of(M=1, L=2, T=-2), "Kd": Dimension.of(M=1, L=2, T=-1)}

    def torque(self, t, q, qd, target, dt):
        return self.gains["Kp"] * (target.q - q) - self.gains["Kd"] * qd
'''


def test_a_controller_module_beside_the_experiment_needs_no_pythonpath(tmp_path: Path) -> None:
    """`kind: my_laws:SpringDamper` with my_laws.py next to the experiment file: run from another folder, no PYTHONPATH."""
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "my_laws.py").write_text(CUSTOM_LAW)
    (folder / "custom.yaml").write_text(
        textwrap.dedent(
            f"""\
            name: custom_law
            system1: {MOON_FILE}
            system2: {{design: {EXPERIMENTS / "designs" / "rigid_arm_earth.yaml"}}}
            controller: {{kind: "my_laws:SpringDamper", designed_on: system2, gains: {{Kp: 400 N*m/rad, Kd: 60 N*m*s/rad}}}}
            reference: {{setpoint: {{start: [0, 0], goal: [pi/2, -pi/2]}}}}
            duration: {{system2: 1 s}}
            tolerance: 1e-9
            expect_equivalent: true
            output: {{plots: false, trajectories: false}}
            """
        )
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in __import__("os").environ.items() if k != "PYTHONPATH"}
    run = [sys.executable, "-m", "equiv_bench.cli", "run", str(folder / "custom.yaml"), "--results", str(tmp_path / "r"), "--check"]
    proc = subprocess.run(run, cwd=elsewhere, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "EQUIVALENT" in proc.stdout
    (folder / "custom.yaml").write_text((folder / "custom.yaml").read_text().replace("my_laws:", "no_such_laws:"))
    proc = subprocess.run(run, cwd=elsewhere, env=env, capture_output=True, text=True)  # negative control
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "controller.kind: got 'no_such_laws:SpringDamper'; expected an importable 'module:Class'" in proc.stderr


def test_each_experiment_gets_its_own_laws_module(tmp_path: Path) -> None:
    """Two studies in one process, each with its own laws.py defining Law: each gets its own class
    (not the first one's from the module cache or sys.path); a module that fails to import is one error."""
    from equiv_bench.control import load_controller_class

    classes = {}
    for name, gain in (("a", 1.0), ("b", 2.0)):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "laws.py").write_text(CUSTOM_LAW.replace("class SpringDamper", "class Law") + f"\nLaw.GAIN = {gain}\n")
        classes[name] = load_controller_class("laws:Law", search_dir=folder)
    assert classes["a"].GAIN == 1.0 and classes["b"].GAIN == 2.0  # type: ignore[attr-defined]
    assert Path(sys.modules[classes["b"].__module__].__file__).parent == tmp_path / "b"  # type: ignore[arg-type]
    assert str(tmp_path / "a") not in sys.path  # only the latest study's folder stays on it
    assert load_controller_class("laws:Law", search_dir=tmp_path / "a").GAIN == 1.0  # type: ignore[attr-defined]
    for name, body, words in (
        ("syntax", "def broken(:\n", ["a module that parses", "broken_syntax.py:1"]),
        ("raises", "raise RuntimeError('no license')\n", ["a module that imports", "RuntimeError", "no license"]),
    ):
        (tmp_path / f"broken_{name}.py").write_text(body)
        with pytest.raises(eb.InputError) as info:
            load_controller_class(f"broken_{name}:Law", file="exp.yaml", search_dir=tmp_path)
        assert all(w in str(info.value) for w in ["controller.kind", *words]), str(info.value)


@pytest.mark.parametrize(
    ("call", "key"),
    [
        (lambda: eb.make_system("rigid_arm", "x", "m1=60kg"), "parameters"),
        (lambda: eb.system_from_dict(None), "<top level>"),
        (lambda: eb.system_from_dict([1]), "<top level>"),
        (lambda: eb.load_system(5), "path"),
        (lambda: eb.load_experiment(None), "path"),
        (lambda: eb.experiment_from_dict(None), "<top level>"),
        (lambda: eb.run(None), "experiment"),
        (lambda: eb.assert_equivalent(None), "experiment"),
        (lambda: eb.sweep(None), "experiment"),
        (lambda: eb.pi_groups("moon"), "system"),
        (lambda: eb.design(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml", ["g"], name="e"), "fix"),
        (lambda: eb.design(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml", {"g": "9.81 m/s^2", "m1": "1.27 kg", "J1xx": "0.72 kg*cm^2"}, name=""), "name"),
        (lambda: eb.make_experiment("x", "a.yaml", "b.yaml", controller={"kind": "pd"}, reference={}, duration=1.0), "duration"),
        (lambda: eb.sweep(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml", samples="4"), "samples"),
        (lambda: eb.sweep(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml", seed=-1), "seed"),
    ],
)
def test_wrong_python_types_are_input_errors_naming_the_argument(call: Callable[[], object], key: str) -> None:
    """They were TypeError, AttributeError or IndexError from deep inside pathlib, numpy or the loaders."""
    with pytest.raises(eb.InputError, match=rf": {re.escape(key)}: got "):
        call()


@pytest.mark.parametrize("tolerance", [math.nan, math.inf, -1.0, 0.0, "x", True, [1e-9]])
@pytest.mark.parametrize("check", ["assert_equivalent", "assert_not_equivalent"])
def test_a_tolerance_that_is_no_number_is_refused_before_the_run(monkeypatch: pytest.MonkeyPatch, check: str, tolerance: object) -> None:
    """tolerance=nan made every comparison false: assert_not_equivalent returned normally on an
    equivalent pair (a negative control that passes); 'x' was a TypeError after the whole run."""
    monkeypatch.setattr("equiv_bench.api.run", lambda *a, **k: pytest.fail("the run started before the argument was checked"))
    with pytest.raises(eb.InputError, match=r": tolerance: got .*expected a finite number > 0"):
        getattr(eb, check)(EXPERIMENTS / "rigid_arm_sliding_mode.yaml", tolerance=tolerance)


@pytest.mark.parametrize(
    ("call", "key"),
    [
        (lambda: eb.sweep(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml", executor="threads"), "executor"),
        (lambda: eb.scale_mjcf(ROOT / "models" / "arm6.xml", "x.xml", length=math.nan, mass=2, time=1), "length"),
        (lambda: eb.scale_mjcf(ROOT / "models" / "arm6.xml", "x.xml", gravity=math.inf, mass=2, time=1), "gravity"),
        (lambda: eb.check_mjcf(ROOT / "models" / "arm6.xml", ROOT / "models" / "arm6.xml", tol=math.nan), "tol"),
        (lambda: eb.check_mjcf(ROOT / "models" / "arm6.xml", ROOT / "models" / "arm6.xml", random_controls=1.5), "random_controls"),
    ],
)
def test_the_api_checks_numbers_before_the_work(call: Callable[[], object], key: str) -> None:
    with pytest.raises(eb.InputError, match=rf": {re.escape(key)}: got "):
        call()


def test_a_misspelt_fixed_name_and_a_check_of_no_steps_are_named() -> None:
    """{'zz': '1 kg'} said 'expected exactly 3 quantities'; check_mjcf(steps=0) reported 'NOT equivalent over 0 steps'."""
    with pytest.raises(eb.InputError, match=r"fix\.zz: got '1 kg'; expected a parameter of"):
        eb.design(MOON_FILE, {"zz": "1 kg"}, name="e")
    model = ROOT / "models" / "arm6.xml"
    with pytest.raises(eb.InputError, match=r"steps: got 0; expected a whole number of steps >= 1"):
        eb.check_mjcf(model, model, steps=0)
