"""Progress on stderr without extra dependencies.

:class:`Progress` draws a one-line bar (``\\r``-updated on a terminal, a few plain lines
otherwise) for stages whose library reports progress through a ``callback(done, total)``,
and an elapsed-time ticker for opaque calls (an eigen solve) via :meth:`Progress.ticker`.
``quiet`` silences everything.

>>> import io
>>> s = io.StringIO()
>>> p = Progress("placement", stream=s, tty=False)
>>> for i in range(5): p.update(i + 1, 5)
>>> _ = p.done("3 candidates")
>>> print(s.getvalue().strip().splitlines()[-1])
placement: done (3 candidates)
"""

from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager
from typing import TextIO

from .limits import set_activity

__all__ = ["Progress"]

_WIDTH = 28


class Progress:
    """Progress of one stage."""

    def __init__(self, stage: str, stream: TextIO | None = None, quiet: bool = False,
                 tty: bool | None = None) -> None:
        self.stage = stage
        set_activity(stage)  # named by --timeout
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.tty = self.stream.isatty() if tty is None else tty
        self.t0 = time.perf_counter()
        self._last_pct = -1
        self._lock = threading.Lock()
        self._open_line = False

    def _write(self, text: str, newline: bool) -> None:
        if self.quiet:
            return
        with self._lock:
            if self.tty:
                self.stream.write("\r\033[K" + text + ("\n" if newline else ""))
                self._open_line = not newline
            elif newline:
                self.stream.write(text + "\n")
            self.stream.flush()

    def message(self, text: str) -> None:
        """A line of information under the stage name."""
        self._write(f"{self.stage}: {text}", True)

    def update(self, done: int, total: int, what: str = "") -> None:
        """Report ``done`` of ``total`` work items (a callback for the libraries)."""
        if total <= 0:
            return
        pct = int(100 * done / total)
        if pct == self._last_pct:
            return
        self._last_pct = pct
        fill = int(_WIDTH * done / total)
        bar = "#" * fill + "-" * (_WIDTH - fill)
        el = time.perf_counter() - self.t0
        line = f"{self.stage}: [{bar}] {pct:3d}% {what} {el:5.1f} s".rstrip()
        if self.tty:
            self._write(line, False)
        elif pct in (0, 100) or pct % 25 == 0:
            self._write(line, True)

    @contextmanager
    def ticker(self, what: str):
        """Show ``what`` with the elapsed time while the body runs (terminal only)."""
        if self.quiet or not self.tty:
            self.message(what + " ...")
            yield
            return
        stop = threading.Event()

        def run() -> None:
            t = time.perf_counter()
            while not stop.wait(0.25):
                self._write(f"{self.stage}: {what} ... {time.perf_counter() - t:5.1f} s", False)

        th = threading.Thread(target=run, daemon=True)
        th.start()
        try:
            yield
        finally:
            stop.set()
            th.join()

    def done(self, summary: str = "") -> float:
        """End the stage; returns the elapsed seconds."""
        el = time.perf_counter() - self.t0
        self._write(f"{self.stage}: done" + (f" ({summary})" if summary else ""), True)
        return el
