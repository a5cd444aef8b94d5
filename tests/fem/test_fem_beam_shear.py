"""Shear-flexible (Timoshenko) beams and the lumped polar inertia of ``fem.beam``, against
closed forms: a cantilever's tip deflection (exact for one element), a simply supported beam's
frequencies with shear and without rotary inertia, a clamped shaft's torsion."""

import numpy as np
import pytest
import scipy.linalg as sla

from fem.beam import beam_matrices

E, nu, rho = 2.0e11, 0.3, 7800.0
G = E / (2 * (1 + nu))
b, h = 0.02, 0.05  # rectangle: Iz bends in x-y with h along y
A, Iz, Iy = b * h, b * h**3 / 12, h * b**3 / 12
J = 0.229 * h * b**3  # any torsion constant
kappa = 5 / 6


def _chain(n, L, **kw):
    """Global K, M of n equal elements along x (node i at x = i L / n)."""
    x = np.linspace(0, L, n + 1)
    Xa = np.c_[x[:-1], np.zeros(n), np.zeros(n)]
    Xb = np.c_[x[1:], np.zeros(n), np.zeros(n)]
    one = np.ones(n)
    Ke, Me = beam_matrices(Xa, Xb, (0, 1.0, 0), E * one, G * one, rho * one, A * one, Iy * one,
                           Iz * one, J * one, **kw)
    N = 6 * (n + 1)
    K, M = np.zeros((N, N)), np.zeros((N, N))
    for e in range(n):
        s = slice(6 * e, 6 * e + 12)
        K[s, s] += Ke[e]
        M[s, s] += Me[e]
    return K, M


def test_one_element_cantilever_tip_deflection_is_exact_with_shear():
    L, P = 0.3, 1.0
    K, _ = _chain(1, L, shear_y=np.array([kappa * A]), shear_z=np.array([kappa * A]))
    free = np.arange(6, 12)
    f = np.zeros(6)
    f[1] = P  # transverse y at the tip: bending with Iz
    u = np.linalg.solve(K[np.ix_(free, free)], f)
    exact = P * L**3 / (3 * E * Iz) + P * L / (kappa * G * A)
    assert u[1] == pytest.approx(exact, rel=1e-12)
    K0, _ = _chain(1, L)  # without shear areas: Euler-Bernoulli
    u0 = np.linalg.solve(K0[np.ix_(free, free)], f)
    assert u0[1] == pytest.approx(P * L**3 / (3 * E * Iz), rel=1e-12)


def test_simply_supported_timoshenko_frequencies_without_rotary_inertia():
    """omega_n^2 = (E I k^4 / rho A) / (1 + E I k^2 / (kappa G A)), k = n pi / L (shear, no rotary
    inertia); a stubby beam L/h = 6, where shear lowers mode 3 by ~ 17 %. 40 elements: 0.09 %
    on mode 3 (consistent mass: from above)."""
    L, n = 0.3, 40
    K, M = _chain(n, L, shear_y=kappa * A * np.ones(n), shear_z=kappa * A * np.ones(n))
    # x-y plane only: keep v (1) and theta_z (5); pin v at both ends
    keep = np.array([6 * i + d for i in range(n + 1) for d in (1, 5)])
    keep = keep[~np.isin(keep, [1, 6 * n + 1])]
    w2 = sla.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True, subset_by_index=[0, 2])
    k = np.arange(1, 4) * np.pi / L
    exact = (E * Iz * k**4 / (rho * A)) / (1 + E * Iz * k**2 / (kappa * G * A))
    np.testing.assert_allclose(np.sqrt(w2), np.sqrt(exact), rtol=1.5e-3)
    assert np.all(np.sqrt(w2) >= np.sqrt(exact))
    eb = np.sqrt(E * Iz * k**4 / (rho * A))
    assert np.sqrt(exact[2]) / eb[2] < 0.85  # the test has teeth: shear matters here


def test_lumped_polar_inertia_gives_the_shaft_torsion():
    """Clamped-free shaft, lumped mass with the polar inertia rho (Iy + Iz) L / 2 per end:
    f1 -> (1 / 4L) sqrt(G J / (rho Ip)); without it there is no torsional inertia."""
    L, n = 1.0, 200
    K, M = _chain(n, L, lumped=True, lumped_polar=np.ones(n, bool))
    keep = np.array([6 * i + 3 for i in range(1, n + 1)])
    w2 = sla.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True, subset_by_index=[0, 0])
    exact = np.sqrt(G * J / (rho * (Iy + Iz))) / (4 * L)
    assert np.sqrt(w2[0]) / (2 * np.pi) == pytest.approx(exact, rel=1e-4)
    _, M0 = _chain(n, L, lumped=True)
    assert not M0[np.ix_(keep, keep)].any()
