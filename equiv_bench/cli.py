"""The ``equiv-bench`` command line: one subcommand per module in :mod:`equiv_bench.commands`.

Every :class:`~equiv_bench.errors.EquivBenchError` is printed as one line on stderr and
exits with status 2; nothing else is caught, so a bug still shows its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from equiv_bench.errors import EquivBenchError

#: Modules under ``equiv_bench.commands``; each has ``register(subparsers)`` that adds its
#: subcommands and sets ``func`` (``args -> int``) as the parser default.
COMMAND_MODULES: tuple[str, ...] = ("similitude", "models", "run", "modes", "render", "tolerances", "scaling_cli", "identify")


class _Parser(argparse.ArgumentParser):
    """argparse that exits with status 2 and one line (its default, made explicit)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="equiv-bench", description="Dynamic equivalence (similitude) of controlled manipulators.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(f"equiv_bench.commands.{name}").register(sub)
    return parser


def _import_mujoco() -> str | None:
    """``import mujoco`` reads MUJOCO_GL once and fails on a backend it cannot load; say so in one line."""
    try:
        import mujoco  # noqa: F401
    except Exception as exc:  # RuntimeError (bad value), AttributeError/ImportError (library missing)
        gl = os.environ.get("MUJOCO_GL", "<unset>")
        return (
            f"MuJoCo could not start with MUJOCO_GL={gl} ({type(exc).__name__}: {exc}); "
            "unset MUJOCO_GL or set it to egl (Debian: libegl1 libgl1-mesa-dri) or osmesa (Debian: libosmesa6)"
        )
    return None


def main(argv: Sequence[str] | None = None) -> int:
    problem = _import_mujoco()
    if problem is not None:
        print(f"equiv-bench: error: {problem}", file=sys.stderr)
        return 2
    from equiv_bench.models.timestep import capture_mujoco_warnings

    capture_mujoco_warnings()  # a diverged run is one error line, with MuJoCo's own words in it
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except EquivBenchError as exc:
        print(f"equiv-bench: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # output piped into e.g. `head`: not an error of ours
        sys.stdout = open(os.devnull, "w")  # silence the interpreter's flush at exit
        return 0
    except KeyboardInterrupt:
        print("equiv-bench: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
