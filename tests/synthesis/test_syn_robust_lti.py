"""LTI robust design over real δ on modal frequencies (synthesis.robust_lti): the multi-model
cost of a generalized plant is its H2 norm, and on the bundled suspension the structured
route's certificate and the multi-model design are both confirmed on a dense δ grid."""

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import trapezoid

from synthesis.periodic import PeriodicSS, periodic_h2syn, periodic_lft
from synthesis.robust_lti import compare_routes, generalized_cost


def test_generalized_cost_is_the_closed_loop_h2_norm():
    """Σ weight·v^H M v / |P_c|² on a fine grid equals the exact H2 norm² of the closed loop
    (periodic Lyapunov, N = 1) of a random generalized plant with 2 controls and its H2
    controller, within the quadrature error (1e-4 relative)."""
    rs = np.random.default_rng(4)
    n, nw, nu, nz = 5, 3, 2, 2
    G = ct.drss(n, nz + 1, nw + nu)
    A = np.asarray(G.A) * 0.9
    B = rs.standard_normal((n, nw + nu))
    C = rs.standard_normal((nz + 1, n))
    D = np.zeros((nz + 1, nw + nu))
    D[:nz, nw:] = rs.standard_normal((nz, nu))          # z sees u
    D[nz:, :nw] = rs.standard_normal((1, nw))           # y sees noise
    P = ct.ss(A, B, C, D, 1.0)
    Pp = PeriodicSS([A], [B], [C], [D], 1.0)
    K, CL, cost = periodic_h2syn(Pp, 1, nu)
    theta = np.linspace(1e-6, math.pi, 20001)
    Gyu, M = generalized_cost(P, nz, nu, theta)
    Kmm = ct.ss(K.A[0], K.B[0], -K.C[0], -K.D[0], 1.0)
    z = np.exp(1j * theta)
    Kf = np.array([np.asarray(Kmm(zz)).reshape(-1) for zz in z])            # (nθ, p)
    Gf = np.array([np.asarray(Gyu(zz)).reshape(-1) for zz in z])
    v = np.hstack([np.ones((theta.size, 1)), Kf])
    f = np.real(np.einsum("ka,kab,kb->k", np.conj(v), M, v)) / np.abs(1 + np.sum(Gf * Kf, axis=1)) ** 2
    J = trapezoid(f, theta) / math.pi
    assert J == pytest.approx(periodic_lft(Pp, K, 1, nu).l2seminorm() ** 2, rel=1e-4)
    assert J == pytest.approx(cost ** 2, rel=1e-4)


@pytest.fixture(scope="module")
def modal():
    import fem
    import meshes
    from fem.modal_analysis import modal_analysis

    return modal_analysis(fem.suspension_model(meshes.default_suspension()), n=8, damping=0.02).to_modal_data()


def test_structured_and_multimodel_routes_on_a_dense_delta_grid(modal):
    """Modes 4 and 5 at ±2 %: the structured (Theorem 5, D-scalings) controller's guaranteed
    cost bounds its cost on every point of a 21×21 δ grid, the multi-model design (5 vertex
    models) lowers the worst vertex cost, and both are stable on the whole grid."""
    out = compare_routes(modal, freq_uncertainty=0.02, n_grid=21)
    s, m = out["structured"], out["multimodel"]
    assert s["certified"] and s["grid"]["all_stable"] and m["grid"]["all_stable"]
    assert s["grid"]["n_points"] == 441
    assert s["grid"]["worst_total"] <= s["guaranteed_total"]
    assert s["grid"]["max_spectral_radius"] < 1.0 and m["grid"]["max_spectral_radius"] < 1.0
    assert m["vertices_worst_total"] < s["vertices_worst_total"]
    # the design's grid quadrature of the vertex costs is the exact H2 norm within 1 %
    assert m["design_worst_cost_grid"] == pytest.approx(m["vertices_worst_total"], rel=0.01)


@pytest.mark.parametrize("dt", [1.0, 0.5, True])
def test_frequency_response_of_a_discrete_system_with_unit_step(dt):
    """synthesis.multimodel.frequency_response at dt = 1.0 is discrete (it was evaluated as a
    continuous system: ``1.0 in (None, 0, True)`` is true) — against python-control."""
    from synthesis.multimodel import frequency_response

    np.random.seed(2)
    G = ct.drss(4, 2, 3)
    G = ct.ss(G.A, G.B, G.C, G.D, dt)
    step = 1.0 if dt is True else dt
    om = np.linspace(0.01, math.pi / step, 50)
    ref = np.array([np.asarray(G(np.exp(1j * w * step))) for w in om])
    assert np.allclose(frequency_response(G, om), ref, rtol=1e-9, atol=1e-12)
