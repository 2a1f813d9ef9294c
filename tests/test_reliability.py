"""Nothing lost, nothing half-true (issue 13): every output path, overwrite, garbage result,
ambiguity, hang and overflow ends in one line and exit 2, leaving what was there before intact.

Read-only destinations are real: ``/sys`` refuses new files even to root (the CI user). A full
disk is simulated by making the rename of a finished file fail with ENOSPC.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from conftest import EXPERIMENTS, ROOT
from test_sensitivity import trimmed_yaml

from equiv_bench.cli import main

READ_ONLY = Path("/sys/equiv-bench-test")  # a folder no process may create files in
MOON = EXPERIMENTS / "systems" / "rigid_arm_moon.yaml"
DESIGN = EXPERIMENTS / "designs" / "rigid_arm_earth.yaml"


def one_line(capsys: pytest.CaptureFixture[str], *argv: object) -> str:
    """Run the CLI in-process: exit 2, exactly one line on stderr, no traceback."""
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("equiv-bench: error: ") and "Traceback" not in err, err
    return err


def leftovers(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if ".partial" in p.name or p.name.startswith(".equiv-bench-probe")]


def short_experiment(tmp_path: Path, name: str = "short", **changes: object) -> Path:
    """The VI.A sliding-mode experiment, 0.2 s of the Earth arm, absolute paths."""
    data = yaml.safe_load((EXPERIMENTS / "rigid_arm_sliding_mode.yaml").read_text())
    data |= {"name": name, "system1": str(MOON), "system2": {"design": str(DESIGN)}, "duration": {"system2": "0.2 s"}} | changes
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# ------------------------------------------------------------------ output paths
@pytest.mark.parametrize("target", ["onto_folder", "read_only", "parent_is_file"])
def test_design_write_to_a_bad_path_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], target: str) -> None:
    (tmp_path / "afile").write_text("x")
    path = {"onto_folder": tmp_path, "read_only": READ_ONLY / "earth.yaml", "parent_is_file": tmp_path / "afile" / "earth.yaml"}[target]
    err = one_line(capsys, "design", DESIGN, "--write", path, "--force")
    assert str(path if target != "parent_is_file" else tmp_path / "afile") in err
    assert leftovers(tmp_path) == []


def test_design_write_into_a_missing_folder_creates_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "new" / "deeper" / "earth.yaml"
    assert main(["design", str(DESIGN), "--write", str(out)]) == 0
    assert yaml.safe_load(out.read_text())["name"] == "earth_arm"


@pytest.mark.parametrize("results", ["a_file", "read_only"])
def test_run_results_unusable_fails_before_simulating(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, results: str
) -> None:
    (tmp_path / "a_file").write_text("x")
    root = tmp_path / "a_file" if results == "a_file" else READ_ONLY
    long_run = short_experiment(tmp_path, duration={"system2": "5 s"})
    monkeypatch.setattr("equiv_bench.commands.run.run", _must_not_run("the simulation"))
    err = one_line(capsys, "run", long_run, "--results", root)
    assert "results folder" in err and str(root) in err


def _must_not_run(what: str) -> Callable[..., object]:
    def fail(*args: object, **kwargs: object) -> object:
        raise AssertionError(f"{what} ran before the bad argument was reported")

    return fail


@pytest.mark.parametrize(
    ("command", "argv", "patched", "words"),
    [
        ("sweep", ["--target-yield", "1.5"], "equiv_bench.tolerances.sweep.sweep", ["--target-yield", "between 0 and 1"]),
        ("sensitivity", ["--sobol", "3"], "equiv_bench.tolerances.sensitivity.sensitivity", ["--sobol", "power of 2"]),
    ],
)
def test_tolerance_arguments_are_checked_before_the_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, command: str, argv: list[str], patched: str, words: list[str]
) -> None:
    monkeypatch.setattr(patched, _must_not_run(command))
    path = EXPERIMENTS / "rigid_arm_pd_tolerances.yaml"
    err = one_line(capsys, command, path, "--results", tmp_path / "r", "--executor", "serial", "--no-progress", *argv)
    assert all(w in err for w in words), err


def test_run_on_a_full_disk_leaves_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """ENOSPC while the run folder is written: one line naming the folder, no half-written folder."""
    exp = short_experiment(tmp_path)

    def full(self: Path, *args: object, **kwargs: object) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))

    monkeypatch.setattr(Path, "write_text", full)
    err = one_line(capsys, "run", exp, "--results", tmp_path / "results")
    assert "no space left" in err
    assert not (tmp_path / "results").exists(), "not even the empty folders made for the run are left"


@pytest.mark.parametrize("where", ["parent_is_file", "read_only"])
def test_scale_output_to_a_bad_path_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], where: str) -> None:
    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / "o.xml" if where == "parent_is_file" else READ_ONLY / "o.xml"
    one_line(capsys, "scale", ROOT / "models" / "arm6.xml", "-o", out, "--length", 2, "--mass", 8, "--time", 3)
    assert leftovers(tmp_path) == []


def test_scale_json_unwritable_leaves_no_model_behind(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The model and its JSON appear together or not at all."""
    out = tmp_path / "o.xml"
    one_line(capsys, "scale", ROOT / "models" / "arm6.xml", "-o", out, "--length", 2, "--mass", 8, "--time", 3, "--json", READ_ONLY / "f.json")
    assert not out.exists() and leftovers(tmp_path) == []
    # a missing folder for the JSON is created, and both are written
    assert main(["scale", str(ROOT / "models" / "arm6.xml"), "-o", str(out), "--length", "2", "--mass", "8", "--time", "3",
                 "--json", str(tmp_path / "new" / "f.json")]) == 0  # fmt: skip
    assert out.is_file() and (tmp_path / "new" / "f.json").is_file()


ARM6 = ROOT / "models" / "arm6.xml"
SCALE = ["--length", 2, "--mass", 8, "--time", 3]


def scaled_arm6(tmp_path: Path) -> Path:
    out = tmp_path / "arm6_scaled.xml"
    assert main(["scale", str(ARM6), "-o", str(out), *map(str, SCALE)]) == 0
    return out


@pytest.mark.parametrize("target", ["read_only", "parent_is_file", "onto_folder", "no_image_suffix", "onto_an_input"])
def test_check_scaled_plot_to_a_bad_path_fails_before_simulating(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, target: str
) -> None:
    """--plot into a read-only folder was a traceback after the whole simulation; now one line before it."""
    scaled = scaled_arm6(tmp_path)
    (tmp_path / "afile").write_text("x")
    path = {"read_only": READ_ONLY / "x.png", "parent_is_file": tmp_path / "afile" / "x.png", "onto_folder": tmp_path,
            "no_image_suffix": tmp_path / "x.txt", "onto_an_input": scaled}[target]  # fmt: skip
    monkeypatch.setattr("equiv_bench.commands.scaling_cli.check_scaled", _must_not_run("the check"))
    err = one_line(capsys, "check-scaled", ARM6, scaled, "--plot", path, "--force")
    assert str(path if target != "parent_is_file" else tmp_path / "afile") in err, err
    assert leftovers(tmp_path) == [] and scaled.read_text().startswith("<mujoco")


def test_check_scaled_plot_on_a_full_disk_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """ENOSPC while the plot is written (after the simulation): one line, no partial file, the old plot kept."""
    from matplotlib.figure import Figure

    scaled, plot = scaled_arm6(tmp_path), tmp_path / "deviation.png"
    plot.write_bytes(b"old plot")

    def full(self: Figure, fname: object, *args: object, **kwargs: object) -> None:
        Path(str(fname)).write_bytes(b"half")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(fname))

    monkeypatch.setattr(Figure, "savefig", full)
    err = one_line(capsys, "check-scaled", ARM6, scaled, "--steps", 50, "--plot", plot, "--force")
    assert "no space left" in err and plot.read_bytes() == b"old plot" and leftovers(tmp_path) == []


def test_check_scaled_plot_into_a_missing_folder_creates_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scaled, plot = scaled_arm6(tmp_path), tmp_path / "new" / "deeper" / "deviation.png"
    assert main(["check-scaled", str(ARM6), str(scaled), "--steps", "50", "--plot", str(plot)]) in (0, 1)
    assert plot.read_bytes().startswith(b"\x89PNG") and leftovers(tmp_path) == []


@pytest.mark.parametrize("same", ["same_name", "same_file_another_way", "json_onto_the_input", "output_onto_the_input"])
def test_scale_outputs_on_one_path_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], same: str) -> None:
    """`scale -o s2.xml --json s2.xml` wrote the JSON over the model; two outputs on one file (or an output
    on the input) are one line, with --force too, and nothing is written."""
    model = tmp_path / "arm6.xml"
    model.write_text(ARM6.read_text())
    out = tmp_path / "s2.xml"
    json_path = {"same_name": out, "same_file_another_way": tmp_path / "sub" / ".." / "s2.xml", "json_onto_the_input": model,
                 "output_onto_the_input": tmp_path / "f.json"}[same]  # fmt: skip
    if same == "output_onto_the_input":
        out = model
    err = one_line(capsys, "scale", model, "-o", out, *SCALE, "--json", json_path, "--force")
    assert "same file" in err
    assert model.read_text() == ARM6.read_text() and not (tmp_path / "s2.xml").exists() and not (tmp_path / "f.json").exists()


@pytest.mark.parametrize("which", ["scale -o", "scale --json", "check-scaled --plot"])
def test_every_existing_output_needs_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, which: str
) -> None:
    """An existing -o, --json PATH or --plot is kept unless --force (scale --json and check-scaled --plot replaced it)."""
    scaled = scaled_arm6(tmp_path)
    keep = tmp_path / {"scale -o": "keep.xml", "scale --json": "keep.json", "check-scaled --plot": "keep.png"}[which]
    keep.write_text("keep")
    argv: list[object] = {
        "scale -o": ["scale", ARM6, "-o", keep, *SCALE],
        "scale --json": ["scale", ARM6, "-o", tmp_path / "new.xml", *SCALE, "--json", keep],
        "check-scaled --plot": ["check-scaled", ARM6, scaled, "--steps", 50, "--plot", keep],
    }[which]
    with monkeypatch.context() as m:
        m.setattr("equiv_bench.commands.scaling_cli.check_scaled", _must_not_run("the check"))
        m.setattr("equiv_bench.commands.scaling_cli.scaled_text", _must_not_run("the transform"))
        err = one_line(capsys, *argv)
    assert "--force" in err and keep.read_text() == "keep" and not (tmp_path / "new.xml").exists()
    assert main([str(a) for a in argv] + ["--force"]) in (0, 1)
    assert keep.read_bytes() != b"keep" and leftovers(tmp_path) == []


# ------------------------------------------------------------------ overwrites that destroy
@pytest.mark.render
def test_failed_render_force_leaves_the_old_video(tmp_path: Path) -> None:
    """render --force with an OpenGL platform that cannot start: one line, the old video and key frames untouched."""
    env = os.environ | {"MUJOCO_GL": "egl"}
    run = [sys.executable, "-m", "equiv_bench.cli", "run", str(short_experiment(tmp_path)), "--results", str(tmp_path / "r"), "--video",
           "--seconds", "0.2", "--fps", "10", "--keyframes", "2"]  # fmt: skip
    assert subprocess.run(run, env=env, capture_output=True, text=True).returncode == 0
    (folder,) = (tmp_path / "r" / "short").iterdir()
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.suffix in (".mp4", ".png") and p.name.startswith(("video", "keyframe"))}
    assert "video.mp4" in before
    env_bad = {k: v for k, v in os.environ.items() if k != "DISPLAY"} | {"MUJOCO_GL": "glx"}
    proc = subprocess.run([sys.executable, "-m", "equiv_bench.cli", "render", str(folder), "--force"], env=env_bad, capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    after = {p.name: p.read_bytes() for p in folder.iterdir() if p.name in before}
    assert after == before and leftovers(folder) == []


# ------------------------------------------------------------------ results from garbage
LAWS = """
    import numpy as np
    from equiv_bench.control.pd import PD


    class NaNLaw(PD):
        def torque(self, t, q, qd, target, dt):
            return np.full(self.n_joints, np.nan)


    class LateNaN(PD):
        def torque(self, t, q, qd, target, dt):
            return super().torque(t, q, qd, target, dt) * (np.nan if t > 0.05 else 1.0)


    class Seven(PD):
        def torque(self, t, q, qd, target, dt):
            return np.zeros(7)
"""


@pytest.mark.parametrize(("law", "words"), [("NaNLaw", "finite"), ("LateNaN", "non-finite control"), ("Seven", "7 values")])
def test_a_controller_returning_garbage_is_one_line_and_no_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, law: str, words: str
) -> None:
    (tmp_path / "bad_laws.py").write_text(textwrap.dedent(LAWS))
    monkeypatch.syspath_prepend(str(tmp_path))
    controller = {"kind": f"bad_laws:{law}", "designed_on": "system2", "gains": {"Kp": "400 N*m/rad", "Kd": "60 N*m*s/rad"}}
    err = one_line(capsys, "run", short_experiment(tmp_path, controller=controller), "--results", tmp_path / "r")
    assert law in err and words in err and " t = " in err
    assert not (tmp_path / "r").exists()


# ------------------------------------------------------------------ silent ambiguity
def test_duplicate_keys_name_both_lines(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = MOON.read_text().replace("  m1: 60 kg\n", "  m1: 60 kg\n  m1: 6 kg\n")
    assert text.count("m1:") == 2
    (tmp_path / "dup.yaml").write_text(text)
    err = one_line(capsys, "pi-groups", tmp_path / "dup.yaml")
    line2 = text.splitlines().index("  m1: 6 kg") + 1
    assert f"line {line2}" in err and f"line {line2 - 1}" in err and "'m1'" in err
    exp = short_experiment(tmp_path)
    exp.write_text(exp.read_text() + "tolerance: 1.0e-3\n")
    assert "'tolerance'" in one_line(capsys, "run", exp, "--results", tmp_path / "r")


def test_a_design_given_as_a_system_file_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = yaml.safe_load(DESIGN.read_text()) | {"system": str(DESIGN)}
    (tmp_path / "d.yaml").write_text(yaml.safe_dump(data))
    assert "this is a design file" in one_line(capsys, "design", tmp_path / "d.yaml")


# ------------------------------------------------------------------ inputs that hang
def bomb(levels: int, width: int = 9) -> str:
    lines = ["a0: &a0 [" + ", ".join(["lol"] * width) + "]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("levels", [5, 9])
def test_alias_bombs_are_refused_quickly(tmp_path: Path, capsys: pytest.CaptureFixture[str], levels: int) -> None:
    (tmp_path / "bomb.yaml").write_text(bomb(levels))
    start = time.monotonic()
    err = one_line(capsys, "pi-groups", tmp_path / "bomb.yaml")
    assert time.monotonic() - start < 5 and len(err) < 1600


def test_a_power_tower_unit_is_refused_quickly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "s.yaml").write_text(MOON.read_text().replace("m1: 60 kg", "m1: 9**9**9 kg"))
    start = time.monotonic()
    assert "powers" in one_line(capsys, "pi-groups", tmp_path / "s.yaml")
    assert time.monotonic() - start < 5


def test_a_run_above_the_step_budget_is_refused_with_its_estimate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = one_line(capsys, "run", short_experiment(tmp_path, duration={"system2": "1e9 s"}), "--results", tmp_path / "r")
    assert "simulation.max_steps" in err and "needs 9.28e+12" in err and "years" in err


# ------------------------------------------------------------------ values that overflow
@pytest.mark.parametrize(("key", "value", "words"), [("l1", "1e300 m", "between 1e-30"), ("J1yy", "1e300 kg*m^2", "between 1e-30"),
                                                     ("m2", "1e-29 kg", "MuJoCo can compile")])  # fmt: skip
def test_values_that_overflow_are_one_error_naming_the_parameter(tmp_path: Path, capsys: pytest.CaptureFixture[str], key: str, value: str, words: str) -> None:
    data = yaml.safe_load(MOON.read_text())
    data["parameters"][key] = value
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    err = one_line(capsys, "build", tmp_path / "s.yaml", "-o", tmp_path / "m.xml")
    assert key in err and words in err and not (tmp_path / "m.xml").exists()


def test_an_infinite_duration_is_one_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    exp = short_experiment(tmp_path)
    exp.write_text(exp.read_text().replace("system2: 0.2 s", "tau: .inf"))
    assert "finite" in one_line(capsys, "run", exp, "--results", tmp_path / "r")


# ------------------------------------------------------------------ signals
def cli(*argv: object) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "equiv_bench.cli", *map(str, argv)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def children_of(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc, whichever thread started them)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def wait_for_mujoco(proc: subprocess.Popen[str], timeout: float = 30.0) -> None:
    """Until the child has begun importing MuJoCo (its library is mapped): it is then in our imports.

    (Before that the interpreter is starting up, in code that is not ours.)"""
    maps = Path(f"/proc/{proc.pid}/maps")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if "libmujoco" in maps.read_text():
                return
        except OSError:
            pass
        time.sleep(0.002)
    raise AssertionError("the child never imported MuJoCo")


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("after", [0.0, 0.5, 1.5])
def test_a_signal_at_any_moment_is_one_line(tmp_path: Path, sig: signal.Signals, code: int, after: float) -> None:
    """Ctrl-C or SIGTERM during the imports (as soon as MuJoCo loads) or the simulation: one line, its
    exit status, nothing half-written; and at once: a run that went on would take 30 s or more (600
    Earth seconds of the 5-segment link, 3.2 million steps per system), the limit is 10 s (a hang
    limit for a loaded machine; the time it takes is benchmarks/signal_stop.py's)."""
    long_run = trimmed_yaml(tmp_path, "flexible_link_pd.yaml", duration={"system1": "600 s"})
    proc = cli("run", long_run, "--results", tmp_path / "r", "--no-progress")
    wait_for_mujoco(proc)
    time.sleep(after)
    proc.send_signal(sig)
    start = time.monotonic()
    _out, err = proc.communicate(timeout=60)
    assert time.monotonic() - start < 10.0
    assert proc.returncode == code, (proc.returncode, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert not (tmp_path / "r").exists(), list((tmp_path / "r").rglob("*"))


def test_sigterm_while_the_run_folder_is_written_leaves_nothing(tmp_path: Path) -> None:
    """The signal arrives while the staged folder exists: it is removed, no .partial stays, exit 143."""
    proc = cli("run", EXPERIMENTS / "flexible_link_pd.yaml", "--results", tmp_path / "r")
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list((tmp_path / "r").glob("*/.*.partial")):
        time.sleep(0.005)
    assert list((tmp_path / "r").glob("*/.*.partial")), "the run folder was never being written"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 143 and err.count("\n") == 1, err
    assert not (tmp_path / "r").exists(), list((tmp_path / "r").rglob("*"))


# ------------------------------------------------------------------ argument errors and blame
@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["run", "x.yaml", "--resluts", "r"], ["unknown argument --resluts", "did you mean --results?"]),
        (["sweep", "x.yaml", "--executor", "daskk"], ["invalid choice: 'daskk'", "did you mean dask?"]),
        (["runn"], ["did you mean run?"]),
        (["run"], ["required: experiment"]),
        (["--verison"], ["unknown argument --verison", "did you mean --version?", "a command is needed: pi-groups"]),
        ([], ["a command is needed: pi-groups"]),
    ],
)
def test_argument_errors_are_one_line_with_the_nearest_option(capsys: pytest.CaptureFixture[str], argv: list[str], words: list[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(argv)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "usage:" not in err, err
    for w in words:
        assert w in err, err


def test_an_unreadable_file_of_our_own_is_named(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Without permission to read its own files, the CLI names the file, not MuJoCo or MUJOCO_GL."""
    import importlib

    real = importlib.import_module

    def unreadable(name: str, *args: object) -> object:
        if name.startswith("equiv_bench.commands."):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), f"/opt/site-packages/{name.replace('.', '/')}.py")
        return real(name, *args)

    monkeypatch.setattr(importlib, "import_module", unreadable)
    err = one_line(capsys, "pi-groups", MOON)
    assert "cannot read /opt/site-packages/equiv_bench/commands/similitude.py (Permission denied)" in err and "MUJOCO_GL" not in err


@pytest.mark.parametrize(("executor", "sig", "code"), [("process", signal.SIGTERM, 143), ("process", signal.SIGINT, 130), ("dask", signal.SIGTERM, 143)])
def test_a_signal_stops_a_sweep_on_worker_processes_at_once(tmp_path: Path, executor: str, sig: signal.Signals, code: int) -> None:
    """sweep --executor process or dask (a local cluster): the workers are stopped (not left to finish
    their chunks), one line, its status, no leaked semaphore warned of, nothing written; within 15 s
    (a hang limit: workers left to finish their chunks take over 60 s; the time it takes is
    benchmarks/signal_stop.py's)."""
    proc = cli("sweep", EXPERIMENTS / "rigid_arm_sliding_mode_tolerances.yaml", "--executor", executor, "--samples", "400",
               "--results", tmp_path / "r", "--no-progress")  # fmt: skip
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(children_of(proc.pid)) < 2:  # the pool's or the cluster's worker processes
        time.sleep(0.05)
    time.sleep(1.0)  # the workers are busy with their chunks
    proc.send_signal(sig)
    start = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - start < 15.0, time.monotonic() - start
    assert proc.returncode == code and err.count("\n") == 1 and "Traceback" not in err and "leaked" not in err, err
    assert not (tmp_path / "r").exists() or leftovers(tmp_path / "r") == []


SLOW_CHILDREN = """
import sys, time
if sys.argv and sys.argv[0] == "-c":  # a child interpreter (forkserver, resource tracker, spawn, a probe), not the CLI
    open(%r, "a").write("started\\n")
    time.sleep(2.0)
"""


@pytest.mark.parametrize(("executor", "sig", "code"), [("process", signal.SIGINT, 130), ("process", signal.SIGTERM, 143), ("dask", signal.SIGINT, 130)])
def test_a_signal_while_worker_processes_start_is_one_line(tmp_path: Path, executor: str, sig: signal.Signals, code: int) -> None:
    """Ctrl-C to the whole process group (as a terminal sends it) or SIGTERM to the command while its
    child interpreters are still starting (held there 2 s by a sitecustomize, as a loaded machine
    holds them in their imports): one line, its status, no traceback or fatal error from any process.
    (A forkserver still importing printed KeyboardInterrupt and the CLI exited with another's traceback.)"""
    site = tmp_path / "site"
    site.mkdir()
    started = tmp_path / "started"
    (site / "sitecustomize.py").write_text(SLOW_CHILDREN % str(started))
    env = os.environ | {"PYTHONPATH": str(site)}
    argv = ["sweep", EXPERIMENTS / "rigid_arm_sliding_mode_tolerances.yaml", "--executor", executor, "--samples", "64", "--results", tmp_path / "r", "--no-progress"]
    proc = subprocess.Popen([sys.executable, "-m", "equiv_bench.cli", *map(str, argv)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not started.exists():
        time.sleep(0.01)
    assert started.exists(), "no child interpreter started"
    time.sleep(0.3)  # inside the child's start-up
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    time.sleep(2.5)  # the children's own output, if any, comes when their start-up ends
    assert proc.returncode == code, (proc.returncode, err)
    assert err.count("\n") == 1 and "Traceback" not in err and "Fatal" not in err, err
    assert not (tmp_path / "r").exists() or leftovers(tmp_path / "r") == []


# ------------------------------------------------------------------ strict JSON
def test_json_outputs_are_strict_json() -> None:
    """Non-finite numbers are written as null (JSON has no Infinity), numpy values as plain numbers."""
    import json

    import numpy as np

    from equiv_bench.files import json_line, json_text

    data = {"worst": np.float64(np.inf), "nan": float("nan"), "q": np.array([1.0, -np.inf]), 3: (np.int64(2),)}

    def strict(text: str) -> object:
        return json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in JSON output"))

    expected = {"worst": None, "nan": None, "q": [1.0, None], "3": [2]}
    assert strict(json_text(data)) == expected and strict(json_line(data)) == expected
    assert json_text(data).endswith("}\n") and "\n" not in json_line(data)


# ------------------------------------------------------------------ signals inside steps that cannot be unwound
def test_a_signal_while_the_run_folder_is_created_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SIGTERM just after the staged folder is made (before it is owned): raised at once after, and the folder removed."""
    from equiv_bench import files, signals
    from equiv_bench.errors import Terminated

    real = files.new_run_dir

    def signalled(*args: object, **kwargs: object) -> tuple[Path, Path]:
        out = real(*args, **kwargs)  # type: ignore[arg-type]
        signals.stop(Terminated())  # what the CLI's handler does when the signal lands here
        return out

    monkeypatch.setattr(files, "new_run_dir", signalled)
    with pytest.raises(Terminated), files.staged_run_dir(tmp_path, "exp"):
        pytest.fail("the block must not start")
    assert leftovers(tmp_path) == []


def test_a_signal_inside_zipfiles_open_is_the_signal(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A signal inside zipfile's member open (where it was seen under load) stops the write as the
    signal, not as zipfile's 'Can't close the ZIP file' ValueError (a traceback before)."""
    import zipfile

    import numpy as np

    from equiv_bench import signals
    from equiv_bench.errors import Terminated
    from equiv_bench.output.report import save_npz

    real = zipfile._get_compressor  # type: ignore[attr-defined]

    def signalled(*args: object) -> object:
        signals.stop(Terminated())
        return real(*args)

    monkeypatch.setattr(zipfile, "_get_compressor", signalled)
    with pytest.raises(Terminated) as stop:
        save_npz(tmp_path / "t.npz", {"a": np.zeros(3)})
    assert stop.value.__context__ is None


@pytest.mark.parametrize("name", ["..", ".", "a/b"])
def test_an_experiment_name_cannot_leave_the_results_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str) -> None:
    """name: '..' put the run folder beside --results, '.' among the experiments' folders: now one error, nothing run."""
    exp = short_experiment(tmp_path)
    data = yaml.safe_load(exp.read_text())
    exp.write_text(yaml.safe_dump(data | {"name": name}))
    err = one_line(capsys, "run", exp, "--results", tmp_path / "deep" / "r")
    assert f"name: got '{name}'" in err and "results folder" in err, err
    assert not (tmp_path / "deep").exists()


def test_a_run_folder_is_always_inside_the_results_root(tmp_path: Path) -> None:
    """The last guard, for names that do not come from an experiment file (a system's name)."""
    from equiv_bench.errors import OutputError
    from equiv_bench.files import staged_run_dir

    for name in ("..", "x/../..", ""):
        with pytest.raises(OutputError, match="cannot name a folder"), staged_run_dir(tmp_path / "r", name):
            pytest.fail("no folder outside the results root")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(("gain", "value"), [("Delta", "0 1/s"), ("Delta", "-0.2 1/s"), ("lambda", "-8 1/s"), ("K", "0 1/s^2")])
def test_a_gain_of_the_wrong_sign_is_one_error(tmp_path: Path, capsys: pytest.CaptureFixture[str], gain: str, value: str) -> None:
    """Delta: 0 divided by zero (a warning, then EQUIVALENT); Delta < 0 ran the arm away, also called EQUIVALENT."""
    exp = short_experiment(tmp_path)
    data = yaml.safe_load(exp.read_text())
    data["controller"]["gains"][gain] = value
    exp.write_text(yaml.safe_dump(data))
    err = one_line(capsys, "run", exp, "--results", tmp_path / "r")
    assert f"controller.gains.{gain}: got '{value}'; expected > 0" in err, err
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(("ref", "key"), [("earth_nope.yaml", "system2"), ({"design": "nope_design.yaml"}, "system2.design")])
def test_a_missing_file_of_an_experiment_names_the_experiment_and_key(tmp_path: Path, capsys: pytest.CaptureFixture[str], ref: object, key: str) -> None:
    """The error named only the missing file, not the experiment file or the key that points to it."""
    exp = short_experiment(tmp_path, system2=ref)
    err = one_line(capsys, "run", exp, "--results", tmp_path / "r")
    assert err.startswith(f"equiv-bench: error: {exp}: {key}: got ") and "there is no file" in err, err


@pytest.mark.parametrize(("key", "value", "words"), [
    ("expect_equivalent", "perhaps", "expected true or false"),
    ("name", "a b", "a name of letters, digits"),
])  # fmt: skip
def test_type_errors_are_in_plain_words(tmp_path: Path, capsys: pytest.CaptureFixture[str], key: str, value: str, words: str) -> None:
    exp = short_experiment(tmp_path, **{key: value})
    err = one_line(capsys, "run", exp, "--results", tmp_path / "r")
    assert words in err and "Input should" not in err and "String should" not in err, err


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", str(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml"), "--samples", "4", "--seed", "-1"],
        ["sensitivity", str(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml"), "--sobol", "2", "--seed", "-1"],
        ["allocate", str(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml"), "--seed", "-1"],
        ["make-log", str(EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml"), "--seed", "-1"],
    ],
)
def test_a_negative_seed_is_one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    """numpy refuses a negative seed; it was a traceback from inside the sampling."""
    with pytest.raises(SystemExit) as stop:
        main(argv)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "a whole number >= 0" in err, err


def test_a_negative_seed_in_a_file_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = yaml.safe_load((EXPERIMENTS / "rigid_arm_pd_tolerances.yaml").read_text())
    data["tolerances"]["seed"] = -1
    for key in ("system1", "system2"):
        if isinstance(data[key], str):
            data[key] = str(EXPERIMENTS / data[key])
        elif "design" in data[key]:
            data[key]["design"] = str(EXPERIMENTS / data[key]["design"])
    exp = tmp_path / "seed.yaml"
    exp.write_text(yaml.safe_dump(data))
    err = one_line(capsys, "sweep", exp, "--samples", "4", "--results", tmp_path / "r")
    assert "tolerances.seed: got -1; expected greater than or equal to 0" in err, err


@pytest.mark.parametrize(("option", "value", "words"), [
    ("--seconds", "inf", "at most 600 s"), ("--fps", "1e9", "at most 240"), ("--height", "100000", "from 32 to 4096"),
])  # fmt: skip
def test_video_options_out_of_bounds_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], option: str, value: str, words: str) -> None:
    """--seconds inf was an OverflowError; --fps 1e9 ran without end; --height 100000 blamed the OpenGL backend."""
    err = one_line(capsys, "run", short_experiment(tmp_path), "--video", option, value, "--results", tmp_path / "r")
    assert f"{option}: got" in err and words in err, err
    assert not (tmp_path / "r").exists()


def test_video_options_without_video_and_a_magnification_without_elastic_joints_fail_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`run --width 33` ignored the option silently; `run --video --magnify 3` on a rigid arm failed after the run."""
    exp = short_experiment(tmp_path)
    err = one_line(capsys, "run", exp, "--width", "640", "--results", tmp_path / "r")
    assert "--width: got 640; expected --video with it" in err, err
    err = one_line(capsys, "run", exp, "--video", "--magnify", "3", "--results", tmp_path / "r")
    assert "--magnify: got 3.0; expected auto or 1: these models have no elastic joints" in err, err
    assert not (tmp_path / "r").exists()


def test_a_progress_bar_never_passes_its_total(recwarn: pytest.WarningsRecorder) -> None:
    """Batched runs advance by fractions whose sum passes the total by rounding: tqdm warned 'clamping frac' and showed '<-00:00'."""
    from equiv_bench.progress import progress_bar

    with progress_bar(16, "sweep", True) as bar:
        for _ in range(48):
            bar.update(16 / 3 * 0.1 + 1e-12)
        assert bar.n == 16
    assert not [w for w in recwarn if "clamping" in str(w.message)]


@pytest.mark.parametrize(("argv", "words"), [
    (["build", str(EXPERIMENTS / "systems" / "flexible_link_earth.yaml"), "--segments", "100000"], "a whole number from 1 to 200"),
    (["modes", str(EXPERIMENTS / "systems" / "flexible_link_earth.yaml"), "--segments", "100000"], "from 1 to 200"),
    (["audit", str(MOON), str(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"), "--rtol", "nan"], "a finite relative tolerance > 0"),
    (["audit", str(MOON), str(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"), "--rtol", "-1"], "a finite relative tolerance > 0"),
])  # fmt: skip
def test_numbers_that_would_hang_or_invert_a_verdict_are_refused(capsys: pytest.CaptureFixture[str], argv: list[str], words: str) -> None:
    """--segments 100000 built for over ten minutes (the cost grows as the cube); --rtol -1 called every gain broken, nan none."""
    err = one_line(capsys, *argv)
    assert words in err, err


def test_a_system_file_parameter_on_an_mjcf_arm_is_refused_naming_the_address_form(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An MJCF arm's tolerances take field addresses (issue 22; before, any tolerance was 'not supported'):
    a system file's parameter name is one line naming the key and the form an address takes."""
    data = yaml.safe_load((EXPERIMENTS / "arm6_pd.yaml").read_text())
    data["system1"]["model"] = str((EXPERIMENTS / data["system1"]["model"]).resolve())
    data["tolerances"] = {"system": "system2", "samples": 4, "parameters": {"m1": {"relative": 0.01}}}
    exp = tmp_path / "arm6_sweep.yaml"
    exp.write_text(yaml.safe_dump(data))
    err = one_line(capsys, "sweep", exp, "--results", tmp_path / "r")
    assert "tolerances.parameters.m1: got 'm1'" in err and "element.name.attribute" in err and "body.forearm.ipos[2]" in err, err
    assert not (tmp_path / "r").exists()
