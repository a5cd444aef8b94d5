"""H∞ that never lies: the norm on 1,000 random systems against a dense sweep and slycot,
the γ iteration on COMPleib-style problems (``hinf_problems``) against slycot and the LMI
route, singular problems, and a deliberately non-monotone existence test.

Tolerances:
- ``hinfnorm`` returns a measured σ_max, so it may not exceed the σ_max recomputed at its
  frequency by more than 1e-9 (rounding), and may not fall below any value of an independent
  sweep (LU solves, 2,000 log-spaced points plus 41 around every pole, refined by a bounded
  scalar search) by more than 3e-8 (its stopping rule guarantees 2 tol = 2e-8); slycot's
  AB13DD agrees within 1e-6 (its tolerance).
- ``hinfsyn``: the verified closed-loop norm never exceeds the returned γ (1e-9); γ lies in
  ``[γ_LMI (1 - 2e-3), γ_LMI (1 + 1e-4)]``: the LMI route's γ is the closed-loop norm of its
  controller after a conditioning step that backs off by 1e-3 from the LMI optimum (its
  reconstructed controller lands up to ~2e-3 above the optimum), so the Riccati γ (bisection
  tolerance 1e-4) may be below it by that much and never above it by more than the
  bisection tolerance. slycot agreed within 4e-5 on the regular cases when this test
  was written (20-40 s each, so not run here; ``test_syn_h2hinf`` compares with slycot).
"""

import math

import control as ct
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import hinf_problems as hp
from synthesis import SynthesisError, h2norm, h2syn, hinfnorm, hinfsyn
from synthesis.hinf_central import HinfProblem
from synthesis.lti_norms import sigma_max

slycot = pytest.importorskip("slycot")


def _sweep(sys_) -> float:
    """Independent lower bound of ||G||∞: LU-based σ_max on a pole-adapted dense grid."""
    A, B, C, D = (np.asarray(M, float) for M in (sys_.A, sys_.B, sys_.C, sys_.D))
    n = A.shape[0]
    lam = np.linalg.eigvals(A)
    w = [np.logspace(-4, 4, 2000) * max(1.0, np.abs(lam).max())]
    for l in lam:
        if l.imag > 0:
            w.append(l.imag + np.linspace(-10.0, 10.0, 41) * abs(l.real))
    w = np.abs(np.concatenate(w))

    def smax(x):
        x = np.atleast_1d(x)
        G = C @ np.linalg.solve(1j * x[:, None, None] * np.eye(n)[None] - A[None], np.broadcast_to(B, (x.size,) + B.shape)) + D
        return np.linalg.norm(G, 2, axis=(1, 2))

    v = smax(w)
    k = int(np.argmax(v))
    ws = np.sort(w)
    j = np.searchsorted(ws, w[k])
    lo, hi = ws[max(j - 1, 0)], ws[min(j + 1, ws.size - 1)]
    best = float(max(v[k], np.linalg.norm(D, 2)))
    if hi > lo:
        r = minimize_scalar(lambda x: -smax(x)[0], bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-13 * hi})
        best = max(best, -float(r.fun))
    return best


def test_hinfnorm_1000_random_systems_never_below_a_dense_sweep():
    worst_below, worst_above = 0.0, 0.0
    systems = []
    with hp.global_seed(20260):
        for _ in range(1000):
            n, p, m = np.random.randint(1, 13), np.random.randint(1, 4), np.random.randint(1, 4)
            systems.append(ct.rss(n, p, m))
    for G in systems:
        g, w = hinfnorm(G)
        A, B, C, D = (np.asarray(M, float) for M in (G.A, G.B, G.C, G.D))
        at = np.linalg.norm(D, 2) if math.isinf(w) else sigma_max(A, B, C, D, 1j * w)
        worst_above = max(worst_above, (g - at) / g)
        worst_below = max(worst_below, (_sweep(G) - g) / g)
    assert worst_above <= 1e-9, worst_above  # the value is attained at the returned frequency
    assert worst_below <= 3e-8, worst_below  # and no sweep point is higher (tol 1e-8: <= 2e-8)
    for G in systems[:100]:  # slycot's AB13DD as a third opinion
        assert hinfnorm(G)[0] == pytest.approx(_ab13dd(G), rel=1e-6)


def _ab13dd(G) -> float:
    A, B, C, D = (np.asarray(M, float) for M in (G.A, G.B, G.C, G.D))
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    gpeak = slycot.ab13dd("D" if G.dt else "C", "I", "S", "D", n, m, p, A, np.eye(n), B, C, D)[0]
    return float(gpeak)


def test_hinfnorm_discrete_and_sharp_peaks():
    """A ζ = 1e-6 resonance in a badly scaled realization (the case the old iteration missed),
    continuous and discrete (symplectic pencil)."""
    w0, z = 1.0e4, 1e-6
    G = ct.ss(ct.tf([w0 * w0], [1.0, 2 * z * w0, w0 * w0]))
    exact = 1.0 / (2 * z * math.sqrt(1 - z * z))
    T = np.diag([1e-5, 1e5])
    Gb = ct.ss(np.linalg.solve(T, G.A @ T), np.linalg.solve(T, G.B), G.C @ T, G.D)
    assert hinfnorm(Gb)[0] == pytest.approx(exact, rel=1e-7)
    Gd = ct.c2d(G, 1e-5)
    ref = max(_dense_unit_circle(Gd), _ab13dd(Gd))
    assert hinfnorm(Gd)[0] == pytest.approx(ref, rel=1e-6)


def _dense_unit_circle(G) -> float:
    th = np.linspace(0, math.pi, 200001)
    A, B, C, D = (np.asarray(M, float) for M in (G.A, G.B, G.C, G.D))
    z = np.exp(1j * th)
    n = A.shape[0]
    H = C @ np.linalg.solve(z[:, None, None] * np.eye(n)[None] - A[None], np.broadcast_to(B, (z.size,) + B.shape)) + D
    return float(np.abs(H).max())


def _lmi_gamma(P, ny, nu) -> float:
    """The LMI optimum (an independent method; slycot takes 20-40 s per problem here and its
    gamma is not always achieved by its own controller, e.g. ``lightly_damped``)."""
    return hinfsyn(P, ny, nu, method="lmi").gamma


CASES = [("d11_dominant", 0), ("zero_rows_y", 0), ("lightly_damped", 0), ("singular_d12", 0),
         ("singular_d21", 0)]


@pytest.mark.parametrize("name,seed", CASES)
def test_hinfsyn_compleib_style(name, seed):
    P, ny, nu = getattr(hp, name)(seed)
    res = hinfsyn(P, ny, nu)
    gcl = hinfnorm(res.CL)[0]
    assert gcl <= res.gamma * (1 + 1e-9)
    assert res.info.gamma_verified == pytest.approx(gcl, rel=1e-9)
    g_lmi = _lmi_gamma(P, ny, nu)
    assert g_lmi * (1 - 2e-3) <= res.gamma <= g_lmi * (1 + 1e-4)
    if name.startswith("singular"):
        assert res.info.epsilon > 0 and any("continuation" in n for n in res.info.notes)


def test_badly_scaled_coordinates_do_not_change_gamma():
    P0, ny, nu = hp.d11_dominant(0)
    P1, _, _ = hp.badly_scaled(0)
    assert hinfsyn(P1, ny, nu).gamma == pytest.approx(hinfsyn(P0, ny, nu).gamma, rel=2e-4)


def test_zero_rows_of_y_read_as_zero():
    """Exact zero rows in Y: the existence test must accept a gamma 1 % above the optimum
    (the old Jacobi-scaled test declared every gamma infeasible on such plants)."""
    P, ny, nu = hp.zero_rows_y(0)
    g = hinfsyn(P, ny, nu).gamma
    from synthesis.hinf import hinf_feasible

    assert hinf_feasible(P, ny, nu, 1.01 * g)[0]
    assert not hinf_feasible(P, ny, nu, 0.99 * g)[0]


def test_near_singular_d21_reaches_the_limit_of_regular_problems():
    """δ = 1e-6 noise: the plain central controller falls short; the regularized route must
    come within 0.1 % of the δ -> 0 limit that the δ = 1e-3, 1e-4 problems approach."""
    P, ny, nu = hp.near_singular_d21(0)
    res = hinfsyn(P, ny, nu)
    limit = min(hinfsyn(hp.near_singular_d21(0, delta=d)[0], ny, nu).gamma for d in (1e-3, 1e-4))
    assert hinfnorm(res.CL)[0] <= res.gamma * (1 + 1e-9)
    assert res.gamma <= limit * (1 + 1e-3)


def test_non_monotone_existence_test_is_caught(monkeypatch):
    """JE3's symptom injected: the existence test wrongly reports 'infeasible' on a band of
    gamma above the optimum (and feasible again above it). The bracket confirmation must
    still return the optimum and say what happened."""
    P, ny, nu = hp.d11_dominant(0)
    g_true = hinfsyn(P, ny, nu).gamma
    real = HinfProblem.existence
    state = {}

    def flaky(self, gamma):
        ex = real(self, gamma)
        g = gamma * state["gain"]
        if 1.3 * g_true < g < 6.0 * g_true:
            ex.ok, ex.reason, ex.data = False, "injected false negative", None
        return ex

    import synthesis.hinf_gamma as hinf_mod  # the γ iteration's problem set-up

    orig_prepare = hinf_mod._prepare

    def prepare(*a, **k):
        out = orig_prepare(*a, **k)
        state["gain"] = out[4].gain
        return out

    monkeypatch.setattr(hinf_mod, "_prepare", prepare)
    monkeypatch.setattr(HinfProblem, "existence", flaky)
    res = hinfsyn(P, ny, nu, lmi_fallback=False)
    assert res.gamma == pytest.approx(g_true, rel=2e-4)
    assert res.gamma >= g_true * (1 - 1e-4)
    assert any("bracket" in n or "monotone" in n or "infeasible" in n for n in res.info.notes)


def test_false_feasible_verdict_never_lowers_gamma(monkeypatch):
    """The opposite lie: 'feasible' below the optimum. The returned gamma is the verified
    closed-loop norm, never the oracle's level."""
    P, ny, nu = hp.d11_dominant(1)
    g_true = hinfsyn(P, ny, nu).gamma
    real = HinfProblem.existence

    def optimistic(self, gamma):
        ex = real(self, gamma)
        if not ex.ok and ex.data is None:
            ex2 = real(self, gamma * 1.5)  # pretend: use the data of a larger level
            if ex2.ok:
                ex.ok, ex.data = True, ex2.data
        return ex

    monkeypatch.setattr(HinfProblem, "existence", optimistic)
    res = hinfsyn(P, ny, nu, lmi_fallback=False)
    assert hinfnorm(res.CL)[0] <= res.gamma * (1 + 1e-9)
    assert res.gamma >= g_true * (1 - 1e-4)


def test_h2_singular_problem_is_regularized():
    P, ny, nu = hp.singular_d12(0)
    res = h2syn(P, ny, nu)
    assert res.info.epsilon > 0 and res.gamma == pytest.approx(h2norm(res.CL), rel=1e-12)
    lmi = h2syn(P, ny, nu, method="lmi")
    assert res.gamma <= lmi.gamma * (1 + 1e-3)
    with pytest.raises(SynthesisError, match="D12"):
        h2syn(P, ny, nu, regularize=False)


def test_hinfnorm_discrete_non_minimal_with_lopsided_b_c():
    """Regression (eng-16, 2026-12-25): a discrete loop with non-minimal states (so the
    Lyapunov balancing is skipped) and ``||B|| << ||C||``. The states' common scale was left
    arbitrary and the symplectic pencil had no finite unit-circle eigenvalue: hinfnorm returned
    its pole-grid bound (here 5e-5 low; 1.6 % on the IEEJ loop below). Before the fix both fail."""
    G = ct.c2d(ct.ss(ct.tf([1.0], [1.0, 1.2, 4.0])), 0.1)
    A, B, C = (np.asarray(M, float) for M in (G.A, G.B, G.C))
    n, k = A.shape[0], 4
    for sc in (1e6, 1e10):
        Ab = np.block([[A, np.zeros((n, k))], [np.zeros((k, n)), 0.5 * np.eye(k)]])
        Gb = ct.ss(Ab, np.vstack([B, np.zeros((k, 1))]) / sc, np.hstack([C, np.zeros((1, k))]) * sc,
                   [[1.0]], 0.1)
        assert hinfnorm(Gb)[0] >= _dense_unit_circle(Gb) * (1 - 3e-8)


def test_hinfnorm_ieej_lifted_loop_peak_at_11955_hz():
    """The case eng-16 found: ‖S‖∞ of the reduced lifted provided IEEJ controller on case LT
    PZT +5 % (94 states, dt = T/2) was 1.7766 (pole-grid bound at 12478 Hz); the peak is
    1.8047 at 11955 Hz (dense unit-circle sweep), and the disk margin follows."""
    from synthesis.hdd import ieej
    from synthesis.hdd import ieej_design as d
    from synthesis.hdd import ieej_periodic as ip
    from synthesis.multimodel import check_multimodel

    K, F = ieej.benchmark_controller()
    KL = ip.reduce_controller(ip.lift_controller(K, F), 10)[0]
    G0 = d.lifted_case(3, lifted_outputs=True).G0
    L = ct.series(KL, G0)
    S = ct.feedback(ct.ss([], [], [], [[1.0]], L.dt), L)
    g, w = hinfnorm(S)
    ref, f_ref = _loop_sweep(G0, KL, 0.0, L.dt)
    assert ref == pytest.approx(1.8047, abs=1e-4) and abs(f_ref - 11955.2) < 1.0
    assert ref * (1 - 3e-8) <= g <= ref * (1 + 1e-6)
    assert abs(w / (2 * math.pi) - f_ref) < 0.5
    chk = check_multimodel([G0], KL)[0]
    assert chk.s_peak == pytest.approx(g, rel=1e-12)
    assert chk.disk_alpha <= 1.0 / _loop_sweep(G0, KL, 0.5, L.dt)[0] * (1 + 3e-8)


def _loop_sweep(G0, K, shift, dt):
    """``max |1/(1 + G0 K) - shift|`` over 2 Hz steps to Nyquist, refined by a bounded scalar
    search (direct evaluation of the two transfer matrices: independent of hinfnorm)."""
    def val(f_hz):
        z = np.exp(2j * math.pi * f_hz * dt)
        return abs(1.0 / (1.0 + (G0(z) @ K(z))[0, 0]) - shift)

    f = np.arange(1.0, 0.5 / dt, 2.0)  # 0 Hz is a pole of the plant
    v = np.array([val(x) for x in f])
    k = int(np.argmax(v))
    r = minimize_scalar(lambda x: -val(x), bounds=(f[max(k - 1, 0)], f[min(k + 1, f.size - 1)]),
                        method="bounded", options={"xatol": 1e-6})
    return max(float(v[k]), -float(r.fun)), float(r.x)
