"""Controllers: a registry of plain factories (``load(kind)`` lists the valid names)."""

from __future__ import annotations

import importlib

from equiv_bench.control.base import Controller, Target, scale_gains
from equiv_bench.control.pd import PD, PID
from equiv_bench.control.servo import PositionServo
from equiv_bench.control.sliding_mode import SlidingMode
from equiv_bench.errors import InputError

CONTROLLERS: dict[str, type[Controller]] = {"pd": PD, "pid": PID, "sliding_mode": SlidingMode, "position_servo": PositionServo}

__all__ = ["CONTROLLERS", "PD", "PID", "Controller", "PositionServo", "SlidingMode", "Target", "load_controller_class", "scale_gains"]


def load_controller_class(kind: str, *, file: str = "<input>", key: str = "controller.kind") -> type[Controller]:
    """A registered controller, or ``"package.module:ClassName"`` for one of your own."""
    if kind in CONTROLLERS:
        return CONTROLLERS[kind]
    if ":" in kind:
        module_name, _, cls_name = kind.partition(":")
        try:
            cls = getattr(importlib.import_module(module_name), cls_name)
        except (ImportError, AttributeError) as exc:
            raise InputError(file, key, kind, f"an importable 'module:Class' ({exc})") from None
        if not (isinstance(cls, type) and issubclass(cls, Controller)):
            raise InputError(file, key, kind, "a subclass of equiv_bench.control.Controller")
        return cls
    raise InputError(file, key, kind, f"one of {', '.join(CONTROLLERS)} or 'module:Class'")
