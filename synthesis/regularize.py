"""ε-regularization of singular H2/H∞ problems (``D12`` not of full column rank, ``D21`` not of
full row rank) — the regularization MATLAB's ``hinfsyn``/``h2syn`` apply by default.

The regularized plant penalizes every control and corrupts every measurement::

    z_ε = [z; E12 u],   y = C2 x + D21 w + E21 v,   w_ε = [w; v]

(``D12 -> [D12; E12]``, ``D21 -> [D21, E21]``, zero blocks elsewhere) with diagonal weights
relative to each channel's own gains (:func:`weights`): a measurement gets noise ``ε`` times
the larger of its state gain ``||C2_i||`` and its noise gain ``||D21_i||``, a control a
penalty ``ε`` times the larger of ``||B2_j||`` and ``||D12_j||`` (the dual), so that ``ε`` is a
relative noise-to-signal ratio whatever the units of the plant. For any controller the closed-loop norm of the
regularized plant bounds that of the original from above, and the optimum of the regularized
problem decreases to the singular optimum as ``ε → 0`` (the singular optimum itself may only
be approached by controllers of unbounded gain). The synthesis functions run a continuation
``ε = 1e-2, 1e-3, …`` and keep the controller whose closed loop on the *original* plant has
the smallest norm; the continuation is reported in :class:`synthesis.result.SynthesisInfo`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ._lti import Partition

__all__ = ["EPS_STEPS", "rank_deficient", "augment", "weights"]

#: continuation of the regularization (relative to the scaled plant)
EPS_STEPS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)


def _full_rank(M: np.ndarray, kind: str, rtol: float = 1e-9) -> bool:
    k = M.shape[1] if kind == "col" else M.shape[0]
    if k == 0:
        return True
    if (kind == "col" and M.shape[0] < k) or (kind == "row" and M.shape[1] < k):
        return False
    s = np.linalg.svd(M, compute_uv=False)
    return bool(s[0] > 0 and s[-1] > rtol * s[0])


def rank_deficient(D12: np.ndarray, D21: np.ndarray) -> tuple[bool, bool]:
    """(``D12`` lacks full column rank, ``D21`` lacks full row rank)."""
    return not _full_rank(D12, "col"), not _full_rank(D21, "row")


def weights(B, C, D, part: Partition, eps: float, on12: bool, on21: bool):
    """Diagonal regularization weights ``(e12, e21)`` (arrays (nu,), (ny,); zeros if off)."""
    _, B2, _, C2, _, D12, D21, _ = part.split(B, C, D)
    e12 = np.maximum(np.linalg.norm(B2, axis=0), np.linalg.norm(D12, axis=0)) if on12 else np.zeros(part.nu)
    e21 = np.maximum(np.linalg.norm(C2, axis=1), np.linalg.norm(D21, axis=1)) if on21 else np.zeros(part.ny)
    # a channel with no gain at all gets the plain eps (it is then irrelevant anyway)
    return eps * np.where(e12 > 0, e12, 1.0) * on12, eps * np.where(e21 > 0, e21, 1.0) * on21


def augment(A, B, C, D, part: Partition, e12, e21):
    """Regularized plant ``(A, B, C, D, part)`` (see the module docstring).

    Parameters
    ----------
    A, B, C, D : arrays
        Generalized plant ``[w; u] -> [z; y]`` (scaled).
    part : Partition
    e12, e21 : arrays (nu,), (ny,)
        Weights of the added control penalty and measurement noise (all zero: not added).

    Returns
    -------
    A, B, C, D, part
        ``[w; v; u] -> [z; e; y]`` with ``e = diag(e12) u`` (``part.nu`` rows, if any ``e12``)
        and ``v`` (``part.ny`` columns, if any ``e21``).
    """
    e12, e21 = np.asarray(e12, float), np.asarray(e21, float)
    B1, B2, C1, C2, D11, D12, D21, D22 = part.split(B, C, D)
    nu, ny, n = part.nu, part.ny, part.n
    if np.any(e12):
        C1 = np.vstack([C1, np.zeros((nu, n))])
        D11 = np.vstack([D11, np.zeros((nu, D11.shape[1]))])
        D12 = np.vstack([D12, np.diag(e12)])
    if np.any(e21):
        B1 = np.hstack([B1, np.zeros((n, ny))])
        D11 = np.hstack([D11, np.zeros((D11.shape[0], ny))])
        D21 = np.hstack([D21, np.diag(e21)])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[D11, D12], [D21, D22]])
    return A, B, C, D, replace(part, nz=C1.shape[0], nw=B1.shape[1])
