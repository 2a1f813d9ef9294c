"""The verdict on every channel (issue 14): motion and torques, the explanation in words, and a
diagnosis that checks instead of guessing."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS

from equiv_bench.experiment.compare import channel_scale, compare, relative_to
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import RunResult, run

EARTH = EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"


def sliding_mode(tmp_path: Path, name: str, system2: object, **extra: object) -> Path:
    """The VI.A sliding-mode experiment with another system 2 (absolute paths, written to tmp_path)."""
    data = yaml.safe_load((EXPERIMENTS / "rigid_arm_sliding_mode.yaml").read_text())
    data |= {"name": name, "system1": str(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml"), "system2": system2} | extra
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def wrong_earth_file(tmp_path: Path, parameter: str, error: float) -> Path:
    """The designed Earth arm's system file with one parameter deliberately wrong."""
    data = yaml.safe_load(EARTH.read_text())
    value, unit = data["parameters"][parameter].split(" ", 1)
    data["parameters"][parameter] = f"{float(value) * (1 + error)!r} {unit}"
    data["name"] = f"earth_arm_{parameter}_wrong"
    path = tmp_path / f"earth_{parameter}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# ------------------------------------------------------------------ channels
def test_relative_error_is_taken_against_the_channel_scale() -> None:
    """A torque channel of order 1e5 with an absolute error of 1 is 1e-5 relative; an angle channel of range 2 with 1e-3 is 5e-4."""
    tau = np.linspace(0, 1, 11)
    q1 = np.stack([np.linspace(-1, 1, 11), np.zeros(11)], axis=1)
    u1 = 1e5 * np.ones((11, 2))
    nd1 = {"tau": tau, "q": q1, "torque": u1}
    nd2 = {"tau": tau, "q": q1 + 1e-3, "torque": u1 + np.where(np.arange(11) == 7, 1.0, 0.0)[:, None]}
    c = compare(nd1, nd2)
    assert c.errors["q"].scale == pytest.approx(2.0) and c.errors["q"].relative == pytest.approx(5e-4)
    assert c.errors["torque"].scale == pytest.approx(1e5)  # a constant load: its peak, not its zero range
    assert c.errors["torque"].relative == pytest.approx(1e-5) and c.errors["torque"].at_tau == pytest.approx(0.7)
    assert channel_scale(np.zeros((3, 2))) == 0.0
    assert relative_to(0.0, 0.0) == 0.0 and relative_to(1e-16, 0.0) == float("inf")


def test_the_explanation_names_every_failing_channel() -> None:
    """Torques alone failing: "the joint motion agrees"; torques and deflection failing: both named, no motion claim."""
    from equiv_bench.experiment.verdict import ChannelVerdict, _explain

    def channels(deflection: float) -> dict[str, ChannelVerdict]:
        figures = {"q": 1e-12, "qd": 2e-12, "torque": 0.1, "deflection": deflection}
        return {c: ChannelVerdict(c, r, r, 1.0, 1e-8) for c, r in figures.items()}

    alone = _explain(channels(3e-12), model_based=True, compensated=False, command=None)
    assert alone.startswith("the joint motion agrees") and "torques differ by 10.00%" in alone
    both = _explain(channels(0.5), model_based=True, compensated=False, command=None)
    assert "motion agrees" not in both and "torques differ by 10.00%" in both and "tip deflection by 50.00%" in both, both


# ------------------------------------------------------------------ the hole of issue 14
@pytest.fixture(scope="module")
def wrong_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, RunResult]:
    tmp = tmp_path_factory.mktemp("wrong")
    out = {}
    for parameter, error in (("l2", -0.05), ("Ih1", 0.05)):
        out[parameter] = run(load_experiment(sliding_mode(tmp, f"wrong_{parameter}", str(wrong_earth_file(tmp, parameter, error)))))
    return out


@pytest.mark.parametrize(("parameter", "error"), [("l2", -0.05), ("Ih1", 0.05)])
def test_wrong_system_file_under_sliding_mode_is_not_equivalent(wrong_files: dict[str, RunResult], parameter: str, error: float) -> None:
    """The design model is the same wrong file, so it cancels the plant: the motion agrees to rounding,
    the torques do not, and the verdict says so in words, naming the pi group and the torque channel."""
    r = wrong_files[parameter]
    assert r.comparison.relative_error("q") < 1e-12 and r.comparison.relative_error("qd") < 1e-12
    assert not r.equivalent
    assert r.verdict.failing == ["torque"]
    assert r.comparison.relative_error("torque") > 1e3 * r.verdict.channels["torque"].tolerance  # far above rounding
    assert [m.name for m in r.differing] == [parameter]
    text = r.verdict.text
    assert text.startswith("NOT EQUIVALENT") and "controller's model cancels the difference" in text
    assert "torques differ by" in text and f"Pi_{parameter} {error:+.2%}" in text


def test_correct_file_under_sliding_mode_is_equivalent(tmp_path: Path) -> None:
    """Positive control of the test above: the designed Earth file, the same law: every channel at rounding level."""
    r = run(load_experiment(sliding_mode(tmp_path, "right", str(EARTH))))
    assert r.equivalent and r.differing == []
    assert all(v.relative < 1e-12 for v in r.verdict.channels.values())
    assert r.verdict.text.startswith("EQUIVALENT")


def test_errors_on_the_design_still_fail_on_every_channel(tmp_path: Path) -> None:
    """With `errors:` the controller keeps the nominal model, so the motion differs too (this already worked)."""
    r = run(load_experiment(sliding_mode(tmp_path, "errors", {"design": str(EXPERIMENTS / "designs" / "rigid_arm_earth.yaml"), "errors": {"l2": -0.05}})))
    assert not r.equivalent
    assert {"q", "qd", "torque"} <= set(r.verdict.failing)
    assert [m.name for m in r.differing] == ["l2"]
    assert "Pi_l2 -5.00%" in r.verdict.text


# ------------------------------------------------------------------ diagnosis
HIDDEN = """
    from equiv_bench.control.pd import PD


    class HiddenBias(PD):
        '''PD plus 2 N m on every joint: a dimensional constant the class does not declare.'''

        def torque(self, t, q, qd, target, dt):
            return super().torque(t, q, qd, target, dt) + 2.0


    class DeclaredBias(PD):
        '''The same bias, declared as a torque parameter: Eq. 27 maps it.'''

        PARAMS = PD.PARAMS | {"bias": PD.OPTIONAL["tau_max"]}

        def torque(self, t, q, qd, target, dt):
            return super().torque(t, q, qd, target, dt) + self.gains["bias"]
"""


def user_law(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, kind: str, gains: dict[str, str]) -> RunResult:
    (tmp_path / "user_laws.py").write_text(textwrap.dedent(HIDDEN))
    monkeypatch.syspath_prepend(str(tmp_path))
    controller = {"kind": f"user_laws:{kind}", "designed_on": "system2", "gains": gains}
    path = sliding_mode(tmp_path, kind, {"design": str(EXPERIMENTS / "designs" / "rigid_arm_earth.yaml")}, controller=controller)
    return run(load_experiment(path))


def test_a_hidden_dimensional_constant_in_a_user_law_is_named(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """No pi group differs and the steps scale: the diagnosis probes the law and names the undeclared parameter."""
    r = user_law(tmp_path, monkeypatch, "HiddenBias", {"Kp": "400 N*m/rad", "Kd": "60 N*m*s/rad"})
    assert not r.equivalent and r.differing == []
    (cause,) = r.verdict.causes
    assert "does not scale by Eq. 27" in cause and "does not declare" in cause and "user_laws:HiddenBias" in cause


def test_the_same_constant_declared_is_mapped_and_equivalent(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Negative control of the diagnosis: declared, the bias scales by the torque factor and both systems agree."""
    r = user_law(tmp_path, monkeypatch, "DeclaredBias", {"Kp": "400 N*m/rad", "Kd": "60 N*m*s/rad", "bias": "2 N*m"})
    assert r.equivalent, r.verdict.text


def test_an_unscaled_step_is_named(tmp_path: Path) -> None:
    """The same step in seconds on both: the diagnosis names the step (Omega h differs), not a pi group."""
    path = sliding_mode(
        tmp_path, "unscaled", {"design": str(EXPERIMENTS / "designs" / "rigid_arm_earth.yaml")}, simulation={"timestep": {"seconds": "1e-4 s"}}
    )
    r = run(load_experiment(path))
    assert not r.equivalent and r.differing == []
    assert any("physics step is not scaled" in c for c in r.verdict.causes), r.verdict.causes
