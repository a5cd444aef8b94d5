"""Exact cheap-control LQG placement cost of the sampled system (Oldham eqs. 143-161): the
zero-order-hold model and the discrete Riccati equation, batched over candidates by the
structure-preserving doubling algorithm.  The continuous-time cost is :mod:`placement.lqg`.
"""

from __future__ import annotations

import numpy as np

from .errors import PlacementError
from .lqg_basis import LQGResult
from .model import ModalPlant

__all__ = ["zoh", "lqg_cost_discrete"]


def zoh(plant: ModalPlant, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretization ``(A_d, B_wd)`` of the disturbance model (eq. 143)."""
    import scipy.linalg as sl

    if not (np.isfinite(dt) and dt > 0):
        raise PlacementError(f"sample time dt must be > 0, got {dt!r}")
    A, Bw = plant.A(), plant.Bw()
    N, l = Bw.shape
    E = sl.expm(np.block([[A, Bw], [np.zeros((l, N + l))]]) * dt)
    return E[:N, :N], E[:N, N:]


def lqg_cost_discrete(
    plant: ModalPlant, rows: np.ndarray, dt: float, *, tol: float = 1e-13, max_iter: int = 60, chunk: int = 256
) -> LQGResult:
    """Exact cheap-control cost of the sampled system, ``J_d = tr(D_d^T D_d M_d)`` (eq. 159).

    ``M_d`` is the a-priori error covariance of the discrete Kalman filter (eq. 150) for the
    ZOH model (143-145) with ``E[w(k) w(k)^T] = w I`` and ``E[v(k)^2] = v`` (Oldham's
    convention; then ``M_d -> M dt`` as ``dt -> 0``, eq. 161).  Solved batched over
    candidates by the structure-preserving doubling algorithm (quadratic convergence;
    the dual of the control-DARE doubling with ``G = C^T C / v``, ``H = B_wd w B_wd^T``).

    ``rows`` (..., n) single gages or, as (..., r, n) with ``rows.ndim >= 3``, gage sets
    are not distinguished: pass single gages as (..., n).
    """
    Ad, Bwd = zoh(plant, dt)
    n = plant.n_modes
    rows = np.asarray(rows, dtype=float)
    if rows.shape[-1] != n:
        raise PlacementError(f"gage rows have {rows.shape[-1]} modes, the plant has {n}")
    shape = rows.shape[:-1]
    flat = rows.reshape(-1, n)
    Q = plant.w * Bwd @ Bwd.T
    D = plant.D()[0]
    N = 2 * n
    I = np.eye(N)
    J = np.empty(flat.shape[0])
    md = np.empty((flat.shape[0], n))
    for s in range(0, flat.shape[0], chunk):
        c = flat[s : s + chunk]
        B = c.shape[0]
        Cb = np.zeros((B, N))
        Cb[:, 0::2] = c
        Ak = np.broadcast_to(Ad.T, (B, N, N)).copy()
        Gk = np.einsum("bi,bj->bij", Cb, Cb) / plant.v
        Hk = np.broadcast_to(Q, (B, N, N)).copy()
        conv = np.zeros(B, dtype=bool)
        for _ in range(max_iter):
            W = I + Gk @ Hk
            WA = np.linalg.solve(W, Ak)  # W^-1 A
            WG = np.linalg.solve(W, Gk)  # W^-1 G
            Hn = Hk + np.swapaxes(Ak, 1, 2) @ Hk @ WA
            Gk = Gk + Ak @ WG @ np.swapaxes(Ak, 1, 2)
            Ak = Ak @ WA
            dH = np.abs(Hn - Hk).max(axis=(1, 2)) / np.abs(Hn).max(axis=(1, 2))
            Hk = Hn
            conv = dH < tol
            if conv.all():
                break
        if not conv.all():
            raise PlacementError(f"discrete Riccati doubling did not converge for gage rows {c[~conv][:3].tolist()}")
        Hk = 0.5 * (Hk + np.swapaxes(Hk, 1, 2))
        J[s : s + B] = np.einsum("i,bij,j->b", D, Hk, D)
        md[s : s + B] = np.diagonal(Hk, axis1=1, axis2=2)[:, 0::2]
    return LQGResult(J.reshape(shape), md.reshape(shape + (n,)), float("nan"), 0, 0)
