"""Composite nonlinear feedback (Chen et al. §5.5, §7.4).

State-feedback CNF for ẋ = A x + B sat(u), h = C2 x (5.5.1):

    u = F x + G r + ρ(r, h) Bᵀ P (x − x_e),
    G = −[C2 (A + BF)⁻¹ B]⁻¹,  x_e = −(A + BF)⁻¹ B G r,
    (A + BF)ᵀ P + P (A + BF) = −W                                    (7.15)

with the nonlinear tuning function (5.212)/(7.17)

    ρ(r, h) = −1.58198 α (e^{−|1 − h/r|} − 0.36788)  (0 far from the target, −α at it).

Also here: the reduced-order CNF of the VCM (7.20)–(7.22), the gain F(ε) (7.16), the
ε(r), α(r) tuning (7.18)–(7.19) / Table 7.1, and the modified law (5.215) that beats time-optimal
control in 1 % settling time (§5.6).

>>> round(rho_exp(1.0, 1.0, 2.0), 4)   # at the target ρ = −α (to 5 digits of 1/e)
-2.0
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..errors import SynthesisError
from .ptos import VelocityEstimator

__all__ = [
    "rho_exp",
    "cnf_state_feedback",
    "CNFStateFeedback",
    "cnf_vcm_gains",
    "cnf_vcm_tuning",
    "TABLE_7_1",
    "CNFReducedVCM",
    "ModifiedCNF215",
]


def rho_exp(r: float, h: float, alpha: float) -> float:
    """ρ(r, h) of (5.212)/(7.17); r ≠ 0."""
    if r == 0:
        raise SynthesisError("rho_exp: the step reference r must be nonzero")
    return float(-1.58198 * alpha * (np.exp(-abs(1.0 - h / r)) - 0.36788))


def cnf_state_feedback(A, B, C2, F, W):
    """G, the x_e direction and P of the CNF law (5.5.1); returns dict ``G``, ``Ge``
    (x_e = Ge r), ``P``, ``BtP``."""
    A, B, C2, F, W = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C2, F, W))
    Acl = A + B @ F
    if np.any(np.linalg.eigvals(Acl).real >= 0):
        raise SynthesisError("cnf_state_feedback: A + BF is not stable")
    G = -np.linalg.inv(C2 @ np.linalg.solve(Acl, B))
    Ge = -np.linalg.solve(Acl, B @ G)
    P = sla.solve_continuous_lyapunov(Acl.T, -W)
    return {"G": G, "Ge": Ge, "P": P, "BtP": B.T @ P}


class CNFStateFeedback:
    """Full-state CNF law for :func:`synthesis.hdd.servo_sim.simulate` (no controller states,
    the plant state is measured)."""

    n = 0
    full_state = True

    def __init__(self, A, B, C2, F, W, alpha):
        self.d = cnf_state_feedback(A, B, C2, F, W)
        self.F = np.atleast_2d(np.asarray(F, float))
        self.C2 = np.atleast_2d(np.asarray(C2, float))
        self.alpha = alpha

    def init(self, y0, r):
        return np.zeros(0)

    def control(self, xc, x, r):
        x = np.asarray(x, float)
        h = float(self.C2 @ x)
        xe = (self.d["Ge"] * r).ravel()
        return float(self.F @ x + self.d["G"].ravel()[0] * r
                     + rho_exp(r, h, self.alpha) * (self.d["BtP"] @ (x - xe)))

    def dynamics(self):
        return (np.zeros((0, 0)),) * 4


def cnf_vcm_gains(eps: float, f: float = 350.0, zeta: float = 0.3, a: float = 6.4013e7):
    """F(ε) of (7.16): poles (−ζ ± j√(1−ζ²)) 2πf/ε.  Returns (κ1, κ2) = (F_y, F_v)."""
    return (-(4 * np.pi**2 * f * f / eps**2) / a, -(4 * np.pi * f * zeta / eps) / a)


#: Table 7.1 rows (ε, α) by seek length (µm), where the lost seek-length column is
#: identified: rows 5–11 at r = 20, 50, 100, 150, 200, 250, 300 µm — their least-squares
#: line is exactly the long-seek fit (7.18), ε = 0.0019 r + 2.2062 — row 1 at r = 1 µm,
#: and row 4 at r = 10 µm (it gives the single-stage CNF settling of Table 9.2a, 2.58 vs
#: 2.59 ms; row 5 gives 3.25 ms at 20 µm).  Rows 2–3 (1.1864, 1.28), (1.4894, 1.40) lie
#: between 1 and 10 µm; their seek lengths are not identified.
TABLE_7_1 = {1: (1.0, 1.00), 10: (1.7949, 1.55), 20: (2.1875, 1.55), 50: (2.3333, 1.59),
             100: (2.3333, 1.59), 150: (2.5926, 1.59), 200: (2.6923, 1.59),
             250: (2.5926, 1.59), 300: (2.7559, 1.59)}


def cnf_vcm_tuning(r: float, variant: str = "table71"):
    """Tuning parameters (ε, α) of the VCM CNF law versus the seek length r (µm, 1..300).

    ``variant="table71"`` (default): the row of Table 7.1 for the seek lengths identified in
    :data:`TABLE_7_1` (1, 10, 20, 50, …, 300 µm), which reproduce the CNF settling times of
    Table 7.2 (SL = 50, 100, 300 µm within 0.4 %) and Table 9.2a; for other r, ε from (7.18)
    and α from Table 7.1's pattern (1.59 for r ≥ 20 µm, (7.19) capped at 1.59 below).
    ``variant="fits"``: the printed least-squares fits (7.18) and (7.19).  Per the errata
    (7.19) contradicts Table 7.1: for long seeks its α ≈ 0.83 while every Table 7.1 row
    past the fifth has α = 1.59, and with the fitted α the seeks of Table 7.2 take twice
    the published time.
    """
    r = abs(r)
    if not 1 <= r <= 300:
        raise SynthesisError(f"cnf_vcm_tuning: seek length {r} µm outside 1..300 µm")
    if variant not in ("fits", "table71"):
        raise SynthesisError(f"cnf_vcm_tuning: variant must be 'fits' or 'table71', got {variant!r}")
    if variant == "table71" and float(r) in TABLE_7_1:
        return TABLE_7_1[float(r)]
    if r < 20:
        eps, alpha = 0.0594 * r + 1.0805, 0.0515 * r + 1.0756
    else:
        eps, alpha = 0.0019 * r + 2.2062, 0.0001 * r + 0.8259
    if variant == "table71":
        alpha = 1.59 if r >= 20 else min(alpha, 1.59)
    return eps, alpha


class CNFReducedVCM:
    """Reduced-order CNF law of the VCM (7.20)–(7.22), a servo law for
    :func:`synthesis.hdd.servo_sim.simulate`; one controller state (the estimator x_v).

        u = κ2 x_v + (κ1 + 4000 κ2) y − κ1 r + ρ(r, h)[κ3 x_v + (4000 κ3 − κ1) y + κ1 r]
    """

    n = 1

    def __init__(self, eps, alpha, a=6.4013e7, f=350.0, zeta=0.3, kappa3=5.7257e-5,
                 estimator_pole=4000.0):
        self.k1 = -0.0755 / eps**2 if (f, zeta) == (350.0, 0.3) else cnf_vcm_gains(eps, f, zeta, a)[0]
        self.k2 = -2.0613e-5 / eps if (f, zeta) == (350.0, 0.3) else cnf_vcm_gains(eps, f, zeta, a)[1]
        self.k3 = kappa3 / eps
        self.alpha = alpha
        self.est = VelocityEstimator(a, estimator_pole)
        self.p = estimator_pole

    def init(self, y0, r):
        return np.array([self.est.init(y0)])

    def control(self, xc, y, r):
        xv = xc[0]
        lin = self.k2 * xv + (self.k1 + self.p * self.k2) * y - self.k1 * r
        nl = self.k3 * xv + (self.p * self.k3 - self.k1) * y + self.k1 * r
        return lin + rho_exp(r, y, self.alpha) * nl

    def dynamics(self):
        return self.est.dynamics()


class ModifiedCNF215:
    """The modified CNF law (5.215) for ẍ = sat(u), full state (y, v) measured:

        u = [−6.5 −1] x + 6.5 r − (e^{−|1−h|} − 0.36788)[1.4481 10.8609](x − [1, 0]ᵀ)

    (written for r = 1 as in the book; x − [r, 0]ᵀ in general)."""

    n = 0
    full_state = True

    def init(self, y0, r):
        return np.zeros(0)

    def control(self, xc, x, r):
        return (-6.5 * x[0] - x[1] + 6.5 * r
                - (np.exp(-abs(1 - x[0] / r)) - 0.36788) * (1.4481 * (x[0] - r) + 10.8609 * x[1]))

    def dynamics(self):
        return (np.zeros((0, 0)),) * 4
