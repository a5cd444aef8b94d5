"""The Sturm-sequence check of the modal solver (:func:`fem.modal.solve_modes`): how many
eigenvalues of ``K phi = lambda M phi`` lie below a point ``s``.

Sylvester's law of inertia: for ``K - s M = L D L^T`` (``L`` nonsingular, ``D`` block diagonal)
the number of negative eigenvalues of ``D`` equals the number of eigenvalues of the pencil
below ``s`` (``M`` positive semi-definite; massless DOFs have infinite eigenvalues and are not
counted).  The sparse count factors by :func:`fem.factor.factor_inertia`; small models use a
dense Bunch-Kaufman ``L D L^T`` (:func:`scipy.linalg.ldl`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .errors import FemError
from .factor import Backend, Factor, factor_inertia, resolve_backend

__all__ = ["DENSE_STURM_BELOW", "EarlyCount", "SturmCheck", "check_sturm", "sturm_count"]

#: Sturm counts of models with at most this many DOFs use a dense L D L^T.
DENSE_STURM_BELOW = 400


@dataclass
class SturmCheck:
    """Result of the Sturm-sequence (inertia) check.

    Attributes
    ----------
    point : float
        The shift ``s`` (rad^2/s^2) at which ``K - s M`` was factored.
    count : int
        Number of eigenvalues below ``s`` (negative pivots of the ``L D L^T`` factors).
    found : int
        Number of computed eigenvalues below ``s``.
    method : str
        The count's factorization (:mod:`fem.factor`): ``"superlu"`` (symmetric-mode LU, no
        pivoting), ``"cholmod"`` (simplicial ``L D L^T``, no pivoting), ``"pardiso"``
        (supernodal Bunch-Kaufman ``L D L^T``) or ``"dense-ldl"``.
    """

    point: float
    count: int
    found: int
    method: str

    @property
    def passed(self) -> bool:
        return self.count == self.found

    def as_dict(self) -> dict:
        return {
            "point_hz": float(np.sqrt(max(self.point, 0.0)) / (2 * np.pi)),
            "count": int(self.count),
            "found": int(self.found),
            "passed": bool(self.passed),
            "method": self.method,
        }


def sturm_count(K, M, s: float, order: np.ndarray | None = None, backend: str | Backend | None = None,
                like: Factor | None = None) -> tuple[int, str]:
    """Number of eigenvalues of ``K phi = lambda M phi`` below ``s`` (rad^2/s^2).

    Sylvester's law of inertia: for ``K - s M = L D L^T`` the number of negative entries of
    ``D`` equals the number of eigenvalues below ``s`` (M positive semi-definite; massless
    DOFs have infinite eigenvalues and are not counted). The sparse path factors without
    pivoting (:func:`fem.factor.factor_inertia`: SuperLU in symmetric mode, ``U = D L^T``,
    or CHOLMOD's simplicial ``L D L^T``); if the factorization pivoted or met a zero pivot,
    ``s`` is nudged (up to three times by 1e-9 relative).

    Parameters
    ----------
    K, M : (n, n) sparse
    s : float
        The point, rad^2/s^2.
    order : (n,) int, optional
        SuperLU's fill-reducing ordering (computed when None).
    backend : str or Backend, optional
        ``"auto"`` (default), ``"superlu"``, ``"cholmod"``, ``"pardiso"`` or ``"PD+INERTIA"``
        (:func:`fem.factor.resolve_backend`); the count uses its inertia part.
    like : Factor, optional
        A factor of ``K - sigma M`` whose ordering is reused (CHOLMOD).

    Returns
    -------
    count : int
    method : str
        ``"superlu"``, ``"cholmod"``, ``"pardiso"`` or ``"dense-ldl"``.
    """
    K = sp.csc_matrix(K, dtype=float)
    M = sp.csc_matrix(M, dtype=float)
    n = K.shape[0]
    if n <= DENSE_STURM_BELOW:
        return _dense_inertia((K - s * M).toarray()), "dense-ldl"
    backend = resolve_backend(backend)
    for attempt in range(4):
        shift = s * (1.0 + 1e-9 * attempt)
        try:
            f = factor_inertia((K - shift * M).tocsc(), order, backend, like)
        except FemError:
            continue
        if f.negative_pivots is not None:
            return f.negative_pivots, backend.inertia
    raise FemError(
        f"Sturm check: could not factor K - s M without pivoting at s = {s:.6g}; "
        "rerun with check=False or another f_max"
    )


def _dense_inertia(A: np.ndarray) -> int:
    lu, d, perm = sla.ldl(A, lower=True, hermitian=True)
    # d is block diagonal with 1x1 and 2x2 blocks; its eigenvalues have the inertia of A
    n = d.shape[0]
    neg, i = 0, 0
    while i < n:
        if i + 1 < n and d[i + 1, i] != 0.0:
            neg += int(np.count_nonzero(np.linalg.eigvalsh(d[i:i + 2, i:i + 2]) < 0))
            i += 2
        else:
            neg += int(d[i, i] < 0)
            i += 1
    return neg


def check_sturm(K, M, eigenvalues: np.ndarray, next_eigenvalue: float | None = None,
                order: np.ndarray | None = None, backend: str | Backend | None = None,
                like: Factor | None = None) -> SturmCheck:
    """Check that ``eigenvalues`` (ascending) are *all* the eigenvalues up to the highest one.

    The count point is midway between the highest eigenvalue and ``next_eigenvalue`` (the
    next computed one) when given, else 1e-6 (relative) above the highest one. ``order``,
    ``backend`` and ``like`` as in :func:`sturm_count`.
    """
    lam = np.sort(np.asarray(eigenvalues, dtype=float))
    top = lam[-1]
    tiny = 1e-6 * max(abs(top), 1e-300)
    if next_eigenvalue is not None and next_eigenvalue - top > 2 * tiny:
        s = 0.5 * (top + next_eigenvalue)
    else:
        s = top + tiny
    count, method = sturm_count(K, M, s, order, backend, like)
    return SturmCheck(point=float(s), count=count, found=int(np.count_nonzero(lam < s)),
                      method=method)


class EarlyCount:
    """The Sturm count on a second thread while the Lanczos vectors converge.

    :func:`fem.modal.solve_modes` calls :meth:`prepare` after the shift-invert factorization
    (with PARDISO: its symbolic analysis of ``K - s M``, :class:`fem.factor.PardisoPencil`,
    on the second thread, which is idle then) and passes :meth:`start` to
    :func:`fem.lanczos.block_lanczos` (``on_values``): once every Ritz residual is below
    ``values_tol`` the count point (midway in the gap after the requested modes) is taken from
    the Ritz values before the vectors have converged, and the count's factorization (which releases the GIL) runs beside the last
    Lanczos steps.  :meth:`take` then uses the count only if the point lies in the final
    eigenvalues' gap (with the ``gap_tol`` margin) at the same cut index; otherwise the caller
    counts again.

    Parameters
    ----------
    K, M : (n, n) sparse
        The pencil.
    order, backend : as in :func:`sturm_count`.
    cut : callable
        ``cut(lam)`` -> the index ``j`` of the first eigenvalue above the gap after the
        requested modes (None: no gap).
    gap_tol : float
        Relative margin of the point to the final eigenvalues.
    timings : dict
        ``timings["sturm_thread"]`` receives the count's own time (s), ``timings["sturm_prepare"]``
        the analysis' (s).
    """

    def __init__(self, K, M, order: np.ndarray | None, backend: Backend, cut, gap_tol: float,
                 timings: dict):
        self.K, self.M, self.order, self.backend = K, M, order, backend
        self.cut, self.gap_tol, self.timings = cut, gap_tol, timings
        self._spec: dict = {}
        self._pool = None
        self._pencil = None  # future of the PardisoPencil
        self._prepared = False
        self.like: Factor | None = None  # the shift-invert factor whose ordering is reused

    def _perm(self) -> np.ndarray | None:
        like = self.like
        if self.backend.pd == "cholmod" and like is not None:
            return like.order()  # read here, not on the thread while the solves use the factor
        return None

    def _executor(self):
        from concurrent.futures import ThreadPoolExecutor

        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1)
        return self._pool

    def prepare(self) -> None:
        """Start PARDISO's symbolic analysis of ``K - s M`` on the second thread (once; other
        inertia backends: nothing)."""
        if self._prepared or self.backend.inertia != "pardiso":
            return
        import time

        from .factor import PardisoPencil

        self._prepared = True
        perm = self._perm()

        def analyse():
            t = time.perf_counter()
            out = PardisoPencil(self.K, self.M, perm)
            self.timings["sturm_prepare"] = time.perf_counter() - t
            return out

        self._pencil = self._executor().submit(analyse)

    def _take_pencil(self):
        """The prepared pencil (waits for its analysis), or None; it is handed out once."""
        fut, self._pencil = self._pencil, None
        if fut is None:
            return None
        try:
            return fut.result()
        except FemError:
            return None

    def start(self, lam_est: np.ndarray) -> None:
        """Start the count at the gap of the Ritz values ``lam_est`` (k,), rad^2/s^2."""
        import time

        j = self.cut(lam_est)
        if j is None:
            return
        s = float(0.5 * (lam_est[j - 1] + lam_est[j]))
        like = self.like
        self._perm()  # CHOLMOD's ordering read in this thread

        def count():
            t = time.perf_counter()
            out = None
            pencil = self._take_pencil()
            if pencil is not None:
                try:  # as sturm_count: a perturbed pivot nudges s by 1e-9 (relative)
                    for attempt in range(4):
                        neg = pencil.negative_pivots(s * (1.0 + 1e-9 * attempt))
                        if neg is not None:
                            out = (neg, "pardiso")
                            break
                except FemError:
                    pass
                finally:
                    pencil.free()
            if out is None:
                out = sturm_count(self.K, self.M, s, self.order, self.backend, like)
            self.timings["sturm_thread"] = time.perf_counter() - t
            return out

        pool = self._executor()
        self._spec.update(point=s, j=j, future=pool.submit(count))
        pool.shutdown(wait=False)
        self._pool = None

    def _release(self) -> None:
        """Free a prepared pencil that no count used."""
        pencil = self._take_pencil()
        if pencil is not None:
            pencil.free()
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    def take(self, lam: np.ndarray | None, j: int | None) -> SturmCheck | None:
        """The started count as a :class:`SturmCheck` for the final eigenvalues ``lam``
        (ascending) cut at ``j``, or None (none started, failed, or its point not in the
        final gap).  Waits for a running count; a second call returns None."""
        spec = self._spec
        fut, s = spec.pop("future", None), spec.get("point")
        if fut is None:
            self._release()
            return None
        try:
            count, method = fut.result()
        except FemError:
            return None
        tol = self.gap_tol * abs(s)
        if j is None or lam is None or j != spec["j"] or not (lam[j - 1] < s - tol and s + tol < lam[j]):
            return None
        return SturmCheck(point=s, count=count, found=int(np.count_nonzero(lam < s)), method=method)
