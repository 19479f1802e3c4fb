"""SIGTERM handled like Ctrl-C: what batch schedulers send at a time limit ends a long run the way an
interactive interrupt does, with its file closed, its outcome recorded and every step kept.

:func:`terminate_as_interrupt` is a context manager that long runs (trajectories, Brownian paths,
sweeps) enter: while it is active, SIGTERM raises :class:`Terminated` (a ``KeyboardInterrupt``) in
the main thread, at the next Python instruction after the compiled call that is running. Outside the
main thread, or where a program has installed its own SIGTERM handler, it changes nothing.
"""

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

TERMINATED_EXIT_STATUS = 128 + signal.SIGTERM  # what a shell reports for a process ended by SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived during a run."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated("SIGTERM")


@contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous not in (signal.SIG_DFL, None, _raise_terminated):
        yield  # the program handles SIGTERM itself
        return
    signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def interruption_name(error: KeyboardInterrupt) -> str:
    """How an interrupted run says what stopped it."""
    return "terminated (SIGTERM)" if isinstance(error, Terminated) else "interrupted"
