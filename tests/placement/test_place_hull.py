"""The region outlines' convex hull (placement.figures.convex_hull) against scipy's Qhull."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from placement.figures import convex_hull
from placement.synthetic import synthetic_modal_data


def _same_cycle(h: np.ndarray, ref: np.ndarray) -> bool:
    """``h`` and ``ref`` are the same vertices in the same cyclic order."""
    if h.shape != ref.shape:
        return False
    k = np.flatnonzero((ref == h[0]).all(axis=1))
    return k.size == 1 and np.array_equal(np.roll(ref, -int(k[0]), axis=0), h)


def _sets():
    rng = np.random.default_rng(7)
    md = synthetic_modal_data(n_modes=3, nx=40, ny=9, seed=2)
    cent = np.asarray(md.element_centroid[:, :2])
    reg = np.asarray(md.element_region, dtype=str)
    yield from (cent[reg == r] for r in sorted(set(reg)))  # grid rows: many collinear points
    yield cent
    for n in (3, 5, 40, 65, 2000):  # below and above the Akl-Toussaint filter's 64
        yield rng.normal(size=(n, 2))
    yield rng.integers(0, 6, size=(300, 2)).astype(float)  # duplicates and collinear lattice points
    t = np.linspace(0.0, 2 * np.pi, 500, endpoint=False)
    yield np.c_[np.cos(t), np.sin(t)] * 1e-3 + 5.0  # every point a vertex, offset and small


@pytest.mark.parametrize("xy", list(_sets()), ids=lambda a: f"{a.shape[0]}pts")
def test_convex_hull_is_qhulls(xy):
    ref = xy[ConvexHull(xy).vertices]  # counter-clockwise in 2-D
    assert _same_cycle(convex_hull(xy), ref)


def test_convex_hull_degenerate_inputs_give_fewer_than_three_vertices():
    assert convex_hull(np.zeros((0, 2))).shape == (0, 2)
    assert convex_hull(np.ones((4, 2))).shape == (1, 2)
    line = np.c_[np.arange(100.0), 2.0 * np.arange(100.0) + 1.0]
    assert convex_hull(line).tolist() == [[0.0, 1.0], [99.0, 199.0]]
    # a point just off a line is a vertex
    assert convex_hull(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1e-3]])).shape == (3, 2)
