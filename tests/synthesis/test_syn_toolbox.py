"""Generalized-plant toolbox: makeweight, augw/mixsyn, noise discretization, RRO harmonics and
the PES budget, on a plant given as a plain state space (no modal data).

References: the closed loop of augw equals [W1 S; W2 K S; W3 T] formed by python-control's
own interconnection functions (1e-9); mixsyn's gamma equals slycot's hinfsyn on the same
generalized plant (1e-3, both bisect to ~1e-4); the discretized noise filter has the
continuous filter's stationary covariance (an exact identity; 1e-9); harmonics rebuild the
runout (1e-12); the budget's harmonic part equals a long simulation's steady-state RMS (1e-6).
"""

import math

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla

from synthesis import hinfnorm
from synthesis.disturbances import (discretize_noise, first_order, harmonic_sigma, pes_budget, resonance,
                                    rro_harmonics)
from synthesis.weights import augw, makeweight, mixsyn


def _plant():
    # a VCM-like plant from a user's state space: a low spring mode (pivot stiffness, so no
    # imaginary-axis zero in the S/KS/T problem) and one resonance, continuous
    w = 2 * np.pi * 4e3
    G = ct.tf([1e3], [1, 20, 100]) * ct.tf([w * w], [1, 2 * 0.02 * w, w * w])
    return ct.ss(G)


def test_makeweight_gains():
    W = makeweight(100.0, (2 * np.pi * 500, 1.0), 0.5)
    assert abs(complex(np.squeeze(W(0.0)))) == pytest.approx(100.0, rel=1e-12)
    assert abs(complex(np.squeeze(W(1j * 2 * np.pi * 500)))) == pytest.approx(1.0, rel=1e-12)
    assert abs(complex(np.squeeze(W(1j * 1e12)))) == pytest.approx(0.5, rel=1e-6)
    Wd = makeweight(100.0, (2 * np.pi * 500, 1.0), 0.5, dt=1e-4, order=2)
    assert abs(complex(np.squeeze(Wd(np.exp(1j * 2 * np.pi * 500 * 1e-4))))) == pytest.approx(1.0, rel=1e-9)


def test_augw_closed_loop_is_the_mixed_sensitivity_stack():
    G = _plant()
    W1 = makeweight(1e3, (2 * np.pi * 200, 1.0), 0.3)
    W2 = 1e-3
    W3 = makeweight(0.2, (2 * np.pi * 2e3, 1.0), 50.0)
    P = augw(G, W1, W2, W3)
    K = ct.ss(ct.tf([5e1, 5e4], [1, 2e4]))  # a lead, u = K e
    from synthesis._lti import closed_loop

    CL = closed_loop(P, ct.ss(K.A, K.B, K.C, K.D, 0, inputs=["e[0]"], outputs=["u[0]"]), 1, 1)
    S = ct.feedback(ct.ss([], [], [], [[1.0]]), G * K)
    T = G * K * S
    ref = [W1 * S, W2 * K * S, W3 * T]
    for f in (10.0, 300.0, 4e3, 2e4):
        s = 2j * np.pi * f
        got = np.asarray(CL(s)).reshape(-1)
        exp = np.array([complex(np.squeeze(R(s))) for R in ref])
        assert np.allclose(got, exp, rtol=1e-9)


def test_mixsyn_matches_slycot_and_bounds_the_weighted_sensitivities():
    pytest.importorskip("slycot")
    G = _plant()
    W1 = makeweight(1e3, (2 * np.pi * 100, 1.0), 0.5)
    W2 = 1e-2
    W3 = makeweight(0.1, (2 * np.pi * 3e3, 1.0), 20.0)
    K, CL, gam, info = mixsyn(G, W1, W2, W3)
    _, _, g_ref, _ = ct.hinfsyn(augw(G, W1, W2, W3), 1, 1)
    assert gam == pytest.approx(g_ref, rel=1e-3)
    assert hinfnorm(CL)[0] <= gam * (1 + 1e-9)
    S = ct.feedback(ct.ss([], [], [], [[1.0]]), G * K)
    for f in (1.0, 10.0, 50.0):
        assert abs(complex(np.squeeze((W1 * S)(2j * np.pi * f)))) <= gam * (1 + 1e-6)


def test_discretize_noise_keeps_the_stationary_covariance():
    G = ct.append(resonance(2e3, 0.05, rms=1e-9), first_order(300.0, 2e-9))
    dt = 2e-5
    Gd = discretize_noise(G, dt, intensity=np.diag([1.0, 4.0]))
    A, B = np.asarray(G.A), np.asarray(G.B)
    Pc = sla.solve_continuous_lyapunov(A, -B @ np.diag([1.0, 4.0]) @ B.T)
    Pd = sla.solve_discrete_lyapunov(np.asarray(Gd.A), np.asarray(Gd.B) @ np.asarray(Gd.B).T)
    assert np.allclose(Pd, Pc, rtol=1e-9, atol=1e-9 * np.abs(Pc).max())
    # and the RMS requested of the shaping filters
    assert math.sqrt(Pc[0, 0]) == pytest.approx(1e-9, rel=1e-12)
    assert math.sqrt(Pc[2, 2]) == pytest.approx(2 * 2e-9, rel=1e-12)  # intensity 4 -> twice the RMS


def test_rro_harmonics_rebuild_the_runout_and_its_closed_loop_rms():
    rng = np.random.default_rng(2)
    K, rev = 60, 120.0
    rro = rng.standard_normal(K)
    f, a, ph = rro_harmonics(rro, rev)
    t = np.arange(K) / (K * rev)
    rebuilt = rro.mean() + sum(ak * np.cos(2 * np.pi * fk * t + pk) for fk, ak, pk in zip(f, a, ph))
    X = np.fft.rfft(rro - rro.mean())
    nyq = (X[-1].real / K) * np.cos(np.pi * np.arange(K)) if K % 2 == 0 else 0.0
    assert np.allclose(rebuilt + nyq, rro, atol=1e-12)
    # steady-state RMS of a filtered periodic signal: sum over harmonics vs simulation
    H = ct.c2d(ct.ss(ct.tf([2 * np.pi * 500], [1, 2 * np.pi * 500])), 1 / (K * rev))
    sig = harmonic_sigma(H, f, a)
    y = ct.forced_response(H, U=np.tile(rro - rro.mean() - nyq, 200)).outputs
    assert np.std(y[-K:]) == pytest.approx(sig, rel=1e-6)


def test_pes_budget_adds_the_channels():
    G = _plant()
    P = augw(G, 1.0, 1e-2, None)
    K, CL, _, _ = mixsyn(G, makeweight(1e2, (2 * np.pi * 100, 1.0), 0.5), 1e-2)
    from synthesis._lti import closed_loop

    # a closed loop with a white "disturbance" input and a periodic one on the same output
    Pd = ct.ss(P.A, np.hstack([np.asarray(P.B)[:, :1], np.asarray(P.B)]), P.C,
               np.hstack([np.asarray(P.D)[:, :1], np.asarray(P.D)]), inputs=["dw", "w[0]", "u[0]"], outputs=list(P.output_labels))
    CLd = closed_loop(Pd, ct.ss(K.A, K.B, K.C, K.D, inputs=["e[0]"], outputs=["u[0]"]), 1, 1)
    CLd = ct.ss(CLd.A, CLd.B, CLd.C, CLd.D, inputs=["dw", "rro"], outputs=list(CLd.output_labels))
    out = CLd.output_labels[0]
    b = pes_budget(CLd[[0], [0]].__class__(CLd.A, CLd.B, CLd.C, 0 * np.asarray(CLd.D), inputs=["dw", "rro"],
                   outputs=list(CLd.output_labels)), out, stochastic={"white": "dw"},
                   harmonics={"rro": ("rro", [50.0, 100.0], [1.0, 0.5])})
    assert b["total_sigma"] == pytest.approx(math.hypot(*b["sigma"].values()), rel=1e-12)
    assert b["3sigma"] == pytest.approx(3 * b["total_sigma"], rel=1e-12)
