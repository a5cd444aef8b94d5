"""Frequency responses and the grid-free closed-loop check of the multi-model design
(:func:`synthesis.multimodel.multimodel_syn`): :func:`frequency_response` of a state-space
system on a grid, :func:`check_multimodel` (every plant's stability, ‖S‖∞ and disk margin
from state space by :func:`synthesis.hinfnorm`).
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import control as ct
import numpy as np

from .threads import small_dense_kernel

__all__ = ["frequency_response", "check_multimodel", "PlantCheck"]


def _small(*args, **kw) -> int:
    return 0  # stacks of small dense products: one BLAS thread (synthesis.threads)


@small_dense_kernel(lambda G, *a, **k: G.nstates)
def frequency_response(G: ct.StateSpace, omega: np.ndarray) -> np.ndarray:
    """``G(e^{jωT})`` (discrete) or ``G(jω)`` of a state-space system on ``omega`` (rad/s).

    Returns an array of shape ``(len(omega), noutputs, ninputs)``. Modal form when the
    eigenvectors are well conditioned, batched LU solves otherwise.
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, float)) for M in (G.A, G.B, G.C, G.D))
    # dt = True: discrete, unit step; None/0: continuous (not `in (None, 0, True)`: 1.0 == True)
    dt = 1.0 if G.dt is True else (float(G.dt) if G.dt else 0.0)
    s = np.exp(1j * omega * dt) if dt else 1j * np.asarray(omega)
    n = A.shape[0] if G.nstates else 0
    if n == 0:
        return np.broadcast_to(D.astype(complex), (s.size,) + D.shape).copy()
    lam, V = np.linalg.eig(A)
    if np.linalg.cond(V) < 1e8:
        CV, VB = C @ V, np.linalg.solve(V, B)
        out = np.empty((s.size,) + D.shape, complex)
        for k0 in range(0, s.size, 256):  # batched products, bounded memory
            sk = s[k0:k0 + 256]
            out[k0:k0 + sk.size] = (CV[None] / (sk[:, None, None] - lam[None, None, :])) @ VB + D[None]
        return out
    # defective or ill-conditioned eigenvectors (double integrators, lifted loops): complex
    # Schur form once, then one triangular solve from the side with fewer channels
    import scipy.linalg as sla

    Tm, Z = sla.schur(A.astype(complex), output="complex")
    CZ, ZB = C @ Z, np.conj(Z.T) @ B
    out = np.empty((s.size,) + D.shape, complex)
    left = C.shape[0] <= B.shape[1]
    for k, sk in enumerate(s):
        M = sk * np.eye(n) - Tm
        if left:   # (C Z)(sI − T)^{-1} via (sI − T)^T W = (C Z)^T
            W = sla.solve_triangular(M, CZ.T, trans="T", check_finite=False)
            out[k] = W.T @ ZB + D
        else:
            out[k] = CZ @ sla.solve_triangular(M, ZB, check_finite=False) + D
    return out


def _closed_loop_stable(G: ct.StateSpace, K: ct.StateSpace) -> bool:
    L = ct.series(K, G)  # e -> u -> y
    CL = ct.feedback(L, 1)
    A = np.asarray(CL.A)
    return A.size == 0 or max(abs(np.linalg.eigvals(A))) < 1.0


class PlantCheck(NamedTuple):
    """Closed-loop figures of one plant, computed from state space (independent of a grid).

    stable : bool
    spectral_radius : float
    s_peak : float
        ``‖S‖∞`` (absolute).
    disk_alpha : float
        ``1 / ‖S − 1/2‖∞``.
    """

    stable: bool
    spectral_radius: float
    s_peak: float
    disk_alpha: float


@small_dense_kernel(_small)
def check_multimodel(plants: Sequence[ct.StateSpace], K: ct.StateSpace) -> list[PlantCheck]:
    """Every plant's closed loop with ``K`` from its state space: stability, ``‖S‖∞`` and the
    disk margin by :func:`synthesis.hinfnorm` (Hamiltonian/symplectic-pencil method, no grid)."""
    from .lti_norms import hinfnorm

    out = []
    for G in plants:
        L = ct.series(K, G)
        S = ct.feedback(ct.ss([], [], [], [[1.0]], L.dt), L)
        A = np.asarray(S.A)
        rho = float(max(abs(np.linalg.eigvals(A)))) if A.size else 0.0
        if rho >= 1.0:
            out.append(PlantCheck(False, rho, math.inf, 0.0))
            continue
        s_peak = hinfnorm(S)[0]
        Sh = ct.ss(S.A, S.B, S.C, np.asarray(S.D) - 0.5, S.dt)
        out.append(PlantCheck(True, rho, float(s_peak), float(1.0 / hinfnorm(Sh)[0])))
    return out
