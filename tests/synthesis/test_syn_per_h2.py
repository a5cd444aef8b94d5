"""Periodic H2: LMI synthesis (Lemma 2 + (11)–(13)) = periodic Riccati optimum; N = 1 = LTI H2."""

import control
import numpy as np
import pytest
import scipy.linalg as sla

from synthesis.errors import SynthesisError
from synthesis.periodic import (PeriodicSS, apply_output_sampling, l2seminorm_lifted, periodic_h2syn,
                                periodic_lft, sampling_operator)


def plant(seed, n=3, nw=3, ny=2, nu=1):
    """Random plant with z = [C1 x; u], y = C2 x + noise; D22 = 0."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n)) * 0.6
    B1 = rng.normal(size=(n, nw))
    B2 = rng.normal(size=(n, nu))
    C1 = np.vstack([rng.normal(size=(2, n)), np.zeros((nu, n))])
    D11 = np.zeros((2 + nu, nw))
    D12 = np.vstack([np.zeros((2, nu)), np.eye(nu)])
    C2 = rng.normal(size=(ny, n))
    D21 = np.hstack([np.zeros((ny, nw - ny)), np.eye(ny)])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[D11, D12], [D21, np.zeros((ny, nu))]])
    return control.ss(A, B, C, D, 1.0), (A, B1, B2, C1, C2, D11, D12, D21)


def lti_h2_scipy(mats):
    """Discrete LTI H2-optimal controller (current-estimator form) from scipy's DARE solver,
    written independently of synthesis.periodic; returns the closed-loop H2 norm."""
    A, B1, B2, C1, C2, D11, D12, D21 = mats
    X = sla.solve_discrete_are(A, B2, C1.T @ C1, D12.T @ D12, s=C1.T @ D12)
    Y = sla.solve_discrete_are(A.T, C2.T, B1 @ B1.T, D21 @ D21.T, s=B1 @ D21.T)
    R = B2.T @ X @ B2 + D12.T @ D12
    F = -np.linalg.solve(R, B2.T @ X @ A + D12.T @ C1)
    F0 = -np.linalg.solve(R, B2.T @ X @ B1 + D12.T @ D11)
    V = C2 @ Y @ C2.T + D21 @ D21.T
    L = (A @ Y @ C2.T + B1 @ D21.T) @ np.linalg.inv(V)
    DK = F @ Y @ C2.T @ np.linalg.inv(V) + F0 @ D21.T @ np.linalg.inv(V)
    CK = F - DK @ C2
    AK = A - L @ C2 + B2 @ CK
    BK = L + B2 @ DK
    Acl = np.block([[A + B2 @ DK @ C2, B2 @ CK], [BK @ C2, AK]])
    Bcl = np.vstack([B1 + B2 @ DK @ D21, BK @ D21])
    Ccl = np.hstack([C1 + D12 @ DK @ C2, D12 @ CK])
    Dcl = D11 + D12 @ DK @ D21
    Pc = sla.solve_discrete_lyapunov(Acl, Bcl @ Bcl.T)
    return float(np.sqrt(np.trace(Ccl @ Pc @ Ccl.T) + np.trace(Dcl @ Dcl.T)))


@pytest.mark.parametrize("seed", [1, 2])
def test_lmi_synthesis_equals_periodic_riccati_multirate(seed):
    G, _ = plant(seed)
    P = apply_output_sampling(PeriodicSS.from_lti(G), sampling_operator([2, 1]), slice(3, 5))
    K_r, CL_r, c_r = periodic_h2syn(P, 2, 1, method="riccati")
    # balance=False keeps the LMI path free of any Riccati input
    K_l, CL_l, c_l = periodic_h2syn(P, 2, 1, method="lmi", balance=False)
    # Clarabel tolerance 1e-7 on the squared cost + margin 1e-8 -> ~1e-5 relative on the norm
    assert c_l == pytest.approx(c_r, rel=1e-4)
    # the costs are closed-loop semi-norms: check them independently by lifting
    assert l2seminorm_lifted(CL_r) == pytest.approx(c_r, rel=1e-10)
    assert l2seminorm_lifted(CL_l) == pytest.approx(c_l, rel=1e-10)
    # the slow sampler is respected: the controller ignores the PES input at odd k
    assert np.allclose(K_r.B[1][:, 0], 0) and np.allclose(K_r.D[1][:, 0], 0)


def test_multirate_costs_more_than_single_rate():
    # losing every second sample of y1 cannot help
    G, _ = plant(4)
    P1 = PeriodicSS.from_lti(G, 2)
    P2 = apply_output_sampling(P1, sampling_operator([2, 1]), slice(3, 5))
    assert periodic_h2syn(P2, 2, 1)[2] >= periodic_h2syn(P1, 2, 1)[2] - 1e-12


@pytest.mark.parametrize("seed", [5, 6])
def test_period_one_reduces_to_lti_h2(seed):
    G, mats = plant(seed)
    ref = lti_h2_scipy(mats)
    _, _, c_r = periodic_h2syn(PeriodicSS.from_lti(G, 1), 2, 1, method="riccati")
    _, _, c_l = periodic_h2syn(PeriodicSS.from_lti(G, 1), 2, 1, method="lmi", balance=False)
    assert c_r == pytest.approx(ref, rel=1e-8)
    assert c_l == pytest.approx(ref, rel=1e-4)
    # a constant plant described with period 2 has the same optimum
    _, _, c_2 = periodic_h2syn(PeriodicSS.from_lti(G, 2), 2, 1)
    assert c_2 == pytest.approx(ref, rel=1e-8)


def test_against_synthesis_h2syn():
    import synthesis

    G, mats = plant(7)
    _, _, gam, _ = synthesis.h2syn(G, 2, 1)
    _, _, c = periodic_h2syn(PeriodicSS.from_lti(G, 1), 2, 1)
    # h2syn may restrict D_K = 0 (strictly proper); the periodic optimum allows D_K, so <=
    assert c <= float(gam) * (1 + 1e-6)


def test_bad_method_and_d22():
    G, _ = plant(1)
    P = PeriodicSS.from_lti(G)
    with pytest.raises(SynthesisError, match="method"):
        periodic_h2syn(P, 2, 1, method="magic")
    P.D[0][-1, -1] = 1.0
    with pytest.raises(SynthesisError, match="D22"):
        periodic_h2syn(P, 2, 1)


def test_lft_of_riccati_controller_is_stable():
    G, _ = plant(3)
    P = apply_output_sampling(PeriodicSS.from_lti(G), sampling_operator([2, 1]), slice(3, 5))
    K, CL, _ = periodic_h2syn(P, 2, 1)
    assert periodic_lft(P, K, 2, 1).spectral_radius() < 1
