"""Multi-model design (synthesis.multimodel): one controller for a family of plants, checked
plant by plant from state space (closed-loop eigenvalues, hinfnorm of S and S − 1/2, and the
H2 cost by a discrete Lyapunov equation), independently of the design's frequency grid."""

import math

import control as ct
import numpy as np
import pytest

from synthesis import h2norm
from synthesis.errors import SynthesisError
from synthesis.multimodel import check_multimodel, frequency_response, multimodel_syn

T = 1.0 / 20000.0


def _plant(f_res, zeta=0.02):
    """Double integrator (1e3 m/s² per unit) with one resonance, ZOH at T."""
    s = ct.tf("s")
    w = 2 * math.pi * f_res
    return ct.ss(ct.c2d(ct.ss(1e3 / s**2 * w**2 / (s**2 + 2 * zeta * w * s + w**2)), T, "zoh"))


def _initial_controller():
    """A PI-lead at 400 Hz crossover (Tustin) that stabilizes the whole family."""
    s = ct.tf("s")
    wc = 2 * math.pi * 400
    K = wc**2 / 1e3 / 3 * (1 + s / (wc / 3)) / (1 + s / (wc * 3)) * (1 + wc / 5 / s)
    return ct.ss(ct.c2d(K, T, "tustin"))


def test_multimodel_design_meets_its_bounds_on_every_plant():
    plants = [_plant(f) for f in (2700.0, 3300.0)]
    K0 = _initial_controller()
    # output disturbance: first-order low pass at 200 Hz (discrete), unit-variance white input
    W = ct.ss(ct.c2d(ct.tf([1.0], [1 / (2 * math.pi * 200), 1.0]), T, "zoh"))
    om = 2 * math.pi * np.concatenate([np.logspace(0, 3, 80)[:-1], np.linspace(1000.0, 10000.0, 300)])
    wq = np.gradient(om * T) / math.pi                     # trapezoid weights dθ/π
    phi = np.abs(frequency_response(W, om)[:, 0, 0]) ** 2 * wq
    s_max, alpha = 10 ** (6 / 20), 0.5
    before = check_multimodel(plants, K0)
    assert all(c.stable for c in before) and max(c.s_peak for c in before) > s_max * 0.97
    res = multimodel_syn(plants, K0, om, [phi, phi], s_max=s_max, disk_alpha=alpha, max_iter=4)
    assert all(np.diff(res.history) <= 1e-12 * res.history[0])      # never increases
    assert res.K.nstates == K0.nstates and res.info["integral"]
    assert abs(complex(np.squeeze(res.K(1.0 + 1e-9)))) > 1e6        # integral action kept
    after = check_multimodel(plants, res.K)
    for c in after:
        assert c.stable
        assert c.s_peak <= s_max * (1 + 2e-3)                  # the grid's bound, within the grid
        assert c.disk_alpha >= alpha * (1 - 2e-3)
    # the H2 cost of every plant, from state space: variance of S W driven by unit white noise
    for G, J in zip(plants, res.cost):
        S = ct.feedback(ct.ss([], [], [], [[1.0]], T), ct.series(res.K, G))
        assert h2norm(ct.series(W, S)) ** 2 == pytest.approx(J, rel=0.03)  # quadrature of the grid
    assert res.cost.max() < 0.8 * res.cost_initial.max()


def test_multimodel_refuses_an_initial_controller_that_does_not_stabilize():
    plants = [_plant(3000.0)]
    K0 = ct.ss([], [], [], [[-1.0]], T)
    om = 2 * math.pi * np.linspace(10.0, 9000.0, 50)
    with pytest.raises(SynthesisError, match="does not stabilize"):
        multimodel_syn(plants, K0, om, [np.ones(50)])


def test_multimodel_falls_back_when_the_cone_solver_fails():
    """A cone solver that cannot take the problem (HiGHS: no second-order cones) leaves every
    step to the fallbacks (trust regions, then SCS); each accepted step is still judged on the
    exact grid figures and by the closed-loop eigenvalues, so the bounds hold plant by plant.

    The grid has the other tests' 30 Hz steps where the |S| bound is active (up to 4 kHz: the
    peak is at 2.56 kHz, 0.998 of the bound after the two steps) and is coarser elsewhere (40
    log points below 1 kHz, 120 Hz steps above 4 kHz): 190 instead of 379 points, which makes
    SCS's two solves ~4x cheaper (the test: 75 -> 18 s at load 3-4); on the other tests'
    379-point grid the result is alike (|S| 0.9987 of the bound, cost 0.740 of the initial;
    here 0.9981 and 0.739)."""
    plants = [_plant(f) for f in (2700.0, 3300.0)]
    K0 = _initial_controller()
    om = 2 * math.pi * np.concatenate([np.logspace(0, 3, 40)[:-1], np.linspace(1000.0, 4000.0, 101),
                                       np.linspace(4000.0, 10000.0, 51)[1:]])
    W = ct.ss(ct.c2d(ct.tf([1.0], [1 / (2 * math.pi * 200), 1.0]), T, "zoh"))
    phi = np.abs(frequency_response(W, om)[:, 0, 0]) ** 2 * np.gradient(om * T) / math.pi
    s_max = 10 ** (6 / 20)
    res = multimodel_syn(plants, K0, om, [phi, phi], s_max=s_max, disk_alpha=0.5, max_iter=2,
                         solver="HIGHS")
    assert res.info["fallbacks"] >= 1
    assert any("HIGHS" in m for m in res.info["solver_failures"])
    assert res.cost.max() < res.cost_initial.max()
    for c in check_multimodel(plants, res.K):
        assert c.stable and c.s_peak <= s_max * (1 + 2e-3) and c.disk_alpha >= 0.5 * (1 - 2e-3)


def _integral_gain(K):
    """lim (z − 1) K(z) at z → 1: the residue C v wᵀ B / (wᵀ v) of K's pole at 1."""
    import scipy.linalg as sla

    lam, W, V = sla.eig(np.asarray(K.A), left=True, right=True)
    i = int(np.argmin(abs(lam - 1.0)))
    assert abs(lam[i] - 1.0) < 1e-9
    v, w = V[:, i], W[:, i]
    return float(np.real((np.asarray(K.C) @ v) * (np.conj(w) @ np.asarray(K.B))[0] / (np.conj(w) @ v))[0])


def test_multimodel_keeps_the_integral_gain_when_asked():
    """keep_integral_gain: the result's integral gain equals K0's (a linear equality), the
    bounds still hold plant by plant."""
    plants = [_plant(f) for f in (2700.0, 3300.0)]
    K0 = _initial_controller()
    W = ct.ss(ct.c2d(ct.tf([1.0], [1 / (2 * math.pi * 200), 1.0]), T, "zoh"))
    om = 2 * math.pi * np.concatenate([np.logspace(0, 3, 80)[:-1], np.linspace(1000.0, 10000.0, 300)])
    phi = np.abs(frequency_response(W, om)[:, 0, 0]) ** 2 * np.gradient(om * T) / math.pi
    s_max = 10 ** (6 / 20)
    res = multimodel_syn(plants, K0, om, [phi, phi], s_max=s_max, disk_alpha=0.5, max_iter=3,
                         keep_integral_gain=True)
    assert res.cost.max() < res.cost_initial.max()
    assert _integral_gain(res.K) == pytest.approx(_integral_gain(K0), rel=1e-4)
    for c in check_multimodel(plants, res.K):
        assert c.stable and c.s_peak <= s_max * (1 + 1e-2)   # the bound holds on the grid; 1 % between
