"""Periodic state-space type: lifting, sampling operator, interconnections (Conway & Horowitz §2.1)."""

import control
import numpy as np
import pytest

from synthesis.errors import SynthesisError
from synthesis.periodic import (PeriodicSS, apply_output_sampling, periodic_feedback, periodic_lft,
                                periodic_series, sampling_operator)


def random_periodic(N, n, m, p, seed, scale=0.3):
    rng = np.random.default_rng(seed)
    return PeriodicSS([rng.normal(size=(n, n)) * scale for _ in range(N)],
                      [rng.normal(size=(n, m)) for _ in range(N)],
                      [rng.normal(size=(p, n)) for _ in range(N)],
                      [rng.normal(size=(p, m)) for _ in range(N)], 1e-4)


def simulate(H, w, x0):
    x, out = x0.copy(), []
    for k in range(w.shape[0]):
        kk = k % H.N
        out.append(H.C[kk] @ x + H.D[kk] @ w[k])
        x = H.A[kk] @ x + H.B[kk] @ w[k]
    return np.array(out), x


def test_lift_matches_time_domain_simulation():
    # The lifted LTI system must reproduce the periodic recursion exactly (to rounding).
    H = random_periodic(3, 4, 2, 3, 0)
    rng = np.random.default_rng(1)
    w = rng.normal(size=(12, 2))
    x0 = rng.normal(size=4)
    y, xN = simulate(H, w, x0)
    G = H.lift()
    assert G.dt == pytest.approx(3e-4)
    x = x0.copy()
    for j in range(4):
        wl = w[3 * j:3 * j + 3].reshape(-1)
        yl = G.C @ x + G.D @ wl
        np.testing.assert_allclose(yl, y[3 * j:3 * j + 3].reshape(-1), rtol=1e-12, atol=1e-12)
        x = G.A @ x + G.B @ wl
    np.testing.assert_allclose(x, xN, rtol=1e-12, atol=1e-12)
    # causality: the lifted D is block lower triangular
    assert np.all(G.D[:3, 2:] == 0)


def test_monodromy_and_stability():
    H = PeriodicSS([[[2.0]], [[0.3]]], [[[1.0]]] * 2, [[[1.0]]] * 2, [[[0.0]]] * 2)
    # each A_k alone says nothing; the product 0.6 decides
    assert H.spectral_radius() == pytest.approx(0.6)
    assert H.is_stable()


def test_sampling_operator_pes_half_rate():
    Om = sampling_operator([2, 1])
    assert len(Om) == 2
    np.testing.assert_array_equal(np.diag(Om[0]), [1, 1])
    np.testing.assert_array_equal(np.diag(Om[1]), [0, 1])
    assert len(sampling_operator([2, 3])) == 6
    with pytest.raises(SynthesisError):
        sampling_operator([0, 1])


def test_apply_output_sampling_zeroes_rows():
    G = control.ss([[0.5]], [[1.0]], [[1.0], [2.0]], [[0.1], [0.2]], 1.0)
    P = apply_output_sampling(PeriodicSS.from_lti(G), sampling_operator([2, 1]), [0, 1])
    assert P.N == 2
    assert np.all(P.C[1][0] == 0) and np.all(P.D[1][0] == 0)
    assert P.C[1][1, 0] == 2.0 and P.C[0][0, 0] == 1.0


def test_lft_with_constant_controller_matches_python_control():
    # N = 1: the periodic LFT must equal python-control's lower LFT (frequency response).
    rng = np.random.default_rng(3)
    n, nw, nz = 3, 2, 2
    A = rng.normal(size=(n, n)) * 0.3
    B = rng.normal(size=(n, nw + 1))
    C = rng.normal(size=(nz + 1, n))
    D = rng.normal(size=(nz + 1, nw + 1)) * 0.3
    D[-1, -1] = 0.0
    Pl = control.ss(A, B, C, D, 1.0)
    K = control.ss([[0.2]], [[1.0]], [[-0.4]], [[0.1]], 1.0)
    CL = periodic_lft(PeriodicSS.from_lti(Pl), K, 1, 1)
    ref = Pl.lft(K, 1, 1)
    for z in (np.exp(0.3j), np.exp(1.7j)):
        G1 = CL[0](z)
        G2 = ref(z)
        np.testing.assert_allclose(G1, G2, rtol=1e-10, atol=1e-12)


def test_series_and_feedback_against_python_control():
    G1 = control.ss([[0.5]], [[1.0]], [[2.0]], [[0.1]], 1.0)
    G2 = control.ss([[0.2, 0.1], [0.0, 0.3]], [[1.0], [0.5]], [[1.0, -1.0]], [[0.0]], 1.0)
    S = periodic_series(PeriodicSS.from_lti(G1), PeriodicSS.from_lti(G2))
    F = periodic_feedback(PeriodicSS.from_lti(G2), PeriodicSS.from_lti(G1))
    for z in (np.exp(0.4j), np.exp(2.0j)):
        np.testing.assert_allclose(S[0](z), (G2 * G1)(z), rtol=1e-10)
        np.testing.assert_allclose(F[0](z), control.feedback(G2, G1)(z), rtol=1e-10)


def test_from_lti_validates():
    G = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 1.0)
    with pytest.raises(SynthesisError, match="continuous"):
        PeriodicSS.from_lti([control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])])
    with pytest.raises(SynthesisError, match="sampling times"):
        PeriodicSS.from_lti([G, control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 2.0)])
    with pytest.raises(SynthesisError, match=r"B\[1\]"):
        PeriodicSS([[[0.5]], [[0.5]]], [[[1.0]], [[1.0, 2.0]]], [[[1.0]]] * 2, [[[0.0]]] * 2)
    with pytest.raises(SynthesisError, match="NaN"):
        PeriodicSS([[[np.nan]]], [[[1.0]]], [[[1.0]]], [[[0.0]]])


def test_periodic_lyapunov_when_the_doubling_overflows():
    """A strongly non-normal monodromy (a chain, λ = 0.9, coupling 1e5 between neighbours)
    driven at its head: its powers pass 1e308 before they decay, so the doubling overflows,
    while the solution is finite and known (only the head is excited: P = e_0 e_0ᵀ / (1 − 0.81)).
    The Schur route solves it."""
    from synthesis.periodic.system import _stein_doubling, periodic_lyapunov

    n = 60
    Phi = 0.9 * np.eye(n) + 1e5 * np.eye(n, k=1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    assert not np.all(np.isfinite(_stein_doubling(Phi, B @ B.T)))
    P = periodic_lyapunov([Phi], [B])[0]
    expect = np.zeros((n, n))
    expect[0, 0] = 1.0 / (1.0 - 0.81)
    assert np.allclose(P, expect, rtol=1e-12, atol=1e-12)
