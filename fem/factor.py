"""Sparse symmetric factorizations of ``K - s M`` for the modal solver (:mod:`fem.modal`).

Two jobs:

- **shift-invert solves** with ``A = K - sigma M`` (``sigma < 0``: positive definite),
  :func:`factor_pd`;
- **inertia** of ``A = K - s M`` (Sylvester's law of inertia: for ``A = L D L^T`` the number
  of negative entries of ``D`` is the number of eigenvalues of ``K phi = lambda M phi``
  below ``s``), :func:`factor_inertia`.

Backends (``backend=`` or the environment variable ``FLEXGAGE_SPARSE_BACKEND``), written
``PD[+INERTIA]`` - the factorization of the shift-invert solves, then the one of the count:

``"superlu"``
    scipy's SuperLU, always available: symmetric mode without pivoting
    (``diag_pivot_thresh=0``) in a minimum-degree ordering of the node (supervariable)
    graph, so ``U = D L^T`` and sign(diag U) = sign(D). If SuperLU had to interchange rows
    the inertia is not trusted (:attr:`Factor.negative_pivots` is None).
``"cholmod"``
    CHOLMOD through scikit-sparse (optional; built against SuiteSparse): supernodal
    ``L L^T`` in an AMD ordering, nested dissection from :data:`NESTED_DISSECTION_FROM`
    DOFs on (shift-invert), simplicial ``L D L^T`` without pivoting in the same ordering
    (inertia).
``"pardiso"`` (inertia only)
    MKL PARDISO through pypardiso (optional): supernodal symmetric-indefinite ``L D L^T``
    (Bunch-Kaufman pivoting inside supernodes, symmetric scaling and matching - congruences,
    so the inertia is that of ``A``); the count is PARDISO's own (``iparm(23)``), refused
    when it perturbed a pivot (``iparm(14) > 0``).
``"auto"`` (default)
    The fastest installed: shift-invert by CHOLMOD, else SuperLU; the count by PARDISO,
    else SuperLU (in CHOLMOD's ordering when CHOLMOD is there: less fill than SuperLU's).
    A single name other than ``auto`` means that backend for both jobs (``"pardiso"``:
    SuperLU for the solves).

Measured on a folded 50k-DOF channel, 20 modes (CPU s, load ~11, one thread, CHOLMOD on the
reference BLAS): SuperLU factor 1.3 / count 1.3; CHOLMOD factor 0.44, simplicial count 2.5;
SuperLU count in CHOLMOD's ordering 0.95; PARDISO count 0.61.  On the 99k-DOF channel
(2026-12-25, load 7-9, CHOLMOD on OpenBLAS): CHOLMOD AMD analysis 0.10 + factor 0.76-0.8, an
8-column solve 65 ms; PARDISO count in CHOLMOD's ordering 0.16 + 0.59 (its own METIS: 0.76 +
0.56) (``benchmarks/modal_folded.py``).
All give the same eigenvalues to round-off and the same counts
(``tests/fem/test_fem_factor.py`` checks them against a dense count).
"""

from __future__ import annotations

import ctypes
import glob
import os
import site
import sys
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import FemError

__all__ = ["BACKENDS", "Backend", "Factor", "PardisoPencil", "available_backends", "factor_inertia",
           "factor_pd", "resolve_backend", "supervariable_order"]

#: Known backends.
BACKENDS = ("superlu", "cholmod", "pardiso")
PD_BACKENDS = ("cholmod", "superlu")  # fastest first
INERTIA_BACKENDS = ("pardiso", "superlu", "cholmod")  # fastest first
ENV_VAR = "FLEXGAGE_SPARSE_BACKEND"
_INSTALL = {"cholmod": "pip install scikit-sparse (built against SuiteSparse)",
            "pardiso": "pip install pypardiso (MKL)"}


def _cholmod():
    try:
        from sksparse import cholmod
    except ImportError:
        return None
    return cholmod


def _pardiso():
    if "PYPARDISO_MKL_RT" not in os.environ:
        # pypardiso looks for MKL's runtime with a recursive glob of sys.prefix/lib* (every
        # site-packages file) at import and again for every solver: 2-3 s CPU each here.  The
        # mkl wheel puts it in <prefix>/lib: point pypardiso at it.
        for base in (sys.prefix, site.USER_BASE or ""):
            hits = sorted(glob.glob(os.path.join(base, "lib", "libmkl_rt.so*")), key=len)
            if hits:
                os.environ["PYPARDISO_MKL_RT"] = hits[0]
                break
    try:
        import pypardiso
    except (ImportError, OSError):  # OSError: the MKL runtime did not load
        return None
    return pypardiso


def available_backends() -> tuple[str, ...]:
    """Backends usable in this environment (``"superlu"`` always)."""
    found = {"superlu": True, "cholmod": _cholmod() is not None, "pardiso": _pardiso() is not None}
    return tuple(b for b in BACKENDS if found[b])


class Backend(NamedTuple):
    """The factorizations of one solve: ``pd`` for the shift-invert solves, ``inertia`` for
    the Sturm count."""

    pd: str
    inertia: str

    def __str__(self) -> str:
        return self.pd if self.pd == self.inertia else f"{self.pd}+{self.inertia}"


def resolve_backend(backend: str | Backend | None = None) -> Backend:
    """The factorizations to use: ``backend``, else ``$FLEXGAGE_SPARSE_BACKEND``, else auto.

    Parameters
    ----------
    backend : str or Backend, optional
        ``"auto"``, a name of :data:`BACKENDS` (that backend for both jobs; ``"pardiso"``
        counts only, SuperLU solves), or ``"PD+INERTIA"`` (e.g. ``"cholmod+pardiso"``).

    Raises
    ------
    FemError
        Unknown name, or a backend that is not installed.
    """
    if isinstance(backend, Backend):
        return backend
    name = (backend or os.environ.get(ENV_VAR) or "auto").strip().lower()
    src = f"{ENV_VAR}={name!r}" if backend is None else f"backend={name!r}"
    avail = available_backends()
    if name == "auto":
        return Backend(next(b for b in PD_BACKENDS if b in avail),
                       next(b for b in INERTIA_BACKENDS if b in avail))
    pd, _, inertia = name.partition("+")
    if not inertia:
        pd, inertia = ("superlu", pd) if pd == "pardiso" else (pd, pd)
    if pd not in PD_BACKENDS or inertia not in INERTIA_BACKENDS:
        raise FemError(f"solve_modes: unknown sparse backend {src}; choose auto, superlu, cholmod, "
                       "pardiso or PD+INERTIA (PD: superlu, cholmod; INERTIA: superlu, cholmod, pardiso)")
    for b in (pd, inertia):
        if b not in avail:
            raise FemError(f"solve_modes: sparse backend {b!r} ({src}) is not installed ({_INSTALL[b]})")
    return Backend(pd, inertia)


def supervariable_order(A: sp.csc_matrix, groups: np.ndarray | None = None) -> np.ndarray:
    """Fill-reducing symmetric ordering of ``A`` (n, n), as a permutation (n,) int.

    DOFs are merged into supervariables - ``groups`` (e.g. the node of every DOF) when
    given, else DOFs with identical sparsity pattern - and SuperLU's minimum-degree ordering
    of ``A + A^T`` is computed on the much smaller quotient graph and expanded (DOFs of one
    group stay together), which orders faster and gives less fill than the same ordering
    applied DOF by DOF.
    """
    n = A.shape[0]
    P = A.copy()
    P.data = np.ones_like(P.data)
    P = (P + P.T + sp.identity(n, format="csc")).tocsc()
    P.data[:] = 1.0
    if groups is None:
        rng = np.random.default_rng(12345)
        h = P.T @ rng.random((n, 2))  # pattern hash of every column
        key = np.round(h * 1e6).astype(np.int64)
        nnz = np.diff(P.indptr)
        _, groups = np.unique(np.column_stack([key, nnz]), axis=0, return_inverse=True)
    else:
        groups = np.asarray(groups).reshape(-1)
        if groups.size != n:
            raise FemError(f"solve_modes: dof_groups has {groups.size} entries for {n} DOFs")
        _, groups = np.unique(groups, return_inverse=True)
    groups = groups.reshape(-1)
    g = int(groups.max()) + 1
    if g == n:
        Q = P
    else:
        R = sp.csc_matrix((np.ones(n), (groups, np.arange(n))), shape=(g, n))
        Q = (R @ P @ R.T).tocsc()
        Q.data[:] = 1.0
    # diagonal dominance makes the LU of the pattern matrix pivot-free; only perm_c is used
    deg = np.asarray(Q.sum(axis=0)).ravel()
    Qn = (-Q + sp.diags(2.0 * deg + 1.0)).tocsc()
    lu = spla.splu(Qn, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options=dict(SymmetricMode=True))
    order_g = np.argsort(lu.perm_c)  # supervariables in elimination order
    if g == n:
        return order_g
    rank = np.empty(g, dtype=np.int64)
    rank[order_g] = np.arange(g)
    return np.lexsort((np.arange(n), rank[groups]))


class Factor:
    """A factorization of a symmetric ``A`` (n, n): ``solve`` and the inertia count.

    Attributes
    ----------
    backend : str
        ``"superlu"`` or ``"cholmod"``.
    negative_pivots : int or None
        Number of negative entries of ``D`` in ``A = L D L^T`` (None when the factorization
        pivoted, so that the count is not the inertia; a Cholesky factor has 0).
    """

    backend = "superlu"
    negative_pivots: int | None = None

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``A^-1 b`` for ``b`` of shape (n,) or (n, k)."""
        raise NotImplementedError


class _SuperLU(Factor):
    backend = "superlu"

    def __init__(self, A: sp.csc_matrix, order: np.ndarray):
        self.order = order
        Ap = A[order][:, order].tocsc()
        try:
            self.lu = spla.splu(Ap, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                                options=dict(SymmetricMode=True))
        except RuntimeError as exc:  # exactly singular
            raise FemError(f"solve_modes: shifted stiffness matrix is singular ({exc})") from None
        if np.array_equal(self.lu.perm_r, self.lu.perm_c):  # no row interchanges: U = D L^T
            self.negative_pivots = int(np.count_nonzero(self.lu.U.diagonal() < 0))

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.empty_like(b)
        x[self.order] = self.lu.solve(np.ascontiguousarray(b[self.order]))
        return x


#: From this many DOFs on, CHOLMOD's shift-invert factor is ordered by nested dissection
#: (``nesdis``: METIS bisection + constrained AMD) instead of AMD.  With CHOLMOD on an optimized
#: BLAS (OpenBLAS; ``.ci/run`` installs Debian's libopenblas0-pthread) AMD was faster on folded
#: channels up to the largest size measured: solve_modes, 20 modes, CPU s, load 6-10,
#: 2026-12-25: 99k DOF AMD 4.8 / nesdis 5.8, 199k DOF 11.4 / 12.3 (METIS costs 0.75 s at 100k
#: and 1.5 s at 200k, more than the 16 % less fill gives back).  On Debian's reference BLAS
#: nesdis was 15-20 % faster at 100k DOF (its factor then dominates).  Not measured above 199k
#: DOF: the threshold keeps nested dissection for much larger models, where its lower fill
#: matters more.
NESTED_DISSECTION_FROM = 500_000


def _analyze_pd(cholmod, A: sp.csc_matrix):
    """CHOLMOD's symbolic supernodal analysis of ``A`` (n, n): nested dissection for large
    ``A`` (:data:`NESTED_DISSECTION_FROM`) when CHOLMOD has METIS, else AMD."""
    if A.shape[0] >= NESTED_DISSECTION_FROM:
        try:
            return cholmod.analyze(A, mode="supernodal", ordering_method="nesdis")
        except cholmod.CholmodError:  # CHOLMOD built without its Partition module (METIS)
            pass
    return cholmod.analyze(A, mode="supernodal", ordering_method="amd")


def _lower(A: sp.csc_matrix) -> sp.csc_matrix:
    """The lower triangle (diagonal included) of canonical CSC ``A`` (n, n), by one mask."""
    n = A.shape[0]
    col = np.repeat(np.arange(n, dtype=A.indices.dtype), np.diff(A.indptr))
    keep = A.indices >= col
    indptr = np.concatenate([[0], np.cumsum(np.bincount(col[keep], minlength=n))]).astype(A.indptr.dtype)
    return sp.csc_matrix((A.data[keep], A.indices[keep], indptr), shape=A.shape)


class _Cholmod(Factor):
    backend = "cholmod"

    def __init__(self, A: sp.csc_matrix, definite: bool, perm: np.ndarray | None = None):
        cholmod = _cholmod()
        A = sp.csc_matrix(A)
        A.sort_indices()
        try:
            if definite:
                # CHOLMOD reads only the lower triangle: handing it just that saves it the
                # copy (99k-DOF channel, boosted, load 9, 4 pairs: factor_pd 1.01-1.16 -> 0.93-1.00 s;
                # the same factor: solves bit-identical)
                Al = _lower(A)
                self.f = _analyze_pd(cholmod, Al).cholesky(Al)
                self.negative_pivots = 0
            else:
                # L D L^T without pivoting (simplicial: CHOLMOD's supernodal code is L L^T)
                self.perm = perm
                Ap = A if perm is None else A[perm][:, perm].tocsc()
                Ap.sort_indices()
                an = cholmod.analyze(Ap, mode="simplicial", ordering_method="natural" if perm is not None else "amd")
                self.f = an.cholesky(Ap)
                d = self.f.D()
                if np.all(np.isfinite(d)) and np.all(d != 0):
                    self.negative_pivots = int(np.count_nonzero(d < 0))
        except cholmod.CholmodNotPositiveDefiniteError as exc:
            raise FemError(f"solve_modes: shifted stiffness matrix is not positive definite ({exc})") from None
        except cholmod.CholmodError as exc:
            raise FemError(f"solve_modes: CHOLMOD could not factor the shifted stiffness ({exc})") from None
        self.n = A.shape[0]

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.f(b)

    def order(self) -> np.ndarray:
        """The fill-reducing permutation CHOLMOD chose, (n,) int (read once: later calls,
        e.g. from the Sturm count's thread, do not touch the CHOLMOD factor)."""
        if getattr(self, "_perm", None) is None:
            self._perm = self.f.P()
        return self._perm


class _Pardiso(Factor):
    """Inertia only: PARDISO's symmetric-indefinite factorization (mtype -2) of ``triu(A)``.

    ``perm`` (n,) int, optional: a fill-reducing ordering to use instead of PARDISO's own
    (``iparm(5) = 1``; e.g. CHOLMOD's of the shift-invert factor, same pattern), which skips
    PARDISO's nested dissection: 100k-DOF folded channel, 0.76 -> 0.16 s CPU of analysis for
    7 % more fill.  Any permutation leaves the count exact (``P A P^T`` is congruent to ``A``).
    """

    backend = "pardiso"

    def __init__(self, A: sp.csc_matrix, perm: np.ndarray | None = None):
        pypardiso = _pardiso()
        solver = pypardiso.PyPardisoSolver(mtype=-2)
        Au = sp.triu(A, format="csr")
        Au.sort_indices()
        n = A.shape[0]
        if perm is not None:
            # MKL's defaults for mtype -2 (iparm(1) = 1: the array is read, not defaulted),
            # then a user ordering (1-based: iparm(35) = 0)
            mtype = ctypes.c_int32(-2)
            solver.libmkl.pardisoinit(solver.pt.ctypes.data_as(ctypes.c_void_p), ctypes.byref(mtype),
                                      solver.iparm.ctypes.data_as(ctypes.c_void_p))
            solver.perm = np.asarray(perm, dtype=np.int32) + 1
            solver.iparm[4] = 1
        try:
            solver.factorize(Au)
        except Exception as exc:  # pypardiso raises PyPardisoError (not exported at top level)
            raise FemError(f"solve_modes: PARDISO could not factor K - s M ({exc})") from None
        finally:
            iparm = np.array(solver.iparm, copy=True)
            solver.free_memory(everything=True)
        n_pos, n_neg, n_perturbed = int(iparm[21]), int(iparm[22]), int(iparm[13])
        if n_perturbed == 0 and n_pos + n_neg == n:  # no zero or perturbed pivot
            self.negative_pivots = n_neg


class PardisoPencil:
    """PARDISO's inertia of ``K - s M`` for any ``s`` after one symbolic analysis.

    The analysis (phase 11: PARDISO's scaling and matching from the values of ``K``, the
    symbolic factorization in ``perm``) depends only on the pattern, which is that of
    ``triu(K) + triu(M)`` for every ``s``: it is done once, ahead of the count (the modal
    solver runs it on its second thread while the shift-invert factorization is used), and
    :meth:`negative_pivots` then factors ``K - s M`` on that pattern (phase 22) - 0.16 s of
    the 99k-DOF channel's count moved off its critical path, and the ``K - s M`` / ``triu``
    conversions with it.  Scaling and matching are congruences, so the inertia stays exact
    whatever values they were computed from; a count with a perturbed pivot is refused as in
    :class:`_Pardiso`.

    Parameters
    ----------
    K, M : (n, n) sparse, symmetric
    perm : (n,) int, optional
        Fill-reducing ordering (e.g. CHOLMOD's of ``K - sigma M``: same pattern).
    """

    backend = "pardiso"

    def __init__(self, K, M, perm: np.ndarray | None = None):
        pypardiso = _pardiso()
        n = K.shape[0]
        Ku, Mu = sp.triu(K, format="csr"), sp.triu(M, format="csr")
        Ku.sum_duplicates()
        Mu.sum_duplicates()
        U = (abs(Ku) + abs(Mu)).tocsr()  # the union pattern (no cancellation: |k| + |m|)
        U.sort_indices()
        key = np.repeat(np.arange(n, dtype=np.int64), np.diff(U.indptr)) * n + U.indices
        self.k, self.m = (self._on(key, A, n) for A in (Ku, Mu))
        self.A = U
        self.n = n
        self.solver = solver = pypardiso.PyPardisoSolver(mtype=-2)
        if perm is not None:  # as _Pardiso: MKL's defaults, then the user ordering
            mtype = ctypes.c_int32(-2)
            solver.libmkl.pardisoinit(solver.pt.ctypes.data_as(ctypes.c_void_p), ctypes.byref(mtype),
                                      solver.iparm.ctypes.data_as(ctypes.c_void_p))
            solver.perm = np.asarray(perm, dtype=np.int32) + 1
            solver.iparm[4] = 1
        self._b = np.zeros((n, 1))
        U.data = self.k.copy()
        self._phase(11)

    @staticmethod
    def _on(key: np.ndarray, A: sp.csr_matrix, n: int) -> np.ndarray:
        """The values of canonical CSR ``A`` on the sorted pattern ``key`` (row * n + col)."""
        out = np.zeros(key.size)
        akey = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr)) * n + A.indices
        out[np.searchsorted(key, akey)] = A.data
        return out

    def _phase(self, phase: int) -> None:
        # pypardiso's phase-wise call (set_phase, _call_pardiso) is not its documented API: any
        # failure, a changed pypardiso included, is a FemError, and the modal solver's count
        # falls back to the whole factorization (fem.sturm.sturm_count)
        try:
            self.solver.set_phase(phase)
            self.solver._call_pardiso(self.A, self._b)
        except Exception as exc:  # pypardiso's PyPardisoError (not exported at top level)
            self.free()
            raise FemError(f"solve_modes: PARDISO could not factor K - s M ({exc})") from None

    def negative_pivots(self, s: float) -> int | None:
        """Number of eigenvalues below ``s`` (negative pivots of ``K - s M``), or None when
        PARDISO perturbed or met a zero pivot."""
        self.A.data = self.k - s * self.m
        self._phase(22)
        iparm = self.solver.iparm
        n_pos, n_neg, n_perturbed = int(iparm[21]), int(iparm[22]), int(iparm[13])
        return n_neg if n_perturbed == 0 and n_pos + n_neg == self.n else None

    def free(self) -> None:
        """Release PARDISO's memory (once)."""
        solver, self.solver = getattr(self, "solver", None), None
        if solver is not None:
            solver.free_memory(everything=True)


def factor_pd(A, order: np.ndarray | None, backend: str | Backend) -> Factor:
    """Factor the positive definite ``A = K - sigma M`` for shift-invert solves.

    Parameters
    ----------
    A : (n, n) sparse, symmetric positive definite
    order : (n,) int or None
        Fill-reducing ordering for SuperLU (:func:`supervariable_order`; computed when None).
    backend : str or Backend
        Resolved (:func:`resolve_backend`); its ``pd`` part is used.
    """
    A = sp.csc_matrix(A)
    if resolve_backend(backend).pd == "cholmod":
        return _Cholmod(A, definite=True)
    return _SuperLU(A, supervariable_order(A) if order is None else order)


def factor_inertia(A, order: np.ndarray | None, backend: str | Backend, like: Factor | None = None) -> Factor:
    """Factor ``A = L D L^T`` for the inertia count (``negative_pivots``).

    Parameters
    ----------
    A : (n, n) sparse, symmetric (indefinite)
    order : (n,) int or None
        SuperLU's ordering (computed when None, or taken from ``like``).
    backend : str or Backend
        Resolved (:func:`resolve_backend`); its ``inertia`` part is used.
    like : Factor, optional
        A CHOLMOD factor of a matrix with the same pattern whose ordering is reused.
    """
    A = sp.csc_matrix(A)
    name = resolve_backend(backend).inertia
    perm = like.order() if isinstance(like, _Cholmod) else None
    if name == "pardiso":
        return _Pardiso(A, perm)
    if name == "cholmod":
        return _Cholmod(A, definite=False, perm=perm)
    if order is None:
        order = perm if perm is not None else supervariable_order(A)
    return _SuperLU(A, order)
