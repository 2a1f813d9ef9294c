"""Writing files so that nothing is lost and nothing is half-true.

Every output is written to a temporary name beside its destination and renamed into place only
when complete (:func:`atomic_path`, :func:`write_text`); a folder of results is built the same
way (:func:`staged_run_dir`). An existing file is replaced only by a
complete new one. Any :class:`OSError` (a missing or read-only directory, a destination that is
a directory, a full disk) becomes one :class:`OutputError` naming the path and the reason, and
what was half-written is removed. :func:`check_output_file` and :func:`check_output_dir` test a
destination before the work starts, so a run does not simulate for minutes and then fail to write;
:func:`check_distinct_outputs` that two outputs of one command are not one file.

**Inputs are never outputs.** Inside :func:`inputs_tracked` (every command of the CLI runs in
it) the readers of input files (YAML files, MJCF models, logs) record what they read
(:func:`note_input`); a destination that is one of them is refused, ``--force`` or not, by
:func:`check_output_file` before the work and by :func:`staged_files` when writing.
"""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from equiv_bench import signals
from equiv_bench.errors import OutputError


def jsonable(value: Any) -> Any:
    """``value`` as plain JSON data: numpy scalars and arrays become Python, non-finite floats ``None``.

    JSON has no infinity or NaN (``json.dumps`` would write ``Infinity``, which strict readers
    such as ``JSON.parse`` reject), so an unbounded or undefined number is written as ``null``.
    """
    import numpy as np

    if isinstance(value, dict):
        return {str(k): jsonable(x) for k, x in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(x) for x in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(value: Any) -> str:
    """Strict JSON of ``value`` (see :func:`jsonable`), indented, ending in a newline."""
    return json.dumps(jsonable(value), indent=2, allow_nan=False) + "\n"


def json_line(value: Any) -> str:
    """Strict JSON of ``value`` on one line (what ``--json`` prints), see :func:`jsonable`."""
    return json.dumps(jsonable(value), allow_nan=False, default=str)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: Permissions of a new file (what ``open`` would give it): temporary files start private.
FILE_MODE = 0o666 & ~_umask()


def reason(exc: OSError) -> str:
    """The operating system's words for an error, e.g. 'Permission denied'."""
    if exc.errno == errno.ENOSPC:
        return "no space left on the device"
    return exc.strerror or type(exc).__name__


def output_error(path: str | Path, exc: OSError, what: str = "write") -> OutputError:
    where = exc.filename if isinstance(exc.filename, str) and exc.filename else str(path)
    return OutputError(f"{where}: cannot {what} ({reason(exc)})")


#: The input files of the current command (device and inode, and the real path), while tracked.
_INPUTS: list[dict[object, str]] = []


@contextmanager
def inputs_tracked() -> Iterator[None]:
    """Record the input files read inside the block (:func:`note_input`), and refuse to write onto any of them."""
    _INPUTS.append({})
    try:
        yield
    finally:
        _INPUTS.pop()


def _identity(path: str | Path) -> list[object]:
    """What makes two paths one file: the real path, and the device and inode where it exists (a hard link)."""
    keys: list[object] = [os.path.realpath(path)]
    try:
        st = os.stat(path)
        keys.append((st.st_dev, st.st_ino))
    except OSError:
        pass
    return keys


def note_input(path: str | Path) -> None:
    """``path`` is an input of the current command (no-op outside :func:`inputs_tracked`)."""
    if _INPUTS:
        for key in _identity(path):
            _INPUTS[-1].setdefault(key, str(path))


def input_named_by(path: str | Path) -> str | None:
    """The input of the current command that ``path`` names (the path as read), or ``None``."""
    if not _INPUTS:
        return None
    return next((_INPUTS[-1][k] for k in _identity(path) if k in _INPUTS[-1]), None)


def check_not_input(path: str | Path, what: str = "output file") -> None:
    """Refuse a destination that is one of the command's inputs (:func:`note_input`), ``--force`` or not."""
    read = input_named_by(path)
    if read is not None:
        same = "" if os.path.realpath(read) == os.path.realpath(path) else f" ({read})"
        raise OutputError(f"{path}: the {what} would replace a file this command reads{same}; an input is never overwritten, --force or not: give the output another path")


def _folder_problem(folder: Path) -> str | None:
    """Why ``folder`` cannot take a new file (``None`` if it can), creating nothing.

    The nearest existing ancestor must be a folder that accepts a file (tried with a probe file,
    removed at once), and nothing on the way may be a file.
    """
    existing = folder
    while not existing.exists() and existing.parent != existing:
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is a file, not a folder"
    try:
        fd, probe = tempfile.mkstemp(prefix=".equiv-bench-probe-", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        return f"{existing} is not writable: {reason(exc)}"
    return None


def check_output_dir(folder: str | Path, what: str = "results folder") -> Path:
    """Check that ``folder`` can take new files (it is a writable folder, or can be created in one)."""
    folder = Path(folder)
    problem = _folder_problem(folder)
    if problem is not None:
        raise OutputError(f"{folder}: cannot use as the {what} ({problem})")
    return folder


def check_output_file(path: str | Path, *, force: bool = False, what: str = "output file") -> Path:
    """Check before the work that ``path`` can be written: not a folder, its folder writable, not there unless ``force``."""
    from equiv_bench.errors import OutputExistsError

    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: cannot write the {what} (it is a folder)")
    check_not_input(path, what)
    if path.exists() and not force:
        raise OutputExistsError(f"{path} exists; pass --force to overwrite it")
    problem = _folder_problem(path.parent)
    if problem is not None:
        raise OutputError(f"{path}: cannot write the {what} ({problem})")
    return path


def check_distinct_outputs(outputs: dict[str, str | Path], inputs: dict[str, str | Path] | None = None) -> None:
    """Check that no two of one command's ``outputs`` (what -> path, e.g. ``{"-o": ..., "--json": ...}``)
    name the same file, and that none names one of its ``inputs``: one would silently replace the
    other. Symbolic links and relative paths are resolved; hard links are compared when both exist."""
    seen = [(f"the input {what}", Path(p)) for what, p in (inputs or {}).items()]
    for what, raw in outputs.items():
        path = Path(raw)
        for other_what, other in seen:
            same = os.path.realpath(path) == os.path.realpath(other)
            if not same and path.exists() and other.exists():
                same = os.path.samefile(path, other)
            if same:
                raise OutputError(f"{path}: {what} names the same file as {other_what}; give each output its own path")
        seen.append((what, path))


def _temp_beside(path: Path) -> Path:
    """An empty temporary file in ``path``'s folder (created if missing), keeping its suffix."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".partial{path.suffix}", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise output_error(path, exc) from None
    return Path(name)


@contextmanager
def staged_files(*paths: str | Path) -> Iterator[list[Path]]:
    """Temporary paths beside each of ``paths``; when the block succeeds every one replaces its
    destination, and not before all are complete (a failure in the second leaves neither, and the
    first one's old file untouched). On any error the temporary files are removed.

    The temporary names keep the suffix (``.png``, ``.npz``), so writers that choose a format by
    it (matplotlib, numpy) write the right one.
    """
    targets = [Path(p) for p in paths]
    for path in targets:
        check_not_input(path)
    temps: list[Path] = []
    try:
        for path in targets:
            with signals.held():  # created and listed for removal, or neither
                temps.append(_temp_beside(path))
        yield temps
        for tmp in temps:
            os.chmod(tmp, FILE_MODE)
        for path, tmp in zip(targets, temps, strict=True):
            os.replace(tmp, path)
    except OSError as exc:
        culprit = next((p for p, t in zip(targets, temps, strict=False) if t.exists()), targets[0])
        raise output_error(culprit, exc) from None
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on any error it is removed."""
    with staged_files(path) as (tmp,):
        yield tmp


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (complete or not at all)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def check_results_folder(results_root: str | Path, name: str) -> Path:
    """``results_root/name``, checked before the work: ``name`` is one folder name (a system's name
    with ``/`` would leave the root) and the folder can take new files."""
    if Path(name).name != name or name in {"", ".", ".."}:  # it would leave results_root
        raise OutputError(f"{name!r}: cannot name a folder inside {results_root} (a name without '/', not '.' or '..')")
    return check_output_dir(Path(results_root) / name)


def new_run_dir(results_root: Path, experiment: str, prefix: str = "") -> tuple[Path, Path]:
    """``(temporary dir, final dir)`` for a new run under ``results_root/experiment``; the final
    name is never reused (an earlier result is never overwritten). ``prefix`` starts the run id
    (``sensitivity-``, ``sweep-``)."""
    from equiv_bench.errors import OutputExistsError

    parent = check_results_folder(results_root, experiment)
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise output_error(parent, exc, "create the results folder") from None
    stamp = prefix + time.strftime("%Y%m%d-%H%M%S")
    for i in range(1000):
        run_id = stamp if i == 0 else f"{stamp}-{i}"
        final = parent / run_id
        tmp = parent / f".{run_id}.partial"
        if final.exists() or tmp.exists():
            continue
        try:
            tmp.mkdir()
        except OSError as exc:
            raise output_error(tmp, exc, "create the run folder") from None
        return tmp, final
    raise OutputExistsError(f"no free run id under {parent}")


@contextmanager
def staged_run_dir(results_root: Path, experiment: str, prefix: str = "") -> Iterator[tuple[Path, Path]]:
    """Yield ``(temporary dir, final dir)``; the temporary one becomes the final one only when the
    block completes, and is removed on any error or signal, so no half-written result is left.
    An :class:`OSError` inside (a full disk) becomes an :class:`OutputError` naming the folder."""
    created = _missing_folders(Path(results_root) / experiment)
    tmp: Path | None = None
    try:
        with signals.held():  # a signal cannot fall between creating the folder and owning it
            tmp, final = new_run_dir(results_root, experiment, prefix)
    except BaseException:
        _remove_staged(tmp, created)
        raise
    try:
        yield tmp, final
        tmp.rename(final)
    except OSError as exc:
        _remove_staged(tmp, created)
        raise output_error(final, exc, "write the run folder") from None
    except BaseException:
        _remove_staged(tmp, created)
        raise


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    missing = []
    while not folder.exists() and folder.parent != folder:
        missing.append(folder)
        folder = folder.parent
    return missing


def _remove_staged(tmp: Path | None, created: list[Path]) -> None:
    """Remove a staged folder and the (now empty) folders made for it: a failure leaves nothing."""
    if tmp is not None:
        shutil.rmtree(tmp, ignore_errors=True)
    for folder in created:
        try:
            folder.rmdir()
        except OSError:  # not empty (another run's folder is there) or gone: keep the rest
            break
