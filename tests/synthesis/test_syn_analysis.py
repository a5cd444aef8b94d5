"""Norms, PES statistics, margins, simulation against closed forms and python-control."""

import math

import control as ct
import numpy as np
import pytest

from synthesis import classical_margins, disk_margin, h2norm, hinfnorm, loop_margins, pes_sigma, simulate, step_metrics
from synthesis.analysis import perturb_modes, sensitivity

from hinf_problems import global_seed


def test_modal_norm_closed_forms():
    w, z = 2.0, 0.1
    G = ct.ss(ct.tf([w * w], [1, 2 * z * w, w * w]))
    assert h2norm(G) == pytest.approx(math.sqrt(w / (4 * z)), rel=1e-12)  # REFERENCES.md 2.2361
    g, wp = hinfnorm(G)
    assert g == pytest.approx(1 / (2 * z * math.sqrt(1 - z * z)), rel=1e-8)
    assert wp == pytest.approx(w * math.sqrt(1 - 2 * z * z), rel=1e-4)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hinfnorm_vs_python_control(seed):
    # ct.rss/drss draw from NumPy's global generator: seed it here, or the systems depend on
    # which tests ran before (the test was order-dependent with an unused seed)
    with global_seed(1400 + seed):
        S = ct.rss(8, 2, 3, strictly_proper=False)
        Sd = ct.drss(7, 2, 2)
    assert hinfnorm(S)[0] == pytest.approx(ct.norm(S, "inf"), rel=1e-6)
    Sd.dt = 1e-3
    assert hinfnorm(Sd)[0] == pytest.approx(ct.norm(Sd, "inf"), rel=1e-6)
    assert h2norm(Sd) == pytest.approx(ct.norm(Sd, 2), rel=1e-8)


def test_unstable_is_inf():
    assert h2norm(ct.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]])) == math.inf
    assert hinfnorm(ct.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]]))[0] == math.inf


def test_pes_sigma_is_white_noise_rms():
    # first-order low pass driven by unit-intensity white noise: variance = a/2
    a = 100.0
    CL = ct.ss([[-a]], [[math.sqrt(a)]], [[1.0]], [[0.0]], inputs=["w"], outputs=["pes"])
    s, s3 = pes_sigma(CL)
    assert s == pytest.approx(math.sqrt(0.5), rel=1e-12) and s3 == pytest.approx(3 * s)


def test_margins_vs_stability_margins():
    # third-order loop with finite gain and phase margins
    L = ct.ss(ct.tf([20.0], [1, 6, 11, 6]))
    gm, pm, wpc, wgc = classical_margins(L)
    gm2, pm2, _, wpc2, wgc2, _ = ct.stability_margins(L)
    assert gm == pytest.approx(gm2, rel=1e-6) and pm == pytest.approx(pm2, rel=1e-6)
    assert wpc == pytest.approx(wpc2, rel=1e-6) and wgc == pytest.approx(wgc2, rel=1e-6)
    # loop_margins breaks the loop at the plant input: G = L, K = -1 (u = K y)
    m = loop_margins(L, ct.ss([], [], [], [[-1.0]]))[0]
    assert m.gain_margin == pytest.approx(gm2, rel=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm2, rel=1e-6)


def test_loop_margins_one_grid_for_both_margins(monkeypatch):
    """loop_margins evaluates a sampled loop once on one 4000-point grid (the design run's
    synthesis stage spent half its time on the two margins' grids), from the responses of G
    and K, and gives the margins of classical_margins and disk_margin called on the loop
    itself (LU route): the disk margin's grid then ends 1e-4 below the Nyquist frequency,
    where the sampled response is flat."""
    import synthesis.margins as an

    Lc = ct.ss(ct.tf([4e7, 4e10], [1.0, 600.0, 4e6, 0.0]))  # an integrator, a resonance
    L = ct.c2d(Lc, 4e-5, "zoh")
    ref_c, ref_d = classical_margins(L), disk_margin(L)
    grids = []
    real = an._parts_evaluator

    def counting(*a):
        ev = real(*a)
        return lambda w: (grids.append(np.size(w)) if np.size(w) > 1 else None) or ev(w)

    monkeypatch.setattr(an, "_parts_evaluator", counting)
    m = loop_margins(L, ct.ss([], [], [], [[-1.0]], 4e-5))[0]
    assert grids == [4000] and m.extra["route"] == "parts"
    assert np.isfinite(ref_c[0]) and np.isfinite(ref_c[1]) and 0 < ref_d[0] < 2
    assert m.gain_margin == pytest.approx(ref_c[0], rel=1e-9)
    assert m.phase_margin_deg == pytest.approx(ref_c[1], rel=1e-9)
    assert m.disk_alpha == pytest.approx(ref_d[0], rel=1e-9)
    assert m.disk_phase_margin_deg == pytest.approx(ref_d[2], rel=1e-9)


def test_loop_margins_parts_route_checked_against_the_loop(monkeypatch):
    """A two-input loop (as a dual stage: the other loop closed) gives the same margins
    from the parts' responses as from the broken loop's state space; and when the check
    against that state space fails (tolerance 0: no agreement is good enough) every figure
    is recomputed on it (route "loop"), with the same result."""
    import synthesis.margins as an

    dt = 4e-5
    Gc = ct.ss(ct.tf([[[4e7], [1e3]], [[2e6], [5e8]]],
                     [[[1.0, 600.0, 4e6], [1.0, 50.0]], [[1.0, 20.0, 0.0], [1.0, 3e3, 4e7]]]))
    G = ct.c2d(Gc, dt, "zoh")
    K = ct.c2d(ct.ss(ct.tf([[[-0.8, -400.0], [0.0]], [[0.0], [-0.02]]],
                           [[[1.0, 2e3], [1.0]], [[1.0], [1.0, 1e4]]])), dt, "tustin")
    parts = loop_margins(G, K)
    assert np.isfinite(parts[0].phase_margin_deg) and all(0 < m.disk_alpha for m in parts)
    monkeypatch.setattr(an, "PARTS_RTOL", 0.0)
    loop = loop_margins(G, K)
    assert [m.extra["route"] for m in parts] == ["parts", "parts"]
    assert [m.extra["route"] for m in loop] == ["loop", "loop"]
    for p, q in zip(parts, loop):
        for k in ("gain_margin", "phase_margin_deg", "disk_alpha", "gain_crossover_hz"):
            a, b = getattr(p, k), getattr(q, k)
            assert a == pytest.approx(b, rel=1e-9, nan_ok=True), k


def test_disk_margin_integrator():
    # L = 1/s: S = s/(s+1), |S - 1/2| = 1/2 everywhere -> alpha = 2, PM = 90 deg, GM infinite
    a, gm, pm = disk_margin(ct.ss(ct.tf([1.0], [1.0, 0.0])))
    assert a == pytest.approx(2.0, rel=1e-6) and gm == math.inf and pm == pytest.approx(90.0, rel=1e-5)


def test_sensitivity_identity():
    G = ct.ss(ct.tf([1.0], [1.0, 1.0]))
    K = ct.ss([], [], [], [[-3.0]])
    S, T = sensitivity(G, K)
    s = 2j
    assert S(s)[()] == pytest.approx(1 / (1 + 3 / (s + 1)))
    assert (S(s) + T(s))[()] == pytest.approx(1.0)


def test_step_with_saturation_double_integrator():
    # x'' = u, PD u = -(kp y + kd v) realised through measured [y, v]; step via a reference
    G = ct.ss([[0, 1], [0, 0]], [[0, 0], [-1.0, 1.0]], [[1, 0], [0, 1]], [[0, 0], [0, 0]])
    # input 0 is a force disturbance step (r), input 1 the control; measure y and v
    K = ct.ss([], [], [], [[-4.0, -4.0]])  # critically damped, poles at -2
    t, Y, U = simulate(G, K, 8.0, 1e-3, r=lambda t: [1.0])
    # steady state: -r + u = 0 with u = -4 y -> y = -1/4
    assert Y[-1, 0] == pytest.approx(-0.25, rel=1e-3)
    met = step_metrics(t, Y[:, 0], -0.25, band=0.02, u=U, u_names=["u"])
    assert met.overshoot < 1e-3 and 2.0 < met.settling_time < 4.0
    _, _, Us = simulate(G, K, 8.0, 1e-3, r=lambda t: [1.0], u_limit=0.5)
    assert np.max(np.abs(Us)) <= 0.5 + 1e-12


def test_perturb_modes_moves_resonance():
    G = ct.ss(ct.tf([1e4], [1, 20, 1e4]))
    G2 = perturb_modes(G, scale_freq=1.5)
    assert np.allclose(np.sort(np.abs(G2.poles())), 150.0)


def test_loop_eval_defective_modal_form_in_frequency_blocks():
    # a Jordan block (modal form ill-conditioned): the resolvent path, evaluated in blocks of
    # frequencies, equals C (sI - A)^-1 B + D at every one of 1000 frequencies
    from synthesis.margins import _L_eval

    A = np.array([[-2.0, 1.0, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, -2.0]])
    B, C, D = np.array([[0.0], [0.0], [1.0]]), np.array([[1.0, 0.5, 0.2]]), np.array([[0.1]])
    w = np.logspace(-2, 3, 1000)
    got = _L_eval(ct.ss(A, B, C, D), w)
    ref = np.array([(C @ np.linalg.solve(1j * x * np.eye(3) - A, B))[0, 0] + D[0, 0] for x in w])
    np.testing.assert_allclose(got, ref, rtol=1e-12)


def test_loop_eval_badly_scaled_defective_loop():
    """The same Jordan loop in badly scaled coordinates (states scaled by 1e-6 ... 1e6, as
    in SI plants with nm-level modes): the evaluator still equals per-frequency LU solves
    of the unscaled system to 1e-9, on the grid and point by point (a Schur-form evaluation
    was off by 1 % on the default design's 46-state best-gage loop)."""
    from synthesis.margins import _L_evaluator

    A = np.array([[-2.0, 1.0, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, -2.0]])
    B, C, D = np.array([[0.0], [0.0], [1.0]]), np.array([[1.0, 0.5, 0.2]]), np.array([[0.1]])
    t = np.array([1e-6, 1.0, 1e6])
    As, Bs, Cs = A * (1 / t)[:, None] * t[None, :], B / t[:, None], C * t[None, :]
    w = np.logspace(-2, 3, 400)
    ev = _L_evaluator(ct.ss(As, Bs, Cs, D))
    ref = np.array([(C @ np.linalg.solve(1j * x * np.eye(3) - A, B))[0, 0] + D[0, 0] for x in w])
    np.testing.assert_allclose(ev(w), ref, rtol=1e-9)
    np.testing.assert_allclose([ev(np.array([x]))[0] for x in w[::40]], ref[::40], rtol=1e-9)
