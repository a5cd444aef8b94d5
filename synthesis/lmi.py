"""LMI synthesis of H2 and H-infinity output feedback (cvxpy + Clarabel).

The linearizing change of variables of Scherer, Gahinet & Chilali (1997) (Gahinet &
Apkarian 1994 for H-infinity): with ``P = [[X, N], [N', *]]``, ``P^-1 = [[Y, M], [M', *]]``,
``Pi = [[Y, I], [M', 0]]`` the closed-loop data become affine in ``(X, Y, Ah, Bh, Ch, Dh)``::

    Pbold = [[Y, I], [I, X]]
    Abold = [[A Y + B2 Ch, A + B2 Dh C2], [Ah, X A + Bh C2]]
    Bbold = [[B1 + B2 Dh D21], [X B1 + Bh D21]]
    Cbold = [C1 Y + D12 Ch, C1 + D12 Dh C2],   Dbold = D11 + D12 Dh D21

Continuous H-infinity:  [[Abold + Abold', Bbold, Cbold'], [*, -g I, Dbold'], [*, *, -g I]] < 0
Discrete H-infinity:    [[Pbold, Abold, Bbold, 0], [*, Pbold, 0, Cbold'], [*, *, g I, Dbold'],
                         [*, *, *, g I]] > 0
Continuous H2:          [[Abold + Abold', Bbold], [*, -I]] < 0, [[W, Cbold], [*, Pbold]] > 0, Dbold = 0
Discrete H2:            [[Pbold, Abold, Bbold], [*, Pbold, 0], [*, *, I]] > 0,
                        [[W, Cbold, Dbold], [*, Pbold, 0], [*, *, I]] > 0
minimizing ``g`` or ``trace(W)``; then, with ``M = I``, ``N = I - X Y``::

    DK = Dh,  CK = Ch - DK C2 Y,  BK = N^-1 (Bh - X B2 DK),
    AK = N^-1 (Ah - X (A + B2 DK C2) Y - N BK C2 Y - X B2 CK)

The H-infinity solve is done twice: minimize ``g``, then at ``g = (1 + backoff) g_opt``
maximize the margin ``t`` in ``[[Y, I], [I, X]] >= t I`` (bounded ``X``, ``Y``) so that
``I - XY`` is well conditioned for the reconstruction. ``D22 != 0`` is handled by the loop
shift, signals and states are scaled first (as for the Riccati methods).

The returned ``gamma`` is the closed-loop norm recomputed from the reconstructed controller
(:func:`synthesis.analysis.hinfnorm` / :func:`~synthesis.analysis.h2norm`).
"""

from __future__ import annotations

import control as ct
import numpy as np

from ._lti import closed_loop, loop_shift_d22, partition, scale_plant, signal_names, ssdata, timebase
from .errors import SynthesisError
from .result import SynthesisInfo, SynthesisResult

__all__ = ["h2syn_lmi", "hinfsyn_lmi"]


def _sym(M):
    return (M + M.T) / 2


def _setup(P, nmeas, ncon):
    import cvxpy as cp

    part = partition(P, nmeas, ncon)
    dt = timebase(P)
    A, B, C, D = ssdata(P)
    D22 = part.split(B, C, D)[7]
    As, Bs, Cs, Ds, sc = scale_plant(A, B, C, D, part)
    B1, B2, C1, C2, D11, D12, D21, _ = part.split(Bs, Cs, Ds)
    n = part.n
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah = cp.Variable((n, n))
    Bh = cp.Variable((n, part.ny))
    Ch = cp.Variable((part.nu, n))
    Dh = cp.Variable((part.nu, part.ny))
    I = np.eye(n)
    Pb = cp.bmat([[Y, I], [I, X]])
    Ab = cp.bmat([[As @ Y + B2 @ Ch, As + B2 @ Dh @ C2], [Ah, X @ As + Bh @ C2]])
    Bb = cp.vstack([B1 + B2 @ Dh @ D21, X @ B1 + Bh @ D21])
    Cb = cp.hstack([C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2])
    Db = D11 + D12 @ Dh @ D21
    v = dict(X=X, Y=Y, Ah=Ah, Bh=Bh, Ch=Ch, Dh=Dh, Pb=Pb, Ab=Ab, Bb=Bb, Cb=Cb, Db=Db)
    mats = dict(A=As, B1=B1, B2=B2, C1=C1, C2=C2, D11=D11, D12=D12, D21=D21)
    return cp, part, dt, D22, sc, v, mats


def _solve(cp, prob, what):
    import warnings

    from fem.resources import require_lmi_memory

    require_lmi_memory(prob, what)  # refuse with the estimate rather than a MemoryError
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise SynthesisError(f"{what}: LMI solver failed ({exc})") from None
    if prob.status not in ("optimal", "optimal_inaccurate"):
        raise SynthesisError(f"{what}: LMI problem is {prob.status}")


def _reconstruct(v, mats, part):
    X, Y = v["X"].value, v["Y"].value
    Ah, Bh, Ch, Dh = v["Ah"].value, v["Bh"].value, v["Ch"].value, v["Dh"].value
    A, B2, C2 = mats["A"], mats["B2"], mats["C2"]
    N = np.eye(part.n) - X @ Y
    DK = Dh
    CK = Ch - DK @ C2 @ Y
    BK = np.linalg.solve(N, Bh - X @ B2 @ DK)
    AK = np.linalg.solve(N, Ah - X @ (A + B2 @ DK @ C2) @ Y - N @ BK @ C2 @ Y - X @ B2 @ CK)
    return AK, BK, CK, DK


def _finish(P, nmeas, ncon, part, sc, D22, Ak, Bk, Ck, Dk, name):
    Ak, Bk, Ck, Dk = sc.controller(Ak, Bk, Ck, Dk)
    Ak, Bk, Ck, Dk = loop_shift_d22(Ak, Bk, Ck, Dk, D22)
    _, u, _, y = signal_names(P, nmeas, ncon)
    K = ct.ss(Ak, Bk, Ck, Dk, P.dt, inputs=y, outputs=u, name=name)
    return K, closed_loop(P, K, nmeas, ncon)


def _hinf_constraints(cp, v, mats, part, dt, g, eps):
    Pb, Ab, Bb, Cb, Db = v["Pb"], v["Ab"], v["Bb"], v["Cb"], v["Db"]
    n2, nw, nz = 2 * part.n, part.nw, part.nz
    Iw, Iz = np.eye(nw), np.eye(nz)
    if dt:
        M = cp.bmat(
            [
                [Pb, Ab, Bb, np.zeros((n2, nz))],
                [Ab.T, Pb, np.zeros((n2, nw)), Cb.T],
                [Bb.T, np.zeros((nw, n2)), g * Iw, Db.T],
                [np.zeros((nz, n2)), Cb, Db, g * Iz],
            ]
        )
        return [_sym(M) >> eps * np.eye(2 * n2 + nw + nz)]
    M = cp.bmat([[Ab + Ab.T, Bb, Cb.T], [Bb.T, -g * Iw, Db.T], [Cb, Db, -g * Iz]])
    return [_sym(M) << -eps * np.eye(n2 + nw + nz), _sym(Pb) >> eps * np.eye(n2)]


def hinfsyn_lmi(P, nmeas: int, ncon: int, backoff: float = 1e-3, eps: float = 1e-8):
    """H-infinity output feedback by LMIs (continuous or discrete ``P``).

    Returns the :class:`~synthesis.result.SynthesisResult` ``(K, CL, gamma, info)`` with
    ``gamma = ||CL||_inf`` (recomputed) and ``info.gamma_bound`` the LMI optimum.
    ``backoff``: relative gamma relaxation of the second (conditioning) solve.
    """
    from .lti_norms import hinfnorm

    cp, part, dt, D22, sc, v, mats = _setup(P, nmeas, ncon)
    g = cp.Variable()
    cons = _hinf_constraints(cp, v, mats, part, dt, g, eps)
    _solve(cp, cp.Problem(cp.Minimize(g), cons), "hinfsyn_lmi (minimize gamma)")
    gopt = float(g.value)
    Xn = max(np.linalg.norm(v["X"].value, 2), np.linalg.norm(v["Y"].value, 2), 1.0)
    gfix = gopt * (1.0 + backoff)
    t = cp.Variable()
    n = part.n
    cons2 = _hinf_constraints(cp, v, mats, part, dt, gfix, eps)
    cons2 += [
        _sym(v["Pb"]) >> t * np.eye(2 * n),
        v["X"] << 100.0 * Xn * np.eye(n),
        v["Y"] << 100.0 * Xn * np.eye(n),
        t <= 1.0,
    ]
    keep = {k: v[k].value.copy() for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh")}
    try:
        _solve(cp, cp.Problem(cp.Maximize(t), cons2), "hinfsyn_lmi (conditioning)")
    except SynthesisError:
        for k, val in keep.items():  # keep the gamma-optimal point
            v[k].value = val
    K, CL = _finish(P, nmeas, ncon, part, sc, D22, *_reconstruct(v, mats, part), "K_hinf_lmi")
    gamma = hinfnorm(CL)[0]
    return SynthesisResult(K, CL, gamma, SynthesisInfo("lmi", "hinf", gamma, gamma_bound=gopt * sc.gain))


def h2syn_lmi(P, nmeas: int, ncon: int, eps: float = 1e-9):
    """H2 output feedback by LMIs (continuous or discrete ``P``); a
    :class:`~synthesis.result.SynthesisResult` ``(K, CL, gamma, info)``, ``gamma = ||CL||_2``."""
    from .lti_norms import h2norm

    cp, part, dt, D22, sc, v, mats = _setup(P, nmeas, ncon)
    Pb, Ab, Bb, Cb, Db = v["Pb"], v["Ab"], v["Bb"], v["Cb"], v["Db"]
    n2, nw, nz = 2 * part.n, part.nw, part.nz
    W = cp.Variable((nz, nz), symmetric=True)
    if dt:
        M1 = cp.bmat([[Pb, Ab, Bb], [Ab.T, Pb, np.zeros((n2, nw))], [Bb.T, np.zeros((nw, n2)), np.eye(nw)]])
        M2 = cp.bmat([[W, Cb, Db], [Cb.T, Pb, np.zeros((n2, nw))], [Db.T, np.zeros((nw, n2)), np.eye(nw)]])
        cons = [_sym(M1) >> eps * np.eye(2 * n2 + nw), _sym(M2) >> 0]
    else:
        if np.any(mats["D11"]):
            raise SynthesisError("continuous H2: D11 must be zero (infinite H2 norm otherwise)")
        M1 = cp.bmat([[Ab + Ab.T, Bb], [Bb.T, -np.eye(nw)]])
        M2 = cp.bmat([[W, Cb], [Cb.T, Pb]])
        cons = [_sym(M1) << -eps * np.eye(n2 + nw), _sym(M2) >> 0, v["Dh"] == 0]
    _solve(cp, cp.Problem(cp.Minimize(cp.trace(W)), cons), "h2syn_lmi")
    Ak, Bk, Ck, Dk = _reconstruct(v, mats, part)
    if not dt:
        Dk = np.zeros_like(Dk)  # strictly proper by construction (Dh = 0 up to solver accuracy)
    K, CL = _finish(P, nmeas, ncon, part, sc, D22, Ak, Bk, Ck, Dk, "K_h2_lmi")
    gamma = h2norm(CL)
    return SynthesisResult(K, CL, gamma, SynthesisInfo("lmi", "h2", gamma))
