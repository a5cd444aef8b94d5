"""System and modal H2, H∞ and Hankel norms (Gawronski ch. 5).

System norms (exact):

- H2 (5.2)/(5.14): ‖G‖₂ = √tr(C Wc Cᵀ) (continuous, D = 0), √tr(C Wc Cᵀ + D Dᵀ) (discrete);
- H∞ (5.7): the core's Boyd–Balakrishnan–Bruinsma–Steinbuch level-set iteration
  (:func:`synthesis.lti_norms.hinfnorm`: Hamiltonian in continuous time, symplectic pencil
  in discrete time, crossings confirmed by σ_max evaluations);
- Hankel (5.10): the largest Hankel singular value.

Modal norms: each 2×2 block of a modal representation (forms 1/2) is a system of its own;
:func:`modal_norms` returns their exact norms, :func:`modal_norms_approx` the closed forms
(5.21)–(5.23)

    ‖Gi‖₂ ≅ ‖Bi‖‖Ci‖ / (2√(ζiωi)),  ‖Gi‖∞ ≅ ‖Bi‖‖Ci‖ / (2ζiωi),  ‖Gi‖h ≅ ‖Bi‖‖Ci‖ / (4ζiωi),

so that ‖Gi‖∞ ≅ 2‖Gi‖h ≅ ‖Gi‖₂ / √(ζiωi) — (5.24) printed upside down, corrected here
(REFERENCES.md errata).

>>> import control
>>> w, z = 2.0, 0.1
>>> g = control.tf([w * w], [1, 2 * z * w, w * w])
>>> round(h2norm(control.ss(g)), 4)   # √(ω/(4ζ)) = 2.2361
2.2361
"""

from __future__ import annotations

import numpy as np
import control

from ..errors import SynthesisError
from .gramians import gram, hsv
from ..lti_norms import hinfnorm as _core_hinfnorm

__all__ = [
    "h2norm",
    "hinfnorm",
    "hankelnorm",
    "modal_norms",
    "modal_norms_approx",
    "mode_block_systems",
    "modal_norm_matrix",
]


def _ss(sys):
    if not isinstance(sys, control.StateSpace):
        raise SynthesisError(f"expected a control.StateSpace, got {type(sys).__name__}")
    return (np.asarray(sys.A, float), np.asarray(sys.B, float), np.asarray(sys.C, float),
            np.asarray(sys.D, float), bool(sys.dt) and sys.dt is not True and sys.dt > 0)


def h2norm(sys) -> float:
    """H2 norm of a stable system (5.2) (continuous, requires D = 0) or (5.14) (discrete)."""
    A, B, C, D, disc = _ss(sys)
    if A.shape[0] == 0:
        return float(np.linalg.norm(D)) if disc else (0.0 if not D.any() else np.inf)
    if not disc and np.any(D):
        return np.inf
    Wc = gram(sys, "c")
    val = np.trace(C @ Wc @ C.T) + (np.trace(D @ D.T) if disc else 0.0)
    return float(np.sqrt(max(val, 0.0)))


def hinfnorm(sys, return_frequency: bool = False):
    """H∞ norm of a stable system (5.7); optionally also the peak frequency (rad/s, for
    discrete systems the physical frequency ∈ [0, π/Δt]).

    The level-set iteration of :func:`synthesis.lti_norms.hinfnorm` (balanced realization,
    every crossing confirmed by a σ_max evaluation); raises for an unstable system, as the
    book's norm is defined for stable systems only.
    """
    A, B, C, D, disc = _ss(sys)
    if A.shape[0] and (np.any(np.abs(np.linalg.eigvals(A)) >= 1) if disc
                       else np.any(np.linalg.eigvals(A).real >= 0)):
        raise SynthesisError(f"hinfnorm: {'discrete ' if disc else ''}system is not asymptotically stable")
    val, w = _core_hinfnorm(sys, tol=1e-10)
    return (float(val), float(w)) if return_frequency else float(val)


def hankelnorm(sys) -> float:
    """Hankel norm (5.10): the largest Hankel singular value."""
    return float(hsv(sys)[0])


def mode_block_systems(sys):
    """Split a block-diagonal modal representation into one system per mode.

    Returns a list of ``(index array, control.StateSpace)``; D is attributed to no mode.
    """
    from .modal_forms import mode_blocks

    A, B, C, D, disc = _ss(sys)
    out = []
    for idx in mode_blocks(A):
        out.append((idx, control.ss(A[np.ix_(idx, idx)], B[idx], C[:, idx],
                                    np.zeros_like(D), sys.dt)))
    return out


def modal_norms(sys):
    """Exact H2, H∞ and Hankel norms of every mode of a modal representation.

    Returns
    -------
    dict with arrays ``omega`` (rad/s, |λ| of the block), ``zeta``, ``h2``, ``hinf``,
    ``hankel`` (one entry per 2×2 block; 1×1 real-pole blocks included).
    """
    rows = []
    for idx, g in mode_block_systems(sys):
        lam = np.linalg.eigvals(g.A)
        if g.isdtime():
            s = np.log(lam.astype(complex)) / g.dt
        else:
            s = lam.astype(complex)
        w = float(np.abs(s[0]))
        z = float(-s[0].real / w) if w > 0 else 1.0
        rows.append((w, z, h2norm(g), hinfnorm(g), hankelnorm(g)))
    r = np.array(rows).reshape(-1, 5)
    return {"omega": r[:, 0], "zeta": r[:, 1], "h2": r[:, 2], "hinf": r[:, 3],
            "hankel": r[:, 4]}


def modal_norms_approx(sys):
    """Closed-form modal norms (5.21)–(5.23) from the block gains ‖Bi‖₂, ‖Ci‖₂.

    Continuous 2×2-block modal representations (forms 1/2) only; 1×1 blocks are skipped.
    """
    from .modal_forms import mode_blocks

    A, B, C, D, disc = _ss(sys)
    if disc:
        raise SynthesisError("modal_norms_approx: continuous-time modal models only "
                             "(use (4.82) for discrete Hankel singular values)")
    i0 = np.array([b[0] for b in mode_blocks(A) if b.size == 2], int)
    if i0.size == 0:
        z = np.zeros(0)
        return {"omega": z, "zeta": z, "h2": z, "hinf": z, "hankel": z}
    a, b_, c, d = A[i0, i0], A[i0, i0 + 1], A[i0 + 1, i0], A[i0 + 1, i0 + 1]
    w = np.sqrt(np.abs(a * d - b_ * c))          # |λ| = √det
    z = -(a + d) / (2 * w)                       # −Re λ / |λ| = −tr/(2|λ|)
    bn = np.sqrt(np.sum(B[i0] ** 2, 1) + np.sum(B[i0 + 1] ** 2, 1))
    cn = np.sqrt(np.sum(C[:, i0] ** 2, 0) + np.sum(C[:, i0 + 1] ** 2, 0))
    bc = bn * cn
    return {"omega": w, "zeta": z, "h2": bc / (2 * np.sqrt(z * w)), "hinf": bc / (2 * z * w),
            "hankel": bc / (4 * z * w)}


def modal_norm_matrix(omega, zeta, b_gain, c_gain, norm: str = "h2"):
    """Closed-form modal norms for many candidate actuators/sensors at once (7.1)–(7.4).

    Parameters
    ----------
    omega, zeta : (n,) modal frequencies and damping.
    b_gain : (n,) or (n, S) modal input gains ‖B_i‖ (one column per candidate actuator).
    c_gain : (n,) or (n, R) modal output gains ‖C_i‖ (one column per candidate sensor;
        displacement sensors ‖c_q‖/ω_i, rate sensors ‖c_v‖, accelerometers ≅ ‖c_a‖ω_i (4.42)).
    norm : "h2" (5.21), "hinf" (5.22) or "hankel" (5.23).

    Returns
    -------
    (n, S·R) array ‖G_ki‖ (mode k, candidate pair i), candidates in row-major (S, R) order.
    """
    omega = np.asarray(omega, float).ravel()
    zeta = np.asarray(zeta, float).ravel()
    b = np.abs(np.asarray(b_gain, float)).reshape(omega.size, -1)
    c = np.abs(np.asarray(c_gain, float)).reshape(omega.size, -1)
    den = {"h2": 2 * np.sqrt(zeta * omega), "hinf": 2 * zeta * omega,
           "hankel": 4 * zeta * omega}.get(norm)
    if den is None:
        raise SynthesisError(f"norm must be 'h2', 'hinf' or 'hankel', got {norm!r}")
    if np.any(den <= 0):
        raise SynthesisError("modal_norm_matrix needs omega > 0 and zeta > 0")
    return (b[:, :, None] * c[:, None, :]).reshape(omega.size, -1) / den[:, None]
