"""Element numbers name one element: a gmsh file's element tags are its cells' ids (meshio drops
them; ``meshes.msh.scan`` keeps them), other formats number 1..E across the kinds, and no shell
or beam kind shares an id with another (docs/architecture.md, ``element_id``)."""

import meshio
import numpy as np
import pytest

import meshes
from meshes import Mesh, MeshError
from meshes.gmsh_init import initialize
from meshes.validate import validate


def test_bundled_suspension_ids_are_its_gmsh_tags_and_unique():
    m = meshes.default_suspension().mesh
    _, kinds, ids = m.shell_cells()
    assert len(np.unique(ids)) == len(ids) == 3402
    # the file: 18 triangles tagged 1..18, then the quadrilaterals from 19 (meshes/data)
    assert m.cell_ids["tri3"].tolist() == list(range(1, 19))
    assert m.cell_ids["quad4"][[0, -1]].tolist() == [19, 3402]


XYZ = [0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0, 3, 0.5, 0]
NODES = [10, 20, 30, 40, 50, 60, 75]  # gmsh node tags with gaps
#: (gmsh type, tag, physical group, node tags): tags out of order and with gaps, lines first as gmsh writes
ELEMENTS = [(1, 900, 3, [10, 40]), (3, 502, 1, [10, 20, 50, 40]), (3, 501, 1, [20, 30, 60, 50]),
            (2, 77, 2, [30, 75, 60])]
NAMES = '$PhysicalNames\n3\n1 3 "clamp"\n2 1 "plate"\n2 2 "tip"\n$EndPhysicalNames\n'


def _msh41(path, binary):
    """Written by gmsh itself (its 4.1 writer keeps the tags; its 2.2 writer renumbers)."""
    import gmsh

    initialize(gmsh)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("ids")
        s1 = gmsh.model.addDiscreteEntity(2)
        gmsh.model.mesh.addNodes(2, s1, NODES, XYZ)
        gmsh.model.mesh.addElements(2, s1, [3], [[502, 501]], [ELEMENTS[1][3] + ELEMENTS[2][3]])
        s2 = gmsh.model.addDiscreteEntity(2)
        gmsh.model.mesh.addElements(2, s2, [2], [[77]], [ELEMENTS[3][3]])
        c = gmsh.model.addDiscreteEntity(1)
        gmsh.model.mesh.addElements(1, c, [1], [[900]], [ELEMENTS[0][3]])
        gmsh.model.addPhysicalGroup(2, [s1], name="plate")
        gmsh.model.addPhysicalGroup(2, [s2], name="tip")
        gmsh.model.addPhysicalGroup(1, [c], name="clamp")
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", int(binary))
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


def _msh22(path, binary):
    """gmsh 2.2 as other tools write it (elm-number elm-type ntags physical elementary nodes)."""
    import struct

    head = f"$MeshFormat\n2.2 {int(binary)} 8\n"
    if not binary:
        text = head + "$EndMeshFormat\n" + NAMES + "$Nodes\n7\n" + "".join(
            f"{NODES[i]} {XYZ[3 * i]} {XYZ[3 * i + 1]} {XYZ[3 * i + 2]}\n" for i in range(7))
        text += "$EndNodes\n$Elements\n4\n" + "".join(
            f"{tag} {t} 2 {ph} {ph} {' '.join(map(str, n))}\n" for t, tag, ph, n in ELEMENTS)
        path.write_text(text + "$EndElements\n")
        return
    raw = head.encode() + struct.pack("<i", 1) + b"\n$EndMeshFormat\n" + NAMES.encode() + b"$Nodes\n7\n"
    raw += b"".join(struct.pack("<i3d", i + 1, *XYZ[3 * i:3 * i + 3]) for i in range(7))  # meshio: 1..N only
    raw += b"\n$EndNodes\n$Elements\n4\n"
    for t, tag, ph, n in ELEMENTS:  # one block per element: header (type, count, ntags)
        n = [NODES.index(g) + 1 for g in n]
        raw += struct.pack("<3i", t, 1, 2) + struct.pack(f"<{3 + len(n)}i", tag, ph, ph, *n)
    path.write_bytes(raw + b"\n$EndElements\n")


@pytest.mark.parametrize("version,binary", [("2.2", False), ("2.2", True), ("4.1", False), ("4.1", True)])
def test_gmsh_element_tags_become_cell_ids(tmp_path, version, binary):
    path = tmp_path / f"ids_{version}_{int(binary)}.msh"
    (_msh41 if version == "4.1" else _msh22)(path, binary)
    m = meshes.read(path)
    assert m.cell_ids["quad4"].tolist() == [502, 501]
    assert m.cell_ids["tri3"].tolist() == [77]
    assert m.cell_ids["line2"].tolist() == [900]
    assert m.cells["quad4"][0].tolist() == [0, 1, 4, 3]  # tag 502 is the first quad's
    assert m.node_ids.tolist() == (list(range(1, 8)) if version == "2.2" and binary else NODES)  # in messages
    assert sorted(m.regions) == ["clamp", "plate", "tip"]


def test_gmsh_repeated_element_tag_refused(tmp_path):
    path = tmp_path / "dup.msh"
    path.write_text("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n"
                    "$EndNodes\n$Elements\n2\n5 2 2 1 1 1 2 3\n5 2 2 1 1 1 3 4\n$EndElements\n")
    with pytest.raises(MeshError, match=r"dup\.msh: element tag 5 is used by 2 elements \(tri3\)"):
        meshes.read(path)


def test_vtu_without_ids_numbered_across_kinds_and_own_vtu_keeps_them(tmp_path):
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], float)
    plain = tmp_path / "plain.vtu"
    meshio.write(plain, meshio.Mesh(pts, [("quad", np.array([[0, 1, 2, 3]])), ("triangle", np.array([[1, 4, 2]]))]))
    m = meshes.read(plain)
    assert m.cell_ids["tri3"].tolist() == [1] and m.cell_ids["quad4"].tolist() == [2]
    assert any("no element numbers" in s for s in m.info["notes"])
    m.cell_ids = {"tri3": np.array([40]), "quad4": np.array([7])}
    meshes.write_vtu(m, tmp_path / "own.vtu")
    back = meshes.read(tmp_path / "own.vtu")
    assert back.cell_ids["tri3"].tolist() == [40] and back.cell_ids["quad4"].tolist() == [7]


def test_mesh_default_ids_unique_and_shared_ids_refused():
    nodes = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], float)
    cells = {"quad4": np.array([[0, 1, 2, 3]]), "tri3": np.array([[1, 4, 2]])}
    m = Mesh(nodes, dict(cells))
    assert m.cell_ids["tri3"].tolist() == [1] and m.cell_ids["quad4"].tolist() == [2]
    m = Mesh(nodes, dict(cells), cell_ids={"quad4": np.array([10])})
    assert m.cell_ids["tri3"].tolist() == [11]
    bad = Mesh(nodes, dict(cells), cell_ids={"quad4": np.array([1]), "tri3": np.array([1])}, source="two.msh")
    with pytest.raises(MeshError, match=r"two\.msh: element number 1 is both a tri3 and a quad4 cell"):
        validate(bad)


def test_binary_gmsh22_with_other_node_tags_refused_by_name(tmp_path):
    """meshio reads binary 2.2 files only with node tags 1..N: said so, with what to do."""
    import struct

    raw = (b"$MeshFormat\n2.2 1 8\n" + struct.pack("<i", 1) + b"\n$EndMeshFormat\n$Nodes\n3\n"
           + b"".join(struct.pack("<i3d", t, x, y, 0.0) for t, x, y in ((1, 0, 0), (5, 1, 0), (9, 0, 1)))
           + b"\n$EndNodes\n$Elements\n1\n" + struct.pack("<3i", 2, 1, 2) + struct.pack("<6i", 1, 1, 1, 1, 5, 9)
           + b"\n$EndElements\n")
    (tmp_path / "t.msh").write_bytes(raw)
    with pytest.raises(MeshError, match=r"t\.msh: a binary gmsh 2\.2 file with node tags other than 1\.\.3"):
        meshes.read(tmp_path / "t.msh")
