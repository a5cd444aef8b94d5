"""Largest eigenvalue of many small symmetric positive definite matrices ``P_b = D_b K D_b``
(``K`` (m, m) common, ``D_b = diag(d_b)``): the kernel of :func:`placement.observability.obs_min_eig`.

Two paths with the same accuracy, relative ``~ m eps`` in ``lambda_max`` (``||P|| = lambda_max``
for a positive definite ``P``, so the absolute error ``c m eps ||P||`` of any backward-stable
eigensolver is a relative one):

- :func:`top_eig_numpy` - numpy's batched ``eigvalsh`` (LAPACK ``syevd`` per matrix, all
  eigenvalues), the default when numba is absent;
- :func:`top_eig_compiled` - a numba kernel (optional dependency, the ``fast`` extra) that
  computes only the largest eigenvalue:

  1. scale ``P`` by its largest diagonal entry (no overflow in what follows);
  2. Householder tridiagonalization ``T = Q^T P Q`` (backward stable: ``T`` is exactly similar
     to ``P + E``, ``||E|| <= c m eps ||P||``; Golub & Van Loan, *Matrix Computations*,
     sec. 8.3), on groups of 128 matrices at once (SIMD across the group);
  3. Laguerre's iteration on ``p(x) = det(T - x I)`` from the Gershgorin upper bound: for a
     polynomial with real roots it decreases monotonically to the largest root, cubically
     near it (Wilkinson, *The Algebraic Eigenvalue Problem*, ch. 7); ``p``, ``p'``, ``p''`` by
     the three-term recurrence of the leading minors (steps 3 and 4 also on the 128 lanes at
     once, each lane frozen when it has converged: the same operations as one matrix alone);
  4. a certificate: the Sturm counts (negative pivots of ``T - x I = L D L^T``) at
     ``x (1 - tau)`` and ``x (1 + tau)``, ``tau = 1e-13``, must be below ``m`` and equal to
     ``m``, i.e. ``lambda_max(T)`` lies in that interval; otherwise bisection on the Sturm
     count takes over (it always converges).

Measured 2026-12-25 on the bundled suspension's 1,224,720 candidates (m = 16, one thread,
load 15 on 2 cores): the two paths agree to 2.4e-15 relative (max over all candidates);
``eigvalsh`` 12-15 us per matrix, the compiled kernel 2.6-3.3 us with 8 lanes unrolled to
scalar code; with the lane count given at run time (vectorized, 64 lanes) the whole
``obs_min_eig`` criterion went from 3.0-3.4 to 1.7-1.8 us per candidate, and with Laguerre and
the certificate on the lanes too (``_largest_lanes``) to 1.15-1.2 us (same values to the last
bit; one thread, load 8, 2026-12-25); with 128 lanes 0.95-0.97 us (load 4.3).  The first call of a process
imports numba and loads the cached machine code (0.75 s CPU); the very first call after an
install compiles it (~3 s CPU) into ``__pycache__`` (numba's ``cache=True``).

``top_eig`` uses the compiled kernel when numba is installed and numpy otherwise
(``FLEXGAGE_TOP_EIG=numpy`` forces numpy).
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["top_eig", "top_eig_numpy", "top_eig_compiled", "compiled_available"]

#: Relative half-width of the certificate interval of the compiled kernel.
TAU = 1e-13
ENV_VAR = "FLEXGAGE_TOP_EIG"


def top_eig_numpy(K: np.ndarray, d: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """``lambda_max(diag(d_b) K diag(d_b))`` for every row ``d_b`` of ``d`` (B, m); ``K`` (m, m)
    symmetric positive definite.  Returns (B,).  numpy ``eigvalsh`` in chunks of ``chunk``."""
    d = np.asarray(d, dtype=float)
    out = np.empty(d.shape[0])
    for s in range(0, d.shape[0], chunk):
        dc = d[s:s + chunk]
        out[s:s + chunk] = np.linalg.eigvalsh(K * dc[:, :, None] * dc[:, None, :])[:, -1]
    return out


def compiled_available() -> bool:
    """numba is importable (the compiled kernel can be used)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def top_eig_compiled(K: np.ndarray, d: np.ndarray) -> np.ndarray:
    """As :func:`top_eig_numpy`, by the compiled kernel (numba; compiled on first use and cached
    on disk: later processes load it)."""
    from ._top_eig_kernel import LANES, top_eig_kernel  # imports numba on first use only

    d = np.ascontiguousarray(d, dtype=float)
    out = np.empty(d.shape[0])
    top_eig_kernel(np.ascontiguousarray(K, dtype=float), d, TAU, out, LANES)
    out[~np.isfinite(d).all(axis=1)] = np.nan  # as eigvalsh: no number from a non-finite matrix
    return out


def top_eig(K: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``lambda_max(diag(d_b) K diag(d_b))`` (B,) for ``d`` (B, m): compiled when numba is there
    (unless ``$FLEXGAGE_TOP_EIG`` is ``numpy``), else numpy."""
    if os.environ.get(ENV_VAR, "").strip().lower() != "numpy" and compiled_available():
        return top_eig_compiled(K, d)
    return top_eig_numpy(K, d)
