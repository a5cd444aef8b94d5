"""H2 and H-infinity synthesis: against python-control/slycot (continuous), against the
bilinear-transformed continuous problem and the LMI method (discrete), independent
closed-loop norms, and clear errors.

Tolerances: gamma from bisection is within ``tol = 1e-4`` (relative) of the optimum, so
slycot's gamma (its own bisection) must agree within 1e-3; the closed-loop norm recomputed
by the Hamiltonian method must not exceed the reported gamma by more than 1e-6 (numerical
accuracy of the central controller) nor be smaller than gamma/(1 + 1e-3). LMI results are
suboptimal by the 1e-3 back-off of the conditioning solve.
"""

import control as ct
import numpy as np
import pytest

from synthesis import SynthesisError, h2norm, h2syn, hinf_feasible, hinfnorm, hinfsyn
from synthesis._lti import bilinear_d2c

slycot = pytest.importorskip("slycot")


def random_plant(seed, n=6, nw=3, nu=2, nz=3, ny=2, dt=0.0, d11=True, d22=False):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    if dt:
        A = A / (1.2 * np.max(np.abs(np.linalg.eigvals(A))))
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = 0.3 * rng.standard_normal((nz + ny, nw + nu))
    if not d11:
        D[:nz, :nw] = 0
    if not d22:
        D[nz:, nw:] = 0
    return ct.ss(A, B, C, D, dt)


@pytest.mark.parametrize("seed", [0, 2, 3, 5])
def test_hinf_continuous_vs_slycot(seed):
    P = random_plant(seed)  # general D11 != 0
    _, _, g_ref, _ = ct.hinfsyn(P, 2, 2)
    K, CL, g, _ = hinfsyn(P, 2, 2)
    assert g == pytest.approx(g_ref, rel=1e-3)
    assert g >= g_ref * (1 - 1e-4)  # never below the optimum
    gcl = hinfnorm(CL)[0]
    assert gcl <= g * (1 + 1e-6) and gcl >= g / (1 + 1e-3)
    assert np.all(np.linalg.eigvals(CL.A).real < 0)
    assert K.input_labels == list(P.output_labels[-2:]) and K.noutputs == 2


def test_hinf_double_integrator_vs_slycot_and_lmi():
    P = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0, 0, 0], [1, 0, 1]], [[1, 0], [0, 0], [1, 0]],
              [[0, 0, 0], [0, 0, 1], [0, 1, 0]])
    _, _, g_ref, _ = ct.hinfsyn(P, 1, 1)
    _, CL, g, _ = hinfsyn(P, 1, 1, tol=1e-6)
    assert g == pytest.approx(g_ref, rel=1e-4)
    _, _, g_lmi, _ = hinfsyn(P, 1, 1, method="lmi")
    assert g_lmi == pytest.approx(g, rel=2e-3) and g_lmi >= g * (1 - 1e-6)


def test_hinf_d22_loop_shift():
    P = random_plant(7, d11=False, d22=True)
    K, CL, g, _ = hinfsyn(P, 2, 2)
    assert hinfnorm(CL)[0] <= g * (1 + 1e-6)
    # the D22 = 0 problem has the same optimal gamma (loop shift is exact)
    D = np.array(P.D)
    D[3:, 3:] = 0
    _, _, g0, _ = hinfsyn(ct.ss(P.A, P.B, P.C, D), 2, 2)
    assert g == pytest.approx(g0, rel=2e-4)


@pytest.mark.parametrize("seed", [1, 4])
def test_hinf_discrete_vs_bilinear_and_lmi(seed):
    P = random_plant(seed, dt=0.1)
    K, CL, g, _ = hinfsyn(P, 2, 2)
    assert K.dt == P.dt and CL.dt == P.dt
    gcl = hinfnorm(CL)[0]
    assert gcl <= g * (1 + 1e-6) and gcl >= g / (1 + 1e-3)
    # the bilinear-transformed continuous problem has the same optimal gamma
    A, B, C, D = (np.asarray(M) for M in (P.A, P.B, P.C, P.D))
    Pc = ct.ss(*bilinear_d2c(A, B, C, D, 7.0))
    _, _, gc, _ = hinfsyn(Pc, 2, 2)
    assert gc == pytest.approx(g, rel=2e-4)
    # LMI (discrete bounded-real lemma)
    _, CL2, g2, _ = hinfsyn(P, 2, 2, method="lmi")
    assert g2 == pytest.approx(g, rel=2e-3) and g2 >= g * (1 - 2e-4)
    # slycot's discrete suboptimal routine accepts gamma slightly above ours
    n, m, p = P.nstates, P.ninputs, P.noutputs
    out = slycot.sb10dd(n, m, p, 2, 2, g * 1.01, A, B, C, D)
    Kd = ct.ss(out[1], out[2], out[3], out[4], P.dt)
    assert hinfnorm(P.lft(Kd))[0] < g * 1.01


def test_hinf_feasible_reports_condition():
    P = random_plant(0)
    _, _, g, _ = hinfsyn(P, 2, 2)
    ok, why = hinf_feasible(P, 2, 2, 0.9 * g)
    assert not ok and why
    assert hinf_feasible(P, 2, 2, 1.1 * g)[0]


def test_hinf_gmax_infeasible_raises():
    P = random_plant(0)
    _, _, g, _ = hinfsyn(P, 2, 2)
    with pytest.raises(SynthesisError, match="gmax"):
        hinfsyn(P, 2, 2, gmax=0.5 * g)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_h2_continuous_vs_slycot(seed):
    P = random_plant(seed, d11=False)
    Kref = ct.h2syn(P, 2, 2)
    ref = h2norm(P.lft(Kref))
    K, CL, g, _ = h2syn(P, 2, 2)
    assert g == pytest.approx(ref, rel=1e-8)
    z = 1j * np.array([0.1, 1.0, 10.0])
    assert np.allclose(K(z[0]), Kref(z[0]), rtol=1e-6)


@pytest.mark.parametrize("seed", [1, 4])
def test_h2_discrete_vs_lmi(seed):
    P = random_plant(seed, dt=0.1)  # D11 != 0 exercises the D12'D11 term of (4.84)
    _, CL, g, _ = h2syn(P, 2, 2)
    _, CL2, g2, _ = h2syn(P, 2, 2, method="lmi")
    assert g2 == pytest.approx(g, rel=1e-5)
    assert g <= g2 * (1 + 1e-9)  # Riccati is the optimum
    # Gramian norm vs frequency-domain integral (4.76)
    th = np.linspace(0, np.pi, 20001)
    vals = [np.sum(np.abs(CL(np.exp(1j * t))) ** 2) for t in th[::20]]
    approx = np.sqrt(np.trapezoid(vals, th[::20]) / np.pi)
    assert approx == pytest.approx(g, rel=1e-3)


def test_h2_continuous_lmi_agrees():
    P = random_plant(2, d11=False)
    _, _, g, _ = h2syn(P, 2, 2)
    _, _, g2, _ = h2syn(P, 2, 2, method="lmi")
    assert g2 == pytest.approx(g, rel=1e-4)


def test_errors_name_the_input():
    P = random_plant(0)  # D11 != 0
    with pytest.raises(SynthesisError, match="D11"):
        h2syn(P, 2, 2)
    D = np.array(P.D)
    D[:3, 3:] = 0  # controls not penalized
    with pytest.raises(SynthesisError, match="D12"):
        hinfsyn(ct.ss(P.A, P.B, P.C, D), 2, 2, regularize=False)
    D = np.array(P.D)
    D[3:, :3] = 0  # noiseless measurements
    with pytest.raises(SynthesisError, match="D21"):
        h2syn(ct.ss(P.A, P.B, P.C, D), 2, 2, regularize=False)
    with pytest.raises(SynthesisError, match="ncon"):
        hinfsyn(P, 2, 5)
    with pytest.raises(SynthesisError, match="method"):
        hinfsyn(P, 2, 2, method="magic")


@pytest.mark.parametrize("rate", [0.0, 50e3])
def test_hinf_hdd_dual_stage_closed_loop_within_gamma(rate):
    """Badly scaled dual-stage servo plant (Chen (6.4) + (9.2)): the central controller very
    close to gamma_opt is ill conditioned; with verify=True the returned gamma always bounds
    the recomputed closed-loop norm, and relaxing costs at most a few percent."""
    from synthesis import Microactuator, VCM, discretize, hdd_plant

    P, info = hdd_plant(None, [], VCM(), Microactuator())
    if rate:
        P, info = discretize(P, info, rate)
    K, CL, g, _ = hinfsyn(P, info.nmeas, info.ncon)
    assert hinfnorm(CL)[0] <= g * (1 + 1e-6)
    ok, _ = hinf_feasible(P, info.nmeas, info.ncon, g / 1.05)
    assert not ok  # within 5 % of the optimum


def test_hinf_suspension_with_gage_and_microactuator():
    """8 suspension modes, one gage, microactuator, 50 kHz: the gamma iteration succeeds and
    the verified closed loop is within gamma; gage feedback does not hurt the H2 PES."""
    from synthesis import Gage, Microactuator, VCM, discretize, hdd_plant, pes_sigma
    from synthesis.synthetic import synthetic_modal

    md = synthetic_modal(n_modes=8, n_elements=20, seed=3)
    P, info = discretize(*hdd_plant(md, [Gage(7, "top", 40.0)], VCM(), Microactuator()), 50e3)
    K, CL, g, _ = hinfsyn(P, info.nmeas, info.ncon)
    assert hinfnorm(CL)[0] <= g * (1 + 1e-6)
    P0, info0 = discretize(*hdd_plant(md, [], VCM(), Microactuator()), 50e3)
    s_gage = pes_sigma(h2syn(P, info.nmeas, info.ncon)[1])[0]
    s_none = pes_sigma(h2syn(P0, info0.nmeas, info0.ncon)[1])[0]
    assert s_gage <= s_none * (1 + 1e-9)


def test_named_tuple_returns_unpack_like_python_control():
    """``K, CL, gam, rcond = hinfsyn(...)`` works as with python-control; the fourth item is
    the diagnostic record, whose independently recomputed norm agrees with ``gamma``."""
    from synthesis import SynthesisInfo, SynthesisResult

    P = random_plant(0)
    res = hinfsyn(P, 2, 2)
    K, CL, gam, info = res
    assert isinstance(res, SynthesisResult) and isinstance(info, SynthesisInfo)
    assert res.K is K and res.gamma == gam and info.norm == "hinf" and info.method == "riccati"
    assert info.gamma_verified == pytest.approx(hinfnorm(CL)[0], rel=1e-9)
    assert info.gamma_verified <= gam * (1 + 1e-9) and info.iterations > 3
    assert info.gamma_lower is not None and info.gamma_lower <= gam
    P2 = random_plant(1, d11=False)
    r2 = h2syn(P2, 2, 2)
    assert r2.info.norm == "h2" and r2.gamma == pytest.approx(h2norm(r2.CL), rel=1e-12)
    Pdi = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0, 0, 0], [1, 0, 1]], [[1, 0], [0, 0], [1, 0]],
                [[0, 0, 0], [0, 0, 1], [0, 1, 0]])
    assert h2syn(Pdi, 1, 1, method="lmi").info.method == "lmi"


def test_core_namespace_is_the_lti_core():
    """The regroup of issue 11: drive techniques, textbook reproductions and the periodic
    synthesis are sub-packages, not flat names of ``synthesis``."""
    import synthesis
    import synthesis.hdd
    import synthesis.textbook

    for name in ("PTOS", "MSC", "notch", "fit_frf", "balreal", "modal_ss", "periodic_h2syn", "care", "dare"):
        assert not hasattr(synthesis, name) or isinstance(getattr(synthesis, name), type(synthesis)), name
    assert {"PTOS", "MSC", "notch", "fit_frf", "DualStage"} <= set(synthesis.hdd.__all__)
    assert {"balreal", "modal_ss", "hinf_central"} <= set(synthesis.textbook.__all__)
    assert {"h2syn", "hinfsyn", "lqg", "hdd_plant", "save_mat", "solve_care"} <= set(synthesis.__all__)


def test_h2_controller_is_h2syns_controller():
    """h2_controller (the margin search's solver: no closed loop, no norm) returns h2syn's K,
    discrete and continuous, and for a singular problem (D12 = 0) the regularized one."""
    from synthesis._lti import closed_loop
    from synthesis.h2 import h2_controller

    for P in (random_plant(2, dt=0.1), random_plant(3, d11=False)):
        K, Kr = h2syn(P, 2, 2).K, h2_controller(P, 2, 2)
        for a, b in zip((K.A, K.B, K.C, K.D), (Kr.A, Kr.B, Kr.C, Kr.D)):
            np.testing.assert_array_equal(a, b)
        assert list(Kr.input_labels) == list(K.input_labels)
    P = random_plant(5, dt=0.1)
    D = np.array(P.D)
    D[:3, 3:] = 0.0  # no control penalty: singular
    Ps = ct.ss(P.A, P.B, P.C, D, 0.1)
    res, Kr = h2syn(Ps, 2, 2), h2_controller(Ps, 2, 2)
    assert res.info.epsilon is not None
    assert h2norm(closed_loop(Ps, Kr, 2, 2)) == pytest.approx(res.gamma, rel=1e-9)
