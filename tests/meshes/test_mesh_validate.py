"""Validation: every error names the file and the offending node/cell ids; merges and reports."""

from __future__ import annotations

import numpy as np
import pytest

from meshes import Mesh, MeshError, validate


def _strip(n=4, source="strip.msh"):
    """n unit quads in a row along x (nodes 1..2n+2, cells 1..n)."""
    x = np.arange(n + 1, dtype=float)
    nodes = np.r_[np.c_[x, 0 * x, 0 * x], np.c_[x, 0 * x + 1, 0 * x]]
    quads = np.array([[i, i + 1, n + 2 + i, n + 1 + i] for i in range(n)])
    return Mesh(nodes, {"quad4": quads}, regions={"all": {"quad4": np.arange(n)}}, source=source)


def test_mesh_valid_strip_reports():
    m = validate(_strip())
    assert m.info["merged_nodes"] == 0
    assert m.info["components"] == [4]
    assert m.info["unused_nodes"] == 0


def test_mesh_nan_node_named():
    m = _strip()
    m.nodes[3, 1] = np.nan
    m.nodes[6, 2] = np.inf
    with pytest.raises(MeshError, match=r"strip\.msh: nodes 4, 7 have NaN or infinite"):
        validate(m)


def test_mesh_duplicate_nodes_merged_and_counted():
    m = _strip(2)
    # split the strip: cell 2 uses copies of nodes 2 and 5 (indices 1 and 4)
    m.nodes = np.vstack([m.nodes, m.nodes[[1, 4]] + 1e-12])
    m.node_ids = None
    m.__post_init__()
    m.cells["quad4"][1] = [6, 2, 5, 7]
    validate(m)
    assert m.info["merged_nodes"] == 2
    np.testing.assert_array_equal(m.cells["quad4"][1], [1, 2, 5, 4])
    assert m.info["components"] == [2]
    assert m.n_nodes == 6 and m.info["unused_nodes"] == 0  # the copies are dropped


def test_mesh_merge_tolerance_respected():
    m = _strip(2)
    m.nodes = np.vstack([m.nodes, m.nodes[[1, 4]] + 1e-4])
    m.node_ids = None
    m.__post_init__()
    m.cells["quad4"][1] = [6, 2, 5, 7]
    validate(m)  # default tolerance 1e-6 * diagonal: not merged -> two components
    assert m.info["merged_nodes"] == 0 and m.info["components"] == [1, 1]


def test_mesh_degenerate_cells_named():
    m = _strip()
    m.cells["quad4"][2] = [2, 3, 3, 8]
    with pytest.raises(MeshError, match=r"strip\.msh: cell 3 \(quad4\) is degenerate: it repeats node 4"):
        validate(m)
    m = Mesh(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0.0]]),
             {"tri3": [[0, 1, 3], [0, 1, 2]]}, source="sliver.stl")
    with pytest.raises(MeshError, match=r"sliver\.stl: cell 2 \(tri3\) is degenerate \(zero area\)"):
        validate(m)


def test_mesh_bowtie_and_concave_quad_named():
    m = _strip()
    q = m.cells["quad4"]
    q[1] = q[1][[0, 2, 1, 3]]  # crossed (bow-tie) ordering
    with pytest.raises(MeshError, match=r"quad4 cell 2 is inverted or not convex"):
        validate(m)


def test_mesh_inverted_cell_named_and_fixable():
    m = _strip()
    m.cells["quad4"][2] = m.cells["quad4"][2][::-1]
    with pytest.raises(MeshError, match=r"strip\.msh: cell 3 is inverted \(opposite orientation"):
        validate(m)
    m = _strip()
    m.cells["quad4"][2] = m.cells["quad4"][2][::-1]
    validate(m, fix_orientation=True)
    assert m.info["reoriented_cells"] == 1
    x = m.nodes[m.cells["quad4"]]
    nz = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])[:, 2]
    assert (nz > 0).all()


def test_mesh_nonmanifold_edge_named():
    m = _strip(2)
    # a fin standing on the shared edge between cells 1 and 2 (nodes 2 and 5)
    m.nodes = np.vstack([m.nodes, [[1, 0, 1], [1, 1, 1]]])
    m.node_ids = None
    m.cells["quad4"] = np.vstack([m.cells["quad4"], [[1, 4, 7, 6]]])
    m.cell_ids = {}
    m.regions["all"]["quad4"] = np.arange(3)
    m.__post_init__()
    with pytest.raises(MeshError, match=r"1 non-manifold edge; e\.g\. the edge between nodes 2 and 5 "
                                         r"is shared by cells 1, 2, 3"):
        validate(m)
    validate(m, allow_nonmanifold=True, fix_orientation=True)
    assert m.info["nonmanifold_edges"] == 1


def test_mesh_empty_region_and_bad_sets_named():
    m = _strip()
    m.regions["hinge"] = {"quad4": np.zeros(0, np.int64)}
    with pytest.raises(MeshError, match=r"strip\.msh: region 'hinge' is empty"):
        validate(m)
    m = _strip()
    m.node_sets["clamp"] = np.array([0, 99])
    with pytest.raises(MeshError, match=r"node set 'clamp' refers to nodes that do not exist"):
        validate(m)
    m = _strip()
    m.cells["quad4"][0, 0] = 40
    with pytest.raises(MeshError, match=r"quad4 cells 1 reference nodes that do not exist"):
        validate(m)


def test_mesh_duplicate_cells_named():
    m = _strip()
    m.cells["quad4"] = np.vstack([m.cells["quad4"], m.cells["quad4"][1][[1, 2, 3, 0]]])
    m.cell_ids = {}
    m.__post_init__()
    with pytest.raises(MeshError, match=r"quad4 cells 2, 5 are duplicates"):
        validate(m)


def test_mesh_unused_nodes_and_components_reported():
    m = _strip(2)
    m.nodes = np.vstack([m.nodes, [[10, 10, 0]]])
    m.node_ids = None
    m.__post_init__()
    extra = Mesh(np.array([[20, 0, 0], [21, 0, 0], [20, 1, 0.0]]), {"tri3": [[0, 1, 2]]})
    m.nodes = np.vstack([m.nodes, extra.nodes])
    m.cells["tri3"] = extra.cells["tri3"] + 7
    m.node_ids = np.arange(1, len(m.nodes) + 1)
    m.cell_ids["tri3"] = np.array([3])
    validate(m)
    assert m.info["unused_nodes"] == 1 and m.info["unused_node_ids"] == [7]
    assert sorted(m.info["components"]) == [1, 2]


def test_mesh_mobius_strip_not_orientable():
    n = 12
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    c = np.c_[np.cos(t), np.sin(t), 0 * t]
    w = 0.3 * np.c_[np.cos(t / 2) * np.cos(t), np.cos(t / 2) * np.sin(t), np.sin(t / 2)]
    nodes = np.vstack([c - w, c + w])
    quads = [[i, (i + 1) % n, n + (i + 1) % n, n + i] for i in range(n - 1)]
    quads.append([n - 1, n, 0, 2 * n - 1])  # the half twist joins inner to outer
    tris = [[a, b, c] for a, b, c, d in quads] + [[a, c, d] for a, b, c, d in quads]
    m = Mesh(nodes, {"tri3": tris}, source="moebius.obj")
    with pytest.raises(MeshError, match=r"moebius\.obj: .*not orientable"):
        validate(m)


def test_mesh_close_pairs_match_the_kd_tree():
    """The duplicate-node search (cell hash) finds exactly cKDTree.query_pairs' pairs: random,
    grid-aligned (cell boundaries) and planar clouds, copies just inside and just outside the
    tolerance, exact copies, tolerances from 1e-6 to 1e-1 of the diagonal."""
    from scipy.spatial import cKDTree

    from meshes.validate import _close_pairs

    rng = np.random.default_rng(1)
    for trial in range(48):
        n = int(rng.integers(2, 400))
        scale = 10.0 ** rng.uniform(-4, 4)
        kind = trial % 3
        if kind == 0:
            x = rng.random((n, 3)) * scale
        elif kind == 1:
            g = int(round(n ** (1 / 3))) + 1
            x = np.stack(np.meshgrid(*[np.arange(g)] * 3, indexing="ij"), -1).reshape(-1, 3)[:n]
            x = x * scale
        else:
            x = np.c_[rng.random((n, 2)) * scale, np.zeros(n)]
        x = x + rng.uniform(-1e3, 1e3) * scale * (trial % 2)
        diag = float(np.linalg.norm(np.ptp(x, axis=0)))
        tol = 1e-6 * diag if trial % 4 else diag * 10 ** rng.uniform(-5, -1)
        k = max(1, n // 5)
        src = rng.integers(0, len(x), k)
        if kind == 1:
            u = np.eye(3)[rng.integers(0, 3, k)] * rng.choice([-1, 1], (k, 1))
        else:
            u = rng.normal(size=(k, 3))
            u /= np.linalg.norm(u, axis=1)[:, None]
        f = rng.choice([1 - 1e-9, 1 + 1e-9, 1 - 1e-12, 1 + 1e-12, 0.0, 0.5, 1.0], k)
        x = np.vstack([x, x[src] + u * (tol * f)[:, None], x[src[: k // 3]]])
        ref = cKDTree(x).query_pairs(tol, output_type="ndarray").reshape(-1, 2)
        ref = ref[np.lexsort((ref[:, 1], ref[:, 0]))]
        np.testing.assert_array_equal(_close_pairs(x, tol), ref)


def test_mesh_close_pairs_tolerance_below_the_cell_floor():
    """A tolerance below span / 2**20 (a fine cluster beside a far node) is answered without
    the n^2 candidates of cells coarser than the tolerance, with cKDTree's pairs."""
    from scipy.spatial import cKDTree

    from meshes.validate import _close_pairs

    rng = np.random.default_rng(7)
    x = np.vstack([rng.random((3000, 3)) * 1e-3, [[1e7, 0.0, 0.0]]])
    x = np.vstack([x, x[:40] + 5e-10])
    tol = 1e-9
    ref = cKDTree(x).query_pairs(tol, output_type="ndarray").reshape(-1, 2)
    ref = ref[np.lexsort((ref[:, 1], ref[:, 0]))]
    assert len(ref) >= 40
    np.testing.assert_array_equal(_close_pairs(x, tol), ref)
