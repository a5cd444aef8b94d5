"""Signals and time limits of a command: every exit path runs the cleanup.

:func:`guarded` wraps one command. SIGTERM (``kill``, a batch scheduler, a container stop)
raises :class:`Terminated` in the main thread, like Ctrl-C raises ``KeyboardInterrupt``, so
the atomic writers remove their temporary files and folders instead of the process dying
in the middle; ``--timeout SECONDS`` raises :class:`TimeLimitExceeded` after that wall time,
naming the stage that was running (:func:`set_activity`, called by
:class:`flexgage.progress.Progress`). Both derive from ``BaseException`` so that no
``except Exception`` in a library swallows them.

Python delivers signals between bytecodes: a single long call into compiled code (one
sparse factorization, one interior-point solve) finishes before the exception is raised.
An exception raised by the alarm where the interpreter cannot propagate it (a finalizer, a
library's bare ``except``) is lost; so every stage boundary (:func:`set_activity`) also
compares the clock with the deadline and stops there, naming the stage that overran.

>>> import time
>>> try:
...     with guarded(timeout=0.05):
...         set_activity("modes")
...         time.sleep(1)
... except TimeLimitExceeded as exc:
...     print(exc)
time limit of 0.05 s reached (--timeout) during the modes stage
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator

__all__ = ["Terminated", "TimeLimitExceeded", "check_time_limit", "guarded", "set_activity"]

_activity: list[str] = [""]
#: (monotonic deadline, timeout in s) of the guarded command, or None
_deadline: list[tuple[float, float] | None] = [None]


class Terminated(BaseException):
    """The process received SIGTERM (or SIGHUP); exit status 128 + signal number."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by {signal.Signals(signum).name}")
        self.signum = signum


class TimeLimitExceeded(BaseException):
    """The command ran longer than ``--timeout``."""


def _limit_message(timeout: float) -> str:
    where = f" during the {_activity[0]} stage" if _activity[0] else ""
    return f"time limit of {timeout:g} s reached (--timeout){where}"


def check_time_limit() -> None:
    """On the main thread of a guarded command whose deadline has passed, raise
    :class:`TimeLimitExceeded` naming the activity that overran (the alarm's own exception
    may have been lost). Called at every stage boundary and before results are committed."""
    d = _deadline[0]
    if d is not None and threading.current_thread() is threading.main_thread() \
            and time.monotonic() >= d[0]:
        raise TimeLimitExceeded(_limit_message(d[1]))


def set_activity(name: str) -> None:
    """Record what is running (a stage name), for the time-limit message; a stage boundary
    (:func:`check_time_limit`)."""
    check_time_limit()
    _activity[0] = name


@contextlib.contextmanager
def guarded(timeout: float | None = None) -> Iterator[None]:
    """Turn SIGTERM/SIGHUP into :class:`Terminated` and ``timeout`` seconds of wall time into
    :class:`TimeLimitExceeded` for the body (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_term(signum, frame):
        raise Terminated(signum)

    def on_alarm(signum, frame):
        raise TimeLimitExceeded(_limit_message(timeout))

    sigs = [signal.SIGTERM] + ([signal.SIGHUP] if hasattr(signal, "SIGHUP") else [])
    old = {s: signal.signal(s, on_term) for s in sigs}
    # Ctrl-C raises KeyboardInterrupt even if a library left SIGINT at SIG_DFL (gmsh's
    # Python module does so between initialize() and finalize())
    old[signal.SIGINT] = signal.signal(signal.SIGINT, signal.default_int_handler)
    timed = timeout is not None and hasattr(signal, "setitimer")
    if timed:
        old[signal.SIGALRM] = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, timeout)
    set_activity("")
    if timed:
        _deadline[0] = (time.monotonic() + timeout, timeout)
    try:
        yield
    finally:
        if timed:
            signal.setitimer(signal.ITIMER_REAL, 0)
            _deadline[0] = None
        for s, h in old.items():
            signal.signal(s, h)
