"""Model reduction by balanced and modal truncation (Gawronski ch. 6).

- :func:`balanced_truncation`: truncate the balanced representation (4.24) to the k largest
  Hankel singular values; Glover's bound ‖G − Gr‖∞ ≤ 2 Σ_{i>k} γi (for distinct γ; each
  repeated value counted once) is returned with the result;
- :func:`modal_truncation`: keep the modes (2×2 blocks of a modal form) with the largest
  modal H2 or H∞ norm (6.1)–(6.12); the error estimates are ‖G − Gr‖₂ ≅ √Σ‖Gi‖₂² (6.8)
  and ‖G − Gr‖∞ ≅ max ‖Gi‖∞ over the truncated modes (6.12), with the always-valid bound
  Σ ‖Gi‖∞ (6.11).

>>> import control
>>> g = control.ss(control.tf([1], [1, 3, 2]))
>>> gr, info = balanced_truncation(g, 1)
>>> gr.nstates, round(info["bound"], 6) >= 0
(1, True)
"""

from __future__ import annotations

import numpy as np
import control

from .balance import balreal
from ..errors import SynthesisError
from .norms import h2norm, hinfnorm, modal_norms

__all__ = ["balanced_truncation", "modal_truncation", "truncate_states", "modal_hsv_limited",
           "limited_modal_truncation"]


def truncate_states(sys, keep) -> control.StateSpace:
    """Keep the states ``keep`` of ``sys`` (plain truncation, D unchanged)."""
    k = np.asarray(keep, int)
    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    return control.ss(A[np.ix_(k, k)], B[k], C[:, k], D, sys.dt)


def balanced_truncation(sys, k: int):
    """Balanced truncation to order ``k``.

    Returns ``(sys_r, info)``; info has ``hsv`` (all Hankel singular values),
    ``bound`` = 2 Σ_{i>k} γi (Glover, distinct values counted once) and ``R``.
    """
    n = sys.nstates
    if not 0 < k <= n:
        raise SynthesisError(f"balanced_truncation: order k must be in 1..{n}, got {k}")
    sb, g, R = balreal(sys)
    tail = g[k:]
    # count (numerically) repeated values once
    uniq = []
    for v in tail:
        if not uniq or abs(v - uniq[-1]) > 1e-9 * max(1.0, g[0]):
            uniq.append(v)
    return truncate_states(sb, np.arange(k)), {"hsv": g, "bound": 2.0 * float(np.sum(uniq)),
                                               "R": R}


def modal_truncation(sys, n_modes: int | None = None, threshold: float | None = None,
                     norm: str = "hinf"):
    """Modal truncation by modal norm.

    Parameters
    ----------
    sys : modal representation (block diagonal A, forms 1 or 2).
    n_modes : number of modes to keep, or
    threshold : keep modes whose ``norm`` ("h2" or "hinf") is ≥ threshold (Ex 6.2 uses
        H∞ ≥ 0.01).

    Returns
    -------
    sys_r, info : info has the per-mode ``norms`` (dict of :func:`modal_norms`), ``kept``
        mode indices, ``err_h2_est`` (6.8), ``err_hinf_est`` (6.12), ``err_hinf_bound`` (6.11).
    """
    from .modal_forms import mode_blocks

    if norm not in ("h2", "hinf"):
        raise SynthesisError(f"norm must be 'h2' or 'hinf', got {norm!r}")
    blocks = mode_blocks(np.asarray(sys.A, float))
    mn = modal_norms(sys)
    val = mn[norm]
    order = np.argsort(-val, kind="stable")
    if n_modes is not None:
        kept = np.sort(order[:n_modes])
    elif threshold is not None:
        kept = np.flatnonzero(val >= threshold)
    else:
        raise SynthesisError("modal_truncation needs n_modes or threshold")
    if kept.size == 0:
        raise SynthesisError("modal_truncation: no mode kept")
    cut = np.setdiff1d(np.arange(len(blocks)), kept)
    states = np.concatenate([blocks[i] for i in kept])
    sr = truncate_states(sys, states)
    info = {"norms": mn, "kept": kept,
            "err_h2_est": float(np.sqrt(np.sum(mn["h2"][cut] ** 2))),
            "err_hinf_est": float(mn["hinf"][cut].max()) if cut.size else 0.0,
            "err_hinf_bound": float(mn["hinf"][cut].sum())}
    return sr, info


def reduction_error(sys, sys_r):
    """Exact ‖G − Gr‖₂ and ‖G − Gr‖∞."""
    e = control.ss(sys) - control.ss(sys_r)
    return {"h2": h2norm(e), "hinf": hinfnorm(e)}


__all__.append("reduction_error")


def modal_hsv_limited(sys, t=None, band=None):
    """Per-mode Hankel singular values of a modal representation over a time interval
    ``t`` and/or frequency band ``band`` (Gawronski §6.3, ``modal_time_fr``).

    For each 2×2 (or 1×1) block i, γi = √λmax(Wc,ii Wo,ii) of the diagonal blocks of the
    limited grammians (time-limited (4.88), band-limited (4.104), both (4.113)); with
    neither limit, the infinite-horizon grammians.  Returns (n_blocks,).
    """
    from .gramians import gram, gram_freq_limited, gram_time_freq_limited, gram_time_limited
    from .modal_forms import mode_blocks

    if t is not None and band is not None:
        Wc, Wo = (gram_time_freq_limited(sys, t, band, k) for k in ("c", "o"))
    elif t is not None:
        Wc, Wo = (gram_time_limited(sys, t, k) for k in ("c", "o"))
    elif band is not None:
        Wc, Wo = (gram_freq_limited(sys, band, k) for k in ("c", "o"))
    else:
        Wc, Wo = gram(sys, "c"), gram(sys, "o")
    out = []
    for idx in mode_blocks(np.asarray(sys.A, float)):
        lam = np.linalg.eigvals(Wc[np.ix_(idx, idx)] @ Wo[np.ix_(idx, idx)]).real
        out.append(np.sqrt(max(lam.max(), 0.0)))
    return np.array(out)


def limited_modal_truncation(sys, n_modes: int, t=None, band=None):
    """Keep the ``n_modes`` modes with the largest limited Hankel singular values
    (:func:`modal_hsv_limited`).  Returns ``(sys_r, kept_mode_indices, gammas)``."""
    from .modal_forms import mode_blocks

    g = modal_hsv_limited(sys, t, band)
    kept = np.sort(np.argsort(-g, kind="stable")[:n_modes])
    blocks = mode_blocks(np.asarray(sys.A, float))
    states = np.concatenate([blocks[i] for i in kept])
    return truncate_states(sys, states), kept, g
