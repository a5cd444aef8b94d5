"""Observability-gramian placement criteria (Oldham eqs. 25, 26, 33, 34).

The gramian ``Q`` solves ``A^T Q + Q A + C^T C = 0`` (eq. 26).  With the block-diagonal
modal ``A`` its (i, j) 2x2 block is ``(sum_k c_ki c_kj) G_ij`` where ``G_ij`` solves
``A_i^T G + G A_j + e1 e1^T = 0`` -- common to all candidates, so the gramians of a whole
batch are one element-wise product; their eigenvalues are computed batched.

The gramian depends on the mode normalization (unlike the LQG cost).  By default it is
evaluated in Oldham's normalization (``nu_i = q_i omega_i^2 / g_i``, eq. 3, i.e. gage gains
``c_ki g_i / omega_i^2``) when the plant has a VCM gain, else per unit mass-normalized
coordinate.  The off-track-weighted variant divides each mode's gage gains by its off-track
gain ``d_i`` (the "weight by modal contribution to off-track error" of Gross [6]); it is
normalization-free.
"""

from __future__ import annotations

import numpy as np

from .errors import PlacementError
from .model import ModalPlant
from .top_eig import top_eig

__all__ = ["gramian_blocks", "gramian", "obs_min_eig", "obs_closed_form", "mode_weights"]


def gramian_blocks(plant: ModalPlant) -> np.ndarray:
    """(n, n, 2, 2) unit blocks ``G_ij`` with ``A_i^T G + G A_j + e1 e1^T = 0``."""
    A = plant.blocks()
    n = plant.n_modes
    I2 = np.eye(2)
    # row-major vec: vec(A_i^T X) = kron(A_i^T, I) vec X, vec(X A_j) = kron(I, A_j^T) vec X
    K = np.einsum("ica,bd->iabcd", A, I2).reshape(n, 1, 4, 4) + np.einsum("ac,jdb->jabcd", I2, A).reshape(1, n, 4, 4)
    rhs = np.zeros(4)
    rhs[0] = -1.0
    return np.linalg.solve(K, np.broadcast_to(rhs, (n, n, 4))[..., None])[..., 0].reshape(n, n, 2, 2)


def mode_weights(plant: ModalPlant, normalization: str = "oldham") -> np.ndarray:
    """Per-mode factors applied to gage gains before forming the gramian.

    ``"oldham"``: ``g_i / omega_i^2`` (needs ``vcm_gain``; falls back to ``"mass"``),
    ``"mass"``: 1, ``"offtrack"``: ``1 / |d_i|``.
    """
    if normalization == "oldham":
        if plant.vcm_gain is None:
            return np.ones(plant.n_modes)
        return np.abs(plant.vcm_gain) / plant.omega**2
    if normalization == "mass":
        return np.ones(plant.n_modes)
    if normalization == "offtrack":
        d = np.abs(plant.offtrack)
        if np.any(d == 0):
            raise PlacementError("off-track weighted gramian: some modes have zero off-track gain")
        return 1.0 / d
    raise PlacementError(f"gramian normalization must be 'oldham', 'mass' or 'offtrack', got {normalization!r}")


def gramian(plant: ModalPlant, rows: np.ndarray, normalization: str = "oldham", multi: bool = False) -> np.ndarray:
    """Observability gramians (eq. 26) of candidates ``rows`` (..., n) [or (..., r, n)].

    Returns (..., 2n, 2n).

    Examples
    --------
    >>> import scipy.linalg as sl
    >>> p = ModalPlant([3.0, 7.0], [0.02, 0.05], [1.0, 1.0], [[1.0], [1.0]], w=1.0, v=1.0)
    >>> c = np.array([0.5, -2.0])
    >>> Q = gramian(p, c, normalization="mass")
    >>> C = p.C(c[None])
    >>> bool(np.allclose(Q, sl.solve_continuous_lyapunov(p.A().T, -C.T @ C)))
    True
    """
    rows = np.asarray(rows, dtype=float) * mode_weights(plant, normalization)
    if not multi:
        rows = rows[..., None, :]
    S = np.einsum("...ki,...kj->...ij", rows, rows)  # (..., n, n)
    G = gramian_blocks(plant)
    n = plant.n_modes
    Q = S[..., :, :, None, None] * G  # (..., n, n, 2, 2)
    Q = np.swapaxes(Q, -3, -2).reshape(rows.shape[:-2] + (2 * n, 2 * n))
    return Q


def _unit_gramian_inverse(plant: ModalPlant) -> np.ndarray:
    """(2n, 2n) inverse of the gramian of unit gage gains on every mode (``K`` below)."""
    n = plant.n_modes
    K = np.swapaxes(gramian_blocks(plant), 1, 2).reshape(2 * n, 2 * n)
    Ki = np.linalg.inv(K)
    return 0.5 * (Ki + Ki.T)


def obs_min_eig(
    plant: ModalPlant, rows: np.ndarray, normalization: str = "oldham", multi: bool = False, chunk: int = 4096
) -> np.ndarray:
    """Smallest eigenvalue of the gramian (eq. 26) of every candidate (to be maximized).

    For a single gage the gramian is graded, ``Q = D K D`` with ``K`` the gramian of unit
    gains (candidate independent, condition number ~30 for lightly damped modes) and
    ``D = diag(c_i)`` (each mode's weighted gain on its two states).  On a real suspension
    ``cond(Q)`` reaches 1e9 typically and 1e24 at the worst candidates, where an
    eigensolver applied to ``Q`` (absolute error ``eps ||Q||``) returns ``lambda_min`` with no
    correct digit.  So it is computed as ``1 / lambda_max(D^-1 K^-1 D^-1)``: the largest
    eigenvalue of that matrix is obtained to a relative accuracy ~``n eps cond(K)``, and so is
    ``lambda_min(Q)``.  A gage with a zero gain on some mode has ``lambda_min = 0`` exactly.
    Gage sets (``multi``) have no such factorization and use the gramian directly.
    """
    rows = np.asarray(rows, dtype=float)
    lead = rows.shape[:-2] if multi else rows.shape[:-1]
    flat = rows.reshape((-1,) + rows.shape[len(lead):])
    out = np.empty(flat.shape[0])
    if multi:
        for s in range(0, flat.shape[0], chunk):
            Q = gramian(plant, flat[s : s + chunk], normalization, multi)
            out[s : s + chunk] = np.linalg.eigvalsh(Q)[..., 0]
        return out.reshape(lead)
    Ki = _unit_gramian_inverse(plant)
    d = flat * mode_weights(plant, normalization)
    for s in range(0, d.shape[0], chunk):
        dc = d[s : s + chunk]
        zero = np.any(dc == 0.0, axis=1)
        inv = np.repeat(1.0 / np.where(zero[:, None], 1.0, dc), 2, axis=1)  # (B, 2n)
        out[s : s + chunk] = np.where(zero, 0.0, 1.0 / top_eig(Ki, inv))
    return out.reshape(lead)


def obs_closed_form(plant: ModalPlant, rows: np.ndarray, normalization: str = "oldham", multi: bool = False) -> np.ndarray:
    """Closed-form smallest gramian eigenvalue, ``min_i sum_k c_ki^2 / (4 zeta_i omega_i)``.

    Eq. 33 for lightly damped modes; its reciprocal is the objective (34).
    """
    rows = np.asarray(rows, dtype=float) * mode_weights(plant, normalization)
    c2 = np.sum(rows**2, axis=-2) if multi else rows**2
    return np.min(c2 / (4 * plant.zeta * plant.omega), axis=-1)
