"""Range-checked command-line values: every option is checked like a design-file key.

``type=`` functions for :mod:`argparse` that refuse what the computation cannot honour
(negative counts and weights, zero samples, NaN) with the allowed range, so that
``flexgage synth --modes -1`` ends with ``argument --modes: -1: must be an integer >= 1``
instead of running and reporting a controller.

>>> count = integer(1)
>>> count("3")
3
>>> count("-1")
Traceback (most recent call last):
...
argparse.ArgumentTypeError: -1: must be an integer >= 1
>>> real(0, open_low=True)("nan")
Traceback (most recent call last):
...
argparse.ArgumentTypeError: nan: must be a finite number > 0
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["integer", "memory", "real", "seconds"]


def _range(low, high, open_low: bool, open_high: bool) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if open_low else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if open_high else '<='} {high:g}")
    return " and ".join(parts)


def integer(low: int | None = None, high: int | None = None) -> Callable[[str], int]:
    """An integer in ``[low, high]`` (either bound optional)."""

    def conv(text: str) -> int:
        try:
            v = int(str(text).strip())
        except ValueError:
            v = None
        if v is None or (low is not None and v < low) or (high is not None and v > high):
            rng = _range(low, high, False, False)
            raise argparse.ArgumentTypeError(f"{text}: must be an integer" + (f" {rng}" if rng else ""))
        return v

    conv.__name__ = "integer"
    return conv


def real(low: float | None = None, high: float | None = None, *, open_low: bool = False,
         open_high: bool = False) -> Callable[[str], float]:
    """A finite float in the range (``open_low``: ``> low`` instead of ``>= low``)."""

    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        ok = math.isfinite(v)
        if ok and low is not None:
            ok = v > low if open_low else v >= low
        if ok and high is not None:
            ok = v < high if open_high else v <= high
        if not ok:
            rng = _range(low, high, open_low, open_high)
            raise argparse.ArgumentTypeError(f"{text}: must be a finite number" + (f" {rng}" if rng else ""))
        return v

    conv.__name__ = "real"
    return conv


def seconds(text: str) -> float:
    """A time limit in seconds (> 0), for ``--timeout``."""
    return real(0, open_low=True)(text)


def memory(text: str) -> int:
    """An amount of memory (``500M``, ``8G``, bytes), for ``--max-memory``."""
    from fem.resources import parse_bytes

    try:
        return parse_bytes(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
