"""Multi-rate loop evaluation (synthesis.multirate) and the IEEJ benchmark rebuilt from its
parameters (synthesis.hdd.ieej).

References: a step-by-step simulation written here after the benchmark's MATLAB loop
(independent of the periodic assembly), the Lyapunov equation of the lifted system (SciPy),
and the benchmark's published 3σ range of the provided controller, 12.8-14.6 % of the track
pitch over the nine cases. Tolerances: 1e-9 relative between the two simulations (same
arithmetic up to ordering); 1e-8 for the variances (Stein doubling vs SciPy); 1 % on the
published extremes (the benchmark states the range to three digits; its controllers are
known here to four).
"""

import math

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla

from synthesis.hdd import ieej
from synthesis.hdd import ieej_data as data
from synthesis.multirate import MultirateLoop, lifted_loop, loop_rms, periodic_response, simulate, zoh


def _small_loop(disturb=True):
    """A two-actuator loop at 20 kHz / fast grid of 4 with a filter at T/2."""
    T = 5e-5
    w1, w2 = 2 * np.pi * 100.0, 2 * np.pi * 3e3
    G = ct.ss([[0, 1, 0, 0], [-w1**2, -w1, 0, 0], [0, 0, 0, 1], [0, 0, -w2**2, -2 * 0.05 * w2]],
              [[0, 0, 0], [1e3, 0, 1e3], [0, 0, 0], [0, w2**2, 0]], [[1.0, 0, 1.0, 0]], [[0, 0, 0]])
    K = ct.ss([[0.9, 0.05], [0.0, 0.7]], [[1.0], [0.5]], [[2.0, -0.3], [0.03, -0.02]], [[4.0], [0.04]], T)
    F = [ct.ss([[0.3]], [[1.0]], [[0.5]], [[0.6]], T / 2), None]
    dt = T / 4
    din = [(0, ct.ss([[0.95]], [[0.1]], [[1.0]], [[0.0]], dt))] if disturb else []
    dout = [(None, ct.ss([[0.5, -0.3], [1.0, 0.0]], [[1e-3], [0.0]], [[1.0, 0.2]], [[0.0]], dt))] if disturb else []
    return MultirateLoop(G, K, F, 4, 2, din, dout)


def _brute(loop, r, w):
    """Step-by-step simulation in the benchmark's order of operations (Function_simulation.m)."""
    N, M = loop.N, loop.M
    Ap, Bp, Cp, _ = zoh(loop.plant, loop.dt)
    Ak, Bk, Ck, Dk = (np.asarray(X, float) for X in (loop.controller.A, loop.controller.B, loop.controller.C, loop.controller.D))
    fil = [None if F is None else tuple(np.asarray(X, float) for X in (F.A, F.B, F.C, F.D)) for F in loop.filters]
    gi = [(q, tuple(np.asarray(X, float) for X in (G.A, G.B, G.C, G.D))) for q, G in loop.dist_in]
    go = [tuple(np.asarray(X, float) for X in (G.A, G.B, G.C, G.D)) for _, G in loop.dist_out]
    xp, xk = np.zeros(Ap.shape[0]), np.zeros(Ak.shape[0])
    xf = [np.zeros(f[0].shape[0]) if f else None for f in fil]
    xgi = [np.zeros(g[0].shape[0]) for _, g in gi]
    xgo = [np.zeros(g[0].shape[0]) for g in go]
    ud = np.zeros(loop.p)
    uc = np.zeros(loop.p)
    y = np.zeros(len(r) * N)
    for n in range(len(r) * N):
        col = 0
        din = np.zeros(loop.plant.ninputs - loop.p)
        for j, (q, (A, B, C, D)) in enumerate(gi):
            din[q] += (C @ xgi[j])[0]
        dout = sum((C @ xgo[j])[0] for j, (A, B, C, D) in enumerate(go))
        yc = (Cp @ xp)[0] + dout
        y[n] = yc
        if n % N == 0:
            e = r[n // N] - yc
            ud = (Ck @ xk + Dk[:, 0] * e)
            xk = Ak @ xk + Bk[:, 0] * e
        if n % (N // M) == 0:
            for i, f in enumerate(fil):
                if f is None:
                    uc[i] = ud[i]
                else:
                    A, B, C, D = f
                    uc[i] = (C @ xf[i])[0] + D[0, 0] * ud[i]
                    xf[i] = A @ xf[i] + B[:, 0] * ud[i]
        xp = Ap @ xp + Bp @ np.concatenate([uc, din])
        for j, (q, (A, B, C, D)) in enumerate(gi):
            xgi[j] = A @ xgi[j] + B[:, 0] * w[n, col]
            col += 1
        for j, (A, B, C, D) in enumerate(go):
            xgo[j] = A @ xgo[j] + B[:, 0] * w[n, col]
            col += 1
    return y


def test_periodic_assembly_equals_step_by_step_simulation():
    loop = _small_loop()
    rng = np.random.default_rng(0)
    K = 300
    r = 1e-3 * rng.standard_normal(K)
    w = rng.standard_normal((K * loop.N, 2))
    y = simulate(loop, r, w)["y"]
    yb = _brute(loop, r, w)
    assert np.allclose(y, yb, rtol=1e-9, atol=1e-9 * np.abs(yb).max())


def test_loop_rms_equals_lifted_lyapunov():
    loop = _small_loop()
    H = loop.periodic()
    L = H.lift()
    Phi, G, Psi, Xi = (np.asarray(M, float) for M in (L.A, L.B, L.C, L.D))
    keep = np.ones(G.shape[1], bool)
    keep[0::H.ninputs] = False  # drop the reference input
    Px = sla.solve_discrete_lyapunov(Phi, G[:, keep] @ G[:, keep].T)
    cov = Psi @ Px @ Psi.T + Xi[:, keep] @ Xi[:, keep].T
    var_y = np.mean(np.diag(cov)[0::H.noutputs])
    assert loop_rms(loop)["y"] == pytest.approx(math.sqrt(var_y), rel=1e-8)


def test_periodic_response_is_the_steady_state_of_a_long_simulation():
    loop = _small_loop(disturb=False)
    r = 1e-3 * np.sin(2 * np.pi * np.arange(40) / 40) + 5e-4 * np.cos(6 * np.pi * np.arange(40) / 40)
    y_ss = periodic_response(loop, r)
    rev = 400
    y = simulate(loop, np.tile(r, rev), np.zeros((40 * rev * loop.N, 0)))["y"]
    assert np.allclose(y[-40 * loop.N:], y_ss, rtol=1e-6, atol=1e-9 * np.abs(y_ss).max())


def test_lifted_loop_gives_the_sampled_closed_loop():
    """S = 1/(1 + L) from the lifted open loop equals the closed loop r -> e at the sampling
    instants of the periodic system."""
    loop = _small_loop(disturb=False)
    Lz = lifted_loop(loop)
    S = ct.feedback(ct.ss([], [], [], [[1.0]], loop.T), Lz)
    H = loop.periodic()
    from synthesis.periodic.system import PeriodicSS

    Hr = PeriodicSS(H.A, [b[:, :1] for b in H.B], [c[1:2] for c in H.C], [d[1:2, :1] for d in H.D], H.dt).lift()
    Se = ct.ss(Hr.A, np.asarray(Hr.B)[:, :1], np.asarray(Hr.C)[:1], np.asarray(Hr.D)[:1, :1], loop.T)
    for f in (50.0, 800.0, 4000.0):
        z = np.exp(2j * np.pi * f * loop.T)
        assert complex(np.squeeze(S(z))) == pytest.approx(complex(np.squeeze(Se(z))), rel=1e-8)


def test_ieej_plants_follow_plant_m():
    """Case 2 (RT) VCM: rigid body Kp/s² plus 15 modes; PZT normalized to unit DC gain and
    scaled by the case's gain factor."""
    V = ieej.vcm_plant(1)
    w = 2 * np.pi * 100.0
    ref = data.KP_VCM * sum(k / ((1j * w) ** 2 + 2 * z * 2 * np.pi * f * 1j * w + (2 * np.pi * f) ** 2)
                            for f, k, z in zip(data.F_VCM, data.KAPPA_VCM, data.ZETA_VCM))
    assert complex(np.squeeze(V(1j * w))) == pytest.approx(ref, rel=1e-12)
    for c, g in ((1, 1.0), (4, 1.05), (8, 0.95)):
        assert abs(complex(np.squeeze(ieej.pzt_plant(c)(0.0)))) == pytest.approx(g, rel=1e-12)


def test_ieej_benchmark_controller_reproduces_the_published_3sigma():
    """The provided controller by the benchmark's own protocol (same random sequences) meets
    the published range at its low end (RT, PZT +5 %: 12.8 %); the expected values of all
    nine cases (no finite-record scatter) span the published 12.8-14.6 % within 1-2 % below
    it (the protocol's 1 s record of lightly damped fan noise scatters by about that)."""
    lo = ieej.protocol_3sigma(ieej.benchmark_loop(4))["3sigma_pct"]
    assert lo == pytest.approx(12.8, rel=1e-2)
    exp = [ieej.expected_3sigma(ieej.benchmark_loop(c))["3sigma_pct"] for c in range(9)]
    assert int(np.argmin(exp)) == 4 and int(np.argmax(exp)) == 8
    assert 0.97 * 12.8 < min(exp) < 12.8 and 0.97 * 14.6 < max(exp) < 14.6
