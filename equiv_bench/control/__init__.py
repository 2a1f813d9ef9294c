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


def _import(module_name: str, search_dir: Path | None) -> object:
    """``import module_name``; if its top-level package is not importable but sits in ``search_dir``
    (a ``.py`` file or a package folder beside the experiment file), ``search_dir`` is appended to
    ``sys.path`` first, as a script's own folder would be (process-pool workers inherit it)."""
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        top = module_name.partition(".")[0]
        if search_dir is None or exc.name != top:
            raise
        here = Path(search_dir).resolve()
        if not ((here / f"{top}.py").is_file() or (here / top / "__init__.py").is_file()):
            raise
        if str(here) not in sys.path:
            sys.path.append(str(here))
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
        if not (isinstance(cls, type) and issubclass(cls, Controller)):
            raise InputError(file, key, kind, "a subclass of equiv_bench.control.Controller")
        return cls
    raise InputError(file, key, kind, f"one of {', '.join(CONTROLLERS)} or 'module:Class'")
