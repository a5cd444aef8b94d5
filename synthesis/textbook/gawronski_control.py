"""LQG- and H∞-balanced controllers and their reduction (Gawronski ch. 11–12).

LQG (ch. 11), plant ẋ = Ax + Bu + v, y = Cx + w, R = I, W = I:

- CARE (11.8) Aᵀ Sc + Sc A − Sc B Bᵀ Sc + Q = 0, Kc = Bᵀ Sc (11.7);
- FARE (11.10) A Se + Se Aᵀ − Se Cᵀ C Se + V = 0, Ke = Se Cᵀ (11.9);
- controller (11.4): (A − B Kc − Ke C, Ke, −Kc);
- LQG-balanced representation (11.15)–(11.22): Sc = Se = M = diag(μi), the LQG singular
  values; reduction index σi = γi μi (11.63), approximated in modal coordinates by
  √(wc,ii wo,ii sc,ii se,ii) (11.68).

H∞ (ch. 12), central controller for (12.2) under (12.3), level ρ:

- HCARE (12.5), HFARE (12.6), conditions (12.7)–(12.8); gains (12.11)–(12.12);
- :func:`hinf_rho_opt` bisects ρ to the smallest value satisfying the four conditions;
- H∞-balanced representation (12.18)–(12.21), H∞ singular values μ∞i; reduction index
  σ∞i = γ22,i μ∞i (12.57) with γ22 the Hankel singular values of (A, B2, C2).

The Riccati equations are solved from the stable invariant subspace of the Hamiltonian
(ordered real Schur form), which also handles the sign-indefinite quadratic terms of the
H∞ equations; scipy's ``solve_continuous_are`` is used as an independent check in tests.

>>> import numpy as np
>>> X = solve_care_g(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]) @ np.array([[0.0, 1.0]]),
...          np.eye(2))
>>> np.round(X, 4).tolist()
[[1.7321, 1.0], [1.0, 1.7321]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import control

from .balance import square_root_balance
from ..errors import SynthesisError

__all__ = [
    "solve_care_g",
    "LQGDesign",
    "lqg_modal",
    "lqg_balance",
    "lqg_reduction_index",
    "lqg_reduced_closed_loop",
    "hinf_riccati",
    "hinf_rho_opt",
    "hinf_balance",
    "hinf_central",
    "hinf_reduction_index",
    "hinf_reduced_closed_loop",
    "balance_riccati_pair",
]


def solve_care_g(A, G, Q, check: bool = True):
    """Stabilizing solution X of Aᵀ X + X A − X G X + Q = 0 (G, Q symmetric, any sign).

    Raises SynthesisError if the Hamiltonian [[A, −G], [−Q, −Aᵀ]] has eigenvalues on the
    imaginary axis or the stable subspace does not give a solution.
    """
    A = np.asarray(A, float)
    n = A.shape[0]
    H = np.block([[A, -np.asarray(G, float)], [-np.asarray(Q, float), -A.T]])
    ev = np.linalg.eigvals(H)
    scale = 1.0 + np.abs(ev).max()
    if np.any(np.abs(ev.real) < 1e-9 * scale):
        raise SynthesisError("Riccati: Hamiltonian has eigenvalues on the imaginary axis")
    T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    if sdim != n:
        raise SynthesisError(f"Riccati: stable subspace has dimension {sdim}, expected {n}")
    U1, U2 = Z[:n, :n], Z[n:, :n]
    if np.linalg.cond(U1) > 1e12:
        raise SynthesisError("Riccati: no stabilizing solution (singular U1)")
    X = np.linalg.solve(U1.T, U2.T).T
    X = 0.5 * (X + X.T)
    if check:
        res = A.T @ X + X @ A - X @ G @ X + Q
        ref = 1.0 + np.abs(A.T @ X).max() + np.abs(X @ G @ X).max() + np.abs(Q).max()
        if np.abs(res).max() > 1e-6 * ref:
            raise SynthesisError(f"Riccati: residual {np.abs(res).max():.3g} too large")
    return X


def balance_riccati_pair(Sc, Se):
    """Transformation R making Sc → Rᵀ Sc R and Se → R⁻¹ Se R⁻ᵀ equal and diagonal.

    The square-root algorithm (11.18)–(11.22) / (12.19)–(12.21); see
    :func:`synthesis.textbook.balance.square_root_balance`.  Returns ``(R, Rinv, mu)``.
    """
    return square_root_balance(Sc, Se)


@dataclass
class LQGDesign:
    """An LQG design on a plant (A, B, C): Riccati solutions, gains and the controller."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    Sc: np.ndarray
    Se: np.ndarray
    Kc: np.ndarray
    Ke: np.ndarray

    @property
    def controller(self) -> control.StateSpace:
        """(11.4): input y, output u."""
        Ac = self.A - self.B @ self.Kc - self.Ke @ self.C
        return control.ss(Ac, self.Ke, -self.Kc, np.zeros((self.Kc.shape[0], self.Ke.shape[1])))

    @property
    def closed_loop(self) -> control.StateSpace:
        """(11.72) in (x, x̂) coordinates, input the control reference r at u, output y."""
        A, B, C, Kc, Ke = self.A, self.B, self.C, self.Kc, self.Ke
        Ao = np.block([[A, -B @ Kc], [Ke @ C, A - Ke @ C - B @ Kc]])
        return control.ss(Ao, np.vstack([B, B]), np.hstack([C, 0 * C]),
                          np.zeros((C.shape[0], B.shape[1])))


def lqg_modal(A, B, C, Q, V) -> LQGDesign:
    """LQG gains (11.7)–(11.10) with R = I and W = I."""
    A, B, C = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C))
    Sc = solve_care_g(A, B @ B.T, np.asarray(Q, float))
    Se = solve_care_g(A.T, C.T @ C, np.asarray(V, float))
    return LQGDesign(A, B, C, Sc, Se, B.T @ Sc, Se @ C.T)


def lqg_balance(A, B, C, Q, V):
    """LQG-balanced representation (11.15)–(11.22), ``bal_LQG`` of Appendix A.12.

    Returns
    -------
    dict with ``A, B, C`` (balanced), ``mu`` (LQG singular values, descending), ``R`` (x = R x̄),
    ``Q``, ``V`` (transformed weights (11.17)), ``Sc``, ``Se`` (original coordinates).
    """
    d = lqg_modal(A, B, C, Q, V)
    R, Ri, mu = balance_riccati_pair(d.Sc, d.Se)
    return {"A": Ri @ d.A @ R, "B": Ri @ d.B, "C": d.C @ R, "mu": mu, "R": R,
            "Q": R.T @ np.asarray(Q, float) @ R, "V": Ri @ np.asarray(V, float) @ Ri.T,
            "Sc": d.Sc, "Se": d.Se}


def lqg_reduction_index(A, B, C, Q, V):
    """Per-state modal reduction index (11.66)–(11.68) of a modal representation.

    Returns
    -------
    dict: ``gamma`` ≅ √(wc,ii wo,ii) (11.66), ``mu`` ≅ √(sc,ii se,ii) (11.67),
    ``sigma`` = γ μ (11.63), per state (pairs for 2×2 blocks).
    """
    A, B, C = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C))
    Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
    d = lqg_modal(A, B, C, Q, V)
    gam = np.sqrt(np.abs(np.diag(Wc) * np.diag(Wo)))
    mu = np.sqrt(np.abs(np.diag(d.Sc) * np.diag(d.Se)))
    return {"gamma": gam, "mu": mu, "sigma": gam * mu, "design": d}


def lqg_reduced_closed_loop(design: LQGDesign, keep) -> control.StateSpace:
    """Closed loop of the full plant with the estimator truncated to states ``keep``
    (11.73)–(11.76), as in code B.10: input at u, output y."""
    A, B, C, Kc, Ke = design.A, design.B, design.C, design.Kc, design.Ke
    k = np.asarray(keep)
    Ar = A[np.ix_(k, k)]
    Acr = np.block([[A, -B @ Kc[:, k]],
                    [Ke[k] @ C, Ar - Ke[k] @ C[:, k] - B[k] @ Kc[:, k]]])
    return control.ss(Acr, np.vstack([B, B[k]]), np.hstack([C, 0 * C[:, k]]),
                      np.zeros((C.shape[0], B.shape[1])))


# --------------------------------------------------------------------------------- H∞
def _hinf_riccati_direct(A, B1, B2, C1, C2, rho):
    gi = 1.0 / (rho * rho)
    try:
        Sc = solve_care_g(A, B2 @ B2.T - gi * B1 @ B1.T, C1.T @ C1)
        Se = solve_care_g(A.T, C2.T @ C2 - gi * C1.T @ C1, B1 @ B1.T)
    except SynthesisError as exc:
        return None, None, False, str(exc)
    tol = 1e-9 * (1 + max(np.abs(Sc).max(), np.abs(Se).max()))
    if np.linalg.eigvalsh(Sc).min() < -tol or np.linalg.eigvalsh(Se).min() < -tol:
        return Sc, Se, False, "Riccati solution not positive semidefinite"
    lmax = np.max(np.linalg.eigvals(Sc @ Se).real)
    if lmax >= rho * rho:
        return Sc, Se, False, f"spectral radius condition (12.7) fails: {lmax:.4g} >= rho^2"
    return Sc, Se, True, ""


def hinf_riccati(A, B1, B2, C1, C2, rho):
    """HCARE (12.5) and HFARE (12.6) at level ρ and the checks (12.7)–(12.8).

    Returns ``(Sc, Se, ok, reason)``; ``ok`` is False (with the reason) when a Hamiltonian
    (12.8) has imaginary-axis eigenvalues, a solution is not positive semidefinite, or
    λmax(Sc Se) ≥ ρ² (12.7).  Badly scaled (e.g. nodal FE) plants are solved in modal
    coordinates (x = R xm, :func:`synthesis.textbook.modal_forms.modal2`) when the direct solution
    is numerically inaccurate; the solutions are mapped back (Sc = R⁻ᵀ Scm R⁻¹,
    Se = R Sem Rᵀ) and condition (12.7) is coordinate invariant.
    """
    out = _hinf_riccati_direct(A, B1, B2, C1, C2, rho)
    if out[2] or not out[3].startswith("Riccati"):
        return out
    from .modal_forms import modal2

    try:
        R, Am, B2m, C2m = modal2(A, B2, C2)
    except SynthesisError:
        return out
    Ri = np.linalg.inv(R)
    Scm, Sem, ok, why = _hinf_riccati_direct(Am, Ri @ B1, B2m, C1 @ R, C2m, rho)
    if Scm is None:
        return None, None, ok, why
    return Ri.T @ Scm @ Ri, R @ Sem @ R.T, ok, why


def hinf_rho_opt(A, B1, B2, C1, C2, rho_lo=None, rho_hi=None, rtol=1e-6):
    """Smallest ρ for which the central H∞ controller exists (12.5)–(12.8), by bisection.

    Returns ρ_opt (to relative tolerance ``rtol``).
    """
    A, B1, B2, C1, C2 = (np.atleast_2d(np.asarray(x, float)) for x in (A, B1, B2, C1, C2))
    hi = rho_hi if rho_hi is not None else 1.0
    for _ in range(200):
        if hinf_riccati(A, B1, B2, C1, C2, hi)[2]:
            break
        hi *= 2.0
    else:
        raise SynthesisError("hinf_rho_opt: no feasible rho found (plant not stabilizable?)")
    lo = rho_lo if rho_lo is not None else hi / 2.0
    while lo > 1e-12 and hinf_riccati(A, B1, B2, C1, C2, lo)[2]:
        hi, lo = lo, lo / 2.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if hinf_riccati(A, B1, B2, C1, C2, mid)[2]:
            hi = mid
        else:
            lo = mid
    return hi


def hinf_balance(A, B1, B2, C1, C2, rho):
    """H∞-balanced representation (12.18)–(12.21), ``bal_H_inf`` of Appendix A.13.

    Returns dict with ``A, B1, B2, C1, C2`` (balanced), ``mu`` (H∞ singular values,
    descending), ``R``.
    """
    A, B1, B2, C1, C2 = (np.atleast_2d(np.asarray(x, float)) for x in (A, B1, B2, C1, C2))
    Sc, Se, ok, why = hinf_riccati(A, B1, B2, C1, C2, rho)
    if not ok:
        raise SynthesisError(f"hinf_balance: rho = {rho} is infeasible ({why})")
    R, Ri, mu = balance_riccati_pair(Sc, Se)
    return {"A": Ri @ A @ R, "B1": Ri @ B1, "B2": Ri @ B2, "C1": C1 @ R, "C2": C2 @ R,
            "mu": mu, "R": R, "Sc": Sc, "Se": Se}


def hinf_central(A, B1, B2, C1, C2, rho, D12=None, D21=None, keep=None):
    """Central H∞ controller (12.9)–(12.12) and the closed loop (12.16)–(12.17).

    ``keep`` (state indices) truncates the controller to those states (12.65)–(12.69)
    — meaningful in H∞-balanced coordinates.  Returns ``(K, CL)`` as control.StateSpace:
    K from y to u, CL from w to z (with the plant's D12, D21).
    """
    A, B1, B2, C1, C2 = (np.atleast_2d(np.asarray(x, float)) for x in (A, B1, B2, C1, C2))
    Sc, Se, ok, why = hinf_riccati(A, B1, B2, C1, C2, rho)
    if not ok:
        raise SynthesisError(f"hinf_central: rho = {rho} is infeasible ({why})")
    n = A.shape[0]
    Kc = B2.T @ Sc
    S0 = np.linalg.inv(np.eye(n) - Se @ Sc / rho**2)
    Ke = S0 @ Se @ C2.T
    Ainf = A + B1 @ B1.T @ Sc / rho**2 - B2 @ Kc - Ke @ C2
    if keep is not None:
        k = np.asarray(keep)
        Ainf, Ke, Kc = Ainf[np.ix_(k, k)], Ke[k], Kc[:, k]
    K = control.ss(Ainf, Ke, -Kc, np.zeros((Kc.shape[0], Ke.shape[1])))
    p1, m1 = C1.shape[0], B1.shape[1]
    D12 = np.zeros((p1, B2.shape[1])) if D12 is None else np.asarray(D12, float).reshape(p1, -1)
    D21 = np.zeros((C2.shape[0], m1)) if D21 is None else np.asarray(D21, float).reshape(-1, m1)
    # plant with inputs (w, u), outputs (z, y); close u = K y
    Acl = np.block([[A, -B2 @ Kc], [Ke @ C2, Ainf]])
    Bcl = np.vstack([B1, Ke @ D21])
    Ccl = np.hstack([C1, -D12 @ Kc])
    return K, control.ss(Acl, Bcl, Ccl, np.zeros((p1, m1)))


def hinf_reduction_index(A, B1, B2, C1, C2, rho):
    """H∞ reduction index σ∞i = γ22,i μ∞i (12.57), as in code B.11.

    Returns dict ``mu`` (H∞ singular values), ``gamma22`` (Hankel singular values of
    (A, B2, C2)), ``sigma`` (their product, elementwise in descending order of each) and
    the balanced representation ``bal``.
    """
    from .gramians import hsv

    bal = hinf_balance(A, B1, B2, C1, C2, rho)
    g22 = hsv(control.ss(A, B2, C2, np.zeros((np.atleast_2d(C2).shape[0],
                                              np.atleast_2d(B2).shape[1]))))
    return {"mu": bal["mu"], "gamma22": g22, "sigma": g22 * bal["mu"], "bal": bal}


def hinf_reduced_closed_loop(A, B1, B2, C1, C2, rho, n_keep, D12=None, D21=None):
    """Closed loop with the H∞-balanced central controller truncated to the ``n_keep``
    states of largest reduction index (code B.11).  Returns ``(K_r, CL_r, keep)``."""
    ri = hinf_reduction_index(A, B1, B2, C1, C2, rho)
    b = ri["bal"]
    keep = np.sort(np.argsort(-ri["sigma"], kind="stable")[:n_keep])
    K, CL = hinf_central(b["A"], b["B1"], b["B2"], b["C1"], b["C2"], rho, D12, D21, keep=keep)
    return K, CL, keep
