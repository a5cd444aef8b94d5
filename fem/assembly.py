"""Vectorized global assembly of a :class:`fem.Model` into reduced sparse K and M.

Pipeline (all element work batched over elements with numpy, one block-sparse build):

1. validate the model (:func:`shell_properties`, beams, discrete items, supports, rigid
   bodies) - every problem raises :class:`FemError` naming the region / element id / node;
2. element matrices: shells (:func:`fem.shell.shell_matrices`), beams
   (:func:`fem.beam.beam_matrices`), point masses and springs (:mod:`fem.discrete`), all on
   the full numbering ``6 * node + dof`` (ux uy uz rx ry rz);
3. reduction ``u_full = T q``: rigid bodies by master-slave elimination
   (u_s = u_m + theta_m x (x_s - x_m), theta_s = theta_m), supported DOFs removed, and DOFs
   that no stiffness touches removed (unused nodes, the rotations of nodes carried only by
   translational springs, ...; counted in ``System.info``) so that K has no structurally
   zero row. K_r = T^T K T, M_r = T^T M T.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from .beam import beam_matrices, offset_transform, principal_orientation
from .blocks import ShellBlocks, block_csr, element_blocks, triplet_blocks
from .constraints import reduction_map
from .discrete import dof_spring_triplets, mass_matrix_triplets, point_mass_triplets, spring_triplets
from .errors import FemError
from .model import Model, Support
from .shell import shell_matrices

__all__ = ["System", "assemble", "shell_properties", "ShellTable", "support_nodes"]


@dataclass
class ShellTable:
    """Validated per-element shell data in :meth:`Mesh.shell_cells` order (E elements)."""

    conn: np.ndarray  # (E, 4) node indices, -1 pads triangles
    kind: np.ndarray  # (E,) 3 or 4
    ids: np.ndarray  # (E,) source element numbers
    region: np.ndarray  # (E,) str, the region whose section covers the element
    t: np.ndarray  # (E,) thickness, m
    E: np.ndarray  # (E,) Pa
    nu: np.ndarray  # (E,)
    rho: np.ndarray  # (E,) kg/m^3
    offset: np.ndarray  # (E,) mid-surface offset along the normal, m
    bending_ratio: np.ndarray  # (E,) factor on the bending rigidity
    nsm: np.ndarray  # (E,) non-structural mass, kg/m^2


def _check_material(mat, where: str) -> None:
    if mat is None:
        raise FemError(f"{where}: missing material")
    for name in ("E", "nu", "rho"):
        if not hasattr(mat, name):
            raise FemError(f"{where}: material {getattr(mat, 'name', mat)!r} has no {name}")
    label = f"{where}: material {getattr(mat, 'name', '?')!r}"
    if not (np.isfinite(mat.E) and mat.E > 0):
        raise FemError(f"{label}: Young's modulus E must be > 0, got {mat.E}")
    if not (np.isfinite(mat.nu) and -1.0 < mat.nu < 0.5):
        raise FemError(f"{label}: Poisson ratio nu must be in (-1, 0.5), got {mat.nu}")
    if not (np.isfinite(mat.rho) and mat.rho >= 0):
        raise FemError(f"{label}: density rho must be >= 0, got {mat.rho}")


def shell_properties(model: Model) -> ShellTable:
    """Validate the shell part of ``model`` and return per-element section data.

    Raises
    ------
    FemError
        A section on a region that does not exist or holds no shell cells, non-positive
        thickness, missing/invalid material, shell cells covered by no section or by two,
        node indices out of range, degenerate (zero-area) facets.
    """
    mesh = model.mesh
    conn, kind, ids = mesh.shell_cells()
    ne = len(conn)
    src = mesh.source or "mesh"
    region = np.full(ne, "", dtype=object)
    t = np.full(ne, np.nan)
    Em, nu, rho = np.full(ne, np.nan), np.full(ne, np.nan), np.full(ne, np.nan)
    off, ratio, nsm = np.zeros(ne), np.ones(ne), np.zeros(ne)
    count = np.zeros(ne, np.int64)
    for name, sec in model.shell_sections.items():
        where = f"{src}: shell section of region {name!r}"
        if name not in mesh.regions:
            raise FemError(f"{where}: no such region; regions are {sorted(mesh.regions)}")
        idx = mesh.shell_region_index(name)
        if idx.size == 0:
            raise FemError(f"{where}: the region has no tri3/quad4 cells")
        thick = getattr(sec, "thickness", None)
        if thick is None or np.ndim(thick) not in (0, 1) or (np.ndim(thick) == 1 and len(thick) != idx.size):
            raise FemError(f"{where}: thickness must be a number or one per shell cell of the region")
        if not np.all(np.isfinite(thick)) or np.any(np.asarray(thick) <= 0):
            raise FemError(f"{where}: thickness must be > 0, got {thick if np.ndim(thick) == 0 else np.min(thick)}")
        _check_material(getattr(sec, "material", None), where)
        count[idx] += 1
        region[idx] = name
        t[idx] = thick
        Em[idx], nu[idx], rho[idx] = sec.material.E, sec.material.nu, sec.material.rho
        for arr, key, default in ((off, "offset", 0.0), (ratio, "bending_ratio", 1.0), (nsm, "nsm", 0.0)):
            v = np.asarray(getattr(sec, key, default), float)
            if v.ndim not in (0, 1) or (v.ndim == 1 and v.size != idx.size) or not np.all(np.isfinite(v)):
                raise FemError(f"{where}: {key} must be a finite number or one per shell cell of the region")
            if key != "offset" and np.any(v < 0):
                raise FemError(f"{where}: {key} must be >= 0")
            arr[idx] = v
    if ne:
        missing = np.flatnonzero(count == 0)
        if missing.size:
            raise FemError(
                f"{src}: {missing.size} shell cell(s) have no shell section, e.g. element "
                f"{ids[missing[:5]].tolist()}; assign a ShellSection to a region containing them"
            )
        double = np.flatnonzero(count > 1)
        if double.size:
            raise FemError(
                f"{src}: {double.size} shell cell(s) are covered by more than one shell section, "
                f"e.g. element {ids[double[:5]].tolist()}"
            )
        used = conn[conn >= 0]
        if used.size and (used.max() >= mesh.n_nodes):
            bad = np.flatnonzero((conn >= mesh.n_nodes).any(axis=1))
            raise FemError(f"{src}: shell element {ids[bad[:5]].tolist()} references missing nodes")
        bad_nodes = np.unique(used[~np.all(np.isfinite(mesh.nodes[used]), axis=1)])
        if bad_nodes.size:
            raise FemError(
                f"{src}: node {mesh.node_ids[bad_nodes[:5]].tolist()} of a shell element has "
                "NaN/inf coordinates"
            )
        area = _facet_areas(mesh.nodes, conn, kind)
        scale = np.max(np.ptp(mesh.nodes, axis=0)) if mesh.n_nodes else 1.0
        bad = np.flatnonzero(~(area > 1e-12 * scale**2))
        if bad.size:
            raise FemError(f"{src}: degenerate (zero-area) shell element {ids[bad[:5]].tolist()}")
    return ShellTable(conn, kind, ids, region.astype(str), t, Em, nu, rho, off, ratio, nsm)


def _facet_areas(nodes, conn, kind):
    X = nodes[np.maximum(conn, 0)]
    a = np.empty(len(conn))
    tri = kind == 3
    a[tri] = 0.5 * np.linalg.norm(np.cross(X[tri, 1] - X[tri, 0], X[tri, 2] - X[tri, 0]), axis=1)
    q = ~tri
    a[q] = 0.5 * np.linalg.norm(np.cross(X[q, 2] - X[q, 0], X[q, 3] - X[q, 1]), axis=1)
    return a


def _inconsistent_edges(conn: np.ndarray, kind: np.ndarray, N: int) -> int:
    """Number of edges shared by two shells traversed in the same direction by both.

    With consistent winding every interior edge is traversed once each way; a same-direction
    pair means the two normals (top sides) disagree across that edge.
    """
    if len(conn) == 0:
        return 0
    a, b = [], []
    for k in range(4):
        nxt = np.where(kind == 3, conn[:, (k + 1) % 3], conn[:, (k + 1) % 4])
        ok = (kind == 4) | (k < 3)
        a.append(conn[ok, k])
        b.append(nxt[ok])
    a, b = np.concatenate(a), np.concatenate(b)
    code = np.minimum(a, b) * N + np.maximum(a, b)
    _, inv, cnt = np.unique(code, return_inverse=True, return_counts=True)
    fwd = np.bincount(inv.ravel(), weights=(a < b).astype(float))
    return int(np.sum((cnt == 2) & (fwd != 1)))


def support_nodes(model: Model, k: int, sup: Support) -> np.ndarray:
    """Node indices of support ``k`` (an index array or the name of a mesh node set)."""
    mesh = model.mesh
    nodes = sup.nodes
    if isinstance(nodes, str):
        if nodes not in mesh.node_sets:
            raise FemError(
                f"support #{k}: no node set {nodes!r} in {mesh.source or 'mesh'}; "
                f"node sets are {sorted(mesh.node_sets)}"
            )
        nodes = mesh.node_sets[nodes]
    nodes = np.asarray(nodes).reshape(-1)
    if nodes.size == 0:
        raise FemError(f"support #{k}: empty node set")
    if not np.issubdtype(nodes.dtype, np.integer):
        raise FemError(f"support #{k}: node indices must be integers, got dtype {nodes.dtype}")
    bad = (nodes < 0) | (nodes >= mesh.n_nodes)
    if np.any(bad):
        raise FemError(
            f"support #{k}: node {nodes[bad][:5].tolist()} does not exist "
            f"(model has {mesh.n_nodes} nodes)"
        )
    dofs = np.asarray(sup.dofs, dtype=np.int64).reshape(-1)
    if dofs.size == 0 or np.any((dofs < 0) | (dofs > 5)):
        raise FemError(f"support #{k}: dofs must be a non-empty subset of 0..5, got {sup.dofs!r}")
    return nodes.astype(np.int64)


@dataclass
class System:
    """Reduced linear system of a model.

    Attributes
    ----------
    K, M : (n, n) scipy.sparse CSR, symmetric; N/m (N m/rad ...) and kg (kg m^2 ...).
    T : (6 N, n) scipy.sparse CSR with u_full = T q (DOF 6 node + d, d = ux uy uz rx ry rz).
    n_nodes : int
    info : dict
        ``n_full`` (6 N), ``n_free``, ``n_supported``, ``n_slave``, ``n_untouched`` (DOFs
        without any stiffness that were eliminated), ``n_shell``, ``n_beam``, ``mass``
        (total translational mass, kg) and, with quads, ``max_quad_warp`` (largest corner
        offset from the facet's mean plane / sqrt(area); the flat-facet approximation wants
        it well below 0.1) with ``max_quad_warp_element`` (its element id);
        ``n_inconsistent_edges``: edges shared by two shells of opposite winding (their top
        surfaces disagree; should be 0).
    full : (K, M) of (6 N, 6 N) CSR, or None
        The unreduced matrices, kept by ``assemble(model, keep_full=True)`` for a later use
        (the VCM gain of :class:`fem.modal_analysis.ModalAnalysis`) instead of assembling
        the model a second time.
    """

    K: sp.csr_matrix
    M: sp.csr_matrix
    T: sp.csr_matrix
    n_nodes: int
    info: dict[str, Any] = field(default_factory=dict)
    full: tuple[sp.csr_matrix, sp.csr_matrix] | None = field(default=None, repr=False)

    @property
    def n_free(self) -> int:
        return self.K.shape[0]

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Nodal displacements (N, 6) [or (N, 6, m)] from reduced ``q`` (n,) [or (n, m)]."""
        q = np.asarray(q)
        if q.shape[0] != self.n_free:
            raise FemError(f"expand: q has {q.shape[0]} rows, the system has {self.n_free} DOFs")
        u = self.T @ q
        return u.reshape((self.n_nodes, 6) + q.shape[1:])

    def reduce_load(self, F_full: np.ndarray) -> np.ndarray:
        """T^T F for full nodal loads (6N,), (N, 6), (6N, m) or (N, 6, m) -> (n,) or (n, m)."""
        F = np.asarray(F_full, dtype=float)
        n6 = 6 * self.n_nodes
        if F.ndim >= 2 and F.shape[:2] == (self.n_nodes, 6):
            F = F.reshape((n6,) + F.shape[2:])
        if F.shape[0] != n6:
            raise FemError(f"reduce_load: load has shape {np.shape(F_full)}, expected ({n6},) or ({self.n_nodes}, 6)")
        return self.T.T @ F


#: elements per batch in the element-matrix computation: bounds the temporaries (reused from
#: the heap instead of fresh pages: 4096 spent 0.4-0.8 s of kernel time in page faults on the
#: 99k-DOF channel) and keeps the batched small matrix products cache-friendly.  First
#: assembly of the 99k channel in a fresh process (boosted, load 5, four interleaved triples):
#: 2048 0.92-1.13 s wall, 1024 0.71-1.03, 512 0.81-1.18
CHUNK = 1024


def full_matrices(model: Model) -> tuple[sp.csr_matrix, sp.csr_matrix, dict[str, Any]]:
    """Unreduced K and M (6N, 6N) CSR and assembly info (validates the model)."""
    mesh = model.mesh
    N = mesh.n_nodes
    n6 = 6 * N
    parts = []
    info: dict[str, Any] = {"n_full": n6, "mass_matrix": model.mass}
    if model.mass not in ("consistent", "lumped"):
        raise FemError(f"model.mass must be 'consistent' or 'lumped', got {model.mass!r}")
    lumped = model.mass == "lumped"
    tab = shell_properties(model)
    info["n_shell"] = int(len(tab.conn))
    shells = ShellBlocks(tab.conn, tab.kind, N)
    jobs = shells.chunks(CHUNK)

    def chunk(job):  # one chunk's summed blocks and worst quad warp (numpy: releases the GIL)
        nn, cs, blk = job
        conn = tab.conn[cs, :nn]
        Xe = mesh.nodes[conn]
        Ke, Me, Re = shell_matrices(Xe, tab.t[cs], tab.E[cs], tab.nu[cs], tab.rho[cs],
                                    nsm=tab.nsm[cs], bending_ratio=tab.bending_ratio[cs], lumped=lumped)
        zo = tab.offset[cs]
        if np.any(zo != 0):  # the mid-surface at node + offset e3, on rigid arms
            T = offset_transform(np.broadcast_to((zo[:, None] * Re[:, 2])[:, None, :], (len(cs), nn, 3)))
            Ke = np.einsum("eji,ejk,ekl->eil", T, Ke, T, optimize=True)
            Me = np.einsum("eji,ejk,ekl->eil", T, Me, T, optimize=True)
        blocks = shells.reduce(blk, 0.5 * (Ke + Ke.transpose(0, 2, 1)), 0.5 * (Me + Me.transpose(0, 2, 1)))
        if nn == 3:
            return blocks, None
        # flat-facet approximation: the worst out-of-plane corner offset
        off = np.abs(np.einsum("enc,ec->en", Xe - Xe.mean(axis=1)[:, None], Re[:, 2]))
        warp = off.max(axis=1) / np.sqrt(_facet_areas(mesh.nodes, tab.conn[cs], tab.kind[cs]))
        k = int(np.argmax(warp))
        return blocks, (float(warp[k]), int(tab.ids[cs][k]))

    # chunks on two threads (the second core); their sums added in chunk order: deterministic
    with ThreadPoolExecutor(max_workers=min(2, max(len(jobs), 1))) as pool:
        for blocks, warp in pool.map(chunk, jobs):
            shells.add(blocks)
            if warp is not None and warp[0] >= info.get("max_quad_warp", -1.0):
                info["max_quad_warp"], info["max_quad_warp_element"] = warp

    info["n_inconsistent_edges"] = _inconsistent_edges(tab.conn, tab.kind, N)

    nb = 0
    lines = mesh.cells.get("line2", np.zeros((0, 2), np.int64))
    for name, sec in model.beam_sections.items():
        where = f"{mesh.source or 'mesh'}: beam section of region {name!r}"
        if name not in mesh.regions:
            raise FemError(f"{where}: no such region; regions are {sorted(mesh.regions)}")
        idx = np.asarray(mesh.regions[name].get("line2", []), dtype=np.int64)
        if idx.size == 0:
            raise FemError(f"{where}: the region has no line2 cells")
        _check_material(getattr(sec, "material", None), where)
        for p in ("A", "Iy", "Iz", "J", "Iyz", "nsm", "shear_y", "shear_z"):
            v = getattr(sec, p, 0.0)
            if not (np.isfinite(v) and (v > 0 if p == "A" else (v >= 0 or p == "Iyz"))):
                raise FemError(f"{where}: {p} must be {'> 0' if p == 'A' else '>= 0'}, got {v}")
        rod = sec.Iy == 0 and sec.Iz == 0
        if (sec.Iy == 0) != (sec.Iz == 0) or (rod and sec.Iyz):
            raise FemError(f"{where}: Iy and Iz must both be > 0 (a beam) or both 0 (a rod)")
        shear = bool(getattr(sec, "shear_y", 0.0) or getattr(sec, "shear_z", 0.0))
        if shear and (rod or sec.Iyz):
            raise FemError(f"{where}: shear areas need a beam about its principal axes (Iyz = 0)")
        if sec.Iyz and sec.Iy * sec.Iz <= sec.Iyz**2:
            raise FemError(f"{where}: Iy Iz must exceed Iyz^2 (got {sec.Iy}, {sec.Iz}, {sec.Iyz})")
        if idx.max() >= len(lines) or idx.min() < 0:
            raise FemError(f"{where}: region lists line2 cells that do not exist")
        conn = lines[idx]
        eids = mesh.cell_ids["line2"][idx]
        if conn.max() >= N or conn.min() < 0:
            bad = eids[(conn >= N).any(axis=1) | (conn < 0).any(axis=1)]
            raise FemError(f"{where}: beam element {bad[:5].tolist()} references missing nodes")
        ne = len(idx)
        wa, wb = (_per_element(getattr(sec, k, None), ne, where, k) for k in ("offset_a", "offset_b"))
        Xa, Xb = mesh.nodes[conn[:, 0]], mesh.nodes[conn[:, 1]]
        Ls = np.linalg.norm((Xb + (0 if wb is None else wb)) - (Xa + (0 if wa is None else wa)), axis=1)
        if np.any(Ls <= 0):
            raise FemError(f"{where}: zero-length beam element {eids[Ls <= 0][:5].tolist()}")
        orient = _per_element(np.asarray(sec.orientation, float), ne, where, "orientation")
        ea, eb = Xa + (0 if wa is None else wa), Xb + (0 if wb is None else wb)
        if rod:  # any vector normal to the axis
            ax = (eb - ea) / Ls[:, None]
            orient = np.where(np.abs(ax[:, [0]]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        mat = sec.material
        one = np.ones(ne)
        Iy, Iz = sec.Iy * one, sec.Iz * one
        try:
            if sec.Iyz:
                orient, Iy, Iz = principal_orientation(ea, eb, orient, Iy, Iz, sec.Iyz * one)
            Ke, Me = beam_matrices(
                Xa, Xb, orient, mat.E * one, mat.shear_modulus * one, mat.rho * one, sec.A * one,
                Iy, Iz, sec.J * one, nsm=sec.nsm * one, lumped=lumped, offset_a=wa, offset_b=wb,
                shear_y=getattr(sec, "shear_y", 0.0) * one, shear_z=getattr(sec, "shear_z", 0.0) * one,
                lumped_polar=np.broadcast_to(np.asarray(getattr(sec, "lumped_polar", False), bool), (ne,)),
            )
        except ValueError as exc:
            bad = np.asarray(exc.args[0])
            raise FemError(
                f"{where}: orientation {tuple(np.atleast_2d(sec.orientation)[0])} is parallel to beam "
                f"element {eids[bad][:5].tolist()}"
            ) from None
        parts.append(element_blocks(conn, Ke, Me))
        nb += ne
    info["n_beam"] = nb

    parts.append(triplet_blocks(*spring_triplets(model.springs, N), mass=False))
    parts.append(triplet_blocks(*dof_spring_triplets(model.dof_springs, N), mass=False))
    parts.append(triplet_blocks(*point_mass_triplets(model.point_masses, N), mass=True))
    parts.append(triplet_blocks(*mass_matrix_triplets(model.mass_matrices, N), mass=True))
    if any(len(p[0]) for p in parts):  # beams, springs, masses: summed with the shells' blocks
        K, M = block_csr([shells.parts(), *parts], N)
    else:
        K, M = shells.matrices()
    return K, M, info


def _per_element(v, n: int, where: str, what: str) -> np.ndarray | None:
    """A (3,) or (n, 3) section vector as (n, 3) (None stays None)."""
    if v is None:
        return None
    a = np.asarray(v, float)
    if a.shape == (3,):
        a = np.broadcast_to(a, (n, 3))
    if a.shape != (n, 3) or not np.all(np.isfinite(a)):
        raise FemError(f"{where}: {what} must be 3 finite values or one (3,) row per line2 cell")
    return a


def assemble(model: Model, keep_full: bool = False) -> System:
    """Assemble and reduce ``model`` (docs/architecture.md); ``keep_full`` keeps the unreduced
    matrices in :attr:`System.full`.

    Returns
    -------
    System
        ``K``, ``M`` (n_free, n_free) CSR; ``T`` (6N, n_free) with u_full = T q;
        ``expand``, ``reduce_load``.

    Examples
    --------
    A clamped one-element cantilever strip (quad4) holds its tip load:

    >>> import numpy as np
    >>> from meshes import Material, Mesh
    >>> from fem import Model, ShellSection, Support, assemble
    >>> mesh = Mesh(np.array([[0, 0, 0], [1, 0, 0], [1, .1, 0], [0, .1, 0.]]),
    ...             {"quad4": [[0, 1, 2, 3]]}, regions={"s": {"quad4": np.array([0])}})
    >>> steel = Material("steel", 2e11, 0.3, 7800.0)
    >>> m = Model(mesh, {"s": ShellSection(1e-3, steel)}, supports=[Support(np.array([0, 3]))])
    >>> sys = assemble(m)
    >>> sys.K.shape, sys.T.shape
    ((12, 12), (24, 12))
    """
    mesh = model.mesh
    N = mesh.n_nodes
    K, M, info = full_matrices(model)
    mass = float(M[0::6, 0::6].sum()) if N else 0.0
    fixed_dofs = []
    for k, sup in enumerate(model.supports):
        nodes = support_nodes(model, k, sup)
        dofs = np.asarray(sup.dofs, dtype=np.int64).reshape(-1)
        fixed_dofs.append((6 * nodes[:, None] + dofs[None, :]).ravel())
    T, dependent, fixed, cinfo = reduction_map(model, N, fixed_dofs)
    if T is None:
        cand = np.flatnonzero(~fixed)
        Kc, Mc = K[cand][:, cand], M[cand][:, cand]
        T = sp.csr_matrix((np.ones(cand.size), (cand, np.arange(cand.size))), shape=(6 * N, cand.size))
    else:
        Tt = T.T.tocsr()
        Kc, Mc = (Tt @ K @ T).tocsr(), (Tt @ M @ T).tocsr()
    full = (K, M) if keep_full else None
    del K, M
    slave = dependent
    touched = np.asarray(abs(Kc).sum(axis=0)).ravel() > 0
    if not touched.all():
        keep = np.flatnonzero(touched)
        Kc, Mc = Kc[keep][:, keep], Mc[keep][:, keep]
        T = T[:, keep].tocsr()
    Kc.sum_duplicates()
    Mc.sum_duplicates()
    info.update(
        n_free=int(Kc.shape[0]),
        n_supported=int(fixed.sum()),
        n_slave=int(slave.sum()),
        n_untouched=int((~touched).sum()),
        mass=mass,
    )
    return System(K=Kc, M=Mc, T=T, n_nodes=N, info=info, full=full)
