"""A real install: the wheel built from the repository ships the examples, and a fresh venv runs them from elsewhere.

Built with ``pip wheel --no-deps --no-build-isolation`` from a copy of the tracked files (so the
worktree gets no build/ folder), installed non-editable into a fresh venv with its dependencies
resolved from the registry under the lock (``pip install -c requirements.lock WHEEL``), as a
machine that never ran the project gets them: the project venv and its editable install are not
visible there.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from conftest import EXPERIMENTS, LOCK, MODELS, ROOT

pytestmark = pytest.mark.slow


def _tracked_copy(dest: Path) -> list[str]:
    files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True, check=True).stdout.decode().split("\0")
    files = [f for f in files if f and (ROOT / f).is_file()]
    for f in files:
        (dest / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, dest / f)
    return files


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, list[str]]:
    work = tmp_path_factory.mktemp("wheel")
    src, dist = work / "src", work / "dist"
    tracked = _tracked_copy(src)
    pip = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--quiet", "-w", str(dist), str(src)]
    subprocess.run(pip, check=True, capture_output=True, env=os.environ | {"PIP_NO_INDEX": "1"})
    (whl,) = dist.glob("equiv_bench-*.whl")
    return whl, src, tracked


def test_the_wheel_ships_every_example_file_unchanged(wheel) -> None:
    whl, _, _ = wheel
    with zipfile.ZipFile(whl) as z:
        names = set(z.namelist())
        for folder, source in (("experiments", EXPERIMENTS), ("models", MODELS), ("docs", ROOT / "docs")):
            for path in source.rglob("*"):
                if path.is_file():
                    member = f"equiv_bench/_examples/{folder}/{path.relative_to(source)}"
                    assert member in names, member
                    assert z.read(member) == path.read_bytes(), member
    assert not any(n.startswith(("tests/", "benchmarks/", "docs/")) for n in names)
    assert "equiv_bench/cli.py" in names and "equiv_bench/api.py" in names


def test_building_leaves_only_ignored_files(wheel) -> None:
    """What setuptools writes into the source tree (build/, *.egg-info) is covered by .gitignore: `pip install .` leaves nothing untracked."""
    _, src, tracked = wheel
    new = sorted({str(p.relative_to(src)) for p in src.rglob("*") if p.is_file()} - set(tracked))
    assert new, "the build should have written something (build/ or egg-info)"
    proc = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "--no-index", *new], capture_output=True, text=True)
    assert sorted(proc.stdout.split()) == new


def test_a_fresh_venv_runs_the_examples_from_another_folder(wheel, tmp_path: Path) -> None:
    """A new venv, the wheel and its dependencies at the locked versions (about a minute), cd elsewhere,
    equiv-bench examples x, cd x, equiv-bench run ... --check."""
    whl, _, _ = wheel
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    install = [python, "-m", "pip", "install", "--quiet", "--no-compile", "-c", str(LOCK), str(whl)]
    proc = subprocess.run(install, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    versions = subprocess.run(
        [python, "-c", "import mujoco, scipy; print(mujoco.__version__, scipy.__version__)"], capture_output=True, text=True, check=True
    )
    import mujoco
    import scipy

    assert versions.stdout.split() == [mujoco.__version__, scipy.__version__], "the fresh venv got other versions than the lock"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")} | {"MUJOCO_GL": "egl"}
    where = subprocess.run(
        [python, "-c", "import equiv_bench; print(equiv_bench.__file__)"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert Path(where.stdout.strip()).is_relative_to(venv), where.stdout
    cli = venv / "bin" / "equiv-bench"
    subprocess.run([cli, "examples", "x"], cwd=elsewhere, env=env, check=True, capture_output=True)
    run = subprocess.run(
        [cli, "run", "experiments/rigid_arm_sliding_mode.yaml", "--check"], cwd=elsewhere / "x", env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert "EQUIVALENT" in run.stdout and "NOT EQUIVALENT" not in run.stdout
    assert list((elsewhere / "x" / "results" / "rigid_arm_sliding_mode").iterdir())
