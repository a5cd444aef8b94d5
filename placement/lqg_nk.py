"""The batched Newton-Kleinman fallback of the exact LQG cost (:mod:`placement.lqg`) for gage
sets and for the single gages the block-Newton sweeps do not settle: very informative gages
(signal-to-noise ratio :func:`snr` up to ~1e28), a continuation in the noise intensity, the
round-off floor of the Newton step, mixed-precision (``np.longdouble``) refinement of the gain
and the cost, and the resolution floor :data:`J_RESOLUTION` below which ``J`` has no correct
digit in double precision.  The derivation (eqs. 16-24) is in :mod:`placement.lqg`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .model import ModalPlant

if TYPE_CHECKING:
    from .lqg_basis import Eigenbasis

__all__ = ["J_RESOLUTION", "snr"]

#: ``J`` is ``J_open`` minus the variance of the off-track estimate: below this fraction of
#: ``J_open`` (~2e-12) it has no correct digit in double precision.
J_RESOLUTION = 1e4 * np.finfo(float).eps




def snr(eb: Eigenbasis, rows: np.ndarray) -> np.ndarray:
    """Largest per-mode gage signal-to-noise ratio ``max_i sum_k c_ki^2 P0_ii / (v omega_i)``.

    ``rows`` (..., n) or (..., r, n); returns (...,) for single gages, (...) per set.  A
    dimensionless measure of how informative a gage is (``P0_ii`` open-loop variance of
    mode ``i``); the exact cost is computed reliably up to about 1e28.
    """
    rows = np.asarray(rows, dtype=float)
    p0 = np.diag(eb.P0)[0::2]
    s = rows**2 * p0 / (eb.plant.v * eb.plant.omega)
    return s.max(axis=-1)


def _mdiag(eb: Eigenbasis, G: np.ndarray) -> np.ndarray:
    """Oldham's ``m_{2i-1,2i-1}`` for gains ``G`` (B, 2n, r) in the eigenbasis."""
    n = eb.plant.n_modes
    idx = np.arange(n)
    pair = np.stack([idx, n + idx], axis=1)  # (n, 2)
    Gp = G[:, pair, :]  # (B, n, 2, r)
    Hp = eb.H[pair[:, :, None], pair[:, None, :]]  # (n, 2, 2)
    Pp = eb.P0t[pair[:, :, None], pair[:, None, :]]
    outer = np.einsum("biar,bicr->biac", Gp, Gp)
    Mt = Pp[None] + Hp[None] * outer / eb.plant.v
    return (eb.plant.omega**2 * Mt.sum(axis=(2, 3))).real


def _newton_matrix(H: np.ndarray, G: np.ndarray, Ct: np.ndarray, veff) -> np.ndarray:
    """Jacobian ``I - T/v`` (B, 2n r, 2n r) of the fixed point at ``Gamma~`` = ``G`` (B, 2n, r).

    ``T[p,k,q,s] = H_pq G_ps Ct_kq + delta_pq sum_q' H_pq' G_q's Ct_kq'``; ``veff`` scalar or (B,).
    """
    B, N, r = G.shape
    T = np.einsum("pq,bps,bkq->bpkqs", H, G, Ct)
    diag = np.einsum("pq,bqs,bkq->bpks", H, G, Ct)  # (B, p, k, s)
    idx = np.arange(N)
    T[:, idx, :, idx, :] += diag.transpose(1, 0, 2, 3)
    return np.eye(N * r) - T.reshape(B, N * r, N * r) / np.reshape(veff, (-1, 1, 1))


class _Extended(NamedTuple):
    """The eigenbasis quantities of :class:`Eigenbasis` in extended precision (``np.clongdouble``),
    computed from the plant's data directly (not from the rounded double ones)."""

    H: np.ndarray  # (2n, 2n)
    P0t: np.ndarray  # (2n, 2n)
    dt: np.ndarray  # (2n,)
    omega: np.ndarray  # (n,) real
    J0: np.longdouble


def _extended(plant: ModalPlant) -> _Extended:
    """:class:`_Extended` of ``plant`` (``V^-1`` of each 2x2 mode block in closed form)."""
    R = np.longdouble
    om, ze = plant.omega.astype(R), plant.zeta.astype(R)
    lam1 = -ze * om + 1j * om * np.sqrt(1 - ze * ze)
    lam = np.concatenate([lam1, lam1.conj()])
    H = 1 / (lam[:, None] + lam[None, :])
    # B_w has f/omega at the velocity state; rows i, n+i of V^-1 = [[lb, -om], [-l, om]] / (om (lb - l))
    den = (om * (lam1.conj() - lam1))[:, None]
    f = plant.dist.astype(R)
    VB = np.concatenate([-f / den, f / den])
    P0t = -H * (R(plant.w) * VB @ VB.T)
    dt = np.concatenate([plant.offtrack.astype(R) * om] * 2).astype(np.clongdouble)
    return _Extended(H, P0t, dt, om, (dt @ P0t @ dt).real)


def _polish(eb: Eigenbasis, rows: np.ndarray, G: np.ndarray, steps: int = 6, rtol: float = 1e-5):
    """Mixed-precision iterative refinement of converged gains and their cost.

    At a high signal-to-noise ratio the Newton system is ill conditioned and the double
    precision gain stalls at a relative accuracy ~1e-11; ``J`` (eq. 24, evaluated as
    ``J_open`` minus the estimate variance) is first-order sensitive to that error, by up to
    ~1e3 relative at ``J ~ 1e-10 J_open``.  Each step here computes the fixed-point residual
    ``G - P0~ C~^T - (H o G G^T) C~^T / v`` and the cost in ``np.longdouble`` (80-bit on x86:
    eps 1.1e-19, from the plant's own data, not its rounded eigenbasis), and the Newton
    correction in double precision -- classic iterative refinement, converging to an
    extended-precision solution while the system's condition number is below ~1/eps.

    ``rows`` (B, r, n) gage gains, ``G`` (B, 2n, r) ``Gamma~`` in double.  Returns
    ``(G, J, settled)``: refined gains (double), costs ``J`` (B,) float (m^2) and whether
    ``J`` changed by at most ``rtol |J|`` over the last two steps.  Where ``np.longdouble``
    is plain double (some platforms) this is ordinary refinement, and a cost that cannot
    be settled is left unsettled (reported by the caller).
    """
    X = _extended(eb.plant)
    v = eb.plant.v
    Ct = np.concatenate([rows.astype(np.longdouble) * X.omega] * 2, axis=2).astype(np.clongdouble)
    Ctd = Ct.astype(complex)
    rhs0 = np.einsum("pq,bkq->bpk", X.P0t, Ct)
    Gx = G.astype(np.clongdouble)
    Js = []
    for _ in range(steps):
        Gd = Gx.astype(complex)
        res = Gx - rhs0 - np.einsum("bpq,bkq->bpk", X.H * np.einsum("bps,bqs->bpq", Gx, Gx), Ct) / v
        B, N, r = Gd.shape
        dlt = np.linalg.solve(_newton_matrix(eb.H, Gd, Ctd, v), res.astype(complex).reshape(B, N * r, 1))
        Gx = Gx - dlt.reshape(B, N, r)
        z = X.dt[None, :, None] * Gx
        Js.append(X.J0 + np.einsum("bps,pq,bqs->b", z, X.H, z).real / v)
        if len(Js) >= 3:
            J = Js[-1]
            with np.errstate(invalid="ignore"):
                settled = (np.abs(Js[-1] - Js[-2]) <= rtol * np.abs(J)) & (np.abs(Js[-2] - Js[-3]) <= rtol * np.abs(J))
            if settled.all():
                break
    return Gx.astype(complex), np.asarray(Js[-1], dtype=float), settled & np.isfinite(Js[-1])


def _nk_general(eb: Eigenbasis, rows: np.ndarray, tol: float = 1e-12, max_iter: int = 400,
                stall: float = 1e-6, snr_stage: float = 1e3):
    """Batched Newton-Kleinman for sets of ``r`` gages, with a continuation in the noise intensity.

    ``rows`` (B, r, n) gage gains.  Returns ``Gamma~`` (B, 2n, r), the costs ``J`` (B,),
    m^2, and a converged mask.

    Newton-Kleinman from the zero gain converges monotonically to the stabilizing solution
    in exact arithmetic, but from zero at a high signal-to-noise ratio ``s`` (:func:`snr`)
    its first gain overshoots by ~``sqrt(s)``; the huge intermediate iterates lose the
    accuracy of the gain and, from ``s ~ 1e14``, can land on a non-stabilizing Riccati
    solution.  So each candidate starts at a noise ``v_eff = v max(1, s/snr_stage)``
    (signal-to-noise ratio ``<= snr_stage``) from the zero gain, and every time its step
    falls below ``stall`` the noise is divided by ``snr_stage`` (not below ``v``) keeping
    the Kalman gain ``L = Gamma/v_eff``: a stabilizing gain stays stabilizing whatever the
    noise, so every stage starts stabilizing and overshoots by at most ~``sqrt(snr_stage)``.

    At the true ``v`` a candidate's Newton iteration ends when its relative step is below
    ``tol`` or -- at a high signal-to-noise ratio the Newton system ``I - T/v`` is ill
    conditioned and the step stalls at a round-off floor above ``tol`` (1e-13..1e-8) -- once
    its step is below ``stall`` but no longer falls quadratically (``step > step_prev / 4``).
    Its gain and cost are then refined in extended precision (:func:`_polish`).  A cost
    that does not settle there, ``J < J_RESOLUTION J0``, a candidate still moving after
    ``max_iter`` steps, or a filter closed loop ``Lambda - Gamma~ C~ / v`` that is not
    Hurwitz (round-off can land on a non-stabilizing Riccati solution at ``s > 1e20``) is
    left unconverged, so the caller reports it instead of returning an unresolved number.
    Candidates iterate only while they are unconverged.
    """
    p = eb.plant
    v = p.v
    H, P0t = eb.H, eb.P0t
    B, r, n = rows.shape
    N = 2 * n
    Ct = np.concatenate([rows * p.omega] * 2, axis=2)  # C~ = C V, (B, r, 2n)
    rhs_all = np.einsum("pq,bkq->bpk", P0t, Ct)  # P0t C~^T
    veff_all = v * np.maximum(1.0, snr(eb, rows).max(axis=1) / snr_stage)
    G_all = np.zeros((B, N, r), dtype=complex)
    ended = np.zeros(B, dtype=bool)
    act = np.arange(B)
    Ca, rhs0, G, veff = Ct, rhs_all, G_all, veff_all
    prev = np.full(B, np.inf)
    for _ in range(max_iter):
        Jm = _newton_matrix(H, G, Ca, veff)
        HGG = H * np.einsum("bps,bqs->bpq", G, G)
        rhs = rhs0 - np.einsum("bpq,bkq->bpk", HGG, Ca) / veff[:, None, None]
        Gn = np.linalg.solve(Jm, rhs.reshape(-1, N * r, 1))[..., 0].reshape(-1, N, r)
        step = np.abs(Gn - G).max(axis=(1, 2)) / (np.abs(Gn).max(axis=(1, 2)) + 1e-300)
        final = veff <= v
        stalled = (step < stall) & (step > 0.25 * prev)  # no longer quadratic
        done = final & ((step < tol) | stalled) & np.isfinite(step)
        nxt = ~final & (step < stall)  # next stage: less noise, same Kalman gain
        if nxt.any():
            vn = np.maximum(veff[nxt] / snr_stage, v)
            Gn[nxt] *= (vn / veff[nxt])[:, None, None]
            veff = veff.copy()
            veff[nxt] = vn
        G_all[act] = Gn
        ended[act[done]] = True
        keep = ~done
        if not keep.any():
            break
        act, Ca, rhs0, G, veff = act[keep], Ca[keep], rhs0[keep], Gn[keep], veff[keep]
        prev = np.where(nxt, np.inf, step)[keep]
    J = np.full(B, np.nan)
    conv = np.zeros(B, dtype=bool)
    ok = np.flatnonzero(ended)
    if ok.size:
        G_all[ok], J[ok], conv[ok] = _polish(eb, rows[ok], G_all[ok])
        conv &= J >= J_RESOLUTION * eb.J0
    # the stabilizing solution only: the filter closed loop Lambda - Gamma~ C~ / v is Hurwitz
    ok = np.flatnonzero(conv)
    if ok.size:
        F = np.diag(eb.lam)[None] - np.einsum("bps,bsq->bpq", G_all[ok], Ct[ok]) / v
        conv[ok] = np.linalg.eigvals(F).real.max(axis=1) < 0
    return G_all, J, conv


#: Smallest resolvable ``J / J_open``: ``J`` is ``J_open`` minus the variance of the off-track
#: estimate, so its absolute round-off is ~10 eps J_open; below 1e4 eps J_open a cost would
#: carry less than ~3 correct digits and is reported as unresolved instead.
