"""Exception types of the application and the set of errors the CLI reports in one line.

A leaf module: importing it imports none of the libraries (``flexgage --help`` stays fast);
:func:`user_errors` imports their error modules when a command has failed.
"""

from __future__ import annotations

from typing import Any

__all__ = ["DesignError", "user_errors"]


class DesignError(ValueError):
    """Invalid design file or command-line input; the message names the key and what is allowed."""


#: The libraries' error classes: (module, class name).
_LIBRARY_ERRORS = (("meshes.errors", "MeshError"), ("fem.errors", "FemError"),
                   ("placement.errors", "PlacementError"), ("synthesis.errors", "SynthesisError"))


def user_errors(loaded_only: bool = False) -> tuple[type[BaseException], ...]:
    """Errors that end a command with a one-line message and exit status 2: bad input the
    libraries refuse (their error classes) and operating-system errors. Anything else is a
    bug and ends with a traceback.

    ``loaded_only``: only the classes of the error modules already imported -- enough to
    classify an exception that *has been raised* (its class's module is loaded then), and it
    spares a refused input of ``flexgage place`` importing ``synthesis`` (python-control,
    ~2 s CPU) just to print its one line. Not for an ``except`` clause evaluated before the
    work that may raise."""
    import importlib
    import sys

    mods = [m for m, _ in _LIBRARY_ERRORS if not loaded_only or m in sys.modules]
    found = {m: importlib.import_module(m) for m in mods}
    return (DesignError, *(getattr(found[m], n) for m, n in _LIBRARY_ERRORS if m in found), OSError)


def __getattr__(name: str) -> Any:
    if name == "USER_ERRORS":  # the tuple, imported on first use
        return user_errors()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
