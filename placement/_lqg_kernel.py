"""The compiled block-Newton sweeps of :meth:`placement.lqg._Single.sweeps` (numba, nopython,
no GIL; compiled once and cached on disk). Equations and convergence: :mod:`placement.lqg`."""

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, error_model="numpy")
def sweeps_kernel(e, u, W, h1, h2, tol, max_sweeps, out, ok):
    """Block-Newton sweeps of ``u (1 - H u / v) = e`` for every candidate, each until its own
    step is below ``tol`` (relative, max over modes) or ``max_sweeps`` sweeps.

    Parameters
    ----------
    e, u : (B, n) complex128
        Right-hand side and start of every candidate (``u`` is not modified).
    W : (2n, 2n) float64
        ``s / v`` of the interleaved real view: ``s(u) / v = (u.view(float) @ W).view(complex)``.
    h1 : (n,) complex128, h2 : (n,) float64
        The diagonal couplings ``H_pp / v`` and ``H_p,p+n / v`` (each mode's 2x2 block, exact).
    tol : float
    max_sweeps : int
    out : (B, n) complex128
        The last iterate of every candidate.
    ok : (B,) bool
        Converged with a finite iterate.

    Returns
    -------
    int
        Sweeps of the slowest candidate (``max_sweeps`` when one did not converge), as the
        batched numpy path counts them.
    """
    B, n = u.shape
    y = np.empty(2 * n)
    xr = np.empty(2 * n)
    worst = 0
    for b in range(B):
        for p in range(n):
            out[b, p] = u[b, p]
        conv, used = _sweep_one(e[b], out[b], W, h1, h2, tol, max_sweeps, y, xr)
        ok[b] = conv
        if used > worst:
            worst = used
    return worst


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sweep_one(e, x, W, h1, h2, tol, max_sweeps, y, xr):
    """The sweeps of one candidate: ``e`` (n,) complex, ``x`` (n,) complex start, overwritten
    by the last iterate; ``y``, ``xr`` (2n,) work space. Returns (converged, sweeps used)."""
    n = x.size
    tol2 = tol * tol
    used = max_sweeps
    conv = False
    d2prev = np.inf
    for k in range(1, max_sweeps + 1):
        for p in range(n):
            xr[2 * p] = x[p].real
            xr[2 * p + 1] = x[p].imag
        y[:] = 0.0
        for i in range(2 * n):  # y = xr @ W, rows of W innermost (contiguous)
            xi = xr[i]
            for j in range(2 * n):
                y[j] += xi * W[i, j]
        d2 = 0.0
        u2 = 0.0
        finite = True
        for p in range(n):
            t = 1.0 - complex(y[2 * p], y[2 * p + 1])
            xp = x[p]
            G = xp * t - e[p]
            Gu = t - h1[p] * xp
            Gub = h2[p] * xp
            det = (Gu.real * Gu.real + Gu.imag * Gu.imag) - (Gub.real * Gub.real + Gub.imag * Gub.imag)
            # Wirtinger Newton step of G(u, conj u) = 0, dG/du = Gu, dG/dconj(u) = -Gub
            delta = -(Gu.conjugate() * G + Gub * G.conjugate()) / det
            xp = xp + delta
            x[p] = xp
            dd = delta.real * delta.real + delta.imag * delta.imag
            uu = xp.real * xp.real + xp.imag * xp.imag
            if not (np.isfinite(dd) and np.isfinite(uu)):
                finite = False
            if dd > d2:
                d2 = dd
            if uu > u2:
                u2 = uu
        if not finite:
            break  # stays non-finite: not converged, as in the numpy path
        # the step, and for a linearly converging candidate the error left after it
        # (step x rho / (1 - rho), rho = ratio of the last two steps), below tol
        if d2 <= tol2 * u2:
            rho = np.sqrt(d2 / d2prev) if d2prev > 0.0 else 0.0
            f = rho / (1.0 - rho) if rho < 1.0 else np.inf
            if d2 * max(1.0, f * f) <= tol2 * u2:
                conv = True
                used = k
                break
        d2prev = d2
    return conv, used


#: Candidates per group of :func:`solve_lanes` (a run-time count: LLVM vectorizes the lane loops).
#: Bundled suspension, lqg_exact one thread (load 5.3-5.5, interleaved): 16 lanes 0.79-0.82 us/cand
#: at the default w and 1.13-1.38 at the design run's, 32 lanes 0.70-0.82 and 1.08-1.18.
LANES = 32


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _times_w(xr, xi_, W, z, y):
    """``y[:, l] = W' z[:, l]`` on every lane ``l``, ``z`` the lanes' ``u`` (n, L) interleaved
    as (re, im) pairs into (2n, L): the sweep's one coupling product, lane index innermost."""
    n, L = xr.shape
    n2 = 2 * n
    for p in range(n):
        for l in range(L):
            z[2 * p, l] = xr[p, l]
            z[2 * p + 1, l] = xi_[p, l]
    for j in range(n2):
        for l in range(L):
            y[j, l] = 0.0
    for i in range(n2):
        for j in range(n2):
            w = W[i, j]
            for l in range(L):
                y[j, l] += z[i, l] * w


@numba.njit(cache=True, nogil=True, error_model="numpy")
def solve_lanes(c, u0, om, Pw, W, h1, h2, dtn, Qr, P0pair, Hdiag, Hpair, v, J0, J_floor, md0,
                tol, max_sweeps, lanes, u, J, md, ok):
    """One batch of :func:`placement.lqg.lqg_cost`: ``pc`` and ``e``, the block-Newton sweeps
    (those of :func:`_sweep_one`), the cost ``J``, ``m_diag`` and the sign checks, as
    ``_Single.pc``, ``_Single.cost`` and ``placement.lqg._checks`` compute them -- on groups of
    ``lanes`` candidates at once, the candidate index innermost in every loop (SIMD), complex
    arithmetic written out in real and imaginary parts. The sweeps keep ``lanes`` candidates
    in flight: a lane whose candidate has converged (or failed) takes the next one, so that a
    slow candidate does not hold up the others; each candidate gets exactly the operations
    of :func:`_sweep_one`, whatever its lane and neighbours. The cost and the checks then run
    on groups of ``lanes`` converged candidates. Equal to the numpy path to rounding.

    Parameters
    ----------
    c : (B, n) float64
        Gage rows (V per unit modal coordinate).
    u0 : (B, n) complex128
        Starts of the sweeps.
    om, dtn, P0pair, Hpair, md0 : (n,) float64; h1, Hdiag : (n,) complex128; h2 : (n,) float64
    Pw : (n, 2n), W, Qr : (2n, 2n) float64
        The constants of ``placement.lqg._Single`` (``dtn = D V`` of the first n eigenvectors).
    v, J0, J_floor : float
        Sensor noise intensity, open-loop cost J_open (m^2), resolution floor (m^2).
    tol : float
    max_sweeps : int
    lanes : int
        Candidates per group (:data:`LANES`).
    u : (B, n) complex128
        Out: the last iterate of every candidate.
    J : (B,) float64, md : (B, n) float64
        Out: the cost (m^2) and the diagonal of the Riccati solution's modal displacements
        where ``ok`` (unspecified elsewhere).
    ok : (B,) bool
        Out: converged, finite, and the checks hold (else the caller's fallback solves it).

    Returns
    -------
    int
        Sweeps of the slowest candidate, as :func:`sweeps_kernel`.
    """
    B, n = c.shape
    L = lanes
    n2 = 2 * n
    tol2 = tol * tol
    xr = np.empty((n, L))
    xi_ = np.empty((n, L))
    er = np.empty((n, L))
    ei = np.empty((n, L))
    pr = np.empty((n, L))
    pim = np.empty((n, L))
    cw = np.empty((n, L))
    z = np.empty((n2, L))  # interleaved real view of the iterate
    y = np.empty((n2, L))  # z @ W
    d2 = np.empty(L)
    u2 = np.empty(L)
    d2prev = np.empty(L)
    fin = np.empty(L)
    done = np.empty(L, dtype=np.bool_)  # lane idle (no candidate) or its candidate finished
    cand = np.empty(L, dtype=np.int64)  # the lane's candidate
    k_l = np.empty(L, dtype=np.int64)  # sweeps of the lane's candidate so far
    conv = np.zeros(B, dtype=np.bool_)
    q = np.empty(L)
    good = np.empty(L, dtype=np.bool_)
    worst = 0
    nxt = 0
    for l in range(L):
        done[l] = True
        cand[l] = 0
        for p in range(n):
            xr[p, l] = 0.0
            xi_[p, l] = 0.0
            er[p, l] = 0.0
            ei[p, l] = 0.0
    active = 0
    while True:
        # lanes without a candidate take the next one: its start and e = (c omega) pc
        for l in range(L):
            if done[l] and nxt < B:
                b = nxt
                nxt += 1
                cand[l] = b
                done[l] = False
                k_l[l] = 0
                d2prev[l] = np.inf
                active += 1
                for p in range(n):
                    re = 0.0
                    im = 0.0
                    for i in range(n):
                        cwi = c[b, i] * om[i]
                        re += cwi * Pw[i, 2 * p]
                        im += cwi * Pw[i, 2 * p + 1]
                    cwp = c[b, p] * om[p]
                    er[p, l] = cwp * re
                    ei[p, l] = cwp * im
                    xr[p, l] = u0[b, p].real
                    xi_[p, l] = u0[b, p].imag
        if active == 0:
            break
        # one sweep on every lane (idle lanes are frozen)
        _times_w(xr, xi_, W, z, y)
        for l in range(L):
            d2[l] = 0.0
            u2[l] = 0.0
            fin[l] = 1.0
        for p in range(n):
            h1r, h1i, h2p = h1[p].real, h1[p].imag, h2[p]
            for l in range(L):
                x_r, x_i = xr[p, l], xi_[p, l]
                tr = 1.0 - y[2 * p, l]
                ti = -y[2 * p + 1, l]
                Gr = x_r * tr - x_i * ti - er[p, l]
                Gi = x_r * ti + x_i * tr - ei[p, l]
                Gur = tr - (h1r * x_r - h1i * x_i)
                Gui = ti - (h1r * x_i + h1i * x_r)
                Gbr = h2p * x_r
                Gbi = h2p * x_i
                det = (Gur * Gur + Gui * Gui) - (Gbr * Gbr + Gbi * Gbi)
                # Wirtinger Newton step: delta = -(conj(Gu) G + Gub conj(G)) / det
                dr = -((Gur * Gr + Gui * Gi) + (Gbr * Gr + Gbi * Gi)) / det
                di = -((Gur * Gi - Gui * Gr) + (Gbi * Gr - Gbr * Gi)) / det
                nr = x_r + dr
                ni = x_i + di
                frozen = done[l]
                xr[p, l] = x_r if frozen else nr
                xi_[p, l] = x_i if frozen else ni
                dd = dr * dr + di * di
                uu = nr * nr + ni * ni
                f = 1.0 if (np.isfinite(dd) and np.isfinite(uu)) else 0.0
                fin[l] = min(fin[l], f)
                d2[l] = max(d2[l], dd)
                u2[l] = max(u2[l], uu)
        # finished candidates (converged, non-finite, or out of sweeps) leave their lane
        for l in range(L):
            if done[l]:
                continue
            k_l[l] += 1
            finished = False
            ok_l = False
            if fin[l] == 0.0:
                finished = True  # non-finite: not converged
            else:
                if d2[l] <= tol2 * u2[l]:
                    rho = np.sqrt(d2[l] / d2prev[l]) if d2prev[l] > 0.0 else 0.0
                    f = rho / (1.0 - rho) if rho < 1.0 else np.inf
                    if d2[l] * max(1.0, f * f) <= tol2 * u2[l]:
                        finished = True
                        ok_l = True
                d2prev[l] = d2[l]
            if not finished and k_l[l] >= max_sweeps:
                finished = True
            if finished:
                b = cand[l]
                for p in range(n):
                    u[b, p] = complex(xr[p, l], xi_[p, l])
                conv[b] = ok_l
                used = k_l[l] if ok_l else max_sweeps
                if used > worst:
                    worst = used
                done[l] = True
                active -= 1
    # cost of the converged candidates in groups of L: gamma~ = pc / (1 - s(u) / v),
    # xi = dt gamma~ interleaved, J = J0 + xi Qr xi; m_diag; the sign checks
    for b0 in range(0, B, L):
        nb = min(L, B - b0)
        for i in range(n):
            for l in range(L):
                b = b0 + min(l, nb - 1)  # lanes past the end repeat the last candidate
                cw[i, l] = c[b, i] * om[i]
                xr[i, l] = u[b, i].real
                xi_[i, l] = u[b, i].imag
        for p in range(n):  # pc = (c omega) @ Pw viewed complex
            for l in range(L):
                pr[p, l] = 0.0
                pim[p, l] = 0.0
            for i in range(n):
                a_r = Pw[i, 2 * p]
                a_i = Pw[i, 2 * p + 1]
                for l in range(L):
                    pr[p, l] += cw[i, l] * a_r
                    pim[p, l] += cw[i, l] * a_i
        _times_w(xr, xi_, W, z, y)
        for l in range(L):
            good[l] = conv[b0 + min(l, nb - 1)]
        for p in range(n):
            for l in range(L):
                dre = 1.0 - y[2 * p, l]
                dim = -y[2 * p + 1, l]
                den = dre * dre + dim * dim
                gr = (pr[p, l] * dre + pim[p, l] * dim) / den
                gi = (pim[p, l] * dre - pr[p, l] * dim) / den
                z[2 * p, l] = dtn[p] * gr  # z now holds xi
                z[2 * p + 1, l] = dtn[p] * gi
                g2r = gr * gr - gi * gi
                g2i = 2.0 * gr * gi
                mp = om[p] * om[p] * (P0pair[p] + (2.0 * (Hdiag[p].real * g2r - Hdiag[p].imag * g2i)
                                                  + 2.0 * Hpair[p] * (gr * gr + gi * gi)) / v)
                y[p, l] = mp  # y[:n] now holds m_diag (y[p] was read at p/2 or before)
                if not (np.isfinite(mp) and mp >= -1e-6 * md0[p]):
                    good[l] = False
        for l in range(L):
            q[l] = 0.0
        for i in range(n2):
            for l in range(L):
                cw[0, l] = 0.0  # cw[0] reused as the accumulator r_i
            for j in range(n2):
                qji = Qr[j, i]
                for l in range(L):
                    cw[0, l] += z[j, l] * qji
            for l in range(L):
                q[l] += cw[0, l] * z[i, l]
        for l in range(nb):
            b = b0 + l
            Jb = J0 + q[l]
            J[b] = Jb
            for p in range(n):
                md[b, p] = y[p, l]
            ok[b] = good[l] and np.isfinite(Jb) and Jb >= J_floor and Jb <= J0 * (1.0 + 1e-9)
    return worst
