"""Oldham's approximation (eqs. 29/30/32) vs the exact cost, and its validity measure (28);
observability criteria (eqs. 26, 33-34); invariance of J to a rotation of the model frame."""

import numpy as np
import pytest
import scipy.linalg as sl

from placement.approx import oldham_cost, oldham_mdiag, validity, validity_spacing
from placement.candidates import candidate_set, gage_rows
from placement.lqg import lqg_cost
from placement.model import ModalPlant, plant_from_modal
from placement.observability import gramian, obs_closed_form, obs_min_eig
from placement.synthetic import synthetic_modal_data

OM = 2 * np.pi * np.array([5e3, 9e3])


def _plant(v):
    return ModalPlant(OM, [0.02, 0.02], [1.0, 0.6], (OM**2)[:, None], w=1e-7, v=v)


def test_place_approx_agrees_when_28_small_and_diverges_when_large():
    c = np.array([[1e-3, 7e-4]])
    rho, err = [], []
    for v in (1e-6, 1e-8, 1e-10, 1e-12, 1e-14, 1e-16):
        p = _plant(v)
        J = lqg_cost(p, c).J[0]
        rho.append(validity(p, c)[0])
        err.append((oldham_cost(p, c)[0] - J) / J)
    rho, err = np.array(rho), np.array(err)
    # (28) small: agreement within 1 %; the residual is the neglected damping coupling
    assert np.all(np.abs(err[rho < 0.05]) < 0.01)
    # at rho ~ 0.3 (the paper's 0.16 regime) still within 10 %
    assert abs(err[3]) < 0.1
    # (28) violated: the approximation overestimates the cost, increasingly (Table 2's sign)
    assert np.all(err[rho > 2] > 0.5)
    assert np.all(np.diff(err[rho > 0.2]) > 0)


def test_place_mdiag_approx_overestimates_like_table2():
    p = _plant(1e-13)
    c = np.array([[1e-3, 7e-4]])
    ex = lqg_cost(p, c).m_diag[0]
    ap = oldham_mdiag(p, c)[0]
    assert np.all(ap > ex) and np.all(ap < 1.5 * ex)


def test_place_undamped_limit_eq29():
    p = ModalPlant(OM, [1e-6, 1e-6], [1.0, 0.6], (OM**2)[:, None], w=1e-7, v=1e-8)
    c = np.array([[1e-3, 7e-4]])
    np.testing.assert_allclose(oldham_mdiag(p, c, damped=False), oldham_mdiag(p, c), rtol=1e-3)
    # eq. 29 closed form: sqrt(sum b^2) omega sqrt(w v) / |c|
    np.testing.assert_allclose(oldham_mdiag(p, c, damped=False)[0], 1.0 * OM * np.sqrt(1e-15) / c[0], rtol=1e-12)


def test_place_validity_spacing_grows_for_close_modes():
    c = np.array([[1e-3, 7e-4]])
    s = []
    for df in (0.5, 0.1, 0.01):
        om = 2 * np.pi * np.array([5e3, 5e3 * (1 + df)])
        s.append(validity_spacing(ModalPlant(om, [0.02, 0.02], [1, 1], (om**2)[:, None], w=1e-7, v=1e-12), c)[0])
    assert s[0] < s[1] < s[2]


def test_place_gramian_against_scipy_and_closed_form():
    p = ModalPlant([3.0, 11.0, 30.0], [0.01, 0.02, 0.01], [1, 1, 1], [[1.0], [2.0], [3.0]], w=1.0, v=1.0)
    rows = np.array([[0.5, -2.0, 1.0], [1.0, 1.0, 1.0]])
    Q = gramian(p, rows, normalization="mass")
    for k in range(2):
        C = p.C(rows[k : k + 1])
        np.testing.assert_allclose(Q[k], sl.solve_continuous_lyapunov(p.A().T, -C.T @ C), rtol=1e-10, atol=1e-12)
        assert obs_min_eig(p, rows, normalization="mass")[k] == pytest.approx(np.linalg.eigvalsh(Q[k])[0], rel=1e-10)
    # eq. 33 for lightly damped, well separated modes of comparable gramian contribution
    np.testing.assert_allclose(obs_closed_form(p, rows[1:], "mass"), obs_min_eig(p, rows[1:], "mass"), rtol=0.05)
    # the off-track weighted variant is independent of the mode normalization
    a = np.array([3.0, -0.2, 10.0])
    q1 = obs_min_eig(p, rows, normalization="offtrack")
    q2 = obs_min_eig(p.scaled(a), rows * a, normalization="offtrack")
    np.testing.assert_allclose(q2, q1, rtol=1e-9)


def _rotate_strain(s, phi):
    """Tensor rotation of (ex, ey, gxy) to axes rotated by phi about z."""
    ex, ey, g = s[..., 0], s[..., 1], s[..., 2]
    c, si = np.cos(phi), np.sin(phi)
    exr = ex * c * c + ey * si * si + g * si * c
    eyr = ex * si * si + ey * c * c - g * si * c
    gr = 2 * (ey - ex) * si * c + g * (c * c - si * si)
    return np.stack([exr, eyr, gr], axis=-1)


def test_place_cost_invariant_to_model_frame_rotation():
    md = synthetic_modal_data(n_modes=4, nx=10, ny=3, seed=2)
    p = plant_from_modal(md)
    phi = 30.0
    theta = np.arange(0.0, 180.0, 10.0)
    J = lqg_cost(p, gage_rows(md.strain_top, theta, 60.0)).J
    Jr = lqg_cost(p, gage_rows(_rotate_strain(md.strain_top, np.deg2rad(phi)), theta - phi, 60.0)).J
    np.testing.assert_allclose(Jr, J, rtol=1e-9)
    # and the candidate map is the same up to the angle shift
    cs = candidate_set(md, regions=["hinge"], theta_deg=theta)
    assert cs.shape == (2, int((md.element_region == "hinge").sum()), theta.size)


def test_place_approx_fails_for_close_correlated_modes_even_when_28_small():
    # condition (27): two close modes driven by the same disturbance are correlated in the
    # open loop; eq. 32 keeps only the diagonal of M, so even a useless gage ((28) ~ 0)
    # shows the error of the diagonal open-loop covariance
    from placement.lqg import Eigenbasis

    om = 2 * np.pi * np.array([12.7e3, 13.4e3])
    p = ModalPlant(om, [0.02, 0.02], [-1.5, 3.9], (om**2)[:, None], w=1e-7, v=1e-6)
    c = np.array([[1e-3, 7e-4]])
    assert validity(p, c)[0] < 1e-3
    eb = Eigenbasis.of(p)
    diag_err = np.diag(eb.P0)[0::2] @ p.offtrack**2 / eb.J0 - 1
    J = lqg_cost(p, c).J[0]
    err = oldham_cost(p, c)[0] / J - 1
    assert abs(diag_err) > 0.1
    assert err == pytest.approx(diag_err, rel=0.02)
    # widely spaced modes with the same data: the diagonal is enough
    om2 = 2 * np.pi * np.array([5e3, 13.4e3])
    p2 = ModalPlant(om2, [0.02, 0.02], [-1.5, 3.9], (om2**2)[:, None], w=1e-7, v=1e-6)
    assert abs(oldham_cost(p2, c)[0] / lqg_cost(p2, c).J[0] - 1) < 0.02


@pytest.mark.parametrize("path", ["numpy", "auto"])
def test_place_gramian_min_eig_graded_matches_80_digits(path, monkeypatch):
    # a gage that barely sees two of four modes: cond(Q) ~ 1e15, where an eigensolver on Q
    # itself (absolute error eps ||Q||) is off by ~1e-3 relative in lambda_min; the graded
    # formulation keeps ~1e-13 relative (reference: the same Q in 80-digit arithmetic), on
    # numpy's eigvalsh and on the compiled kernel (placement.top_eig; auto = numba if installed)
    import mpmath as mp

    from placement.top_eig import ENV_VAR, compiled_available

    if path == "auto" and not compiled_available():
        pytest.skip("numba (the fast extra) not installed")
    monkeypatch.setenv(ENV_VAR, path)

    p = ModalPlant([3.0, 11.0, 30.0, 31.0], [0.01, 0.02, 0.01, 0.015], [1, 1, 1, 1], [[1.0], [2.0], [3.0], [1.0]], w=1.0, v=1.0)
    rows = np.array([[1.0, 1e-7, 0.5, 1e-4], [0.3, -2.0, 1.0, 0.7], [1.0, 0.0, 0.5, 0.2]])
    Q = gramian(p, rows, normalization="mass")
    got = obs_min_eig(p, rows, normalization="mass")
    mp.mp.dps = 80
    for k in range(2):
        ref = float(min(mp.eigsy(mp.matrix(Q[k].tolist()), eigvals_only=True)))
        assert got[k] == pytest.approx(ref, rel=1e-12)
    assert np.linalg.cond(Q[0]) > 1e14
    assert got[2] == 0.0  # no gain on mode 2: the gramian is singular
