"""The examples that ship with the package: the paper's systems, designs, experiments and models, and the docs.

The repository's top-level ``experiments/``, ``models/`` and ``docs/`` are the canonical copies;
the wheel carries them as ``equiv_bench/_examples/{experiments,models,docs}`` (``setup.py``). In a source
checkout (an editable install) they are read from the repository itself. :func:`write_examples`
(``equiv-bench examples DIR``) writes the three folders into ``DIR`` so that
``cd DIR && equiv-bench run experiments/rigid_arm_sliding_mode.yaml`` works as it does in the
repository.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from equiv_bench.errors import EquivBenchError, OutputError, OutputExistsError

#: The example folders, as they appear in the repository and in ``DIR``.
FOLDERS: tuple[str, ...] = ("experiments", "models", "docs")


def examples_root() -> Path:
    """The folder holding ``experiments/``, ``models/`` and ``docs/``: inside the installed package, or the
    repository of a source checkout."""
    package = Path(__file__).resolve().parent
    for root in (package / "_examples", package.parent):
        if all((root / f).is_dir() for f in FOLDERS):
            return root
    raise EquivBenchError(f"this installation of equiv-bench has no examples (looked in {package / '_examples'} and {package.parent})")


def example_files() -> list[Path]:
    """Every shipped example file, relative to :func:`examples_root` (``experiments/...``, ``models/...``)."""
    root = examples_root()
    return sorted(
        p.relative_to(root)
        for folder in FOLDERS
        for p in (root / folder).rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and not p.name.startswith(".")
    )


def write_examples(destination: str | Path, *, force: bool = False) -> list[Path]:
    """Write the examples into ``destination`` (created if absent; its parent must exist).

    An existing ``destination/experiments``, ``models`` or ``docs`` is an
    :class:`~equiv_bench.errors.OutputExistsError` unless ``force``. With ``force`` each shipped
    file replaces the file of its name, and nothing else in those folders is touched (a file of
    your own beside the examples stays). The files are staged in a hidden folder and renamed in
    together: an error puts back every file that was replaced, so nothing is half-written.
    Returns the written files.
    """
    dest = Path(destination)
    parent = dest.parent if str(dest.parent) else Path(".")
    if dest.exists() and not dest.is_dir():
        raise OutputError(f"{dest}: exists and is not a folder")
    if not dest.exists() and not parent.is_dir():
        raise OutputError(f"{dest}: its parent folder {parent} does not exist")
    existing = [dest / f for f in FOLDERS if (dest / f).exists()]
    if existing and not force:
        raise OutputExistsError(f"{', '.join(map(str, existing))} exist; pass --force to replace the example files in them")
    root, files = examples_root(), example_files()
    blocked = [dest / rel for rel in files if (dest / rel).is_dir()] + [
        dest / p for rel in files for p in list(rel.parents)[:-1] if (dest / p).exists() and not (dest / p).is_dir()
    ]
    if blocked:
        raise OutputError(f"{blocked[0]}: is in the way of an example file (a {'folder' if blocked[0].is_dir() else 'file'} of that name)")
    stage_in = dest if dest.exists() else parent
    try:
        stage = Path(tempfile.mkdtemp(prefix=f".{dest.name or 'examples'}.partial-", dir=stage_in))
    except OSError as exc:
        raise OutputError(f"{dest}: cannot write there ({exc.strerror or exc})") from None
    try:
        new, old = stage / "new", stage / "old"
        for rel in files:
            (new / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(root / rel, new / rel)
        if not dest.exists():
            new.rename(dest)
        else:
            _swap_in(new, old, dest, files)
    except OSError as exc:
        raise OutputError(f"{dest}: cannot write there ({exc.strerror or exc})") from None
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return [dest / rel for rel in files]


def _swap_in(new: Path, old: Path, dest: Path, files: list[Path]) -> None:
    """Move each staged file to its place in ``dest``, the file it replaces into ``old``; on an error, undo."""
    done: list[tuple[Path, bool]] = []  # (file, whether it replaced one)
    try:
        for rel in files:
            target = dest / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            replaced = target.exists()
            if replaced:
                (old / rel).parent.mkdir(parents=True, exist_ok=True)
                target.rename(old / rel)
            done.append((rel, replaced))
            (new / rel).rename(target)
    except OSError:
        for rel, replaced in reversed(done):  # put back what was there
            if not (new / rel).exists():  # the new file went in
                (dest / rel).unlink(missing_ok=True)
            if replaced:
                (old / rel).rename(dest / rel)
        raise
