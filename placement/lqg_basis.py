"""The data of the exact LQG criterion (Oldham eqs. 16-24): the plant in the eigenbasis of
its modal ``A`` (eq. 11; :class:`Eigenbasis`, candidate independent) and the costs of a
batch of candidates (eq. 24; :class:`LQGResult`). Shared by :mod:`placement.lqg` (the fast path and its
reference), :mod:`placement.lqg_nk` (the Newton-Kleinman fallback) and
:mod:`placement.lqg_discrete` (the sampled system), which import these from here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import PlacementError
from .model import ModalPlant

__all__ = ["Eigenbasis", "LQGResult"]


@dataclass
class Eigenbasis:
    """Candidate-independent quantities of a plant in the eigenbasis of ``A``.

    Eigenvalues are ordered ``lambda_1..lambda_n`` (positive imaginary part, one per mode)
    followed by their conjugates; ``V[:, i] = omega_i e_{2i} + lambda_i e_{2i+1}``.
    """

    plant: ModalPlant
    lam: np.ndarray  # (2n,) complex
    V: np.ndarray  # (2n, 2n) complex
    H: np.ndarray  # (2n, 2n) complex, 1/(lam_p + lam_q)
    P0t: np.ndarray  # (2n, 2n) complex, open-loop covariance in the eigenbasis
    P0: np.ndarray  # (2n, 2n) real, open-loop covariance (w-scaled)
    dt: np.ndarray  # (2n,) real, D V
    J0: float  # open-loop off-track variance D P0 D^T, m^2

    @classmethod
    def of(cls, plant: ModalPlant) -> "Eigenbasis":
        n = plant.n_modes
        om, ze = plant.omega, plant.zeta
        if np.any(ze <= 0):
            bad = np.flatnonzero(ze <= 0).tolist()
            raise PlacementError(
                f"exact LQG needs zeta > 0 for every mode (modes {bad} are undamped); "
                "use the approximation of eq. 29 for undamped models"
            )
        if np.any(ze >= 1):
            bad = np.flatnonzero(ze >= 1).tolist()
            raise PlacementError(f"exact LQG needs zeta < 1 (modes {bad} are overdamped)")
        lam1 = -ze * om + 1j * om * np.sqrt(1.0 - ze**2)
        lam = np.concatenate([lam1, lam1.conj()])
        V = np.zeros((2 * n, 2 * n), dtype=complex)
        idx = np.arange(n)
        V[2 * idx, idx] = om
        V[2 * idx + 1, idx] = lam1
        V[2 * idx, n + idx] = om
        V[2 * idx + 1, n + idx] = lam1.conj()
        Vi = np.linalg.inv(V)
        H = 1.0 / (lam[:, None] + lam[None, :])
        Bw = plant.Bw()
        Qt = plant.w * (Vi @ Bw) @ (Vi @ Bw).T
        P0t = -H * Qt
        P0 = (V @ P0t @ V.T).real
        D = plant.D()[0]
        dt = np.concatenate([plant.offtrack * om, plant.offtrack * om])
        J0 = float(D @ P0 @ D)
        return cls(plant, lam, V, H, P0t, P0, dt, J0)


@dataclass
class LQGResult:
    """Exact costs of a batch of candidates.

    Attributes
    ----------
    J : (...,) float
        ``tr(M D^T D)``, m^2 (variance of the off-track estimation error).
    m_diag : (..., n) float
        Oldham's ``m_{2i-1,2i-1}``: error variance of each modal displacement.
    J_open : float
        Off-track variance without any measurement (upper bound of ``J``), m^2.
    iterations : int
        Block-Newton sweeps used by the slowest candidate.
    n_fallback : int
        Candidates that needed the full Newton-Kleinman iteration.
    """

    J: np.ndarray
    m_diag: np.ndarray
    J_open: float
    iterations: int
    n_fallback: int
