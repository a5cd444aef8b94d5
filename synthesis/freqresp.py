"""Frequency responses of state-space systems through one Schur form per system.

``H(s) = C (sI - A)^-1 B + D`` at ``F`` points costs ``O(F n^3)`` by a dense solve per point
(the batched LU of ``numpy.linalg.solve``, which also streams ``F`` complex ``n x n``
matrices, 16 F n^2 bytes, through memory). Here ``A`` is diagonally balanced
(:func:`scipy.linalg.matrix_balance`, LAPACK ``gebal`` scaling, no permutation) and reduced
once to complex Schur form ``A_b = Z T Z^*`` (``T`` upper triangular), after which every point
is one triangular back-substitution,

    ``(sI - T) y = Z^* B_b``,  ``H(s) = C_b Z y + D``,

``O(n^2)`` per point and right-hand side (Laub 1981, "Efficient multivariable frequency
response computations", IEEE TAC 26(2), which uses the Hessenberg form; the triangular form
needs no per-point elimination, so the only per-point storage is ``y``). The points are
processed in chunks whose ``y`` and reciprocal shifts (each ``n x chunk x m`` complex) stay
within :data:`CHUNK_BYTES` each: together the 512 KiB L2 cache of one core of the reference
machine (measured 2026-12-25, 48-state loop, 4000 points, one thread, load ~4: 5.4–5.8 ms a
grid at 256 KiB, 7.7 ms at 128 KiB, 12 ms at 64 KiB, 6.9 ms at 512 KiB, 9.0 ms at 1 MiB; two
pinned copies at once 6–11 ms at 256 KiB, 7–7.5 ms at 192 KiB).

Threads: :meth:`Response.at` and :meth:`Response.exact` run under one BLAS thread
(:func:`synthesis.threads.small_dense_kernel`): their matrix-vector products are small, and
with two OpenBLAS threads on a loaded machine the default run's synthesis stage took 1.8 s
of CPU instead of 0.5 s (measured 2026-12-25, load ~8).

Accuracy. The Schur form is backward stable for the balanced ``A`` (error ``~ eps ||A_b||``);
on a plant or a controller of the default design (23-25 states, SI units) this route agrees
with per-point LU solves and with 40-digit arithmetic (mpmath) to ``<= 1e-11`` relative at
every point of a 4000-point grid (measured 2026-12-25). On a *closed* or *broken loop* of the
two (46-48 states, ``|L|`` over 1e-1 ... 1e8) its error reached ``2.5e-7`` of ``|L|`` near the
Nyquist frequency while the LU solves stayed exact to ``1e-13``: loops are therefore
evaluated from the responses of their parts (:func:`synthesis.margins.loop_margins`), and
:meth:`Response.exact` (the per-point LU of the unbalanced system) is there for callers that
confirm a figure at the points it depends on.

Examples
--------
>>> import numpy as np
>>> r = Response([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
>>> np.round(np.abs(r.at(np.array([0.0, 1.0]))[:, 0, 0]), 4).tolist()
[1.0, 0.7071]
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .threads import small_dense_kernel

__all__ = ["Response", "freqresp", "CHUNK_BYTES", "FEW_POINTS"]

#: Fewer points than this are solved by LU (:meth:`Response.exact`).
FEW_POINTS = 8

#: Bytes of the per-chunk solution ``y`` (complex ``n x chunk x m``; the reciprocal shifts
#: ``1 / (s - t_kk)`` take as much again): the points are processed in chunks this size,
#: which stay in the L2 cache through the ``n`` steps of the back-substitution.
CHUNK_BYTES = 256 * 1024


class Response:
    """The frequency response of ``(A, B, C, D)`` (sample time ``dt``; 0: continuous).

    Parameters
    ----------
    A, B, C, D : array_like, (n, n), (n, m), (p, n), (p, m), real
    dt : float
        Sample time, s; the points of :meth:`at` are then ``z = exp(j w dt)``.

    The balanced Schur form is computed once, here (``O(n^3)``).
    """

    def __init__(self, A, B, C, D, dt: float = 0.0):
        A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C, D))
        self.A, self.B, self.C, self.D = A, B, C, D
        self.dt = float(dt or 0.0)
        self.n, self.m, self.p = A.shape[0], D.shape[1], D.shape[0]
        if self.n:
            Ab, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
            T, Z = scipy.linalg.schur(Ab, output="complex")
            self._T, self._d = T, np.diag(T).copy()
            self._Bt = Z.conj().T @ (B / sc[:, None])  # (n, m)
            self._Ct = (C * sc[None, :]) @ Z  # (p, n)

    @classmethod
    def of(cls, sys) -> "Response":
        """The response of a ``control.StateSpace``."""
        return cls(sys.A, sys.B, sys.C, sys.D, float(sys.dt or 0.0))

    def points(self, w) -> np.ndarray:
        """``j w`` (continuous) or ``exp(j w dt)`` (discrete) for ``w`` in rad/s: (F,) complex."""
        w = np.asarray(w, float).reshape(-1)
        return np.exp(1j * w * self.dt) if self.dt else 1j * w

    @small_dense_kernel(lambda self, *a, **k: self.n)
    def at(self, w) -> np.ndarray:
        """(F, p, m) complex: ``H`` at the frequencies ``w`` (rad/s, (F,)); fewer than
        :data:`FEW_POINTS` points by :meth:`exact` (a Python step per state costs more than an
        LU solve there)."""
        w = np.asarray(w, float).reshape(-1)
        if w.size < FEW_POINTS:
            return self.exact(w)
        return self.at_points(self.points(w))

    def at_points(self, s) -> np.ndarray:
        """(F, p, m) complex: ``H(s)`` at the complex points ``s`` ((F,)); a point equal to
        an eigenvalue of the Schur form raises ``numpy.linalg.LinAlgError`` (as a singular
        LU solve does)."""
        s = np.asarray(s, complex).reshape(-1)
        F, n, m, p = s.size, self.n, self.m, self.p
        out = np.empty((F, p, m), complex)
        out[:] = self.D[None]
        if n == 0 or F == 0:
            return out
        T, d, Bt, Ct = self._T, self._d, self._Bt, self._Ct
        chunk = max(16, CHUNK_BYTES // (16 * n * m))
        for a in range(0, F, chunk):
            sb = s[a:a + chunk]
            f = sb.size
            # y[k] holds state k at every point and column (point-major, column-minor); it
            # starts as Z* B and is overwritten in place by the back-substitution
            y = np.tile(Bt, (1, f))  # (n, f m)
            den = sb[None, :] - d[:, None]
            if not np.all(den):  # a point on an eigenvalue of A: singular, as LU would say
                raise np.linalg.LinAlgError("frequency response at an eigenvalue of A")
            inv = np.repeat(1.0 / den, m, axis=1)  # (n, f m)
            y[n - 1] *= inv[n - 1]
            for k in range(n - 2, -1, -1):
                y[k] += T[k, k + 1:] @ y[k + 1:]
                y[k] *= inv[k]
            out[a:a + f] += (Ct @ y).reshape(p, f, m).transpose(1, 0, 2)
        return out

    @small_dense_kernel(lambda self, *a, **k: self.n)
    def exact(self, w) -> np.ndarray:
        """(F, p, m) complex: ``H`` at ``w`` (rad/s) by an LU solve of ``(sI - A) x = B`` per
        point on the system as given (``O(n^3)`` a point: for confirming a few points)."""
        s = self.points(w)
        if self.n == 0:
            return np.broadcast_to(self.D, (s.size, self.p, self.m)).astype(complex)
        M = s[:, None, None] * np.eye(self.n)[None] - self.A[None]
        X = np.linalg.solve(M, np.broadcast_to(self.B, (s.size,) + self.B.shape))
        return self.C[None] @ X + self.D[None]


def freqresp(sys, w) -> np.ndarray:
    """(F, p, m) complex frequency response of a ``control.StateSpace`` at ``w`` rad/s
    (``z = exp(j w dt)`` for a discrete ``sys``) through :class:`Response`."""
    return Response.of(sys).at(w)
