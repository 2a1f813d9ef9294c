"""The prototype in the loop on an MJCF arm of one's own (issue 22): identify MODEL.xml LOG, predict.

The seven-joint arm (models/arm7.xml) as built: link 4 +6% and link 6 -5% in mass, joint 2's
damping +40%, joint 4's Coulomb friction -30%, joint 2's encoder 2 mrad off, commands 2 ms late
(experiments/prototype_logs/arm7_excitation.yaml, shortened). The identified values hold the
truth within their intervals and differ from the design by far more (the negative control: a fit
that returned the design would fail); the as-built MJCF carries them; the Moon arm predicted
from a log of the built prototype (arm7_pd_run.yaml) is within its bound.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS, ROOT

from equiv_bench.cli import main
from equiv_bench.errors import InputError
from equiv_bench.identify.designs import ModelDesign, expand, load_design
from equiv_bench.identify.flight import Identified, pi_group_table
from equiv_bench.identify.logs import read_log
from equiv_bench.similitude.system import load_system

pytestmark = pytest.mark.slow

ARM7 = ROOT / "models" / "arm7.xml"
RECIPES = EXPERIMENTS / "prototype_logs"
#: What the recipe builds, by address (relative errors of the design's values; the offset absolute).
TRUTH_ERRORS = {"body.link4.mass": 0.06, "body.link6.mass": -0.05, "joint.joint2.damping": 0.4, "joint.joint4.frictionloss": -0.3}
TRUE_OFFSET, TRUE_DELAY = 0.002, 0.002
UNKNOWNS = "body.link4.mass,body.link6.mass,joint.joint2.damping,joint.joint4.frictionloss,joint.joint2.offset,joint.joint2.armature,joint.joint4.armature,delay"


def _cli(argv: list[object]) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue()


def _recipe(folder: Path, name: str, **changes: object) -> Path:
    data = yaml.safe_load((RECIPES / name).read_text())
    if "model" in data:
        data["model"] = str(ARM7)
    else:
        data["motion"]["experiment"] = str(EXPERIMENTS / "arm7_prototype_pd.yaml")
    path = folder / name
    path.write_text(yaml.safe_dump(data | changes))
    return path


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("arm7")
    out = {}
    for key, name, changes in (("excitation", "arm7_excitation.yaml", {"duration": "4 s"}), ("run", "arm7_pd_run.yaml", {})):
        rc, _ = _cli(["make-log", _recipe(folder, name, **changes), "-o", folder / f"{key}.csv", "--no-progress"])
        assert rc == 0
        out[key] = folder / f"{key}.csv"
    return out


@pytest.fixture(scope="module")
def identified(logs: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    results = tmp_path_factory.mktemp("results")
    rc, out = _cli(["identify", ARM7, logs["excitation"], "--unknowns", UNKNOWNS, "--results", results, "--json", "--no-progress"])
    assert rc == 0
    folder = Path(json.loads(out)["run_dir"])
    return folder, json.loads((folder / "identification.json").read_text())


def _truth(name: str) -> float:
    design = ModelDesign.load(ARM7).values()
    if name == "delay":
        return TRUE_DELAY
    if name == "joint.joint2.offset":
        return TRUE_OFFSET
    return design[name] * (1 + TRUTH_ERRORS.get(name, 0.0))


def test_an_mjcf_arm_is_identified_within_its_intervals(identified: tuple[Path, dict]) -> None:
    _, data = identified
    rows = {r["parameter"]: r for r in data["parameters"]}
    assert data["design_kind"] == "model" and data["joints"] == [f"joint{j}" for j in range(1, 8)]
    for name, row in rows.items():
        assert row["identifiable"], (name, row.get("note"))
        assert abs(row["identified"] - _truth(name)) <= row["interval"], (name, row["identified"], _truth(name), row["interval"])
    for name in (*TRUTH_ERRORS, "joint.joint2.offset"):  # the negative control: the design itself is far outside
        assert abs(rows[name]["design"] - _truth(name)) > 5 * rows[name]["interval"], name


def test_the_as_built_model_is_mjcf_with_the_identified_values(identified: tuple[Path, dict]) -> None:
    folder, data = identified
    rows = {r["parameter"]: r["identified"] for r in data["parameters"]}
    m = mujoco.MjModel.from_xml_path(str(folder / "as_built.xml"))
    assert m.body("link4").mass[0] == pytest.approx(rows["body.link4.mass"], rel=1e-12)
    assert m.dof_damping[m.joint("joint2").dofadr[0]] == pytest.approx(rows["joint.joint2.damping"], rel=1e-12)
    assert m.dof_frictionloss[m.joint("joint4").dofadr[0]] == pytest.approx(rows["joint.joint4.frictionloss"], rel=1e-12)
    design = mujoco.MjModel.from_xml_path(str(folder / "design.xml"))
    assert design.body("link4").mass[0] == pytest.approx(ModelDesign.load(ARM7).values()["body.link4.mass"], rel=1e-12)


def test_the_flight_arm_is_predicted_within_its_bound(logs: dict[str, Path], identified: tuple[Path, dict], tmp_path: Path) -> None:
    folder, _ = identified
    rc, out = _cli(["predict", EXPERIMENTS / "arm7_prototype_pd.yaml", logs["run"], "--identified", folder, "--samples", "6",
                    "--results", tmp_path, "--json", "--no-progress", "--check"])  # fmt: skip
    data = json.loads(out)
    assert rc == 0 and data["prediction"]["within_bound"], data["prediction"]["channels"]
    verdict = data["verdict"]
    assert not verdict["equivalent"] and any("body.link4.mass" in c for c in verdict["causes"]), verdict["causes"]


def test_joint_named_columns_are_the_numbered_ones(logs: dict[str, Path], tmp_path: Path) -> None:
    design = load_design(ARM7)
    text = logs["excitation"].read_text()
    for j, name in reversed(list(enumerate(design.joint_names, 1))):
        text = text.replace(f"q{j} [", f"q_{name} [").replace(f"qd{j} [", f"qd_{name} [").replace(f"tau{j} [", f"tau_{name} [")
    (tmp_path / "named.csv").write_text(text)
    a, b = read_log(logs["excitation"], 7, design.joint_names), read_log(tmp_path / "named.csv", 7, design.joint_names)
    assert np.array_equal(a.q.values, b.q.values) and np.array_equal(a.tau.values, b.tau.values)
    with pytest.raises(InputError, match=r"q_elbow.*q_<joint>.*joint1"):
        read_log(_renamed(tmp_path, text, "q_joint3 [", "q_elbow ["), 7, design.joint_names)


def _renamed(folder: Path, text: str, old: str, new: str) -> Path:
    (folder / "bad.csv").write_text(text.replace(old, new))
    return folder / "bad.csv"


def test_a_log_of_another_arm_is_refused_before_the_fit(logs: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                         capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    """The wrong design (here arm7 with every link twice as heavy) fails in seconds, not after a long fit."""
    heavy = re.sub(r'mass="([0-9.e+-]+)"', lambda m: f'mass="{2 * float(m.group(1))!r}"', ARM7.read_text())
    assert heavy != ARM7.read_text()
    (tmp_path / "heavy.xml").write_text(heavy)
    monkeypatch.setattr("equiv_bench.identify.identify._identify", lambda *a, **k: pytest.fail("the fit started"))
    rc = main(["identify", str(tmp_path / "heavy.xml"), str(logs["excitation"]), "--results", str(tmp_path / "r"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "times off what" in err and "another arm" in err, err


# ------------------------------------------------------------------ choosing the unknowns (no fit)
@pytest.mark.parametrize(
    ("text", "count"),
    [(None, 7 * 4 + 7 * 4 + 1), ("joint.*.damping", 7), ("auto,-joint.*.offset", 7 * 3 + 7 * 4 + 1), ("body.link7.inertia,delay", 11)],
)
def test_unknowns_by_pattern(text: str | None, count: int) -> None:
    design = load_design(ARM7)
    assert len(expand(text, design.candidates([]), design.default_unknowns(), "<argument>", design.not_seen())) == count


@pytest.mark.parametrize(
    ("text", "words"),
    [("body.link9.mass", "one of joint.joint1.armature"), ("body.link7.inertia,body.link7.mass", "not both"), ("", "comma-separated")],
)
def test_unknowns_that_are_no_unknown_are_one_error(text: str, words: str) -> None:
    design = load_design(ARM7)
    with pytest.raises(InputError, match=words):
        expand(text, design.candidates([]), design.default_unknowns(), "<argument>", design.not_seen())


# ------------------------------------------------------------------ a base the motion sees (issue 22, item 4)
def test_a_lighter_m1_moves_only_the_groups_it_is_in() -> None:
    """With the paper's base (m1, k1 = sqrt(J1xx / m1), Omega) and J1xx unseen (held at design), a 4%
    lighter m1 moved Pi_l1, Pi_l2, Pi_r1, Pi_r2 and Pi_g by -1.70% through k1: the table's base takes l1."""
    from equiv_bench.identify.designs import SystemDesign

    earth = load_system(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml")
    design = SystemDesign(earth)
    values = {"m1": 0.96 * earth.value("m1")}
    ident = Identified(design, values, {"m1": 1e-6}, {"m1": 1e-6}, {"m1": 0.0}, np.eye(1) * 1e-12, ["m1"], {"m1": 1.0}, np.zeros(2))
    rows = {r["group"]: r for r in pi_group_table(earth, ident, None)}
    for name in ("Pi_l2", "Pi_r1", "Pi_r2", "Pi_g"):
        if name in rows:
            assert abs(rows[name]["relative_deviation"] or 0.0) < 1e-12, (name, rows[name])
    assert rows["Pi_m2"]["relative_deviation"] == pytest.approx(1 / 0.96 - 1, rel=1e-9)  # m2 / m1 does move
