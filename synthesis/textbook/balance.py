"""Balanced and almost-balanced modal representations (Gawronski ch. 4).

- :func:`square_root_balance`: the square-root algorithm (4.26)–(4.30), also used for the
  LQG/H∞ Riccati pairs of ch. 11–12;
- :func:`balreal`: open-loop balanced representation (Moore), Wc = Wo = Γ (4.24);
- :func:`almost_balanced_modal`: state-space modal form scaled block by block so that
  ‖Bi‖ = ‖Ci‖ (4.49)–(4.55);
- :func:`almost_balanced_second_order`: the second-order almost-balanced model
  (4.60)–(4.72), R = diag(√(‖bmi‖/‖cmi‖));
- :func:`hsv_approx`: closed-form Hankel singular values γi ≅ ‖Bi‖‖Ci‖/(4ζiωi) (4.46), and
  their discrete-time counterpart (4.82) with the factor √(2(1 − cos ωiΔt))/(ωiΔt) (4.84).

>>> import numpy as np
>>> out = almost_balanced_second_order([2.0], [0.01], [[0.5]], [[0.0]], [[2.0]])
>>> np.round(out["gain"], 4).tolist()   # √(‖b‖‖c‖) = √(0.5·2)
[1.0]
"""

from __future__ import annotations

import numpy as np
import control

from ..errors import SynthesisError
from .gramians import gram

__all__ = [
    "square_root_balance",
    "balreal",
    "almost_balanced_modal",
    "almost_balanced_second_order",
    "hsv_approx",
    "hsv_approx_discrete",
]


def square_root_balance(X1, X2):
    """R with Rᵀ X1 R = R⁻¹ X2 R⁻ᵀ = diag(mu), mu descending (X1, X2 positive definite).

    X1 transforms like an observability grammian / CARE solution, X2 like a
    controllability grammian / FARE solution.  Returns ``(R, Rinv, mu)``.
    """
    U1, s1, _ = np.linalg.svd(0.5 * (X1 + X1.T))
    U2, s2, _ = np.linalg.svd(0.5 * (X2 + X2.T))
    if s1.min() <= 0 or s2.min() <= 0:
        raise SynthesisError("balancing needs positive definite grammians / Riccati solutions "
                             "(is the system minimal?)")
    P1 = np.sqrt(s1)[:, None] * U1.T        # X1 = P1ᵀ P1
    P2 = U2 * np.sqrt(s2)                   # X2 = P2 P2ᵀ
    V, mu, Ut = np.linalg.svd(P1 @ P2)
    R = P2 @ Ut.T / np.sqrt(mu)
    Rinv = (V.T @ P1) / np.sqrt(mu)[:, None]
    return R, Rinv, mu


def balreal(sys):
    """Open-loop balanced representation (4.25)–(4.30).

    Returns ``(sysb, gamma, R)``: balanced ``control.StateSpace`` (same dt), Hankel singular
    values (descending), and R with x = R x̄ (Ab = R⁻¹AR, Bb = R⁻¹B, Cb = CR).
    """
    Wc, Wo = gram(sys, "c"), gram(sys, "o")
    R, Ri, g = square_root_balance(Wo, Wc)
    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    return control.ss(Ri @ A @ R, Ri @ B, C @ R, D, sys.dt), g, R


def _blocks(sys):
    from .modal_forms import mode_blocks

    return mode_blocks(np.asarray(sys.A, float))


def almost_balanced_modal(sys):
    """Almost-balanced state-space modal representation (4.49)–(4.55).

    Each 2×2 block of a modal form (1 or 2) is scaled by r_i = √(‖Bi‖/‖Ci‖): Bab,i = Bi/r_i,
    Cab,i = Ci r_i, so that ‖Bab,i‖ = ‖Cab,i‖ = √(‖Bi‖‖Ci‖).  Returns ``(sys_ab, r, gains)``
    with r and gains per block.
    """
    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    T = np.ones(A.shape[0])
    rs, gains = [], []
    for idx in _blocks(sys):
        b, c = np.linalg.norm(B[idx]), np.linalg.norm(C[:, idx])
        if b == 0 or c == 0:
            raise SynthesisError(f"almost_balanced_modal: states {idx.tolist()} are "
                                 "uncontrollable or unobservable")
        r = np.sqrt(b / c)
        T[idx] = r
        rs.append(r)
        gains.append(np.sqrt(b * c))
    return (control.ss(A, B / T[:, None], C * T[None, :], D, sys.dt), np.array(rs),
            np.array(gains))


def almost_balanced_second_order(omega, zeta, Bm, Cmq, Cmv, Phi=None):
    """Second-order almost-balanced modal model (4.60)–(4.72).

    Parameters
    ----------
    omega, zeta : (n,); Bm (n, s); Cmq, Cmv (r, n); Phi (nd, n) optional modal matrix.

    Returns
    -------
    dict with ``r`` (n,) scaling (4.63), ``Bab`` (4.67), ``Cabq``, ``Cabv`` (4.68),
    ``Cab`` (r, 2n) interleaved [cabq_i/ω_i, cabv_i] (4.69), ``gain`` (n,) equal input and
    output gains (4.78), ``w`` (n,) grammians ≅ γi (4.75)–(4.76), ``Phi_ab`` (4.72).
    """
    omega = np.asarray(omega, float).ravel()
    zeta = np.asarray(zeta, float).ravel()
    n = omega.size
    Bm = np.asarray(Bm, float).reshape(n, -1)
    Cmq = np.asarray(Cmq, float).reshape(-1, n)
    Cmv = np.asarray(Cmv, float).reshape(-1, n)
    bn = np.linalg.norm(Bm, axis=1)
    cn = np.sqrt(np.sum((Cmq / omega) ** 2, axis=0) + np.sum(Cmv**2, axis=0))  # (4.64)
    if np.any(bn == 0) or np.any(cn == 0):
        raise SynthesisError("almost_balanced_second_order: a mode has zero input or "
                             "output gain")
    r = np.sqrt(bn / cn)
    Bab = Bm / r[:, None]
    Cabq, Cabv = Cmq * r, Cmv * r
    Cab = np.empty((Cmq.shape[0], 2 * n))
    Cab[:, 0::2] = Cabq / omega
    Cab[:, 1::2] = Cabv
    gain = np.sqrt(bn * cn)
    out = {"r": r, "Bab": Bab, "Cabq": Cabq, "Cabv": Cabv, "Cab": Cab, "gain": gain,
           "w": gain**2 / (4 * zeta * omega)}
    if Phi is not None:
        out["Phi_ab"] = np.asarray(Phi, float) * r
    return out


def hsv_approx(sys):
    """Closed-form Hankel singular values (4.46), one per 2×2 block of a continuous modal
    representation: ``(omega, zeta, gamma)``."""
    A, B, C = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C))
    rows = []
    for idx in _blocks(sys):
        if idx.size != 2:
            continue
        lam = np.linalg.eigvals(A[np.ix_(idx, idx)])[0]
        w = abs(lam)
        z = -lam.real / w
        rows.append((w, z, np.linalg.norm(B[idx]) * np.linalg.norm(C[:, idx]) / (4 * z * w)))
    r = np.array(rows).reshape(-1, 3)
    return r[:, 0], r[:, 1], r[:, 2]


def hsv_approx_discrete(sys, dt: float):
    """Approximate discrete-time Hankel singular values (4.82)–(4.84) of the continuous
    modal representation ``sys`` sampled at ``dt``: ``(omega, k, gamma_d)``."""
    w, z, g = hsv_approx(sys)
    k = np.sqrt(2 * (1 - np.cos(w * dt))) / (w * dt)
    return w, k, k * g
