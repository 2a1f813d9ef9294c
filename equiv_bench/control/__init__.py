"""Controllers: a registry of plain factories (``load(kind)`` lists the valid names)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from equiv_bench.control.base import Controller, Target, scale_gains
from equiv_bench.control.pd import PD, PID
from equiv_bench.control.servo import PositionServo
from equiv_bench.control.sliding_mode import SlidingMode
from equiv_bench.errors import InputError

CONTROLLERS: dict[str, type[Controller]] = {"pd": PD, "pid": PID, "sliding_mode": SlidingMode, "position_servo": PositionServo}

__all__ = ["CONTROLLERS", "PD", "PID", "Controller", "PositionServo", "SlidingMode", "Target", "load_controller_class", "scale_gains"]


#: Every experiment folder put on ``sys.path`` for its own modules (only the latest stays on it).
_FOLDERS: set[Path] = set()


def _from_folder(module: object, folders: set[Path]) -> Path | None:
    """The folder of ``folders`` an imported module's file lies in, if any."""
    origin = getattr(module, "__file__", None)
    if origin is None:
        return None
    path = Path(origin).resolve()
    return next((f for f in folders if path.is_relative_to(f)), None)


def _import(module_name: str, search_dir: Path | None) -> object:
    """``import module_name``; a module not installed but beside the experiment file (``search_dir``:
    a ``.py`` file or a package folder) is found there, as a script's own folder would be.

    ``search_dir`` is appended to ``sys.path`` (process-pool workers inherit it) in place of an earlier
    experiment's folder, and a module of that name imported from an earlier experiment's folder (its
    own ``laws.py``) is dropped from the module cache first: each experiment gets its own file. An
    installed module of the name wins, as it would for a script."""
    top = module_name.partition(".")[0]
    here = None if search_dir is None else Path(search_dir).resolve()
    if here is None or not ((here / f"{top}.py").is_file() or (here / top / "__init__.py").is_file()):
        return importlib.import_module(module_name)
    loaded = sys.modules.get(top)
    if loaded is not None and _from_folder(loaded, _FOLDERS) not in (None, here):
        for name in [n for n in sys.modules if n == top or n.startswith(top + ".")]:
            del sys.modules[name]
    for folder in _FOLDERS - {here}:
        while str(folder) in sys.path:
            sys.path.remove(str(folder))
    _FOLDERS.add(here)
    if str(here) not in sys.path:
        sys.path.append(str(here))
        importlib.invalidate_caches()
    return importlib.import_module(module_name)


def load_controller_class(
    kind: str, *, file: str = "<input>", key: str = "controller.kind", search_dir: str | Path | None = None
) -> type[Controller]:
    """A registered controller, or ``"package.module:ClassName"`` for one of your own.

    A module that is not importable as it stands is looked for in ``search_dir`` (the experiment
    file's folder), so a controller module next to the experiment needs no ``PYTHONPATH``.
    """
    if kind in CONTROLLERS:
        return CONTROLLERS[kind]
    if ":" in kind:
        module_name, _, cls_name = kind.partition(":")
        try:
            cls = getattr(_import(module_name, None if search_dir is None else Path(search_dir)), cls_name)
        except (ImportError, AttributeError) as exc:
            raise InputError(file, key, kind, f"an importable 'module:Class' ({exc})") from None
        except SyntaxError as exc:  # the user's module does not parse
            raise InputError(file, key, kind, f"a module that parses ({exc.filename}:{exc.lineno}: {exc.msg})") from None
        except Exception as exc:  # the user's module raised while it was imported
            raise InputError(file, key, kind, f"a module that imports ({type(exc).__name__} while importing {module_name}: {exc})") from None
        if not (isinstance(cls, type) and issubclass(cls, Controller)):
            raise InputError(file, key, kind, "a subclass of equiv_bench.control.Controller")
        return cls
    raise InputError(file, key, kind, f"one of {', '.join(CONTROLLERS)} or 'module:Class'")
