"""Surface strain recovery (fem.surface_strain) and element geometry (fem.shell_geometry)."""

import numpy as np
import pytest
import scipy.sparse.linalg as sla
from fem_el_grids import STEEL, clamp, grid, mixed_model, rotation, shell_model

from fem import FemError, assemble, gage_strain, shell_geometry, surface_strain


def _solve(model, F):
    s = assemble(model)
    return s.expand(sla.spsolve(s.K.tocsc(), s.reduce_load(F)))


@pytest.mark.parametrize("kind", ["quad4", "tri3"])
def test_strip_under_end_moment_has_analytic_surface_strain(kind):
    # Uniform moment M on a free-edged strip is an exact constant-curvature plate state:
    # kappa_x = M / EI, kappa_y = -nu kappa_x (anticlastic), eps_top = +t/2 kappa, bottom = -top.
    # The edge moment is applied as consistent nodal moments (trapezoidal, the DKT/DKQ normal
    # rotation is linear along an edge), so the answer is exact to round-off, at every Gauss
    # point of a distorted mesh.
    # Both ends carry opposite moments (self-equilibrated), the strip is held statically
    # determinate (3-2-1 translations at three corners), so reactions vanish.
    from fem import Support

    L, b, t, Mz = 0.05, 0.01, 1e-4, 2e-3
    nodes, conn = grid(L, b, 10, 4, kind, distort=0.25, seed=2)
    corner = lambda x, y: int(np.flatnonzero(np.isclose(nodes[:, 0], x) & np.isclose(nodes[:, 1], y))[0])  # noqa: E731
    sup = [Support(np.array([corner(0, 0)]), (0, 1, 2)), Support(np.array([corner(L, 0)]), (1, 2)),
           Support(np.array([corner(0, b)]), (2,))]
    model = shell_model(nodes, conn, t, STEEL, sup)
    F = np.zeros((len(nodes), 6))
    for xe, sign in ((0.0, -1.0), (L, 1.0)):
        e = np.flatnonzero(np.isclose(nodes[:, 0], xe))
        e = e[np.argsort(nodes[e, 1])]
        w = np.zeros(len(e))
        h = np.diff(nodes[e, 1])
        w[:-1] += h / 2
        w[1:] += h / 2
        F[e, 4] = sign * Mz * w / b  # +M about +y at x = L: ry = -w,x grows, kappa_x = M/EI > 0
    U = _solve(model, F)
    EI = STEEL.E * b * t**3 / 12
    kx = Mz / EI
    top, bot = surface_strain(model, U, at="gauss")
    want = np.array([t / 2 * kx, -STEEL.nu * t / 2 * kx, 0.0])
    ok = ~np.isnan(top[..., 0])
    np.testing.assert_allclose(top[ok], np.broadcast_to(want, top[ok].shape), rtol=0, atol=1e-9 * kx * t)
    np.testing.assert_allclose(bot[ok], -top[ok], atol=1e-9 * kx * t)
    # the deflection is the exact anticlastic surface w = -kx x^2/2 + nu kx y^2/2 + rigid part
    x, y = nodes[:, 0], nodes[:, 1]
    wex = -kx * x**2 / 2 + STEEL.nu * kx * y**2 / 2
    A = np.column_stack([np.ones_like(x), x, y])
    res = (U[:, 2] - wex) - A @ np.linalg.lstsq(A, U[:, 2] - wex, rcond=None)[0]
    assert np.abs(res).max() < 1e-9 * np.abs(wex).max()


def test_cantilever_tip_load_centroid_strain_follows_moment():
    # eps_x,top = (t/2) P (L - x) / EI at element centroids (linear moment; DKQ curvature is
    # exact for the cubic beam deflection, so 0.5 % covers the nu = 0.3 plate-strip effects
    # near the clamp only away from it: compare elements with x in [0.2 L, 0.9 L]).
    from meshes import Material

    mat = Material("nu0", 200e9, 0.0, 8000.0)
    L, b, t, P = 0.05, 0.005, 1e-4, 0.01
    nodes, conn = grid(L, b, 20, 2, "quad4")
    model = shell_model(nodes, conn, t, mat, [clamp(nodes, nodes[:, 0] == 0)])
    tip = np.flatnonzero(np.isclose(nodes[:, 0], L))
    F = np.zeros((len(nodes), 6))
    F[tip, 2] = P / len(tip)
    U = _solve(model, F)
    top, bot = surface_strain(model, U)
    g = shell_geometry(model)
    x = g.centroids[:, 0]
    sel = (x > 0.2 * L) & (x < 0.9 * L)
    want = -(t / 2) * P * (L - x[sel]) / (mat.E * b * t**3 / 12)  # load +z: top in compression
    np.testing.assert_allclose(top[sel, 0], want, rtol=5e-3)
    np.testing.assert_allclose(bot[sel, 0], -top[sel, 0], rtol=1e-9)


def test_bottom_frame_convention_and_rotation_invariance():
    # Twist a plate (w = c x y): kappa_xy = -2c. In the (x', y') frame the shear strain is
    # +t/2 kappa_xy on top and -t/2 kappa_xy on the bottom; the default bottom frame is the
    # outward one (x', -y'), where gamma flips sign, so a gage at theta on the bottom reads
    # gage_strain(bottom, theta) = the tensor strain along cos(theta) x' - sin(theta) y'.
    nodes, conn = grid(1.0, 1.0, 4, 4, "quad4")
    c, t = 1e-3, 0.01
    model = shell_model(nodes, conn, t)
    x, y = nodes[:, 0], nodes[:, 1]
    U = np.zeros((len(nodes), 6))
    U[:, 2], U[:, 3], U[:, 4] = c * x * y, c * x, -c * y
    top, bot_out = surface_strain(model, U)
    _, bot_top = surface_strain(model, U, bottom_frame="top")
    np.testing.assert_allclose(top[:, 2], -t * c, rtol=1e-10)
    np.testing.assert_allclose(bot_top[:, 2], t * c, rtol=1e-10)
    np.testing.assert_allclose(bot_out[:, 2], -t * c, rtol=1e-10)
    theta = np.radians(30.0)
    eps_bottom_tensor = np.array([[0, t * c / 2], [t * c / 2, 0]])  # (x', y') components
    d = np.array([np.cos(theta), -np.sin(theta)])
    assert gage_strain(bot_out[0], theta) == pytest.approx(d @ eps_bottom_tensor @ d, rel=1e-10)
    # the same state on a copy rotated about the model x axis: the sheet frame x' is still the
    # model x axis and y' turns with the sheet, so the sheet-frame strains are unchanged
    R = rotation([1.0, 0, 0], 0.6)
    rmodel = shell_model(nodes @ R.T, conn, t)
    Ur = np.hstack([U[:, :3] @ R.T, U[:, 3:] @ R.T])
    rt, rb = surface_strain(rmodel, Ur)
    np.testing.assert_allclose(rt, top, atol=1e-15)
    np.testing.assert_allclose(rb, bot_out, atol=1e-15)
    with pytest.raises(FemError, match="bottom_frame"):
        surface_strain(model, U, bottom_frame="inside")
    with pytest.raises(FemError, match="at must be"):
        surface_strain(model, U, at="nodes")
    with pytest.raises(FemError, match="U must be"):
        surface_strain(model, U[:-1])


def test_shapes_mixed_mesh_and_geometry():
    nodes, conn = grid(2.0, 1.0, 2, 2, "quad4")
    tri = np.vstack([conn[:1, [0, 1, 2]], conn[:1, [0, 2, 3]]])
    model = mixed_model(nodes, tri, conn[1:])
    U = np.random.default_rng(0).normal(size=(len(nodes), 6, 5))
    top, bot = surface_strain(model, U)
    assert top.shape == bot.shape == (5, 5, 3)
    tg, bg = surface_strain(model, U, at="gauss")
    assert tg.shape == (5, 5, 4, 3)
    assert np.isnan(tg[:, :2, 3]).all() and not np.isnan(tg[:, :2, :3]).any()  # tri: 3 points
    assert not np.isnan(tg[:, 2:]).any()
    g = shell_geometry(model)
    assert g.centroids.shape == (5, 3) and g.areas.shape == (5,)
    np.testing.assert_allclose(g.areas.sum(), 2.0)
    np.testing.assert_allclose(g.normals, np.tile([0, 0, 1.0], (5, 1)))
    # element numbers name one element across kinds: the quads number on after the triangles
    assert list(g.regions) == ["plate"] * 5 and list(g.ids) == [1, 2, 3, 4, 5]
    # linearity: one mode at a time equals the batch (also across the internal mode chunks)
    t1, _ = surface_strain(model, U[:, :, 2])
    np.testing.assert_allclose(t1, top[2])
    many = np.random.default_rng(1).normal(size=(len(nodes), 6, 70))
    tm, bm = surface_strain(model, many, at="gauss")
    t65, b65 = surface_strain(model, many[:, :, 65], at="gauss")
    np.testing.assert_allclose(tm[65], t65, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(bm[65], b65, rtol=1e-12, atol=1e-15)


def test_sheet_frame_on_folded_facets():
    # rails: a facet in the x-z plane -> x' = model x; a facet normal to x -> x' = model y
    from fem.shell import sheet_frames

    X = np.array([
        [[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1.0]],   # x-z plane, normal -y
        [[0, 0, 0], [0, 1, 0], [0, 1, 1], [0, 0, 1.0]],   # y-z plane, normal +x
        [[0, 0, 0], [1, 0, 1], [1, 1, 1], [0, 1, 0.0]],   # inclined 45 deg about y
    ])
    R, area, _ = sheet_frames(X)
    np.testing.assert_allclose(R[0], [[1, 0, 0], [0, 0, 1], [0, -1, 0]], atol=1e-15)
    np.testing.assert_allclose(R[1, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(R[1, 2], [1, 0, 0], atol=1e-15)
    s = 1 / np.sqrt(2)
    np.testing.assert_allclose(R[2, 0], [s, 0, s], atol=1e-15)
    np.testing.assert_allclose(area, [1, 1, np.sqrt(2)])
