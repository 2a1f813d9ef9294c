"""Steps a signal must not cut in two: Ctrl-C and SIGTERM held until a short step is whole.

The CLI turns SIGINT and SIGTERM into exceptions (``KeyboardInterrupt``, :class:`Terminated`)
that unwind the work and remove every staged output on the way. A few steps cannot be unwound
if the exception arrives inside them: a temporary folder created but not yet registered for
removal, or a zip member opened by :mod:`zipfile` (an exception there leaves the archive unable
to close, and its ``ValueError`` would replace the signal). :func:`held` defers the exception to
the end of such a step. Outside the CLI (no handler installed) it changes nothing.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

_DEPTH: list[None] = []
_PENDING: list[BaseException] = []


def stop(exc: BaseException) -> None:
    """Raise ``exc`` now, or at the end of the current :func:`held` step (for signal handlers)."""
    if _DEPTH:
        if not _PENDING:
            _PENDING.append(exc)
        return
    raise exc


@contextmanager
def held() -> Iterator[None]:
    """Run the block whole: a signal that arrives inside it is raised when it ends."""
    _DEPTH.append(None)
    try:
        yield
    finally:
        _DEPTH.pop()
        if not _DEPTH and _PENDING:
            raise _PENDING.pop()
