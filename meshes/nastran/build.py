"""From the :class:`~.state.NastranState` of a read deck to a :class:`~meshes.mesh.Mesh`."""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..ids import IdIndex
from ..mesh import BoundaryCard, DeckCards, Mesh, ShellSectionCard
from .state import NastranState

__all__ = ["build_mesh"]


def build_mesh(st: NastranState) -> Mesh:
    """The mesh (deck units) of a fully read deck.

    Raises
    ------
    MeshError
        No grids or elements, ids defined twice, references to undefined grids, properties or
        materials, bad SPC components.
    """
    src = st.src
    if not st.grid_ids:
        raise MeshError(f"{src}: no GRID cards found (is this a Nastran bulk-data deck?)")
    grids = IdIndex(np.asarray(st.grid_ids, dtype=np.int64))
    dup = grids.duplicates()
    if len(dup):
        ids = np.unique(grids.ids[dup])
        raise MeshError(f"{src}: GRID ids {', '.join(map(str, ids[:10]))} are defined twice")

    def lookup(g: list[list[int]], eids: list[int], kind: str) -> np.ndarray:
        a = np.asarray(g, dtype=np.int64)
        rows = grids.find(a)
        bad = rows < 0
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise MeshError(f"{src}: {kind} element {eids[r]} refers to grid {a[r, c]}, which is not defined")
        return rows

    cells: dict[str, np.ndarray] = {}
    cell_ids: dict[str, np.ndarray] = {}
    regions: dict[str, dict[str, np.ndarray]] = {}
    all_eids: list[int] = []
    for kind, rows in st.elements.items():
        if not rows:
            continue
        eids = [r[0] for r in rows]
        pids = np.array([r[1] for r in rows])
        cells[kind] = lookup([r[2] for r in rows], eids, kind)
        cell_ids[kind] = np.asarray(eids, dtype=np.int64)
        all_eids += eids
        for pid in np.unique(pids):
            pname = "PSHELL" if kind != "line2" else st.line_property.get(int(pid), "PBAR")
            regions.setdefault(f"{pname}_{pid}", {})[kind] = np.flatnonzero(pids == pid)
    if not cells:
        raise MeshError(f"{src}: no CTRIA3/CQUAD4/CBAR elements found")
    ae = np.sort(np.asarray(all_eids))
    if (ae[1:] == ae[:-1]).any():
        raise MeshError(f"{src}: element id {int(ae[1:][ae[1:] == ae[:-1]][0])} is used twice")

    deck = DeckCards()
    deck.materials = {m.name: m for m in st.mat1.values()}
    used_pids = {int(n.split("_")[1]) for n in regions if n.startswith("PSHELL_")}
    for pid in sorted(used_pids):
        if pid not in st.pshell:
            raise MeshError(f"{src}: shell elements refer to property {pid}, but there is no PSHELL {pid}")
        mid, t = st.pshell[pid]
        if mid not in st.mat1:
            raise MeshError(f"{src}: PSHELL {pid} refers to material {mid}, but there is no MAT1 {mid}")
        deck.shell_sections.append(ShellSectionCard(f"PSHELL_{pid}", f"MAT1_{mid}", float(t)))
    node_sets: dict[str, np.ndarray] = {}
    for sid, comp, nodes in st.spcs:
        if not comp or not comp.isdigit() or not set(comp) <= set("123456"):
            raise MeshError(f"{src}: SPC set {sid}: component {comp!r} is not a combination of 1-6")
        name = f"SPC_{sid}_{comp}"
        idx = lookup([[n] for n in nodes], [sid] * len(nodes), "SPC").ravel()
        node_sets[name] = np.unique(np.concatenate([node_sets.get(name, np.zeros(0, np.int64)), idx]))
    for name in node_sets:
        comp = sorted(set(name.split("_")[2]))
        run = [int(comp[0])]  # contiguous runs of components -> BoundaryCard(first, last)
        for c in map(int, comp[1:]):
            if c == run[-1] + 1:
                run.append(c)
            else:
                deck.boundaries.append(BoundaryCard(name, run[0], run[-1]))
                run = [c]
        deck.boundaries.append(BoundaryCard(name, run[0], run[-1]))
    if st.eigrl is not None:
        deck.frequency = st.eigrl[0]
        if st.eigrl[1] is not None or st.eigrl[2] is not None:
            deck.frequency_band = (st.eigrl[1], st.eigrl[2])
    info = {}
    if st.ignored:
        info["ignored_cards"] = dict(sorted(st.ignored.items()))
    return Mesh(nodes=np.asarray(st.xyz, dtype=float).reshape(-1, 3), cells=cells, regions=regions,
                node_sets=node_sets, node_ids=grids.ids, cell_ids=cell_ids, source=src, deck=deck,
                info=info)
