"""One convex step of the guaranteed-cost output-feedback synthesis of Conway & Horowitz
(Theorem 5 with the generalized Lyapunov shaping change of variables (11); steps 3 and 4 of
the methodology in :mod:`.gcsyn`) and the controller reconstruction (12)–(13).

With G̃_k = [[X_k, I], [Z_k, Y_k]], P̃_k = [[P¹_k, P²_k], [•, P³_k]] and the controller
variables Â, B̂, Ĉ, D̂, the inequalities (8b)–(8c) are affine once either the scalings F are
fixed (step 3) or Y_k (and B̂_k, D̂_k where D³¹_k ≠ 0) are fixed (step 4). The controller
follows from (12) N_k M_k = Z_k − Y_k X_k and (13).
"""

from __future__ import annotations

import numpy as np

from ..errors import SynthesisError
from . import _lmi
from ._lmi import ad as _ad, mm as _mm, stack2 as _stack2
from .gcanalysis import _lmi_b, _lmi_c, _summary, _weights
from .system import PeriodicSS
from .uncertain import UncertainPeriodicSS

__all__ = ["gc_synthesis_step", "reconstruct_controller"]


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
        for fix, rows, name, var, mat in ((fB, n, "Bh", Bv, Bh), (fD, nu, "Dh", Dv, Dh)):
            if fix is None:  # free on the measured rows only
                v = cp.Variable((rows, act.size), name=f"{name}{k}")
                var.append(v)
                mat.append(v @ S)
            else:
                var.append(None)
                mat.append(np.asarray(fix))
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
