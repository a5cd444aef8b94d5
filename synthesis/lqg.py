"""LQR, Kalman filter and LQG (continuous and discrete time), and Oldham's cheap-control LQG.

Names and return values follow python-control/MATLAB:

- ``lqr(A, B, Q, R, N=None) -> (K, S, E)``: ``u = -K x`` minimizing
  ``int x'Qx + u'Ru + 2x'Nu``; ``K = R^-1 (B'S + N')`` (Oldham (17)-(19), Chen (4.24)/(4.26)).
- ``dlqr``: ``K = (R + B'SB)^-1 (B'SA + N')`` (Chen (4.82)/(4.85)).
- ``lqe(A, G, C, QN, RN, NN=None) -> (L, P, E)``: Kalman gain ``L = (PC' + G NN) RN^-1``
  for ``x' = Ax + Bu + Gw``, ``y = Cx + Du + v`` (Oldham (20)-(22), Chen (4.25)/(4.27)).
- ``dlqe``: predictor gain ``L = A P C'(C P C' + RN)^-1``, ``P`` the a-priori covariance
  (python-control's convention).
- ``lqg(sys, Q, R, QN, RN, G=None) -> (K, gains)``: observer-based controller closing
  ``u = K y`` (positive feedback, like every controller in :mod:`synthesis`); in discrete
  time the current-estimator form (``u_k`` uses ``y_k``).
- ``lqg_cost`` / ``cheap_control_cost``: Oldham's (23) ``J = tr(P F v F') + tr(M D'D)`` and its
  cheap-control limit (24) ``J -> tr(M D'D)``.

Every Riccati solution is residual- and stability-checked (:mod:`synthesis.riccati`).

Examples
--------
>>> import numpy as np
>>> K, S, E = lqr(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))
>>> np.round(K, 6).tolist()  # [1, sqrt(3)]
[[1.0, 1.732051]]
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from ._lti import balance_states, ssdata, timebase
from .errors import SynthesisError
from .threads import small_dense_kernel
from .riccati import solve_care, solve_dare

__all__ = ["lqr", "dlqr", "lqe", "dlqe", "lqg", "LQGGains", "lqg_cost", "cheap_control_cost"]


def _m(M, shape=None, name="matrix"):
    M = np.atleast_2d(np.asarray(M, dtype=float))
    if shape is not None and M.shape != shape:
        raise SynthesisError(f"{name} has shape {M.shape}, expected {shape}")
    return M


def _args_lqr(args):
    if isinstance(args[0], ct.StateSpace):
        A, B, _, _ = ssdata(args[0])
        rest = args[1:]
    else:
        A, B = _m(args[0]), _m(args[1])
        rest = args[2:]
    if len(rest) < 2:
        raise SynthesisError("lqr: give (A, B, Q, R[, N]) or (sys, Q, R[, N])")
    n, m = B.shape
    if A.shape != (n, n):
        raise SynthesisError(f"lqr: A has shape {A.shape}, expected ({n}, {n})")
    Q = _m(rest[0], (n, n), "Q")
    R = _m(rest[1], (m, m), "R")
    N = _m(rest[2], (n, m), "N") if len(rest) > 2 and rest[2] is not None else np.zeros((n, m))
    return A, B, Q, R, N


def lqr(*args):
    """Continuous LQR: ``(K, S, E)`` with ``E`` the closed-loop eigenvalues of ``A - B K``."""
    A, B, Q, R, N = _args_lqr(args)
    S = solve_care(A, B, Q, R, N, name="LQR Riccati (Oldham 19)")
    K = np.linalg.solve(R, B.T @ S + N.T)
    return K, S, np.linalg.eigvals(A - B @ K)


def dlqr(*args):
    """Discrete LQR: ``(K, S, E)``."""
    A, B, Q, R, N = _args_lqr(args)
    S = solve_dare(A, B, Q, R, N, name="discrete LQR Riccati (Chen 4.85)")
    K = np.linalg.solve(R + B.T @ S @ B, B.T @ S @ A + N.T)
    return K, S, np.linalg.eigvals(A - B @ K)


def _args_lqe(args):
    if isinstance(args[0], ct.StateSpace):
        A, _, C, _ = ssdata(args[0])
        G = np.eye(A.shape[0])
        rest = args[1:]
    else:
        A, G, C = _m(args[0]), _m(args[1]), _m(args[2])
        rest = args[3:]
    if len(rest) < 2:
        raise SynthesisError("lqe: give (A, G, C, QN, RN[, NN]) or (sys, QN, RN[, NN])")
    n, g = G.shape
    p = C.shape[0]
    QN = _m(rest[0], (g, g), "QN")
    RN = _m(rest[1], (p, p), "RN")
    NN = _m(rest[2], (g, p), "NN") if len(rest) > 2 and rest[2] is not None else np.zeros((g, p))
    return A, G, C, QN, RN, NN


def lqe(*args):
    """Continuous Kalman filter: ``(L, P, E)``, ``E`` = eig(A - L C)."""
    A, G, C, QN, RN, NN = _args_lqe(args)
    P = solve_care(A.T, C.T, G @ QN @ G.T, RN, G @ NN, name="Kalman filter Riccati (Oldham 22)")
    L = np.linalg.solve(RN, C @ P + NN.T @ G.T).T
    return L, P, np.linalg.eigvals(A - L @ C)


def dlqe(*args):
    """Discrete Kalman filter (predictor gain): ``(L, P, E)``."""
    A, G, C, QN, RN, NN = _args_lqe(args)
    P = solve_dare(A.T, C.T, G @ QN @ G.T, RN, G @ NN, name="discrete Kalman Riccati (Chen 4.86)")
    L = np.linalg.solve(RN + C @ P @ C.T, C @ P @ A.T + NN.T @ G.T).T
    return L, P, np.linalg.eigvals(A - L @ C)


@dataclass
class LQGGains:
    """State-feedback gain ``Kx`` (u = -Kx x^), Kalman gain ``L``, Riccati solutions ``S``
    (control) and ``P`` (filter); ``M`` is the discrete filter (measurement-update) gain."""

    Kx: np.ndarray
    L: np.ndarray
    S: np.ndarray
    P: np.ndarray
    M: np.ndarray | None = None


@small_dense_kernel(lambda sys, *a, **k: 2 * sys.nstates)
def lqg(sys, Q, R, QN, RN, G=None, N=None, NN=None):
    """LQG controller for ``sys`` (inputs ``u``, outputs ``y``), continuous or discrete.

    Parameters
    ----------
    sys : StateSpace
        Plant ``x' = Ax + Bu + Gw``, ``y = Cx + Du + v``.
    Q, R, N : arrays
        State, control and cross weights of the LQR cost.
    QN, RN, NN : arrays
        Process-noise (w), measurement-noise (v) intensities (continuous) or covariances
        (discrete) and their cross term.
    G : (n, g) array, optional
        Process-noise input matrix (default identity).

    Returns
    -------
    K : StateSpace
        Controller ``u = K y`` (positive-feedback convention), inputs/outputs named after
        ``sys``'s outputs/inputs.
    gains : LQGGains
    """
    A0, B0, C0, D = ssdata(sys)
    dt = timebase(sys)
    n = A0.shape[0]
    G0 = np.eye(n) if G is None else _m(G)
    Q, R = _m(Q), _m(R)
    N = None if N is None else _m(N)
    # diagonal state balancing x = T x~ (conditioning of badly scaled servo plants); the
    # Riccati equations are solved in x~ and everything is mapped back
    _, _, _, t = balance_states(A0, np.hstack([B0, G0]), C0)
    A = A0 * (1 / t)[:, None] * t[None, :]
    B, G, C = B0 / t[:, None], G0 / t[:, None], C0 * t[None, :]
    Qb = Q * t[:, None] * t[None, :]
    Nb = None if N is None else N * t[:, None]
    if dt:
        Kx, S, _ = dlqr(A, B, Qb, R, Nb)
        L, P, _ = dlqe(A, G, C, QN, RN, NN)
        if NN is not None and np.any(G @ _m(NN)):
            # correlated process/measurement noise: predictor form: u = -Kx x^, x^+ = A x^ + B u + L(y - Cx^ - Du)
            Ac = A - B @ Kx - L @ C + L @ D @ Kx
            Bc, Cc, Dc, M = L, -Kx, np.zeros((B.shape[1], C.shape[0])), None
        else:
            M = np.linalg.solve(RN + C @ P @ C.T, C @ P).T  # measurement update gain
            Wi = np.linalg.inv(np.eye(B.shape[1]) - Kx @ M @ D)
            Cc = -Wi @ Kx @ (np.eye(n) - M @ C)
            Dc = -Wi @ Kx @ M
            Bu = B - A @ M @ D
            Ac = A @ (np.eye(n) - M @ C) + Bu @ Cc
            Bc = A @ M + Bu @ Dc
    else:
        Kx, S, _ = lqr(A, B, Qb, R, Nb)
        L, P, _ = lqe(A, G, C, QN, RN, NN)
        M = None
        Ac = A - B @ Kx - L @ C + L @ D @ Kx
        Bc, Cc, Dc = L, -Kx, np.zeros((B.shape[1], C.shape[0]))
    # back to the original state coordinates (controller state = state estimate)
    Ti = 1 / t
    Ac = Ac * t[:, None] * Ti[None, :]
    Bc = Bc * t[:, None]
    Cc = Cc * Ti[None, :]
    Kx = Kx * Ti[None, :]
    L = L * t[:, None]
    S = S * Ti[:, None] * Ti[None, :]
    P = P * t[:, None] * t[None, :]
    if M is not None:
        M = M * t[:, None]
    K = ct.ss(Ac, Bc, Cc, Dc, sys.dt, inputs=list(sys.output_labels), outputs=list(sys.input_labels), name="K_lqg")
    return K, LQGGains(Kx=Kx, L=L, S=S, P=P, M=M)


def lqg_cost(A, B, Bw, C, D, R, w, v) -> tuple[float, float, float]:
    """Oldham (23): ``J = tr(P F v F') + tr(M D'D)`` for the continuous LQG problem

    ``x' = Ax + Bu + Bw w``, ``y = Cx + v``, ``z = Dx``, cost ``E[z'z + u'Ru]``, with scalar or
    matrix intensities ``w`` (E[ww'] = w I) and ``v``; ``P`` from (19), ``M`` from (22),
    ``F = M C' v^-1`` (21). Returns ``(J, tr(P F v F'), tr(M D'D))``.
    """
    A, B, Bw, C, D = (_m(x) for x in (A, B, Bw, C, D))
    W = np.eye(Bw.shape[1]) * w if np.ndim(w) == 0 else _m(w)
    V = np.eye(C.shape[0]) * v if np.ndim(v) == 0 else _m(v)
    R = np.eye(B.shape[1]) * R if np.ndim(R) == 0 else _m(R)
    P = solve_care(A, B, D.T @ D, R, name="LQR Riccati (Oldham 19)")
    M = solve_care(A.T, C.T, Bw @ W @ Bw.T, V, name="Kalman filter Riccati (Oldham 22)")
    F = M @ C.T @ np.linalg.inv(V)
    j1 = float(np.trace(P @ F @ V @ F.T))
    j2 = float(np.trace(M @ D.T @ D))
    return j1 + j2, j1, j2


def cheap_control_cost(A, Bw, C, D, w, v) -> tuple[float, np.ndarray]:
    """Oldham (24): the cheap-control (R -> 0) LQG cost ``tr(M D'D)`` and ``M`` of (22)."""
    A, Bw, C, D = (_m(x) for x in (A, Bw, C, D))
    W = np.eye(Bw.shape[1]) * w if np.ndim(w) == 0 else _m(w)
    V = np.eye(C.shape[0]) * v if np.ndim(v) == 0 else _m(v)
    M = solve_care(A.T, C.T, Bw @ W @ Bw.T, V, name="Kalman filter Riccati (Oldham 22)")
    return float(np.trace(M @ D.T @ D)), M
