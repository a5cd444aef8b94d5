"""Beam section constants (meshes.sections) against an independent method: the shape drawn as a
mask on a grid through its edges, integrated cell by cell (exact for these polygons, so 1e-9);
torsion of a solid rectangle against Saint-Venant's exact series (Roark's formula: 0.5 %)."""

from __future__ import annotations

import numpy as np
import pytest

from meshes.sections import SectionError, abaqus_section, arbitrary_section, nastran_section, principal_axes


def _raster(inside, ylim, zlim, n=8):
    """Integrals over the cells of a grid whose lines include every edge of the shape (cells are
    wholly in or out for unions of axis-parallel boxes, so the sums are exact)."""
    _EDGES[0].clear(), _EDGES[1].clear()
    inside(np.zeros(1), np.zeros(1))  # registers the boxes' edges
    ys = np.unique(np.concatenate([np.asarray(ylim, float), *[np.asarray(e, float) for e in _EDGES[0]]]))
    zs = np.unique(np.concatenate([np.asarray(zlim, float), *[np.asarray(e, float) for e in _EDGES[1]]]))
    y = np.unique(np.concatenate([np.linspace(a, b, n + 1) for a, b in zip(ys[:-1], ys[1:])]))
    z = np.unique(np.concatenate([np.linspace(a, b, n + 1) for a, b in zip(zs[:-1], zs[1:])]))
    Y, Z = np.meshgrid(0.5 * (y[1:] + y[:-1]), 0.5 * (z[1:] + z[:-1]), indexing="ij")
    m = inside(Y, Z).astype(float)
    dy, dz = np.diff(y)[:, None], np.diff(z)[None, :]
    dA = dy * dz * m
    A = dA.sum()
    cy, cz = (Y * dA).sum() / A, (Z * dA).sum() / A
    I1 = (((Y - cy) ** 2 + dy**2 / 12) * dA).sum()
    I2 = (((Z - cz) ** 2 + dz**2 / 12) * dA).sum()
    I12 = ((Y - cy) * (Z - cz) * dA).sum()
    _EDGES[0].clear(), _EDGES[1].clear()
    return A, I1, I2, I12, (cy, cz)


_EDGES: tuple[list, list] = ([], [])


def _box(y0, y1, z0, z1):
    _EDGES[0].append([y0, y1])
    _EDGES[1].append([z0, z1])
    return lambda Y, Z: (Y >= y0) & (Y <= y1) & (Z >= z0) & (Z <= z1)


# shapes in the Nastran PBARL figures (y up, z horizontal), origin anywhere: centroids compared
# after removing the offset (Nastran puts the nodes on the centroid)
NASTRAN = {
    "BOX": ([4.0, 3.0, 0.4, 0.6], lambda Y, Z: _box(-1.5, 1.5, -2, 2)(Y, Z) & ~_box(-1.1, 1.1, -1.4, 1.4)(Y, Z),
            (-1.6, 1.6), (-2.1, 2.1)),
    "I": ([5.0, 3.0, 2.0, 0.3, 0.5, 0.4],
          lambda Y, Z: _box(0, .5, -1.5, 1.5)(Y, Z) | _box(4.6, 5, -1, 1)(Y, Z) | _box(.5, 4.6, -.15, .15)(Y, Z),
          (-.1, 5.1), (-1.6, 1.6)),
    "T": ([3.0, 4.0, 0.5, 0.4],
          lambda Y, Z: _box(3.5, 4, -1.5, 1.5)(Y, Z) | _box(0, 3.5, -.2, .2)(Y, Z), (-.1, 4.1), (-1.6, 1.6)),
    "CHAN": ([2.0, 4.0, 0.3, 0.5],
             lambda Y, Z: _box(0, .5, 0, 2)(Y, Z) | _box(3.5, 4, 0, 2)(Y, Z) | _box(.5, 3.5, 0, .3)(Y, Z),
             (-.1, 4.1), (-.1, 2.1)),
    "L": ([3.0, 2.0, 0.3, 0.4],
          lambda Y, Z: _box(0, .3, 0, 3)(Y, Z) | _box(.3, 2, 0, .4)(Y, Z), (-.1, 2.1), (-.1, 3.1)),
}


@pytest.mark.parametrize("shape", sorted(NASTRAN))
def test_nastran_shapes_against_a_raster(shape):
    dims, inside, ylim, zlim = NASTRAN[shape]
    c = nastran_section(shape, dims)
    A, I1, I2, I12, _ = _raster(inside, ylim, zlim)
    np.testing.assert_allclose([c.A, c.I1, c.I2], [A, I1, I2], rtol=1e-9)
    assert abs(c.I12 - I12) <= 1e-9 * np.sqrt(I1 * I2)
    assert c.centroid == (0.0, 0.0)
    assert 0 < c.J < c.I1 + c.I2


def test_abaqus_shapes_against_a_raster():
    # I: l = 1 (origin 1 above the bottom), h = 5 along local 2 (= z here)
    c = abaqus_section("I", [1.0, 5.0, 3.0, 2.0, 0.5, 0.4, 0.3])
    A, I1, I2, I12, (cy, cz) = _raster(
        lambda Y, Z: _box(-1.5, 1.5, -1, -.5)(Y, Z) | _box(-1, 1, 3.6, 4)(Y, Z) | _box(-.15, .15, -.5, 3.6)(Y, Z),
        (-1.6, 1.6), (-1.1, 4.1))
    np.testing.assert_allclose([c.A, c.I1, c.I2, c.centroid[1]], [A, I1, I2, cz], rtol=1e-9)
    # L: a = 3 along 1 (thickness t1 = 0.3), b = 2 along 2 (t2 = 0.4), origin at the outer corner
    c = abaqus_section("L", [3.0, 2.0, 0.3, 0.4])
    A, I1, I2, I12, (cy, cz) = _raster(lambda Y, Z: _box(0, 3, 0, .3)(Y, Z) | _box(0, .4, .3, 2)(Y, Z),
                                       (-.1, 3.1), (-.1, 2.1))
    np.testing.assert_allclose([c.A, c.I1, c.I2, *c.centroid], [A, I1, I2, cy, cz], rtol=1e-9)
    assert abs(c.I12 - I12) <= 1e-9 * np.sqrt(I1 * I2) and c.I12 < 0
    c = abaqus_section("BOX", [4.0, 3.0, 0.2, 0.3, 0.4, 0.5])  # t1 at +1, then counter-clockwise
    A, I1, I2, I12, (cy, cz) = _raster(
        lambda Y, Z: _box(-2, 2, -1.5, 1.5)(Y, Z) & ~_box(-1.6, 1.8, -1.0, 1.2)(Y, Z), (-2.1, 2.1), (-1.6, 1.6))
    # unequal walls move the centroid off the box centre (the section origin: a rigid offset)
    np.testing.assert_allclose([c.A, c.I1, c.I2, *c.centroid], [A, I1, I2, cy, cz], rtol=1e-9)
    assert abs(cy) > 0.01 and abs(cz) > 0.01
    p = abaqus_section("PIPE", [1.0, 0.1])
    np.testing.assert_allclose([p.A, p.I1, p.J], [np.pi * (1 - .81), np.pi * (1 - .9**4) / 4, np.pi * (1 - .9**4) / 2])


def test_rectangle_torsion_against_saint_venant():
    for a, b in ((2.0, 1.0), (10.0, 1.0), (1.0, 1.0)):
        n = np.arange(1, 200, 2)
        exact = a * b**3 / 3 * (1 - 192 / np.pi**5 * (b / a) * np.sum(np.tanh(n * np.pi * a / (2 * b)) / n**5))
        assert nastran_section("BAR", [a, b]).J == pytest.approx(exact, rel=5e-3)
        assert abaqus_section("RECT", [a, b]).J == pytest.approx(exact, rel=5e-3)


def test_principal_axes_and_bad_dimensions():
    Ia, Ib, phi = principal_axes(2.0, 1.0, 0.0)
    assert (Ia, Ib, phi) == (2.0, 1.0, 0.0)
    c = nastran_section("L", [3.0, 2.0, 0.3, 0.4])
    Ia, Ib, phi = principal_axes(c.I1, c.I2, c.I12)
    R = np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    S = R.T @ np.array([[c.I1, c.I12], [c.I12, c.I2]]) @ R
    np.testing.assert_allclose(S, np.diag([Ia, Ib]), atol=1e-12 * Ia)
    for shape, dims in (("BOX", [1.0, 1.0, 0.6, 0.1]), ("TUBE", [1.0, 2.0]), ("HAT", [1, 2, 3, 4]), ("ROD", [-1.0])):
        with pytest.raises(SectionError):
            nastran_section(shape, dims)


def test_box_that_twists_as_an_open_section_refused():
    """CalculiX's uprofile deck: a 25 x 50 BOX with one wall 0.0001 thick is a U profile: Bredt's
    J (10.4) is far below the walls' own open-section torsion (846), and an open section's
    torsion needs warping: refused. A thin-walled box (boxprofile's 50 x 50 x 3) is not."""
    with pytest.raises(SectionError, match=r"BOX: walls .* twists as an open section: Bredt's closed-section "
                                           r"J = 10\.38 is not 20 x the walls' own torsion 846"):
        abaqus_section("BOX", [25.0, 50.0, 0.0001, 3.0, 3.0, 3.0])
    assert abaqus_section("BOX", [50.0, 50.0, 3.0, 3.0, 3.0, 3.0]).J == pytest.approx(3 * 47.0**3, rel=1e-12)


def test_arbitrary_thin_walled_sections():
    """Abaqus' SECTION=ARBITRARY: a closed square midline (side b, wall t) is BOX's tube - same A
    and Bredt J exactly, I within the corner overlap (t/b)^2; an open channel is the thin-strip
    sums with J = sum(l t^3) / 3 and its centroid off the origin."""
    b, t = 0.05, 0.001
    sq = [(-b / 2, -b / 2), (b / 2, -b / 2), (b / 2, b / 2), (-b / 2, b / 2), (-b / 2, -b / 2)]
    c, closed = arbitrary_section(sq, [t] * 4)
    box = abaqus_section("BOX", [b + t, b + t, t, t, t, t])
    assert closed and c.A == pytest.approx(box.A, rel=1e-12) and c.J == pytest.approx(box.J, rel=1e-12)
    np.testing.assert_allclose([c.I1, c.I2], [box.I1, box.I2], rtol=(t / b) ** 2)
    assert abs(c.I12) < 1e-12 * c.I1 and np.allclose(c.centroid, 0.0, atol=1e-15)
    # channel: web along z at y = 0 (height h), flanges of width w along +y at z = +-h/2
    h, w = 0.04, 0.02
    c, closed = arbitrary_section([(w, -h / 2), (0, -h / 2), (0, h / 2), (w, h / 2)], [t, t, t])
    A = (2 * w + h) * t
    assert not closed and c.A == pytest.approx(A, rel=1e-12)
    assert c.centroid[0] == pytest.approx(2 * w * t * (w / 2) / A, rel=1e-12) and c.centroid[1] == pytest.approx(0, abs=1e-15)
    assert c.J == pytest.approx((2 * w + h) * t**3 / 3, rel=1e-12)
    I2 = t * h**3 / 12 + 2 * (w * t * (h / 2) ** 2 + w * t**3 / 12)  # about the y axis through the centroid
    assert c.I2 == pytest.approx(I2, rel=1e-12)
    with pytest.raises(SectionError, match="zero length"):
        arbitrary_section([(0, 0), (0, 0), (1, 0)], [t, t])
    with pytest.raises(SectionError, match="twists as an open one"):  # one wall 1e-5 of the others
        arbitrary_section(sq, [t, t, t, t * 1e-5])
