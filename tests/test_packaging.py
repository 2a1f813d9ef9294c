"""A real install: the wheel built from the repository ships the examples, and a fresh venv runs them from elsewhere.

Built with ``pip wheel --no-deps --no-build-isolation`` from a copy of the tracked files (so the
worktree gets no build/ folder), installed non-editable into a fresh venv made without pip (the
project venv's pip installs into it with ``--python``). The fresh venv reaches the dependencies
through one ``.pth`` line naming the project venv's site-packages: no download, and the
project's editable install is not visible there (a ``.pth`` line adds a folder to ``sys.path``
without running the ``.pth`` files inside it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest
from conftest import EXPERIMENTS, MODELS, ROOT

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
    """pip install (non-editable) -> cd elsewhere -> equiv-bench examples x -> cd x -> equiv-bench run ... --check."""
    whl, _, _ = wheel
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = Path(
        subprocess.run(
            [python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], capture_output=True, text=True, check=True
        ).stdout.strip()
    )
    (site / "project_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    install = [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index", "--quiet", str(whl)]
    subprocess.run(install, check=True, capture_output=True)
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
