"""Each reader on files generated here: gmsh API (.msh 2.2 / 4.1, ASCII and binary), meshio
(.vtu), hand-written Nastran decks, trimesh (STL/OBJ/PLY), Abaqus dispatch; unit conversion."""

from __future__ import annotations

import numpy as np
import pytest

import meshes
from meshes import MeshError, read

# ------------------------------------------------------------------------------------------
# gmsh: an L-shaped plate of two physical surfaces, a clamped edge and a tip point
# ------------------------------------------------------------------------------------------


def _gmsh_plate(path, version: str, binary: bool = False, quads: bool = True):
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("plate")
        occ = gmsh.model.occ
        a = occ.addRectangle(0, 0, 0, 10, 2)
        b = occ.addRectangle(10, 0, 0, 5, 2)
        tip = occ.addPoint(15, 1, 0)
        occ.fragment([(2, a), (2, b)], [(0, tip)])
        occ.synchronize()
        surfs = sorted(t for _, t in gmsh.model.getEntities(2))
        # the surface whose centre has x < 10 is "root"
        root = [s for s in surfs if gmsh.model.occ.getCenterOfMass(2, s)[0] < 10]
        tipside = [s for s in surfs if s not in root]
        clamp = [t for _, t in gmsh.model.getEntities(1)
                 if abs(gmsh.model.occ.getCenterOfMass(1, t)[0]) < 1e-9]
        tip_pt = [t for _, t in gmsh.model.getEntities(0)
                  if np.allclose(gmsh.model.getValue(0, t, []), [15, 1, 0])]
        gmsh.model.addPhysicalGroup(2, root, name="root")
        gmsh.model.addPhysicalGroup(2, tipside, name="tip")
        gmsh.model.addPhysicalGroup(1, clamp, name="clamp")
        gmsh.model.addPhysicalGroup(0, tip_pt, name="tip_point")
        gmsh.option.setNumber("Mesh.MeshSizeMax", 1.0)
        if quads:
            gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.model.mesh.generate(2)
        n_nodes = len(gmsh.model.mesh.getNodes()[0])
        counts = {}
        for name, dim_tags in (("root", root), ("tip", tipside)):
            c = 0
            for s in dim_tags:
                types, tags, _ = gmsh.model.mesh.getElements(2, s)
                c += sum(len(t) for t in tags)
            counts[name] = c
        gmsh.option.setNumber("Mesh.MshFileVersion", float(version))
        gmsh.option.setNumber("Mesh.Binary", int(binary))
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return n_nodes, counts


@pytest.mark.parametrize("version,binary", [("2.2", False), ("4.1", False), ("2.2", True), ("4.1", True)])
def test_mesh_gmsh_physical_groups(tmp_path, version, binary):
    p = tmp_path / f"plate_{version}_{binary}.msh"
    n_nodes, counts = _gmsh_plate(p, version, binary)
    m = read(p, units="mm")
    # 2-D groups are shell regions; the 1-D group is a node set and (for beams) a line2 region
    assert set(m.regions) == {"root", "tip", "clamp"}
    assert list(m.regions["clamp"]) == ["line2"]
    for name, c in counts.items():
        assert sum(len(v) for v in m.regions[name].values()) == c
    # lengths converted from mm: plate 15 x 2 mm
    np.testing.assert_allclose(np.ptp(m.nodes, axis=0), [15e-3, 2e-3, 0.0], atol=1e-15)
    # the clamp edge (x = 0) and the tip point are node sets, with the right nodes
    clamp = m.node_sets["clamp"]
    assert len(clamp) >= 3
    np.testing.assert_allclose(m.nodes[clamp, 0], 0.0, atol=1e-15)
    assert np.sum(np.isclose(m.nodes[:, 0], 0.0, atol=1e-12)) == len(clamp)
    np.testing.assert_allclose(m.nodes[m.node_sets["tip_point"]], [[15e-3, 1e-3, 0]])
    assert "quad4" in m.cells
    assert m.info["merged_nodes"] == 0
    assert m.info["components"][0] >= sum(counts.values())
    assert "vertex" not in m.cells  # the tip point is a node set, its node is used by shells


def test_mesh_gmsh_versions_agree(tmp_path):
    """The same gmsh model written as 2.2 and 4.1 reads to the same mesh."""
    a, b = tmp_path / "a.msh", tmp_path / "b.msh"
    _gmsh_plate(a, "2.2", quads=False)
    _gmsh_plate(b, "4.1", quads=False)
    ma, mb = read(a), read(b)
    np.testing.assert_allclose(ma.nodes, mb.nodes)
    np.testing.assert_array_equal(ma.cells["tri3"], mb.cells["tri3"])
    for k in ma.node_sets:
        np.testing.assert_array_equal(ma.node_sets[k], mb.node_sets[k])


def test_mesh_gmsh_volume_rejected(tmp_path):
    import gmsh

    p = tmp_path / "box.msh"
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("box")
        gmsh.model.occ.addBox(0, 0, 0, 1, 1, 0.1)
        gmsh.model.occ.synchronize()
        gmsh.model.mesh.generate(3)
        gmsh.write(str(p))
    finally:
        gmsh.finalize()
    with pytest.raises(MeshError, match=r"box\.msh: .*tetra volume cells.*mid-surface"):
        read(p)


# ------------------------------------------------------------------------------------------
# meshio formats
# ------------------------------------------------------------------------------------------


def test_mesh_vtu_meshio(tmp_path):
    import meshio

    x, y = np.meshgrid(np.arange(4.0), np.arange(3.0))
    pts = np.c_[x.ravel(), y.ravel(), np.zeros(12)]
    quads = np.array([[j * 4 + i, j * 4 + i + 1, (j + 1) * 4 + i + 1, (j + 1) * 4 + i]
                      for j in range(2) for i in range(3)])
    p = tmp_path / "grid.vtu"
    meshio.write(p, meshio.Mesh(pts, [("quad", quads)]))
    m = read(p, units="cm")
    np.testing.assert_array_equal(m.cells["quad4"], quads)
    np.testing.assert_allclose(m.nodes, pts * 1e-2)
    assert list(m.regions) == ["default"]


def test_mesh_vtk_legacy_with_triangles(tmp_path):
    import meshio

    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])
    p = tmp_path / "t.vtk"
    meshio.write(p, meshio.Mesh(pts, [("triangle", np.array([[0, 1, 2], [1, 3, 2]]))]))
    m = read(p)
    assert m.cells["tri3"].shape == (2, 3)


# ------------------------------------------------------------------------------------------
# Nastran
# ------------------------------------------------------------------------------------------

_BDF_SMALL = """\
$ a 2 x 1 plate, small-field format
SOL 103
CEND
SPC = 1
METHOD = 1
BEGIN BULK
EIGRL   1                       6
GRID    1               0.      0.      0.
GRID    2               1.      0.      0.
GRID    3               2.      0.      0.
GRID    4               0.      1.      0.
GRID    5               1.      1.      0.
GRID    6               2.      1.      0.
CQUAD4  11      1       1       2       5       4
CTRIA3  12      2       2       3       6
CTRIA3  13      2       2       6       5
PSHELL  1       7       .076    7
PSHELL  2       7       5.1-2   7
MAT1    7       1.93+5          .29     8.-9
SPC1    1       123456  1       THRU    4
ENDDATA
"""

_BDF_FREE_LARGE = """\
BEGIN BULK
GRID*   1                               0.0             0.0             +G1
*G1     0.0
GRID*   2                               1.0             0.0             +G2
*G2     0.0
GRID,3,,2.,0.,0.
GRID,4,,0.,1.,0.
GRID,5,,1.,1.,0.
GRID,6,,2.,1.,0.
CQUAD4,11,1,1,2,5,4
CTRIA3,12,2,2,3,6
CTRIA3,13,2,2,6,5
PSHELL,1,7,.076,7
PSHELL,2,7,5.1-2,7
MAT1,7,1.93+5,,.29,8.-9
SPC1,1,123456,1,THRU,4
ENDDATA
"""


def test_mesh_bdf_small_field(tmp_path):
    p = tmp_path / "plate.bdf"
    p.write_text(_BDF_SMALL)
    m = read(p, units="mm")
    assert m.cells["quad4"].tolist() == [[0, 1, 4, 3]]
    assert m.cell_ids["tri3"].tolist() == [12, 13]
    assert sorted(m.regions) == ["PSHELL_1", "PSHELL_2"]
    secs = {s.elset: s for s in m.deck.shell_sections}
    # mm-N-s-tonne deck -> SI: thickness mm -> m, E MPa -> Pa, rho t/mm^3 -> kg/m^3
    assert secs["PSHELL_1"].thickness == pytest.approx(0.076e-3)
    assert secs["PSHELL_2"].thickness == pytest.approx(0.051e-3)
    mat = m.deck.materials[secs["PSHELL_1"].material]
    assert mat.E == pytest.approx(193e9) and mat.nu == pytest.approx(0.29)
    assert mat.rho == pytest.approx(8000.0)
    assert m.node_sets["SPC_1_123456"].tolist() == [0, 1, 2, 3]
    b = m.deck.boundaries[0]
    assert (b.target, b.first_dof, b.last_dof) == ("SPC_1_123456", 1, 6)
    assert m.deck.frequency == 6
    np.testing.assert_allclose(m.nodes[5], [2e-3, 1e-3, 0])


def test_mesh_bdf_free_and_large_field_agree(tmp_path):
    a, b = tmp_path / "a.bdf", tmp_path / "b.bdf"
    a.write_text(_BDF_SMALL)
    b.write_text(_BDF_FREE_LARGE)
    ma, mb = read(a), read(b)
    np.testing.assert_allclose(ma.nodes, mb.nodes)
    for k in ma.cells:
        np.testing.assert_array_equal(ma.cells[k], mb.cells[k])
    assert ma.deck.shell_sections == mb.deck.shell_sections
    assert ma.deck.materials == mb.deck.materials
    np.testing.assert_array_equal(ma.node_sets["SPC_1_123456"], mb.node_sets["SPC_1_123456"])


@pytest.mark.parametrize("edit,match", [
    (("CQUAD4  11      1       1       2       5       4",
      "CQUAD4  11      1       1       2       5       99"), r"element 11 refers to grid 99"),
    (("GRID    6               2.      1.      0.", "GRID    5               2.      1.      0."),
     r"line 13, GRID: GRID 5 is defined twice"),
    (("PSHELL  2       7       5.1-2", "PSHELL  2       8       5.1-2"), r"line 18, PSHELL: material 8 is not defined"),
    (("GRID    3               2.      0.      0.", "GRID    3       5       2.      0.      0."),
     r"line 10, GRID: coordinate system 5 is not defined"),
    (("MAT1    7       1.93+5", "MAT1    7       abc"), r"line 19, MAT1 7 E: 'abc' is not a number"),
    (("PSHELL  1       7       .076", "PSHELL  1       7       -.076"), r"line 17, PSHELL: PSHELL 1 thickness must be > 0"),
])
def test_mesh_bdf_errors_name_ids(tmp_path, edit, match):
    p = tmp_path / "bad.bdf"
    assert edit[0] in _BDF_SMALL
    p.write_text(_BDF_SMALL.replace(edit[0], edit[1]))
    with pytest.raises(MeshError, match=r"bad\.bdf.*" + match):
        read(p)


# ------------------------------------------------------------------------------------------
# trimesh surfaces
# ------------------------------------------------------------------------------------------


def _open_strip():
    import trimesh

    x, y = np.meshgrid(np.linspace(0, 10, 6), np.linspace(0, 2, 3))
    v = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)]
    f = []
    for j in range(2):
        for i in range(5):
            a, b, c, d = j * 6 + i, j * 6 + i + 1, (j + 1) * 6 + i + 1, (j + 1) * 6 + i
            f += [[a, b, c], [a, c, d]]
    return trimesh.Trimesh(v, np.array(f), process=False)


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply"])
def test_mesh_surface_formats(tmp_path, suffix):
    tm = _open_strip()
    p = tmp_path / f"strip.{suffix}"
    tm.export(p)
    m = read(p, units="mm")
    assert m.cells["tri3"].shape == (20, 3)
    assert list(m.regions) == ["surface"]
    # STL stores every triangle with its own corners: they are merged back to 18 nodes
    assert m.n_nodes == 18 and m.info["unused_nodes"] == 0
    if suffix == "stl":
        assert m.info["merged_nodes"] == 60 - 18
    np.testing.assert_allclose(m.nodes.max(axis=0), [10e-3, 2e-3, 0])
    area = 0.5 * np.linalg.norm(np.cross(*(m.nodes[m.cells["tri3"][:, 1:]] -
                                          m.nodes[m.cells["tri3"][:, :1]]).transpose(1, 0, 2)), axis=1).sum()
    assert area == pytest.approx(20e-6)


def test_mesh_closed_surface_says_what_to_do(tmp_path):
    import trimesh

    p = tmp_path / "sheet_solid.stl"
    trimesh.creation.box(extents=(10, 2, 0.05)).export(p)
    with pytest.raises(MeshError, match=r"sheet_solid\.stl: the surface is closed.*mid-surface"):
        read(p)


# ------------------------------------------------------------------------------------------
# dispatch, units, missing files
# ------------------------------------------------------------------------------------------


def test_mesh_read_missing_and_units(tmp_path):
    with pytest.raises(MeshError, match="no such file"):
        read(tmp_path / "nope.msh")
    p = tmp_path / "plate.bdf"
    p.write_text(_BDF_SMALL)
    with pytest.raises(MeshError, match="unknown length unit 'furlong'"):
        read(p, units="furlong")
    m_in = read(p, units="in")
    np.testing.assert_allclose(m_in.nodes[5], [2 * 0.0254, 0.0254, 0])
    # lbf-in-s system: E in psi
    assert m_in.deck.materials["MAT1_7"].E == pytest.approx(1.93e5 * 6894.757, rel=1e-6)


def test_mesh_unknown_format_is_mesh_error(tmp_path):
    p = tmp_path / "x.weird"
    p.write_text("hello")
    with pytest.raises(MeshError, match=r"x\.weird"):
        read(p)


def test_mesh_inp_dispatches_to_abaqus(tmp_path):
    pytest.importorskip("meshes.abaqus")
    deck = """*NODE
1, 0., 0., 0.
2, 1., 0., 0.
3, 1., 1., 0.
4, 0., 1., 0.
*ELEMENT, TYPE=S4, ELSET=PLATE
1, 1, 2, 3, 4
*NSET, NSET=CLAMP
1, 4
*MATERIAL, NAME=STEEL
*ELASTIC
210000., 0.3
*DENSITY
7.8e-9
*SHELL SECTION, ELSET=PLATE, MATERIAL=STEEL
0.04
"""
    p = tmp_path / "plate.inp"
    p.write_text(deck)
    m = read(p, units="mm")
    assert "PLATE" in {k.upper() for k in m.regions}
    np.testing.assert_allclose(m.nodes[2], [1e-3, 1e-3, 0])
    assert m.deck.shell_sections[0].thickness == pytest.approx(4e-5)
    mat = next(iter(m.deck.materials.values()))
    assert mat.E == pytest.approx(210e9) and mat.rho == pytest.approx(7800.0)


def test_mesh_public_api():
    for name in ("read", "write_vtu", "write_msh", "suspension", "default_suspension", "validate",
                 "Suspension", "SuspensionParameters", "Mesh", "MeshError"):
        assert hasattr(meshes, name), name


def test_mesh_inp_with_discrete_cards_only_in_m_or_mm(tmp_path):
    """A deck's masses/springs/equations cannot be rescaled from an arbitrary length unit."""
    import meshes
    from meshes.errors import MeshError

    p = tmp_path / "d.inp"
    p.write_text(
        "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1, 0\n"
        "*ELEMENT, TYPE=S3, ELSET=SH\n1, 1, 2, 3\n"
        "*ELEMENT, TYPE=MASS, ELSET=PM\n2, 3\n*MASS, ELSET=PM\n0.5\n"
    )
    assert meshes.read(p, units="mm").deck.masses  # m and mm: the reader converts them
    with pytest.raises(MeshError, match=r"d\.inp: deck has \*MASS cards.*'cm'"):
        meshes.read(p, units="cm")


def test_abaqus_numeric_table_fast_path_or_line_by_line():
    """The vectorized *NODE/*ELEMENT parse (numpy's C parser on the whole block) reads plain
    numbers exactly, and hands anything else to the line-by-line path (None), which names it."""
    from meshes.abaqus.tokens import Card, numeric_table

    def table(text, width):
        return numeric_table(Card("ELEMENT", {}, "t.inp", 1, [(2, text)]), width)

    np.testing.assert_array_equal(table("1, +2, -3\n4,5,6", 3), [[1, 2, -3], [4, 5, 6]])
    np.testing.assert_array_equal(table("1, 0.5, -2e-3\n2, 1., 3", 3), [[1, 0.5, -2e-3], [2, 1, 3]])
    assert table("123456789012345, 1", 2)[0, 0] == 123456789012345.0  # exact (int64, < 2^53)
    for bad in ("1 2, 3, 4", "1,,2", "1, 2, 3,", "1, 2\n\n3, 4", "1, 2\n3", "1234567890123456, 1",
                "1, x", "1, 2-", "1, nan"):
        width = 2 if bad.startswith(("1234", "1, x", "1, 2-", "1, nan", "1, 2\n")) else 3
        assert table(bad, width) is None, bad
