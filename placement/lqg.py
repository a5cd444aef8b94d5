"""Exact cheap-control LQG placement cost, batched over candidates (Oldham eqs. 16-24).

Under cheap control (R -> 0) the LQG cost reduces to the steady-state variance of the
off-track estimation error (eq. 24)::

    J = tr(M D^T D),   A M + M A^T - M C^T C M / v + B_w w B_w^T = 0      (eq. 22)

The state matrix ``A`` (eq. 11) is the same for every candidate, only ``C`` changes.  We
work in the eigenbasis ``A = V diag(lambda) V^-1`` of the modal blocks, where the Lyapunov
operator ``X -> A X + X A^T`` is the element-wise product with ``H_pq = 1/(lambda_p +
lambda_q)``.  With the Kalman gain direction ``gamma = M C^T`` the Riccati equation is
equivalent to the fixed point ``gamma = P0 C^T + L^-1(gamma gamma^T) C^T / v`` (``P0`` the
open-loop covariance), and Newton's method on it is exactly the Newton-Kleinman iteration
(so, started from the zero gain, it converges monotonically to the stabilizing solution).

For a single gage, the variables ``u_p = gamma~_p c~_p`` turn that fixed point into
``u (1 - H u / v) = e`` with a *common* matrix ``H``: every sweep is one small GEMM over the
candidate axis plus element-wise work.  We solve it by block-Newton sweeps (each mode's
2x2 real block exactly, the coupling between modes lagged), started from Oldham's
approximation (eq. 30), and fall back to the batched full Newton-Kleinman iteration for
every candidate that does not converge or fails the sign checks (``0 <= m_ii``,
``0 <= J <= J_open``).  No per-candidate scipy call is made.  With numba installed (the
``fast`` extra) the sweeps are compiled (:mod:`placement._lqg_kernel`): each candidate
iterates until its own step is below the tolerance -- and, while it converges only linearly,
until the error left after the step (step x rho / (1 - rho)) is -- without the GIL, so the
map's threads run it in parallel; ``FLEXGAGE_LQG_SWEEPS=numpy`` forces the batched numpy
sweeps.  On the design run's 612,360 candidates (w scaled to the off-track target: the batch
needs 26-40 sweeps, the median candidate ~6) 4.8 -> 2.3-2.5 us per candidate, one thread
(2026-12-25, load 6-9); the costs agree with the numpy path to 4.3e-10.  The whole batch
step (``pc``, sweeps, cost, checks) then runs as one kernel on groups of ``_lqg_kernel.LANES`` (32) candidates with
the candidate index innermost (``_lqg_kernel.solve_lanes``, SIMD): bundled suspension, 1 deg,
default w, one thread, load 10-12: 1.30-1.35 -> 0.77-0.91 us per candidate, same costs. Its
lanes are refilled: a lane whose candidate has finished takes the next one, so a slow
candidate does not hold up the others (the design run's w: 1.43-1.96 -> 1.30-1.38 us, load 8.6-9.5;
the same bits as without refill: a candidate's operations do not depend on its lane).

The fallback (:mod:`placement.lqg_nk`) is built for very informative gages (signal-to-noise
ratio :func:`snr` up to ~1e28): a continuation in the noise intensity from a stabilizing gain, acceptance at the
round-off floor of the Newton step, a mixed-precision refinement of the gain and the cost
(residual and ``J`` in ``np.longdouble``: the double-precision gain is only good to ~1e-11
there and ``J`` is first-order sensitive to it), and a Hurwitz check of the filter closed
loop.  ``J`` is ``J_open`` minus the variance of the off-track estimate, so
a cost below ``J_RESOLUTION J_open`` (~2e-12) has no correct digit in double precision:
such candidates raise a :class:`PlacementError` that says so (never a silent value).

The sampled-data cost (eqs. 143-161) is :func:`lqg_cost_discrete` (:mod:`placement.lqg_discrete`);
:func:`riccati_reference` is the slow, straightforward reference (one scipy CARE per candidate).
"""

from __future__ import annotations

import numpy as np

from .errors import PlacementError
from .lqg_basis import Eigenbasis, LQGResult
from .lqg_discrete import lqg_cost_discrete, zoh
from .lqg_nk import J_RESOLUTION, _mdiag, _nk_general, snr
from .model import ModalPlant

__all__ = ["LQGResult", "Eigenbasis", "J_RESOLUTION", "snr", "lqg_cost", "lqg_cost_multi",
           "lqg_cost_discrete", "zoh", "riccati_reference"]


#: ``FLEXGAGE_LQG_SWEEPS=numpy`` forces the numpy sweeps (default: compiled when numba is there).
ENV_VAR = "FLEXGAGE_LQG_SWEEPS"


def _compiled() -> bool:
    """Whether the block-Newton sweeps run compiled (numba installed, not forced to numpy)."""
    import os

    from .top_eig import compiled_available

    return os.environ.get(ENV_VAR, "").strip().lower() != "numpy" and compiled_available()


def _oldham_start(eb: Eigenbasis, c: np.ndarray) -> np.ndarray:
    """Initial ``u`` (B, n) from Oldham's per-mode approximation (eqs. 30 and (1,1) of 128)."""
    p = eb.plant
    om, ze, v, w = p.omega, p.zeta, p.v, p.w
    bt2 = np.sum(p.btilde**2, axis=1)  # (n,)
    c2 = c * c
    a, q = 4 * ze * om, om**2 * w * bt2
    m11 = 2 * q / (a + np.sqrt(a * a + 4 * (c2 / v) * q))  # eq. 30 without cancellation
    m12 = c2 * m11**2 / (2 * om * v)
    # gamma_i = (m11 c, m12 c) in (q, q'/omega) coordinates; V_i^-1 = [[lb, -om],[-l, om]]/(om (lb - l))
    lam1 = eb.lam[: p.n_modes]
    g1, g2 = m11 * c, m12 * c
    gt = (lam1.conj() * g1 - om * g2) / (om * (lam1.conj() - lam1))
    return gt * (c * om)


class _Single:
    """Candidate-independent constants of the single-gage iteration ``u (1 - H u / v) = e``."""

    def __init__(self, eb: Eigenbasis):
        p = eb.plant
        n, v = p.n_modes, p.v
        H = eb.H
        self.eb = eb
        self.n = n
        Ha, Hb = H[:n, :n].T / v, H[:n, n:].T / v  # s/v = u @ Ha + conj(u) @ Hb
        # real form on the interleaved view u.view(float) = (x0, y0, x1, y1, ...):
        # (s/v) viewed the same way = u.view(float) @ W
        Sp, Sm = Ha + Hb, Ha - Hb
        W = np.zeros((2 * n, 2 * n))
        W[0::2, 0::2], W[0::2, 1::2] = Sp.real, Sp.imag
        W[1::2, 0::2], W[1::2, 1::2] = -Sm.imag, Sm.real
        self.W = W
        self.h1 = np.diag(H)[:n] / v
        self.h2 = H[np.arange(n), n + np.arange(n)].real / v  # -1/(2 zeta omega v), real
        P0s = (eb.P0t[:n, :n] + eb.P0t[:n, n:]).T  # pc = ct @ P0s
        Pw = np.zeros((n, 2 * n))
        Pw[:, 0::2], Pw[:, 1::2] = P0s.real, P0s.imag
        self.Pw = Pw
        # J - J0 = (1/v) z^T H z with z = (z1, conj z1): a real quadratic form in the
        # interleaved view of z1 (built by polarization on the unit vectors)
        def quad(z1):
            z = np.concatenate([z1, z1.conj()])
            return (z @ H @ z).real

        E2 = np.eye(2 * n)
        basis = (E2[:, 0::2] + 1j * E2[:, 1::2])  # row a: the complex vector of unit xi_a
        f = np.array([quad(b) for b in basis])
        Qr = np.empty((2 * n, 2 * n))
        for a_ in range(2 * n):  # 24x24 once per plant
            for b_ in range(2 * n):
                Qr[a_, b_] = 0.5 * (quad(basis[a_] + basis[b_]) - f[a_] - f[b_])
        self.Qr = Qr / v
        self.P0pair = (eb.P0t[np.arange(n), np.arange(n)] * 2 + 2 * eb.P0t[np.arange(n), n + np.arange(n)]).real
        self.Hdiag = np.diag(H)[:n]
        self.Hpair = H[np.arange(n), n + np.arange(n)].real

    def s_over_v(self, u: np.ndarray) -> np.ndarray:
        u = np.ascontiguousarray(u)
        return (u.view(float) @ self.W).view(complex)

    def pc(self, c: np.ndarray) -> np.ndarray:
        return ((c * self.eb.plant.omega) @ self.Pw).view(complex)

    def sweeps(self, c, e, u, tol, max_sweeps):
        """Block-Newton sweeps from ``u``: compiled (:mod:`placement._lqg_kernel`, each
        candidate until its own convergence, without the GIL) when numba is installed, else
        :meth:`sweeps_numpy`.

        Returns (u, converged, sweeps).
        """
        if _compiled():
            from ._lqg_kernel import sweeps_kernel

            out = np.empty(u.shape, dtype=complex)
            ok = np.empty(u.shape[0], dtype=bool)
            sw = sweeps_kernel(np.ascontiguousarray(e, dtype=complex), np.ascontiguousarray(u, dtype=complex),
                               self.W, np.ascontiguousarray(self.h1, dtype=complex), np.ascontiguousarray(self.h2, dtype=float),
                               float(tol), int(max_sweeps), out, ok)
            return out, ok, int(sw)
        return self.sweeps_numpy(c, e, u, tol, max_sweeps)

    def solve_compiled(self, c, u0, tol, max_sweeps):
        """pc, the sweeps from ``u0``, the cost and the checks of a batch ``c`` (B, n) in one
        compiled pass (:func:`placement._lqg_kernel.solve_lanes`; the numpy path is
        :meth:`pc`, :meth:`sweeps`, :meth:`cost` and :func:`_checks`).

        Returns (J (B,), m_diag (B, n), u (B, n), ok (B,), sweeps); J and m_diag only where ok.
        """
        from ._lqg_kernel import LANES, solve_lanes

        eb, n = self.eb, self.n
        if not hasattr(self, "_kc"):  # the kernel's constants, contiguous and typed once
            f = lambda a, t=float: np.ascontiguousarray(a, dtype=t)  # noqa: E731
            self._kc = (f(eb.plant.omega), f(self.Pw), f(self.W), f(self.h1, complex), f(self.h2),
                        f(eb.dt[:n]), f(self.Qr), f(self.P0pair), f(self.Hdiag, complex), f(self.Hpair))
            self._md0 = f(np.diag(eb.P0)[0::2])
        B = c.shape[0]
        u = np.empty((B, n), dtype=complex)
        J = np.empty(B)
        md = np.empty((B, n))
        ok = np.empty(B, dtype=bool)
        sw = solve_lanes(np.ascontiguousarray(c, dtype=float), np.ascontiguousarray(u0, dtype=complex), *self._kc,
                         float(eb.plant.v), float(eb.J0), float(J_RESOLUTION * eb.J0), self._md0, float(tol),
                         int(max_sweeps), LANES, u, J, md, ok)
        return J, md, u, ok, int(sw)

    def sweeps_numpy(self, c, e, u, tol, max_sweeps):
        """Block-Newton sweeps from ``u`` (active set shrinks as candidates converge).

        Returns (u, converged, sweeps).
        """
        h1, h2 = self.h1, self.h2
        tol2 = tol * tol
        u = np.array(u, dtype=complex, order="C")
        conv = np.zeros(c.shape[0], dtype=bool)
        act = np.arange(c.shape[0])
        ua, ea = u, e
        sweeps = 0
        for sweeps in range(1, max_sweeps + 1):
            t = 1.0 - self.s_over_v(ua)
            G = ua * t - ea
            Gu = t - h1 * ua
            Gub = h2 * ua
            det = Gu.real**2 + Gu.imag**2 - (Gub.real**2 + Gub.imag**2)
            # Wirtinger Newton step of G(u, conj u) = 0 with dG/du = Gu, dG/dconj(u) = -Gub
            delta = -(Gu.conj() * G + Gub * G.conj()) / det
            ua = ua + delta
            d2 = (delta.real**2 + delta.imag**2).max(axis=1)
            u2 = (ua.real**2 + ua.imag**2).max(axis=1)
            done = d2 <= tol2 * u2
            if done.all():
                u[act] = ua
                conv[act] = True
                break
            if done.mean() > 0.25:
                u[act[done]] = ua[done]
                conv[act[done]] = True
                keep = ~done
                act, ua, ea = act[keep], ua[keep], ea[keep]
        else:
            u[act] = ua
        ok = conv & np.isfinite(u).all(axis=1)
        return u, ok, sweeps

    def cost(self, c, u, pc=None):
        """J (B,) and m_diag (B, n) from the converged ``u``."""
        eb = self.eb
        v = eb.plant.v
        om = eb.plant.omega
        n = self.n
        pc = self.pc(c) if pc is None else pc
        gt = pc / (1.0 - self.s_over_v(u))  # gamma~ for p < n
        xi = np.ascontiguousarray(eb.dt[:n] * gt).view(float)
        J = eb.J0 + np.einsum("bp,bp->b", xi @ self.Qr, xi)
        g2 = gt * gt
        md = om**2 * (self.P0pair + (2 * (self.Hdiag * g2).real + 2 * self.Hpair * (gt.real**2 + gt.imag**2)) / v)
        return J, md


def _checks(eb: Eigenbasis, J: np.ndarray, md: np.ndarray) -> np.ndarray:
    """Sign checks ``0 <= J <= J_open``, ``m_ii >= 0`` (round-off relative to the open-loop
    variance of each mode) and the resolution ``J >= J_RESOLUTION J_open``."""
    tol = 1e-9
    md0 = np.diag(eb.P0)[0::2]  # open-loop variance of each modal displacement
    return (
        np.isfinite(J)
        & np.all(np.isfinite(md), axis=-1)
        & (J >= J_RESOLUTION * eb.J0)
        & (J <= eb.J0 * (1 + tol))
        & np.all(md >= -1e-6 * md0, axis=-1)
    )


def _unresolved(eb: Eigenbasis, rows: np.ndarray, J: np.ndarray, total: int, which=None) -> PlacementError:
    """The error for candidates whose exact cost the iteration could not resolve.

    ``J`` (B,): the iteration's last cost estimates (NaN where it has none).  The message
    names the cause: estimates below the resolution floor, or an iteration that did not
    verify a stabilizing solution (only at signal-to-noise ratios beyond ~1e28).
    """
    rows = np.asarray(rows)
    s = snr(eb, rows).reshape(rows.shape[0], -1).max(axis=1)
    where = (f"gage sets {which.tolist()[:10]}" if which is not None else
             "first gage row " + np.array2string(rows[0, 0], precision=3, separator=", ", max_line_width=10**6))
    with np.errstate(invalid="ignore"):
        floor = np.isfinite(J) & (J < J_RESOLUTION * eb.J0)
    causes = []
    if floor.any():
        causes.append(
            f"{int(floor.sum())} of them observe the off-track motion almost perfectly: J = J_open - (variance of "
            f"the off-track estimate) falls below {J_RESOLUTION:.1e} J_open, where double precision has no digits left"
        )
    if (~floor).any():
        causes.append(
            f"for {int((~floor).sum())} the Newton-Kleinman iteration did not reach a verified stabilizing solution "
            "(the solver is built for ratios up to ~1e28)"
        )
    return PlacementError(
        f"exact LQG cost not resolved for {rows.shape[0]} of {total} candidates ({where}): gage "
        f"signal-to-noise ratio up to {s.max():.1e} (w/v = {eb.plant.w / eb.plant.v:.3g}); " + "; ".join(causes) + ". "
        "Check that the modes really move the off-track output (J_open at the design w) and how w was scaled"
    )


def lqg_cost(
    plant: ModalPlant | Eigenbasis,
    rows: np.ndarray,
    *,
    continuation: bool = False,
    tol: float = 1e-10,
    max_sweeps: int = 40,
    chunk: int = 1024,
) -> LQGResult:
    """Exact cheap-control LQG cost ``tr(M D^T D)`` (eqs. 22, 24) of single-gage candidates.

    Parameters
    ----------
    plant : ModalPlant or Eigenbasis
        The modal plant (or its precomputed eigenbasis).
    rows : (..., n) float, or (P, T, n) with ``continuation``
        Gage output per unit modal coordinate of every candidate (``K_sense`` times the
        Mohr-projected modal strain, eqs. 2, 38), V.
    continuation : bool
        Treat axis -2 as an ordered parameter (the gage angle) and start each angle from
        the extrapolated solutions of the previous ones (fewer sweeps; same answer).
    tol : float
        Relative step tolerance of the iteration (the costs are accurate to about ``tol``).
    chunk : int
        Candidates per batch.  Kept small on purpose: the (chunk, 2n) x (2n, 2n) products
        then stay on OpenBLAS's single-thread path, which on a loaded machine is ~10x
        faster than its threaded path for these skinny matrices.

    Returns
    -------
    LQGResult
        ``J`` and ``m_diag`` with the shape of ``rows`` minus the last axis (plus ``n``).

    Examples
    --------
    One lightly damped mode; the exact cost agrees with scipy's Riccati solver:

    >>> import numpy as np, scipy.linalg as sl
    >>> from placement.model import ModalPlant
    >>> p = ModalPlant(omega=[2e4], zeta=[0.02], offtrack=[1e-7], dist=[[4e8]], w=1e-7, v=1e-15)
    >>> res = lqg_cost(p, np.array([[3e-4]]))
    >>> C = p.C(np.array([[3e-4]]))
    >>> M = sl.solve_continuous_are(p.A().T, C.T, p.w * p.Bw() @ p.Bw().T, [[p.v]])
    >>> bool(np.isclose(res.J[0], (p.D() @ M @ p.D().T)[0, 0], rtol=1e-8))
    True
    """
    eb = plant if isinstance(plant, Eigenbasis) else Eigenbasis.of(plant)
    n = eb.plant.n_modes
    rows = np.asarray(rows, dtype=float)
    if rows.shape[-1] != n:
        raise PlacementError(f"gage rows have {rows.shape[-1]} modes, the plant has {n}")
    sg = _Single(eb)
    stats = {"sweeps": 0, "fallback": 0}

    compiled = _compiled()

    def solve(c, u0):
        if u0 is None:
            u0 = _oldham_start(eb, c)
        if compiled:  # the same steps in one compiled pass per candidate
            Jc, mdc, u, ok, sw = sg.solve_compiled(c, u0, tol, max_sweeps)
        else:
            pc = sg.pc(c)
            e = (c * eb.plant.omega) * pc
            u, ok, sw = sg.sweeps(c, e, u0, tol, max_sweeps)
            Jc, mdc = sg.cost(c, np.where(ok[:, None], u, 0.0), pc)
            ok &= _checks(eb, Jc, mdc)
        stats["sweeps"] = max(stats["sweeps"], sw)
        if not ok.all():
            bad = np.flatnonzero(~ok)
            stats["fallback"] += bad.size
            G, Jb, conv = _nk_general(eb, c[bad][:, None, :])
            mdb = _mdiag(eb, G)
            good = conv & _checks(eb, Jb, mdb)
            if not good.all():
                raise _unresolved(eb, c[bad[~good]][:, None, :], Jb[~good], c.shape[0])
            Jc[bad], mdc[bad] = Jb, mdb
            u[bad] = G[:, :n, 0] * (c[bad] * eb.plant.omega)
        return Jc, mdc, u

    if not continuation:
        shape = rows.shape[:-1]
        flat = rows.reshape(-1, n)
        J = np.empty(flat.shape[0])
        md = np.empty((flat.shape[0], n))
        for start in range(0, flat.shape[0], chunk):
            sl_ = slice(start, start + chunk)
            J[sl_], md[sl_], _ = solve(flat[sl_], None)
        return LQGResult(J.reshape(shape), md.reshape(shape + (n,)), eb.J0, stats["sweeps"], stats["fallback"])

    if rows.ndim != 3:
        raise PlacementError(f"continuation needs rows of shape (P, T, n), got {rows.shape}")
    P, T, _ = rows.shape
    J = np.empty((P, T))
    md = np.empty((P, T, n))
    for start in range(0, P, chunk):
        sl_ = slice(start, start + chunk)
        hist: list[np.ndarray] = []
        for k in range(T):
            if len(hist) >= 3:
                u0 = 3 * hist[-1] - 3 * hist[-2] + hist[-3]
            elif len(hist) == 2:
                u0 = 2 * hist[-1] - hist[-2]
            elif hist:
                u0 = hist[-1]
            else:
                u0 = None
            J[sl_, k], md[sl_, k], u = solve(rows[sl_, k], u0)
            hist = (hist + [u])[-3:]
    return LQGResult(J, md, eb.J0, stats["sweeps"], stats["fallback"])


def lqg_cost_multi(plant: ModalPlant | Eigenbasis, rows: np.ndarray, *, chunk: int = 512) -> LQGResult:
    """Exact cost of candidate *sets* of ``r`` gages (joint Riccati eq. 22).

    ``rows`` (..., r, n): gage gains of each set; returns ``J`` of shape ``(...)``.
    Batched Newton-Kleinman from the zero gain (monotone, stabilizing).
    """
    eb = plant if isinstance(plant, Eigenbasis) else Eigenbasis.of(plant)
    n = eb.plant.n_modes
    rows = np.asarray(rows, dtype=float)
    if rows.ndim < 2 or rows.shape[-1] != n:
        raise PlacementError(f"gage rows must have shape (..., r, {n}), got {rows.shape}")
    shape = rows.shape[:-2]
    r = rows.shape[-2]
    flat = rows.reshape(-1, r, n)
    J = np.empty(flat.shape[0])
    md = np.empty((flat.shape[0], n))
    for start in range(0, flat.shape[0], chunk):
        c = flat[start : start + chunk]
        G, Jc, conv = _nk_general(eb, c)
        mdc = _mdiag(eb, G)
        ok = conv & _checks(eb, Jc, mdc)
        if not ok.all():
            raise _unresolved(eb, c[~ok], Jc[~ok], c.shape[0], start + np.flatnonzero(~ok))
        J[start : start + c.shape[0]] = Jc
        md[start : start + c.shape[0]] = mdc
    return LQGResult(J.reshape(shape), md.reshape(shape + (n,)), eb.J0, 0, 0)


def riccati_reference(plant: ModalPlant, rows: np.ndarray) -> tuple[float, np.ndarray]:
    """Straightforward reference for ONE candidate: ``scipy.linalg.solve_continuous_are``.

    ``rows`` (n,) or (r, n).  Returns ``(J, M)``.  For tests and benchmarks only.  The
    equation is first made well scaled (time in units of ``1/max(omega)``, states scaled by
    the open-loop standard deviations) -- with SI suspension data the raw equation has
    entries spanning ~40 decades and scipy's Schur method then loses about 5 digits.
    """
    import scipy.linalg as sl

    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    C = plant.C(rows)
    Bw = plant.Bw()
    A = plant.A()
    Q = plant.w * Bw @ Bw.T
    t0 = float(plant.omega.max())
    P0 = sl.solve_continuous_lyapunov(A / t0, -Q / t0)
    s = 1.0 / np.sqrt(np.maximum(np.abs(np.diag(P0)), 1e-300))
    S, Si = np.diag(s), np.diag(1.0 / s)
    As, Cs, Qs = S @ A @ Si / t0, C @ Si, S @ Q @ S / t0
    Ms = sl.solve_continuous_are(As.T, Cs.T, Qs, plant.v * t0 * np.eye(C.shape[0]))
    M = Si @ Ms @ Si
    D = plant.D()
    return float((D @ M @ D.T)[0, 0]), M
