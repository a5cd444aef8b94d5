"""A periodic multi-rate controller for the nine cases of the IEEJ benchmark (:mod:`.ieej`),
robust across the plant family.

The benchmark's controller runs at the PES rate ``T`` and feeds fixed multi-rate filters at
``T/2`` (``M = 2`` control updates per PES sample). Here the controller itself is periodic at
``T/2``: it samples the PES at ``T`` and chooses both control values of the period,
``u_i[mM + r]`` for ``r = 0..M−1``, freely. Lifted to ``T`` such a controller is an LTI system
with one input and ``p·M = 4`` outputs (actuator-major, ``[u_vcm,0, u_vcm,1, u_pzt,0,
u_pzt,1]``); every causal ``T/2``-periodic controller whose input is sampled at ``T`` has this
form and conversely (:func:`periodic_form`). The benchmark's controller with its filters is one
of them (:func:`lift_controller`: exact, same closed loop), so it is a stabilizing start.

Design: the multi-model design of :func:`.ieej_design.robust_design` over the lifted loop
(``lifted_outputs=True``: the plant the controller sees is ``G_0(z)``, 4 inputs → the sampled
position; the cost is the head-position variance averaged over the fast grid ``T/20``, RRO
included) with the same bounds on the sensitivity and the disk margin of the loop broken at the
PES sampler, which are the margins of the multi-rate loop. The cases are the δ = 0 vertices of
the plant family (temperature and PZT gain): one controller for all of them, every case
checked from state space afterwards, violators added to the design set.

Verification, independent of the design grid and of the lifted design model:

- per case the closed loop on the fast grid (:class:`synthesis.multirate.MultirateLoop` with
  ``lifted_outputs``): its monodromy's spectral radius (:func:`monodromy_radius`) and the exact
  expected 3σ (periodic Lyapunov + RRO periodic steady state), in :func:`.ieej_design.evaluate`;
- a time-domain simulation step by step on the fast grid with the controller in its periodic
  form at ``T/2`` (:func:`simulate_periodic`: plain recursion, no lifting), compared with the
  lifted simulation of :func:`synthesis.multirate.simulate`.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from ..errors import SynthesisError
from ..multirate import MultirateLoop, zoh
from ..periodic.system import PeriodicSS
from . import ieej
from . import ieej_data as data

__all__ = ["lift_controller", "reduce_controller", "peak_sweep", "periodic_form", "periodic_design", "monodromy_radius",
           "simulate_periodic", "loop"]


def _filter_matrices(F):
    if F is None:  # hold
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    return tuple(np.atleast_2d(np.asarray(X, float)) for X in (F.A, F.B, F.C, F.D))


def lift_controller(K: ct.StateSpace, filters, M: int = data.MR_F) -> ct.StateSpace:
    """The controller ``K`` (rate ``T``, 1 input, ``p`` outputs) followed by per-actuator
    filters at ``T/M`` with held inputs (the structure of :class:`MultirateLoop`), as one
    lifted LTI system at ``T``: 1 input, ``p·M`` outputs (actuator-major).

    With ``Γ = Σ_{s<M} A_f^s B_f`` and ``Ξ_r = C_f Σ_{s<r} A_f^s B_f + D_f`` per filter::

        x_K⁺ = A_K x_K + B_K e,         x_f⁺ = A_f^M x_f + Γ (C_K,i x_K + D_K,i e)
        u_{i,r} = C_f A_f^r x_f + Ξ_r (C_K,i x_K + D_K,i e)

    Exact: the multi-rate loop with ``(K, filters)`` and the one with the lifted controller
    (``lifted_outputs=True``) are the same system (tested).
    """
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(X, float)) for X in (K.A, K.B, K.C, K.D))
    p = Ck.shape[0]
    if len(filters) != p:
        raise SynthesisError(f"lift_controller: {len(filters)} filters for {p} controller outputs")
    fs = [_filter_matrices(F) for F in filters]
    nk = Ak.shape[0]
    nf = [f[0].shape[0] for f in fs]
    n = nk + sum(nf)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((p * M, n))
    D = np.zeros((p * M, 1))
    A[:nk, :nk], B[:nk] = Ak, Bk
    off = nk
    for i, (Af, Bf, Cf, Df) in enumerate(fs):
        sl = slice(off, off + nf[i])
        powers = [np.linalg.matrix_power(Af, s) if nf[i] else Af for s in range(M + 1)]
        gam = sum((powers[s] @ Bf for s in range(M)), np.zeros_like(Bf))
        A[sl, sl] = powers[M]
        A[sl, :nk] = gam @ Ck[i:i + 1]
        B[sl] = gam * Dk[i, 0]
        for r in range(M):
            xi = Df + sum((Cf @ powers[s] @ Bf for s in range(r)), np.zeros_like(Df))
            row = i * M + r
            C[row, sl] = (Cf @ powers[r])[0]
            C[row, :nk] = xi[0, 0] * Ck[i]
            D[row, 0] = xi[0, 0] * Dk[i, 0]
        off += nf[i]
    return ct.ss(A, B, C, D, K.dt)


def reduce_controller(KL: ct.StateSpace, order: int, unit_tol: float = 1e-4) -> tuple[ct.StateSpace, dict]:
    """Balanced truncation of a controller with poles on the unit circle (the integrator):
    the additive decomposition ``K = K_s + K_u`` (``K_u`` the poles with ``|z| ≥ 1 − unit_tol``,
    kept exactly), square-root balanced truncation of the stable part ``K_s`` to ``order``
    states (Moore; Gawronski (4.25)-(4.30)), ``K_r = K_{s,r} + K_u``.

    Parameters
    ----------
    KL : control.StateSpace
        Discrete controller (here the lifted one: 1 input, 4 outputs at ``T``).
    order : int
        States kept of the stable part (the result has ``order + n_u`` states).

    Returns
    -------
    (K_r, info)
        ``info``: ``hsv`` (Hankel singular values of ``K_s``, descending), ``bound`` = Glover's
        ``2 Σ_{i>order} σ_i`` (``‖K − K_r‖∞ ≤ bound``: the error is that of the stable part),
        ``unit_circle_states`` (``n_u``).
    """
    import scipy.linalg as sla

    A, B, C, D = (np.atleast_2d(np.asarray(X, float)) for X in (KL.A, KL.B, KL.C, KL.D))
    n = A.shape[0]
    T, Z, ns = sla.schur(A, output="real", sort=lambda re, im: math.hypot(re, im) < 1.0 - unit_tol)
    if not 0 < order <= ns:
        raise SynthesisError(f"reduce_controller: order must be in 1..{ns} (stable states), got {order}")
    # block-diagonalize [[A_s, A_su], [0, A_u]]: x_s + X x_u decouples (Sylvester A_s X − X A_u = −A_su)
    X = sla.solve_sylvester(T[:ns, :ns], -T[ns:, ns:], -T[:ns, ns:])
    W = np.eye(n)
    W[:ns, ns:] = X
    Bt = np.linalg.solve(W, Z.T @ B)
    Ct = C @ Z @ W
    As, Bs, Cs = T[:ns, :ns], Bt[:ns], Ct[:, :ns]

    def factor(Q):  # Q = L L^T for a PSD gramian (eigh: robust to tiny negative eigenvalues)
        w, V = np.linalg.eigh(0.5 * (Q + Q.T))
        return V * np.sqrt(np.maximum(w, 0.0))[None, :]

    Lc = factor(sla.solve_discrete_lyapunov(As, Bs @ Bs.T))
    Lo = factor(sla.solve_discrete_lyapunov(As.T, Cs.T @ Cs))
    U, hsv, Vt = np.linalg.svd(Lo.T @ Lc)
    if hsv[order - 1] <= 1e-14 * hsv[0]:
        raise SynthesisError(f"reduce_controller: Hankel singular value {order} is numerically zero; "
                             "choose a lower order")
    s = hsv[:order] ** -0.5
    Tl = s[:, None] * (U[:, :order].T @ Lo.T)
    Tr = (Lc @ Vt[:order].T) * s[None, :]
    Ar = sla.block_diag(Tl @ As @ Tr, T[ns:, ns:])
    Br = np.vstack([Tl @ Bs, Bt[ns:]])
    Cr = np.hstack([Cs @ Tr, Ct[:, ns:]])
    Kr = ct.ss(Ar, Br, Cr, D, KL.dt, inputs=list(KL.input_labels), outputs=list(KL.output_labels))
    return Kr, {"hsv": hsv, "bound": 2.0 * float(np.sum(hsv[order:])), "unit_circle_states": n - ns}


def periodic_form(KL: ct.StateSpace, M: int = data.MR_F) -> PeriodicSS:
    """The lifted controller (1 input, ``p·M`` outputs at ``T``) as a periodic controller at
    ``T/M`` (period ``M``): states ``[x; v_1..v_{M−1}]`` (``v_r`` the ``p`` pending outputs
    of instant ``r``); at ``k = 0`` it samples the PES, ``x⁺ = A x + B e``,
    ``v_r⁺ = C_r x + D_r e`` and outputs ``C_0 x + D_0 e``; at ``k = r ≥ 1`` it outputs ``v_r``
    and ignores its input (the PES is sampled at ``T`` only)."""
    A, B, C, D = (np.atleast_2d(np.asarray(X, float)) for X in (KL.A, KL.B, KL.C, KL.D))
    n = A.shape[0]
    p = C.shape[0] // M
    rows = [[i * M + r for i in range(p)] for r in range(M)]
    nv = p * (M - 1)
    N = n + nv
    As, Bs, Cs, Ds = [], [], [], []
    for k in range(M):
        Ak, Bk = np.zeros((N, N)), np.zeros((N, 1))
        Ck, Dk = np.zeros((p, N)), np.zeros((p, 1))
        if k == 0:
            Ak[:n, :n], Bk[:n] = A, B
            for r in range(1, M):
                v = slice(n + p * (r - 1), n + p * r)
                Ak[v, :n], Bk[v] = C[rows[r]], D[rows[r]]
            Ck[:, :n], Dk[:] = C[rows[0]], D[rows[0]]
        else:
            Ak[:] = np.eye(N)
            Ck[:, n + p * (k - 1):n + p * k] = np.eye(p)
        As.append(Ak), Bs.append(Bk), Cs.append(Ck), Ds.append(Dk)
    return PeriodicSS(As, Bs, Cs, Ds, float(KL.dt) / M)


def peak_sweep(G0s, K: ct.StateSpace, step_hz: float = 2.0) -> list[dict]:
    """Per plant the peaks of ``|S|`` and ``|S − 1/2|`` of the loop broken at the PES sampler
    by a sweep at ``step_hz`` from 1 kHz to the PES Nyquist frequency (below 1 kHz ``|S|`` is
    small), refined to 0.05 Hz around each maximum: ``{"s_hz", "s_peak", "d_hz",
    "disk_alpha"}`` (``s_peak`` absolute, ``disk_alpha = 1 / max |S − 1/2|``).

    A lower bound on the norms, independent of :func:`synthesis.multimodel.check_multimodel`:
    on the reduced provided controller (LT, PZT +5 %) the sweep found ``|S|`` = 1.8047 at
    11955 Hz where hinfnorm reported ``‖S‖∞`` = 1.7766 (at 12478 Hz) until its state scaling
    was fixed (2026-12-25; it now reports 1.8047 there); the design and the checks still use
    the larger of the two."""
    from ..multimodel import frequency_response

    f_nyq = 0.5 / data.TS
    f = np.arange(1000.0, f_nyq, step_hz)

    def sens(G, ff):
        w = 2 * math.pi * ff
        L = np.sum(frequency_response(G, w)[:, 0, :] * frequency_response(K, w)[:, :, 0], axis=1)
        return 1.0 / (1.0 + L)

    out = []
    for G in G0s:
        S = sens(G, f)
        row = {}
        for shift, fk, vk in ((0.0, "s_hz", "s_peak"), (0.5, "d_hz", "disk_alpha")):
            f0 = f[int(np.argmax(np.abs(S - shift)))]
            ff = np.clip(np.arange(f0 - step_hz, f0 + step_hz, 0.05), 1.0, f_nyq * (1 - 1e-9))
            v = np.abs(sens(G, ff) - shift)
            i = int(np.argmax(v))
            row[fk], row[vk] = float(ff[i]), float(v[i]) if shift == 0.0 else 1.0 / float(v[i])
        out.append(row)
    return out


def periodic_design(start: ct.StateSpace | None = None, order: int | None = 10, iterations: int = 8,
                    cases=(3, 5), checkpoint=None, s_max_db: float = 7.4, disk_alpha: float = 0.55, **kw):
    """The periodic controller by the multi-model design of :func:`.ieej_design.robust_design`
    over the four lifted outputs, one convex step at a time, with the frequency grid refined
    where the off-grid peaks are.

    The start is ``start`` (a controller at ``T`` used with the benchmark's filters; default:
    the provided one) lifted by :func:`lift_controller` and, with ``order``, reduced by
    :func:`reduce_controller` to ``order`` stable states plus the integrator: the design's
    basis has ``5·(order + 1) + 4`` parameters, and the cone programs' dense constraint matrix
    is that many columns wide (with the full lifted basis, 48 states and 244 parameters, a
    design did not finish in 34 min CPU). Every step is one iteration of ``robust_design``
    (``rounds = 1``, ``max_iter = 1``: the coprime basis is re-derived from the current
    controller) over the working set ``cases``, followed by the check of all nine cases from
    state space; the cases that miss the acceptance bounds join the working set at once.
    The bounds ``s_max_db`` / ``disk_alpha`` hold on the grid only; a periodic controller
    uses the loop up to the Nyquist frequency, where the plants' lightly damped modes make
    ``|S|`` and ``|S − 1/2|`` peak between grid points (0.49 instead of 0.55 at 13.19 kHz, 6 Hz
    from a grid point). So after every step the peaks of every case are located
    (:func:`peak_sweep`, a 2 Hz sweep refined to 0.05 Hz; the larger of it and hinfnorm's
    figure counts) and those that exceed the design bounds join the grid (``extra_hz`` of ``robust_design``) with ±0.1 % neighbours.
    ``checkpoint(step, K, log)`` is called after every step (the design is long: a stored
    intermediate controller is a result). Stops after ``iterations`` steps, or when a step
    makes no progress with every case accepted. Keyword arguments go to ``robust_design``.

    Returns ``(MultiModelResult of the last step, [LiftedCase] of all nine cases, log)``,
    ``log`` one entry per step: ``cases``, ``worst_cost`` (m², over the working set),
    ``violating``, ``grid_added_hz``; ``result.K`` is the lifted controller
    (:func:`periodic_form` for its ``T/2`` form) and ``result.history`` the start's worst
    cost, then the worst cost after every step (each over that step's working set).
    """
    from ..multimodel import check_multimodel
    from .ieej_design import lifted_case, robust_design

    K0, F0 = ieej.benchmark_controller()
    K = lift_controller(K0 if start is None else start, F0)
    if order is not None:
        K = reduce_controller(K, order)[0]
    G0s = [lifted_case(c, lifted_outputs=True).G0 for c in range(9)]
    s_max, d_max = 10 ** (s_max_db / 20), 1.0 / disk_alpha
    work, log, history, res, lcs, extra = list(cases), [], [], None, None, []
    for step in range(1, iterations + 1):
        res, lcs, lg = robust_design(cases=work, K0=K, lifted_outputs=True, rounds=1, max_iter=1,
                                     s_max_db=s_max_db, disk_alpha=disk_alpha, extra_hz=extra, **kw)
        moved = len(res.history) > 1
        K = res.K
        history += [res.history[0]] * (not history) + [res.history[-1]]
        added, violating = [], set(lg[0]["violating"])
        for c, (pk, chk) in enumerate(zip(peak_sweep(G0s, K), check_multimodel(G0s, K))):
            sp, al = max(pk["s_peak"], chk.s_peak), min(pk["disk_alpha"], chk.disk_alpha)
            for fp, bad in ((pk["s_hz"], sp > s_max), (pk["d_hz"], 1.0 / al > d_max)):
                if bad:
                    added += [fp * 0.999, fp, fp * 1.001]
            if sp > 10 ** (kw.get("accept_s_db", 8.0) / 20) or al < kw.get("accept_alpha", 0.5):
                violating.add(c)
        extra = sorted(set(extra) | set(added))
        entry = dict(lg[0], step=step, violating=sorted(violating), grid_added_hz=sorted(set(added)))
        log.append(entry)
        if checkpoint is not None:
            checkpoint(step, K, log)
        if not moved and not entry["violating"] and not added:
            break
        work += [c for c in entry["violating"] if c not in work]
    return res._replace(history=history), lcs, log


def monodromy_radius(case: int, KL: ct.StateSpace) -> float:
    """Spectral radius of the monodromy matrix of case ``case``'s closed loop on the fast grid
    ``T/20`` (period 20) with the lifted controller ``KL``; < 1 iff the multi-rate loop is
    stable."""
    return float(ieej.benchmark_loop(case, KL, lifted_outputs=True).periodic().spectral_radius())


def simulate_periodic(case: int, Kp: PeriodicSS, r: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Head position on the fast grid by plain recursion: plant ZOH at ``T/20``, disturbance
    generators of :func:`.ieej.disturbances`, the periodic controller ``Kp`` at ``T/2`` (PES
    sampled every ``T``), step by step — independent of the lifting in
    :mod:`synthesis.multirate`.

    Parameters
    ----------
    r : (K,) array
        Reference (RRO) per PES sample, m.
    w : (K·20, 14) array
        Unit-variance generator inputs per fast step (RV, then the 13 fan generators).

    Returns
    -------
    (K·20,) array of the head position, m.
    """
    N, M = data.MR_P, data.MR_F
    dt = data.TS / N
    P = ieej.dual_stage_plant(case)
    Ap, Bp, Cp, _ = zoh(P, dt)
    din, dout = ieej.disturbances()
    gens = [(q, tuple(np.atleast_2d(np.asarray(X, float)) for X in (G.A, G.B, G.C, G.D))) for q, G in din] + \
           [(None, tuple(np.atleast_2d(np.asarray(X, float)) for X in (G.A, G.B, G.C, G.D))) for _, G in dout]
    xg = [np.zeros(g[0].shape[0]) for _, g in gens]
    xp = np.zeros(Ap.shape[0])
    xk = np.zeros(Kp.A[0].shape[0])
    u = np.zeros(Bp.shape[1] - 1)
    e = 0.0
    y = np.empty(len(r) * N)
    for j in range(len(r) * N):
        wj = w[j]
        dvals = [float(Cg[0] @ x + Dg[0, 0] * wj[i]) for i, ((_, (Ag, Bg, Cg, Dg)), x) in enumerate(zip(gens, xg))]
        d_in = sum(v for (q, _), v in zip(gens, dvals) if q is not None)
        d_out = sum(v for (q, _), v in zip(gens, dvals) if q is None)
        yc = float(Cp[0] @ xp) + d_out
        y[j] = yc
        if j % N == 0:
            e = r[j // N] - yc
        if j % (N // M) == 0:
            k = (j // (N // M)) % M
            u = Kp.C[k] @ xk + Kp.D[k][:, 0] * e
            xk = Kp.A[k] @ xk + Kp.B[k][:, 0] * e
        xp = Ap @ xp + Bp @ np.concatenate([u, [d_in]])
        xg = [Ag @ x + Bg[:, 0] * wj[i] for i, ((_, (Ag, Bg, Cg, Dg)), x) in enumerate(zip(gens, xg))]
    return y


def loop(case: int, KL: ct.StateSpace, disturbances_on: bool = True) -> MultirateLoop:
    """Case ``case``'s multi-rate loop with the lifted periodic controller ``KL``."""
    return ieej.benchmark_loop(case, KL, disturbances_on=disturbances_on, lifted_outputs=True)
