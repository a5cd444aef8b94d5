"""Writers: VTU (ParaView) with point/cell fields, and gmsh ``.msh`` with physical groups.

Both write atomically (temporary file in the target folder, then rename).

:func:`write_vtu` stores, besides the user's fields, an integer cell field ``region`` (index
into the sorted region names, -1 = none), a 0/1 cell mask ``region:<name>`` per region, the
source ids ``cell_id`` / ``node_id``, and a 0/1 point mask ``nodeset:<name>`` per node set, so
that :func:`meshes.read` recovers regions (a cell may be in several) and node sets.
Note: a cell in several regions keeps the last of them (sorted by name) in ``region``.

:func:`write_msh` writes regions as 2-D (or 1-D for line cells) physical groups and node sets
as 0-D physical groups of point elements, in format 4.1 or 2.2.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .errors import MeshError
from .files import atomic_write
from .mesh import SHELL_KINDS, Mesh

__all__ = ["write_msh", "write_vtu"]

_VTK = {"tri3": "triangle", "quad4": "quad", "line2": "line", "vertex": "vertex"}
_GMSH_TYPE = {"tri3": 2, "quad4": 3, "line2": 1, "vertex": 15}
_DIM = {"tri3": 2, "quad4": 2, "line2": 1, "vertex": 0}


def _region_codes(mesh: Mesh) -> tuple[list[str], dict[str, np.ndarray]]:
    names = sorted(mesh.regions)
    codes = {k: np.full(len(c), -1, dtype=np.int64) for k, c in mesh.cells.items()}
    for i, name in enumerate(names):
        for k, rows in mesh.regions[name].items():
            codes[k][np.asarray(rows, dtype=np.int64)] = i
    return names, codes


def write_vtu(
    mesh: Mesh,
    path: str | Path,
    point_data: dict[str, np.ndarray] | None = None,
    cell_data: dict[str, np.ndarray] | None = None,
) -> Path:
    """Write ``mesh`` and fields as a VTU file (ParaView, VisIt).

    Parameters
    ----------
    mesh : Mesh
    path : str or Path
    point_data : dict name -> (N,) or (N, k) array, optional
        Nodal fields, e.g. a mode shape ``(N, 3)`` (translations) or ``(N, 6)``. Several modes
        are written as separate names (``"mode_1"``, ``"mode_2"`` ...).
    cell_data : dict name -> (E,) or (E, k) array, optional
        Per-shell-cell fields in :meth:`Mesh.shell_cells` order (strains, placement costs);
        line and vertex cells get NaN. A dict ``{kind: array}`` per cell kind is accepted too.

    Returns
    -------
    Path

    Raises
    ------
    MeshError
        A field of the wrong length (the name is given).

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> from meshes.mesh import Mesh
    >>> m = Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.]]), {"tri3": [[0, 1, 2]]},
    ...          regions={"plate": {"tri3": np.array([0])}})
    >>> p = write_vtu(m, pathlib.Path(tempfile.mkdtemp()) / "m.vtu",
    ...               point_data={"uz": np.array([0, 0, 1.0])}, cell_data={"cost": np.array([2.0])})
    >>> p.suffix
    '.vtu'
    """
    import meshio

    path = Path(path)
    kinds = [k for k in (*SHELL_KINDS, "line2", "vertex") if k in mesh.cells and len(mesh.cells[k])]
    blocks = [(_VTK[k], mesh.cells[k]) for k in kinds]
    n_shell = sum(len(mesh.cells[k]) for k in SHELL_KINDS if k in mesh.cells)
    names, codes = _region_codes(mesh)
    cd: dict[str, list[np.ndarray]] = {
        "region": [codes[k] for k in kinds],
        "cell_id": [np.asarray(mesh.cell_ids[k]) for k in kinds],
    }
    for i, name in enumerate(names):
        cd[f"region:{name}"] = [(codes[k] == i).astype(np.int8) for k in kinds]
    for name, val in (cell_data or {}).items():
        if isinstance(val, dict):
            parts = []
            for k in kinds:
                v = np.asarray(val.get(k, np.full(len(mesh.cells[k]), np.nan)), dtype=float)
                if len(v) != len(mesh.cells[k]):
                    raise MeshError(f"write_vtu: cell field {name!r} for {k} has {len(v)} values, "
                                    f"expected {len(mesh.cells[k])}")
                parts.append(v)
            cd[name] = parts
            continue
        v = np.asarray(val, dtype=float)
        if len(v) != n_shell:
            raise MeshError(f"write_vtu: cell field {name!r} has {len(v)} values, expected one per "
                            f"shell cell ({n_shell})")
        parts, off = [], 0
        for k in kinds:
            nk = len(mesh.cells[k])
            if k in SHELL_KINDS:
                parts.append(v[off:off + nk])
                off += nk
            else:
                parts.append(np.full((nk,) + v.shape[1:], np.nan))
        cd[name] = parts
    pd: dict[str, np.ndarray] = {"node_id": np.asarray(mesh.node_ids)}
    for name, val in (point_data or {}).items():
        v = np.asarray(val, dtype=float)
        if len(v) != mesh.n_nodes:
            raise MeshError(f"write_vtu: point field {name!r} has {len(v)} values, expected "
                            f"{mesh.n_nodes}")
        pd[name] = v
    for name, idx in mesh.node_sets.items():
        mask = np.zeros(mesh.n_nodes, dtype=np.int8)
        mask[np.asarray(idx, dtype=np.int64)] = 1
        pd[f"nodeset:{name}"] = mask
    out = meshio.Mesh(mesh.nodes, blocks, point_data=pd, cell_data=cd)
    atomic_write(path, lambda tmp: meshio.write(tmp, out, file_format="vtu"), ".vtu")
    return path


def write_msh(mesh: Mesh, path: str | Path, version: str = "4.1", binary: bool = False) -> Path:
    """Write ``mesh`` as a gmsh ``.msh`` file with physical groups.

    Parameters
    ----------
    mesh : Mesh
    path : str or Path
    version : {"4.1", "2.2"}
    binary : bool

    Regions become physical groups of their cells' dimension, node sets 0-D physical groups
    (one point element per node). Cells in several regions are written once, in an entity that
    belongs to all of their groups; free ``vertex`` cells (e.g. a slider master node) get a
    0-D entity of their own.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> from meshes.mesh import Mesh
    >>> from meshes.read import read
    >>> m = Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.]]), {"tri3": [[0, 1, 2]]},
    ...          regions={"plate": {"tri3": np.array([0])}}, node_sets={"clamp": np.array([0, 2])})
    >>> p = write_msh(m, pathlib.Path(tempfile.mkdtemp()) / "m.msh", version="2.2")
    >>> r = read(p)
    >>> list(r.regions), r.node_sets["clamp"].tolist()
    (['plate'], [0, 2])
    """
    import gmsh

    if version not in ("4.1", "2.2"):
        raise MeshError(f"write_msh: version must be '4.1' or '2.2', got {version!r}")
    path = Path(path)
    own = not gmsh.isInitialized()
    if own:
        from .gmsh_init import initialize

        initialize(gmsh)  # keeps the signal handlers
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add(f"flexgage_write_{id(mesh)}")
    try:
        _fill_gmsh(gmsh, mesh)
        gmsh.option.setNumber("Mesh.MshFileVersion", float(version))
        gmsh.option.setNumber("Mesh.Binary", int(binary))
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        atomic_write(path, lambda tmp: gmsh.write(tmp), ".msh")
    finally:
        gmsh.model.remove()
        if own:
            gmsh.finalize()
    return path


def _fill_gmsh(gmsh: Any, mesh: Mesh) -> None:
    node_tags = np.arange(1, mesh.n_nodes + 1)
    names, codes = _region_codes(mesh)
    # membership signature per cell (a cell may be in several regions)
    member: dict[str, list[set[int]]] = {k: [set() for _ in range(len(c))] for k, c in mesh.cells.items()}
    for i, name in enumerate(names):
        for k, rows in mesh.regions[name].items():
            for r in np.asarray(rows, dtype=np.int64):
                member[k][r].add(i)
    groups: dict[int, dict[int, list[int]]] = {0: {}, 1: {}, 2: {}}  # dim -> region -> entities
    first_entity = True
    elem_tag = 1
    for k in ("tri3", "quad4", "line2", "vertex"):
        conn = mesh.cells.get(k)
        if conn is None or len(conn) == 0:
            continue
        dim = _DIM[k]
        sigs: dict[frozenset[int], list[int]] = {}
        for r, s in enumerate(member[k]):
            sigs.setdefault(frozenset(s), []).append(r)
        for sig, rows in sigs.items():
            ent = gmsh.model.addDiscreteEntity(dim)
            if first_entity:
                gmsh.model.mesh.addNodes(dim, ent, node_tags, mesh.nodes.ravel())
                first_entity = False
            rows_a = np.asarray(rows)
            tags = np.arange(elem_tag, elem_tag + len(rows_a))
            elem_tag += len(rows_a)
            gmsh.model.mesh.addElements(dim, ent, [_GMSH_TYPE[k]], [tags], [(conn[rows_a] + 1).ravel()])
            if not sig and k == "vertex":
                sig = frozenset()
                groups[0].setdefault(-1, []).append(ent)  # free points: a group of their own
            for i in sig:
                groups[dim].setdefault(i, []).append(ent)
    for dim, by_region in groups.items():
        for i, ents in by_region.items():
            name = names[i] if i >= 0 else "flexgage:points"
            gmsh.model.addPhysicalGroup(dim, ents, name=name)
    for name, idx in mesh.node_sets.items():
        ent = gmsh.model.addDiscreteEntity(0)
        idx = np.asarray(idx, dtype=np.int64)
        tags = np.arange(elem_tag, elem_tag + len(idx))
        elem_tag += len(idx)
        gmsh.model.mesh.addElements(0, ent, [15], [tags], [idx + 1])
        gmsh.model.addPhysicalGroup(0, [ent], name=name)
