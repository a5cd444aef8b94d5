"""Mesh validation on read: duplicate nodes, bad cells, topology, sets.

:func:`validate` is applied by every reader. It

- rejects NaN/inf coordinates, out-of-range connectivity, empty regions or node sets, set
  indices out of range;
- merges nodes closer than a tolerance (default ``1e-6`` x the bounding-box diagonal), drops
  the merged-away copies (the lowest index of a group survives) and records how many in
  ``Mesh.info["merged_nodes"]``;
- rejects degenerate cells (repeated nodes, zero area, zero length), non-convex or twisted
  ("bow-tie") quads, duplicate cells, non-manifold edges (shared by more than two shells) and
  cells whose orientation is inverted against their neighbours (when not ``fix_orientation``);
- reports disconnected components (``info["components"]``, sizes largest first) and unused
  nodes (``info["unused_nodes"]``) without rejecting them.

Every error is a :class:`~meshes.errors.MeshError` naming the file, the source-file node or
cell ids and what is wrong.

>>> import numpy as np
>>> from meshes.mesh import Mesh
>>> m = Mesh(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0]], float),
...          {"tri3": [[0, 1, 2], [0, 2, 3]]}, source="demo.msh")
>>> validate(m)
Traceback (most recent call last):
...
meshes.errors.MeshError: demo.msh: cell 2 (tri3) is degenerate: it repeats node 3 after merging 1 duplicate node(s) (nodes 3 and 4 coincide)
"""

from __future__ import annotations

import numpy as np

from .errors import MeshError
from .mesh import CELL_KINDS, SHELL_KINDS, Mesh

__all__ = ["validate", "shell_edges"]

_MAX_LISTED = 10


def _ids(ids: np.ndarray) -> str:
    ids = [int(i) for i in np.asarray(ids).ravel()]
    head = ", ".join(str(i) for i in ids[:_MAX_LISTED])
    return head + (f", ... ({len(ids)} in all)" if len(ids) > _MAX_LISTED else "")


def _nonfinite(v: np.ndarray) -> str:
    """'NaN', 'infinite' or 'NaN or infinite', whichever ``v`` holds."""
    nan, inf = bool(np.isnan(v).any()), bool(np.isinf(v).any())
    return "NaN or infinite" if nan and inf else "NaN" if nan else "infinite"


def _plural(n: int, word: str) -> str:
    return f"{word}{'s' if n != 1 else ''}"


# the cell itself and the 13 neighbours "after" it (each adjacent pair of cells is visited once)
_NEIGHBOURS = np.array([(0, 0, 0)] + [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1)
                                      for c in (-1, 0, 1) if (a, b, c) > (0, 0, 0)], dtype=np.int64)


def _close_pairs(x: np.ndarray, tol: float) -> np.ndarray:
    """Index pairs ``i < j`` of the rows of ``x`` (n x 3) with ``|x_i - x_j| <= tol``, sorted.

    The same pairs as ``scipy.spatial.cKDTree(x).query_pairs(tol)`` (tested against it), without
    importing scipy.spatial (0.14 s, on every read). Nodes are hashed to cubic cells of side
    ``h`` slightly above ``tol`` (so that round-off in the cell index cannot separate two nodes
    within ``tol`` by more than one cell; at least span / 2**20, so that the cell key fits an
    int64); candidate pairs are those in the same or adjacent cells, kept if their distance is
    within ``tol``. When ``tol`` is below span / 2**20 the KD-tree answers instead.
    """
    n = len(x)
    lo = x.min(axis=0)
    span = float((x.max(axis=0) - lo).max())
    h = max(tol * (1.0 + 1e-6), span / 2.0 ** 20)
    if h > tol * (1.0 + 1e-6):
        # tol below span / 2**20: cells coarser than tol would make a dense cluster's
        # candidates grow as n^2 (a far node beside a fine mesh); the KD-tree has no such case
        from scipy.spatial import cKDTree

        pairs = cKDTree(x).query_pairs(tol, output_type="ndarray").reshape(-1, 2)
        return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].astype(np.intp)
    ic = np.floor((x - lo) / h).astype(np.int64) + 1  # >= 1: room for the -1 neighbours
    m = ic.max(axis=0) + 2
    stride = np.array([m[1] * m[2], m[2], 1], dtype=np.int64)
    key = ic @ stride
    order = np.argsort(key, kind="stable")
    ks = key[order]
    head = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1]])  # first sorted node of each cell
    cells = ks[head]
    cnt = np.diff(np.r_[head, n])
    ii, jj = [], []
    for off in _NEIGHBOURS:
        d = int(off @ stride)
        if d == 0:
            a = b = np.flatnonzero(cnt > 1)
        else:
            t = cells + d
            pos = np.searchsorted(cells, t)
            pos[pos == len(cells)] = 0
            a = np.flatnonzero(cells[pos] == t)
            b = pos[a]
        if not len(a):
            continue
        ca, cb = cnt[a], cnt[b]
        tot = ca * cb
        r = np.repeat(np.arange(len(a)), tot)  # every member of cell a with every one of b
        k = np.arange(int(tot.sum())) - np.repeat(np.cumsum(tot) - tot, tot)
        p = head[a][r] + k // cb[r]
        q = head[b][r] + k % cb[r]
        if d == 0:
            p, q = p[p < q], q[p < q]
        ii.append(order[p])
        jj.append(order[q])
    if not ii:
        return np.empty((0, 2), dtype=np.intp)
    i, j = np.concatenate(ii), np.concatenate(jj)
    dx = x[i] - x[j]
    near = dx[:, 0] * dx[:, 0] + dx[:, 1] * dx[:, 1] + dx[:, 2] * dx[:, 2] <= tol * tol
    pairs = np.stack([np.minimum(i[near], j[near]), np.maximum(i[near], j[near])], axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].astype(np.intp)


def validate(
    mesh: Mesh,
    *,
    merge_tolerance: float | None = None,
    fix_orientation: bool = False,
    allow_nonmanifold: bool = False,
    keep_orientation: bool = False,
) -> Mesh:
    """Check and clean ``mesh`` in place; return it.

    Parameters
    ----------
    mesh : Mesh
    merge_tolerance : float, optional
        Nodes closer than this (m) are merged; default 1e-6 x bounding-box diagonal. 0 turns
        merging off.
    fix_orientation : bool
        Re-orient shells consistently (per connected component, majority wins) instead of
        rejecting inverted cells. Sets ``info["reoriented_cells"]``.
    allow_nonmanifold : bool
        Accept edges shared by more than two shells (T-joints), reported in
        ``info["nonmanifold_edges"]``.
    keep_orientation : bool
        Accept shells whose normals disagree with their neighbours' as they are (decks: each
        element's own normal defines its top surface, as in CalculiX and Nastran); counted in
        ``info["inconsistent_orientation_cells"]`` (the minority of each connected sheet). Also
        accepts cells on the same nodes (decks stack elements: offset layers, stiffeners),
        counted in ``info["duplicate_cells"]``.

    Raises
    ------
    MeshError
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    src = mesh.source or "mesh"
    x = mesh.nodes
    n = len(x)
    if n == 0:
        raise MeshError(f"{src}: the mesh has no nodes")
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        raise MeshError(f"{src}: {_plural(int(bad.sum()), 'node')} {_ids(mesh.node_ids[bad])} "
                        f"{'have' if bad.sum() > 1 else 'has'} {_nonfinite(x[bad])} coordinates")
    if sum(len(c) for c in mesh.cells.values()) == 0:
        raise MeshError(f"{src}: the mesh has no cells")
    for kind, conn in mesh.cells.items():
        out = ((conn < 0) | (conn >= n)).any(axis=1)
        if out.any():
            raise MeshError(f"{src}: {kind} cells {_ids(mesh.cell_ids[kind][out])} reference "
                            f"nodes that do not exist")
        if len(mesh.cell_ids.get(kind, ())) != len(conn):
            raise MeshError(f"{src}: {kind}: {len(mesh.cell_ids.get(kind, ()))} cell ids for "
                            f"{len(conn)} cells")
    if mesh.node_ids is None or len(mesh.node_ids) != n:
        raise MeshError(f"{src}: node id array does not match the {n} nodes")
    _check_ids_across_kinds(mesh, src)
    _check_sets(mesh)

    # --- duplicate nodes ---------------------------------------------------------------------
    with np.errstate(over="ignore", invalid="ignore"):
        diag = float(np.linalg.norm(np.ptp(x, axis=0)))
    if not np.isfinite(diag) or diag > 1e100:
        big = int(np.abs(x).max(axis=1).argmax())
        raise MeshError(f"{src}: node {mesh.node_ids[big]} has absurdly large coordinates "
                        f"{x[big].tolist()}")
    tol = 1e-6 * diag if merge_tolerance is None else float(merge_tolerance)
    merged_note = ""
    if tol > 0 and n > 1:
        pairs = _close_pairs(x, tol)
        if len(pairs):
            g = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
            ncomp, lab = connected_components(g, directed=False)
            # representative = smallest index of each group
            rep = np.full(ncomp, n, dtype=np.int64)
            np.minimum.at(rep, lab, np.arange(n))
            target = rep[lab]
            keep = target == np.arange(n)
            n_merged = int((~keep).sum())
            first = pairs[0]
            merged_note = (f" after merging {n_merged} duplicate node(s) (nodes "
                           f"{mesh.node_ids[first[0]]} and {mesh.node_ids[first[1]]} coincide)")
            # drop the merged-away copies; renumber
            new = np.cumsum(keep) - 1
            target = new[target]
            for kind in mesh.cells:
                mesh.cells[kind] = target[mesh.cells[kind]]
            for name, idx in mesh.node_sets.items():
                mesh.node_sets[name] = np.unique(target[idx])
            mesh.nodes = mesh.nodes[keep]
            mesh.node_ids = mesh.node_ids[keep]
            x = mesh.nodes
            n = len(x)
            mesh.info["merged_nodes"] = n_merged
        else:
            mesh.info["merged_nodes"] = 0
    else:
        mesh.info["merged_nodes"] = 0

    # --- per-cell checks ---------------------------------------------------------------------
    scale = diag if diag > 0 else 1.0
    for kind, conn in mesh.cells.items():
        if len(conn) == 0 or kind == "vertex":
            continue
        ids = mesh.cell_ids[kind]
        s = np.sort(conn, axis=1)
        rep = (s[:, 1:] == s[:, :-1]).any(axis=1)
        if rep.any():
            i = int(np.flatnonzero(rep)[0])
            r = s[i][np.flatnonzero(s[i, 1:] == s[i, :-1])[0]]
            raise MeshError(f"{src}: {_plural(int(rep.sum()), 'cell')} {_ids(ids[rep])} ({kind}) "
                            f"{'are' if rep.sum() > 1 else 'is'} degenerate: "
                            f"{'cell ' + str(ids[i]) + ' ' if rep.sum() > 1 else 'it '}repeats node "
                            f"{mesh.node_ids[r]}{merged_note}")
        _, first, counts = np.unique(s, axis=0, return_index=True, return_counts=True)
        if (counts > 1).any():
            if keep_orientation:  # decks: elements on the same nodes add up, as in their codes
                mesh.info.setdefault("duplicate_cells", {})[kind] = int((counts - 1).sum())
            else:
                dup = np.flatnonzero((s == s[first[counts > 1][0]]).all(axis=1))
                raise MeshError(f"{src}: {kind} cells {_ids(ids[dup])} are duplicates (same nodes)")
        p = x[conn]
        if kind == "line2":
            length = np.linalg.norm(p[:, 1] - p[:, 0], axis=1)
            bad = length <= 1e-12 * scale
            if bad.any():
                raise MeshError(f"{src}: line2 cells {_ids(ids[bad])} are degenerate (zero length)")
            continue
        k = CELL_KINDS[kind]
        # corner normals n_i = (x_{i+1} - x_i) x (x_{i-1} - x_i)
        nxt = p[:, np.r_[1:k, 0]] - p
        prv = p[:, np.r_[k - 1, 0:k - 1]] - p
        cn = np.cross(nxt, prv)
        nsum = cn.sum(axis=1)
        area2 = np.linalg.norm(nsum, axis=1) / (2.0 if k == 3 else 1.0)  # ~ twice area (tri)
        h2 = (np.linalg.norm(nxt, axis=2) ** 2).max(axis=1)
        if k == 4:
            # convexity: every corner normal must point the same way as the largest one
            mag = np.linalg.norm(cn, axis=2)
            ref = cn[np.arange(len(cn)), mag.argmax(axis=1)]
            rmag2 = (ref * ref).sum(axis=1)
            dots = np.einsum("eij,ej->ei", cn, ref)
            bad = (rmag2 > 0) & (dots <= 1e-6 * rmag2[:, None]).any(axis=1)
            if bad.any():
                raise MeshError(f"{src}: quad4 {_plural(int(bad.sum()), 'cell')} {_ids(ids[bad])} "
                                f"{'are' if bad.sum() > 1 else 'is'} inverted or not convex (a corner "
                                f"angle is 180 degrees or more, or the cell is twisted)")
        bad = area2 <= 1e-10 * np.maximum(h2, 1e-300)
        if bad.any():
            raise MeshError(f"{src}: {_plural(int(bad.sum()), 'cell')} {_ids(ids[bad])} ({kind}) "
                            f"{'are' if bad.sum() > 1 else 'is'} degenerate (zero area)")
        if k == 4:
            # warp: distance of the 4th node from the plane of the other three, vs size
            n012 = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
            n012 /= np.linalg.norm(n012, axis=1, keepdims=True)
            warp = np.abs(np.einsum("ej,ej->e", p[:, 3] - p[:, 0], n012))
            bad = warp > 0.2 * np.sqrt(h2)
            if bad.any():
                raise MeshError(f"{src}: quad4 cells {_ids(ids[bad])} are strongly warped "
                                f"(out-of-plane corner offset above 20 % of the edge length)")

    _topology(mesh, fix_orientation=fix_orientation, allow_nonmanifold=allow_nonmanifold,
              keep_orientation=keep_orientation)

    # --- unused nodes ------------------------------------------------------------------------
    used = np.zeros(n, bool)
    for conn in mesh.cells.values():
        used[conn.ravel()] = True
    unused = ~used
    mesh.info["unused_nodes"] = int(unused.sum())
    if unused.any():
        mesh.info["unused_node_ids"] = [int(i) for i in mesh.node_ids[unused][:_MAX_LISTED]]
    return mesh


def _check_sets(mesh: Mesh) -> None:
    src = mesh.source or "mesh"
    for name, by_kind in mesh.regions.items():
        total = 0
        for kind, idx in by_kind.items():
            idx = np.asarray(idx, dtype=np.int64)
            by_kind[kind] = idx
            if kind not in mesh.cells:
                if len(idx):
                    raise MeshError(f"{src}: region {name!r} refers to {kind} cells, but there are none")
                continue
            if len(idx) and (idx.min() < 0 or idx.max() >= len(mesh.cells[kind])):
                raise MeshError(f"{src}: region {name!r} refers to {kind} cells that do not exist")
            total += len(idx)
        if total == 0:
            raise MeshError(f"{src}: region {name!r} is empty")
    for name, idx in mesh.node_sets.items():
        idx = np.asarray(idx, dtype=np.int64).ravel()
        mesh.node_sets[name] = idx
        if len(idx) == 0:
            raise MeshError(f"{src}: node set {name!r} is empty")
        if idx.min() < 0 or idx.max() >= mesh.n_nodes:
            raise MeshError(f"{src}: node set {name!r} refers to nodes that do not exist")


def shell_edges(mesh: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directed edges of every shell cell.

    Returns
    -------
    edges : (M, 2) int array
        (from, to) node indices in the cell's winding.
    cell : (M,) int array
        Index of the cell in :meth:`Mesh.shell_cells` numbering.
    key : (M,) int array
        An integer per undirected edge (equal for both windings).
    """
    conn, kind, _ = mesh.shell_cells()
    e, c = [], []
    for k in (3, 4):
        rows = np.flatnonzero(kind == k)
        if len(rows) == 0:
            continue
        cc = conn[rows, :k]
        e.append(np.stack([cc, np.roll(cc, -1, axis=1)], axis=2).reshape(-1, 2))
        c.append(np.repeat(rows, k))
    if not e:
        return np.zeros((0, 2), np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    edges = np.vstack(e)
    cell = np.concatenate(c)
    lo, hi = edges.min(axis=1), edges.max(axis=1)
    key = lo * np.int64(mesh.n_nodes) + hi
    return edges, cell, key


def _propagate_signs(gabs, n: int, pk_sorted: np.ndarray, sign_sorted: np.ndarray) -> np.ndarray:
    """Orientation (+-1) of every shell relative to the root of its connected sheet: one breadth-first
    tree over all sheets (a virtual root joined to each sheet's first cell), then the product of
    the edge signs along each cell's path to the root by pointer jumping (log2(depth) steps)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    if n == 0:
        return np.zeros(0)
    _, lab = connected_components(gabs, directed=False)
    roots = np.unique(lab, return_index=True)[1]
    ext = sp.bmat([[gabs, sp.csr_matrix((np.ones(len(roots)), (roots, np.zeros(len(roots), int))), shape=(n, 1))],
                   [None, sp.csr_matrix((1, 1))]], format="csr")
    _, pred = breadth_first_order(ext, n, directed=False, return_predecessors=True)
    pred = pred[:n].astype(np.int64)
    val = np.ones(n + 1)
    child = np.flatnonzero(pred != n)
    par = pred[child]
    k = np.minimum(par, child) * np.int64(n) + np.maximum(par, child)
    val[child] = sign_sorted[np.searchsorted(pk_sorted, k)]
    anc = np.concatenate([pred, [n]])
    while np.any(anc[:n] != n):
        val = val * val[anc]
        anc = anc[anc]
    return val[:n]


def _topology(mesh: Mesh, *, fix_orientation: bool, allow_nonmanifold: bool, keep_orientation: bool = False) -> None:
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    src = mesh.source or "mesh"
    conn, kind, ids = mesh.shell_cells()
    n_shell = len(conn)
    # components over all cells (shells, beams, points) via node sharing
    # cells sharing a node are connected: components of the node graph that joins each cell's
    # nodes in a chain (n_nodes-sized, cheaper than the cell-cell adjacency)
    n = mesh.n_nodes
    a_l, b_l, first_node = [], [], []
    for k, c in mesh.cells.items():
        if len(c) == 0:
            continue
        first_node.append(c[:, 0])
        if c.shape[1] > 1:
            a_l.append(c[:, :-1].ravel())
            b_l.append(c[:, 1:].ravel())
    a = np.concatenate(a_l) if a_l else np.zeros(0, np.int64)
    b = np.concatenate(b_l) if b_l else np.zeros(0, np.int64)
    graph = sp.coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)).tocsr()
    _, node_lab = connected_components(graph, directed=False)
    lab = node_lab[np.concatenate(first_node)]
    lab = np.unique(lab, return_inverse=True)[1]
    sizes = np.sort(np.bincount(lab))[::-1]
    mesh.info["components"] = [int(s) for s in sizes]
    if n_shell == 0:
        return
    edges, cell, key = shell_edges(mesh)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    uniq, start, count = np.unique(ks, return_index=True, return_counts=True)
    nm = count > 2
    if nm.any():
        j = int(np.flatnonzero(nm)[0])
        e_cells = cell[order[start[j]:start[j] + count[j]]]
        a, b = edges[order[start[j]]]
        msg = (f"{src}: {int(nm.sum())} non-manifold {_plural(int(nm.sum()), 'edge')}; e.g. the edge "
               f"between nodes {mesh.node_ids[a]} and {mesh.node_ids[b]} is shared by cells "
               f"{_ids(ids[e_cells])}")
        if not allow_nonmanifold:
            raise MeshError(msg + " (pass allow_nonmanifold=True to accept T-joints)")
        mesh.info["nonmanifold_edges"] = int(nm.sum())
    # orientation across manifold interior edges
    two = np.flatnonzero(count == 2)
    ia = order[start[two]]
    ib = order[start[two] + 1]
    ca, cb = cell[ia], cell[ib]
    same_dir = edges[ia, 0] == edges[ib, 0]  # same winding -> orientations disagree
    sign = np.where(same_dir, -1.0, 1.0)
    g = sp.coo_matrix((sign, (ca, cb)), shape=(n_shell, n_shell)).tocsr()
    g = g + g.T
    g.data = np.sign(g.data)
    g.eliminate_zeros()
    gabs = abs(g)
    pair_key = np.minimum(ca, cb) * np.int64(n_shell) + np.maximum(ca, cb)
    korder = np.argsort(pair_key)
    pk_sorted, sign_sorted = pair_key[korder], sign[korder]
    orient = _propagate_signs(gabs, n_shell, pk_sorted, sign_sorted)
    ok = orient[ca] * orient[cb] * sign > 0
    if keep_orientation:  # decks: every element keeps its own normal, as CalculiX and Nastran do
        mesh.info["inconsistent_orientation_edges"] = int((sign < 0).sum())
        if (sign < 0).any():
            _, slab = connected_components(abs(g), directed=False)
            votes = np.bincount(slab, weights=orient)
            flip = orient != np.where(votes[slab] >= 0, 1.0, -1.0)
            mesh.info["inconsistent_orientation_cells"] = int(flip.sum()) if ok.all() else int((~ok).sum())
        return
    if not ok.all():
        j = int(np.flatnonzero(~ok)[0])
        raise MeshError(f"{src}: the shell surface is not orientable (Moebius-like) near cells "
                        f"{ids[ca[j]]} and {ids[cb[j]]}")
    # majority per shell component
    _, slab = connected_components(abs(g), directed=False)
    votes = np.bincount(slab, weights=orient)
    flip = orient != np.where(votes[slab] >= 0, 1.0, -1.0)
    if flip.any():
        if not fix_orientation:
            raise MeshError(f"{src}: {_plural(int(flip.sum()), 'cell')} {_ids(ids[flip])} "
                            f"{'are' if flip.sum() > 1 else 'is'} inverted (opposite orientation to "
                            f"{'their' if flip.sum() > 1 else 'its'} neighbours; pass "
                            f"fix_orientation=True to re-orient)")
        off = 0
        for name in SHELL_KINDS:
            c = mesh.cells.get(name)
            if c is None or len(c) == 0:
                continue
            f = flip[off:off + len(c)]
            c[f] = c[f][:, ::-1]
            off += len(c)
        mesh.info["reoriented_cells"] = int(flip.sum())


def _check_ids_across_kinds(mesh: Mesh, src: str) -> None:
    """An element number names one element (docs/architecture.md, ``element_id``): the shell
    and beam kinds share no id. Within a kind an id may repeat - the facets of a split element
    (``meshes.split``) - and point cells (``vertex``, numbered by their node in Nastran decks)
    are not elements of the strain maps."""
    kinds = [k for k in ("tri3", "quad4", "line2") if len(mesh.cell_ids.get(k, ()))]
    for i, a in enumerate(kinds):
        for b in kinds[i + 1:]:
            both = np.intersect1d(mesh.cell_ids[a], mesh.cell_ids[b])
            if len(both):
                raise MeshError(f"{src}: element number {int(both[0])} is both a {a} and a {b} cell"
                                + (f" ({len(both)} such numbers)" if len(both) > 1 else "")
                                + "; element numbers must be unique")
