"""Guaranteed-cost analysis (Theorem 5) and output-feedback synthesis (eqs. (11)–(13),
steps 1–6) of Conway & Horowitz, "A μ-synthesis approach to guaranteed cost control in
track-following servos".

For ``||L H^Δ R||²_2 < γ`` over all Δ_k^{AB}, Δ_k^{CD} in the structured sets, Theorem 5
asks for block-diagonal scalings F_k^{AB} ∈ S^{AB}, F_k^{CD} ∈ S^{CD} and P_k, G_k, W_k with
(8a) γ > (1/N) Σ tr W_k and the LMIs (8b), (8c) for k = 0..N-1 (P_N = P_0). When
E¹³_k = 0 (resp. L E²³_k = 0) the uncertainty does not enter that inequality and (8c)
(resp. (8b)) is replaced by its 2nd–4th block rows/columns — Lemma 2's (1c) (resp. (1b)) —
which is exact and smaller (section 2.2). The per-output guaranteed RMS values are
``sqrt(diag((1/N) Σ W_k))`` (Table 2).

Synthesis uses the generalized Lyapunov shaping change of variables (11)
(G̃_k = [[X_k, I], [Z_k, Y_k]], P̃_k = [[P¹_k, P²_k], [•, P³_k]], Â, B̂, Ĉ, D̂), which makes
(8b)–(8c) affine once either the scalings F are fixed (step 3) or Y_k (and B̂_k, D̂_k where
D³¹_k ≠ 0) are fixed (step 4). The controller follows from (12) N_k M_k = Z_k − Y_k X_k and
(13).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SynthesisError
from . import _lmi
from .riccati import periodic_h2_riccati
from .system import PeriodicSS
from .uncertain import ClosedLoopLFT, UncertainPeriodicSS, close_uncertain_loop

__all__ = ["gc_analysis", "gc_synthesis_step", "reconstruct_controller", "GCResult",
           "balance_plant", "gcsyn_full"]

log = logging.getLogger(__name__)


# ---------------------------------------------------------------------------------------
# tiny algebra where ``None`` is a structural zero (keeps cvxpy products affine)
def _iszero(a) -> bool:
    return a is None or (isinstance(a, np.ndarray) and not np.any(a))


def _mm(*fs):
    if any(_iszero(f) for f in fs):
        return None
    out = fs[0]
    for f in fs[1:]:
        out = out @ f
    return out


def _ad(shape, *terms):
    terms = [t for t in terms if not _iszero(t)]
    if not terms:
        return np.zeros(shape)
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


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


# ---------------------------------------------------------------------------------------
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


# ---------------------------------------------------------------------------------------
def _active_meas(d) -> np.ndarray:
    M = np.hstack([d["C3"], d["D31"], d["D32"]])
    return np.flatnonzero(np.any(M != 0, axis=1))


def gc_synthesis_step(Pu: UncertainPeriodicSS, L=None, R=None, F_fixed=None, fixed=None,
                      eps: float = 1e-8) -> dict:
    """One convex synthesis step: Theorem 5 with the change of variables (11).

    Exactly one of ``F_fixed`` (step 3: ``{"AB": [...], "CD": [...]}``) or ``fixed``
    (step 4: ``{"Y": [...], "Bh": [...], "Dh": [...]}`` — Y_k for all k, B̂_k/D̂_k only
    where D³¹_k ≠ 0) may be given; with neither and no uncertainty this is the nominal
    periodic H2 synthesis by Lemma 2 (Oliveira et al. 2002).

    Returns a dict with the variable values (``X, Y, Z, Ah, Bh, Ch, Dh, W, F_AB, F_CD``),
    ``rms``/``total`` guaranteed costs, ``time`` and LMI ``sizes``.
    """
    import cvxpy as cp

    N, n, nd = Pu.N, Pu.nstates, Pu.nd
    ny, nu = Pu.nmeas, Pu.ncon
    L, R = _weights(L, R, Pu.nz, Pu.nw)
    nz, nw = L.shape[0], R.shape[1]
    nx = 2 * n
    if F_fixed is not None and fixed is not None:
        raise SynthesisError("gc_synthesis_step: fix either the scalings or (Y, B̂, D̂), not both")
    parts = [Pu.parts(k) for k in range(N)]
    if nd > 0 and F_fixed is None and fixed is None:
        if any(np.any(d["B1"]) or np.any(d["D31"]) for d in parts) or \
           any(np.any(L @ d["D21"]) for d in parts):
            raise SynthesisError("gc_synthesis_step: with uncertainty, fix the scalings (step 3) "
                                 "or Y, B̂, D̂ (step 4)")
    X = [cp.Variable((n, n), name=f"X{k}") for k in range(N)]
    Z = [cp.Variable((n, n), name=f"Z{k}") for k in range(N)]
    P1 = [cp.Variable((n, n), symmetric=True, name=f"P1_{k}") for k in range(N)]
    P2 = [cp.Variable((n, n), name=f"P2_{k}") for k in range(N)]
    P3 = [cp.Variable((n, n), symmetric=True, name=f"P3_{k}") for k in range(N)]
    Ah = [cp.Variable((n, n), name=f"Ah{k}") for k in range(N)]
    Ch = [cp.Variable((nu, n), name=f"Ch{k}") for k in range(N)]
    W = [cp.Variable((nz, nz), symmetric=True, name=f"W{k}") for k in range(N)]
    Y = fixed["Y"] if fixed is not None else [cp.Variable((n, n), name=f"Y{k}") for k in range(N)]
    Bh, Dh, Bv, Dv, acts = [], [], [], [], []
    for k, d in enumerate(parts):
        act = _active_meas(d)
        acts.append(act)
        S = np.eye(ny)[act]                        # (na, ny) selector of the measured rows
        fB = fixed["Bh"][k] if fixed is not None and fixed.get("Bh") and fixed["Bh"][k] is not None else None
        fD = fixed["Dh"][k] if fixed is not None and fixed.get("Dh") and fixed["Dh"][k] is not None else None
        if act.size == 0:
            Bh.append(np.zeros((n, ny)))
            Dh.append(np.zeros((nu, ny)))
            Bv.append(None)
            Dv.append(None)
            continue
        if fB is None:
            v = cp.Variable((n, act.size), name=f"Bh{k}")
            Bv.append(v)
            Bh.append(v @ S)
        else:
            Bv.append(None)
            Bh.append(np.asarray(fB))
        if fD is None:
            v = cp.Variable((nu, act.size), name=f"Dh{k}")
            Dv.append(v)
            Dh.append(v @ S)
        else:
            Dv.append(None)
            Dh.append(np.asarray(fD))
    FAB, FCD, cons = [], [], []
    I = np.eye(n)
    for k, d in enumerate(parts):
        kn = (k + 1) % N
        Yn = Y[kn]
        full_c = nd > 0 and (np.any(d["B1"]) or np.any(d["D31"]))
        full_b = nd > 0 and (np.any(L @ d["D21"]) or (np.any(d["D31"]) and np.any(L @ d["D23"])))
        if F_fixed is not None:
            fab = F_fixed["AB"][k] if full_c else None
            fcd = F_fixed["CD"][k] if full_b else None
            if (full_c and fab is None) or (full_b and fcd is None):
                raise SynthesisError(f"gc_synthesis_step: missing fixed scaling at k={k}")
        else:
            fab = _lmi.blockdiag_var(Pu.blocks, f"FAB{k}_")[0] if full_c else None
            fcd = _lmi.blockdiag_var(Pu.blocks, f"FCD{k}_")[0] if full_b else None
        FAB.append(fab)
        FCD.append(fcd)
        A, B1, B2, B3 = d["A"], d["B1"], d["B2"], d["B3"]
        C1, C2, C3 = d["C1"], d["C2"], d["C3"]
        Gt = cp.bmat([[X[k], I], [Z[k], Y[k]]])
        Pt = cp.bmat([[P1[k], P2[k]], [P2[k].T, P3[k]]])
        Ptn = cp.bmat([[P1[kn], P2[kn]], [P2[kn].T, P3[kn]]])
        Mid = Gt + Gt.T - Pt
        AG = cp.bmat([[_ad((n, n), A @ X[k], _mm(B3, Ch[k])), _ad((n, n), A, _mm(B3, Dh[k], C3))],
                      [Ah[k], _ad((n, n), _mm(Yn, A), _mm(Bh[k], C3))]])
        BR = cp.vstack([_ad((n, Pu.nw), B2, _mm(B3, Dh[k], d["D32"])),
                        _ad((n, Pu.nw), _mm(Yn, B2), _mm(Bh[k], d["D32"]))]) @ R
        CG = L @ cp.hstack([_ad((Pu.nz, n), C2 @ X[k], _mm(d["D23"], Ch[k])),
                            _ad((Pu.nz, n), C2, _mm(d["D23"], Dh[k], C3))])
        DR = _ad((nz, nw), _mm(L, d["D22"], R), _mm(L, d["D23"], Dh[k], d["D32"], R))
        if nd > 0:
            E13 = _stack2(_ad((n, nd), B1, _mm(B3, Dh[k], d["D31"])),
                          _ad((n, nd), _mm(Yn, B1), _mm(Bh[k], d["D31"])), n, nd)
            LE23 = _ad((nz, nd), _mm(L, d["D21"]), _mm(L, d["D23"], Dh[k], d["D31"]))
            E11G = cp.hstack([_ad((nd, n), C1 @ X[k], _mm(d["D13"], Ch[k])),
                              _ad((nd, n), C1, _mm(d["D13"], Dh[k], C3))])
            E12R = _ad((nd, nw), _mm(d["D12"], R), _mm(d["D13"], Dh[k], d["D32"], R))
            E14 = _ad((nd, nd), d["D11"], _mm(d["D13"], Dh[k], d["D31"]))
        else:
            E13 = LE23 = E11G = E12R = E14 = None
        cons.append(_lmi.posdef(_lmi_b(full_b, fcd, W[k], E11G, E12R, _mm(E14, fcd), CG, DR,
                                       _mm(LE23, fcd), Mid, nd, nz, nx, nw), eps))
        cons.append(_lmi.posdef(_lmi_c(full_c, fab, Ptn, E11G, E12R, _mm(E14, fab), AG, BR,
                                       _mm(E13, fab), Mid, nd, nx, nw), eps))
    prob = cp.Problem(cp.Minimize(sum(cp.trace(w) for w in W) / N), cons)
    what = "guaranteed-cost synthesis step" + (" 3 (scalings fixed)" if F_fixed is not None else
                                               " 4 (Y fixed)" if fixed is not None else "")
    t = _lmi.solve(prob, what)
    value = lambda e: np.asarray(e) if isinstance(e, np.ndarray) else np.asarray(e.value)  # noqa: E731
    Wv = [w.value for w in W]
    rms, total = _summary(Wv, N)
    return {
        "X": [x.value for x in X], "Y": [value(y) for y in Y], "Z": [z.value for z in Z],
        "Ah": [a.value for a in Ah], "Bh": [value(b) for b in Bh], "Ch": [c.value for c in Ch],
        "Dh": [value(dd) for dd in Dh], "W": Wv,
        "F_AB": [None if f is None else value(f) for f in FAB],
        "F_CD": [None if f is None else value(f) for f in FCD],
        "rms": rms, "total": total, "time": t, "sizes": _lmi.sizes(prob), "status": prob.status,
        "D31_nonzero": [bool(np.any(d["D31"])) for d in parts],
    }


def _stack2(top, bottom, n, cols):
    """[top; bottom] with structural zeros; None if both are zero."""
    import cvxpy as cp

    if _iszero(top) and _iszero(bottom):
        return None
    t = np.zeros((n, cols)) if _iszero(top) else top
    b = np.zeros((n, cols)) if _iszero(bottom) else bottom
    return cp.vstack([t, b]) if not (isinstance(t, np.ndarray) and isinstance(b, np.ndarray)) else np.vstack([t, b])


def reconstruct_controller(Pu: UncertainPeriodicSS, sol: dict) -> PeriodicSS:
    """Controller from the synthesis variables by (12) N_k M_k = Z_k − Y_k X_k (balanced SVD
    split) and (13)."""
    N = Pu.N
    Ms, Ns = [], []
    for k in range(N):
        U, s, Vt = np.linalg.svd(sol["Z"][k] - sol["Y"][k] @ sol["X"][k])
        if s[-1] <= 1e-12 * max(s[0], 1e-300):
            raise SynthesisError(f"controller reconstruction: Z - YX is singular at k={k} "
                                 f"(condition {s[0] / max(s[-1], 1e-300):.3g})")
        r = np.sqrt(s)
        Ns.append(U * r)                 # N_k = U S^1/2
        Ms.append(r[:, None] * Vt)       # M_k = S^1/2 V^T
    AK, BK, CK, DK = [], [], [], []
    for k in range(N):
        d = Pu.parts(k)
        kn = (k + 1) % N
        X, Yn, Nn = sol["X"][k], sol["Y"][kn], Ns[kn]
        Mi = np.linalg.inv(Ms[k])
        Ah, Bh, Ch, Dh = sol["Ah"][k], sol["Bh"][k], sol["Ch"][k], sol["Dh"][k]
        Dk = Dh
        Ck = (Ch - Dk @ d["C3"] @ X) @ Mi
        Bk = np.linalg.solve(Nn, Bh - Yn @ d["B3"] @ Dk)
        Ak = np.linalg.solve(Nn, (Ah - Yn @ d["A"] @ X - Bh @ d["C3"] @ X
                                  - Yn @ d["B3"] @ (Ch - Dh @ d["C3"] @ X))) @ Mi
        AK.append(Ak)
        BK.append(Bk)
        CK.append(Ck)
        DK.append(Dk)
    return PeriodicSS(AK, BK, CK, DK, Pu.plant.dt)


# ---------------------------------------------------------------------------------------
@dataclass
class GCResult:
    """Result of :func:`periodic_gcsyn`.

    Attributes
    ----------
    K : PeriodicSS            controller (y -> u)
    CL : ClosedLoopLFT        uncertain closed loop in the form (2)
    cost : (nzL,) ndarray     guaranteed worst-case RMS of every weighted output
    total : float             guaranteed bound on the worst-case ℓ2 semi-norm
    history : list[dict]      one entry per convex step: step, iteration, rms, total, time, sizes
    analysis : dict           Theorem 5 analysis of the final (reconstructed) closed loop
    F : dict                  final scalings {"AB": [...], "CD": [...]} (balanced coordinates)
    continuation : list[dict] steps of a range continuation (:mod:`.continuation`), else None
    fraction : float          fraction of the plant's uncertainty ranges certified (1.0)
    """

    K: PeriodicSS
    CL: ClosedLoopLFT
    cost: np.ndarray
    total: float
    history: list = field(default_factory=list)
    analysis: dict | None = None
    K0: PeriodicSS | None = None
    F: dict | None = None
    continuation: list | None = None
    fraction: float = 1.0


def balance_plant(Pu: UncertainPeriodicSS, K0: PeriodicSS) -> UncertainPeriodicSS:
    """Periodic state coordinates x = T_k x̃ in which the nominal closed loop with K0 has
    identity plant-state covariance (T_k the Cholesky factor of its periodic covariance).

    The LMIs are invariant to this change of coordinates (inputs and outputs, hence the
    controller, are unchanged) but far better conditioned for lightly damped plants whose
    states span several decades (Conway example: 0.2 ... 600 nm).
    """
    n, N = Pu.nstates, Pu.N
    nom = close_uncertain_loop(Pu, K0).realize(None)
    if not nom.is_stable():
        raise SynthesisError("balance_plant: the initial controller does not stabilize the nominal plant")
    from .system import periodic_lyapunov
    Pc = periodic_lyapunov(nom.A, nom.B)
    T = []
    for k in range(N):
        T.append(_cov_factor(Pc[k % nom.N][:n, :n]))
    P = Pu.plant
    A = [np.linalg.solve(T[(k + 1) % N], P.A[k] @ T[k]) for k in range(N)]
    B = [np.linalg.solve(T[(k + 1) % N], P.B[k]) for k in range(N)]
    C = [P.C[k] @ T[k] for k in range(N)]
    # balance the uncertainty channels too: w∞_i -> w∞_i / s_i, z∞_i -> s_i z∞_i for every
    # block (exact: the scalar commutes with Δ) so that B¹ and C¹ have equal norms
    nd, D = Pu.nd, [d.copy() for d in P.D]
    if nd:
        off = 0
        for b in Pu.blocks:
            sl = slice(off, off + b)
            nb = max(np.linalg.norm(np.hstack([B[k][:, sl] for k in range(N)])), 1e-300)
            nc = max(np.linalg.norm(np.vstack([C[k][sl] for k in range(N)])), 1e-300)
            s = np.sqrt(nb / nc)
            for k in range(N):
                B[k][:, sl] /= s
                C[k][sl] *= s
                D[k][:, sl] /= s
                D[k][sl] *= s
            off += b
    Pt = PeriodicSS(A, B, C, D, P.dt)
    return UncertainPeriodicSS(Pt, Pu.blocks, Pu.nmeas, Pu.ncon, Pu.output_names,
                               Pu.input_names, Pu.delta_names)


def _block_scaling(tau, blocks) -> np.ndarray:
    """diag(τ_i I_m(i)) from one τ or one per uncertainty block (None: I)."""
    nd = int(sum(blocks))
    if tau is None:
        return np.eye(nd)
    t = np.asarray(tau, dtype=float).reshape(-1)
    if t.size == 1:
        t = np.repeat(t, len(blocks))
    if t.size != len(blocks) or np.any(~np.isfinite(t)) or np.any(t <= 0):
        raise SynthesisError(f"initial_scaling: one positive value or one per uncertainty "
                             f"({len(blocks)}), got {np.asarray(tau).tolist()!r}")
    return np.diag(np.repeat(t, blocks))


def _fixed_from(Pu: UncertainPeriodicSS, sol: dict) -> dict:
    nz31 = sol["D31_nonzero"]
    return {"Y": [np.asarray(y) for y in sol["Y"]],
            "Bh": [np.asarray(b) if nz else None for b, nz in zip(sol["Bh"], nz31)],
            "Dh": [np.asarray(d) if nz else None for d, nz in zip(sol["Dh"], nz31)]}


def _rec(history, step, it, res, extra=None):
    entry = {"step": step, "iteration": it, "rms": [float(v) for v in res["rms"]],
             "total": float(res["total"]), "time_s": float(res["time"]), "sizes": res["sizes"]}
    if extra:
        entry.update(extra)
    history.append(entry)
    log.info("step %s it %d: guaranteed total %.6g, per output %s (%.2f s)", step, it,
             entry["total"], np.array2string(np.asarray(entry["rms"]), precision=4), entry["time_s"])


def gcsyn_full(Pu: UncertainPeriodicSS, L=None, R=None, K0=None, max_iter=10, rtol=1e-3,
               eps=1e-8, tau_grid=None, balance: bool = True,
               initial_analysis: bool = True, initial_scaling=None) -> GCResult:
    """:func:`periodic_gcsyn` returning the full :class:`GCResult`.

    ``initial_analysis=False`` skips step 2 (the Theorem 5 analysis of K0) and initializes
    the scalings directly by the line search over F = τ·I (``tau_grid``, first feasible
    value) — for plants where K0 is known not to be robust (an H2 design of lightly damped
    modes under time-varying δ), which saves one infeasible LMI solve.
    """
    Pu_orig = Pu
    history: list[dict] = []
    t_start = time.perf_counter()
    Lw, Rw = _weights(L, R, Pu.nz, Pu.nw)
    # step 1
    if K0 is None:
        Pn = Pu.sample(None)
        Pw = PeriodicSS(Pn.A, [np.hstack([b[:, :Pu.nw] @ Rw, b[:, Pu.nw:]]) for b in Pn.B],
                        [np.vstack([Lw @ c[:Pu.nz], c[Pu.nz:]]) for c in Pn.C],
                        [np.block([[Lw @ dd[:Pu.nz, :Pu.nw] @ Rw, Lw @ dd[:Pu.nz, Pu.nw:]],
                                   [dd[Pu.nz:, :Pu.nw] @ Rw, dd[Pu.nz:, Pu.nw:]]]) for dd in Pn.D], Pn.dt)
        K0, _, c0 = periodic_h2_riccati(Pw, Pu.nmeas, Pu.ncon)
        history.append({"step": 1, "iteration": 0, "nominal_h2": float(c0), "time_s": 0.0})
    if balance:
        Pu = balance_plant(Pu, K0)
    if Pu.nd == 0:
        sol = gc_synthesis_step(Pu, Lw, Rw, eps=eps)
        _rec(history, 3, 1, sol)
    else:
        # step 2
        F = None
        first_s3 = None
        if initial_analysis:
            try:
                an = gc_analysis(close_uncertain_loop(Pu, K0), Lw, Rw, eps=eps)
                _rec(history, 2, 0, an)
                F = {"AB": an["F_AB"], "CD": an["F_CD"]}
            except SynthesisError as exc:
                log.info("step 2 infeasible with the initial controller (%s); line search on F = tau*I", exc)
        def line_search():
            """First feasible step 3 over F = τ·diag(τ_i) (balanced coordinates: τ ~ 1)."""
            base = _block_scaling(initial_scaling, Pu.blocks)
            for tau in (tau_grid if tau_grid is not None else (1.0, 0.1, 10.0, 0.01, 100.0, 1e-3, 1e3)):
                Ft = {"AB": [tau * base] * Pu.N, "CD": [tau * base] * Pu.N}
                try:
                    s = gc_synthesis_step(Pu, Lw, Rw, F_fixed=Ft, eps=eps)
                except SynthesisError as exc:
                    log.info("initial scaling tau = %g: %s", tau, exc)
                    continue
                s["tau"] = float(tau)
                s["initial_scaling"] = np.diag(Ft["AB"][0]).tolist()
                return Ft, s
            raise SynthesisError("periodic_gcsyn: no robustly stabilizing controller found for any "
                                 "initial scaling F = tau*I (uncertainty too large?)")

        if F is None:
            F, first_s3 = line_search()
        sol = None
        prev = np.inf
        for it in range(1, max_iter + 1):
            if it == 1 and first_s3 is not None:   # the line search already solved this step 3
                s3 = first_s3
                _rec(history, 3, it, s3, {"initial_scaling_tau": s3["tau"],
                                          "initial_scaling": s3["initial_scaling"]})
            else:
                try:
                    s3 = gc_synthesis_step(Pu, Lw, Rw, F_fixed=F, eps=eps)
                except SynthesisError as exc:
                    if sol is not None:  # numerical failure later on: keep the last cycle
                        log.info("step 3 failed (%s); keeping the previous cycle", exc)
                        break
                    # the analysis' scalings were feasible for K0 but not for step 3 (a
                    # numerical failure near the boundary): initialize by the line search
                    log.info("step 3 with the step-2 scalings failed (%s); line search", exc)
                    F, s3 = line_search()
                    _rec(history, 3, it, s3, {"initial_scaling_tau": s3["tau"],
                                              "initial_scaling": s3["initial_scaling"]})
                else:
                    _rec(history, 3, it, s3)
            try:
                s4 = gc_synthesis_step(Pu, Lw, Rw, fixed=_fixed_from(Pu, s3), eps=eps)
            except SynthesisError as exc:  # numerical failure of step 4: keep step 3
                log.info("step 4 failed (%s); keeping step 3", exc)
                s4 = s3
            else:
                _rec(history, 4, it, s4)
            if s4["total"] > s3["total"]:
                s4 = s3
            F = {"AB": s4["F_AB"], "CD": s4["F_CD"]}
            sol = s4
            if prev - s4["total"] <= rtol * s4["total"]:
                break
            prev = s4["total"]
    K = reconstruct_controller(Pu, sol)
    cl = close_uncertain_loop(Pu_orig, K)
    nominal = cl.realize(None)
    if not nominal.is_stable():
        raise SynthesisError(f"periodic_gcsyn: reconstructed controller does not stabilize the nominal "
                             f"plant (spectral radius {nominal.spectral_radius():.6g})")
    history.append({"step": 6, "iteration": len(history), "total_time_s": time.perf_counter() - t_start,
                    "controller_spectral_radius": float(nominal.spectral_radius())})
    F_final = {"AB": sol.get("F_AB"), "CD": sol.get("F_CD")} if Pu.nd else None
    return GCResult(K=K, CL=cl, cost=np.asarray(sol["rms"]), total=float(sol["total"]),
                    history=history, K0=K0, F=F_final)
