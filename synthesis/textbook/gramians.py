"""Controllability and observability grammians (Gawronski ch. 4).

- infinite-horizon, continuous (4.5) and discrete (4.12)/(4.16);
- time-limited over [t1, t2] (4.85)–(4.96): W(T) = e^{A t1} W e^{Aᵀ t1} − e^{A t2} W e^{Aᵀ t2};
- frequency-limited over [ω1, ω2] (4.100)–(4.112), continuous, with
  S(ω) = (j/2π) ln((A + jωI)(A − jωI)⁻¹), and discrete (4.124)–(4.126);
- time- and frequency-limited (4.113);
- finite-horizon discrete W(k) = Σ_{i<k} Aⁱ B Bᵀ Aⁱᵀ (4.10)/(4.11).

Systems are ``control.StateSpace`` (``dt == 0`` continuous, ``dt > 0`` discrete).

>>> import control, numpy as np
>>> g = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
>>> float(gram(g, "c")[0, 0])
0.5
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import control

from ..errors import SynthesisError

__all__ = [
    "gram",
    "gram_time_limited",
    "gram_freq_limited",
    "gram_time_freq_limited",
    "gram_finite_discrete",
    "hsv",
    "hsv_from_grams",
]


def _abc(sys):
    if not isinstance(sys, control.StateSpace):
        raise SynthesisError(f"expected a control.StateSpace, got {type(sys).__name__}")
    A, B, C = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C))
    return A, B, C, bool(sys.dt) and sys.dt is not True and sys.dt > 0


def _check_stable(A, discrete, what):
    lam = np.linalg.eigvals(A)
    bad = (np.abs(lam) >= 1.0) if discrete else (lam.real >= 0.0)
    if np.any(bad):
        raise SynthesisError(f"{what}: the system is not asymptotically stable (pole "
                             f"{lam[bad][0]:.4g}); grammians over infinite time do not exist")


def gram(sys, kind: str = "c"):
    """Infinite-horizon grammian: kind "c" (controllability) or "o" (observability).

    Continuous (4.5): A W + W Aᵀ + B Bᵀ = 0; discrete (4.12): W − A W Aᵀ = B Bᵀ.
    """
    A, B, C, disc = _abc(sys)
    _check_stable(A, disc, "gram")
    if kind == "c":
        Q, Am = B @ B.T, A
    elif kind == "o":
        Q, Am = C.T @ C, A.T
    else:
        raise SynthesisError(f"gram kind must be 'c' or 'o', got {kind!r}")
    if disc:
        W = sla.solve_discrete_lyapunov(Am, Q)
    else:
        W = sla.solve_continuous_lyapunov(Am, -Q)
    return 0.5 * (W + W.T)


def _gram_0_t(A, Q, t):
    """∫₀ᵗ e^{Aτ} Q e^{Aᵀτ} dτ by Van Loan's block exponential (any A, stable or not)."""
    n = A.shape[0]
    M = np.block([[-A, Q], [np.zeros((n, n)), A.T]])
    F = sla.expm(M * t)
    return F[n:, n:].T @ F[:n, n:]


def gram_time_limited(sys, t, kind: str = "c"):
    """Grammian over the time interval ``t`` = t2 or (t1, t2) (4.85)–(4.96), continuous.

    Stable A: (4.88)–(4.89).  Otherwise W(t2) − W(t1) with W(t) = ∫₀ᵗ e^{Aτ}BBᵀe^{Aᵀτ}dτ
    from Van Loan's block exponential: the time-limited grammians of unstable plants
    exist (the reduction of Ex 6.4).
    """
    A, B, C, disc = _abc(sys)
    if disc:
        k = int(t if np.isscalar(t) else t[1])
        return gram_finite_discrete(sys, k, kind)
    t1, t2 = (0.0, float(t)) if np.isscalar(t) else (float(t[0]), float(t[1]))
    if not 0 <= t1 < t2:
        raise SynthesisError(f"time interval must satisfy 0 <= t1 < t2, got ({t1}, {t2})")
    if kind not in ("c", "o"):
        raise SynthesisError(f"gram kind must be 'c' or 'o', got {kind!r}")
    At, Q = (A, B @ B.T) if kind == "c" else (A.T, C.T @ C)
    if np.all(np.linalg.eigvals(A).real < 0):
        # stable: (4.88)-(4.89), W(T) = e^{A t1} W e^{Aᵀ t1} − e^{A t2} W e^{Aᵀ t2}
        W = gram(sys, kind)
        E1, E2 = sla.expm(At * t1), sla.expm(At * t2)
        Wt = E1 @ W @ E1.T - E2 @ W @ E2.T
    else:
        Wt = _gram_0_t(At, Q, t2) - (_gram_0_t(At, Q, t1) if t1 > 0 else 0.0)
    return 0.5 * (Wt + Wt.T)


def _S_cont(A, w):
    """S(ω) of (4.101) as (−j/2π)(ln(jωI − A) − ln(−jωI − A)): both logarithms have their
    arguments in the right half plane for stable A, so the principal branch is the
    continuous one (the printed ratio form can cross the branch cut)."""
    n = A.shape[0]
    I = np.eye(n)
    if w == 0:
        return np.zeros((n, n), complex)
    if np.isinf(w):
        return 0.5 * I.astype(complex)
    return -1j / (2 * np.pi) * (sla.logm(1j * w * I - A) - sla.logm(-1j * w * I - A))


def _S_disc(A, w, dt):
    """S([0, ω]) of (4.126) for a discrete system: with θ = πω/ωn and
    ln(e^{jθ}I − A) = jθI + ln(I − A e^{−jθ}) (principal branch continuous for |λ(A)| < 1),
    S = θ/(2π) I − (j/π)(ln(I − A e^{−jθ}) − ln(I − A)); S([0, ωn]) = ½ I."""
    n = A.shape[0]
    I = np.eye(n)
    wn = np.pi / dt
    th = np.pi * min(w, wn) / wn
    if th == 0:
        return np.zeros((n, n), complex)
    return th / (2 * np.pi) * I - 1j / np.pi * (sla.logm(I - A * np.exp(-1j * th))
                                                 - sla.logm(I - A))


def gram_freq_limited(sys, band, kind: str = "c"):
    """Grammian over the frequency band ``band`` = ω or (ω1, ω2), rad/s.

    Continuous (4.100)/(4.111): W(Ω) = W S(Ω)* + S(Ω) W (controllability),
    W(Ω) = S(Ω)* W + W S(Ω) (observability), S(Ω) = S(ω2) − S(ω1).
    Discrete (4.124)–(4.126) with ω up to the Nyquist frequency π/Δt.
    """
    A, B, C, disc = _abc(sys)
    w1, w2 = (0.0, float(band)) if np.isscalar(band) else (float(band[0]), float(band[1]))
    if not 0 <= w1 < w2:
        raise SynthesisError(f"frequency band must satisfy 0 <= w1 < w2, got ({w1}, {w2})")
    W = gram(sys, kind)
    if disc:
        S = _S_disc(A, w2, sys.dt) - _S_disc(A, w1, sys.dt)
    else:
        S = _S_cont(A, w2) - _S_cont(A, w1)
    if kind == "c":
        Wf = W @ S.conj().T + S @ W
    else:
        Wf = S.conj().T @ W + W @ S
    Wf = Wf.real
    return 0.5 * (Wf + Wf.T)


def gram_time_freq_limited(sys, t, band, kind: str = "c"):
    """Time- and frequency-limited grammian (4.113), continuous: the time-limiting
    transformation applied to the frequency-limited grammian."""
    A, B, C, disc = _abc(sys)
    if disc:
        raise SynthesisError("gram_time_freq_limited: continuous-time systems only")
    t1, t2 = (0.0, float(t)) if np.isscalar(t) else (float(t[0]), float(t[1]))
    Wf = gram_freq_limited(sys, band, kind)
    At = A if kind == "c" else A.T
    E1, E2 = sla.expm(At * t1), sla.expm(At * t2)
    Wt = E1 @ Wf @ E1.T - E2 @ Wf @ E2.T
    return 0.5 * (Wt + Wt.T)


def gram_finite_discrete(sys, k: int, kind: str = "c"):
    """Discrete grammian over [0, kΔt] (4.10)/(4.14): Σ_{i<k} Aⁱ B Bᵀ (Aⁱ)ᵀ."""
    A, B, C, disc = _abc(sys)
    if not disc:
        raise SynthesisError("gram_finite_discrete: discrete-time systems only")
    if k < 1:
        raise SynthesisError(f"k must be >= 1, got {k}")
    At = A if kind == "c" else A.T
    Q = B @ B.T if kind == "c" else C.T @ C
    W = np.zeros_like(A)
    P = np.eye(A.shape[0])
    for _ in range(k):
        W += P @ Q @ P.T
        P = At @ P
    return 0.5 * (W + W.T)


def hsv_from_grams(Wc, Wo):
    """Hankel singular values √λ(Wc Wo) (4.8), descending."""
    lam = np.linalg.eigvals(Wc @ Wo).real
    return np.sort(np.sqrt(np.clip(lam, 0.0, None)))[::-1]


def hsv(sys):
    """Hankel singular values of a stable system (4.8)/(4.17), descending."""
    return hsv_from_grams(gram(sys, "c"), gram(sys, "o"))
