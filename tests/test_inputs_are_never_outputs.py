"""Inputs are never outputs: no command writes onto a file it reads, ``--force`` or not, and
``--force`` replaces only what the command itself writes.

Every case was a lost input before (``make-log R.yaml -o R.yaml --force`` replaced the recipe with
the log; ``examples DIR --force`` deleted the user's own files under DIR/docs/).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
import yaml
from conftest import EXPERIMENTS, ROOT

from equiv_bench.cli import main

RECIPE = EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml"


def one_line(capsys: pytest.CaptureFixture[str], *argv: object) -> str:
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, (rc, err)
    return err


@pytest.fixture
def recipe(tmp_path: Path) -> Path:
    """A short copy of the shipped excitation recipe, beside its own system file."""
    (tmp_path / "systems").mkdir()
    shutil.copy(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml", tmp_path / "systems")
    data = yaml.safe_load(RECIPE.read_text()) | {"system": "systems/rigid_arm_earth.yaml", "duration": "0.2 s"}
    path = tmp_path / "R.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _must_not_simulate(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        pytest.fail("the work started before the output was checked")

    monkeypatch.setattr("equiv_bench.identify.synthetic.make_log", refuse)


def test_make_log_onto_its_recipe_is_refused_with_force(recipe: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    before = recipe.read_bytes()
    err = one_line(capsys, "make-log", recipe, "-o", recipe, "--force")
    assert "R.yaml" in err and recipe.read_bytes() == before


def test_make_log_onto_a_file_its_recipe_reads_is_refused_before_the_work(
    recipe: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    system = tmp_path / "systems" / "rigid_arm_earth.yaml"
    link = tmp_path / "system.csv"
    os.link(system, link)  # another name of the recipe's system file
    before = system.read_bytes()
    _must_not_simulate(monkeypatch)
    err = one_line(capsys, "make-log", recipe, "-o", link, "--force")
    assert "reads" in err and system.read_bytes() == before


@pytest.mark.parametrize("name", ["R.truth.yaml", "R.xml", "log.txt"])
def test_make_log_writes_only_a_csv_log(recipe: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str) -> None:
    """A log only replaces a log: ``-o R.truth.yaml --force`` replaced an earlier truth with a log."""
    target = tmp_path / name
    target.write_text("# an earlier truth\n")
    err = one_line(capsys, "make-log", recipe, "-o", target, "--force")
    assert ".csv" in err and target.read_text() == "# an earlier truth\n"


def test_make_log_with_force_replaces_its_own_log(recipe: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The positive control: the log and its truth are replaced by a new run with --force."""
    log = tmp_path / "R.csv"
    assert main(["make-log", str(recipe), "-o", str(log)]) == 0
    log.write_text("stale\n")
    assert main(["make-log", str(recipe), "-o", str(log), "--force"]) == 0
    assert log.read_text().startswith("#") and (tmp_path / "R.truth.yaml").is_file()


def test_design_output_onto_its_own_system_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    shutil.copy(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml", tmp_path / "moon.yaml")
    design = yaml.safe_load((EXPERIMENTS / "designs" / "rigid_arm_earth.yaml").read_text()) | {"system": "moon.yaml", "output": "moon.yaml"}
    (tmp_path / "d.yaml").write_text(yaml.safe_dump(design))
    before = (tmp_path / "moon.yaml").read_bytes()
    err = one_line(capsys, "design", tmp_path / "d.yaml", "--write", "--force")
    assert "moon.yaml" in err and (tmp_path / "moon.yaml").read_bytes() == before


def test_build_onto_its_system_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    system = tmp_path / "moon.yaml"
    shutil.copy(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml", system)
    before = system.read_bytes()
    one_line(capsys, "build", system, "-o", system, "--force")
    assert system.read_bytes() == before


def test_check_scaled_plot_onto_a_model_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "arm6.xml"
    shutil.copy(ROOT / "models" / "arm6.xml", model)
    assert main(["scale", str(model), "-o", str(tmp_path / "moon.xml"), "--gravity", "1.62 m/s^2", "--length", "2", "--mass", "8"]) == 0
    before = model.read_bytes()
    capsys.readouterr()
    one_line(capsys, "check-scaled", model, tmp_path / "moon.xml", "--plot", model, "--force")
    assert model.read_bytes() == before


def test_examples_force_replaces_only_the_example_files(tmp_path: Path) -> None:
    dest = tmp_path / "x"
    assert main(["examples", str(dest)]) == 0
    mine = [dest / "docs" / "my_notes.md", dest / "experiments" / "my_arm.yaml", dest / "models" / "sub" / "mine.xml"]
    for path in mine:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("mine\n")
    shipped = dest / "experiments" / "rigid_arm_pid.yaml"
    shipped.write_text("# edited\n")
    assert main(["examples", str(dest), "--force"]) == 0
    assert all(p.read_text() == "mine\n" for p in mine), "a file of the user's was removed or changed"
    assert shipped.read_text() == (EXPERIMENTS / "rigid_arm_pid.yaml").read_text()
    assert not [p for p in dest.iterdir() if p.name.startswith(".")], "a staging folder was left"


# ------------------------------------------------------------------ the results root is shared ground
@pytest.mark.parametrize("content", ["[1, 2, 3]", "null", '{"created_unix": "abc"}', '{"verdict": {"channels": {"q": 1}}}', "{trunc"])
def test_a_foreign_report_in_the_results_root_is_skipped_with_a_warning(tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str) -> None:
    """One foreign or corrupt report.json anywhere under the root made every later command exit 1 with
    a traceback from the index page, after writing its own folder complete."""
    root = tmp_path / "results"
    foreign = root / "someone_else" / "run-1"
    foreign.mkdir(parents=True)
    (foreign / "report.json").write_text(content)
    design = EXPERIMENTS / "designs" / "rigid_arm_earth.yaml"
    data = yaml.safe_load((EXPERIMENTS / "rigid_arm_sliding_mode.yaml").read_text())
    data |= {"system1": str(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml"), "system2": {"design": str(design)}, "duration": {"system2": "0.1 s"}}
    data["output"] = {"plots": False}
    exp = tmp_path / "e.yaml"
    exp.write_text(yaml.safe_dump(data))
    assert main(["run", str(exp), "--results", str(root)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "warning" in err and str(foreign) in err and "Traceback" not in err, err
    index = (root / "index.html").read_text()
    assert "rigid_arm_sliding_mode" in index and "someone_else" not in index
