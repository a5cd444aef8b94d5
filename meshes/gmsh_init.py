"""Start gmsh without losing the process's signal handlers.

gmsh's C++ start-up installs its own handlers (SIGTERM among them terminates the process at
once), so a ``kill`` during or after meshing would skip the cleanup of the atomic writers.
:func:`initialize` starts gmsh and puts the Python-level handlers back.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

__all__ = ["initialize"]

_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


def initialize(gmsh: Any) -> None:
    """``gmsh.initialize(readConfigFiles=False)`` keeping SIGINT/SIGTERM/SIGHUP handlers.

    Off the main thread (a Dask worker runs its tasks on threads) gmsh is started without
    its SIGINT handler (``interruptible=False``): Python allows ``signal.signal`` only on the
    main thread, and gmsh's ``initialize`` raised "signal only works in main thread" there.
    """
    main = threading.current_thread() is threading.main_thread()
    saved = {s: signal.getsignal(s) for s in _SIGNALS} if main else {}
    gmsh.initialize(readConfigFiles=False, interruptible=main)
    for s, handler in saved.items():
        if handler is not None:
            signal.signal(s, handler)  # re-installs Python's C-level trampoline
