"""Exception types of the ``fem`` package."""

from __future__ import annotations


class FemError(ValueError):
    """An invalid structural model or analysis request.

    The message names the offending input (region, node or element id, key).
    """


class ModalDataError(FemError):
    """A ``ModalData`` file or value that does not meet the contract of docs/architecture.md."""
