"""From the :class:`~.state.DeckState` of a read deck to a :class:`~meshes.mesh.Mesh`: ids to
rows (vectorized), sets to regions and node sets, names checked and made canonical."""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..ids import IdIndex
from ..mesh import SHELL_KINDS, Mesh
from ..cards import BeamSectionCard
from ..sections import SectionError, abaqus_section, arbitrary_section
from ..split import split_elements
from .discrete import NORMAL_TOL_DEG, check_normals, resolve_couplings, resolve_discrete, resolve_distributing
from .state import CELL_NODES, DeckState, ElementBlock

__all__ = ["build_mesh"]


def _unique_in_order(ids: list[int]) -> np.ndarray:
    a = np.asarray(ids, dtype=np.int64)
    if not a.size:
        return a
    _, first = np.unique(a, return_index=True)
    return a[np.sort(first)]


def build_mesh(st: DeckState) -> Mesh:
    """The mesh of a fully read deck (SI units; ``mesh.deck`` the deck's cards).

    Raises
    ------
    MeshError
        An open ``*STEP``, no nodes, incomplete materials, ids defined twice, references to
        undefined nodes, elements, sets or materials.
    """
    src, deck = st.src, st.deck
    if st.in_step:
        raise MeshError(f"{src}: *STEP without *END STEP")
    if not st.node_ids or not sum(len(i) for i in st.node_ids):
        raise MeshError(f"{src}: no *NODE data")
    for m in deck.materials.values():
        missing = [k for k in ("E", "rho") if not np.isfinite(getattr(m, k))]
        if missing:
            kw = {"E": "*ELASTIC", "rho": "*DENSITY"}
            raise MeshError(f"{src}: material {m.name!r} has no {', '.join(kw[k] for k in missing)}")
    nid = np.concatenate(st.node_ids)
    coords = np.concatenate(st.coords)
    nodes = IdIndex(nid)
    dup = nodes.duplicates()
    if dup.size:
        raise MeshError(f"{src}: node id(s) {sorted(set(nid[dup].tolist()))[:10]} defined twice")
    _element_index(st)  # ids unique over all (parent) elements
    n_deck_nodes = len(nid)
    parents = [(b.ids, b.conn, b.card.params.get("TYPE", "").upper()) for b in st.elements]  # before the split
    nid, coords, nodes = _split(st, nid, coords, nodes)
    elements = _Elements(st)
    resolve_discrete(deck, st.discrete, st.discrete_props, st.elsets, nodes, st.units, st.length)

    cells: dict[str, np.ndarray] = {}
    cell_ids: dict[str, np.ndarray] = {}
    for kind in CELL_NODES:
        blocks = [b for b in st.elements if b.kind == kind]
        if not blocks:
            continue
        conn = np.concatenate([b.conn for b in blocks])
        rows = nodes.find(conn)
        if (rows < 0).any():
            bad = int(conn[rows < 0][0])
            raise MeshError(f"{src}: a {kind} element refers to undefined node {bad}")
        cells[kind] = rows
        cell_ids[kind] = np.concatenate([b.ids for b in blocks])
    if st.normals:
        check_normals(st.normals, elements.element_of, coords, nodes)
        st.notes.append(f"{src}: {len(st.normals)} *NORMAL line(s) within {NORMAL_TOL_DEG} deg of the "
                        "element normals ignored (they only steer CalculiX's shell expansion)")

    nsets, elsets = st.nsets, st.elsets
    if "NALL" not in nsets.names:  # CalculiX's automatic sets
        nsets.add("NALL", nid)
    if "EALL" not in elsets.names and len(elements.ids):
        elsets.add("EALL", elements.ids)
    node_sets = {}
    for key, name in nsets.names.items():
        ids = _unique_in_order(nsets.array(key))
        rows = nodes.find(ids)
        if (rows < 0).any():
            raise MeshError(f"{src}: node set {name!r} refers to undefined node {int(ids[rows < 0][0])}")
        node_sets[name] = rows
    regions = _regions(st, elements)
    _boundaries(st)
    _canonical_names(st, nodes)
    _beam_sections(st, regions, cells, coords, elsets)
    _nodal_thickness(st, regions, cells, nodes, node_sets, n_deck_nodes)
    _thick_shells(st, regions, cells, coords * st.length)
    _transforms(st, node_sets, coords)
    if st.distributing or any(v[0] == "DCOUP3D" for v in st.discrete.values()):
        n_c = resolve_distributing(deck, st.distributing, st.discrete, elsets, node_sets, nodes)
        st.notes.append(f"{n_c} *DISTRIBUTING COUPLING(s): the reference node's translations are the weighted mean "
                        "of its nodes' (CalculiX; rotations not coupled)")
    n_k = resolve_couplings(st, deck, nodes, parents)
    if n_k:
        st.notes.append(f"{n_k} kinematic coupling(s): the coupled DOFs follow the reference node rigidly")
    if st.skipped:
        st.notes.append("cards that do not change the modes of the *FREQUENCY step, skipped: "
                        + ", ".join(f"{k} x{v}" if v > 1 else k for k, v in sorted(st.skipped.items())))
    info = {"units": st.units}
    if st.notes:
        info["notes"] = st.notes
    return Mesh(nodes=coords * st.length, cells=cells, regions=regions, node_sets=node_sets,
                node_ids=nid, cell_ids=cell_ids, source=src, deck=deck, info=info)


class _Elements:
    """Shell and beam elements over all ``*ELEMENT`` cards: deck id -> (kind, row of kind) rows;
    a split quadratic element has several rows (its facets) under its id."""

    def __init__(self, st: DeckState) -> None:
        kinds = list(CELL_NODES)
        ids, kind, row = [], [], []
        done = dict.fromkeys(kinds, 0)
        for b in st.elements:
            ids.append(b.ids)
            kind.append(np.full(len(b.ids), kinds.index(b.kind)))
            row.append(done[b.kind] + np.arange(len(b.ids)))
            done[b.kind] += len(b.ids)
        self.kinds = kinds
        self.ids = np.concatenate(ids) if ids else np.zeros(0, np.int64)
        self.kind = np.concatenate(kind) if kind else np.zeros(0, np.int64)
        self.row = np.concatenate(row) if row else np.zeros(0, np.int64)
        self.index = IdIndex(self.ids)
        self.st = st

    def rows_of(self, members: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All element rows (positions in :attr:`ids`) of the member ids, in member order, and
        the members that are not defined."""
        s = self.index.sorted
        lo = np.searchsorted(s, members, "left")
        hi = np.searchsorted(s, members, "right")
        missing = members[hi == lo]
        counts = hi - lo
        starts = np.repeat(lo, counts)
        within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        return self.index.order[starts + within], missing

    def element_of(self, eid: int):
        """(kind, deck node ids) of element ``eid`` (its first facet) or None."""
        k = int(self.index.find(np.array([eid]))[0])
        if k < 0:
            return None
        kind = self.kinds[self.kind[k]]
        r = int(self.row[k])
        for b in self.st.elements:
            if b.kind == kind:
                if r < len(b.ids):
                    return kind, b.conn[r].tolist()
                r -= len(b.ids)
        return None  # pragma: no cover - rows are consistent by construction


def _element_index(st: DeckState) -> None:
    """An element id used twice (also by a discrete element) is an error at the line of its
    second definition."""
    el = _Elements(st)
    dup = el.index.duplicates()
    disc = np.fromiter(st.discrete, dtype=np.int64, count=len(st.discrete))
    clash = np.flatnonzero(np.isin(el.ids, disc))
    bad = np.concatenate([dup, clash])
    if bad.size:
        k = int(bad.min())
        n = k
        for b in st.elements:
            if n < len(b.ids):
                raise MeshError(f"{b.card.where(int(b.rows[n]))}: element {int(el.ids[k])} defined twice")
            n -= len(b.ids)


def _regions(st: DeckState, elements: _Elements) -> dict[str, dict[str, np.ndarray]]:
    """Element sets -> regions (sets of discrete elements only are no regions)."""
    regions: dict[str, dict[str, np.ndarray]] = {}
    disc = np.fromiter(st.discrete, dtype=np.int64, count=len(st.discrete))
    for key, name in st.elsets.names.items():
        listed = st.elsets.array(key)
        members = _unique_in_order(listed)
        members = members[~np.isin(members, disc)]
        if not members.size and len(listed):
            continue
        k, missing = elements.rows_of(members)
        if missing.size:
            raise MeshError(f"{st.src}: element set {name!r} refers to undefined element {int(missing[0])}")
        per: dict[str, np.ndarray] = {}
        kind, row = elements.kind[k], elements.row[k]
        for code in dict.fromkeys(kind.tolist()):
            per[elements.kinds[code]] = row[kind == code]
        regions[name] = per
    return regions


#: Abaqus' thin shells (a discrete Kirchhoff constraint: the physics of flexgage's facets)
THIN_TYPES = frozenset({"S4R5", "S8R5", "S9R5", "STRI3", "STRI65"})
#: largest thickness / size at which a Kirchhoff shell stands for Abaqus' shear-flexible shells
#: (S3, S4, S4R, S8R, ...; CalculiX expands them into bricks): the size is the square root of
#: the deck's shell area, as for Nastran's PSHELL with MID3 (meshes.nastran.build_deck.THIN)
THIN = 1.0 / 20.0


def _thick_shells(st: DeckState, regions: dict, cells: dict, xyz: np.ndarray) -> None:
    """Refuse a ``*SHELL SECTION`` thicker than :data:`THIN` x the model's size on elements
    that are not Abaqus thin shells: their transverse shear changes the modes."""
    area = 0.0
    for kind, (a, b) in (("tri3", (1, 2)), ("quad4", (2, 3))):
        if kind in cells and len(cells[kind]):
            x = xyz[cells[kind]]
            d1 = x[:, a] - x[:, 0] if kind == "tri3" else x[:, 2] - x[:, 0]
            d2 = x[:, b] - x[:, 0] if kind == "tri3" else x[:, 3] - x[:, 1]
            with np.errstate(over="ignore", invalid="ignore"):  # absurd coordinates: validate names them
                area += 0.5 * float(np.linalg.norm(np.cross(d1, d2), axis=1).sum())
    if not area > 0:
        return
    size = float(np.sqrt(area))
    thin = {kind: np.concatenate([np.full(len(b.ids), b.card.params.get("TYPE", "").upper() in THIN_TYPES)
                                  for b in st.elements if b.kind == kind])
            for kind in ("tri3", "quad4") if kind in cells}
    for s in st.deck.shell_sections:
        t = float(np.nanmax(s.element_thickness)) if s.element_thickness is not None else float(s.thickness)
        if not t > THIN * size:
            continue
        rows = regions.get(s.elset, {})
        if all(thin[k][r].all() for k, r in rows.items() if k in thin):
            continue
        raise MeshError(f"{s.where or st.src}: the section is thick: t = {t / st.length:g} is "
                        f"{t / size:.2g} of the model's size sqrt(shell area) = {size / st.length:.4g}; Abaqus' "
                        "S3/S4/S4R/S8R shells (and CalculiX's brick expansion) include the transverse shear, "
                        "flexgage's Kirchhoff shells do not (thin shells only, t/L <= 1/20; S4R5, S8R5, S9R5, "
                        "STRI3 and STRI65 are Abaqus' thin shells)")


def _canonical_names(st: DeckState, nodes: IdIndex) -> None:
    """Sections, materials and boundaries refer to defined names, spelled as defined."""
    src, deck, elsets, nsets = st.src, st.deck, st.elsets, st.nsets
    for s in deck.shell_sections:
        key = s.elset.upper()
        if key not in elsets.names:
            raise MeshError(f"{src}: *SHELL SECTION refers to undefined element set {s.elset!r}")
        s.elset = elsets.names[key]
        if s.material.upper() not in deck.materials:
            raise MeshError(f"{src}: *SHELL SECTION on {s.elset!r} refers to undefined material {s.material!r}")
        s.material = deck.materials[s.material.upper()].name
    deck.materials = {m.name: m for m in deck.materials.values()}
    for b in deck.boundaries:
        if b.target.startswith("#"):
            if int(b.target[1:]) not in nodes:
                raise MeshError(f"{src}: *BOUNDARY on undefined node {b.target[1:]}")
        else:
            if b.target.upper() not in nsets.names:
                raise MeshError(f"{src}: *BOUNDARY on undefined node set {b.target!r}")
            b.target = nsets.names[b.target.upper()]


def _nodal_thickness(st: DeckState, regions: dict, cells: dict, nodes: IdIndex, node_sets: dict,
                     n_deck_nodes: int) -> None:
    """``*SHELL SECTION, NODAL THICKNESS``: each shell cell's thickness is the mean of its nodes'
    ``*NODAL THICKNESS`` (centre nodes made by the splitter have none), its bending scaled by
    ``mean(t^3) / mean(t)^3``. A ``*NODAL THICKNESS`` without such a section is refused: Abaqus
    and CalculiX 2.20 ignore it then, CalculiX up to 2.1x applied it (its test ``shellf``)."""
    if not st.nodal_thickness:
        if st.nodal_thickness_sections:
            sec = st.deck.shell_sections[st.nodal_thickness_sections[0]]
            raise MeshError(f"{st.src}: *SHELL SECTION on {sec.elset!r} has NODAL THICKNESS but the deck has no "
                            "*NODAL THICKNESS")
        return
    if not st.nodal_thickness_sections:
        raise MeshError(f"{st.nodal_thickness[0][2]}: *NODAL THICKNESS without NODAL THICKNESS on a *SHELL SECTION: "
                        "Abaqus and CalculiX 2.20 ignore it, CalculiX up to 2.1x applied it - add the parameter to "
                        "the *SHELL SECTION (or remove the card)")
    t_node = np.full(len(nodes.ids), np.nan)
    names = {k.upper(): v for k, v in node_sets.items()}
    for target, t, where in st.nodal_thickness:
        if target.upper() in names:
            t_node[names[target.upper()]] = t
        elif target.lstrip("+-").isdigit():
            row = nodes.find(np.array([int(target)]))
            if row[0] < 0:
                raise MeshError(f"{where}: *NODAL THICKNESS on undefined node {target}")
            t_node[row] = t
        else:
            raise MeshError(f"{where}: *NODAL THICKNESS on undefined node set {target!r}")
    for i in st.nodal_thickness_sections:
        sec = st.deck.shell_sections[i]
        t_el, bend = [], []
        for kind in SHELL_KINDS:
            idx = regions.get(sec.elset, {}).get(kind)
            if idx is None or not len(idx):
                continue
            conn = cells[kind][np.asarray(idx, dtype=np.int64)]
            tt = t_node[conn]
            missing = np.isnan(tt) & (conn < n_deck_nodes)
            if missing.any():
                raise MeshError(f"{st.src}: *SHELL SECTION, NODAL THICKNESS on {sec.elset!r}: node "
                                f"{int(nodes.ids[conn[missing][0]])} has no *NODAL THICKNESS")
            mean = np.nanmean(tt, axis=1)
            t_el.append(mean)
            bend.append(np.nanmean(tt**3, axis=1) / mean**3)
        if not t_el:
            raise MeshError(f"{st.src}: *SHELL SECTION, NODAL THICKNESS on {sec.elset!r}: no shell elements")
        sec.element_thickness = np.concatenate(t_el)
        sec.thickness = float(sec.element_thickness.mean())
        sec.bending_ratio = np.concatenate(bend)
    st.notes.append(f"*NODAL THICKNESS: element thicknesses of {len(st.nodal_thickness_sections)} *SHELL SECTION(s) "
                    "from their nodes (mean; bending by the mean of t^3)")


def _split(st: DeckState, nid: np.ndarray, coords: np.ndarray, nodes: IdIndex):
    """Quadratic elements -> linear facets (new centre nodes for 8-node quadrilaterals)."""
    if not any(b.split for b in st.elements):
        return nid, coords, nodes
    next_id = int(nid.max()) + 1
    new_ids, new_xyz, counts = [], [], {}
    blocks = []

    def at(ids):
        rows = nodes.find(ids)
        if (rows < 0).any():
            raise MeshError(f"{st.src}: an element refers to undefined node {int(ids[rows < 0][0])}")
        return coords[rows]

    for b in st.elements:
        if not b.split:
            blocks.append(b)
            continue
        kind, facets, parent, ids, xyz = split_elements(b.split, b.conn, at, next_id)
        next_id += len(ids)
        new_ids.append(ids)
        new_xyz.append(xyz)
        name = b.card.params.get("TYPE", "").upper()
        counts[name] = counts.get(name, 0) + len(b.ids)
        blocks.append(ElementBlock(kind, b.ids[parent], facets, b.card, b.rows[parent]))
    st.elements = blocks
    for name, n in counts.items():
        into = "two B31" if name.startswith("B32") else "four linear facets"
        st.notes.append(f"{n} {name} element(s) split into {into} each through their mid-side nodes"
                        + (" (and a centre node)" if name in ("S8", "S8R", "S8R5") else "")
                        + ("" if name.startswith("B32") else "; strains are reported per original element"))
    if new_ids:
        nid = np.concatenate([nid, *new_ids])
        coords = np.vstack([coords, *new_xyz])
        st.node_ids.append(np.concatenate(new_ids))
        nodes = IdIndex(nid)
    return nid, coords, nodes


def _boundaries(st: DeckState) -> None:
    """``*BOUNDARY`` lines of the model data, of earlier steps (they persist) and of the
    frequency step apply; those of later steps cannot act on it (noted)."""
    freq = st.frequency_step
    later = [w for b, k, w in st.boundaries if freq is not None and k > freq]
    st.deck.boundaries = [b for b, k, w in st.boundaries if freq is None or k <= freq]
    if later:
        st.notes.append(f"{len(later)} *BOUNDARY line(s) in steps after the *FREQUENCY step ignored "
                        f"(first at {later[0]})")
    if st.general_steps and freq is not None:
        st.notes.append(f"the *FREQUENCY step's modes are solved; {len(st.general_steps)} other step(s) "
                        "(loads, responses) do not change them")


def _beam_sections(st: DeckState, regions: dict, cells: dict, coords: np.ndarray, elsets) -> None:
    """``*BEAM SECTION`` / ``*BEAM GENERAL SECTION`` -> :class:`BeamSectionCard` (n1 = local 1 =
    the beam's y axis; a section origin off its centroid becomes a rigid offset)."""
    deck = st.deck
    open_sections: set[str] = set()
    for rec in st.beam_sections:
        key = rec["elset"].upper()
        if key not in elsets.names or elsets.names[key] not in regions or "line2" not in regions[elsets.names[key]]:
            raise MeshError(f"{rec['where']}: beam section on {rec['elset']!r}, which has no beam elements")
        elset = elsets.names[key]
        if "material" in rec:
            mat = rec["material"]
            deck.materials[mat.name] = mat
        else:
            by_key = {m.name.upper(): m for m in deck.materials.values()}
            if rec["material_name"].upper() not in by_key:
                raise MeshError(f"{rec['where']}: beam section refers to undefined material {rec['material_name']!r}")
            mat = by_key[rec["material_name"].upper()]
        L = st.length
        if rec["shape"] == "GENERAL":
            A, I11, I12, I22, J = rec["dims"]
            cy = cz = 0.0
            A, Iz, Iy, Iyz, J = A * L**2, I22 * L**4, I11 * L**4, I12 * L**4, J * L**4
        else:
            try:
                if rec["shape"] == "ARBITRARY":
                    c, closed = arbitrary_section(rec["points"], rec["thickness"])
                    if not closed:
                        open_sections.add("ARBITRARY")
                else:
                    c = abaqus_section(rec["shape"], rec["dims"])
            except SectionError as e:
                raise MeshError(f"{rec['where']}: {e}") from None
            A, Iz, Iy, Iyz, J = c.A * L**2, c.I1 * L**4, c.I2 * L**4, c.I12 * L**4, c.J * L**4
            cy, cz = c.centroid[0] * L, c.centroid[1] * L
            if rec["shape"] in ("I", "L"):
                open_sections.add(rec["shape"])
            if rec["shape"] == "BOX" and rec.get("calculix_form"):
                st.notes.append(f"{rec['where']}: CalculiX's BOX beam section: torsion from Bredt's J = {c.J:.4g} "
                                f"(deck units); CalculiX 2.11-2.20 come out stiffer in torsion, as with J = I1 + I2 "
                                f"= {c.I1 + c.I2:.4g} ({(c.I1 + c.I2) / c.J:.2f} x; measured on its boxprofile "
                                "test deck), the bending agrees")
        rows = np.asarray(regions[elset]["line2"], dtype=np.int64)
        n1 = np.asarray(rec["n1"], float)
        off = None
        if cy or cz:  # the nodes on the section origin, the beam axis through the centroid
            X = coords[cells["line2"][rows]] * L
            t = X[:, 1] - X[:, 0]
            t /= np.linalg.norm(t, axis=1, keepdims=True)
            y = n1 - (t @ n1)[:, None] * t
            y /= np.linalg.norm(y, axis=1, keepdims=True)
            off = cy * y + cz * np.cross(t, y)
        deck.beam_sections.append(BeamSectionCard(elset, mat.name, A, Iy, Iz, J, n1, Iyz=Iyz,
                                                  offset_a=off, offset_b=off, where=rec["where"]))
    if st.beam_sections:
        st.notes.append("beams: Euler-Bernoulli (B31's transverse shear flexibility neglected: slender beams)")
    if open_sections:
        st.notes.append(f"open sections ({', '.join(sorted(open_sections))}): Saint-Venant torsion only - no warping "
                        "stiffness, the shear centre on the centroid (no bending-torsion coupling); torsion modes of "
                        "short open-section beams can differ from codes that model them (CalculiX expands beams "
                        "into bricks)")


def _transforms(st: DeckState, node_sets: dict, coords: np.ndarray) -> None:
    """``*TRANSFORM`` -> the node output frames (supports act in them)."""
    ids = np.concatenate(st.node_ids)
    for tr in st.transforms:
        names = {k.upper(): k for k in node_sets}
        if tr["nset"].upper() not in names:
            raise MeshError(f"{tr['where']}: *TRANSFORM on undefined node set {tr['nset']!r}")
        rows = node_sets[names[tr["nset"].upper()]]
        a, b = tr["a"], tr["b"]
        for r in np.asarray(rows).tolist():
            if tr["type"] == "R":
                x = a / np.linalg.norm(a)
                y = b - (b @ x) * x
                if not np.linalg.norm(x) > 0 or not np.linalg.norm(y) > 1e-12 * np.linalg.norm(b):
                    raise MeshError(f"{tr['where']}: *TRANSFORM points a and b are zero or parallel")
                y /= np.linalg.norm(y)
                F = np.stack([x, y, np.cross(x, y)], axis=1)
            else:
                z = (b - a) / np.linalg.norm(b - a)
                d = coords[r] - a
                rad = d - (d @ z) * z
                if np.linalg.norm(rad) <= 1e-12 * max(np.linalg.norm(d), 1e-300):
                    raise MeshError(f"{tr['where']}: node {int(ids[r])} lies on the *TRANSFORM cylinder axis")
                rad /= np.linalg.norm(rad)
                F = np.stack([rad, np.cross(z, rad), z], axis=1)
            st.deck.node_frames[int(ids[r])] = F
