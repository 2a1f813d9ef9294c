"""The ``equiv-bench`` command line: one table of subcommands, each imported only when it runs.

``equiv-bench --help`` and the parser of one subcommand import nothing but this module, the
errors and that subcommand's module (a subcommand that needs no MuJoCo, such as ``pi-groups``,
never imports it). Adding a subcommand is one entry in :data:`COMMANDS` and a module under
:mod:`equiv_bench.commands` with ``register(subparsers)``.

Every :class:`~equiv_bench.errors.EquivBenchError` is printed as one line on stderr and
exits with status 2; an argument error is one line with the nearest valid option; SIGINT
(Ctrl-C) and SIGTERM, from the first instruction on (imports included), unwind the work (every
staged output is removed on the way) and end in one line with status 130 or 143. Nothing else
is caught, so a bug still shows its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from equiv_bench import __version__, signals
from equiv_bench.errors import EquivBenchError, Terminated
from equiv_bench.files import inputs_tracked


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
    "render": Command("render", "render a run folder's video, system 2 as a ghost over system 1 (or side by side) in step in tau, to video.mp4 and key frames"),
    "sensitivity": Command("tolerances", "sensitivity of the nondimensional trajectory to every pi group, ranked, with allowed tolerances"),
    "sweep": Command("tolerances", "Monte Carlo sweep of the experiment's manufacturing tolerances: deviation distribution and yield"),
    "allocate": Command("tolerances", "manufacturing tolerances that meet a target yield at least cost, verified by a fresh sweep"),
    "scale": Command("scaling_cli", "write the dynamically equivalent model of an MJCF file (any three of --length/--mass/--time/--gravity)"),
    "check-scaled": Command("scaling_cli", "excite a model and its scaled version from the same nondimensional state and report the deviation"),
    "examples": Command("examples", "write the shipped systems, designs, experiments and models into a folder", mujoco=False),
    "make-log": Command("identify", "a realistic prototype log from a simulated as-built arm (a log recipe: docs/identify.md)"),
    "identify": Command("identify", "the as-built parameters of a prototype from its logs (mujoco.sysid), with intervals"),
    "predict": Command("identify", "the flight arm's motion predicted from a prototype log, with a bound, judged as run judges"),
}
# fmt: on


def nearest(word: str, candidates: Sequence[str]) -> str | None:
    """The candidate closest to a misspelt word (``--resluts`` -> ``--results``), if any is close."""
    import difflib

    found = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return found[0] if found else None


class _Parser(argparse.ArgumentParser):
    """argparse whose errors are one line, exit 2: the problem and the nearest valid option or
    choice (not the whole usage block)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        import re

        unknown = re.match(r"unrecognized arguments: (\S+)", message)
        choice = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        argv = sys.argv[1:] if _ARGV is None else _ARGV
        if message.startswith("the following arguments are required: COMMAND") and (opts := [a for a in argv if a.startswith("-")]):
            near = nearest(opts[0].split("=", 1)[0], self._all_options())
            message = f"unknown argument {opts[0]}" + (f"; did you mean {near}?" if near else "") + f"; and a command is needed: {', '.join(COMMANDS)}"
        elif message.startswith("the following arguments are required: COMMAND"):
            message = f"a command is needed: {', '.join(COMMANDS)} (see --help)"
        elif unknown:
            word = unknown.group(1)
            near = nearest(word.split("=", 1)[0], self._all_options()) if word.startswith("-") else None
            message = f"unknown argument {word}" + (f"; did you mean {near}?" if near else " (see --help)")
        elif choice:
            options = [c.strip().strip("'") for c in choice.group(2).split(",")]
            near = nearest(choice.group(1), options)
            message = message.split(" (choose from")[0] + (f"; did you mean {near}?" if near else f"; expected one of {', '.join(options)}")
        self.exit(2, f"{self.prog}: error: {message}\n")

    def _subparser(self) -> argparse.ArgumentParser | None:
        """The parser of the subcommand on the command line, if this is the top-level parser."""
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                name = _command_in(sys.argv[1:] if _ARGV is None else _ARGV)
                return action.choices.get(name or "")
        return None

    def _all_options(self) -> list[str]:
        parsers = [self] + ([s] if (s := self._subparser()) is not None else [])
        return [o for p in parsers for a in p._actions for o in a.option_strings]


#: The arguments of the current ``main`` call (for the parser's hints).
_ARGV: list[str] | None = None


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
        # Importing mujoco starts a child process (GLFW's library probe, when MUJOCO_GL is unset):
        # Ctrl-C must not cut it, nor a signal orphan it halfway (its BrokenPipeError traceback).
        with warnings.catch_warnings(), signals.blocked():  # GLFW warns (to stderr) before the failure reported below
            warnings.simplefilter("ignore")
            import mujoco  # noqa: F401
    except OSError as exc:  # a file that cannot be read: say which (not the OpenGL backend)
        return _import_problem(exc)
    except Exception as exc:  # RuntimeError (bad value), AttributeError/ImportError (library missing)
        if _SIGNALLED:  # the signal arrived inside the extension's initialisation
            raise Terminated() if _SIGNALLED[0] == signal.SIGTERM else KeyboardInterrupt() from None
        gl = os.environ.get("MUJOCO_GL", "<unset>")
        return (
            f"MuJoCo could not start with MUJOCO_GL={gl} ({type(exc).__name__}: {exc}); "
            "unset MUJOCO_GL or set it to egl (Debian: libegl1 libgl1-mesa-dri) or osmesa (Debian: libosmesa6)"
        )
    return None


def _handled_keyboard_interrupt() -> None:
    """Tell the interpreter the KeyboardInterrupt was handled.

    CPython marks a KeyboardInterrupt as unhandled when it escapes code run through its
    ``PyRun_*`` functions (some extension modules run their initialisation that way), and then
    ends the process by SIGINT whatever ``main`` returned; running an empty string through the
    same function clears the mark, so the exit status is 130 as reported.
    """
    import ctypes

    ctypes.pythonapi.PyRun_SimpleString(b"")


#: The signal that arrived during this ``main`` call, if any (an extension module's initialisation
#: turns the exception it raises into an ImportError, which must not be blamed on MuJoCo).
_SIGNALLED: list[int] = []


def _terminate(signum: int, frame: object) -> None:
    _SIGNALLED.append(signum)
    signals.stop(Terminated())


def _interrupt(signum: int, frame: object) -> None:
    _SIGNALLED.append(signum)
    signals.stop(KeyboardInterrupt())


def _import_problem(exc: OSError) -> str:
    """What to say when a module cannot be read: the file, not MuJoCo or the OpenGL backend."""
    name = exc.filename or "a file of equiv-bench or of a package it imports"
    return f"cannot read {name} ({exc.strerror or type(exc).__name__}): the installation's files must be readable"


def main(argv: Sequence[str] | None = None) -> int:
    global _ARGV
    previous = {s: signal.signal(s, h) for s, h in ((signal.SIGTERM, _terminate), (signal.SIGINT, _interrupt))} if _on_main_thread() else {}
    _SIGNALLED.clear()
    try:
        argv = list(sys.argv[1:] if argv is None else argv)
        _ARGV = argv
        from equiv_bench.output import strip

        strip.ARGV = argv
        return _main(argv)
    except KeyboardInterrupt:
        print("equiv-bench: interrupted (Ctrl-C): stopped, nothing half-written was kept", file=sys.stderr)
        _handled_keyboard_interrupt()
        return 130
    except Terminated:
        print("equiv-bench: terminated (SIGTERM): stopped, nothing half-written was kept", file=sys.stderr)
        return 143
    except BrokenPipeError:  # output piped into e.g. `head`: not an error of ours
        sys.stdout = open(os.devnull, "w")  # silence the interpreter's flush at exit
        return 0
    finally:
        _ARGV = None
        from equiv_bench.output import strip

        strip.ARGV = None
        for s, h in previous.items():
            signal.signal(s, h)


def _on_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _main(argv: list[str]) -> int:
    name = _command_in(argv)
    command = COMMANDS.get(name or "")
    try:
        if command is not None and command.mujoco:
            problem = _import_mujoco()
            if problem is not None:
                print(f"equiv-bench: error: {problem}", file=sys.stderr)
                return 2
            from equiv_bench.models.timestep import capture_mujoco_warnings

            capture_mujoco_warnings()  # a diverged run is one error line, with MuJoCo's own words in it
        parser = build_parser(name)
    except OSError as exc:  # a module of ours that cannot be read
        print(f"equiv-bench: error: {_import_problem(exc)}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        with inputs_tracked():  # no command writes onto a file it reads
            return int(args.func(args) or 0)
    except EquivBenchError as exc:
        print(f"equiv-bench: error: {exc}", file=sys.stderr)
        return exc.exit_code


if __name__ == "__main__":
    sys.exit(main())
