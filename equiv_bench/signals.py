"""Steps a signal must not cut in two: Ctrl-C and SIGTERM held until a short step is whole.

The CLI turns SIGINT and SIGTERM into exceptions (``KeyboardInterrupt``, :class:`Terminated`)
that unwind the work and remove every staged output on the way. A few steps cannot be unwound
if the exception arrives inside them: a temporary folder created but not yet registered for
removal, or a zip member opened by :mod:`zipfile` (an exception there leaves the archive unable
to close, and its ``ValueError`` would replace the signal). :func:`held` defers the exception to
the end of such a step. Outside the CLI (no handler installed) it changes nothing.

:func:`blocked` defers a signal in the kernel (the thread's signal mask), for steps inside
which a signal must not land at all; :func:`ignored_by_children` is for steps that start other
processes: a child started inside it ignores SIGINT from its first instruction (a disposition of
SIG_IGN survives fork and exec, and Python then installs no KeyboardInterrupt handler), so
Ctrl-C, which the whole process group receives and only the parent answers, cannot cut it in its
interpreter start-up or imports (a ``Fatal Python error`` or a ``KeyboardInterrupt`` traceback
from a child, seen under load: MuJoCo's GLFW probe as ``mujoco`` is imported, a process pool's
forkserver, a dask cluster's processes). The parent takes a signal that arrives meanwhile when
the step ends.
"""

from __future__ import annotations

import signal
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


#: The signals the CLI answers (Ctrl-C, and the polite stop of ``kill`` and job schedulers).
STOP_SIGNALS: frozenset[signal.Signals] = frozenset({signal.SIGINT, signal.SIGTERM})


@contextmanager
def blocked(signals: frozenset[signal.Signals] = STOP_SIGNALS) -> Iterator[None]:
    """Run the block with ``signals`` blocked in this thread's signal mask (and that of threads it
    starts); one that arrives inside it is taken when it ends."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextmanager
def ignored_by_children() -> Iterator[None]:
    """Processes started inside the block ignore SIGINT for their whole life; this process takes a
    SIGINT that arrives meanwhile when the block ends.

    SIGINT is blocked here first, so one that arrives while its disposition is SIG_IGN stays
    pending (Linux never discards a blocked signal) instead of being lost; one already pending is
    taken before anything starts (setting SIG_IGN would discard it). Threads started inside
    inherit the block, so the signal cannot be taken, and dropped, by one of them. Outside the
    main thread (where the disposition cannot be changed) the block runs as it is.
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        if signal.SIGINT in signal.sigpending():
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)  # take it now: its handler runs here
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, handler)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
