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

    An existing ``destination/experiments`` or ``destination/models`` is an
    :class:`~equiv_bench.errors.OutputExistsError` unless ``force`` (then it is replaced whole).
    The files are staged in a hidden folder beside their place and renamed in, so an error
    leaves nothing half-written. Returns the written files.
    """
    dest = Path(destination)
    parent = dest.parent if str(dest.parent) else Path(".")
    if dest.exists() and not dest.is_dir():
        raise OutputError(f"{dest}: exists and is not a folder")
    if not dest.exists() and not parent.is_dir():
        raise OutputError(f"{dest}: its parent folder {parent} does not exist")
    existing = [dest / f for f in FOLDERS if (dest / f).exists()]
    if existing and not force:
        raise OutputExistsError(f"{', '.join(map(str, existing))} exist; pass --force to replace them")
    root, files = examples_root(), example_files()
    stage_in = dest if dest.exists() else parent
    try:
        stage = Path(tempfile.mkdtemp(prefix=f".{dest.name or 'examples'}.partial-", dir=stage_in))
    except OSError as exc:
        raise OutputError(f"{dest}: cannot write there ({exc.strerror or exc})") from None
    try:
        new = stage / "new"
        for rel in files:
            (new / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(root / rel, new / rel)
        if not dest.exists():
            new.rename(dest)
        else:
            old = stage / "old"
            old.mkdir()
            try:
                for f in FOLDERS:
                    if (dest / f).exists():
                        (dest / f).rename(old / f)
                    (new / f).rename(dest / f)
            except OSError:
                for f in FOLDERS:  # put back what was there
                    if (old / f).exists():
                        shutil.rmtree(dest / f, ignore_errors=True)
                        (old / f).rename(dest / f)
                raise
    except OSError as exc:
        raise OutputError(f"{dest}: cannot write there ({exc.strerror or exc})") from None
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return [dest / rel for rel in files]
