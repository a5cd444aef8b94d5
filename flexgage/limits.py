"""Signals and time limits of a command: every exit path runs the cleanup.

:func:`guarded` wraps one command. SIGTERM (``kill``, a batch scheduler, a container stop)
raises :class:`Terminated` in the main thread, like Ctrl-C raises ``KeyboardInterrupt``, so
the atomic writers remove their temporary files and folders instead of the process dying
in the middle; ``--timeout SECONDS`` raises :class:`TimeLimitExceeded` after that wall time,
naming the stage that was running (:func:`set_activity`, called by
:class:`flexgage.progress.Progress`). Both derive from ``BaseException`` so that no
``except Exception`` in a library swallows them.

Python delivers signals between bytecodes: CPython's C-level handler only sets a flag, and
the Python handler that raises :class:`Terminated` runs when the main thread next executes
bytecode — after a long call into compiled code (one sparse factorization, one batched
LAPACK solve: ``flexgage synth --microactuator chen9.2`` sat 42 s in one ``numpy.linalg.solve``
of its loop margins after SIGTERM). So the signal also wakes a watcher thread (through
:func:`signal.set_wakeup_fd`, written by the C-level handler at once); if the command has not
finished :data:`TERM_GRACE_S` seconds later, the watcher writes the reason to stderr and ends
the process with status 128 + signal number (``os._exit``: the results folder is committed
atomically, so what is left is at most a temporary folder, never a half-written result).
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
import os
import signal
import threading
import time
from collections.abc import Iterator

__all__ = ["Terminated", "TimeLimitExceeded", "check_time_limit", "guarded", "set_activity"]

#: seconds between SIGTERM/SIGHUP and the forced exit when the main thread does not get to
#: raise :class:`Terminated` (a long call into compiled code)
TERM_GRACE_S = 3.0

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
    stop_watch = _watch_termination(sigs)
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
        stop_watch()
        for s, h in old.items():
            signal.signal(s, h)


def _watch_termination(sigs: list[int]):
    """Start the watcher of :data:`TERM_GRACE_S` (module docstring) for the signals ``sigs``;
    return the function that stops it. Without :func:`signal.set_wakeup_fd` (another wakeup
    fd in use, e.g. an asyncio loop in the main thread): a no-op."""
    r, w = os.pipe()
    os.set_blocking(w, False)
    try:
        prev = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    except (ValueError, OSError):  # pragma: no cover - not the main thread / unsupported
        os.close(r), os.close(w)
        return lambda: None
    if prev != -1:  # someone else's wakeup fd: leave it alone
        signal.set_wakeup_fd(prev)
        os.close(r), os.close(w)
        return lambda: None
    done = threading.Event()
    wanted = {int(s) for s in sigs}

    def watch() -> None:
        while True:
            try:
                data = os.read(r, 64)
            except OSError:
                return
            if not data or done.is_set():
                return
            hit = [b for b in data if b in wanted]
            if hit and not done.wait(TERM_GRACE_S):
                name = signal.Signals(hit[0]).name
                os.write(2, f"flexgage: terminated by {name} (forced after {TERM_GRACE_S:g} s: "
                            f"a computation did not return)\n".encode())
                os._exit(128 + hit[0])

    t = threading.Thread(target=watch, name="flexgage-term-watch", daemon=True)
    t.start()

    def stop() -> None:
        done.set()
        signal.set_wakeup_fd(-1)
        os.close(w)  # the watcher's read returns b"" and it ends
        t.join(1.0)
        os.close(r)

    return stop
