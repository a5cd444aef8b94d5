"""Exception types of the application and the set of errors the CLI reports in one line.

A leaf module: importing it imports none of the libraries (``flexgage --help`` stays fast);
:func:`user_errors` imports their error modules when a command has failed.
"""

from __future__ import annotations

from typing import Any

__all__ = ["DesignError", "user_errors"]


class DesignError(ValueError):
    """Invalid design file or command-line input; the message names the key and what is allowed."""


def user_errors() -> tuple[type[BaseException], ...]:
    """Errors that end a command with a one-line message and exit status 2: bad input the
    libraries refuse (their error classes) and operating-system errors. Anything else is a
    bug and ends with a traceback."""
    from fem.errors import FemError
    from meshes.errors import MeshError
    from placement.errors import PlacementError
    from synthesis.errors import SynthesisError

    return (DesignError, MeshError, FemError, PlacementError, SynthesisError, OSError)


def __getattr__(name: str) -> Any:
    if name == "USER_ERRORS":  # the tuple, imported on first use
        return user_errors()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
