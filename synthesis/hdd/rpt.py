"""Robust and perfect tracking (RPT): the reduced-order measurement-feedback construction
(Chen et al. §4.5.1 iii, Steps 4.5.C.R.1–4) as used for the VCM in ch. 6–7.

For a plant whose first k states x1 are measured directly (y = x1) and the rest x2 are
estimated, with a state feedback u = F1 x1 + F2 x2 and the reduced-order observer gain
K_R1 (the eigenvalues of A22 + K_R1 A12 stable, (4.198)):

    G_R   = A21 + K_R1 A11 − (A22 + K_R1 A12) K_R1                     (4.199)
    A_cmp = A22 + B2 F2 + K_R1 A12 + K_R1 B1 F2                         (4.200)
    B_cmp = G_R + (B2 + K_R1 B1)(F1 − F2 K_R1)
    C_cmp = F2,  D_cmp = F1 − F2 K_R1

giving v̇ = A_cmp v + B_cmp y, u = C_cmp v + D_cmp y (4.201).  For the VCM double
integrator the auxiliary system (6.9) has x = (r, y, ẏ), measured (r, y); with the
state-feedback poles (−ζ ± j√(1−ζ²))ωn/ε and the observer pole p_o/ε the construction
gives a first-order controller of the form (6.11)–(6.12): A_RC ∝ 1/ε, B_RC ∝ 1/ε²,
C_RC ∝ 1/ε, D_RC ∝ 1/ε².

>>> k = rpt_vcm(6.4013e7, wn=2230.204, zeta=0.750103, observer_pole=-4000.03)
>>> round(float(k.A[0, 0]), 1)
-7345.8
"""

from __future__ import annotations

import numpy as np
import control

from ..errors import SynthesisError

__all__ = ["reduced_order_controller", "rpt_vcm", "rpt_vcm_parameters"]


def reduced_order_controller(A, B, F, KR1, k: int):
    """Reduced-order measurement feedback (4.199)–(4.201) for y = x[:k].

    Parameters
    ----------
    A (n, n), B (n, m); F (m, n) state feedback; KR1 (n−k, k) observer gain; k measured
    states.  Returns (A_cmp, B_cmp, C_cmp, D_cmp).
    """
    A, B, F = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, F))
    n = A.shape[0]
    KR1 = np.asarray(KR1, float).reshape(n - k, k)
    A11, A12, A21, A22 = A[:k, :k], A[:k, k:], A[k:, :k], A[k:, k:]
    B1, B2 = B[:k], B[k:]
    F1, F2 = F[:, :k], F[:, k:]
    AR = A22 + KR1 @ A12
    if np.any(np.linalg.eigvals(AR).real >= 0):
        raise SynthesisError("reduced_order_controller: observer A22 + K_R1 A12 is not stable")
    GR = A21 + KR1 @ A11 - AR @ KR1
    Acmp = A22 + B2 @ F2 + KR1 @ A12 + KR1 @ B1 @ F2
    Dcmp = F1 - F2 @ KR1
    Bcmp = GR + (B2 + KR1 @ B1) @ Dcmp
    return Acmp, Bcmp, F2, Dcmp


def rpt_vcm(b: float, wn: float, zeta: float, observer_pole: float, eps: float = 1.0
            ) -> control.StateSpace:
    """RPT controller (6.11) for the VCM double integrator ÿ = b u tracking a step r.

    Auxiliary system (6.9), x = (r, y, v); the state feedback places the tracking-error
    dynamics at s² + 2ζωn s/ε + ωn²/ε² (H0 = −F_y makes e = y − r the regulated variable)
    and the reduced-order observer of v has its pole at ``observer_pole``/ε.

    Returns the controller as ``control.StateSpace`` with inputs (r, y), output u.
    """
    if eps <= 0 or wn <= 0 or zeta <= 0 or observer_pole >= 0:
        raise SynthesisError("rpt_vcm needs eps, wn, zeta > 0 and a stable observer pole")
    A = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    B = np.array([[0.0], [0.0], [b]])
    Fy = -(wn / eps) ** 2 / b
    Fv = -2 * zeta * wn / eps / b
    F = np.array([[-Fy, Fy, Fv]])
    KR1 = np.array([[0.0, observer_pole / eps]])
    Ac, Bc, Cc, Dc = reduced_order_controller(A, B, F, KR1, 2)
    return control.ss(Ac, Bc, Cc, Dc)


def rpt_vcm_parameters(A_RC: float, C_RC: float, D_r: float, b: float):
    """Design parameters (ωn, ζ, observer pole) of a first-order RPT VCM controller from
    three of its printed coefficients at ε = 1: D_r = ωn²/b, C_RC = −2ζωn/b,
    A_RC = b C_RC + p_o.  The remaining coefficients (B_RC and D_y) are then predictions."""
    wn = np.sqrt(D_r * b)
    zeta = -C_RC * b / (2 * wn)
    po = A_RC - b * C_RC
    return {"wn": float(wn), "zeta": float(zeta), "observer_pole": float(po)}
