"""Guaranteed-cost analysis of a periodic uncertain closed loop by Theorem 5 of Conway &
Horowitz, "A μ-synthesis approach to guaranteed cost control in track-following servos"
(step 2 of the methodology in :mod:`.gcsyn`).

For ``||L H^Δ R||²_2 < γ`` over all Δ_k^{AB}, Δ_k^{CD} in the structured sets, Theorem 5
asks for block-diagonal scalings F_k^{AB} ∈ S^{AB}, F_k^{CD} ∈ S^{CD} and P_k, G_k, W_k with
(8a) γ > (1/N) Σ tr W_k and the LMIs (8b), (8c) for k = 0..N-1 (P_N = P_0). When
E¹³_k = 0 (resp. L E²³_k = 0) the uncertainty does not enter that inequality and (8c)
(resp. (8b)) is replaced by its 2nd–4th block rows/columns — Lemma 2's (1c) (resp. (1b)) —
which is exact and smaller (section 2.2). The per-output guaranteed RMS values are
``sqrt(diag((1/N) Σ W_k))`` (Table 2). The block forms of (8b)/(8c) here are shared with the
synthesis step (:mod:`.gcstep`).
"""

from __future__ import annotations

import numpy as np

from ..errors import SynthesisError
from . import _lmi
from ._lmi import mm as _mm
from .uncertain import ClosedLoopLFT

__all__ = ["gc_analysis", "COV_FLOOR"]


def _lmi_b(full: bool, F, W, E21G, E22R, E24F, LCG, LDR, LE23F, Mid, nd, nz, nx, nw):
    """(8b), or its rows/columns 2–4 (= (1b)) when ``full`` is False."""
    if full:
        return _lmi.symblock([[F, None, E21G, E22R, E24F], [W, LCG, LDR, LE23F], [Mid, None, None],
                              [np.eye(nw), None], [F]], [nd, nz, nx, nw, nd])
    return _lmi.symblock([[W, LCG, LDR], [Mid, None], [np.eye(nw)]], [nz, nx, nw])


def _lmi_c(full: bool, F, Pn, E11G, E12R, E14F, AG, BR, E13F, Mid, nd, nx, nw):
    """(8c), or its rows/columns 2–4 (= (1c)) when ``full`` is False."""
    if full:
        return _lmi.symblock([[F, None, E11G, E12R, E14F], [Pn, AG, BR, E13F], [Mid, None, None],
                              [np.eye(nw), None], [F]], [nd, nx, nx, nw, nd])
    return _lmi.symblock([[Pn, AG, BR], [Mid, None], [np.eye(nw)]], [nx, nx, nw])


def _tol_nonzero(M, scale=1.0) -> bool:
    return bool(np.any(np.abs(M) > 1e-12 * max(scale, 1.0)))


def _weights(L, R, nz, nw):
    L = np.eye(nz) if L is None else np.atleast_2d(np.asarray(L, dtype=float))
    R = np.eye(nw) if R is None else np.atleast_2d(np.asarray(R, dtype=float))
    if L.shape[1] != nz:
        raise SynthesisError(f"output weight L has {L.shape[1]} columns, the plant has {nz} performance outputs")
    if R.shape[0] != nw:
        raise SynthesisError(f"input weight R has {R.shape[0]} rows, the plant has {nw} disturbances")
    return L, R


def _summary(W, N):
    Wm = sum(W) / N
    d = np.clip(np.diag(Wm), 0.0, None)
    return np.sqrt(d), float(np.sqrt(max(np.trace(Wm), 0.0)))


#: Relative eigenvalue floor of the covariances used as balancing coordinates (see
#: :func:`_cov_factor`).
COV_FLOOR = 1e-6


def _cov_factor(S: np.ndarray, floor: float = COV_FLOOR) -> np.ndarray:
    """Cholesky factor T (T Tᵀ = S + floor·λ_max(S)·I) of a state covariance.

    A closed-loop covariance is structurally singular whenever a state is known exactly
    (e.g. a microactuator driven only by the known control: its estimation error has zero
    variance), and its tiny eigenvalues carry no relative accuracy. Any invertible T is an
    exact change of coordinates, so the floor only bounds cond(T) ≤ 1/sqrt(floor) — without
    it T⁻¹ has entries ~1e6 and Clarabel fails on the Theorem 5 LMIs.
    """
    S = 0.5 * (S + S.T)
    n = S.shape[0]
    lam = max(float(np.max(np.linalg.eigvalsh(S))) if n else 0.0, 1e-300)
    return np.linalg.cholesky(S + floor * lam * np.eye(n))


def _balance_closed_loop(cl: ClosedLoopLFT) -> ClosedLoopLFT:
    """Closed-loop state coordinates with identity nominal covariance (x = T_k x̃); the
    Theorem 5 LMIs are invariant to it but much better conditioned."""
    nom = cl.realize(None)
    if not nom.is_stable():
        return cl
    from .system import periodic_lyapunov
    Pc = periodic_lyapunov(nom.A, nom.B)
    T = []
    for S in Pc:
        T.append(_cov_factor(S))
    N = cl.N
    Ti = [np.linalg.inv(T[(k + 1) % N]) for k in range(N)]
    return ClosedLoopLFT(
        A=[Ti[k] @ cl.A[k] @ T[k] for k in range(N)], E13=[Ti[k] @ cl.E13[k] for k in range(N)],
        B=[Ti[k] @ cl.B[k] for k in range(N)], E11=[cl.E11[k] @ T[k] for k in range(N)],
        E14=cl.E14, E12=cl.E12, C=[cl.C[k] @ T[k] for k in range(N)], E23=cl.E23, D=cl.D,
        blocks=cl.blocks, dt=cl.dt)


def gc_analysis(cl: ClosedLoopLFT, L=None, R=None, eps: float = 1e-8, F_fixed=None) -> dict:
    """Guaranteed-cost analysis of a closed loop by Theorem 5 (step 2 of the methodology).

    Parameters
    ----------
    cl : ClosedLoopLFT
        Closed loop in the form (2) (:func:`close_uncertain_loop`).
    L, R : arrays, optional
        Output (nzL, nz) and input (nw, nwR) weights; identity by default.
    eps : float
        Margin for the strict inequalities.
    F_fixed : dict, optional
        ``{"AB": [...], "CD": [...]}`` scalings to hold fixed (pure performance analysis).

    Returns
    -------
    dict with ``rms`` (nzL,) guaranteed RMS per weighted output, ``total`` (the bound on
    the ℓ2 semi-norm), ``W``, ``P``, ``G``, ``F_AB``, ``F_CD`` (lists over k, None where the
    reduced form was used), ``time`` (s) and ``sizes`` (LMI sizes).
    """
    import cvxpy as cp

    cl = _balance_closed_loop(cl)
    N, nd, nx = cl.N, cl.nd, cl.A[0].shape[0]
    nz0, nw0 = cl.C[0].shape[0], cl.B[0].shape[1]
    L, R = _weights(L, R, nz0, nw0)
    nz, nw = L.shape[0], R.shape[1]
    P = [cp.Variable((nx, nx), symmetric=True, name=f"P{k}") for k in range(N)]
    G = [cp.Variable((nx, nx), name=f"G{k}") for k in range(N)]
    W = [cp.Variable((nz, nz), symmetric=True, name=f"W{k}") for k in range(N)]
    FAB, FCD, cons = [], [], []
    for k in range(N):
        full_c = nd > 0 and _tol_nonzero(cl.E13[k])
        full_b = nd > 0 and _tol_nonzero(L @ cl.E23[k])
        if F_fixed is not None:
            fab = F_fixed["AB"][k] if full_c else None
            fcd = F_fixed["CD"][k] if full_b else None
        else:
            fab = _lmi.blockdiag_var(cl.blocks, f"FAB{k}_")[0] if full_c else None
            fcd = _lmi.blockdiag_var(cl.blocks, f"FCD{k}_")[0] if full_b else None
        FAB.append(fab)
        FCD.append(fcd)
        Mid = G[k] + G[k].T - P[k]
        Pn = P[(k + 1) % N]
        cons.append(_lmi.posdef(_lmi_b(
            full_b, fcd, W[k], _mm(cl.E11[k], G[k]), _mm(cl.E12[k], R), _mm(cl.E14[k], fcd),
            _mm(L, cl.C[k], G[k]), _mm(L, cl.D[k], R), _mm(L, cl.E23[k], fcd), Mid, nd, nz, nx, nw), eps))
        cons.append(_lmi.posdef(_lmi_c(
            full_c, fab, Pn, _mm(cl.E11[k], G[k]), _mm(cl.E12[k], R), _mm(cl.E14[k], fab),
            _mm(cl.A[k], G[k]), _mm(cl.B[k], R), _mm(cl.E13[k], fab), Mid, nd, nx, nw), eps))
    prob = cp.Problem(cp.Minimize(sum(cp.trace(w) for w in W) / N), cons)
    t = _lmi.solve(prob, "guaranteed-cost analysis (Theorem 5)")
    Wv = [w.value for w in W]
    rms, total = _summary(Wv, N)
    val = lambda f: None if f is None or isinstance(f, np.ndarray) else np.asarray(f.value)  # noqa: E731
    return {"rms": rms, "total": total, "W": Wv, "P": [p.value for p in P], "G": [g.value for g in G],
            "F_AB": [val(f) if F_fixed is None else f for f in FAB],
            "F_CD": [val(f) if F_fixed is None else f for f in FCD],
            "time": t, "sizes": _lmi.sizes(prob), "status": prob.status}
