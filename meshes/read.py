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
        _msh_precheck(path)
        mesh = _read_meshio(path, "gmsh")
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


def _msh_precheck(path: Path) -> None:
    """Walk the sections of an ASCII gmsh file and reject absurd counts and node tags before
    meshio allocates or loops over them (a corrupted count could otherwise make the parser run
    for minutes or allocate gigabytes). Binary files are left to meshio, whose reads are
    bounded by the file size."""
    size = path.stat().st_size
    with open(path, "rb") as f:
        raw = f.read()
    if not raw.lstrip().startswith(b"$MeshFormat"):
        raise MeshError(f"{path}: not a gmsh file (no $MeshFormat header)")
    lines = raw.split(b"\n")
    try:
        version, binary = lines[1].split()[:2]
        v41 = float(version) >= 4
        binary = int(binary) != 0
    except (IndexError, ValueError):
        raise MeshError(f"{path}: malformed $MeshFormat line") from None
    tag_limit = max(10_000_000, 100 * size)
    if binary:
        _msh_binary_precheck(path, raw, v41, size, tag_limit)
        return

    def ints(i: int, k: int | None = None) -> list[int]:
        if i >= len(lines):
            raise MeshError(f"{path}: file ends inside a section (line {i + 1})")
        try:
            vals = [int(t) for t in lines[i].split()[:k]]
        except ValueError:
            raise MeshError(f"{path}, line {i + 1}: expected integers, got {lines[i][:60]!r}") from None
        if any(v < 0 or v > tag_limit for v in vals):
            raise MeshError(f"{path}, line {i + 1}: count or tag {max(vals)} is out of range")
        return vals

    def need(i: int, n: int, what: str) -> None:
        if n > len(lines) - i:
            raise MeshError(f"{path}, line {i}: {what} declares {n} lines, but the file has only "
                            f"{len(lines) - i} left")

    tags: dict[int, int] = {}  # node tag -> line number (1-based)

    def node_tag(t: int) -> None:
        (tag,) = ints(t, 1) or [None]
        if tag is None:
            return
        if tag in tags:
            raise MeshError(f"{path}, line {t + 1}: node {tag} is defined twice (first on line "
                            f"{tags[tag]})")
        tags[tag] = t + 1

    i = 0
    while i < len(lines):
        head = lines[i].strip()
        if head == b"$Nodes":
            if v41:
                hdr = ints(i + 1, 4)
                if len(hdr) < 4:
                    raise MeshError(f"{path}, line {i + 2}: malformed $Nodes header")
                j = i + 2
                for _ in range(hdr[0]):
                    blk = ints(j, 4)
                    if len(blk) < 4:
                        raise MeshError(f"{path}, line {j + 1}: malformed node block header")
                    need(j + 1, 2 * blk[3], "a node block")
                    for t in range(j + 1, j + 1 + blk[3]):
                        node_tag(t)
                    j += 1 + 2 * blk[3]
                i = j
            else:
                (n,) = ints(i + 1, 1) or [0]
                need(i + 2, n, "$Nodes")
                for t in range(i + 2, i + 2 + n):
                    node_tag(t)
                i += 2 + n
            continue
        if head == b"$Elements":
            if v41:
                hdr = ints(i + 1, 4)
                if len(hdr) < 4:
                    raise MeshError(f"{path}, line {i + 2}: malformed $Elements header")
                j = i + 2
                for _ in range(hdr[0]):
                    blk = ints(j, 4)
                    if len(blk) < 4:
                        raise MeshError(f"{path}, line {j + 1}: malformed element block header")
                    need(j + 1, blk[3], "an element block")
                    j += 1 + blk[3]
                i = j
            else:
                (n,) = ints(i + 1, 1) or [0]
                need(i + 2, n, "$Elements")
                i += 2 + n
            continue
        if head in (b"$PhysicalNames", b"$Entities"):
            counts = ints(i + 1, 4 if head == b"$Entities" else 1)
            need(i + 2, sum(counts), head.decode())
        i += 1


def _msh_binary_precheck(path: Path, raw: bytes, v41: bool, size: int, tag_limit: int) -> None:
    """Counts of a binary gmsh file (little-endian int32 / size_t as written by gmsh)."""
    def bad(what: str, value: int) -> MeshError:
        return MeshError(f"{path}: {what} {value} is out of range for a file of {size} bytes")

    for section in (b"$Nodes\n", b"$Elements\n"):
        at = raw.find(section)
        if at < 0:
            continue
        pos = at + len(section)
        if not v41:
            end = raw.find(b"\n", pos)
            try:
                n = int(raw[pos:end])
            except ValueError:
                raise MeshError(f"{path}: malformed {section.strip().decode()} count") from None
            if n < 0 or n > size:
                raise bad(f"{section.strip().decode()} count", n)
            continue
        hdr = np.frombuffer(raw, dtype="<u8", count=4, offset=pos) if pos + 32 <= len(raw) else None
        if hdr is None:
            raise MeshError(f"{path}: file ends inside {section.strip().decode()}")
        n_blocks, n_items = int(hdr[0]), int(hdr[1])
        if n_blocks > size or n_items > size:
            raise bad(f"{section.strip().decode()} count", max(n_blocks, n_items))
        if section == b"$Nodes\n" and int(hdr[3]) > tag_limit:
            raise bad("largest node tag", int(hdr[3]))
        pos += 32
        for _ in range(n_blocks):  # block header: 3 x int32, size_t count
            if pos + 20 > len(raw):
                raise MeshError(f"{path}: file ends inside {section.strip().decode()}")
            dim, _tag, third = np.frombuffer(raw, dtype="<i4", count=3, offset=pos)
            count = int(np.frombuffer(raw, dtype="<u8", count=1, offset=pos + 12)[0])
            if count > size:
                raise bad("block size", count)
            pos += 20
            if section == b"$Nodes\n":
                pos += 8 * count + 8 * 3 * count  # tags, then coordinates (non-parametric)
                if third:
                    raise MeshError(f"{path}: parametric node blocks are not supported")
            else:
                nodes_per = _GMSH_NODES.get(int(third))
                if nodes_per is None:
                    return  # unknown element type: meshio reports it
                pos += 8 * count * (1 + nodes_per)


#: nodes per gmsh element type (the types flexgage meets).
_GMSH_NODES = {1: 2, 2: 3, 3: 4, 4: 4, 5: 8, 6: 6, 7: 5, 8: 3, 9: 6, 10: 9, 11: 10, 15: 1, 16: 8,
               17: 20, 18: 15, 19: 13}


def _scale(mesh: Mesh, units: str) -> None:
    L = UNITS[units]
    F = _FORCE.get(units, 1.0)
    mesh.nodes = mesh.nodes * L
    if mesh.deck is not None:
        mesh.deck.scale(L, F)


def _read_meshio(path: Path, fmt: str | None) -> Mesh:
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
    return _from_meshio(m, src)


def _from_meshio(m: Any, src: str) -> Mesh:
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
    blocks: dict[str, list[np.ndarray]] = {k: [] for k in CELL_KINDS}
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
        keep = np.unique(v[~other[v]]) if len(v) else v
        if len(keep):
            cells["vertex"] = keep.reshape(-1, 1)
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
    mesh = Mesh(nodes=pts, cells=cells, regions=regions, node_sets=ns, source=src)
    if notes:
        mesh.info["notes"] = notes
    return mesh
