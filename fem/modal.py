"""Undamped modal analysis of ``K phi = lambda M phi`` for large sparse structural models.

The eigenproblem is solved by block shift-invert Lanczos (:mod:`fem.lanczos`; ARPACK through
:func:`scipy.sparse.linalg.eigsh`, ``mode="normal"``, on the same factorization should it
stall) with a *negative* shift ``sigma < 0``, so that ``K - sigma M = K + |sigma| M`` is positive definite and factors even
when the model is free or partly free (rigid-body modes, ``lambda = 0``). The Ritz vectors
are cleaned by a Rayleigh-Ritz projection (a small dense ``eigh``), which makes the shapes
exactly mass-orthonormal (``phi^T M phi = I``) and the eigenvalues Rayleigh quotients.

No mode in the answer is missed: a Sturm-sequence check counts the eigenvalues below a
point ``s`` just above the highest returned one from the inertia of ``K - s M`` (Sylvester's
law of inertia: the number of negative pivots of an ``L D L^T`` factorization equals the
number of eigenvalues below ``s``; :mod:`fem.sturm`) and compares it with the number of modes
found.

Small models use a dense solver (:func:`scipy.linalg.eigh`) and a dense Bunch-Kaufman
``L D L^T`` (:func:`scipy.linalg.ldl`) for the count.

Example
-------
A free-free chain of three unit masses and unit springs: one rigid-body mode and the
frequencies sqrt(1) and sqrt(3) rad/s.

>>> import numpy as np, scipy.sparse as sp
>>> K = sp.csr_matrix(np.array([[1., -1, 0], [-1, 2, -1], [0, -1, 1]]))
>>> M = sp.identity(3, format="csr")
>>> r = solve_modes(K, M, n=3)
>>> np.round(r.omega, 6).tolist(), r.n_rigid, r.sturm.passed
([0.0, 1.0, 1.732051], 1, True)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import FemError
from .factor import Backend, Factor, factor_pd, resolve_backend, supervariable_order
from .lanczos import block_lanczos
from .sturm import DENSE_STURM_BELOW, EarlyCount, SturmCheck, check_sturm, sturm_count

__all__ = ["ModalResult", "SturmCheck", "solve_modes", "sturm_count", "check_sturm"]

#: Models with at most this many DOFs are solved densely by default.
DENSE_BELOW = 600
#: Block sizes of the shift-invert Lanczos (:mod:`fem.lanczos`): :data:`LANCZOS_BLOCK_LARGE`
#: right-hand sides per solve from :data:`LANCZOS_LARGE_FROM` modes on, else
#: :data:`LANCZOS_BLOCK`.  Measured 2026-12-25 (CPU of solve_modes, CHOLMOD on OpenBLAS, load
#: 6-8): folded 99k-DOF channel, 21 modes: block 4 5.2-5.6 s (92 solves), 8 4.4-4.8 s (120),
#: 10-16 8-9 s; 50k DOF: 4 and 8 equal (2.2-2.3 s); the bundled suspension (20k DOF, 9 modes):
#: 4 0.44-0.51 s (68 solves), 8 0.46-0.53 s (104).  Blocks of 12 and 16 on the 99k channel
#: (session 6, zero-free K and M, boosted, load 8): not converged within ``max(4k + 4b, 120)``
#: vectors (144 / 160 solves), so ARPACK takes over: Lanczos 4.7-6.2 s against 1.9-2.0 s with
#: 8 - not CHOLMOD's solve, which costs 49-56 / 57 / 80 / 87 ms for 4 / 8 / 12 / 16 columns.
LANCZOS_BLOCK = 4
LANCZOS_BLOCK_LARGE = 8
LANCZOS_LARGE_FROM = 16

#: Start the Sturm count on a second thread while the Lanczos vectors converge.
OVERLAP_STURM = True
#: With PARDISO counting: its symbolic analysis on that thread as soon as the shift-invert
#: factor exists (:meth:`fem.sturm.EarlyCount.prepare`), so that the count itself only factors.
PREPARE_STURM = True
SUPERLU = Backend("superlu", "superlu")


@dataclass
class ModalResult:
    """Eigenpairs of ``K phi = omega^2 M phi`` in ascending order.

    Attributes
    ----------
    eigenvalues : (m,) float
        ``lambda = omega^2``, rad^2/s^2 (rigid-body modes may be tiny negative numbers).
    shapes : (n_dof, m) float
        Mass-normalized mode shapes, ``shapes.T @ M @ shapes = I``; sign fixed so that the
        component of largest magnitude is positive.
    n_rigid : int
        Number of rigid-body (zero-frequency) modes among the first modes; see
        :func:`solve_modes` for the threshold.
    sturm : SturmCheck or None
        The Sturm-sequence check (None when ``check=False``).
    sigma : float
        Shift used by the Lanczos solver (rad^2/s^2; None for the dense solver).
    method : str
        ``"lanczos"`` or ``"dense"``.
    residual : float
        max_i ||K phi_i - lambda_i M phi_i|| / (||K phi_i|| + |lambda_i| ||M phi_i||).
    timings : dict
        Wall-clock seconds per phase (``factor``, ``eigen``, ``sturm``, ``total``); ``sturm``
        is the wait for the count, ``sturm_thread`` its own time when it ran on a second thread.
    backend : str
        Sparse factorizations used (:mod:`fem.factor`: ``"superlu"``, ``"cholmod"``,
        ``"cholmod+pardiso"``, ... - shift-invert, then count; ``"dense"`` for the dense
        solver).
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    n_rigid: int
    sturm: SturmCheck | None
    sigma: float | None
    method: str
    residual: float
    rigid_threshold: float
    timings: dict = field(default_factory=dict)
    backend: str = "superlu"

    @property
    def omega(self) -> np.ndarray:
        """Circular frequencies, rad/s (``sqrt(max(lambda, 0))``)."""
        return np.sqrt(np.clip(self.eigenvalues, 0.0, None))

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies, Hz."""
        return self.omega / (2.0 * np.pi)

    @property
    def n_modes(self) -> int:
        return int(self.eigenvalues.size)


# ----------------------------------------------------------------------------------------
# input checks and scales
# ----------------------------------------------------------------------------------------
def _as_csc(A, name: str) -> sp.csc_matrix:
    if not sp.issparse(A):
        A = np.asarray(A, dtype=float)
        if A.ndim != 2:
            raise FemError(f"solve_modes: {name} must be a 2-D matrix, got shape {A.shape}")
    src = A
    A = sp.csc_matrix(A, dtype=float)
    if A.shape[0] != A.shape[1]:
        raise FemError(f"solve_modes: {name} must be square, got shape {A.shape}")
    if A.nnz and not np.all(np.isfinite(A.data)):
        raise FemError(f"solve_modes: {name} contains NaN or inf")
    # A^T in CSC: for CSR input its own arrays (no conversion); a symmetric pattern in canonical
    # form makes the comparison one of the two value arrays
    T = src.T if sp.issparse(src) and src.format == "csr" and src.dtype == float else A.T.tocsc()
    if (A.has_canonical_format and T.has_canonical_format and np.array_equal(A.indptr, T.indptr)
            and np.array_equal(A.indices, T.indices)):
        asym = float(np.abs(A.data - T.data).max()) if A.nnz else 0.0
    else:
        D = abs(A - T)
        asym = float(D.max()) if D.nnz else 0.0
    scale = float(np.abs(A.data).max()) if A.nnz else 0.0
    if asym > 1e-9 * scale:
        raise FemError(f"solve_modes: {name} is not symmetric (max |A - A^T| = {asym:.3g})")
    return A


def _lambda_scale(K: sp.csc_matrix, M: sp.csc_matrix) -> float:
    """max_i K_ii / M_ii over DOFs with mass: the order of the highest element eigenvalue."""
    dk, dm = K.diagonal(), M.diagonal()
    ok = dm > 0
    if not np.any(ok):
        raise FemError("solve_modes: the mass matrix has no positive diagonal entry")
    ratio = np.abs(dk[ok]) / dm[ok]
    s = float(ratio.max())
    return s if s > 0 else 1.0


# ----------------------------------------------------------------------------------------
# the solver
# ----------------------------------------------------------------------------------------
def _rayleigh_ritz(K, M, V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rayleigh-Ritz on span(V) (n, m): Rayleigh-quotient eigenvalues (m,), mass-orthonormal
    vectors ``phi`` (n, m) and ``K phi``, ``M phi`` (n, m) (from ``K V``, ``M V``: no further
    sparse products for the normalization and the residual)."""
    KV, MV = K @ V, M @ V
    Kr = V.T @ KV
    Mr = V.T @ MV
    Kr = 0.5 * (Kr + Kr.T)
    Mr = 0.5 * (Mr + Mr.T)
    lam, Y = sla.eigh(Kr, Mr)
    return lam, V @ Y, KV @ Y, MV @ Y


def _signs(phi: np.ndarray) -> np.ndarray:
    """Signs (m,) that make the largest-magnitude component of every column of ``phi`` (n, m)
    positive (first one on ties)."""
    if phi.size == 0:
        return np.ones(phi.shape[1])
    idx = np.argmax(np.abs(phi) * (1.0 - 1e-12 * np.arange(phi.shape[0]))[:, None], axis=0)
    s = np.sign(phi[idx, np.arange(phi.shape[1])])
    s[s == 0] = 1.0
    return s


def _residual(KP: np.ndarray, MP: np.ndarray, lam: np.ndarray) -> float:
    """max_i ||K phi_i - lam_i M phi_i|| / (||K phi_i|| + |lam_i| ||M phi_i||), from ``K phi``
    and ``M phi`` (n, m)."""
    if KP.size == 0:
        return 0.0
    num = np.linalg.norm(KP - MP * lam, axis=0)
    den = np.linalg.norm(KP, axis=0) + np.abs(lam) * np.linalg.norm(MP, axis=0)
    return float(np.max(num / np.where(den > 0, den, 1.0)))


def _dense_modes(K, M, k: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """k lowest eigenpairs densely, via the shifted pencil ``M x = mu (K - sigma M) x``.

    With ``sigma < 0`` the right-hand matrix is positive definite even for free models and
    singular (massless) M is allowed: ``lambda = sigma + 1/mu``, largest mu first.
    """
    Kd, Md = K.toarray(), M.toarray()
    A = Kd - sigma * Md
    n = A.shape[0]
    try:
        mu, V = sla.eigh(Md, A, subset_by_index=[n - k, n - 1])
    except np.linalg.LinAlgError:
        raise FemError(
            "solve_modes: K - sigma M is not positive definite; the stiffness matrix is "
            "indefinite (check supports, springs and material constants)"
        ) from None
    mu = mu[::-1]
    V = V[:, ::-1]
    if np.any(mu <= 0):
        bad = int(np.count_nonzero(mu <= 0))
        raise FemError(f"solve_modes: {bad} of the requested modes have infinite frequency "
                       "(massless DOFs); request fewer modes")
    return sigma + 1.0 / mu, V


def solve_modes(
    K,
    M,
    n: int | None = None,
    f_max: float | None = None,
    sigma: float | None = None,
    dense_below: int = DENSE_BELOW,
    check: bool = True,
    rigid_tol: float = 1e-12,
    tol: float = 0.0,
    max_band_modes: int = 2000,
    dof_groups: np.ndarray | None = None,
    backend: str | Backend | None = None,
) -> ModalResult:
    """Lowest natural modes of ``K phi = omega^2 M phi``.

    Parameters
    ----------
    K, M : (n_dof, n_dof) sparse or dense, symmetric
        Stiffness (N/m, positive semi-definite) and mass (kg, positive semi-definite).
    n : int, optional
        Number of modes (rigid-body modes included). With ``f_max`` too: the modes below
        ``f_max``, at most ``n``.
    f_max : float, optional
        Upper end of the band, Hz: all modes with ``f < f_max`` (counted beforehand by a
        Sturm count at ``(2 pi f_max)^2`` and verified afterwards).
    sigma : float, optional
        Lanczos shift, rad^2/s^2; must be negative (so that ``K - sigma M`` is positive
        definite for free models). Default ``-(1e-9 * lambda_scale)``, bounded above by
        ``-0.01 (2 pi f_max)^2`` for band requests, where ``lambda_scale = max K_ii / M_ii``
        estimates the highest element eigenvalue; this is far below the lowest flexible
        eigenvalue yet keeps ``cond(K - sigma M) <~ 1e9``.
    dense_below : int
        Models with at most this many DOFs use the dense solver.
    check : bool
        Run the Sturm-sequence check (a second factorization) and raise
        :class:`~fem.errors.FemError` if it fails after one retry with more Lanczos vectors.
    rigid_tol : float
        Modes with ``|lambda| < rigid_tol * lambda_scale`` count as rigid-body modes (i.e.
        frequency below ``1e-6`` of the highest element frequency by default; round-off in
        ``lambda`` is ``~1e-16 lambda_scale``).
    tol : float
        ARPACK relative accuracy (0 = machine precision).
    max_band_modes : int
        Refuse band requests that contain more modes than this.
    dof_groups : (n_dof,) int, optional
        A group label per DOF (e.g. its node) used to build the fill-reducing ordering on
        the quotient graph (SuperLU); default: DOFs with identical sparsity pattern.
    backend : str, optional
        Sparse factorizations (:mod:`fem.factor`): ``"auto"`` (default: the fastest
        installed - CHOLMOD for the shift-invert solves and PARDISO for the Sturm count when
        scikit-sparse / pypardiso are there, else SuperLU), ``"superlu"``, ``"cholmod"``,
        ``"pardiso"`` or ``"PD+INERTIA"``; the environment variable
        ``FLEXGAGE_SPARSE_BACKEND`` sets the default. ``ModalResult.backend`` and the Sturm
        check's ``method`` name the factorizations used.

    Returns
    -------
    ModalResult

    Raises
    ------
    FemError
        Bad request (neither ``n`` nor ``f_max``, n < 1 or > n_dof, f_max <= 0, sigma >= 0),
        non-square/non-symmetric/non-finite matrices, an indefinite stiffness, or a failed
        Sturm check.
    """
    from threadpoolctl import threadpool_limits

    backend = resolve_backend(backend)  # imports the optional backends before the thread limit

    # one BLAS thread: the dense work here (block orthogonalization, small eigenproblems)
    # is skinny, and OpenBLAS's threaded path busy-waits -- on a shared 2-core machine it
    # doubled the CPU time of the eigen phase
    with threadpool_limits(limits=1, user_api="blas"):
        return _solve_modes(K, M, n, f_max, sigma, dense_below, check, rigid_tol, tol, max_band_modes,
                            dof_groups, backend)


def _solve_modes(
    K, M, n: int | None, f_max: float | None, sigma: float | None, dense_below: int, check: bool,
    rigid_tol: float, tol: float, max_band_modes: int, dof_groups: np.ndarray | None, backend: Backend,
) -> ModalResult:
    # the body of solve_modes (its defaults and docstring), inside its one-BLAS-thread limit
    t0 = time.perf_counter()
    K = _as_csc(K, "K")
    M = _as_csc(M, "M")
    ndof = K.shape[0]
    if M.shape != K.shape:
        raise FemError(f"solve_modes: K is {K.shape} but M is {M.shape}")
    if ndof == 0:
        raise FemError("solve_modes: the model has no free DOFs")
    if n is None and f_max is None:
        raise FemError("solve_modes: give the number of modes n or the band f_max (Hz)")
    if n is not None:
        if int(n) != n or n < 1:
            raise FemError(f"solve_modes: n must be a positive integer, got {n!r}")
        n = int(n)
        if n > ndof:
            raise FemError(f"solve_modes: n = {n} modes requested but the model has {ndof} DOFs")
    if f_max is not None:
        f_max = float(f_max)
        if not np.isfinite(f_max) or f_max <= 0:
            raise FemError(f"solve_modes: f_max must be a positive frequency in Hz, got {f_max!r}")
    scale = _lambda_scale(K, M)
    if sigma is None:
        sigma = -1e-9 * scale
        if f_max is not None:
            sigma = max(sigma, -0.01 * (2 * np.pi * f_max) ** 2)
    sigma = float(sigma)
    if not sigma < 0:
        raise FemError(f"solve_modes: the shift sigma must be negative, got {sigma!r}")
    timings: dict[str, float] = {}
    dense = ndof <= dense_below
    order = None

    # ---- how many modes: by count, or by a Sturm count of the band ---------------------
    band_count = None
    if f_max is not None:
        t = time.perf_counter()
        lam_max = (2 * np.pi * f_max) ** 2
        if not dense and backend.pd == "superlu":
            order = supervariable_order(K + M, dof_groups)
        band_count, _ = sturm_count(K, M, lam_max, order, backend)
        timings["band_count"] = time.perf_counter() - t
        k_req = band_count if n is None else min(n, band_count)
        if band_count > max_band_modes and (n is None or n > max_band_modes):
            raise FemError(f"solve_modes: {band_count} modes lie below f_max = {f_max:g} Hz "
                           f"(limit {max_band_modes}); lower f_max or give n")
    else:
        k_req = n
    if k_req == 0:
        res = ModalResult(np.zeros(0), np.zeros((ndof, 0)), 0,
                          SturmCheck(lam_max, band_count, 0, backend.inertia if ndof > DENSE_STURM_BELOW else "dense-ldl"),
                          sigma, "dense" if dense else "lanczos", 0.0, rigid_tol * scale, timings)
        timings["total"] = time.perf_counter() - t0
        return res
    gap_tol = 1e-6
    Mr = M.tocsr()  # row-major products are the faster M x inside ARPACK

    factor_cache: dict[str, Factor] = {}

    def lanczos(k: int, ncv: int | None):
        nonlocal order
        t = time.perf_counter()
        if order is None and backend.pd == "superlu":
            order = supervariable_order(K + M, dof_groups)
        if "op" not in factor_cache:  # one factorization of K - sigma M per call of solve_modes
            factor_cache["op"] = factor_pd((K - sigma * M).tocsc(), order, backend)
        fac = factor_cache["op"]
        early.like, early.order = fac, order  # the count reuses the factor's ordering
        timings["factor"] = timings.get("factor", 0.0) + time.perf_counter() - t
        t = time.perf_counter()
        if ncv is None:
            # block shift-invert Lanczos (fem.lanczos): block solves; ARPACK below if it stalls
            b = LANCZOS_BLOCK_LARGE if k >= LANCZOS_LARGE_FROM else LANCZOS_BLOCK
            overlap = (OVERLAP_STURM and check and ndof > DENSE_STURM_BELOW
                       and not (band_count is not None and n is None))
            if overlap and PREPARE_STURM:
                early.prepare()
            blk = block_lanczos(fac.solve, Mr, k, sigma, block=b, tol=max(tol, 1e-12),
                                on_values=early.start if overlap else None)
            timings["eigen"] = timings.get("eigen", 0.0) + time.perf_counter() - t
            timings["solves"] = timings.get("solves", 0) + blk.n_solves
            if blk.converged:
                return blk.vectors
            t = time.perf_counter()
        op = spla.LinearOperator((ndof, ndof), matvec=fac.solve, dtype=float)
        v0 = np.random.default_rng(0).standard_normal(ndof)
        try:
            mu, V = spla.eigsh(K, k=k, M=Mr, sigma=sigma, which="LM", mode="normal",
                               OPinv=op, v0=v0, tol=tol, ncv=ncv)
        except spla.ArpackNoConvergence as exc:
            raise FemError(f"solve_modes: Lanczos did not converge for {k} modes ({exc})") from None
        timings["eigen"] = timings.get("eigen", 0.0) + time.perf_counter() - t
        return V

    def solve(k: int, ncv: int | None = None):
        if dense or k >= ndof - 1:
            t = time.perf_counter()
            lam, V = _dense_modes(K, M, min(k, ndof), sigma)
            timings["eigen"] = timings.get("eigen", 0.0) + time.perf_counter() - t
            return (*_rayleigh_ritz(K, M, V), "dense")
        return (*_rayleigh_ritz(K, M, lanczos(k, ncv)), "lanczos")

    def cut(lam: np.ndarray) -> int | None:
        """Smallest j >= k_req with a gap between lam[j-1] and lam[j] (None: no gap)."""
        for j in range(k_req, lam.size):
            if lam[j] - lam[j - 1] > gap_tol * max(abs(lam[j]), abs(lam[j - 1]), 1e-300):
                return j
        return None

    # the Sturm count on a second thread (the factorizations release the GIL) while the Lanczos
    # vectors converge, at a point from the Ritz values (fem.sturm.EarlyCount)
    early = EarlyCount(K, M, order, backend, cut, gap_tol, timings)

    # one extra mode places the Sturm point in a gap; clusters straddling the cut (repeated
    # frequencies of symmetric structures) are extended until a gap is found
    extra = 1
    ncv = None
    chk = None
    for attempt in range(6):
        k_solve = min(k_req + extra, ndof)
        early.take(None, None)  # a count started by an earlier attempt is not used
        lam, V, KV, MV, method = solve(k_solve, ncv)
        j = cut(lam)
        if j is None and k_solve < ndof:
            extra = 2 * extra + 2
            continue
        if not check:
            early.take(None, None)
            break
        t = time.perf_counter()
        if band_count is not None and n is None:
            found = int(np.count_nonzero(lam < lam_max))
            chk = SturmCheck(lam_max, band_count, found, "dense-ldl" if ndof <= DENSE_STURM_BELOW else backend.inertia)
        elif (counted := early.take(lam, j)) is not None:
            chk = counted
        elif j is None:  # all modes computed
            chk = check_sturm(K, M, lam, None, order, backend, factor_cache.get("op"))
        else:
            chk = check_sturm(K, M, lam[:j], lam[j], order, backend, factor_cache.get("op"))
        timings["sturm"] = timings.get("sturm", 0.0) + time.perf_counter() - t
        if chk.passed:
            break
        if method == "dense":
            break
        ncv = min(ndof, max(4 * k_solve + 20, 60))
        extra = max(extra, chk.count - chk.found + 1)
    if check and (chk is None or not chk.passed):
        if chk is None:
            raise FemError("solve_modes: could not separate the requested modes from the next ones")
        raise FemError(
            f"solve_modes: Sturm check failed: {chk.count} eigenvalues lie below "
            f"{np.sqrt(max(chk.point, 0)) / (2 * np.pi):.6g} Hz but {chk.found} were found"
        )
    keep = np.arange(min(k_req, lam.size))
    if f_max is not None:
        keep = keep[lam[keep] < (2 * np.pi * f_max) ** 2]
    lam, V, KV, MV = lam[keep], V[:, keep], KV[:, keep], MV[:, keep]
    # mass-normalize (already M-orthonormal after Rayleigh-Ritz/eigh; renormalize exactly)
    # and fix the signs: one column scaling of phi, K phi and M phi
    mnorm = np.sqrt(np.einsum("ij,ij->j", V, MV))
    col = _signs(V) / mnorm
    V, KV, MV = V * col, KV * col, MV * col
    thr = rigid_tol * scale
    n_rigid = int(np.count_nonzero(np.abs(lam) < thr))
    res = _residual(KV, MV, lam)
    timings["total"] = time.perf_counter() - t0
    return ModalResult(eigenvalues=lam, shapes=V, n_rigid=n_rigid, sturm=chk,
                       sigma=sigma, method=method, residual=res, rigid_threshold=thr,
                       timings=timings, backend="dense" if method == "dense" else str(backend))
