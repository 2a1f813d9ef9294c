"""The ``equiv-bench`` command line: one table of subcommands, each imported only when it runs.

``equiv-bench --help`` and the parser of one subcommand import nothing but this module, the
errors and that subcommand's module (a subcommand that needs no MuJoCo, such as ``pi-groups``,
never imports it). Adding a subcommand is one entry in :data:`COMMANDS` and a module under
:mod:`equiv_bench.commands` with ``register(subparsers)``.

Every :class:`~equiv_bench.errors.EquivBenchError` is printed as one line on stderr and
exits with status 2; nothing else is caught, so a bug still shows its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from equiv_bench import __version__
from equiv_bench.errors import EquivBenchError


@dataclass(frozen=True)
class Command:
    """One subcommand: the module under ``equiv_bench.commands`` that registers it, its one-line
    help (shown by ``equiv-bench --help`` without importing the module) and whether it needs MuJoCo."""

    module: str
    help: str
    mujoco: bool = True


#: Every subcommand, in the order ``--help`` lists them. Each module has ``register(subparsers)``,
#: which adds its subcommands (with the same help) and sets ``func`` (``args -> int``).
# fmt: off
COMMANDS: dict[str, Command] = {
    "pi-groups": Command("similitude", "print the pi groups of a system file", mujoco=False),
    "design": Command("similitude", "design the equivalent system from a design file", mujoco=False),
    "audit": Command("similitude", "check two systems' published controller gains against the scaling law (Eq. 27)", mujoco=False),
    "build": Command("models", "write the MJCF model of a system file"),
    "run": Command("run", "run an experiment: both systems in MuJoCo, nondimensional comparison, verdict"),
    "modes": Command("modes", "natural frequencies of a model at rest (and the analytic hub-beam values of a flexible link)"),
    "render": Command("render", "render a run folder's systems side by side, in step in tau, to video.mp4 and key frames"),
    "sensitivity": Command("tolerances", "sensitivity of the nondimensional trajectory to every pi group, ranked, with allowed tolerances"),
    "sweep": Command("tolerances", "Monte Carlo sweep of the experiment's manufacturing tolerances: deviation distribution and yield"),
    "scale": Command("scaling_cli", "write the dynamically equivalent model of an MJCF file (any three of --length/--mass/--time/--gravity)"),
    "check-scaled": Command("scaling_cli", "excite a model and its scaled version from the same nondimensional state and report the deviation"),
    "examples": Command("examples", "write the shipped systems, designs, experiments and models into a folder", mujoco=False),
}
# fmt: on


class _Parser(argparse.ArgumentParser):
    """argparse that exits with status 2 and one line (its default, made explicit)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module (if it names one) is imported and registers its
    full parser, the other subcommands are listed by name and help."""
    parser = _Parser(prog="equiv-bench", description="Dynamic equivalence (similitude) of controlled manipulators.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    if command in COMMANDS:
        importlib.import_module(f"equiv_bench.commands.{COMMANDS[command].module}").register(sub)
    for name, cmd in COMMANDS.items():
        if name not in sub.choices:
            sub.add_parser(name, help=cmd.help, add_help=False)
    return parser


def _command_in(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv``: its first word that is not an option (the top-level
    options, ``--help`` and ``--version``, take no value)."""
    return next((a for a in argv if not a.startswith("-")), None)


def _import_mujoco() -> str | None:
    """``import mujoco`` reads MUJOCO_GL once and fails on a backend it cannot load; say so in one line."""
    import warnings

    try:
        with warnings.catch_warnings():  # GLFW warns (to stderr) before the failure that is reported below
            warnings.simplefilter("ignore")
            import mujoco  # noqa: F401
    except Exception as exc:  # RuntimeError (bad value), AttributeError/ImportError (library missing)
        gl = os.environ.get("MUJOCO_GL", "<unset>")
        return (
            f"MuJoCo could not start with MUJOCO_GL={gl} ({type(exc).__name__}: {exc}); "
            "unset MUJOCO_GL or set it to egl (Debian: libegl1 libgl1-mesa-dri) or osmesa (Debian: libosmesa6)"
        )
    return None


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    name = _command_in(argv)
    command = COMMANDS.get(name or "")
    if command is not None and command.mujoco:
        problem = _import_mujoco()
        if problem is not None:
            print(f"equiv-bench: error: {problem}", file=sys.stderr)
            return 2
        from equiv_bench.models.timestep import capture_mujoco_warnings

        capture_mujoco_warnings()  # a diverged run is one error line, with MuJoCo's own words in it
    args = build_parser(name).parse_args(argv)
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
