"""Typed errors: every bad input becomes one clear line and exit status 2.

The message names the file, the key, the value and what was expected
(python-control's ``ControlArgument`` style), so a user can fix the input without
reading a traceback.
"""

from __future__ import annotations

from pathlib import Path


class EquivBenchError(Exception):
    """Base class of every error the command line reports as one line, exit 2."""

    exit_code = 2


def _cut(text: str, limit: int) -> str:
    """``text`` shortened to ``limit`` characters (an error line stays readable whatever the input)."""
    text = " ".join(str(text).split()) if "\n" in str(text) else str(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class InputError(EquivBenchError, ValueError):
    """A value in an input file (or argument) is not what was expected.

    Parameters
    ----------
    file
        The file the value came from (or ``"<argument>"``).
    key
        The dotted key path inside the file, e.g. ``parameters.m1``.
    value
        The offending value as written.
    expected
        What would have been accepted.
    """

    def __init__(self, file: str | Path | None, key: str, value: object, expected: str) -> None:
        self.file = str(file) if file is not None else "<input>"
        self.key = key
        self.value = value
        self.expected = expected
        super().__init__(f"{_cut(self.file, 160)}: {_cut(key, 120)}: got {_cut(repr(value), 1000)}; expected {_cut(expected, 400)}")


def article(word: str) -> str:
    """``a`` or ``an`` for ``word`` (by its first letter: "an experiment", "a system")."""
    return "an" if word[:1].lower() in "aeiou" else "a"


class SimulationError(EquivBenchError, RuntimeError):
    """A simulation diverged, produced NaN, or was reset by MuJoCo."""


class OutputExistsError(EquivBenchError, FileExistsError):
    """Refusing to overwrite an earlier result."""


class OutputError(EquivBenchError, OSError):
    """A destination that cannot be written: a missing parent folder, no permission, a full disk."""


class Terminated(BaseException):
    """SIGTERM arrived: unwinds like Ctrl-C's KeyboardInterrupt (every staged output is removed on the way)."""

    exit_code = 143
