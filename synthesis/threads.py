"""BLAS thread count for the small dense kernels of the synthesis (threadpoolctl).

The Riccati, Schur, QZ and Lyapunov kernels of a servo design work on matrices of a few
hundred rows at most. On such sizes OpenBLAS's threads cost more than they bring — thread
start-up and spin-waiting dominate, and on a loaded machine the second thread is often not
scheduled at all: the same 111-state ``hinfsyn`` took 0.99 s with one thread and 23.6 s with
two (issue 14; ``benchmarks/synthesis.py --threads`` re-measures it). The entry points of
the synthesis (:func:`synthesis.hinfsyn`, :func:`synthesis.h2syn`, :func:`synthesis.lqg`,
:func:`synthesis.periodic.periodic_h2syn`, :func:`synthesis.hinfnorm`) therefore run inside
:func:`dense_threads`, which limits BLAS to :func:`blas_threads` threads for the duration of
the call and restores the caller's setting afterwards.

``FLEXGAGE_BLAS_THREADS`` (an integer) overrides the choice for every kernel.
"""

from __future__ import annotations

import functools
import os
import threading
from contextlib import contextmanager

__all__ = ["SMALL_DENSE", "blas_threads", "dense_threads", "small_dense_kernel"]

#: order below which one BLAS thread is fastest for the dense O(n^3) kernels here (measured
#: with benchmarks/synthesis.py --threads: one thread wins at every size up to 400 states on
#: the project's 2-core machine)
SMALL_DENSE = 1000

_state = threading.local()


def blas_threads(n: int) -> int | None:
    """Number of BLAS threads for a dense kernel of order ``n`` (``None``: leave BLAS alone)."""
    env = os.environ.get("FLEXGAGE_BLAS_THREADS", "").strip()
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            raise ValueError(f"FLEXGAGE_BLAS_THREADS = {env!r}: expected a positive integer") from None
    return 1 if n < SMALL_DENSE else None


@contextmanager
def dense_threads(n: int):
    """Limit BLAS to :func:`blas_threads` ``(n)`` threads inside the block (nested blocks
    inherit the outermost limit at no cost)."""
    k = blas_threads(n)
    if k is None or getattr(_state, "depth", 0):
        _state.depth = getattr(_state, "depth", 0) + 1
        try:
            yield
        finally:
            _state.depth -= 1
        return
    _state.depth = 1
    try:
        with _controller().limit(limits=k, user_api="blas"):
            yield
    finally:
        _state.depth = 0


@functools.lru_cache(maxsize=1)
def _controller():
    """One threadpoolctl controller (12 µs per limit instead of 1.7 ms for a fresh
    ``threadpool_limits``), created after NumPy's and SciPy's BLAS are loaded."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def small_dense_kernel(size):
    """Decorator: run the function inside :func:`dense_threads` of ``size(*args, **kw)``
    (the order of its dense matrices, e.g. the plant's number of states)."""

    def deco(fn):
        @functools.wraps(fn)
        def wrapper(*args, **kw):
            try:
                n = int(size(*args, **kw))
            except Exception:  # noqa: BLE001 - a malformed argument is the function's to report
                n = 0
            with dense_threads(n):
                return fn(*args, **kw)

        return wrapper

    return deco
