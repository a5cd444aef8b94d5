"""Chen, Lee, Venkataramanan: bilinear transforms, RPT, PTOS, MSC, CNF, notch, FRF
identification, piezo actuator, dual stage (REFERENCES.md, Chen section)."""

import control
import numpy as np
import pytest

from flexgage.examples.chen_servo import TABLE_7_2, seek
from synthesis.bilinear import c2d_bilinear, d2c_bilinear, tustin_a
from synthesis.hdd.cnf import ModifiedCNF215, cnf_state_feedback, rho_exp
from synthesis.errors import SynthesisError
from synthesis.hdd.identification import fit_frf
from synthesis.hdd.notch import notch
from synthesis.textbook.piezo import closed_loop_poles, simulate_hysteretic
from synthesis.hdd.ptos import ptos_gains_from_poles, ptos_time_penalty
from synthesis.hdd.rpt import rpt_vcm, rpt_vcm_parameters
from synthesis.hdd.servo_sim import double_integrator, overshoot, settling_time, simulate

K612 = control.ss([[-7345.8]], [[4.975e6, -3.4358e7]], [[-5.2267e-5]], [[0.0777, -0.2868]])


def test_613_tustin_exact():
    kd = c2d_bilinear(K612, 1e-4, form="input")
    # REFERENCES gives (6.13) to 6 digits: compare to 1e-6 relative
    assert np.isclose(kd.A[0, 0], 0.462747, rtol=2e-6)
    assert np.allclose(kd.B, [[363.858, -2512.85]], rtol=2e-6)
    assert np.isclose(kd.C[0, 0], -3.82267e-5, rtol=2e-6)
    assert np.allclose(kd.D, [[0.068191, -0.22113]], rtol=2e-6)
    ks = c2d_bilinear(K612, 1e-4)           # (3.66) realization: same transfer function
    for f in (10.0, 500.0, 4000.0):
        z = np.exp(2j * np.pi * f * 1e-4)
        assert np.allclose(ks(z), kd(z), rtol=1e-12)


def test_bilinear_prewarp_and_inverse():
    g = control.ss(control.tf([1.0, 2.0], [1.0, 0.4, 100.0]))
    T, w1 = 1e-2, 40.0
    gd = c2d_bilinear(g, T, prewarp=w1)
    assert np.isclose(gd(np.exp(1j * w1 * T)), g(1j * w1), rtol=1e-12)
    gd0 = c2d_bilinear(g, T)
    assert not np.isclose(gd0(np.exp(1j * w1 * T)), g(1j * w1), rtol=1e-3)
    assert np.isclose(tustin_a(T), 2 / T)
    gc = d2c_bilinear(gd, prewarp=w1)
    for w in (1.0, 10.0, 60.0):
        assert np.isclose(gc(1j * w), g(1j * w), rtol=1e-9)
    with pytest.raises(SynthesisError):
        tustin_a(T, prewarp=np.pi / T)


def test_612_rpt_construction():
    b = 6.4013e7
    p = rpt_vcm_parameters(-7345.8, -5.2267e-5, 0.0777, b)
    assert np.isclose(p["observer_pole"], -4000.0, rtol=1e-4)     # the ch. 7 estimator pole
    k = rpt_vcm(b, **p)
    # B_RC and D_RC(y) are predictions: printed to 4-5 digits
    assert np.allclose(np.ravel(k.B), [4.975e6, -3.4358e7], rtol=5e-4)
    assert np.isclose(k.D[0, 1], -0.2868, rtol=5e-4)
    ke = rpt_vcm(b, **p, eps=0.25)
    assert np.isclose(ke.A[0, 0], k.A[0, 0] / 0.25)
    assert np.allclose(ke.B, k.B / 0.25**2) and np.allclose(ke.D, k.D / 0.25**2)
    # (7.12) with the errata B_RC(y) = -4.1637e7
    p7 = rpt_vcm_parameters(-8410.8, -6.8905e-5, 0.1249, b)
    k7 = rpt_vcm(b, **p7)
    assert np.isclose(k7.B[0, 1], -4.1637e7, rtol=5e-5)
    assert not np.isclose(k7.B[0, 1], -4.1367e7, rtol=5e-3)


def test_ptos_gains():
    g = ptos_gains_from_poles([-959.19 + 469.98j, -959.19 - 469.98j], 6.4013e7, 3.0)
    assert np.isclose(g["k1"], 0.0178, atol=5e-5)
    assert np.isclose(g["k2"], 2.997e-5, rtol=2e-4)
    assert np.isclose(g["y_l"], 168.32, atol=0.005)
    assert np.isclose(g["penalty"], 0.135, atol=5e-4)
    assert np.isclose(g["alpha"], 0.62, rtol=1e-3)       # (5.31) consistent with α = 0.62
    assert np.isclose(ptos_time_penalty(0.62), 0.5 * (1 / np.sqrt(0.62) - 1))


@pytest.mark.parametrize("method", ["PTOS", "MSC", "CNF"])
def test_table_72_within_5_percent(method):
    # REFERENCES: the simulation columns reproduce within ≈5 % for PTOS and MSC; CNF also
    # does with α from Table 7.1 instead of the contradictory fit (7.19)
    for SL, pub in TABLE_7_2[method].items():
        ts, os_, res = seek(method, SL, dt=4e-6, t_end=0.008)
        assert abs(ts * 1e3 - pub) / pub < 0.05, (method, SL, ts)
        assert np.abs(res["u"]).max() <= 3.0 + 1e-12
        assert os_ < 0.05                      # overshoot below 5 % of the seek


def test_table_72_cnf_printed_fits_do_not_reproduce():
    ts, os_, res = seek("CNF", 50, dt=4e-6, t_end=0.01, tuning="fits")
    assert ts * 1e3 > 1.5 * TABLE_7_2["CNF"][50]


def test_dual_stage_tables_91_92():
    """Tables 9.1a/9.2a at SL = 1 and 10 µm (dt = 2 µs: at 4 µs the MSC settling moves by
    7 %): with the micro path on the VCM's error r − ŷ_v
    (the reconstruction of the lost Fig. 9.4) the dual-stage times are within 4 % and the
    improvements within 2.5 percentage points of the printed ones; the other reading (micro
    loop on the head error r − y) gives about half the improvement at SL = 1 µm."""
    from flexgage.examples.chen_dual import TABLE_9_1, TABLE_9_2, settling_pair

    for method, table in (("MSC", TABLE_9_1), ("CNF", TABLE_9_2)):
        for SL in (1, 10):
            t1, t2, um = settling_pair(method, SL, dt=2e-6, t_end=0.005)
            p1, p2 = table[SL]
            assert t2 < t1                                  # the microactuator helps
            assert abs(t2 * 1e3 - p2) / p2 < 0.04, (method, SL, t2)
            assert abs((t1 - t2) / t1 - (p1 - p2) / p1) < 0.025, (method, SL, t1, t2)
            assert um <= 2.0 + 1e-12
        t1, t2, _ = settling_pair(method, 1, dt=2e-6, t_end=0.005)
        _, t2h, _ = settling_pair(method, 1, dt=2e-6, t_end=0.005, micro_input="head_error")
        assert (t1 - t2h) / t1 < 0.6 * (t1 - t2) / t1


def test_dual_stage_msc_rows_follow_the_switch_instant():
    """Why MSC's 10/20 µm improvements fall short of Table 9.1a: its single-stage rows are
    3-5 % fast with the printed switch level 2 µm of (7.14); with the switch at 1.5 µm both
    single- and dual-stage settling times come within 1.5 % of the printed ones and the
    improvement at 10 µm within 1 percentage point of the printed times' 4.7 %."""
    from flexgage.examples.chen_dual import E_SW_FIT, TABLE_9_1, settling_pair

    for SL in (10, 20):
        p1, p2 = TABLE_9_1[SL]
        t1, t2, _ = settling_pair("MSC", SL, dt=2e-6, t_end=0.005)
        assert (p1 - t1 * 1e3) / p1 > 0.03                  # printed 2 µm: 3-5 % fast
        f1, f2, _ = settling_pair("MSC", SL, dt=2e-6, t_end=0.005, e_sw=E_SW_FIT)
        assert abs(f1 * 1e3 - p1) / p1 < 0.015 and abs(f2 * 1e3 - p2) / p2 < 0.015, (SL, f1, f2)
        if SL == 10:
            assert abs((f1 - f2) / f1 - (p1 - p2) / p1) < 0.01


def test_cnf_beats_time_optimal():
    res = simulate(double_integrator(1.0), ModifiedCNF215(), 1.0, 2.3, 1e-4, u_max=1.0)
    ts = settling_time(res["t"], res["y"], 1.0, 0.01)
    t_toc = 2.0 - np.sqrt(0.02)
    assert np.isclose(t_toc, 1.8586, atol=5e-5)
    # 1.8453 s published; the control is held over 0.1 ms steps (±0.5 ms resolution)
    assert abs(ts - 1.8453) < 1e-3
    assert ts < t_toc
    assert overshoot(res["y"], 1.0) < 0.01
    assert np.isclose(rho_exp(2.0, 2.0, 1.5), -1.5, atol=1e-4)
    assert abs(rho_exp(2.0, 0.0, 1.5)) < 1e-4


def test_cnf_state_feedback_quantities():
    A, B, C = double_integrator(1.0)
    F = np.array([[-6.5, -1.0]])
    d = cnf_state_feedback(A, B, C, F, np.eye(2))
    assert np.isclose(d["G"][0, 0], 6.5)                      # (5.215): 6.5 r
    assert np.allclose(d["Ge"].ravel(), [1.0, 0.0])           # x_e = [r, 0]
    Acl = A + B @ F
    assert np.allclose(Acl.T @ d["P"] + d["P"] @ Acl, -np.eye(2))


def test_notch_and_identification():
    gd = notch(2500.0, 4.0, dt=1e-4)
    assert abs(gd(np.exp(2j * np.pi * 2500.0 * 1e-4))) < 1e-10
    assert np.isclose(abs(gd(1.0)), 1.0)
    # identification recovers the microactuator model (9.2) from its FRF
    gm = control.tf(0.722 * np.array([1.593e9, 1.708e12, 2.512e18]),
                    [1, 4256, 3.506e9, 7.496e12, 2.512e18])
    w = 2 * np.pi * np.logspace(2, 4.3, 400)
    num, den = fit_frf(w, gm(1j * w), 2, 4, sk_iter=3)
    assert np.allclose(num / den[0], 0.722 * np.array([1.593e9, 1.708e12, 2.512e18]), rtol=1e-6)
    assert np.allclose(den / den[0], [1, 4256, 3.506e9, 7.496e12, 2.512e18], rtol=1e-6)
    # noisy data: the fitted resonance stays within 1 %
    rng = np.random.default_rng(1)
    H = gm(1j * w) * (1 + 0.01 * (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)))
    num, den = fit_frf(w, H, 2, 4, sk_iter=5)
    p_fit = np.sort(np.abs(np.roots(den)))
    p_ref = np.sort(np.abs(np.roots([1, 4256, 3.506e9, 7.496e12, 2.512e18])))
    assert np.allclose(p_fit, p_ref, rtol=0.01)
    with pytest.raises(SynthesisError):
        fit_frf(w, H, 5, 4)


def test_ch8_piezo_poles_and_tracking():
    eps = 1 / 3000
    p = closed_loop_poles(eps)
    ref = [-1.6867, -0.9597, -1 / eps, (-1 + 1j) / eps, (-1 + 1j) / eps, (-1 - 1j) / eps,
           (-1 - 1j) / eps]
    rem = list(p)
    for q in ref:
        j = int(np.argmin([abs(q - x) for x in rem]))
        # the double pairs split by ≈0.1 % because the printed gains are rounded
        assert abs(rem.pop(j) - q) <= 2e-3 * abs(q) + 1e-4
    res = simulate_hysteretic(eps, lambda t: 1e-6 * np.cos(2 * np.pi * 30 * t), 0.06, dt=2e-6)
    e = res["x1"] - res["r"]
    t = res["t"]
    assert np.abs(e[t > 0.03]).max() < 0.01e-6          # < 1 % (published ≈0.8 %)
    assert np.abs(e[t > 0.03]).max() > 0.005e-6
    assert np.abs(res["u"]).max() < 90.0                # published: peak |u| < 90 V
    bad = np.flatnonzero(np.abs(e) > 0.01e-6)
    assert t[bad[-1]] < 3e-3                            # 1 % settling < 3 ms


def test_frf_csv_roundtrip_and_ident_example(tmp_path):
    from flexgage.examples.chen_ident import run
    from synthesis.hdd.identification import read_frf_csv

    res = run(tmp_path)
    by = {v["key"]: v for v in res["values"]}
    # 1 % complex noise: gains and frequencies within 0.3 %, the damping term within 3 %
    assert by["(6.4) gain k_v k_y"]["rel_error"] < 3e-3
    assert by["(6.4) resonance wn^2"]["rel_error"] < 3e-3
    assert by["(6.4) resonance 2 zeta wn"]["rel_error"] < 0.03
    assert max(by["(9.2) pole frequencies (Hz)"]["rel_error"]) < 3e-3
    assert by["(9.2) DC gain"]["rel_error"] < 0.01
    w, H = read_frf_csv(tmp_path / "vcm_frf.csv")
    assert w.size == 300 and np.iscomplexobj(H)
    bad = tmp_path / "bad.csv"
    bad.write_text("f,re,im\n1,2,3\nx,y,z\n")
    with pytest.raises(SynthesisError, match="line 3"):
        read_frf_csv(bad)
    with pytest.raises(SynthesisError, match="cannot read"):
        read_frf_csv(tmp_path / "missing.csv")
    (tmp_path / "db.csv").write_text("100,-20,-90\n200,-26,-120\n")
    w, H = read_frf_csv(tmp_path / "db.csv", columns="hz,db,deg")
    assert np.isclose(abs(H[0]), 0.1) and np.isclose(np.angle(H[0], deg=True), -90)
