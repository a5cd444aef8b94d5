"""The compiled kernel of :func:`placement.top_eig.top_eig_compiled` (numba, nopython; compiled
once and cached on disk).  Algorithm, accuracy and certificate: :mod:`placement.top_eig`."""

import numba
import numpy as np

#: Smallest pivot magnitude of the Sturm count (the matrices are scaled to ``max P_ii = 1``).
PIVMIN = 1e-290


@numba.njit(cache=True, nogil=True, error_model="numpy")
def sturm(a, e2, x):
    """Number of eigenvalues below ``x`` of the symmetric tridiagonal ``T`` with diagonal ``a``
    (m,) and squared off-diagonal ``e2`` (m - 1 used): negative pivots of ``T - x I = L D L^T``."""
    m = a.size
    count = 0
    q = 1.0
    for i in range(m):
        q = a[i] - x - (e2[i - 1] / q if i > 0 else 0.0)
        if abs(q) < PIVMIN:  # a zero pivot counts as negative (LAPACK dstebz's pivmin)
            q = -PIVMIN
        if q < 0.0:
            count += 1
    return count


#: Candidates per group: the tridiagonalization runs on ``LANES`` matrices at once, the group
#: index innermost, so that every scalar operation of the algorithm is a SIMD loop. The kernel
#: gets the count at run time (argument ``lanes``): with a compile-time count LLVM unrolls the
#: lane loops into scalar code (measured 2.6 us per 16x16 matrix); with a run-time count it
#: vectorizes them (AVX2: 1.3-1.5 us at 32-64 lanes, 2026-12-25, load 7). On the bundled
#: suspension's candidates (criterion, one thread, load 4.3): 32 lanes 1.16-1.19 us, 64 lanes
#: 1.01-1.03, 128 lanes 0.95-0.97 (the work arrays, 262 kB, still in the L2 cache), 256 1.04.
LANES = 128


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def _tridiagonalize(K, d, b0, A, a, e2, scale):
    """Householder tridiagonalization of ``P_l = diag(d[b0 + l]) K diag(d[b0 + l]) / scale_l``,
    ``l < nl`` lanes (``nl = A.shape[2]``; rows past the end of ``d`` repeat its last row):
    diagonals into ``a`` (m, nl), squared off-diagonals into ``e2`` (m, nl), the scale (largest
    diagonal entry of ``P_l``; 1 for a zero matrix) into ``scale`` (nl). ``A`` (m, m, nl) is
    work space."""
    B, m = d.shape
    nl = A.shape[2]  # lanes: a run-time count, so that LLVM vectorizes the lane loops
    v = np.empty((m, nl))
    p = np.empty((m, nl))
    dl = np.empty((m, nl))
    nrm = np.empty(nl)
    alpha = np.empty(nl)
    w2 = np.empty(nl)
    c = np.empty(nl)
    for l in range(nl):
        b = min(b0 + l, B - 1)
        s = 0.0
        for i in range(m):
            dl[i, l] = d[b, i]
            s = max(s, K[i, i] * d[b, i] * d[b, i])
        scale[l] = s if s > 0.0 else 1.0
    # 1. P, lower triangle, scaled
    for i in range(m):
        for j in range(i + 1):
            for l in range(nl):
                A[i, j, l] = K[i, j] * dl[i, l] * dl[j, l] / scale[l]
    # 2. Householder reflections H_k = I - 2 v v^T / v^T v, k = 0 .. m - 3
    for k in range(m - 2):
        for l in range(nl):
            nrm[l] = 0.0
        for i in range(k + 1, m):
            for l in range(nl):
                nrm[l] += A[i, k, l] * A[i, k, l]
        for l in range(nl):
            a[k, l] = A[k, k, l]
            e2[k, l] = nrm[l]
            r = np.sqrt(nrm[l])
            alpha[l] = r if A[k + 1, k, l] < 0.0 else -r
        for i in range(k + 1, m):
            for l in range(nl):
                v[i, l] = A[i, k, l]
                p[i, l] = 0.0
        for l in range(nl):
            v[k + 1, l] -= alpha[l]
            w2[l] = 0.0
        for i in range(k + 1, m):
            for l in range(nl):
                w2[l] += v[i, l] * v[i, l]
        for l in range(nl):
            w2[l] = 2.0 / w2[l] if w2[l] > 0.0 else 0.0  # 2 / v^T v (0: no reflection needed)
        # p = (2 / v^T v) A22 v from the lower triangle
        for i in range(k + 1, m):
            for j in range(k + 1, i):
                for l in range(nl):
                    p[i, l] += A[i, j, l] * v[j, l]
                    p[j, l] += A[i, j, l] * v[i, l]
            for l in range(nl):
                p[i, l] += A[i, i, l] * v[i, l]
        for l in range(nl):
            c[l] = 0.0
        for i in range(k + 1, m):
            for l in range(nl):
                p[i, l] *= w2[l]
                c[l] += p[i, l] * v[i, l]
        # w = p - (p^T v / v^T v) v ;  A22 -= v w^T + w v^T
        for l in range(nl):
            c[l] *= 0.5 * w2[l]
        for i in range(k + 1, m):
            for l in range(nl):
                p[i, l] -= c[l] * v[i, l]
        for i in range(k + 1, m):
            for j in range(k + 1, i + 1):
                for l in range(nl):
                    A[i, j, l] -= v[i, l] * p[j, l] + p[i, l] * v[j, l]
    for l in range(nl):
        a[m - 2, l] = A[m - 2, m - 2, l]
        a[m - 1, l] = A[m - 1, m - 1, l]
        e2[m - 2, l] = A[m - 1, m - 2, l] * A[m - 1, m - 2, l]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _largest(a, e2, tau):
    """Largest eigenvalue of the symmetric tridiagonal with diagonal ``a`` (m,) and squared
    off-diagonal ``e2`` (m - 1 used): Laguerre, certified by two Sturm counts, else bisection."""
    m = a.size
    # 3. Laguerre from the Gershgorin upper bound
    hi = -np.inf
    for i in range(m):
        r = 0.0
        if i > 0:
            r += np.sqrt(e2[i - 1])
        if i < m - 1:
            r += np.sqrt(e2[i])
        hi = max(hi, a[i] + r)
    x = hi
    for _ in range(40):
        # leading minors of T - x I and their first two derivatives in x
        p0, p1 = 1.0, a[0] - x
        d0, d1 = 0.0, -1.0
        s0, s1 = 0.0, 0.0
        for i in range(1, m):
            u = a[i] - x
            p2 = u * p1 - e2[i - 1] * p0
            d2 = -p1 + u * d1 - e2[i - 1] * d0
            s2 = -2.0 * d1 + u * s1 - e2[i - 1] * s0
            p0, p1, d0, d1, s0, s1 = p1, p2, d1, d2, s1, s2
        if p1 == 0.0:
            break
        G = d1 / p1
        H = G * G - s1 / p1
        disc = (m - 1) * (m * H - G * G)
        den = abs(G) + np.sqrt(max(disc, 0.0))
        if den == 0.0:
            break
        step = m / den  # x moves left, towards the largest root
        x -= step
        if step <= 2.2e-16 * abs(x):
            break
    # 4. certificate, else bisection
    lo_ok = sturm(a, e2, x * (1.0 - tau)) < m
    hi_ok = sturm(a, e2, x * (1.0 + tau)) == m
    if not (lo_ok and hi_ok):
        lo = -hi
        for i in range(m):
            lo = max(lo, a[i])
        lo = lo * (1.0 - 1e-15)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if sturm(a, e2, mid) == m:
                hi = mid
            else:
                lo = mid
            if hi - lo <= 2.2e-16 * hi:
                break
        x = 0.5 * (lo + hi)
    return x


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _largest_lanes(a, e2, tau, x, ok):
    """:func:`_largest`'s Laguerre iteration and certificate on the ``nl`` lanes of ``a``, ``e2``
    (m, nl) at once (lane loops innermost: SIMD), the same operations in the same order per
    lane: ``x`` (nl) the largest eigenvalues, ``ok[l]`` whether lane ``l``'s certificate holds
    (else :func:`_largest` is to be called for it: bisection)."""
    m, nl = a.shape
    hi = np.empty(nl)
    p0 = np.empty(nl)
    p1 = np.empty(nl)
    d0 = np.empty(nl)
    d1 = np.empty(nl)
    s0 = np.empty(nl)
    s1 = np.empty(nl)
    done = np.zeros(nl, dtype=np.bool_)
    for l in range(nl):
        hi[l] = -np.inf
    for i in range(m):
        for l in range(nl):
            r = 0.0
            if i > 0:
                r += np.sqrt(e2[i - 1, l])
            if i < m - 1:
                r += np.sqrt(e2[i, l])
            hi[l] = max(hi[l], a[i, l] + r)
    for l in range(nl):
        x[l] = hi[l]
    for _ in range(40):
        for l in range(nl):
            p0[l] = 1.0
            p1[l] = a[0, l] - x[l]
            d0[l] = 0.0
            d1[l] = -1.0
            s0[l] = 0.0
            s1[l] = 0.0
        for i in range(1, m):
            for l in range(nl):
                u = a[i, l] - x[l]
                e = e2[i - 1, l]
                p2 = u * p1[l] - e * p0[l]
                d2 = -p1[l] + u * d1[l] - e * d0[l]
                s2 = -2.0 * d1[l] + u * s1[l] - e * s0[l]
                p0[l] = p1[l]
                p1[l] = p2
                d0[l] = d1[l]
                d1[l] = d2
                s0[l] = s1[l]
                s1[l] = s2
        n_done = 0
        for l in range(nl):
            q = p1[l]
            G = d1[l] / q
            H = G * G - s1[l] / q
            disc = (m - 1) * (m * H - G * G)
            den = abs(G) + np.sqrt(max(disc, 0.0))
            step = m / den
            stop = done[l] or q == 0.0 or den == 0.0
            xn = x[l] - step
            x[l] = x[l] if stop else xn
            done[l] = stop or step <= 2.2e-16 * abs(xn)
            n_done += done[l]
        if n_done == nl:
            break
    # certificate: Sturm counts at x (1 - tau) and x (1 + tau), as :func:`sturm`
    ql = p0  # work arrays reused
    qh = p1
    cl = d0
    ch = d1
    for i in range(m):
        for l in range(nl):
            u = a[i, l]
            vl = u - x[l] * (1.0 - tau) - (e2[i - 1, l] / ql[l] if i > 0 else 0.0)
            vh = u - x[l] * (1.0 + tau) - (e2[i - 1, l] / qh[l] if i > 0 else 0.0)
            vl = -PIVMIN if abs(vl) < PIVMIN else vl
            vh = -PIVMIN if abs(vh) < PIVMIN else vh
            ql[l] = vl
            qh[l] = vh
            cl[l] = (cl[l] if i > 0 else 0.0) + (1.0 if vl < 0.0 else 0.0)
            ch[l] = (ch[l] if i > 0 else 0.0) + (1.0 if vh < 0.0 else 0.0)
    for l in range(nl):
        ok[l] = cl[l] < m and ch[l] == m


@numba.njit(cache=True, nogil=True, error_model="numpy")
def top_eig_kernel(K, d, tau, out, lanes):
    """``out[b] = lambda_max(diag(d[b]) K diag(d[b]))`` for ``K`` (m, m) symmetric positive
    definite, ``d`` (B, m); 0 where that matrix is zero. ``lanes``: matrices tridiagonalized at
    once (:data:`LANES`)."""
    B, m = d.shape
    nl = lanes
    A = np.empty((m, m, nl))
    a = np.empty((m, nl))
    e2 = np.zeros((m, nl))
    scale = np.empty(nl)
    at = np.empty(m)
    et = np.zeros(m)
    x = np.empty(nl)
    ok = np.empty(nl, dtype=np.bool_)
    for b0 in range(0, B, nl):
        _tridiagonalize(K, d, b0, A, a, e2, scale)
        _largest_lanes(a, e2, tau, x, ok)
        for l in range(min(nl, B - b0)):
            zero = True
            for i in range(m):
                if d[b0 + l, i] != 0.0:
                    zero = False
            if zero:
                out[b0 + l] = 0.0
                continue
            if ok[l]:
                out[b0 + l] = x[l] * scale[l]
                continue
            for i in range(m):
                at[i] = a[i, l]
                et[i] = e2[i, l]
            out[b0 + l] = _largest(at, et, tau) * scale[l]

