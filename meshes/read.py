"""``meshes.read``: one entry point for every geometry format.

Dispatch by suffix:

========================  ==================================================================
``.msh``                  gmsh 2.2 / 4.1 (ASCII or binary) via meshio; physical groups of
                          shells become regions, points/lines become node sets (lines are
                          also kept as ``line2`` cells and regions, for beams)
``.inp``                  Abaqus/CalculiX deck: :func:`meshes.abaqus.read_abaqus`
``.bdf`` ``.nas`` ``.dat``  Nastran bulk data: :func:`meshes.nastran.read_nastran`
``.stl`` ``.obj`` ``.ply`` ``.off``  open triangulated surfaces via trimesh (closed = error)
anything else             meshio (``.vtu``, ``.vtk``, ``.xdmf``, ``.med``, ...)
========================  ==================================================================

Lengths are converted once, here, from ``units`` to metres. Deck cards (thickness, Young's
modulus, density) are converted assuming the deck uses the consistent system of its length
unit: newtons (pound-force for inches), seconds, and the derived mass unit (e.g. mm, N, s,
tonne: E in MPa, density in t/mm^3).

Shell cells that belong to no named group are collected in region ``"default"``.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .errors import MeshError
from .mesh import CELL_KINDS, Mesh
from .msh import scan as scan_msh
from .surface import SURFACE_SUFFIXES, check_open, read_surface
from .validate import validate

__all__ = ["UNITS", "read", "deck_format"]

#: Length units accepted by :func:`read` (metres per unit).
UNITS: dict[str, float] = {
    "m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "micron": 1e-6,
    "in": 0.0254, "inch": 0.0254, "mil": 0.0254e-3,
}
_FORCE = {"in": 4.4482216152605, "inch": 4.4482216152605, "mil": 4.4482216152605}

_MESHIO_KINDS = {"triangle": "tri3", "quad": "quad4", "line": "line2", "vertex": "vertex"}
_HIGHER_ORDER = {"triangle6": ("tri3", 3), "triangle7": ("tri3", 3), "quad8": ("quad4", 4),
                 "quad9": ("quad4", 4), "line3": ("line2", 2)}
_VOLUME = {"tetra", "tetra10", "hexahedron", "hexahedron20", "hexahedron27", "wedge", "wedge15",
           "pyramid", "pyramid13"}
_NASTRAN = (".bdf", ".nas", ".dat", ".blk")


def read(
    path: str | Path,
    units: str = "m",
    *,
    merge_tolerance: float | None = None,
    fix_orientation: bool = False,
    allow_nonmanifold: bool | None = None,
) -> Mesh:
    """Read a mesh file into a validated :class:`~meshes.mesh.Mesh` in metres.

    Parameters
    ----------
    path : str or Path
    units : str
        Length unit of the file: one of :data:`UNITS` (``"m"``, ``"mm"``, ``"um"``, ``"in"``, ...).
    merge_tolerance, fix_orientation, allow_nonmanifold
        Passed to :func:`meshes.validate.validate` (tolerance in metres). Decks (``.inp``,
        Nastran) are solved as the code that wrote them would: coincident nodes are not
        merged (default tolerance 0: a zero-length spring or rigid link joins them), T-joints
        are accepted and element normals are kept as given (``info`` counts the elements
        that disagree with their neighbours); meshes merge within 1e-6 x their size and
        reject both unless asked.

    Returns
    -------
    Mesh
        ``info`` reports ``merged_nodes``, ``components`` (cell counts per connected part),
        ``unused_nodes`` and reader notes.

    Raises
    ------
    MeshError
        Missing/unreadable file, unknown format or unit, or invalid geometry; the message names
        the file and the offending ids.

    Examples
    --------
    >>> import tempfile, pathlib, meshio, numpy as np
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "sq.vtu"
    >>> meshio.write(p, meshio.Mesh(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.]]),
    ...                              [("quad", np.array([[0, 1, 2, 3]]))]))
    >>> m = read(p, units="mm")
    >>> m.nodes[2].tolist(), list(m.regions)
    ([0.001, 0.001, 0.0], ['default'])
    """
    # Only the third-party parsers (meshio, trimesh) have their exceptions turned into a
    # MeshError, at their call sites; the project's own readers raise MeshError themselves,
    # and any other exception from them is a bug to be seen (the fuzz tests look for them).
    return _read(Path(path), units, merge_tolerance, fix_orientation, allow_nonmanifold)


def _read(path: Path, units: str, merge_tolerance: float | None, fix_orientation: bool,
          allow_nonmanifold: bool) -> Mesh:
    src = str(path)
    if units not in UNITS:
        raise MeshError(f"{src}: unknown length unit {units!r}; use one of {', '.join(UNITS)}")
    if path.is_dir():
        raise MeshError(f"{src}: is a folder, not a mesh file")
    if not path.is_file():
        raise MeshError(f"{src}: no such file")
    suffix = path.suffix.lower()
    scale = UNITS[units]
    scaled_by_reader = False
    surface = False
    fmt = deck_format(path)
    if fmt == "abaqus":
        from .abaqus import read_abaqus  # imported lazily; an ImportError here is a bug
        if units in ("m", "mm"):
            mesh = read_abaqus(path, units=units)  # converts lengths and deck cards itself
            scaled_by_reader = True
        else:
            mesh = read_abaqus(path)
            d = mesh.deck
            discrete = [name for name, items in (("*MASS", getattr(d, "masses", ())),
                                                 ("*SPRING", getattr(d, "springs", ())),
                                                 ("*RIGID BODY", getattr(d, "rigid_bodies", ())),
                                                 ("*EQUATION", getattr(d, "equations", ()))) if items]
            if discrete:
                # Masses, stiffnesses and constraint coefficients have no single length scale
                # in a deck of unknown unit system: refuse rather than scale them wrongly.
                raise MeshError(f"{src}: deck has {', '.join(discrete)} cards, which are read only "
                                f"in units 'm' or 'mm' (got {units!r})")
    elif fmt == "nastran":
        from .nastran import read_nastran

        mesh = read_nastran(path)
    elif suffix in SURFACE_SUFFIXES:
        mesh = read_surface(path)
        surface = True
    elif suffix == ".msh":
        tags = scan_msh(path)
        mesh = _read_meshio(path, "gmsh", tags.elements, tags.nodes)
    else:
        mesh = _read_meshio(path, None)
    if not scaled_by_reader and scale != 1.0:
        _scale(mesh, units)
    mesh.source = src
    mesh.info.setdefault("units", units)
    deck = fmt is not None
    if deck and merge_tolerance is None:
        merge_tolerance = 0.0
    if allow_nonmanifold is None:
        allow_nonmanifold = deck
    kw = dict(merge_tolerance=merge_tolerance, fix_orientation=fix_orientation,
              allow_nonmanifold=allow_nonmanifold, keep_orientation=deck and not fix_orientation)
    if surface:
        try:
            validate(mesh, **kw)
        except MeshError:
            check_open(mesh)  # a closed skin is the real problem: say so
            raise
        check_open(mesh)
        return mesh
    return validate(mesh, **kw)


def deck_format(path: Path) -> str | None:
    """``"abaqus"``, ``"nastran"`` or None (not a deck), by extension and content: a ``.inp``,
    ``.bdf``, ``.dat``, ``.nas`` or ``.blk`` file whose first statement is a ``*CARD`` is an
    Abaqus/CalculiX deck, else (for those extensions) a Nastran deck."""
    suffix = path.suffix.lower()
    if suffix != ".inp" and suffix not in _NASTRAN:
        return None
    try:
        with open(path, "rb") as f:
            head = f.read(65536).decode("latin-1")
    except OSError:
        return "abaqus" if suffix == ".inp" else "nastran"
    for line in head.splitlines():
        t = line.strip()
        if not t or t.startswith("**") or t.startswith("$"):
            continue
        if t.startswith("*"):
            return "abaqus"
        head = t.split(",")[0].split()
        word = head[0].upper() if head else ""
        if word in ("SOL", "ID", "TIME", "CEND", "BEGIN", "GRID", "GRID*", "INIT", "ASSIGN", "NASTRAN",
                    "INCLUDE", "CQUAD4", "CTRIA3", "PARAM", "TITLE", "SUBCASE"):
            return "nastran"
        break
    return "abaqus" if suffix == ".inp" else "nastran"


def _scale(mesh: Mesh, units: str) -> None:
    L = UNITS[units]
    F = _FORCE.get(units, 1.0)
    mesh.nodes = mesh.nodes * L
    if mesh.deck is not None:
        mesh.deck.scale(L, F)


def _read_meshio(path: Path, fmt: str | None, element_tags: np.ndarray | None = None,
                 node_tags: np.ndarray | None = None) -> Mesh:
    import meshio

    src = str(path)
    what = fmt or path.suffix.lstrip(".") or "mesh"
    noise = io.StringIO()
    try:
        # meshio prints its read errors and then calls sys.exit(1): silence and catch both
        with np.errstate(all="ignore"), warnings.catch_warnings(), \
                contextlib.redirect_stdout(noise), contextlib.redirect_stderr(noise):
            warnings.simplefilter("ignore")
            m = meshio.read(path, file_format=fmt)
    except MeshError:
        raise
    except SystemExit:
        text = " ".join(noise.getvalue().split())[:200]
        raise MeshError(f"{src}: cannot read as {what}" + (f": {text}" if text else "")) from None
    except Exception as e:  # noqa: BLE001 - any parser failure means a bad or foreign file
        msg = str(e).splitlines()[0][:200] if str(e) else ""
        raise MeshError(f"{src}: cannot read as {what}: {type(e).__name__}: {msg}") from None
    mesh = _from_meshio(m, src, element_tags)
    if node_tags is not None and len(node_tags) == mesh.n_nodes and len(np.unique(node_tags)) == len(node_tags):
        mesh.node_ids = node_tags  # gmsh's node tags (meshio numbers the points 0..N-1 in file order)
    return mesh


def _from_meshio(m: Any, src: str, element_tags: np.ndarray | None = None) -> Mesh:
    """A :class:`Mesh` of meshio's cells. ``element_tags`` (gmsh's, one per meshio cell in its
    order: :func:`meshes.msh.scan`) or the ``cell_id`` field of flexgage's own VTU become
    ``cell_ids``; without either (other formats, or a count that does not match) the cells are
    numbered 1..E across all kinds in ``CELL_KINDS`` order (noted), so that an element number
    names one element in every case."""
    pts = np.asarray(m.points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise MeshError(f"{src}: points must be 2-D or 3-D, got shape {pts.shape}")
    if pts.shape[1] == 2:
        pts = np.hstack([pts, np.zeros((len(pts), 1))])
    phys = m.cell_data.get("gmsh:physical")
    # physical names: (tag, dim) -> name
    names: dict[tuple[int, int], str] = {}
    for name, val in (m.field_data or {}).items():
        v = np.asarray(val).ravel()
        if len(v) >= 2:
            names[(int(v[0]), int(v[1]))] = str(name)
    n_cells = sum(len(b.data) for b in m.cells)
    gmsh_tags = element_tags is not None
    if gmsh_tags and len(element_tags) != n_cells:
        element_tags = gmsh_tags = None
    own = (m.cell_data or {}).get("cell_id")  # flexgage's VTU (meshes.write_vtu) keeps the numbers
    if element_tags is None and own is not None and len(own) == len(m.cells):
        flat = np.concatenate([np.asarray(v).ravel() for v in own]) if len(own) else np.zeros(0)
        if len(flat) == n_cells and np.isfinite(flat).all() and (flat == np.round(flat)).all():
            element_tags = flat.astype(np.int64)
    blocks: dict[str, list[np.ndarray]] = {k: [] for k in CELL_KINDS}
    block_tags: dict[str, list[np.ndarray]] = {k: [] for k in CELL_KINDS}
    first = 0
    block_phys: dict[str, list[np.ndarray]] = {k: [] for k in CELL_KINDS}
    masks = {k[len("region:"):]: v for k, v in (m.cell_data or {}).items() if k.startswith("region:")}
    block_masks: dict[str, dict[str, list[np.ndarray]]] = {name: {k: [] for k in CELL_KINDS} for name in masks}
    notes: list[str] = []
    for bi, block in enumerate(m.cells):
        ctype = block.type
        data = np.asarray(block.data)
        if ctype in _VOLUME:
            raise MeshError(f"{src}: the file holds {ctype} volume cells; flexgage models thin sheets "
                            f"with shells - mesh the sheet's mid-surface (2-D cells) instead")
        if ctype in _HIGHER_ORDER:
            kind, k = _HIGHER_ORDER[ctype]
            data = data[:, :k]
            notes.append(f"{ctype} reduced to {kind} (corner nodes)")
        elif ctype in _MESHIO_KINDS:
            kind = _MESHIO_KINDS[ctype]
        else:
            raise MeshError(f"{src}: unsupported cell type {ctype!r}")
        if data.ndim != 2 or data.shape[1] != CELL_KINDS[kind]:
            raise MeshError(f"{src}: malformed {ctype} connectivity, shape {data.shape}")
        if not np.issubdtype(data.dtype, np.integer):
            raise MeshError(f"{src}: non-integer {ctype} connectivity")
        blocks[kind].append(data.astype(np.int64))
        if element_tags is not None:
            block_tags[kind].append(element_tags[first:first + len(data)])
        first += len(block.data)
        if phys is not None:
            tags = np.asarray(phys[bi]).astype(np.int64).ravel()
            if len(tags) != len(data):
                raise MeshError(f"{src}: gmsh:physical tags do not match the {ctype} cells")
            block_phys[kind].append(tags)
        for name, per_block in masks.items():
            mk = np.asarray(per_block[bi]).ravel()
            if len(mk) != len(data):
                raise MeshError(f"{src}: cell field 'region:{name}' does not match the {ctype} cells")
            block_masks[name][kind].append(mk)
    cells = {k: np.vstack(v) for k, v in blocks.items() if v}
    if not cells:
        raise MeshError(f"{src}: the file holds no cells")
    regions: dict[str, dict[str, np.ndarray]] = {}
    node_sets: dict[str, list[np.ndarray]] = {}
    dims = {"tri3": 2, "quad4": 2, "line2": 1, "vertex": 0}
    if phys is not None:
        for kind in cells:
            tags = np.concatenate(block_phys[kind]) if block_phys[kind] else np.zeros(0, np.int64)
            for t in np.unique(tags):
                if t <= 0:
                    continue
                name = names.get((int(t), dims[kind]), f"physical_{dims[kind]}d_{int(t)}")
                rows = np.flatnonzero(tags == t)
                if dims[kind] == 2 or kind == "line2":
                    regions.setdefault(name, {})[kind] = rows
                if dims[kind] <= 1 and not name.startswith("flexgage:"):
                    node_sets.setdefault(name, []).append(cells[kind][rows].ravel())
    elif masks:
        for name, by_kind in block_masks.items():
            for kind, parts in by_kind.items():
                if parts:
                    rows = np.flatnonzero(np.concatenate(parts) > 0)
                    if len(rows):
                        regions.setdefault(name, {})[kind] = rows
    else:
        kinds_of = [_MESHIO_KINDS.get(b.type) or _HIGHER_ORDER.get(b.type, (None,))[0] for b in m.cells]
        offsets, seen = [], {}
        for b, k in zip(m.cells, kinds_of):
            offsets.append(seen.get(k, 0))
            seen[k] = seen.get(k, 0) + len(b.data)
        for name, sets in (getattr(m, "cell_sets", None) or {}).items():
            if str(name).startswith("gmsh:"):
                continue
            for kind, off, rows in zip(kinds_of, offsets, sets):
                if rows is None or len(rows) == 0:
                    continue
                regions.setdefault(str(name), {})[kind] = np.asarray(rows, dtype=np.int64).ravel() + off
    # node sets stored as point masks (flexgage's VTU writer)
    for key, val in (m.point_data or {}).items():
        if key.startswith("nodeset:"):
            mask = np.asarray(val).ravel()
            if len(mask) != len(pts):
                raise MeshError(f"{src}: point field {key!r} has the wrong length")
            node_sets.setdefault(key[len("nodeset:"):], []).append(np.flatnonzero(mask > 0))
    # vertex cells are node sets; keep as cells only points used by nothing else
    if "vertex" in cells and phys is not None:
        v = cells["vertex"][:, 0]
        other = np.zeros(len(pts), bool)
        for k, c in cells.items():
            if k != "vertex":
                other[c.ravel()] = True
        keep, at = np.unique(v[~other[v]], return_index=True) if len(v) else (v, v)
        if len(keep):
            cells["vertex"] = keep.reshape(-1, 1)
            if element_tags is not None:  # the tag of the first point element on each kept node
                block_tags["vertex"] = [np.concatenate(block_tags["vertex"])[~other[v]][at]]
        else:
            del cells["vertex"]
        for name in list(regions):
            regions[name].pop("vertex", None)
            if not regions[name]:
                del regions[name]
    # shells in no region -> "default"
    covered = {k: np.zeros(len(c), bool) for k, c in cells.items()}
    for by_kind in regions.values():
        for k, rows in by_kind.items():
            covered[k][rows] = True
    default = {k: np.flatnonzero(~covered[k]) for k in ("tri3", "quad4") if k in cells and (~covered[k]).any()}
    if default:
        if "default" in regions:
            raise MeshError(f"{src}: a group is named 'default' but some shells belong to no group")
        regions["default"] = default
    ns = {name: np.unique(np.concatenate(parts)) for name, parts in node_sets.items()}
    for name, idx in ns.items():
        if len(idx) and (idx.min() < 0 or idx.max() >= len(pts)):
            raise MeshError(f"{src}: node set {name!r} refers to nodes that do not exist")
    if element_tags is not None:
        cell_ids = {k: np.concatenate(block_tags[k]) for k in cells}
        if gmsh_tags:
            _unique_tags(cell_ids, src)
    else:  # Mesh numbers them 1..E across the kinds
        cell_ids = {}
        if len(cells) > 1:
            notes.append(f"the file has no element numbers: cells numbered 1..{sum(map(len, cells.values()))} "
                         "in the order " + ", ".join(k for k in CELL_KINDS if k in cells))
    mesh = Mesh(nodes=pts, cells=cells, regions=regions, node_sets=ns, source=src, cell_ids=cell_ids)
    if notes:
        mesh.info["notes"] = notes
    return mesh


def _unique_tags(cell_ids: dict[str, np.ndarray], src: str) -> None:
    """gmsh element tags are unique; a file that repeats one is refused, naming it."""
    allt = np.concatenate(list(cell_ids.values()))
    u, counts = np.unique(allt, return_counts=True)
    if (counts > 1).any():
        t = int(u[counts > 1][0])
        kinds = [k for k, v in cell_ids.items() if (v == t).any()]
        raise MeshError(f"{src}: element tag {t} is used by {int(counts[u == t][0])} elements "
                        f"({', '.join(kinds)}); gmsh element tags are unique")
