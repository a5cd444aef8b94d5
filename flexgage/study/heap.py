"""glibc's allocator inside a stage task: reuse freed memory for numpy's temporaries.

Dask's nanny starts every worker process with ``MALLOC_TRIM_THRESHOLD_=65536``
(``distributed.nanny.pre-spawn-environ``), to hand freed memory back to the operating
system at once. Setting any of glibc's malloc thresholds switches off its dynamic mmap
threshold, which otherwise rises to the size of the largest freed block (up to 32 MiB on
64-bit Linux). With the threshold fixed at its initial 128 kiB and the heap trimmed above
64 kiB, every temporary array of a vectorized expression is a fresh ``mmap`` (or a fresh
``brk``) whose pages the kernel zeroes on first touch, and is returned on ``free``.

Measured (2026-12-25, load 7-9; one placement task of the bundled suspension, exact LQG
cost on a 5 deg grid): 718 000 minor page faults and 4.0 s of CPU (2.1 s of it in the
kernel) in a Dask worker against 30 000 faults and 1.6 s with the variable unset -- the
process pool's and the driver's figures. The modes and synthesis stages lose the same way;
the mesh stage (gmsh, C++) does not.

:func:`array_heap` gives the task glibc's steady-state dynamic thresholds for its duration
(``M_MMAP_THRESHOLD`` 32 MiB, ``M_TRIM_THRESHOLD`` 64 MiB) and afterwards restores the
worker's own settings and trims the heap, so that the worker hands the memory back between
tasks as Dask intends. Elsewhere (a process-pool worker, the driver, another C library) it
does nothing. The ``LocalCluster`` a study starts does not set the variable at all
(:class:`flexgage.study.executors.DaskExecutor`); this is for the workers of a user's
cluster (``dask worker``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["array_heap", "fixed_trim_threshold"]

_M_TRIM_THRESHOLD = -1  # <malloc.h>
_M_MMAP_THRESHOLD = -3
_MMAP_STEADY = 32 * 1024 * 1024  # glibc's DEFAULT_MMAP_THRESHOLD_MAX on 64-bit
_TRIM_STEADY = 2 * _MMAP_STEADY  # what the dynamic rule sets: twice the mmap threshold
_MMAP_DEFAULT = 128 * 1024  # glibc's initial (and, once fixed, permanent) mmap threshold

_lock = threading.Lock()
_depth = 0  # tasks inside array_heap in this process (a worker with several threads)


def _glibc() -> ctypes.CDLL | None:
    """The C library if it is glibc (``mallopt``, ``malloc_trim``), else None."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
        libc.malloc_trim.argtypes = (ctypes.c_size_t,)
        return libc
    except (OSError, AttributeError):  # not glibc (musl, macOS, Windows)
        return None


@functools.cache
def _start_environ() -> dict[str, str]:
    """The environment this process was started with -- what glibc read at start-up --
    from ``/proc/self/environ`` (later changes of ``os.environ`` are not in it: a nanny
    writes its workers' variables into the environment of the process that starts them);
    ``os.environ`` where there is no ``/proc``."""
    try:
        raw = Path("/proc/self/environ").read_bytes()
    except OSError:
        return dict(os.environ)
    pairs = (item.split(b"=", 1) for item in raw.split(b"\0") if b"=" in item)
    return {k.decode(errors="replace"): v.decode(errors="replace") for k, v in pairs}


def _start_int(name: str) -> int | None:
    try:
        return int(_start_environ()[name])
    except (KeyError, ValueError):
        return None


def fixed_trim_threshold() -> int | None:
    """The ``MALLOC_TRIM_THRESHOLD_`` (bytes) this process was started with, else None."""
    return _start_int("MALLOC_TRIM_THRESHOLD_")


@contextmanager
def array_heap() -> Iterator[bool]:
    """Inside the block, glibc keeps freed blocks below 32 MiB for reuse (the thresholds its
    dynamic rule reaches on its own) when the process was started with a fixed
    ``MALLOC_TRIM_THRESHOLD_``; on leaving the last such block of the process, the
    worker's thresholds are restored and the heap trimmed (``malloc_trim(0)``).

    Yields True when it changed the allocator's settings. The results of a task do not
    depend on it (allocation placement only).
    """
    global _depth
    trim = fixed_trim_threshold()
    libc = _glibc() if trim is not None else None
    if libc is None:
        yield False
        return
    with _lock:
        if _depth == 0:
            libc.mallopt(_M_MMAP_THRESHOLD, _MMAP_STEADY)
            libc.mallopt(_M_TRIM_THRESHOLD, _TRIM_STEADY)
        _depth += 1
    try:
        yield True
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                mmap = _start_int("MALLOC_MMAP_THRESHOLD_")
                libc.mallopt(_M_MMAP_THRESHOLD, _MMAP_DEFAULT if mmap is None else mmap)
                libc.mallopt(_M_TRIM_THRESHOLD, trim)
                libc.malloc_trim(0)
