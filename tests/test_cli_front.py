"""The front door: a table of subcommands imported only when they run, --version, the same option names, `examples`."""

from __future__ import annotations

import argparse
import filecmp
import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import EXPERIMENTS, MODELS, ROOT

from equiv_bench import __version__
from equiv_bench.cli import COMMANDS, build_parser, main


def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))


@pytest.mark.parametrize("name", list(COMMANDS))
def test_each_table_entry_is_registered_by_its_module_with_the_same_help(name: str) -> None:
    """The table's help (shown without importing the module) is the module's own; the full parser has a func."""
    parser = build_parser(name)
    sub = _subparsers(parser)
    help_of = {a.dest: a.help for a in sub._choices_actions}
    assert help_of[name] == COMMANDS[name].help
    assert sub.choices[name].get_default("func") is not None


def test_every_module_registers_only_commands_in_the_table() -> None:
    for module in {c.module for c in COMMANDS.values()}:
        parser = argparse.ArgumentParser()
        sub = parser.add_subparsers()
        importlib.import_module(f"equiv_bench.commands.{module}").register(sub)
        assert set(sub.choices) <= set(COMMANDS), module


def _imported_after(code: str) -> list[str]:
    probe = f"{code}\nimport sys\nprint(sorted(m for m in sys.modules if m.startswith('equiv_bench.commands.') or m in ('mujoco', 'matplotlib', 'pint')))"
    return eval(subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout)


def test_help_imports_no_subcommand_and_no_library() -> None:
    assert _imported_after("from equiv_bench.cli import build_parser; build_parser()") == []


def test_pi_groups_imports_neither_mujoco_nor_other_subcommands() -> None:
    code = f"import contextlib, io\nfrom equiv_bench.cli import main\nwith contextlib.redirect_stdout(io.StringIO()): main(['pi-groups', {str(EXPERIMENTS / 'systems' / 'rigid_arm_moon.yaml')!r}])"
    assert _imported_after(code) == ["equiv_bench.commands.similitude", "pint"]


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"equiv-bench {__version__}"


def test_an_unknown_command_is_one_error_line(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main(["no-such-command"])
    assert done.value.code == 2
    assert "invalid choice: 'no-such-command'" in capsys.readouterr().err


# ------------------------------------------------------------------ the same option for the same thing
def _options(command: str) -> dict[str, tuple[str, ...]]:
    """dest -> option strings of one subcommand."""
    sub = _subparsers(build_parser(command)).choices[command]
    return {a.dest: tuple(a.option_strings) for a in sub._actions if a.option_strings}


@pytest.mark.parametrize("command", ["run", "render"])
def test_video_options_have_one_name_on_run_and_render(command: str) -> None:
    """`run --video --seconds 2` works as `render --seconds 2` does (it was --video-seconds on run)."""
    opts = _options(command)
    for dest, flags in {"video_seconds": ("--seconds",), "fps": ("--fps",), "no_progress": ("--no-progress",)}.items():
        assert opts[dest] == flags, (command, dest)
    args = ["run", "x.yaml", "--video", "--seconds", "2"] if command == "run" else ["render", "dir", "--seconds", "2"]
    assert build_parser(command).parse_args(args).video_seconds == 2.0


def test_options_shared_by_several_commands_have_the_same_flags() -> None:
    """Survey: every dest that two commands share is spelt the same on both."""
    seen: dict[str, dict[str, tuple[str, ...]]] = {}
    for command in COMMANDS:
        for dest, flags in _options(command).items():
            if dest != "help":
                seen.setdefault(dest, {})[command] = flags
    for dest, by_command in seen.items():
        spellings = set(by_command.values())
        assert len(spellings) == 1, f"{dest}: {by_command}"
    assert set(seen["output"]) >= {"build", "scale", "design"}
    assert {"design", "build", "render", "scale", "examples"} <= set(seen["force"])


# ------------------------------------------------------------------ examples
def _files(root: Path) -> list[Path]:
    return sorted(p.relative_to(root) for p in root.rglob("*") if p.is_file())


def test_examples_writes_the_repository_files_and_they_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    """`equiv-bench examples x` gives experiments/, models/ and docs/ byte for byte; `cd x && equiv-bench run ...` works there."""
    monkeypatch.chdir(tmp_path)
    assert main(["examples", "x"]) == 0
    for folder, source in (("experiments", EXPERIMENTS), ("models", MODELS), ("docs", ROOT / "docs")):
        assert _files(tmp_path / "x" / folder) == _files(source)
        _, mismatch, errors = filecmp.cmpfiles(source, tmp_path / "x" / folder, [str(p) for p in _files(source)], shallow=False)
        assert not mismatch and not errors
    monkeypatch.chdir(tmp_path / "x")
    capsys.readouterr()
    assert main(["run", "experiments/rigid_arm_negative_control.yaml", "--check"]) == 0
    assert "NOT EQUIVALENT" in capsys.readouterr().out
    assert list((tmp_path / "x" / "results" / "rigid_arm_negative_control").iterdir())


def test_examples_never_overwrites_without_force(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dest = tmp_path / "x"
    assert main(["examples", str(dest)]) == 0
    edited = dest / "experiments" / "rigid_arm_pid.yaml"
    edited.write_text("# my own edit\n")
    capsys.readouterr()
    assert main(["examples", str(dest)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pass --force" in err
    assert edited.read_text() == "# my own edit\n"
    assert main(["examples", str(dest), "--force"]) == 0
    assert edited.read_text() == (EXPERIMENTS / "rigid_arm_pid.yaml").read_text()
    assert sorted(p.name for p in dest.iterdir()) == ["docs", "experiments", "models"]  # no staging folder left


@pytest.mark.parametrize("case", ["missing_parent", "parent_is_a_file", "read_only"])
def test_examples_into_an_unwritable_place_is_one_line_and_writes_nothing(tmp_path: Path, case: str, capsys) -> None:
    if case == "missing_parent":
        dest = tmp_path / "no" / "such" / "x"
    elif case == "parent_is_a_file":
        (tmp_path / "file").write_text("")
        dest = tmp_path / "file" / "x"
    elif os.geteuid() == 0:  # root writes into any folder with mode 555; /sys refuses new files even to root
        dest = Path("/sys/equiv-bench-test/x")
    else:
        (tmp_path / "ro").mkdir()
        (tmp_path / "ro").chmod(0o555)
        dest = tmp_path / "ro" / "x"
    before = _files(tmp_path)
    assert main(["examples", str(dest)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("equiv-bench: error: ") and str(dest) in err
    assert _files(tmp_path) == before
    assert not any(p.name.startswith(".") for p in tmp_path.rglob("*"))


def test_gitignore_covers_what_pip_install_leaves() -> None:
    """build/, dist/ and *.egg-info are what setuptools writes into the source tree (the wheel test checks it for real)."""
    proc = subprocess.run(
        ["git", "-C", str(ROOT), "check-ignore", "--no-index", "build/lib/x.py", "dist/x.whl", "equiv_bench.egg-info/PKG-INFO"],
        capture_output=True,
        text=True,
    )
    assert proc.stdout.split() == ["build/lib/x.py", "dist/x.whl", "equiv_bench.egg-info/PKG-INFO"]
