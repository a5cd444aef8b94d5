"""Units never matter: the same servo problem in SI (m) and in nm gives the same controller
(up to the unit conversion) from every synthesis route, and the same analysis figures.

The nm plant is the SI plant with every performance output and every measurement in nm
(rows scaled by 1e9; the effort weights then read in nm/V, so the design problem is the
same). Then ``K_nm = K_SI / 1e9`` and the closed-loop norms scale by 1e9. Tolerances:
1e-6 relative on controller frequency responses and 1e-7 on norms for the H2 routes (Riccati
accuracy; 1e9 is not a power of two, so the two problems round differently); 2e-3 on γ for
H∞: near γ_opt this plant's central controller falls short of its level by up to 0.3 %
(``I - YX/γ²`` ill conditioned) and the two unit systems land on different relaxation steps
(measured 1.2e-3 at 25 kHz, 2.5e-4 in continuous time); both stay above the other's
infeasible lower bracket. 2e-2 on the H∞ controllers' responses (different near-optimal
central controllers), 2e-3 for the LMI routes (solver accuracy, 1e-3 conditioning back-off).
"""

import numpy as np
import pytest

from synthesis import Microactuator, VCM, discretize, h2syn, hdd_plant, hinfnorm, hinfsyn, pes_sigma
from synthesis.periodic import PeriodicSS, periodic_h2syn

NM = 1e9


def _plants(rate_hz):
    P, info = hdd_plant(None, [], VCM(), Microactuator())
    if rate_hz:
        P, info = discretize(P, info, rate_hz)
    rows = np.full(P.noutputs, NM)
    Pn = P.__class__(P.A, P.B, rows[:, None] * P.C, rows[:, None] * P.D, P.dt,
                     inputs=P.input_labels, outputs=P.output_labels)
    return P, Pn, info


def _freqs(P):
    f = np.array([10.0, 300.0, 3e3])
    return f if not P.dt else f[f < 0.5 / P.dt]


def _same_controller(K_si, K_nm, f, rtol):
    for fk in f:
        s = 2j * np.pi * fk
        z = np.exp(s * K_si.dt) if K_si.dt else s
        a = np.asarray(K_si(z))
        b = np.asarray(K_nm(z)) * NM
        assert np.allclose(a, b, rtol=rtol, atol=rtol * np.abs(a).max()), (fk, a, b)


@pytest.mark.parametrize("rate", [0.0, 25e3])
def test_h2_and_hinf_si_equals_nm(rate):
    P, Pn, info = _plants(rate)
    r_si, r_nm = h2syn(P, info.nmeas, info.ncon), h2syn(Pn, info.nmeas, info.ncon)
    assert r_nm.gamma == pytest.approx(NM * r_si.gamma, rel=1e-7)
    _same_controller(r_si.K, r_nm.K, _freqs(P), 1e-6)
    assert pes_sigma(r_nm.CL)[0] == pytest.approx(NM * pes_sigma(r_si.CL)[0], rel=1e-7)
    h_si, h_nm = hinfsyn(P, info.nmeas, info.ncon), hinfsyn(Pn, info.nmeas, info.ncon)
    assert h_nm.gamma == pytest.approx(NM * h_si.gamma, rel=2e-3)
    assert hinfnorm(h_nm.CL)[0] == pytest.approx(NM * hinfnorm(h_si.CL)[0], rel=2e-3)
    assert max(h_si.info.gamma_lower, h_nm.info.gamma_lower / NM) <= min(h_si.gamma, h_nm.gamma / NM)
    _same_controller(h_si.K, h_nm.K, _freqs(P), 2e-2)


@pytest.mark.parametrize("N", [1, 2])
def test_periodic_h2syn_si_plant(N):
    """The reported failure: periodic_h2syn refused the SI plant even at period 1, where
    h2syn solves it. Now both unit systems work and agree with h2syn at N = 1."""
    P, Pn, info = _plants(25e3)
    K, CL, c = periodic_h2syn(PeriodicSS.from_lti(P, N), info.nmeas, info.ncon)
    Kn, CLn, cn = periodic_h2syn(PeriodicSS.from_lti(Pn, N), info.nmeas, info.ncon)
    assert cn == pytest.approx(NM * c, rel=1e-7)
    for k in range(N):
        assert np.allclose(K.D[k], NM * Kn.D[k], rtol=1e-6)
    if N == 1:
        # the periodic optimum may use D_K (h2syn's discrete controller does too): equal
        assert c == pytest.approx(h2syn(P, info.nmeas, info.ncon).gamma, rel=1e-7)


def test_lmi_routes_si_equals_nm():
    """The LMI routes on a small plant with position outputs in m vs nm (the LMI routes do not
    yet reach the Riccati optimum on the rigid-body HDD plant; see docs/synthesis.md)."""
    import control as ct

    rng = np.random.default_rng(4)
    n = 4
    A = rng.standard_normal((n, n)) - 2.0 * np.eye(n)
    B = rng.standard_normal((n, 3))
    C = 1e-9 * rng.standard_normal((3, n))  # positions in m
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1e-9], [0.0, 1e-9, 0.0]])
    Q = ct.ss(A, B, C, D)
    Qn = ct.ss(A, B, NM * C, NM * D)
    for fn in (h2syn, hinfsyn):
        a = fn(Q, 1, 1, method="lmi")
        b = fn(Qn, 1, 1, method="lmi")
        assert b.gamma == pytest.approx(NM * a.gamma, rel=2e-3)
        assert a.gamma == pytest.approx(fn(Q, 1, 1).gamma, rel=2e-3)


def _plant_with_weak_gage(weak):
    """A VCM double integrator with one lightly damped mode (SI: m, A; 40 kHz): PES and a
    second measurement ``weak`` times the mode's displacement, each with its own noise."""
    import control as ct

    w, z = 2 * np.pi * 5e3, 0.01
    Ac = np.array([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, -w**2, -2 * z * w]])
    Bu = np.array([[0], [30.0], [0], [3e5]])
    sysd = ct.c2d(ct.ss(Ac, Bu, np.eye(4), 0), 2.5e-5)
    A, Bu = sysd.A, sysd.B
    Cpes = np.array([[1.0, 0, 1e-3, 0]])
    C2 = np.vstack([Cpes, weak * np.array([[0, 0, 1.0, 0]])])
    B1 = np.hstack([Bu * 0.05, np.zeros((4, 2))])  # w = [input disturbance, PES noise, gage noise]
    C1 = np.vstack([Cpes, np.zeros((1, 4))])  # z = [PES, effort]
    D = np.block([[np.zeros((2, 3)), np.array([[0], [1e-6]])],
                  [np.array([[0, 2e-9, 0], [0, 0, 1e-6]]), np.zeros((2, 1))]])
    return ct.ss(A, np.hstack([B1, Bu]), np.vstack([C1, C2]), D, 2.5e-5)


@pytest.mark.parametrize("weak", [1e-9, 1e-14, 1e-16])
def test_h2syn_measurement_that_sees_almost_nothing(weak):
    """A measurement that sees (almost) nothing is worth (almost) nothing: h2syn gives the
    H2 norm of the loop without it. The per-channel scaling gives such a channel a noise
    covariance ~1e16 times the PES's; a pseudo-inverse cut relative to the largest singular
    value dropped the PES channel from the Hamiltonian balancing and the filter Riccati
    equation failed its residual check (the default run's poor-gage loop did this: failed at
    1e-14 and 1e-16 before the fix). Tolerance 1e-9: the norms agree to Riccati accuracy."""
    g0 = h2syn(_plant_with_weak_gage(0.0), 2, 1).gamma
    g = h2syn(_plant_with_weak_gage(weak), 2, 1).gamma
    assert g <= g0 * (1 + 1e-12) and g == pytest.approx(g0, rel=1e-9)
