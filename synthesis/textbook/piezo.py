"""Piezoelectric bimorph actuator with hysteresis and its almost-disturbance-decoupling
controller (Chen et al. ch. 8).

Plant (8.1)–(8.3): m ẍ1 + b ẋ1 + k x1 = k(d u − z), ż = α d u̇ − β|u̇| z − γ u̇ |z|
(Bouc–Wen type, rate independent).  Linearized hysteresis (8.4) ż = k1 u̇ + k2 z with the
printed k2 = −0.9597 and k1 k2 = −3.39561e−7; with x3 = z − k1 u and two integrators of
the tracking error (x4 = ∫(x1 − r), x5 = ∫x4) the augmented system is (8.23)–(8.28),
h = x5 (C2 = [0 0 0 0 1], errata of (8.25)).

The controller is the reduced-order observer construction (8.40)–(8.44) — the same
formulas as :func:`synthesis.hdd.rpt.reduced_order_controller` — with the printed state
feedback F(ε) (8.30) and observer gain K2(ε) (8.46); :func:`closed_loop_poles` returns the
poles of the linearized loop (−1.6867, (−1 ± j)/ε twice, −0.9597, −1/ε).

>>> import numpy as np
>>> p = closed_loop_poles(1 / 3000)
>>> np.round(np.sort(p[np.abs(p) < 10].real), 4).tolist()
[-1.6867, -0.9597]
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..errors import SynthesisError
from ..hdd.rpt import reduced_order_controller

__all__ = ["PIEZO", "augmented_plant", "state_feedback", "observer_gain", "controller",
           "closed_loop_poles", "simulate_hysteretic"]

#: (8.3) identified parameters, SI
PIEZO = {"m": 0.01595, "b": 1.169, "k": 4385.0, "d": 8.209e-7, "alpha": 0.4297,
         "beta": 0.03438, "gamma": -0.002865, "k2": -0.9597, "k1k2": -3.39561e-7}


def augmented_plant(p=PIEZO):
    """(A, B, E, C1, C2) of (8.23)–(8.28); states (x1, ẋ1, x3, x4, x5), w = (e_z, r)."""
    m, b, k, d = p["m"], p["b"], p["k"], p["d"]
    k2 = p["k2"]
    k1 = p["k1k2"] / k2
    A = np.array([[0, 1, 0, 0, 0], [-k / m, -b / m, -k / m, 0, 0], [0, 0, k2, 0, 0],
                  [1, 0, 0, 0, 0], [0, 0, 0, 1, 0]], float)
    B = np.array([[0], [k * (d - k1) / m], [k1 * k2], [0], [0]])
    E = np.array([[0, 0], [-k / m, 0], [0, 0], [0, -1], [0, 0]], float)
    C1 = np.zeros((3, 5))
    C1[0, 0] = C1[1, 3] = C1[2, 4] = 1.0
    C2 = np.array([[0, 0, 0, 0, 1.0]])
    return A, B, E, C1, C2


def state_feedback(eps: float):
    """F(ε) of (8.30), (1, 5); the x3 entry printed as 2.1410e6 is taken with the digits of
    C_cmp (8.43), 2140967."""
    return np.array([[2.1410e6 - 62.3004 / eps**2, 570.7619 - 31.1502 / eps, 2140967.0,
                      -62.3004 / eps**3, -31.1502 / eps**4]])


def observer_gain(eps: float):
    """K2(ε) of (8.46), (2, 3), for the measured states (x1, x4, x5)."""
    return np.array([[73.2915 - 1 / eps, 0.0, 0.0], [0.0, 0.0, 0.0]])


_PERM = [0, 3, 4, 1, 2]   # x̃ = (x1, x4, x5, x2, x3): x = T x̃ (8.32)–(8.34)


def controller(eps: float, p=PIEZO):
    """Reduced-order controller (8.40)–(8.44) in the permuted coordinates:
    v̇ = A_cmp v + B_cmp y, u = C_cmp v + D_cmp y, y = (x1, x4, x5)."""
    if eps <= 0:
        raise SynthesisError(f"piezo controller: eps must be > 0, got {eps}")
    A, B, E, C1, C2 = augmented_plant(p)
    P = np.eye(5)[:, _PERM]
    At, Bt, Ft = P.T @ A @ P, P.T @ B, state_feedback(eps) @ P
    return reduced_order_controller(At, Bt, Ft, observer_gain(eps), 3)


def _overall(eps, p=PIEZO):
    """Overall controller (8.49): states (v1, v2, x4, x5), inputs x1 and r."""
    Ac, Bc, Cc, Dc = controller(eps, p)
    Aoc = np.zeros((4, 4))
    Aoc[:2, :2] = Ac
    Aoc[:2, 2:] = Bc[:, 1:]
    Aoc[3, 2] = 1.0
    Boc = np.concatenate([Bc[:, 0], [1.0, 0.0]])
    Goc = np.array([0.0, 0.0, -1.0, 0.0])
    Coc = np.concatenate([Cc[0], Dc[0, 1:]])
    Doc = float(Dc[0, 0])
    return Aoc, Boc, Goc, Coc, Doc


def closed_loop_poles(eps: float, p=PIEZO):
    """Poles of the linearized plant (x1, ẋ1, x3) with the overall controller (8.49)."""
    A, B, *_ = augmented_plant(p)
    Ap, Bp = A[:3, :3], B[:3, 0]
    Aoc, Boc, Goc, Coc, Doc = _overall(eps, p)
    cx = np.array([1.0, 0.0, 0.0])
    Acl = np.block([[Ap + Doc * np.outer(Bp, cx), np.outer(Bp, Coc)],
                    [np.outer(Boc, cx), Aoc]])
    return np.linalg.eigvals(Acl)


def simulate_hysteretic(eps: float, r_fn, t_end: float, dt: float = 1e-6, p=PIEZO):
    """Closed loop of the nonlinear hysteretic plant (8.1)–(8.3) with the controller (8.49).

    The linear part (plant position/velocity + controller) is propagated exactly over each
    step with z and r held; z follows the rate-independent hysteresis (8.2) integrated in
    the increments of u.  Returns dict ``t``, ``x1`` (m), ``r`` (m), ``u`` (V), ``z``.
    """
    m, b, k, d = p["m"], p["b"], p["k"], p["d"]
    al, be, ga = p["alpha"], p["beta"], p["gamma"]
    Aoc, Boc, Goc, Coc, Doc = _overall(eps, p)
    # s = (x1, x2, v1, v2, x4, x5); u = Coc v + Doc x1
    M = np.zeros((6, 6))
    M[0, 1] = 1.0
    M[1, 0], M[1, 1] = -k / m + k / m * d * Doc, -b / m
    M[1, 2:] = k / m * d * Coc
    M[2:, 0] = Boc
    M[2:, 2:] = Aoc
    N = np.zeros(6)
    N[1] = -k / m                                      # z input
    G = np.concatenate([[0.0, 0.0], Goc])              # r input
    Z = np.zeros((8, 8))
    Z[:6, :6] = M
    Z[:6, 6], Z[:6, 7] = N, G
    Ex = sla.expm(Z * dt)
    Phi, Gz, Gr = Ex[:6, :6], Ex[:6, 6], Ex[:6, 7]
    n = int(round(t_end / dt)) + 1
    t = np.arange(n) * dt
    s = np.zeros(6)
    z = 0.0
    X1, U, R, ZZ = (np.empty(n) for _ in range(4))
    cu = np.concatenate([[Doc, 0.0], Coc])
    u = float(cu @ s)
    for i in range(n):
        r = float(r_fn(t[i]))
        X1[i], U[i], R[i], ZZ[i] = s[0], u, r, z
        s = Phi @ s + Gz * z + Gr * r
        u_new = float(cu @ s)
        du = u_new - u
        z += (al * d - be * np.sign(du) * z - ga * abs(z)) * du
        u = u_new
    return {"t": t, "x1": X1, "r": R, "u": U, "z": ZZ}
