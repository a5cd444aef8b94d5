"""Model validation (FemError naming the offending input) and discrete elements."""

import numpy as np
import pytest
import scipy.linalg as sl
from fem_el_grids import STEEL, grid, shell_model

from fem import (BeamSection, FemError, Model, PointMass, RigidBody, ShellSection, Spring,
                 Support, assemble)
from meshes import Material, Mesh


def _plate():
    nodes, conn = grid(1.0, 1.0, 2, 2, "quad4")
    return nodes, conn


def test_unsectioned_shell_cells_are_named():
    nodes, conn = _plate()
    mesh = Mesh(nodes, {"quad4": conn}, regions={"a": {"quad4": np.array([0, 1])}, "b": {"quad4": np.array([2, 3])}},
                cell_ids={"quad4": np.array([11, 12, 13, 14])})
    with pytest.raises(FemError, match=r"no shell section.*\[13, 14\]"):
        assemble(Model(mesh, {"a": ShellSection(1e-3, STEEL)}))
    with pytest.raises(FemError, match=r"more than one shell section.*\[12\]"):
        mesh.regions["c"] = {"quad4": np.array([1])}
        assemble(Model(mesh, {"a": ShellSection(1e-3, STEEL), "b": ShellSection(1e-3, STEEL),
                              "c": ShellSection(1e-3, STEEL)}))


@pytest.mark.parametrize(
    "section,match",
    [
        (ShellSection(0.0, STEEL), r"region 'plate'.*thickness must be > 0"),
        (ShellSection(-1e-3, STEEL), r"thickness must be > 0"),
        (ShellSection(1e-3, None), r"region 'plate'.*missing material"),
        (ShellSection(1e-3, Material("bad", -1.0, 0.3, 1.0)), r"material 'bad'.*E must be > 0"),
        (ShellSection(1e-3, Material("bad", 1e9, 0.5, 1.0)), r"Poisson"),
        (ShellSection(1e-3, Material("bad", 1e9, 0.3, float("nan"))), r"density"),
    ],
)
def test_bad_sections(section, match):
    nodes, conn = _plate()
    m = shell_model(nodes, conn)
    m.shell_sections["plate"] = section
    with pytest.raises(FemError, match=match):
        assemble(m)


def test_section_on_unknown_region_and_degenerate_cell():
    nodes, conn = _plate()
    m = shell_model(nodes, conn)
    m.shell_sections["hinge"] = ShellSection(1e-3, STEEL)
    with pytest.raises(FemError, match=r"'hinge'.*no such region"):
        assemble(m)
    bad = conn.copy()
    bad[2] = [bad[2, 0], bad[2, 0], bad[2, 1], bad[2, 1]]
    with pytest.raises(FemError, match=r"degenerate.*\[3\]"):
        assemble(shell_model(nodes, bad))


def test_bad_supports_and_rigid_bodies():
    nodes, conn = _plate()
    m = shell_model(nodes, conn, supports=[Support("clamp")])
    with pytest.raises(FemError, match=r"support #0: no node set 'clamp'"):
        assemble(m)
    m.mesh.node_sets["clamp"] = np.array([0, 1])
    assert assemble(m).n_free == 6 * 9 - 12  # a named node set works
    m.supports = [Support(np.array([0, 99]))]
    with pytest.raises(FemError, match=r"support #0: node \[99\] does not exist"):
        assemble(m)
    m.supports = [Support(np.array([0]), dofs=(0, 6))]
    with pytest.raises(FemError, match=r"dofs must be"):
        assemble(m)
    m.supports = [Support(np.array([3]))]
    m.rigid_bodies = [RigidBody(4, np.array([3, 5]))]
    with pytest.raises(FemError, match=r"node \[3\] is a rigid-body slave"):
        assemble(m)
    m.supports = []
    m.rigid_bodies = [RigidBody(4, np.array([3, 5])), RigidBody(0, np.array([5]))]
    with pytest.raises(FemError, match=r"rigid body #1: node \[5\] is already a slave"):
        assemble(m)
    # a chain (master 4 is a slave of node 1) is one rigid body, as Nastran resolves RBE2 chains
    m.rigid_bodies = [RigidBody(4, np.array([3, 5])), RigidBody(1, np.array([4]))]
    chained = assemble(m)
    m.rigid_bodies = [RigidBody(1, np.array([3, 4, 5]))]
    merged = assemble(m)
    assert abs(chained.K - merged.K).max() < 1e-9 * abs(merged.K).max()
    assert abs(chained.M - merged.M).max() < 1e-9 * abs(merged.M).max()
    m.rigid_bodies = [RigidBody(100, np.array([3]))]
    with pytest.raises(FemError, match=r"master node 100 does not exist"):
        assemble(m)


def test_bad_beam_and_discrete_items():
    nodes = np.array([[0, 0, 0], [1, 0, 0.0]])
    mesh = Mesh(nodes, {"line2": [[0, 1]]}, regions={"arm": {"line2": np.array([0])}})
    sec = BeamSection(STEEL, 1e-4, 1e-9, 1e-9, 1e-9, orientation=(1.0, 0, 0))
    with pytest.raises(FemError, match=r"orientation .* parallel to beam element \[1\]"):
        assemble(Model(mesh, beam_sections={"arm": sec}))
    sec = BeamSection(STEEL, 0.0, 1e-9, 1e-9, 1e-9)
    with pytest.raises(FemError, match=r"'arm'.*A must be > 0"):
        assemble(Model(mesh, beam_sections={"arm": sec}))
    with pytest.raises(FemError, match=r"point mass #0: node 7 does not exist"):
        assemble(Model(mesh, point_masses=[PointMass(7, 1.0)]))
    with pytest.raises(FemError, match=r"point mass #0 at node 1: inertia tensor is not symmetric"):
        assemble(Model(mesh, point_masses=[PointMass(1, 1.0, np.array([[1, 2, 0], [0, 1, 0], [0, 0, 1.0]]))]))
    with pytest.raises(FemError, match=r"spring #0: stiffness must be 6"):
        assemble(Model(mesh, springs=[Spring(0, 1, np.ones(3))]))
    with pytest.raises(FemError, match=r"spring #0: node 5 does not exist"):
        assemble(Model(mesh, springs=[Spring(0, 5, np.ones(6))]))


def test_spring_mass_chain_frequencies_and_untouched_dofs():
    # ground -k1- m1 -k2- m2 along x (nodes without any element): 2-DOF system, closed form.
    # Only the x DOFs carry stiffness: the other 10 are eliminated (no zero-stiffness row in K).
    nodes = np.array([[0, 0, 0], [1, 0, 0.0]])
    mesh = Mesh(nodes, {})
    k1, k2, m1, m2 = 3.0e3, 1.0e3, 2.0, 0.5
    kx = lambda k: np.array([k, 0, 0, 0, 0, 0.0])  # noqa: E731
    model = Model(mesh, springs=[Spring(0, None, kx(k1)), Spring(0, 1, kx(k2))],
                  point_masses=[PointMass(0, m1, np.eye(3) * 1e-3), PointMass(1, m2)])
    s = assemble(model)
    assert s.n_free == 2 and s.info["n_untouched"] == 10
    lam = sl.eigh(s.K.toarray(), s.M.toarray(), eigvals_only=True)
    Kd = np.array([[k1 + k2, -k2], [-k2, k2]])
    Md = np.diag([m1, m2])
    np.testing.assert_allclose(lam, sl.eigh(Kd, Md, eigvals_only=True), rtol=1e-12)
    U = s.expand(np.array([1.0, 2.0]))
    assert U.shape == (2, 6) and U[1, 0] == 2.0 and np.all(U[:, 1:] == 0)
    F = np.zeros((2, 6))
    F[1, 0], F[1, 1] = 5.0, 7.0
    np.testing.assert_allclose(s.reduce_load(F), [0.0, 5.0])
    F2 = np.stack([F, 2 * F], axis=2)  # (N, 6, m) and (6N, m) forms
    np.testing.assert_allclose(s.reduce_load(F2), [[0.0, 0.0], [5.0, 10.0]])
    np.testing.assert_allclose(s.reduce_load(F2.reshape(12, 2)), [[0.0, 0.0], [5.0, 10.0]])
    assert s.expand(np.ones((2, 3))).shape == (2, 6, 3)
    with pytest.raises(FemError, match="reduce_load"):
        s.reduce_load(np.zeros(5))
    with pytest.raises(FemError, match="expand"):
        s.expand(np.zeros(3))


def test_rigid_body_kinematics_and_unused_nodes():
    # a plate with an extra unused node and a rigid body whose slave follows u_m + theta x r
    nodes, conn = _plate()
    nodes = np.vstack([nodes, [[5.0, 5.0, 5.0]], [[1.5, 0.5, 0.2]]])
    master = len(nodes) - 1
    right = np.flatnonzero(np.isclose(nodes[:, 0], 1.0))
    m = shell_model(nodes, conn, supports=[Support(np.flatnonzero(nodes[:, 0] == 0))],
                    rigid_bodies=[RigidBody(master, right)])
    s = assemble(m)
    assert s.info["n_untouched"] == 6  # the unused node (5, 5, 5)
    assert s.info["n_slave"] == 18
    # master DOFs are the last 6 reduced DOFs (ordering by full index)
    q = np.zeros(s.n_free)
    q[-6:] = [1e-3, 2e-3, 3e-3, 0.1, -0.2, 0.3]
    U = s.expand(q)
    for n in right:
        r = nodes[n] - nodes[master]
        np.testing.assert_allclose(U[n, :3], q[-6:-3] + np.cross(q[-3:], r), rtol=1e-14)
        np.testing.assert_allclose(U[n, 3:], q[-3:])
    np.testing.assert_allclose(abs(s.K - s.K.T).max(), 0, atol=1e-9 * abs(s.K).max())


def test_quad_warp_is_reported():
    nodes, conn = _plate()
    assert assemble(shell_model(nodes, conn)).info["max_quad_warp"] < 1e-14
    nodes = nodes.copy()
    nodes[4, 2] = 0.05  # centre node up: the four quads around it are warped
    info = assemble(shell_model(nodes, conn)).info
    # corner offsets from the mean plane of a 0.5 x 0.5 quad with one corner raised by h are
    # h/4 each (diagonal cross-product plane), so warp = (h/4 / cos) / 0.5 ~ 0.025
    assert 0.02 < info["max_quad_warp"] < 0.03
    assert info["max_quad_warp_element"] in (1, 2, 3, 4)


def test_inconsistent_winding_is_counted():
    nodes, conn = _plate()
    assert assemble(shell_model(nodes, conn)).info["n_inconsistent_edges"] == 0
    flipped = conn.copy()
    flipped[0] = flipped[0, ::-1]  # element 1 (corner quad) now has its top on -z
    assert assemble(shell_model(nodes, flipped)).info["n_inconsistent_edges"] == 2


def test_nan_coordinates_and_missing_beam_nodes():
    nodes, conn = _plate()
    nodes = nodes.copy()
    nodes[4, 1] = np.nan
    with pytest.raises(FemError, match=r"node \[5\] of a shell element has NaN"):
        assemble(shell_model(nodes, conn))
    mesh = Mesh(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], {"line2": [[0, 5]]},
                regions={"arm": {"line2": np.array([0])}})
    sec = BeamSection(STEEL, 1e-4, 1e-9, 1e-9, 1e-9)
    with pytest.raises(FemError, match=r"beam element \[1\] references missing nodes"):
        assemble(Model(mesh, beam_sections={"arm": sec}))
