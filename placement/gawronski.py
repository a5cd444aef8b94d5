"""Gawronski's modal-norm placement indices (Gawronski, ch. 7; modal norms ch. 5).

For a flexible structure in modal coordinates every mode ``i`` with a single sensor ``k``
is the rank-one transfer function ``c_ki h_i(s) f_i^T``: its H2, H-infinity and Hankel norms
are ``|c_ki| ||f_i||_2`` times the norm ``nu_i`` of the unit mode ``h_i`` (with Gawronski's
approximations (5.21)/(5.22): ``nu = 1/(2 sqrt(zeta w))``, ``1/(2 zeta w)``, ``1/(4 zeta w)``
for a sensor reading the modal *rate*; a displacement sensor divides by ``w``, an
accelerometer multiplies by ``w``).  Here the unit norms are computed exactly per mode
(continuous time, or discrete time after a zero-order hold with step ``dt``).

Placement indices (7.8)/(7.10), optionally weighted, are normalized either by the norm of
the full candidate set ("global") or, as in code B.6 and REFERENCES.md for Ex 7.2/7.6, by
each mode's maximum over the candidates ("mode").  Candidate indices over several modes
combine as the rms sum for H2 (7.16) and the maximum for H-infinity/Hankel (7.17); the
correlation filter of sec. 7.4 (7.22-7.23) removes candidates that duplicate a better one.
"""

from __future__ import annotations

import numpy as np

from .errors import PlacementError

__all__ = ["unit_mode_norms", "modal_norms", "placement_indices", "combine", "correlation_filter"]

_KINDS = ("h2", "hinf", "hankel")
_SENSORS = ("displacement", "rate", "acceleration")


def _mode_ss(w: float, z: float, sensor: str):
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    B = np.array([[0.0], [1.0]])
    C = {"displacement": np.array([[1.0, 0.0]]), "rate": np.array([[0.0, 1.0]]), "acceleration": np.array([[-w * w, -2 * z * w]])}[sensor]
    Dm = np.array([[1.0]]) if sensor == "acceleration" else np.array([[0.0]])
    return A, B, C, Dm


def unit_mode_norms(omega, zeta, kind: str = "h2", sensor: str = "displacement", dt: float | None = None, approx: bool = False) -> np.ndarray:
    """Norm of each unit mode ``1/(s^2 + 2 zeta w s + w^2)`` times the sensor factor, (n,).

    Parameters
    ----------
    kind : {"h2", "hinf", "hankel"}
    sensor : {"displacement", "rate", "acceleration"}
        What the sensor reads of the modal coordinate (a strain gage: displacement).
    dt : float, optional
        Sample time for the zero-order-hold discrete-time norms (Gawronski sec. 4.x/5.x);
        the discrete H2 norm is the l2 norm of the pulse response.
    approx : bool
        Use Gawronski's closed forms (5.21, 5.22 with the corrected (5.24)) instead.
        For the acceleration output the feed-through of an accelerometer collocated with
        the force is ignored (non-collocated case, the usual one).

    Examples
    --------
    REFERENCES.md modal H2 sanity value ``|| w^2 / (s^2 + 2 zeta w s + w^2) ||_2 = sqrt(w / (4 zeta))``:

    >>> w, z = 2.0, 0.1
    >>> round(float(unit_mode_norms([w], [z])[0] * w * w), 4)
    2.2361
    """
    import scipy.linalg as sl

    if kind not in _KINDS:
        raise PlacementError(f"norm kind must be one of {_KINDS}, got {kind!r}")
    if sensor not in _SENSORS:
        raise PlacementError(f"sensor must be one of {_SENSORS}, got {sensor!r}")
    omega = np.asarray(omega, dtype=float).reshape(-1)
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), omega.shape)
    if np.any(zeta <= 0):
        raise PlacementError("modal norms need zeta > 0 for every mode")
    fac = {"displacement": 1.0 / omega**2, "rate": 1.0 / omega, "acceleration": np.ones_like(omega)}[sensor]
    if approx and dt is None:
        base = {"h2": 1 / (2 * np.sqrt(zeta * omega)), "hinf": 1 / (2 * zeta * omega), "hankel": 1 / (4 * zeta * omega)}[kind]
        return base * fac * omega
    # frequency scaling s = omega p: G(s) = g(s / omega) / omega^2 with the unit-frequency mode
    # g(p) = 1 / (p^2 + 2 zeta p + 1); rate and acceleration outputs add omega, omega^2.
    # Hankel and H-infinity norms are invariant to the scaling, the continuous H2 norm gains
    # sqrt(omega); a ZOH at dt is the ZOH of g at omega dt.  Every 2x2 problem below is then
    # O(1) whatever the units: the SI realization [[0, 1], [-w^2, -2 zeta w]] (w ~ 1e5 rad/s)
    # made scipy's Lyapunov solver see the eigenvalue sum -2 zeta w as "close to zero"
    # relative to |A| ~ w^2, perturb the equation, and return a negative H2 quadratic form
    # (NaN norms for the suspension's 12-28 kHz modes; REFERENCES.md sqrt(w/(4 zeta)) test).
    out = np.empty(omega.size)
    for i, (w, z) in enumerate(zip(omega, zeta)):  # per mode (2x2), not per candidate
        A, B, C, Dm = _mode_ss(1.0, z, sensor)
        if dt is not None:
            E = sl.expm(np.block([[A, B], [np.zeros((1, 3))]]) * (w * dt))
            A, B = E[:2, :2], E[:2, 2:]
        if kind == "h2":
            if dt is None:
                Wc = sl.solve_continuous_lyapunov(A, -B @ B.T)  # strictly proper part only
                out[i] = _sqrt_form((C @ Wc @ C.T)[0, 0], Wc, C) * np.sqrt(w)
            else:
                Wc = sl.solve_discrete_lyapunov(A, B @ B.T)
                out[i] = _sqrt_form((C @ Wc @ C.T + Dm @ Dm.T)[0, 0], Wc, C)
        elif kind == "hankel":
            if dt is None:
                Wc = sl.solve_continuous_lyapunov(A, -B @ B.T)
                Wo = sl.solve_continuous_lyapunov(A.T, -C.T @ C)
            else:
                Wc = sl.solve_discrete_lyapunov(A, B @ B.T)
                Wo = sl.solve_discrete_lyapunov(A.T, C.T @ C)
            out[i] = np.sqrt(np.max(np.linalg.eigvals(Wc @ Wo).real))
        else:
            out[i] = _peak_gain(A, B, C, Dm, 1.0, z, None if dt is None else w * dt)
    if not np.all(np.isfinite(out)):  # never a silent NaN index
        bad = np.flatnonzero(~np.isfinite(out)).tolist()
        raise PlacementError(f"{kind} norm of modes {bad} is not finite (omega {omega[bad].tolist()} rad/s, "
                             f"zeta {zeta[bad].tolist()}, dt {dt})")
    return out * fac


def _sqrt_form(q: float, W: np.ndarray, C: np.ndarray) -> float:
    """sqrt of a Gramian quadratic form ``q = C W C^T (+ D D^T) >= 0``: a negative value within
    round-off of ``|C|^2 |W|`` is zero; a larger one means a failed solve (NaN, reported)."""
    if q >= 0:
        return float(np.sqrt(q))
    return 0.0 if -q <= 1e-12 * float(np.sum(C * C)) * float(np.abs(W).max()) else float("nan")


def _peak_gain(A, B, C, Dm, w, z, dt):
    """Peak of |G| over frequency for one 2-state mode (grid around the resonance + refine)."""
    import scipy.optimize as so

    def mag(x):
        s = np.exp(1j * x * dt) if dt is not None else 1j * x
        return abs((C @ np.linalg.solve(s * np.eye(2) - A, B) + Dm)[0, 0])

    top = np.pi / dt if dt is not None else 10 * w
    grid = np.unique(np.concatenate([np.linspace(0, top, 2001), w * (1 + z * np.linspace(-8, 8, 401))]))
    grid = grid[(grid >= 0) & (grid <= top)]
    vals = np.array([mag(x) for x in grid])
    k = int(np.argmax(vals))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    if hi > lo:
        r = so.minimize_scalar(lambda x: -mag(x), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * w})
        return max(vals[k], -r.fun)
    return vals[k]


def modal_norms(rows: np.ndarray, force: np.ndarray, omega, zeta, kind: str = "h2", sensor: str = "displacement", dt=None, approx=False) -> np.ndarray:
    """Norms ``||G_ki||`` of every mode ``i`` with every candidate sensor ``k``.

    Parameters
    ----------
    rows : (..., n) array
        Sensor gains per unit modal coordinate ``c_ki`` (mass-normalized shapes).
    force : (n,) or (n, l) array
        Modal input gains ``f_i`` (modal force per unit input; several inputs combine as
        ``||f_i||_2``, exact for a single mode).

    Returns
    -------
    (..., n) array
    """
    f = np.asarray(force, dtype=float)
    fn = np.abs(f) if f.ndim == 1 else np.sqrt(np.sum(f**2, axis=1))
    return np.abs(np.asarray(rows, dtype=float)) * fn * unit_mode_norms(omega, zeta, kind, sensor, dt, approx)


def placement_indices(norms: np.ndarray, kind: str = "h2", normalization: str = "mode", weights=None) -> np.ndarray:
    """Placement indices ``sigma_ki`` (7.8/7.10 and 7.12/7.14) from norms (R, n).

    ``normalization="mode"``: each mode's norms divided by their maximum over candidates
    (code B.6); ``"global"``: divided by the norm of the whole set (rms sum over candidates
    and modes for H2, maximum for H-infinity and Hankel).
    """
    g = np.asarray(norms, dtype=float)
    if weights is not None:
        g = g * np.asarray(weights, dtype=float)
    if normalization == "mode":
        m = g.reshape(-1, g.shape[-1]).max(axis=0)
        return g / np.where(m > 0, m, 1.0)
    if normalization == "global":
        tot = np.sqrt(np.sum(g**2)) if kind == "h2" else g.max()
        return g / (tot if tot > 0 else 1.0)
    raise PlacementError(f"index normalization must be 'mode' or 'global', got {normalization!r}")


def combine(sigma: np.ndarray, kind: str = "h2", modes=None) -> np.ndarray:
    """Candidate index over (a subset of) modes: rms sum (H2, 7.16) or max (7.17)."""
    s = np.asarray(sigma, dtype=float)
    if modes is not None:
        s = s[..., list(modes)]
    if kind == "h2":
        return np.sqrt(np.sum(s**2, axis=-1))
    if kind in ("hinf", "hankel"):
        return s.max(axis=-1)
    raise PlacementError(f"norm kind must be one of {_KINDS}, got {kind!r}")


def correlation_filter(norms: np.ndarray, index: np.ndarray, eps: float = 0.1, limit: int | None = None) -> np.ndarray:
    """Gawronski's correlation filter (sec. 7.4, eqs. 7.22-7.23).

    Candidates are visited by decreasing ``index``; candidate ``k`` is rejected when the
    correlation ``r = g_j^T g_k / (|g_j| |g_k|)`` of its squared modal-norm vector
    ``g_k`` with an already accepted ``g_j`` exceeds ``1 - eps``.  Indices equal to within
    round-off (``1e-12`` of the largest; mirror-symmetric locations of a symmetric
    structure) are visited in candidate order, so the result does not depend on the
    round-off of the platform's eigen solver.

    Returns the accepted candidate indices (best first), at most ``limit``.
    """
    if not 0 < eps < 1:
        raise PlacementError(f"correlation filter eps must be in (0, 1), got {eps!r}")
    g = np.asarray(norms, dtype=float) ** 2
    nrm = np.linalg.norm(g, axis=1)
    gn = g / np.where(nrm > 0, nrm, 1.0)[:, None]
    index = np.asarray(index, dtype=float)
    order = np.argsort(-index, kind="stable")
    ranked = index[order]
    scale = np.abs(ranked).max() if ranked.size else 0.0
    tie_group = np.concatenate([[0], np.cumsum(-np.diff(ranked) > 1e-12 * scale)])
    order = order[np.lexsort((order, tie_group))]
    accepted: list[int] = []
    for k in order:  # greedy over a ranked list; the inner test is vectorized
        if nrm[k] == 0:
            continue
        if accepted and np.max(gn[accepted] @ gn[k]) > 1 - eps:
            continue
        accepted.append(int(k))
        if limit is not None and len(accepted) >= limit:
            break
    return np.array(accepted, dtype=int)
