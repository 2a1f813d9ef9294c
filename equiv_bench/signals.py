"""Steps a signal must not cut in two: Ctrl-C and SIGTERM held until a short step is whole.

The CLI turns SIGINT and SIGTERM into exceptions (``KeyboardInterrupt``, :class:`Terminated`)
that unwind the work and remove every staged output on the way. A few steps cannot be unwound
if the exception arrives inside them: a temporary folder created but not yet registered for
removal, or a zip member opened by :mod:`zipfile` (an exception there leaves the archive unable
to close, and its ``ValueError`` would replace the signal). :func:`held` defers the exception to
the end of such a step. Outside the CLI (no handler installed) it changes nothing.

:func:`blocked` goes further, for steps that start other processes: the signals are blocked
in this thread's signal mask, which a child inherits through fork and exec (and threads started
inside, through ``pthread_create``). A child started inside with SIGINT blocked never answers
Ctrl-C, which the whole process group receives and only the parent answers, so Ctrl-C cannot cut
it in its interpreter start-up or imports (a ``Fatal Python error`` or a ``KeyboardInterrupt``
traceback from a child, seen under load: MuJoCo's GLFW probe as ``mujoco`` is imported, a process
pool's forkserver, a dask cluster's processes); the parent takes the signal when the step ends.
(The mask, not a SIG_IGN disposition: an ignored signal is discarded if it reaches one of the
process's other threads, such as a BLAS worker, and the parent would never stop.)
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
    """Run the block with ``signals`` blocked in this thread's signal mask (inherited by the threads
    and processes it starts); one that arrives inside it is taken when it ends.

    ``multiprocessing.resource_tracker.ensure_running`` unblocks SIGINT and SIGTERM in its caller
    when it starts the tracker: start it before the block (:func:`start_resource_tracker`)."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def start_resource_tracker() -> None:
    """Start multiprocessing's resource tracker now, outside any :func:`blocked` step (it blocks and
    then unblocks the stop signals in its caller while it starts, which would undo the block)."""
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
