"""Proximate time-optimal servomechanism (Chen et al. §5.3, §7.2; Workman).

For the double integrator ÿ = a u, |u| ≤ u_max (5.36)–(5.37):

    u = u_max sat(k2 (f_p(e) − v)/u_max)                              (5.28)/(7.7)
    f_p(e) = (k1/k2) e                          for |e| ≤ y_ℓ,
           = sgn(e)(√(2 a u_max α |e|) − u_max/k2)  for |e| > y_ℓ,      (5.30)/(7.8)

with y_ℓ = u_max/k1 and k2 = √(2 k1/(a α)) (5.31) (unit saturation, errata of (5.29)),
and the time penalty over time-optimal control P = ½(1/√α − 1) (5.32).
The gains come from the desired linear-region poles (7.5): s² + a k2 s + a k1.

>>> g = ptos_gains_from_poles([-959.19 + 469.98j, -959.19 - 469.98j], a=6.4013e7, u_max=3.0)
>>> round(float(g["k1"]), 4), round(float(g["k2"]) * 1e5, 3), round(float(g["y_l"]), 2)
(0.0178, 2.997, 168.32)
"""

from __future__ import annotations

import numpy as np

from ..errors import SynthesisError

__all__ = ["ptos_gains_from_poles", "ptos_time_penalty", "PTOS", "VelocityEstimator"]


def ptos_gains_from_poles(poles, a: float, u_max: float):
    """k1, k2 (acker on the double integrator), y_ℓ = u_max/k1 (5.31), the α implied by
    (5.31) and the penalty (5.32).  ``poles``: the two closed-loop poles (7.5)."""
    p = np.asarray(poles, complex).ravel()
    if p.size != 2 or np.any(p.real >= 0):
        raise SynthesisError(f"PTOS needs two stable poles, got {p}")
    c = np.real(np.poly(p))  # s² + c1 s + c0
    k2, k1 = float(c[1] / a), float(c[2] / a)
    alpha = 2 * k1 / (a * k2 * k2)
    return {"k1": k1, "k2": k2, "y_l": u_max / k1, "alpha": alpha,
            "penalty": ptos_time_penalty(alpha)}


def ptos_time_penalty(alpha: float) -> float:
    """P = ½(1/√α − 1) (5.32), as a fraction."""
    if not 0 < alpha <= 1:
        raise SynthesisError(f"acceleration discount factor must be in (0, 1], got {alpha}")
    return 0.5 * (1 / np.sqrt(alpha) - 1)


class VelocityEstimator:
    """First-order velocity estimator of (7.20): ẋv = −p xv − p² y + a sat(u), v̂ = xv + p y
    (observer pole −p, p = 4000 in ch. 7)."""

    def __init__(self, a: float, pole: float = 4000.0):
        self.a, self.p = a, pole

    def v_hat(self, xv, y):
        return xv + self.p * y

    def dx(self, xv, y, u):
        return -self.p * xv - self.p**2 * y + self.a * u

    def init(self, y0, v0=0.0):
        return v0 - self.p * y0

    def dynamics(self):
        """(Ac, Ly, Lu, Lr) of ẋv = −p xv − p² y + a u."""
        return (np.array([[-self.p]]), np.array([[-self.p**2]]), np.array([[self.a]]),
                np.zeros((1, 1)))


class PTOS:
    """PTOS law (7.7)–(7.8) with the velocity estimator; a servo law for
    :func:`synthesis.hdd.servo_sim.simulate` (one controller state, the estimator)."""

    n = 1

    def __init__(self, k1, k2, a, u_max, alpha, estimator_pole=4000.0):
        self.k1, self.k2, self.a, self.u_max, self.alpha = k1, k2, a, u_max, alpha
        self.y_l = u_max / k1
        self.est = VelocityEstimator(a, estimator_pole)

    def f_p(self, e):
        if abs(e) <= self.y_l:
            return self.k1 / self.k2 * e
        return np.sign(e) * (np.sqrt(2 * self.a * self.u_max * self.alpha * abs(e))
                             - self.u_max / self.k2)

    def init(self, y0, r):
        return np.array([self.est.init(y0)])

    def control(self, xc, y, r):
        v = self.est.v_hat(xc[0], y)
        return self.u_max * np.clip(self.k2 * (self.f_p(r - y) - v) / self.u_max, -1, 1)

    def dynamics(self):
        return self.est.dynamics()
