"""From the :class:`~.state.DeckState` of a read deck to a :class:`~meshes.mesh.Mesh`: ids to
rows (vectorized), sets to regions and node sets, names checked and made canonical."""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..ids import IdIndex
from ..mesh import Mesh
from .discrete import NORMAL_TOL_DEG, check_normals, resolve_discrete
from .state import CELL_NODES, DeckState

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
    elements = _element_index(st)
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
    if nsets.get("NALL") is None:  # CalculiX's automatic sets
        nsets.add("NALL", nid.tolist())
    if elsets.get("EALL") is None and len(elements.ids):
        elsets.add("EALL", elements.ids.tolist())
    node_sets = {}
    for key, name in nsets.names.items():
        ids = _unique_in_order(nsets.ids[key])
        rows = nodes.find(ids)
        if (rows < 0).any():
            raise MeshError(f"{src}: node set {name!r} refers to undefined node {int(ids[rows < 0][0])}")
        node_sets[name] = rows
    regions = _regions(st, elements)
    _canonical_names(st, nodes)
    info = {"units": st.units}
    if st.notes:
        info["notes"] = st.notes
    return Mesh(nodes=coords * st.length, cells=cells, regions=regions, node_sets=node_sets,
                node_ids=nid, cell_ids=cell_ids, source=src, deck=deck, info=info)


class _Elements:
    """Shell and beam elements over all ``*ELEMENT`` cards: deck id -> (kind, row of kind)."""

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

    def element_of(self, eid: int):
        """(kind, deck node ids) of element ``eid`` or None."""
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


def _element_index(st: DeckState) -> _Elements:
    """All shell/beam elements; an id used twice (also by a discrete element) is an error
    at the line of its second definition."""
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
    return el


def _regions(st: DeckState, elements: _Elements) -> dict[str, dict[str, np.ndarray]]:
    """Element sets -> regions (sets of discrete elements only are no regions)."""
    regions: dict[str, dict[str, np.ndarray]] = {}
    disc = np.fromiter(st.discrete, dtype=np.int64, count=len(st.discrete))
    for key, name in st.elsets.names.items():
        listed = st.elsets.ids[key]
        members = _unique_in_order(listed)
        members = members[~np.isin(members, disc)]
        if not members.size and listed:
            continue
        k = elements.index.find(members)
        if (k < 0).any():
            raise MeshError(f"{st.src}: element set {name!r} refers to undefined element "
                            f"{int(members[k < 0][0])}")
        per: dict[str, np.ndarray] = {}
        kind, row = elements.kind[k], elements.row[k]
        for code in dict.fromkeys(kind.tolist()):
            per[elements.kinds[code]] = row[kind == code]
        regions[name] = per
    return regions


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
