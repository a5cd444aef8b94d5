"""From the :class:`~.state.NastranState` of a read deck to a :class:`~meshes.mesh.Mesh` (deck
units): grids in the basic system, shell and line cells by property, node output frames; the
deck's sections, discrete items and constraints come from :mod:`.build_deck`."""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..ids import IdIndex
from ..mesh import Mesh
from .build_deck import deck_cards
from .control import Control
from ..split import split_elements
from .state import ElementRow, NastranState

__all__ = ["build_mesh", "Grids"]

_SUPPORTED = ("CQUAD4, CTRIA3 (and CQUADR/CTRIAR), CQUAD8, CTRIA6 (split), CBAR, CBEAM, CROD, CTUBE, CONROD, CELAS1/2, CBUSH, "
              "CONM1/2, RBE2, RBAR, RBE3")


class _LazyWhere:
    """``where[k]`` computed on demand (no string per grid)."""

    def __init__(self, fn) -> None:
        self.fn = fn

    def __getitem__(self, k) -> str:
        return self.fn(int(k))


class Shells:
    """The shell elements of one kind (card path and fast path), in deck order: ids, property ids,
    grids, ZOFFS (NaN: blank), TFLAG, corner thicknesses (NaN: blank)."""

    def __init__(self, st: NastranState, kind: str) -> None:
        rows, blocks = st.shells[kind], st.shell_blocks[kind]
        k = 3 if kind == "tri3" else 4
        n_b = sum(len(b["eid"]) for b in blocks)
        seq = np.concatenate([np.array([r.seq for r in rows], np.int64)] + [b["seq"] for b in blocks])
        order = np.argsort(seq, kind="stable")
        self.eid = np.concatenate([np.array([r.eid for r in rows], np.int64)] + [b["eid"] for b in blocks])[order]
        self.pid = np.concatenate([np.array([r.pid for r in rows], np.int64)] + [b["pid"] for b in blocks])[order]
        self.conn = np.concatenate([np.array([r.grids for r in rows], np.int64).reshape(-1, k)]
                                   + [b["conn"] for b in blocks])[order]
        zo = np.full(len(seq), np.nan)
        zo[:len(rows)] = [np.nan if r.zoffs is None else r.zoffs for r in rows]
        tf = np.zeros(len(seq), np.int64)
        tf[:len(rows)] = [r.tflag for r in rows]
        tc = np.full((len(seq), k), np.nan)
        if rows:
            tc[:len(rows)] = [[np.nan if x is None else x for x in r.corners] for r in rows]
        self.zoffs, self.tflag, self.corners = zo[order], tf[order], tc[order]
        self._src = np.concatenate([np.arange(len(rows)), -1 - np.arange(n_b)])[order]
        self._rows, self._blocks, self._name = rows, blocks, "CTRIA3" if k == 3 else "CQUAD4"

    def __len__(self) -> int:
        return len(self.eid)

    def where(self, i: int) -> str:
        g = int(self._src[i])
        if g >= 0:
            return self._rows[g].where
        j = -1 - g
        for b in self._blocks:
            if j < len(b["eid"]):
                return f"{b['file']}, line {int(b['lines'][j])}, {self._name}"
            j -= len(b["eid"])
        return self._name  # pragma: no cover


class Grids:
    """Grid ids, basic positions (n, 3) and output frames, with id lookups naming the card."""

    def __init__(self, st: NastranState) -> None:
        src = st.src
        if not st.grid_ids and not st.grid_blocks:
            raise MeshError(f"{src}: no GRID cards found (is this a Nastran bulk-data deck?)")
        parts = [(np.asarray(st.grid_ids, np.int64), np.asarray(st.grid_cp, np.int64),
                  np.asarray(st.grid_x, float).reshape(-1, 3), np.asarray(st.grid_cd, np.int64),
                  np.asarray(st.grid_seq, np.int64))]
        parts += [(b["ids"], b["cp"], b["x"], b["cd"], b["seq"]) for b in st.grid_blocks]
        seq = np.concatenate([p[4] for p in parts])
        order = np.argsort(seq, kind="stable")
        self._generic = np.concatenate([np.arange(len(st.grid_ids)),
                                        -1 - np.arange(sum(len(b["ids"]) for b in st.grid_blocks))])[order]
        self._blocks = st.grid_blocks
        self._generic_where = st.grid_where
        self.index = IdIndex(np.concatenate([p[0] for p in parts])[order])
        self.ids = self.index.ids
        dup = self.index.duplicates()
        if len(dup):
            k = int(dup[0])
            raise MeshError(f"{self.where_of(k)}: GRID {self.ids[k]} is defined twice")
        self.cp = np.concatenate([p[1] for p in parts])[order]
        self.raw = np.concatenate([p[2] for p in parts])[order]
        self.cd = np.concatenate([p[3] for p in parts])[order]
        ps = np.full(len(seq), "", dtype=object)
        ps[:len(st.grid_ps)] = st.grid_ps
        self.ps = ps[order]
        self.coords = st.coords
        self.where = _LazyWhere(self.where_of)
        self.xyz = np.full_like(self.raw, np.nan)
        self._done = self.cp == 0
        self.xyz[self._done] = self.raw[self._done]
        self._busy: set[int] = set()
        st.coords.grid_position = self.position
        for cp in np.unique(self.cp[~self._done]):
            sel = np.flatnonzero(self.cp == cp)
            self.xyz[sel] = st.coords.to_basic(int(cp), self.raw[sel], self.where[int(sel[0])])
            self._done[sel] = True
        self.frames: dict[int, np.ndarray] = {}
        for cd in np.unique(self.cd[self.cd != 0]):
            sel = np.flatnonzero(self.cd == cd)
            F = st.coords.frames(int(cd), self.xyz[sel], self.where[int(sel[0])])
            for k, f in zip(sel.tolist(), F):
                self.frames[int(self.ids[k])] = f

    def where_of(self, k: int) -> str:
        """``file, line n, GRID`` of row ``k``."""
        g = int(self._generic[k])
        if g >= 0:
            return self._generic_where[g]
        j = -1 - g
        for b in self._blocks:
            if j < len(b["ids"]):
                return f"{b['file']}, line {int(b['lines'][j])}, GRID"
            j -= len(b["ids"])
        return "GRID"  # pragma: no cover

    def position(self, gid: int, where: str) -> np.ndarray:
        """Basic position of grid ``gid`` (resolving its CP on demand, for CORD1 systems)."""
        k = int(self.index.find(np.array([gid]))[0])
        if k < 0:
            raise MeshError(f"{where}: grid {gid} is not defined")
        if not self._done[k]:
            if k in self._busy:
                raise MeshError(f"{self.where[k]}: the position of grid {gid} depends on itself (CORD1)")
            self._busy.add(k)
            try:
                self.xyz[k] = self.coords.to_basic(int(self.cp[k]), self.raw[k], self.where[k])[0]
            finally:
                self._busy.discard(k)
            self._done[k] = True
        return self.xyz[k]

    def rows(self, ids, where: str, what: str = "grid") -> np.ndarray:
        """Rows of grid ids (any shape); an undefined one is an error at ``where``."""
        a = np.asarray(ids, dtype=np.int64)
        r = self.index.find(a)
        if (r < 0).any():
            bad = int(a[r < 0].ravel()[0])
            raise MeshError(f"{where}: {what} {bad} is not defined")
        return r

    def frame(self, gid: int) -> np.ndarray:
        """Output (CD) frame of grid ``gid`` (identity for the basic system)."""
        return self.frames.get(int(gid), np.eye(3))


def _split_quadratic(st: NastranState, grids: Grids) -> Grids:
    """CQUAD8/CTRIA6 -> four flat CQUAD4/CTRIA3 facets each under the parent's id, property and
    ZOFFS (``meshes.split``); a CQUAD8's centre becomes a new grid (basic frame, id above the
    deck's). Returns the grids including the centres."""
    next_id = int(grids.ids.max()) + 1
    for split, name in (("tri6", "CTRIA6"), ("quad8", "CQUAD8")):
        rows = st.quadratic[split]
        if not rows:
            continue
        conn = np.array([r.grids for r in rows], dtype=np.int64)
        rr = grids.index.find(conn)
        if (rr < 0).any():
            e = int(np.flatnonzero((rr < 0).any(axis=1))[0])
            g = int(conn[e][rr[e] < 0][0])
            raise MeshError(f"{rows[e].where}: element {rows[e].eid} refers to grid {g}, which is not defined")
        kind, facets, parent, new_ids, new_xyz = split_elements(split, conn, lambda ids: grids.xyz[grids.index.find(ids)],
                                                                next_id)
        next_id += len(new_ids)
        for gid, x, p in zip(new_ids.tolist(), new_xyz, parent[::4].tolist()):
            st.grid_ids.append(gid)
            st.grid_cp.append(0)
            st.grid_x.append(tuple(x))
            st.grid_cd.append(0)
            st.grid_ps.append("")
            st.grid_where.append(f"{rows[p].where} (centre grid {gid} of CQUAD8 {rows[p].eid})")
            st.grid_seq.append(rows[p].seq)
        k = facets.shape[1]
        st.shells[kind] += [ElementRow(rows[p].eid, rows[p].pid, f.tolist(), rows[p].zoffs, 0, [None] * k, rows[p].where,
                                       rows[p].seq) for f, p in zip(facets, parent.tolist())]
        st.notes.append(f"{len(rows)} {name} element(s) split into four linear facets each through their mid-side "
                        "grids" + (" (and a centre grid)" if split == "quad8" else "")
                        + "; strains are reported per original element")
    return Grids(st)


def build_mesh(st: NastranState, control: Control, has_case_control: bool) -> Mesh:
    """The mesh (deck units) of a fully read deck, ``mesh.deck`` its cards.

    Raises
    ------
    MeshError
        Element families that are not supported (counted), no grids or elements, ids defined
        twice, references to undefined grids, properties, materials or sets.
    """
    src = st.src
    if st.refused:
        parts = [f"{name} x{n} ({first})" for name, (n, first) in sorted(st.refused.items())]
        total = sum(n for n, _ in st.refused.values())
        raise MeshError(f"{src}: {total} element(s) that flexgage does not solve: {'; '.join(parts)}; "
                        f"supported: {_SUPPORTED}")
    grids = Grids(st)
    if st.quadratic["quad8"] or st.quadratic["tri6"]:
        grids = _split_quadratic(st, grids)
    cells: dict[str, np.ndarray] = {}
    cell_ids: dict[str, np.ndarray] = {}
    regions: dict[str, dict[str, np.ndarray]] = {}
    shell_rows: dict[str, list] = {}
    ids_all = [np.fromiter(st.element_ids, dtype=np.int64, count=len(st.element_ids))]
    for kind in ("tri3", "quad4"):
        sh = Shells(st, kind)
        if not len(sh):
            continue
        rr = grids.index.find(sh.conn)
        if (rr < 0).any():
            e = int(np.flatnonzero((rr < 0).any(axis=1))[0])
            g = int(sh.conn[e][rr[e] < 0][0])
            raise MeshError(f"{sh.where(e)}: element {sh.eid[e]} refers to grid {g}, which is not defined")
        cells[kind] = rr
        cell_ids[kind] = sh.eid
        fast_ids = np.concatenate([b["eid"] for b in st.shell_blocks[kind]]) if st.shell_blocks[kind] else None
        if fast_ids is not None:
            ids_all.append(fast_ids)
        order = np.argsort(sh.pid, kind="stable")
        bounds = np.flatnonzero(np.diff(sh.pid[order])) + 1
        for sel in np.split(order, bounds):
            pid = int(sh.pid[sel[0]])
            regions.setdefault(f"PSHELL_{pid}", {})[kind] = sel
            shell_rows.setdefault(f"PSHELL_{pid}", []).append((sh, sel))
    allid = IdIndex(np.concatenate(ids_all))
    if len(allid.duplicates()):
        eid = int(allid.ids[allid.duplicates()[0]])
        raise MeshError(f"{src}: element id {eid} is used twice")
    line_regions: dict[str, list[int]] = {}
    if st.lines:
        conn = np.array([r.grids for r in st.lines], dtype=np.int64)
        rr = grids.index.find(conn)
        if (rr < 0).any():
            e = int(np.flatnonzero((rr < 0).any(axis=1))[0])
            g = int(conn[e][rr[e] < 0][0])
            raise MeshError(f"{st.lines[e].where}: element {st.lines[e].eid} refers to grid {g}, which is "
                            "not defined")
        cells["line2"] = rr
        cell_ids["line2"] = np.array([r.eid for r in st.lines], dtype=np.int64)
        for k, r in enumerate(st.lines):
            if r.pid not in st.properties:
                raise MeshError(f"{r.where}: element {r.eid} refers to property {r.pid}, which is not defined")
            card = st.properties[r.pid][0]
            name = f"CONROD_{r.eid}" if card == "CONROD" else f"{card}_{r.pid}"
            line_regions.setdefault(name, []).append(k)
        for name, rows_ in line_regions.items():
            regions[name] = {"line2": np.asarray(rows_, dtype=np.int64)}
    discrete = st.conm2 or st.conm1 or st.celas or st.cbush or st.rigid or st.rbe3
    if not cells and not discrete:
        raise MeshError(f"{src}: no elements found (supported: {_SUPPORTED})")
    if not cells:  # a spring-mass deck: its grids as vertex cells
        used = [v["grid"] for v, _ in st.conm2 + st.conm1] + [g for v, _ in st.celas for g, _ in v["ends"]]
        used += [g for v, _ in st.cbush for g in (v["ga"], v["gb"]) if g is not None]
        used += [g for v, _ in st.rigid for g in (v["master"], *v["slaves"])]
        used += [g for v, _ in st.rbe3 for g in [v["ref"]] + [x for grp in v["groups"] for x in grp[2]]]
        cells["vertex"] = grids.rows(np.unique(used), src).reshape(-1, 1)
        cell_ids["vertex"] = grids.ids[cells["vertex"][:, 0]]
    mid3 = any(card == "PSHELL" and p["mid3"] for card, p, _ in st.properties.values())
    deck, node_sets, notes = deck_cards(st, control, has_case_control, grids, shell_rows, line_regions,
                                        shell_area=_shell_area(grids.xyz, cells) if mid3 else 0.0)
    info: dict = {"notes": notes} if notes else {}
    return Mesh(nodes=grids.xyz, cells=cells, regions=regions, node_sets=node_sets, node_ids=grids.ids,
                cell_ids=cell_ids, source=src, deck=deck, info=info)


def _shell_area(xyz: np.ndarray, cells: dict[str, np.ndarray]) -> float:
    """Total area of the shell cells (deck units squared; quads from their diagonals)."""
    with np.errstate(over="ignore", invalid="ignore"):  # absurd coordinates: validate names them
        return _area(xyz, cells)


def _area(xyz: np.ndarray, cells: dict[str, np.ndarray]) -> float:
    a = 0.0
    if "tri3" in cells:
        x = xyz[cells["tri3"]]
        a += 0.5 * float(np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1).sum())
    if "quad4" in cells:
        x = xyz[cells["quad4"]]
        a += 0.5 * float(np.linalg.norm(np.cross(x[:, 2] - x[:, 0], x[:, 3] - x[:, 1]), axis=1).sum())
    return a
