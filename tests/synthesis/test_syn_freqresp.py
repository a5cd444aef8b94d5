"""synthesis.freqresp: frequency responses by one Schur form per system, against per-point
LU solves and analytic responses; harmonic_sigma's LU confirmation."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import synthesis.disturbances as dist
from synthesis.freqresp import Response, freqresp


def _lu(A, B, C, D, s):
    return np.array([C @ np.linalg.solve(x * np.eye(A.shape[0]) - A, B) + D for x in s])


def test_second_order_analytic_continuous():
    # G = w^2 / (s^2 + 2 zeta w s + w^2): |G(jw)| = 1 / (2 zeta) at the resonance
    w0, z = 2 * np.pi * 2500.0, 0.02
    G = ct.ss(ct.tf([w0**2], [1.0, 2 * z * w0, w0**2]))
    w = np.array([1e-3, w0, 1e3 * w0])
    H = freqresp(G, np.concatenate([w, np.full(10, w0)]))[:, 0, 0]  # >= FEW_POINTS: Schur
    assert abs(H[0]) == pytest.approx(1.0, rel=1e-12)
    assert abs(H[1]) == pytest.approx(1 / (2 * z), rel=1e-12)
    assert abs(H[2]) == pytest.approx(1e-6, rel=1e-5)
    assert np.angle(H[1]) == pytest.approx(-np.pi / 2, abs=1e-12)


def test_graded_defective_mimo_discrete_against_lu():
    """A Jordan block and a lightly damped pair in coordinates scaled 1e-6 ... 1e6 (SI plants
    with nm-level states), discrete, two inputs and three outputs, 1500 points (several
    chunks): equal to per-point LU solves of the unscaled system to 1e-11."""
    rng = np.random.default_rng(4)
    J = np.array([[0.99, 1.0, 0.0], [0.0, 0.99, 1.0], [0.0, 0.0, 0.99]])
    th = 2 * np.pi * 0.05
    R = 0.995 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    A = np.zeros((5, 5))
    A[:3, :3], A[3:, 3:] = J, R
    A[0, 4] = 0.3
    B, C, D = rng.standard_normal((5, 2)), rng.standard_normal((3, 5)), rng.standard_normal((3, 2))
    t = np.array([1e-6, 1e-3, 1.0, 1e3, 1e6])
    As, Bs, Cs = A * (1 / t)[:, None] * t[None, :], B / t[:, None], C * t[None, :]
    dt = 1e-4
    w = 2 * np.pi * np.logspace(-1, np.log10(0.4999 / dt), 1500)
    ref = _lu(A, B, C, D, np.exp(1j * w * dt))
    got = Response(As, Bs, Cs, D, dt).at(w)
    assert got.shape == (1500, 3, 2)
    np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())
    # a few points go by LU on the system as given
    np.testing.assert_allclose(Response(As, Bs, Cs, D, dt).at(w[:3]), ref[:3], rtol=1e-9)


def test_static_and_empty():
    r = Response(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[1.0, 2.0]])
    assert r.at(np.ones(20)).shape == (20, 1, 2) and np.all(r.at(np.ones(20)) == [[1.0, 2.0]])
    assert Response([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).at(np.zeros(0)).shape == (0, 1, 1)
    integrator = Response([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(np.linalg.LinAlgError):  # on the pole, like a singular LU solve
        integrator.at(np.zeros(10))
    with pytest.raises(np.linalg.LinAlgError):
        integrator.at(np.zeros(2))


def test_harmonic_sigma_falls_back_to_lu_when_the_check_fails(monkeypatch):
    """harmonic_sigma confirms its largest harmonics by LU; a Schur evaluation that is off
    (simulated: 1 % error) is caught and every harmonic recomputed by LU."""
    H = ct.c2d(ct.ss(ct.tf([2 * np.pi * 500], [1, 2 * np.pi * 500])), 1 / 7200.0)
    f, a = 120.0 * np.arange(1, 30), np.linspace(1.0, 0.1, 29)
    g = np.array([H(np.exp(2j * np.pi * x / 7200.0)) for x in f]).reshape(-1)
    want = np.sqrt(np.sum(np.abs(g) ** 2 * a**2) / 2)
    assert dist.harmonic_sigma(H, f, a) == pytest.approx(want, rel=1e-12)
    real = Response.at_points
    monkeypatch.setattr(Response, "at_points", lambda self, s: 1.01 * real(self, s))
    assert dist.harmonic_sigma(H, f, a) == pytest.approx(want, rel=1e-12)
