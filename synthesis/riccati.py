"""Algebraic Riccati equations with residual and stability checks (scipy.linalg based).

Continuous (CARE), Chen (4.26)/(4.27), Oldham (19)/(22)::

    A'X + XA - (XB + S) R^-1 (B'X + S') + Q = 0,   A - B R^-1 (B'X + S') stable

Discrete (DARE), Chen (4.85)/(4.86)::

    A'XA - X - (A'XB + S)(R + B'XB)^-1 (B'XA + S') + Q = 0,
    A - B (R + B'XB)^-1 (B'XA + S') inside the unit disc

``R`` need only be nonsingular (indefinite ``R`` occurs in H-infinity problems). Every
solution is checked: the relative residual must be below ``rtol`` and the closed-loop matrix
stable, otherwise :class:`~synthesis.errors.SynthesisError` names the equation.

:func:`ric` returns the stabilizing solution ``X = Ric(H)`` of a Hamiltonian matrix from an
ordered real Schur form (the fast path used inside the H-infinity gamma iteration).

:func:`solve_care` and :func:`solve_dare` keep their last :data:`MEMO_SIZE` checked solutions,
keyed by the exact bytes of ``A, B, Q, R, S`` (after conversion to float), ``rtol`` and the
equation's name: a design search that asks the same equation again (the margin search's
filter Riccati equation does not depend on the effort weight it varies: 13 of the default
run's 34 equations are repeats) gets a copy of the same solution without solving it again.

Examples
--------
>>> import numpy as np
>>> X = solve_care(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))
>>> np.allclose(X, [[np.sqrt(3), 1.0], [1.0, np.sqrt(3)]])
True
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict

import numpy as np
import scipy.linalg as sla

from .errors import SynthesisError

__all__ = ["solve_care", "solve_dare", "care_residual", "dare_residual", "ric", "ric_basis",
           "MEMO_SIZE"]

#: Checked Riccati solutions kept by :func:`solve_care` / :func:`solve_dare` (0: none).
MEMO_SIZE = 16
_memo: OrderedDict = OrderedDict()
_memo_lock = threading.Lock()


def _memo_key(kind: str, name: str, rtol: float, mats) -> bytes:
    """Digest of everything a solve reads: the kind, the name (it is in the messages),
    ``rtol`` and the arrays' shapes and bytes."""
    h = hashlib.blake2b(f"{kind}|{name}|{rtol!r}".encode(), digest_size=20)
    for M in mats:
        h.update(repr(M.shape).encode())
        h.update(np.ascontiguousarray(M).tobytes())
    return h.digest()


def _memoized(kind: str, name: str, rtol: float, mats, solve):
    """``solve()`` or a copy of its stored result for the same ``mats`` (see the module
    docstring); only checked solutions are stored."""
    if MEMO_SIZE <= 0:
        return solve()
    key = _memo_key(kind, name, rtol, mats)
    with _memo_lock:
        hit = _memo.get(key)
        if hit is not None:
            _memo.move_to_end(key)
            return hit.copy()
    X = solve()
    with _memo_lock:
        _memo[key] = X.copy()
        while len(_memo) > MEMO_SIZE:
            _memo.popitem(last=False)
    return X


def _mats(A, B, Q, R, S):
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(n, -1)
    m = B.shape[1]
    Q = np.asarray(Q, dtype=float).reshape(n, n)
    R = np.asarray(R, dtype=float).reshape(m, m)
    S = np.zeros((n, m)) if S is None else np.asarray(S, dtype=float).reshape(n, m)
    for name, M in (("A", A), ("B", B), ("Q", Q), ("R", R), ("S", S)):
        if not np.all(np.isfinite(M)):
            raise SynthesisError(f"Riccati equation: {name} contains NaN or inf")
    if not np.allclose(Q, Q.T, rtol=1e-10, atol=1e-14 * max(1.0, np.abs(Q).max())):
        raise SynthesisError("Riccati equation: Q is not symmetric")
    if not np.allclose(R, R.T, rtol=1e-10, atol=1e-14 * max(1.0, np.abs(R).max())):
        raise SynthesisError("Riccati equation: R is not symmetric")
    return A, B, (Q + Q.T) / 2, (R + R.T) / 2, S


def care_residual(X, A, B, Q, R, S=None) -> float:
    """Relative Frobenius residual of the CARE (0 for an exact solution)."""
    A, B, Q, R, S = _mats(A, B, Q, R, S)
    G = X @ B + S
    K = np.linalg.solve(R, G.T)
    res = A.T @ X + X @ A - G @ K + Q
    scale = 2 * np.linalg.norm(A.T @ X) + np.linalg.norm(G @ K) + np.linalg.norm(Q) + 1e-300
    return float(np.linalg.norm(res) / scale)


def dare_residual(X, A, B, Q, R, S=None) -> float:
    """Relative Frobenius residual of the DARE (0 for an exact solution)."""
    A, B, Q, R, S = _mats(A, B, Q, R, S)
    G = A.T @ X @ B + S
    K = np.linalg.solve(R + B.T @ X @ B, G.T)
    AXA = A.T @ X @ A
    res = AXA - X - G @ K + Q
    scale = np.linalg.norm(AXA) + np.linalg.norm(X) + np.linalg.norm(G @ K) + np.linalg.norm(Q) + 1e-300
    return float(np.linalg.norm(res) / scale)


def _solve_scaled(solver, A, B, Q, R, S, name: str) -> np.ndarray:
    """``solver`` (scipy's CARE or DARE) on exactly rescaled data, symmetrized."""
    Bs, Rs, Ss = _channel_scale(B, R, S)  # exact: X depends on B R^-1 B' and S R^-1 B'
    c = _cost_scale(Bs, Q, Rs)  # X(Q/c, R/c, S/c) = X/c: balances the Hamiltonian blocks
    try:
        X = c * solver(A, Bs, Q / c, Rs / c, s=Ss / c)
    except (np.linalg.LinAlgError, ValueError) as exc:
        if solver is not sla.solve_discrete_are:
            raise SynthesisError(f"{name}: no stabilizing solution ({exc})") from None
        # SciPy refuses pencils with eigenvalues within ~sqrt(eps) of the unit circle, which
        # stable but very lightly damped *uncontrollable* modes (disturbance generators of a
        # servo plant) produce; the ordered QZ of the same pencil is still accurate there,
        # and the caller checks the residual and the closed loop
        X = _dare_pencil(A, Bs, Q / c, Rs / c, Ss / c)
        if X is None:
            raise SynthesisError(f"{name}: no stabilizing solution ({exc})") from None
        X = c * X
    return (X + X.T) / 2


def _dare_pencil(A, B, Q, R, S):
    """Stabilizing DARE solution from the ordered QZ of the extended symplectic pencil
    ``[[A, 0, B], [-Q, I, -S], [S', 0, R]] - λ [[I, 0, 0], [0, A', 0], [0, -B', 0]]`` (Van
    Dooren 1981), without SciPy's unit-circle guard (None if the stable subspace is not n)."""
    n, m = B.shape
    Z0 = np.zeros
    M = np.block([[A, Z0((n, n)), B], [-Q, np.eye(n), -S], [S.T, Z0((m, n)), R]])
    N = np.block([[np.eye(n), Z0((n, n)), Z0((n, m))], [Z0((n, n)), A.T, Z0((n, m))],
                  [Z0((m, n)), -B.T, Z0((m, m))]])
    try:
        _, _, alpha, beta, _, Zq = sla.ordqz(M, N, sort="iuc", output="real")
        if int(np.sum(np.abs(alpha) < np.abs(beta))) != n:
            return None
        U1, U2 = Zq[:n, :n], Zq[n:2 * n, :n]
    except (ValueError, np.linalg.LinAlgError):
        # QZ reordering can fail on badly scaled pencils; with A - B R^-1 S' invertible the
        # symplectic matrix of the DARE has an ordinary (and reliably reorderable) Schur form
        try:
            RiS = np.linalg.solve(R, S.T)
            As = A - B @ RiS
            Qs = Q - S @ RiS
            G = B @ np.linalg.solve(R, B.T)
            Ait = np.linalg.inv(As).T
            Zs = np.block([[As + G @ Ait @ Qs, -G @ Ait], [-Ait @ Qs, Ait]])
            _, U, sdim = sla.schur(Zs, output="real", sort="iuc")
        except (ValueError, np.linalg.LinAlgError):
            return None
        if sdim != n:
            return None
        U1, U2 = U[:n, :n], U[n:, :n]
    try:
        return np.linalg.solve(U1.T, U2.T).T
    except np.linalg.LinAlgError:
        return None


def solve_care(A, B, Q, R, S=None, *, rtol: float = 1e-7, name: str = "CARE") -> np.ndarray:
    """Stabilizing solution of the continuous algebraic Riccati equation.

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    Q : (n, n) symmetric array
    R : (m, m) symmetric nonsingular array
    S : (n, m) array, optional
        Cross term.
    rtol : float
        Largest accepted relative residual (see :func:`care_residual`).
    name : str
        Name of the equation in error messages (e.g. ``"H2 control Riccati (4.26)"``).

    Returns
    -------
    X : (n, n) symmetric array
    """
    A, B, Q, R, S = _mats(A, B, Q, R, S)

    def solve():
        X = _solve_scaled(sla.solve_continuous_are, A, B, Q, R, S, name)
        _check(name, X, A - B @ np.linalg.solve(R, B.T @ X + S.T), 0.0,
               care_residual(X, A, B, Q, R, S), rtol)
        return X

    return _memoized("care", name, rtol, (A, B, Q, R, S), solve)


def solve_dare(A, B, Q, R, S=None, *, rtol: float = 1e-7, name: str = "DARE") -> np.ndarray:
    """Stabilizing solution of the discrete algebraic Riccati equation (shapes as :func:`solve_care`).

    >>> import numpy as np
    >>> X = solve_dare(np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]]))
    >>> round(float(X[0, 0]), 6)  # X = (1 + sqrt 5)/2
    1.618034
    """
    A, B, Q, R, S = _mats(A, B, Q, R, S)

    def solve():
        X = _solve_scaled(sla.solve_discrete_are, A, B, Q, R, S, name)
        Acl = A - B @ np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + S.T)
        _check(name, X, Acl, 1.0, dare_residual(X, A, B, Q, R, S), rtol)
        return X

    return _memoized("dare", name, rtol, (A, B, Q, R, S), solve)


def _channel_scale(B, R, S):
    """Input channels scaled to unit ``R`` diagonal (powers of two; exact for the CARE/DARE)."""
    d = np.abs(np.diag(R))
    du = np.where(d > 0, 2.0 ** np.round(np.log2(np.where(d > 0, d, 1.0) ** -0.5)), 1.0)
    return B * du[None, :], R * du[:, None] * du[None, :], S * du[None, :]


def _cost_scale(B, Q, R) -> float:
    """Power of two ``c ~ sqrt(||Q|| / ||B R^-1 B'||)``: the solutions are homogeneous,
    ``X(cQ, cR, cS) = c X``, so solving the scaled equation is exact and better conditioned."""
    try:
        g = np.linalg.norm(B @ np.linalg.solve(R, B.T))
    except np.linalg.LinAlgError:
        return 1.0
    q = np.linalg.norm(Q)
    if not (q > 0 and g > 0 and np.isfinite(q) and np.isfinite(g)):
        return 1.0
    return float(2.0 ** np.round(np.log2(np.sqrt(q / g))))


def _check(name, X, Acl, dt, res, rtol):
    if not np.all(np.isfinite(X)):
        raise SynthesisError(f"{name}: solution is not finite")
    if res > rtol:
        raise SynthesisError(f"{name}: relative residual {res:.2e} exceeds {rtol:.1e}")
    ev = np.linalg.eigvals(Acl)
    bad = np.abs(ev) >= 1.0 if dt else ev.real >= 0.0
    if np.any(bad):
        raise SynthesisError(f"{name}: solution is not stabilizing (closed-loop eigenvalue {ev[bad][0]:.4g})")


def ric_basis(H: np.ndarray, *, tol: float = 1e-9) -> tuple[tuple[np.ndarray, np.ndarray] | None, str]:
    """Orthonormal basis ``[X1; X2]`` of the stable invariant subspace of a real Hamiltonian
    matrix ``H`` (2n x 2n), from a real Schur form ordered with the left-half-plane
    eigenvalues first (Zhou, Doyle & Glover, sec. 13.1); ``Ric(H) = X2 X1^-1``.

    Returns
    -------
    basis : (X1, X2) of (n, n) arrays, or None
        None if ``H`` is not in dom(Ric).
    reason : str
        Why ``H`` is not in dom(Ric) (eigenvalues on the imaginary axis, singular ``X1``), or "".
    """
    n = H.shape[0] // 2
    scale = max(np.linalg.norm(H, 1), 1e-300)
    try:
        T, U, sdim = sla.schur(H, output="real", sort=lambda re, im: re < 0.0, check_finite=False)
    except (ValueError, np.linalg.LinAlgError) as exc:
        return None, f"Schur form failed ({exc})"
    if sdim != n:
        return None, f"{sdim} stable eigenvalues instead of {n} (eigenvalues on the imaginary axis)"
    ev = sla.eigvals(T[:n, :n])
    mag = np.abs(ev)
    if np.any((-ev.real <= tol * mag) | (mag <= 1e-14 * scale)):
        return None, "eigenvalues on the imaginary axis"
    X1, X2 = U[:n, :n], U[n:, :n]
    try:
        lu = sla.lu_factor(X1, check_finite=False)
    except (ValueError, np.linalg.LinAlgError):
        return None, "X1 is singular"
    if np.min(np.abs(np.diag(lu[0]))) < 1e-13:
        return None, "X1 is singular"
    return (X1, X2), ""


def ric(H: np.ndarray, *, tol: float = 1e-9) -> tuple[np.ndarray | None, str]:
    """``X = Ric(H)`` for a real Hamiltonian matrix ``H`` (2n x 2n), ``X = X2 X1^-1`` from
    :func:`ric_basis`.

    Returns
    -------
    X : (n, n) array or None
        None if ``H`` is not in dom(Ric).
    reason : str
        Why ``H`` is not in dom(Ric), or "".
    """
    basis, why = ric_basis(H, tol=tol)
    if basis is None:
        return None, why
    X1, X2 = basis
    X = sla.solve(X1.T, X2.T, check_finite=False).T  # X2 X1^-1
    return (X + X.T) / 2, ""
