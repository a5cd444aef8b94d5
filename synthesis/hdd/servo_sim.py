"""Fixed-step simulation of a continuous plant with input saturation under a (possibly
nonlinear, mode-switching) servo law — the seek/settle experiments of Chen et al. ch. 5, 7, 9.

A servo law is any object with

- ``n`` (int): number of controller states;
- ``init(y0, r) -> (n,)`` initial controller state;
- ``control(xc, y, r) -> float | (m,) array`` the commanded input(s) (before saturation);
  a law with ``full_state = True`` receives the plant state x instead of y;
- ``dynamics() -> (Ac, Ly, Lu, Lr)``: the controller states obey the linear ODE
  ẋc = Ac xc + Ly y + Lu sat(u) + Lr r (estimators, RPT controllers, filters);
- optionally ``update(t, xc, y, r) -> xc`` called after every step (mode switches; a
  change of ``dynamics()`` is picked up through the law's ``mode`` attribute).

The plant is linear, ẋ = A x + B sat(u), y = C x.  The input is held over each step
(a sampled implementation at the step rate) and the plant + controller states are
propagated exactly over the step (zero-order-hold discretization of the augmented system).

>>> import numpy as np
>>> settling_time(np.array([0., 1., 2., 3.]), np.array([0., 0.5, 0.99, 1.0]), 1.0, 0.02)
1.979591836735
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..errors import SynthesisError

__all__ = ["simulate", "settling_time", "overshoot", "sat", "vcm_plant", "double_integrator"]


def sat(u, limit):
    """Symmetric saturation to ±limit (elementwise)."""
    return np.clip(u, -limit, limit)


def vcm_plant(a: float = 6.4013e7, wn2: float = 2.467e8, c1: float = 2.513e3,
              resonance: bool = True):
    """VCM actuator (6.4)/(7.1): a/s² · wn²/(s² + c1 s + wn²), y in µm, u in V.

    States (y, v, uf, u̇f) with the resonance acting as an input filter; without the
    resonance (y, v) as in (7.2).  Returns (A, B, C).
    """
    if not resonance:
        return (np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [a]]),
                np.array([[1.0, 0.0]]))
    A = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, a, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [0.0, 0.0, -wn2, -c1]])
    B = np.array([[0.0], [0.0], [0.0], [wn2]])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return A, B, C


def double_integrator(a: float = 1.0):
    """ẍ = a u: (A, B, C) with states (y, v)."""
    return vcm_plant(a=a, resonance=False)


def _zoh(A, B, C, law, dt):
    n, m = B.shape
    Ac, Ly, Lu, Lr = (np.atleast_2d(np.asarray(M, float)) for M in law.dynamics())
    nc = Ac.shape[0] if Ac.size else 0
    N = n + nc
    M = np.zeros((N + m + 1, N + m + 1))
    M[:n, :n] = A
    M[:n, N:N + m] = B
    if nc:
        M[n:N, :n] = Ly.reshape(nc, 1) @ C[:1]
        M[n:N, n:N] = Ac
        M[n:N, N:N + m] = Lu.reshape(nc, m)
        M[n:N, N + m] = Lr.reshape(nc)
    E = sla.expm(M * dt)
    return E[:N, :N], E[:N, N:N + m], E[:N, N + m]


def simulate(plant, law, r: float, t_end: float, dt: float, u_max=np.inf, x0=None):
    """Simulate ``plant`` = (A, B, C) under ``law`` for a step reference ``r``.

    Returns dict with ``t`` (N,), ``y`` (N,), ``u`` (N, m) saturated input, ``x`` (N, n),
    ``xc`` (N, nc).
    """
    A, B, C = (np.atleast_2d(np.asarray(m, float)) for m in plant)
    if dt <= 0 or t_end <= 0:
        raise SynthesisError(f"simulate: dt and t_end must be > 0 (got {dt}, {t_end})")
    n, m = B.shape
    x = np.zeros(n) if x0 is None else np.asarray(x0, float).copy()
    xc = np.asarray(law.init(float(C[0] @ x), r), float).ravel().copy()
    N = int(round(t_end / dt)) + 1
    T = np.arange(N) * dt
    Y = np.empty(N)
    U = np.empty((N, m))
    X = np.empty((N, n))
    XC = np.empty((N, xc.size))
    upd = getattr(law, "update", None)
    cache = {}
    full = getattr(law, "full_state", False)
    for i in range(N):
        y = float(C[0] @ x)
        u = sat(np.atleast_1d(np.asarray(law.control(xc, x if full else y, r), float)), u_max)
        Y[i], U[i], X[i], XC[i] = y, u, x, xc
        if i == N - 1:
            break
        key = getattr(law, "mode", 0)
        if key not in cache:
            cache[key] = _zoh(A, B, C, law, dt)
        Phi, Gu, Gr = cache[key]
        z = Phi @ np.concatenate([x, xc]) + Gu @ u + Gr * r
        x, xc = z[:n], z[n:]
        if upd is not None:
            xc = np.asarray(upd(T[i + 1], xc, float(C[0] @ x), r), float)
    return {"t": T, "y": Y, "u": U, "x": X, "xc": XC}


def settling_time(t, y, r: float, band: float) -> float:
    """First time after which |y − r| ≤ band for good (absolute band, same units as y).

    Linear interpolation at the last band crossing; ``inf`` if the response ends outside.
    """
    t = np.asarray(t, float)
    err = np.abs(np.asarray(y, float) - r)
    out = np.flatnonzero(err > band)
    if out.size == 0:
        return float(t[0])
    i = out[-1]
    if i == t.size - 1:
        return float("inf")
    e0, e1 = err[i], err[i + 1]
    return round(float(t[i] + (t[i + 1] - t[i]) * (e0 - band) / (e0 - e1)), 12)


def overshoot(y, r: float, y0: float = 0.0) -> float:
    """Overshoot beyond r relative to the step size |r − y0| (fraction)."""
    y = np.asarray(y, float)
    s = np.sign(r - y0) or 1.0
    return float(max(0.0, np.max(s * (y - r))) / abs(r - y0))
