"""Resource estimates before large allocations: refuse with the estimate and the limit.

A computation that would need more memory than the limit is refused *before* it allocates,
with one line that names what is large (candidates x angles, degrees of freedom, LMI size),
the estimate and the limit, instead of a ``MemoryError`` minutes later.

The limit is, in order: :func:`max_memory` (``--max-memory`` of the command line), the
environment variable ``FLEXGAGE_MAX_MEMORY`` (bytes, or with a K/M/G/T suffix; inherited by
study workers), else :data:`DEFAULT_FRACTION` of the machine's physical memory; never more
than 90 % of the process's ``RLIMIT_AS``/``RLIMIT_DATA`` soft limit when one is set.

>>> with max_memory(2**30):
...     require_memory(2**20, "a small table")
...     try:
...         require_memory(5 * 2**30, "placement: 2 surfaces x 3,000 elements x 180 angles")
...     except ResourceLimitError as exc:
...         print(exc)
placement: 2 surfaces x 3,000 elements x 180 angles needs about 5.0 GiB, more than the memory limit of 1.0 GiB (--max-memory)
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator

import numpy as np

from .errors import FemError

__all__ = [
    "DEFAULT_FRACTION",
    "MEMORY_ENV",
    "ResourceLimitError",
    "format_bytes",
    "lmi_bytes",
    "max_memory",
    "memory_limit",
    "modal_bytes",
    "parse_bytes",
    "require_lmi_memory",
    "require_memory",
]

#: Environment variable with the memory limit in bytes (``--max-memory`` sets it).
MEMORY_ENV = "FLEXGAGE_MAX_MEMORY"
#: Default limit as a fraction of the physical memory.
DEFAULT_FRACTION = 0.5

#: Bytes per degree of freedom of assembly + shift-invert factorization + Lanczos, measured
#: on the bundled suspension (peak RSS above the import baseline): 6.8 kB/DOF at 20,112 DOFs,
#: 7.1 kB/DOF at 73,740 DOFs (mesh_refinement = 2); 10 kB leaves a 40 % margin.
BYTES_PER_DOF = 10_000
#: Mode count assumed by the estimate when only a band limit is given.
DEFAULT_MODES_ESTIMATE = 30

_override: list[int] = []
_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


class ResourceLimitError(FemError):
    """A computation refused because its estimated memory exceeds the limit."""


def parse_bytes(text: str | float) -> int:
    """``"500M"``, ``"2G"``, ``"1.5e9"`` or a number -> bytes (K, M, G, T binary).

    >>> parse_bytes("2G"), parse_bytes("1536"), parse_bytes(1e6)
    (2147483648, 1536, 1000000)
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value, unit = float(text), ""
    else:
        m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([kKmMgGtT]?)(?:i?[bB])?\s*",
                         str(text))
        if not m:
            raise ValueError(f"{text!r} is not an amount of memory (e.g. 500M, 8G)")
        value, unit = float(m.group(1)), m.group(2).lower()
    n = value * _UNITS[unit]
    if not (n > 0 and n < 2**63):
        raise ValueError(f"{text!r}: the memory limit must be > 0")
    return int(n)


def format_bytes(n: float) -> str:
    """Bytes for people: ``format_bytes(5 * 2**30) == '5.0 GiB'``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    raise AssertionError  # pragma: no cover


def _physical() -> int | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return None


def _rlimit() -> int | None:
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return None
    soft = [resource.getrlimit(r)[0] for r in (resource.RLIMIT_AS, resource.RLIMIT_DATA)]
    soft = [s for s in soft if s not in (resource.RLIM_INFINITY, -1) and s > 0]
    return min(soft) if soft else None


def memory_limit() -> tuple[int, str]:
    """(limit in bytes, where it comes from) — see the module docstring."""
    if _override:
        limit, source = _override[-1], "--max-memory"
    elif os.environ.get(MEMORY_ENV):
        try:
            limit, source = parse_bytes(os.environ[MEMORY_ENV]), f"${MEMORY_ENV}"
        except ValueError as exc:
            raise ResourceLimitError(f"${MEMORY_ENV}: {exc}") from None
    else:
        phys = _physical() or 8 << 30
        limit = int(DEFAULT_FRACTION * phys)
        source = (f"{DEFAULT_FRACTION:.0%} of this machine's {format_bytes(phys)}; "
                  f"--max-memory to change it")
    rl = _rlimit()
    if rl is not None and 0.9 * rl < limit:
        limit, source = int(0.9 * rl), "90 % of the process's resource limit (ulimit -v)"
    return limit, source


@contextlib.contextmanager
def max_memory(nbytes: int | str) -> Iterator[None]:
    """Set the memory limit for the body (``--max-memory``)."""
    _override.append(parse_bytes(nbytes))
    try:
        yield
    finally:
        _override.pop()


def modal_bytes(n_dof: int, n_modes: int) -> float:
    """Estimated peak memory of a modal analysis, bytes: :data:`BYTES_PER_DOF` per DOF plus
    the mode shapes (reduced and expanded to 6 DOFs per node, a few copies)."""
    return float(n_dof) * (BYTES_PER_DOF + 4 * 8 * max(n_modes, 1))


def lmi_bytes(dims: list[int]) -> float:
    """Estimated peak memory of an interior-point solve of LMIs of sizes ``dims``, bytes.

    Each m x m PSD cone enters the KKT system of Clarabel as a dense block of its
    vectorized dimension d = m (m + 1) / 2 (d^2 doubles); three times that covers the
    factorization and the scaling matrices.
    """
    d = np.asarray(dims, dtype=float)
    return float(3.0 * 8.0 * np.sum((d * (d + 1) / 2) ** 2))


def require_lmi_memory(prob, what: str) -> None:
    """:func:`require_memory` for a cvxpy problem's PSD constraints (before ``solve``)."""
    import cvxpy as cp

    dims = [c.args[0].shape[0] for c in prob.constraints if isinstance(c, cp.constraints.PSD)]
    if dims:
        require_memory(lmi_bytes(dims),
                       f"{what}: {len(dims)} LMI(s) of sizes up to {max(dims)} x {max(dims)}",
                       "fewer modes (synth --modes) or a smaller period")


def require_memory(nbytes: float, what: str, hint: str = "") -> None:
    """Refuse ``what`` when its estimate ``nbytes`` exceeds :func:`memory_limit`.

    Parameters
    ----------
    nbytes : float
        Estimated peak memory of the computation, bytes.
    what : str
        What is large, with its sizes (e.g. ``"placement: 2 surfaces x 3,000 elements x
        180 angles x 8 modes"``).
    hint : str
        How to make it smaller (appended after ``"; "``).

    Raises
    ------
    ResourceLimitError
        One line: what, the estimate, the limit and its source, the hint.
    """
    limit, source = memory_limit()
    if nbytes > limit:
        msg = (f"{what} needs about {format_bytes(nbytes)}, more than the memory limit of "
               f"{format_bytes(limit)} ({source})")
        raise ResourceLimitError(msg + (f"; {hint}" if hint else ""))
