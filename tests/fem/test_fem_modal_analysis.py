"""modal_analysis / ModalData: flexible modes only, off-track at an offset head point, VCM
gain vs a direct base-rotation solve, disturbance patterns, free models."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from _fem_modal_helpers import plate_model

from fem.assembly import full_matrices
from fem.errors import FemError
from fem.modal_analysis import PointForce, Pressure, modal_analysis


def _strip(nx=8, ny=1):
    # steel strip 20 mm x 2 mm x 0.1 mm clamped at x = 0 (y bending is in-plane)
    return plate_model(nx, ny, a=0.02, b=0.002, t=1e-4, E=193e9, nu=0.3, rho=7900.0)


def _tip_head(model):
    X = model.mesh.nodes
    tip = int(np.flatnonzero((X[:, 0] == X[:, 0].max()) & (X[:, 1] == 0))[0])
    model.head_node = tip
    model.head_point = X[tip] + np.array([0.0, 0.0, -5e-4])  # below the sheet: twist moves it in y
    model.pivot = np.array([-0.01, 0.001, 0.0])
    return tip


def test_offtrack_and_vcm_gain_against_direct_base_rotation():
    model = _strip()
    _tip_head(model)
    ndof = 6 * (model.mesh.n_nodes - 2)
    ma = modal_analysis(model, n=ndof, damping=0.0)  # every mode: superposition is exact
    md = ma.to_modal_data()
    assert md.n_modes == ndof and ma.n_rigid == 0
    # direct: prescribed rotation psi of the supports, (K - w^2 M) q = -T^T (Kf - w^2 Mf) u_s
    Kf, Mf, _ = full_matrices(model)
    T = ma.system.T
    X = model.mesh.nodes
    p = model.pivot
    r = np.zeros((len(X), 6))
    r[:, 0], r[:, 1], r[:, 5] = -(X[:, 1] - p[1]), X[:, 0] - p[0], 1.0
    sup = np.zeros((len(X), 6), bool)
    sup[model.supports[0].nodes] = True
    u_s = np.where(sup, r, 0.0).ravel()
    head, hp = model.head_node, model.head_point
    rigid_head_y = hp[0] - p[0]  # y of the head point in the rigid rotation, per rad
    for f_hz in (0.3 * md.frequencies_hz[0], 1.7 * md.frequencies_hz[1]):
        w = 2 * np.pi * f_hz
        A = (ma.system.K - w * w * ma.system.M).tocsc()
        q = spla.spsolve(A, -(T.T @ ((Kf - w * w * Mf) @ u_s)))
        U = (T @ q + u_s).reshape(-1, 6)
        y_abs = U[head, 1] + np.cross(U[head, 3:], hp - X[head])[1]
        y_rel = y_abs - rigid_head_y
        # modal: q_i'' + w_i^2 q_i = b_i psi'', psi'' = -w^2 psi (psi = 1)
        y_modal = np.sum(md.offtrack * md.vcm_gain * (-w * w) / (md.omega**2 - w * w))
        assert y_modal == pytest.approx(y_rel, rel=1e-7)


def test_vcm_gain_reuses_the_assembly(monkeypatch):
    """The model is assembled once: the VCM gain uses the unreduced matrices the assembly kept
    (System.full), with the same gains as from a fresh assembly."""
    import fem.assembly as fa
    import fem.modal_analysis as fma

    model = _strip()
    _tip_head(model)
    calls = []
    real = fa.full_matrices
    monkeypatch.setattr(fa, "full_matrices", lambda m: calls.append(1) or real(m))
    monkeypatch.setattr(fma, "full_matrices", fa.full_matrices)
    ma = modal_analysis(model, n=6)
    md = ma.to_modal_data()
    assert len(calls) == 1 and ma.system.full is not None
    ma.system.full = None  # the fallback: assembled again, the same gains
    np.testing.assert_array_equal(ma.to_modal_data().vcm_gain, md.vcm_gain)
    assert len(calls) == 2


def test_head_point_offset_uses_the_rotation():
    model = _strip()
    tip = _tip_head(model)
    ma = modal_analysis(model, n=6)
    md = ma.to_modal_data()
    U = ma.nodal_shapes()
    expected = U[tip, 1] + 5e-4 * U[tip, 3]  # u_y + (theta x r)_y, r = (0, 0, -h)
    np.testing.assert_allclose(md.offtrack, expected, atol=1e-12 * np.abs(expected).max())
    assert md.disturbance_names == ["head_lateral_force"]
    np.testing.assert_allclose(md.disturbance_gain[:, 0], md.offtrack)
    assert md.meta["head_point"] == pytest.approx(model.head_point.tolist())
    assert md.meta["pivot"] == pytest.approx(model.pivot.tolist())
    assert md.strain_top.shape == (6, 8, 3) and md.element_region.tolist() == ["plate"] * 8


def test_pressure_and_point_force_patterns():
    model = plate_model(4, 4, a=1.0, b=1.0, t=0.01)
    ma = modal_analysis(model, n=4, disturbances={"windage": Pressure("plate"),
                                                  "tip": PointForce((0, 0, 1.0), node=24)})
    F = ma._load(Pressure("plate"))
    assert F[:, 2].sum() == pytest.approx(1.0) and np.allclose(F[:, [0, 1, 3, 4, 5]], 0)
    md = ma.to_modal_data()
    assert md.disturbance_names == ["windage", "tip"] and md.offtrack is None and md.vcm_gain is None
    U = ma.nodal_shapes()
    np.testing.assert_allclose(md.disturbance_gain[:, 1], U[24, 2, :], rtol=1e-12)
    np.testing.assert_allclose(md.disturbance_gain[:, 0], np.einsum("n,nm->m", F[:, 2], U[:, 2, :]),
                               rtol=1e-10, atol=1e-12)  # torsion mode: zero by symmetry
    with pytest.raises(FemError, match="no region"):
        modal_analysis(model, n=2, disturbances={"x": Pressure("nope")}).to_modal_data()


def test_free_plate_rigid_modes_dropped_from_modal_data():
    model = plate_model(6, 6, a=1.0, b=1.0, t=0.01, clamp=False)
    ma = modal_analysis(model, n=10, damping=0.01)
    assert ma.n_rigid == 6
    assert np.all(ma.frequencies_hz[:6] < 1e-3 * ma.frequencies_hz[6])
    md = ma.to_modal_data()
    assert md.n_modes == 4 and np.all(md.omega > 0) and np.all(md.zeta == 0.01)
    assert ma.zeta[:6].tolist() == [0.0] * 6


def test_pivot_without_supports_is_an_error():
    model = plate_model(3, 3, a=1.0, b=1.0, t=0.01, clamp=False)
    model.pivot = np.zeros(3)
    with pytest.raises(FemError, match="no supports"):
        modal_analysis(model, n=8).to_modal_data()
