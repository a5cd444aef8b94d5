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
    tol2 = tol * tol
    y = np.empty(2 * n)
    xr = np.empty(2 * n)
    worst = 0
    for b in range(B):
        for p in range(n):
            out[b, p] = u[b, p]
        used = max_sweeps
        conv = False
        d2prev = np.inf
        for k in range(1, max_sweeps + 1):
            for p in range(n):
                xr[2 * p] = out[b, p].real
                xr[2 * p + 1] = out[b, p].imag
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
                x = out[b, p]
                G = x * t - e[b, p]
                Gu = t - h1[p] * x
                Gub = h2[p] * x
                det = (Gu.real * Gu.real + Gu.imag * Gu.imag) - (Gub.real * Gub.real + Gub.imag * Gub.imag)
                # Wirtinger Newton step of G(u, conj u) = 0, dG/du = Gu, dG/dconj(u) = -Gub
                delta = -(Gu.conjugate() * G + Gub * G.conjugate()) / det
                x = x + delta
                out[b, p] = x
                dd = delta.real * delta.real + delta.imag * delta.imag
                uu = x.real * x.real + x.imag * x.imag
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
        ok[b] = conv
        if used > worst:
            worst = used
    return worst
