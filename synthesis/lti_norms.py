"""System norms of LTI models: H2 (Gramian) and H∞ (level-set iteration that cannot miss a
peak), continuous and discrete time.

H∞ (:func:`hinfnorm`): the Boyd–Balakrishnan / Bruinsma–Steinbuch (1990) level-set
iteration — at a level ``γ`` the frequencies where a singular value of ``G(jω)`` equals ``γ``
are the imaginary eigenvalues of the Hamiltonian (continuous) or the unit-circle eigenvalues
of the symplectic pencil (discrete) — made safe against the two ways it can under-estimate a
sharp peak:

1. the realization is balanced first (diagonal scaling with a common factor that makes
   ``||B|| = ||C||``, then the square-root Lyapunov-balanced coordinates when they are well
   conditioned), so that the eigenvalues of the Hamiltonian / pencil are computed to full
   accuracy (a non-minimal lifted loop with ``||B|| ~ 1e-7``, ``||C|| ~ 2e9`` had lost every
   unit-circle eigenvalue and its 1.6 % higher peak);
2. crossings are accepted with a loose test (``|Re λ| ≤ 1e-4 |λ|``, resp. ``||λ| − 1| ≤
   1e-4``) and every candidate is *confirmed* by evaluating ``σ_max`` there: the returned norm
   is always a measured ``σ_max(G(jω_peak))`` (a lower bound that is attained), and the loose
   test can only add evaluations, never raise the result; the initial lower bound evaluates
   ``σ_max`` on a grid adapted to the poles (each resonance ``ω_d ± k σ``), so that a lightly
   damped resonance whose crossings are lost to rounding is still found (a peak between
   poles is not: that rests on 1.).

The iteration stops when no confirmed crossing exceeds the current lower bound by more than
``tol``: then ``σ_max ≤ (1 + 2 tol) γ_lb`` on the whole axis (Bruinsma & Steinbuch, Thm 1).

H2 (:func:`h2norm`): ``||G||_2^2 = tr(C Wc C')`` (Chen (4.21)/(4.79)) on a balanced
realization.

Examples
--------
>>> import control as ct
>>> G = ct.ss(ct.tf([4.0], [1.0, 0.4, 4.0]))   # w = 2, zeta = 0.1
>>> round(h2norm(G), 4), round(hinfnorm(G)[0], 4)   # sqrt(w/(4 zeta)), 1/(2 zeta sqrt(1 - zeta^2))
(2.2361, 5.0252)
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ._lti import balance_states, is_stable, ssdata, timebase
from .threads import small_dense_kernel

__all__ = ["h2norm", "hinfnorm", "sigma_max", "SigmaEvaluator"]

#: loose acceptance of a level-set crossing (relative distance of an eigenvalue to the axis /
#: unit circle); candidates are confirmed by a sigma_max evaluation, so loose is safe
_CROSSING_RTOL = 1e-4


def _gramian_c(A: np.ndarray, B: np.ndarray, dt: float) -> np.ndarray:
    """Controllability Gramian (callers balance the realization first)."""
    if dt:
        return sla.solve_discrete_lyapunov(A, B @ B.T)
    return sla.solve_continuous_lyapunov(A, -B @ B.T)


@small_dense_kernel(lambda sys, *a, **k: sys.nstates)
def h2norm(sys) -> float:
    """H2 norm from the controllability Gramian, Chen (4.21)-(4.22) / (4.79)-(4.80).

    Continuous: ``||G||_2^2 = tr(C Wc C')`` with ``A Wc + Wc A' + B B' = 0`` (inf if
    ``D != 0``). Discrete: ``tr(C Wc C' + D D')`` with ``A Wc A' - Wc + B B' = 0``.
    Returns ``inf`` for an unstable system. Units: those of the output per unit input
    intensity (continuous) or variance (discrete).
    """
    A, B, C, D = ssdata(sys)
    dt = timebase(sys)
    if not is_stable(A, dt):
        return math.inf
    if not dt and np.any(D):
        return math.inf
    if A.shape[0] == 0:
        return float(np.sqrt(np.sum(D**2))) if dt else 0.0
    A, B, C, _ = balance_states(A, B, C)  # diagonal scaling: same norm, better conditioning
    W = _gramian_c(A, B, dt)
    val = np.trace(C @ W @ C.T) + (np.sum(D**2) if dt else 0.0)
    return float(np.sqrt(max(val, 0.0)))


class SigmaEvaluator:
    """``σ_max(G(s))`` at many points ``s``: modal form when the eigenvectors of ``A`` are well
    conditioned (``O(n p m)`` per point after one eigendecomposition), LU solves otherwise.

    Parameters
    ----------
    A, B, C, D : arrays (n, n), (n, m), (p, n), (p, m)
    """

    def __init__(self, A, B, C, D):
        self.A, self.B, self.C, self.D = A, B, C, D
        self.modal = False
        n = A.shape[0]
        if n:
            lam, V = np.linalg.eig(A)
            if np.linalg.cond(V) < 1e8:
                self.lam, self.CV, self.VB = lam, C @ V, np.linalg.solve(V, B)
                self.modal = True

    def __call__(self, s) -> np.ndarray:
        """``σ_max(G(s_k))`` for the complex points ``s`` (array (k,)); ``inf`` at poles."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        if self.A.shape[0] == 0:
            return np.full(s.size, float(np.linalg.norm(self.D, 2)) if self.D.size else 0.0)
        if self.modal:
            out = np.empty(s.size)
            for k0 in range(0, s.size, 2048):  # bounded memory for long sweeps
                sk = s[k0:k0 + 2048]
                with np.errstate(divide="ignore", invalid="ignore"):
                    G = np.einsum("il,zl,lj->zij", self.CV, 1.0 / (sk[:, None] - self.lam[None, :]),
                                  self.VB) + self.D[None]
                    out[k0:k0 + sk.size] = np.linalg.norm(G, 2, axis=(1, 2))
            return np.where(np.isfinite(out), out, np.inf)
        return np.array([sigma_max(self.A, self.B, self.C, self.D, sk) for sk in s])


def sigma_max(A, B, C, D, s: complex) -> float:
    """``σ_max(C (sI − A)^-1 B + D)`` at one complex point (``inf`` at a pole)."""
    n = A.shape[0]
    if n == 0:
        G = D
    else:
        try:
            G = C @ np.linalg.solve(s * np.eye(n) - A, B) + D
        except np.linalg.LinAlgError:
            return math.inf
    return float(np.linalg.norm(G, 2)) if G.size else 0.0


def _balanced(A, B, C, dt: float):
    """Diagonally scaled and, when well conditioned, Lyapunov-balanced realization (same
    transfer function; the Hamiltonian's eigenvalues are then computed accurately)."""
    A, B, C, _ = balance_states(A, B, C)
    # balance_states fixes the states' scales only relative to each other; their common factor
    # c (B/c, C c: same G) is set here so that ||B|| = ||C|| (to a power of two). Without it a
    # lifted loop came out with ||B|| ~ 1e-7, ||C|| ~ 2e9 and, when the Lyapunov balancing below
    # is skipped (non-minimal), the pencil's C' C gam / (gam^2 - D D') block (~1e18) left no
    # finite unit-circle eigenvalue: hinfnorm returned the pole-grid bound, 1.6 % low.
    nb, nc = float(np.linalg.norm(B)), float(np.linalg.norm(C))
    if nb > 0 and nc > 0:
        c = 2.0 ** np.round(0.5 * np.log2(nb / nc))
        B, C = B / c, C * c
    n = A.shape[0]
    try:
        if dt:
            Wc = sla.solve_discrete_lyapunov(A, B @ B.T)
            Wo = sla.solve_discrete_lyapunov(A.T, C.T @ C)
        else:
            Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
            Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
        Lc = sla.cholesky(0.5 * (Wc + Wc.T) + 1e-300 * np.eye(n), lower=True)
        Lo = sla.cholesky(0.5 * (Wo + Wo.T) + 1e-300 * np.eye(n), lower=True)
        U, s, Vt = np.linalg.svd(Lo.T @ Lc)
        if not np.all(np.isfinite(s)) or s[-1] <= 1e-7 * s[0]:
            return A, B, C  # nearly non-minimal: balancing would be ill conditioned
        r = 1.0 / np.sqrt(s)
        T = Lc @ Vt.T * r[None, :]          # x = T xb
        Ti = (r[:, None] * U.T) @ Lo.T      # xb = Ti x
        return Ti @ A @ T, Ti @ B, C @ T
    except (np.linalg.LinAlgError, ValueError, sla.LinAlgError):
        return A, B, C


def _pole_grid_c(lam: np.ndarray) -> np.ndarray:
    """Frequencies (rad/s) around every pole: ``0``, ``|λ|``, ``ω_d``, ``ω_d ± k |Re λ|``."""
    w = [0.0]
    for l in lam:
        mag, wd, sg = abs(l), abs(l.imag), abs(l.real)
        w.append(mag)
        if wd > 0:
            w.extend(wd + sg * np.array([-2.0, -1.0, -0.5, -0.2, 0.0, 0.2, 0.5, 1.0, 2.0]))
    w = np.abs(np.asarray(w))
    return np.unique(w[np.isfinite(w)])


def _pole_grid_d(lam: np.ndarray) -> np.ndarray:
    """Angles (rad/sample) around every pole of a discrete system, in ``[0, π]``."""
    th = [0.0, math.pi]
    for l in lam:
        if abs(l) == 0:
            continue
        t, sg = abs(float(np.angle(l))), -math.log(abs(l))
        th.extend(t + sg * np.array([-2.0, -1.0, -0.5, -0.2, 0.0, 0.2, 0.5, 1.0, 2.0]))
    th = np.clip(np.abs(np.asarray(th)), 0.0, math.pi)
    return np.unique(th)


def _crossings_c(A, B, C, D, gam: float) -> np.ndarray:
    """Candidate frequencies ``ω ≥ 0`` where a singular value of ``G(jω)`` may equal ``gam``."""
    p, m = D.shape
    R = gam**2 * np.eye(m) - D.T @ D
    Sm = gam**2 * np.eye(p) - D @ D.T
    Ri = np.linalg.inv(R)
    Ah = A + B @ Ri @ D.T @ C
    H = np.block([[Ah, B @ Ri @ B.T], [-C.T @ np.linalg.solve(Sm, C) * gam**2, -Ah.T]])
    lam = np.linalg.eigvals(H)
    hn = np.linalg.norm(H, 1)
    near = np.abs(lam.real) <= _CROSSING_RTOL * np.abs(lam) + 1e-12 * hn
    return np.unique(np.abs(lam[near].imag))


def _crossings_d(A, B, C, D, gam: float) -> np.ndarray:
    """Candidate angles ``θ ∈ [0, π]`` where a singular value of ``G(e^{jθ})`` may equal
    ``gam`` (unit-circle eigenvalues of the symplectic pencil, see :func:`hinfnorm`)."""
    n, p = A.shape[0], C.shape[0]
    I = np.eye(n)
    Sm = gam**2 * np.eye(p) - D @ D.T
    Ux = np.linalg.solve(Sm, gam * C)
    Up = np.linalg.solve(Sm, D @ B.T)
    Vx = D.T @ Ux / gam
    Vp = (B.T + D.T @ Up) / gam
    Lm = np.block([[A + B @ Vx, B @ Vp], [np.zeros((n, n)), I]])
    Rm = np.block([[I, np.zeros((n, n))], [C.T @ Ux, A.T + C.T @ Up]])
    lam = sla.eigvals(Lm, Rm)
    lam = lam[np.isfinite(lam)]
    on = lam[np.abs(np.abs(lam) - 1.0) <= _CROSSING_RTOL]
    return np.unique(np.abs(np.angle(on)))


def _level_set(points, crossings, lam, tol: float, floor: float = 0.0,
               x_floor: float = math.inf) -> tuple[float, float]:
    """Level-set iteration common to both time bases.

    ``points(x) -> σ_max`` at grid coordinates ``x`` (ω or θ), ``crossings(γ) -> x`` the
    candidate crossing coordinates, ``lam`` the initial grid, ``floor`` a known value of
    ``σ_max`` (``||D||`` at ``x_floor = ∞``). Returns ``(γ_lb, x_peak)`` with ``γ_lb`` a measured
    ``σ_max`` and no confirmed crossing above ``(1 + 2 tol) γ_lb``.
    """
    vals = points(lam)
    k = int(np.argmax(vals))
    glb, xpk = float(vals[k]), float(lam[k])
    if floor > glb:
        glb, xpk = float(floor), float(x_floor)
    if not np.isfinite(glb):
        return math.inf, xpk
    if glb == 0:
        return 0.0, 0.0
    for _ in range(100):
        gam = (1.0 + 2.0 * tol) * glb
        x = crossings(gam)
        if x.size == 0:
            break
        pts = np.concatenate([x, 0.5 * (x[:-1] + x[1:])]) if x.size > 1 else x
        vals = points(pts)
        k = int(np.argmax(vals))
        if vals[k] <= glb * (1.0 + tol):
            if vals[k] > glb:
                glb, xpk = float(vals[k]), float(pts[k])
            break
        glb, xpk = float(vals[k]), float(pts[k])
    return glb, xpk


@small_dense_kernel(lambda sys, *a, **k: 2 * sys.nstates)
def hinfnorm(sys, tol: float = 1e-8) -> tuple[float, float]:
    """H∞ norm and the frequency of its peak.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous (``dt = 0``) or discrete (``dt > 0``) system.
    tol : float
        Relative accuracy: the true norm lies in ``[γ, (1 + 2 tol) γ]``.

    Returns
    -------
    gamma : float
        ``max_ω σ_max(G(jω))`` (a measured value at the returned frequency), ``inf`` for an
        unstable system.
    omega : float
        Peak frequency in rad/s (discrete: rad/sample divided by ``dt``); ``nan`` if unstable.
    """
    A, B, C, D = ssdata(sys)
    dt = timebase(sys)
    if not is_stable(A, dt):
        return math.inf, math.nan
    dnorm = float(np.linalg.norm(D, 2)) if D.size else 0.0
    if A.shape[0] == 0 or B.shape[1] == 0 or C.shape[0] == 0:
        return dnorm, 0.0
    A, B, C = _balanced(A, B, C, dt)
    ev = SigmaEvaluator(A, B, C, D)
    lam = np.linalg.eigvals(A)
    if dt:
        g, th = _level_set(lambda t: ev(np.exp(1j * np.asarray(t))),
                           lambda gam: _crossings_d(A, B, C, D, gam), _pole_grid_d(lam), tol)
        return g, th / dt
    return _level_set(lambda w: ev(1j * np.asarray(w)), lambda gam: _crossings_c(A, B, C, D, gam),
                      _pole_grid_c(lam), tol, floor=dnorm)
