"""Gawronski ch. 11–12: LQG-balanced and H∞-balanced controllers, reduction indices.

Published values (REFERENCES.md): Ex 11.13.1 with k4 = 0 (code B.10), Ex 12.13.1 ρ = 7.55
from the printed matrices, Ex 12.13.2 ρ = 125.1 with the corrected truss stiffness.  The
book prints 2–4 digits, so values are compared to half a unit of the last printed digit
(atol), and ρ to 5e-4 relative (ρ is printed to 3–4 digits).
"""

import numpy as np
import pytest
import scipy.linalg as sla

from flexgage.examples.gawronski_control import (BOOK_STATE_ORDER, simple_hinf_plant,
                                                 simple_lqg_plant, truss_hinf_plant)
from synthesis.errors import SynthesisError
from synthesis.textbook.gawronski_control import (solve_care_g, hinf_balance, hinf_central, hinf_reduced_closed_loop,
                                         hinf_riccati, hinf_rho_opt, lqg_balance, lqg_modal,
                                         lqg_reduced_closed_loop, lqg_reduction_index)
from synthesis.textbook.norms import hinfnorm

Q = np.diag([0.5, 0.5, 1, 1, 2.5, 2.5])


def test_care_against_scipy():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((5, 5))
    B = rng.standard_normal((5, 2))
    Qm = np.eye(5)
    X = solve_care_g(A, B @ B.T, Qm)
    assert np.allclose(X, sla.solve_continuous_are(A, B, Qm, np.eye(2)), rtol=1e-8, atol=1e-10)
    with pytest.raises(SynthesisError):
        solve_care_g(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))


def test_ex11131_lqg_values():
    A, B, C, poles = simple_lqg_plant()
    pp = poles[poles.imag > 0]
    pp = pp[np.argsort(pp.imag)]
    assert np.allclose(pp, [-0.0024 + 0.9851j, -0.0175 + 2.9197j, -0.0295 + 3.8084j], atol=6e-5)
    ri = lqg_reduction_index(A, B, C, Q, Q)
    assert np.allclose(ri["gamma"][::2], [64.60, 1.71, 0.063], atol=[5e-3, 5e-3, 5e-4])
    d = lqg_modal(A, B, C, Q, Q)
    # the modes are sorted by HSV as whole blocks: the order does not depend on round-off
    assert np.all(np.diff(ri["gamma"][::2]) < 0)
    assert np.allclose(ri["gamma"][::2], ri["gamma"][1::2], rtol=1e-9)
    # the printed S_c, S_e have mode 1's two states in the other order (BOOK_STATE_ORDER
    # only permutes within blocks); the order is a labelling, the values are compared
    book = list(BOOK_STATE_ORDER)
    assert sorted(book[0:2]) == [0, 1] and book[2:] == [2, 3, 4, 5]
    assert np.allclose(np.diag(d.Sc)[book], [1.83, 1.91, 4.45, 4.35, 20.01, 19.81], atol=0.06)
    assert np.allclose(np.diag(d.Se)[book], [1.12, 0.94, 3.75, 3.95, 20.56, 20.87], atol=0.006)
    # in modal2's own in-block order the pairs (s_c,ii, s_e,ii) are the same, swapped in mode 1
    assert np.diag(d.Sc)[0] > np.diag(d.Sc)[1] and np.diag(d.Se)[0] < np.diag(d.Se)[1]
    bal = lqg_balance(A, B, C, Q, Q)
    assert np.allclose(np.sort(bal["mu"]), [1.09, 1.60, 3.93, 4.17, 20.17, 20.37], atol=5e-3)
    # the balanced representation really has Sc = Se = diag(mu)
    d2 = lqg_modal(bal["A"], bal["B"], bal["C"], bal["Q"], bal["V"])
    assert np.allclose(d2.Sc, np.diag(bal["mu"]), atol=1e-8 * bal["mu"][0])
    assert np.allclose(d2.Se, np.diag(bal["mu"]), atol=1e-8 * bal["mu"][0])
    # approximate μ (11.67) and the reduction index Σ = MΓ
    assert np.allclose(np.sort(ri["mu"]), [1.34, 1.43, 4.09, 4.15, 20.31, 20.33], atol=6e-3)
    # the book multiplies the rounded μ (2 decimals) by Γ: 64.60 × 1.43 = 92.38 vs our
    # 64.603 × 1.4333 = 92.60, hence rtol 3e-3
    assert np.allclose(np.sort(ri["sigma"])[::-1], [92.38, 86.56, 7.10, 6.99, 1.28, 1.28],
                       rtol=3e-3, atol=0.01)
    # truncating the mode of smallest index (largest μ!) keeps the loop stable and close
    keep = np.sort(np.argsort(-ri["sigma"])[:4])
    assert set(keep) == {0, 1, 2, 3}
    clr = lqg_reduced_closed_loop(d, keep)
    assert np.all(np.linalg.eigvals(clr.A).real < 0)
    assert abs(hinfnorm(clr) / hinfnorm(d.closed_loop) - 1) < 0.01


def test_ex12131_rho_opt():
    A, B1, B2, C1, C2 = simple_hinf_plant()
    rho = hinf_rho_opt(A, B1, B2, C1, C2, rtol=1e-7)
    assert np.isclose(rho, 7.55, rtol=5e-4)
    assert not hinf_riccati(A, B1, B2, C1, C2, 0.995 * rho)[2]
    assert hinf_riccati(A, B1, B2, C1, C2, 1.005 * rho)[2]
    # independent check: the central controller at ρ > ρ_opt achieves ‖Twz‖∞ < ρ
    D12 = np.array([[0.0], [0.0], [1.0]])
    D21 = np.array([[0.0, 0.0, 1.0]])
    for r in (1.01 * rho, 2 * rho):
        K, CL = hinf_central(A, B1, B2, C1, C2, r, D12, D21)
        assert np.all(np.linalg.eigvals(CL.A).real < 0)
        assert hinfnorm(CL) < r
    # independent method: the LTI core's gamma iteration on the same generalized plant
    import control
    import synthesis

    P = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                   np.block([[np.zeros((3, 3)), D12], [D21, np.zeros((1, 1))]]))
    assert np.isclose(synthesis.hinfsyn(P, 1, 1, tol=1e-6)[2], rho, rtol=1e-5)


def test_ex12132_truss_rho_and_reduced_controller():
    A, B1, B2, C1, C2, D12, D21 = truss_hinf_plant()
    rho = hinf_rho_opt(A, B1, B2, C1, C2, rho_lo=60.0, rho_hi=250.0, rtol=1e-6)
    assert np.isclose(rho, 125.1, rtol=5e-4)
    bal = hinf_balance(A, B1, B2, C1, C2, 125.1 * 1.001)
    assert bal["mu"][0] < 125.1 * 1.001           # (12.22)
    K, CL, keep = hinf_reduced_closed_loop(A, B1, B2, C1, C2, 125.1 * 1.001, 10, D12, D21)
    assert K.nstates == 10
    assert np.all(np.linalg.eigvals(CL.A).real < 0)
    # Fig. 12.10 / Properties 12.1-12.2: H2 (ρ → ∞) ≤ H∞ singular values ≤ HSVs of (A, B1, C1)
    import control

    from synthesis.textbook.gramians import hsv

    m2 = hinf_balance(A, B1, B2, C1, C2, 1e9)["mu"]
    g11 = hsv(control.ss(A, B1, C1, np.zeros((3, 3))))
    assert np.all(m2 <= bal["mu"] * (1 + 1e-9))
    assert np.all(bal["mu"] <= g11 * (1 + 1e-9))
