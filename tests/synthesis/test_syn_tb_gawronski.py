"""Gawronski ch. 2–6: modal forms, grammians, Hankel singular values, norms, reduction.

Published values from REFERENCES.md (Gawronski section, errata applied).  Tolerances: the
book prints 4–5 significant digits, so rtol = 5e-4 for quantities computed the same way
(a relative error of a rounded last digit), looser where the book's own computation is
noted as approximate (stated at each test).
"""

import control
import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sla

from synthesis.textbook.balance import (almost_balanced_modal, almost_balanced_second_order, balreal,
                               hsv_approx, hsv_approx_discrete)
from synthesis.errors import SynthesisError
from synthesis.textbook.gramians import (gram, gram_finite_discrete, gram_freq_limited,
                                gram_time_freq_limited, gram_time_limited, hsv)
from synthesis.textbook.modal_forms import (mode_blocks, modal1, modal2, modal_from_nodal,
                                   modal_parameters, modal_ss, nodal_ss)
from synthesis.textbook.norms import (h2norm, hinfnorm, hankelnorm, modal_norm_matrix, modal_norms,
                            modal_norms_approx)
from synthesis.textbook.reduction import balanced_truncation, modal_truncation, reduction_error
from synthesis.textbook.structures import (clamped_beam, dsn_antenna, three_mass, truss_2d,
                                  truss_2d_dof, truss_2d_printed)

BO = np.array([0.0, 0.0, 1.0])
COQ = np.array([[1.0, 0, 0], [0, 0, 0], [0, 0, 0]])
COV = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 0, 1.0]])


@pytest.fixture(scope="module")
def simple():
    M, D, K = three_mass(k=(3, 3, 3, 0), alpha_k=0.01)
    sys, om, ze, Phi = modal_from_nodal(M, D, K, BO, COQ, COV, form=2, order="descending")
    return M, D, K, sys, om, ze, Phi


def test_three_mass_frequencies_damping(simple):
    *_, om, ze, Phi = simple
    assert np.allclose(om, [3.1210, 2.1598, 0.7708], atol=6e-5)
    assert np.allclose(ze, [0.0156, 0.0108, 0.0039], atol=6e-5)
    # Ex 2.2 modal matrix (sign convention: first entry positive)
    assert np.allclose(Phi, [[0.5910, 0.7370, 0.3280], [-0.7370, 0.3280, 0.5910],
                             [0.3280, -0.5910, 0.7370]], atol=6e-5)


def test_ex29_modal_form2_matrices(simple):
    *_, sys, om, ze, Phi = simple
    # Ex 2.9 C (rows: displacement m1, velocity m1, velocity m3), first state of each block
    C = np.asarray(sys.C)
    assert np.allclose(np.abs(C[0, 0::2]), [0.1894, 0.3412, 0.4255], atol=6e-5)
    assert np.allclose(np.abs(C[1, 0::2]), [0.0092, 0.0080, 0.0013], atol=6e-5)
    A = np.asarray(sys.A)
    # exact (2.41) with the errata sign: A(2,1) block entry = -ω + ζ²ω (Ex 2.9: -3.1203)
    assert np.isclose(A[1, 0], -om[0] + ze[0] ** 2 * om[0])
    assert np.isclose(A[1, 0], -3.1203, atol=1e-4)
    # the form-2 model is a similarity transform of the nodal model: same transfer function
    M, D, K = simple[:3]
    gn = nodal_ss(M, D, K, BO, COQ, COV)
    for w in (0.5, 2.0, 3.1):
        assert np.allclose(gn(1j * w), sys(1j * w), rtol=1e-9, atol=1e-12)


def test_ex42_ex43_hsv(simple):
    sys = simple[3]
    g = np.sort(hsv(sys))
    assert np.allclose(g[:5], [1.1756, 1.1794, 6.3575, 6.3735, 56.5110], rtol=2e-5, atol=1e-4)
    w, z, ga = hsv_approx(sys)
    # (4.46) with the full output gains (REFERENCES: 0.7020, 1.0044, 0.9120)
    assert np.allclose(np.sort(ga), [1.1817, 6.3627, 56.5585], rtol=3e-4)


def test_ex47_almost_balanced(simple):
    *_, om, ze, Phi = simple
    ab = almost_balanced_second_order(om, ze, (Phi.T @ BO)[:, None], COQ @ Phi, COV @ Phi, Phi)
    assert np.allclose(ab["r"], [0.6836, 0.7671, 0.8989], atol=1e-4)
    assert np.allclose(ab["gain"], [0.4798, 0.7705, 0.8198], atol=1e-4)
    assert np.allclose(np.abs(ab["Phi_ab"][:, 0]), [0.4040, 0.5038, 0.2242], atol=1e-4)
    # state-space almost-balanced form: grammians ≈ equal and ≈ Γ (Ex 4.6)
    sab, r, gains = almost_balanced_modal(simple[3])
    Wc, Wo = gram(sab, "c"), gram(sab, "o")
    assert np.allclose(np.diag(Wc), np.diag(Wo), rtol=0.02)
    assert np.allclose(np.sort(np.diag(Wc))[::2], [1.1817, 6.3627, 56.5585], rtol=0.01)


def test_table41_single_output_and_20094():
    M, D, K = three_mass(k=(3, 3, 3, 0), alpha_k=0.01)
    g = nodal_ss(M, D, K, BO, None, np.array([[1.0, 0, 0]]))
    assert np.allclose(hsv(g), [20.342, 20.340, 4.677, 4.671, 0.991, 0.986], rtol=6e-4)
    gd = hsv(control.c2d(g, 0.7, "zoh"))
    assert np.allclose(gd, [20.138, 20.094, 4.324, 4.225, 0.848, 0.785], rtol=6e-4)
    assert abs(gd[1] - 20.009) > 0.05          # the printed 20.009 is a typo
    assert np.allclose(hsv(control.c2d(g, 0.02, "zoh")),
                       [20.342, 20.340, 4.677, 4.670, 0.991, 0.986], rtol=8e-4)
    # (4.83)-(4.84): discrete ≈ k_i × continuous, k from the closed form
    sys = modal_from_nodal(M, D, K, BO, None, np.array([[1.0, 0, 0]]), form=2)[0]
    w, k, gda = hsv_approx_discrete(sys, 0.7)
    assert np.allclose(np.sort(gda)[::-1], gd[::2], rtol=0.05)


def test_ex412_discrete_hsv_and_freq_limited():
    M, D, K = three_mass(k=(3, 3, 3, 0), alpha_k=0.001)
    gd = control.c2d(nodal_ss(M, D, K, BO, None, np.array([[1.0, 0, 0]])), 0.01, "zoh")
    h = hsv(gd)
    assert np.allclose(h[::2], [203.40, 46.69, 9.95], rtol=3e-4)
    # full band [0, π/Δt] gives the full grammian (4.124)-(4.126)
    Wc = gram(gd, "c")
    assert np.allclose(gram_freq_limited(gd, (0.0, np.pi / 0.01), "c"), Wc, rtol=1e-8,
                       atol=1e-8 * np.abs(Wc).max())
    # a band below the first mode (0.77 rad/s) captures far less than one containing it
    lo = np.trace(gram_freq_limited(gd, 0.5, "c"))
    hi = np.trace(gram_freq_limited(gd, 1.0, "c"))
    assert lo < 0.2 * hi


def test_freq_limited_continuous_vs_quadrature():
    A = np.array([[-0.3, 2.0], [-2.0, -0.3]])
    g = control.ss(A, [[0.0], [1.0]], [[1.0, 0.5]], [[0.0]])
    w1, w2 = 1.0, 3.0
    I = np.eye(2)

    def integrand(nu):
        H = np.linalg.inv(1j * nu * I - A) @ np.array([[0.0], [1.0]])
        return (H @ H.conj().T).real

    ref = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            ref[i, j] = 2 * si.quad(lambda nu: integrand(nu)[i, j], w1, w2, limit=200)[0]
    ref /= 2 * np.pi
    assert np.allclose(gram_freq_limited(g, (w1, w2), "c"), ref, rtol=1e-7, atol=1e-10)


def test_time_limited_grammians():
    M, D, K = three_mass(k=(10, 50, 50, 10), alpha_k=0.005, alpha_m=0.1)
    g = nodal_ss(M, D, K, BO, None, np.array([[0, 0, 1.0]]))
    Wc = gram(g, "c")
    W5 = gram_time_limited(g, 5.0, "c")
    A, B = np.asarray(g.A), np.asarray(g.B)
    ref = si.quad_vec(lambda t: sla.expm(A * t) @ B @ B.T @ sla.expm(A.T * t), 0, 5.0)[0]
    assert np.allclose(W5, ref, rtol=1e-7, atol=1e-10)
    assert np.allclose(gram_time_limited(g, 500.0, "c"), Wc, rtol=1e-8)
    # interval additivity and time-and-frequency limiting reduce to the plain cases
    assert np.allclose(gram_time_limited(g, (0, 2.0)) + gram_time_limited(g, (2.0, 5.0)), W5)
    assert np.allclose(gram_time_freq_limited(g, 500.0, 1e7, "c"), Wc, rtol=1e-6)
    gd = control.c2d(g, 0.1, "zoh")
    assert np.allclose(gram_finite_discrete(gd, 4000, "c"), gram(gd, "c"), rtol=1e-8)
    # unstable plant: Van Loan route agrees with quadrature
    Au = A + 0.2 * np.eye(6)
    gu = control.ss(Au, B, g.C, g.D)
    ref = si.quad_vec(lambda t: sla.expm(Au * t) @ B @ B.T @ sla.expm(Au.T * t), 1.0, 3.0)[0]
    assert np.allclose(gram_time_limited(gu, (1.0, 3.0), "c"), ref, rtol=1e-7, atol=1e-10)


def test_ex51_h2_norm():
    M, D, K = three_mass(m=(11, 5, 10), k=(10, 50, 55, 10), alpha_k=0.01)
    sys = modal_from_nodal(M, D, K, np.array([1.0, 2.0, -5.0]), np.array([[2.0, -2.0, 3.0]]),
                           None, form=2)[0]
    assert np.isclose(h2norm(sys), 2.0141, rtol=1e-4)
    mn = modal_norms(sys)
    # modal norms "determined from the transfer function" in the book: within 2 %
    assert np.allclose(mn["h2"], [1.9399, 0.3152, 0.4405], rtol=0.02)
    # additivity (5.25)
    assert np.isclose(np.sqrt(np.sum(mn["h2"] ** 2)), h2norm(sys), rtol=5e-3)
    # Ex 5.2: mode-1 H∞ is ≈31.4 (the printed 18.92 comes from a coarse grid)
    assert np.isclose(mn["hinf"][0], 31.4, rtol=2e-3)
    # corrected (5.24): ‖Gi‖∞ ≅ ‖Gi‖₂/√(ζiωi) and ≅ 2‖Gi‖h, exact modal norms
    assert np.allclose(mn["hinf"] * np.sqrt(mn["zeta"] * mn["omega"]) / mn["h2"], 1.0, rtol=0.02)
    assert np.allclose(mn["hinf"] / (2 * mn["hankel"]), 1.0, rtol=0.03)
    ma = modal_norms_approx(sys)
    assert np.allclose(ma["h2"], mn["h2"], rtol=0.01)


def test_modal_h2_sanity_value():
    w, z = 2.0, 0.1
    g = control.ss(control.tf([w * w], [1, 2 * z * w, w * w]))
    assert np.isclose(h2norm(g), np.sqrt(w / (4 * z)), rtol=1e-10)
    assert np.isclose(h2norm(g), 2.2361, atol=1e-4)
    gd = control.c2d(g, 0.01, "zoh")
    # discrete H2 of the ZOH-sampled system ≈ √Δt × continuous H2
    assert np.isclose(h2norm(gd) / np.sqrt(0.01), np.sqrt(w / (4 * z)), rtol=0.01)


def test_truss_corrected_stiffness():
    M, K = truss_2d()
    Mp, Kp = truss_2d_printed(corrected=True)
    # the printed 1.333e6 is 4e6/3: agreement to the printed digits
    assert np.allclose(K, Kp, rtol=0, atol=400.0)
    assert np.allclose(K, K.T)
    assert np.linalg.eigvalsh(K).min() > 0
    Kbad = truss_2d_printed(corrected=False)[1]
    assert not np.allclose(Kbad, Kbad.T) or np.linalg.eigvalsh(0.5 * (Kbad + Kbad.T)).min() < 0


def test_ex62_truss_hinf_and_modal_reduction():
    M, K = truss_2d()
    Bo = np.zeros((16, 2))
    Bo[truss_2d_dof(9, "y"), 0] = Bo[truss_2d_dof(10, "y"), 1] = 1.0
    Cov = np.zeros((2, 16))
    Cov[0, truss_2d_dof(4, "x")] = Cov[1, truss_2d_dof(5, "x")] = 1.0
    sys = modal_from_nodal(M, 1e-5 * K, K, Bo, None, Cov, form=2)[0]
    g, w = hinfnorm(sys, return_frequency=True)
    assert np.isclose(g, 1.6185, rtol=1e-4)
    # independent check: python-control's (slycot-backed) linfnorm
    assert np.isclose(g, control.linfnorm(sys)[0], rtol=1e-6)
    sr, info = modal_truncation(sys, threshold=0.01)
    assert len(info["kept"]) == 3
    err = reduction_error(sys, sr)["hinf"]
    # (6.12): the error is about the largest truncated modal norm; bound (6.11)
    assert np.isclose(err, info["err_hinf_est"], rtol=0.05)
    assert err <= info["err_hinf_bound"] * (1 + 1e-9)


def test_balanced_truncation_error_bound():
    M, D, K = three_mass(m=(11, 5, 10), k=(10, 50, 55, 10), alpha_k=0.01)
    sys = nodal_ss(M, D, K, np.array([1.0, 2.0, -5.0]), np.array([[2.0, -2.0, 3.0]]))
    sb, g, R = balreal(sys)
    assert np.allclose(gram(sb, "c"), np.diag(g), atol=1e-8 * g[0])
    assert np.allclose(gram(sb, "o"), np.diag(g), atol=1e-8 * g[0])
    assert np.isclose(hankelnorm(sys), g[0])
    for k in (2, 4):
        sr, info = balanced_truncation(sys, k)
        e = reduction_error(sys, sr)["hinf"]
        assert e <= info["bound"] * (1 + 1e-9)
        assert e >= g[k] * (1 - 1e-6)    # lower bound: the first truncated HSV
    with pytest.raises(SynthesisError):
        balanced_truncation(sys, 0)


def test_modal1_modal2_general_and_real_poles():
    rng = np.random.default_rng(3)
    # a plant with complex and real poles (the printed modal1 fails on real poles)
    A = np.diag([-1.0, -5.0])
    A = sla.block_diag(A, [[-0.1, 3.0], [-3.0, -0.1]], [[-0.05, 1.0], [-1.0, -0.05]])
    T = rng.standard_normal((6, 6))
    Ag = T @ A @ np.linalg.inv(T)
    B = rng.standard_normal((6, 1))
    C = rng.standard_normal((2, 6))
    for fn, form in ((modal1, 1), (modal2, 2)):
        R, Am, Bm, Cm = fn(Ag, B, C)
        assert np.allclose(np.linalg.inv(R) @ Ag @ R, Am, atol=1e-9)
        assert np.allclose(np.linalg.inv(R) @ B, Bm, atol=1e-9)
        assert np.allclose(C @ R, Cm, atol=1e-9)
        # correction step: the first entry of each 2×2 B block is zero
        blocks = [b for b in mode_blocks(Am) if b.size == 2]
        assert len(blocks) == 2 and len(mode_blocks(Am)) == 4
        for b in blocks:
            i = b[0]
            assert abs(Bm[i, 0]) < 1e-9 * np.abs(Bm).max()
            blk = Am[i:i + 2, i:i + 2]
            w = np.abs(np.linalg.eigvals(blk))[0]
            if form == 1:
                assert abs(blk[0, 0]) < 1e-9 and np.isclose(blk[0, 1], w) and np.isclose(blk[1, 0], -w)
            else:
                assert np.isclose(blk[0, 0], blk[1, 1]) and np.isclose(blk[0, 1], -blk[1, 0])
        g0 = control.ss(Ag, B, C, 0)
        g1 = control.ss(Am, Bm, Cm, 0)
        assert np.allclose(g0(0.7j), g1(0.7j))


def test_modal_form_transfer_functions_agree():
    om, ze = np.array([1.0, 4.0]), np.array([0.02, 0.05])
    Bm = np.array([[0.3], [0.7]])
    Cq, Cv = np.array([[1.0, 0.4]]), np.array([[0.2, -0.5]])
    gs = [modal_ss(om, ze, Bm, Cq, Cv, form=f) for f in (1, 2, 3)]
    for s in (0.3j, 1.0j, 4.0j):
        v = [g(s) for g in gs]
        assert np.allclose(v[0], v[1]) and np.allclose(v[0], v[2])
    g2a = modal_ss(om, ze, Bm, Cq, Cv, form=2, exact=False)
    assert not np.allclose(g2a(1.0j), gs[0](1.0j), rtol=1e-6)   # (2.42) drops ζ²


def test_beam_and_antenna_models():
    M, K = clamped_beam(n_el=20, lumped=False)
    lam = np.sqrt(sla.eigh(K, M, eigvals_only=True))
    # transverse clamped–clamped: ω1 = 22.373 √(EI/(ρA L⁴))
    w1 = 22.373 * np.sqrt(2.1e11 * 1e-9 / (7850 * 1e-4))
    assert np.isclose(np.sort(lam)[0], w1, rtol=2e-3)
    A, B, C = dsn_antenna()
    assert np.all(np.linalg.eigvals(A).real <= 1e-12)
    assert np.any(np.linalg.eigvals(dsn_antenna(fixed=False)[0]).real > 0)


def test_ex71_ex72_placement_indices():
    """Ex 7.2 (100-element clamped–clamped beam, per-mode normalized indices, REFERENCES:
    lobes ±1–2 nodes) and Ex 7.1 (2D truss accelerometers {4y, 5y, 9y, 10y})."""
    from flexgage.examples.gawronski_placement import run

    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        res = run(Path(d))
    for v in res["values"]:
        c, p = v["computed"], v["published"]
        if isinstance(p[0], str):
            assert c == p, v["key"]
        else:
            assert len(c) == len(p), v["key"]
            assert np.all(np.abs(np.array(c) - np.array(p)) <= 1), v["key"]


def test_modal_norm_matrix_matches_block_norms():
    om, ze = np.array([1.0, 3.0]), np.array([0.01, 0.02])
    Bm = np.array([[0.5], [0.2]])
    Cv = np.array([[0.3, 0.7]])
    sys = modal_ss(om, ze, Bm, None, Cv, form=2)
    ex = modal_norms(sys)
    for norm in ("h2", "hinf"):
        g = modal_norm_matrix(om, ze, np.abs(Bm[:, 0]), np.abs(Cv[0]), norm)[:, 0]
        assert np.allclose(g, ex[norm], rtol=0.03)


def test_ex63_to_66_limited_interval_reduction():
    """§6.3: modes retained by time/frequency-limited Hankel singular values."""
    from synthesis.textbook.reduction import limited_modal_truncation, modal_hsv_limited

    M, D, K = three_mass(m=(11, 5, 10), k=(10, 50, 55, 10), alpha_k=0.01)
    s1 = modal_from_nodal(M, D, K, np.array([1.0, 2.0, -5.0]), np.array([[2.0, -2.0, 3.0]]),
                          None, form=1)[0]
    lam = np.sort_complex(np.linalg.eigvals(np.asarray(s1.A)))
    lam = lam[lam.imag > 0][np.argsort(lam[lam.imag > 0].imag)]
    assert np.allclose(lam, [-0.0038 + 0.8738j, -0.0297 + 2.4374j, -0.1313 + 5.1217j], atol=6e-5)
    for kw, k, kept in ((dict(t=(0, 8)), 2, [0, 2]), (dict(t=(10, 18)), 2, [0, 1]),
                        (dict(band=(0, 3.2)), 2, [0, 1]), (dict(band=(1.5, 3.2)), 1, [1]),
                        (dict(t=(0, 8), band=(0, 3.2)), 2, [0, 1])):
        sr, kk, g = limited_modal_truncation(s1, k, **kw)
        assert kk.tolist() == kept, kw
        assert sr.nstates == 2 * k
    # without limits: the ordinary modal HSVs ≈ (4.46)
    assert np.allclose(np.sort(modal_hsv_limited(s1)), np.sort(hsv_approx(s1)[2]), rtol=0.05)
    # Ex 6.4: unstable plant, time-limited grammians over [0, 8] exist
    Mu, Du, Ku = three_mass(m=(11, 5, 10), k=(10, 50, 55, 10), alpha_k=-0.006)
    su = modal_from_nodal(Mu, Du, Ku, np.array([1.0, 2.0, -5.0]), np.array([[2.0, -2.0, 3.0]]),
                          None, form=1)[0]
    lam = np.linalg.eigvals(np.asarray(su.A))
    assert np.allclose(np.sort(lam[lam.imag > 0].real), [0.0023, 0.0178, 0.0787], atol=6e-5)
    assert np.all(np.isfinite(modal_hsv_limited(su, t=(0, 8))))


def test_cross_check_against_python_control_and_core():
    """Independent implementations: python-control (slycot) HSVs and linfnorm, and the
    LTI core's norms."""
    import synthesis

    M, D, K = three_mass(m=(11, 5, 10), k=(10, 50, 55, 10), alpha_k=0.01)
    g = nodal_ss(M, D, K, np.array([1.0, 2.0, -5.0]), np.array([[2.0, -2.0, 3.0]]))
    assert np.allclose(hsv(g), control.hankel_singular_values(g), rtol=1e-7)
    gd = control.c2d(g, 0.05, "zoh")
    assert np.isclose(hinfnorm(gd), control.linfnorm(gd)[0], rtol=1e-6)
    assert np.isclose(hinfnorm(g), synthesis.hinfnorm(g)[0], rtol=1e-5)
    assert np.isclose(h2norm(g), synthesis.h2norm(g), rtol=1e-8)


def test_ex49_ex410_limited_hsv_system():
    """Ex 4.9–4.11 system: frequencies 2.55, 7.74, 12.38 rad/s (printed truncated to 2
    decimals, hence atol 0.01); limited HSVs rise to the stationary ones (Figs 4.7–4.8)."""
    from synthesis.textbook.reduction import modal_hsv_limited

    M, D, K = three_mass(k=(10, 50, 50, 10), alpha_k=0.005, alpha_m=0.1)
    s9, om, ze, _ = modal_from_nodal(M, D, K, BO, None, np.array([[0.0, 0, 1.0]]), form=1)
    assert np.allclose(om, [2.55, 7.74, 12.38], atol=0.01)
    full = modal_hsv_limited(s9)
    prev = np.zeros(3)
    for t in (0.5, 2.0, 8.0, 25.0):
        g = modal_hsv_limited(s9, t=t)
        assert np.all(g >= prev - 1e-12) and np.all(g <= full * (1 + 1e-9))
        prev = g
    assert np.allclose(modal_hsv_limited(s9, t=200.0), full, rtol=1e-6)
    # a band that stops below mode i misses most of that mode
    g = modal_hsv_limited(s9, band=5.0)
    assert g[0] > 0.95 * full[0] and g[2] < 0.2 * full[2]


def test_clear_errors():
    Mp, Kbad = truss_2d_printed(corrected=False)
    with pytest.raises(SynthesisError, match="K is indefinite"):
        modal_parameters(Mp, 0.5 * (Kbad + Kbad.T))
    with pytest.raises(SynthesisError, match="not asymptotically stable"):
        gram(control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]]), "c")
    with pytest.raises(SynthesisError, match="kind"):
        gram(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), "x")
    with pytest.raises(SynthesisError, match="rigid-body"):
        modal_ss([0.0, 1.0], [0.0, 0.01], [[1.0], [1.0]], [[1.0, 1.0]])
    with pytest.raises(SynthesisError, match="3 masses"):
        three_mass(m=(1, 1))
    with pytest.raises(SynthesisError, match="node 1"):
        truss_2d_dof(1, "x")


def test_ex23_beam_frequency_ratios_and_c2_mass():
    M, K = clamped_beam(n_el=15, length=150.0, E=2.1e7, rho=7.85e-6, area=1.0,
                        inertia=1 / 12, lumped=True)
    assert np.allclose(np.diag(M)[:3], 1e-4 * np.array([0.7850, 0.7850, 6.5417]), rtol=1e-4)
    lam, V = sla.eigh(K, M)
    wb = np.sqrt(lam)[np.sum(V[1::3] ** 2, 0) / np.sum(V**2, 0) > 0.5][:4]
    # printed to 3-4 digits: ratios within 0.1 %
    assert np.allclose(wb / wb[0], np.array([72.6, 198.8, 386.0, 629.7]) / 72.6, rtol=1e-3)
