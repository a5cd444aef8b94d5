"""The reduction ``u_full = T q`` of a model: node frames, constraints and supports.

DOFs are first expressed in each node's output frame (``model.node_frames``, Nastran CD,
Abaqus *TRANSFORM): ``u_global = L u_local`` with the block-diagonal rotation ``L``. In the
local DOFs

- rigid bodies (:class:`RigidBody`; Nastran RBE2/RBAR): the slave DOFs ``d`` follow the master,
  ``u_s = A u_m`` with ``A = [[I, -[r x]], [0, I]]``, ``r = x_s - x_m`` (small rotations),
  rows ``d`` of ``L_s^T A L_m``;
- interpolations (:class:`Interpolation`; Nastran RBE3): the reference DOFs are the weighted
  least-squares rigid-body fit ``q = H^-1 sum_i w_i G_i^T u_i``, ``H = sum_i w_i G_i^T G_i``,
  to the selected translations ``u_i = G_i q`` (``G_i`` = rows of ``L_i^T [I, -[r_i x]]``,
  ``r_i = x_i - x_ref``) of the independent nodes;
- linear constraints (:class:`LinearConstraint`; Nastran MPC) as given;

make a dependent DOF a combination of others, ``u = G u`` with ``G`` the identity on the
independent DOFs. Chains (a dependent DOF that another constraint uses) are resolved by
repeated substitution ``G <- G G`` (cycles are an error). Supported DOFs are removed; the
columns of ``G`` on the remaining independent DOFs form ``T_local``, and ``T = L T_local``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import FemError
from .model import Model

__all__ = ["reduction_map"]

#: substitution rounds (each doubles the chain length resolved) before a cycle is assumed
_MAX_ROUNDS = 40


def _frames(model: Model, N: int) -> np.ndarray | None:
    F = model.node_frames
    if F is None:
        return None
    F = np.asarray(F, float)
    if F.shape != (N, 3, 3) or not np.all(np.isfinite(F)):
        raise FemError(f"node_frames must be a finite ({N}, 3, 3) array, got shape {F.shape}")
    err = np.abs(np.einsum("nji,njk->nik", F, F) - np.eye(3)).max() if N else 0.0
    if err > 1e-9:
        raise FemError("node_frames must be rotations (orthonormal columns)")
    return F


def _block_rotation(F: np.ndarray) -> sp.csr_matrix:
    """``L`` (6N, 6N): the node frames on translations and rotations."""
    N = len(F)
    B = np.zeros((N, 2, 3, 2, 3))
    B[:, 0, :, 0, :] = F
    B[:, 1, :, 1, :] = F
    B = B.reshape(N, 6, 6)
    return sp.bsr_matrix((B, np.arange(N), np.arange(N + 1)), shape=(6 * N, 6 * N)).tocsr()


def _cross(r: np.ndarray) -> np.ndarray:
    """[r x] for r (..., 3) -> (..., 3, 3)."""
    z = np.zeros(r.shape[:-1])
    return np.stack([np.stack([z, -r[..., 2], r[..., 1]], -1), np.stack([r[..., 2], z, -r[..., 0]], -1),
                     np.stack([-r[..., 1], r[..., 0], z], -1)], -2)


def _rigid_rows(model: Model, F: np.ndarray | None, N: int):
    """Dependent rows of the rigid bodies: (dependent dofs, cols, vals, owner body)."""
    X = model.mesh.nodes
    dep, rows, cols, vals, owner = [], [], [], [], []
    start = 0
    for k, rb in enumerate(model.rigid_bodies):
        m = int(rb.master)
        if not 0 <= m < N:
            raise FemError(f"rigid body #{k}: master node {rb.master} does not exist (model has {N} nodes)")
        s = np.unique(np.asarray(rb.slaves, dtype=np.int64).reshape(-1))
        if np.any((s < 0) | (s >= N)):
            raise FemError(f"rigid body #{k}: slave node {s[(s < 0) | (s >= N)][:5].tolist()} does not exist")
        s = s[s != m]
        d = np.asarray(rb.dofs, dtype=np.int64).reshape(-1)
        if d.size == 0 or np.any((d < 0) | (d > 5)) or len(set(d.tolist())) != d.size:
            raise FemError(f"rigid body #{k}: dofs must be distinct values in 0..5, got {rb.dofs!r}")
        if not s.size:
            continue
        A = np.zeros((s.size, 6, 6))
        A[:, :3, :3] = A[:, 3:, 3:] = np.eye(3)
        A[:, :3, 3:] = -_cross(X[s] - X[m])
        if F is not None:
            L = np.zeros((N, 6, 6))
            L[:, :3, :3] = L[:, 3:, 3:] = F
            A = np.einsum("sji,sjk,kl->sil", L[s], A, L[m])
        A = A[:, d, :]  # (S, nd, 6)
        dep.append((6 * s[:, None] + d[None, :]).ravel())
        owner.append(np.full(s.size * d.size, k))
        rows.append(start + np.repeat(np.arange(s.size * d.size), 6))
        start += s.size * d.size
        cols.append(np.tile(6 * m + np.arange(6), s.size * d.size))
        vals.append(A.reshape(-1))
    return dep, rows, cols, vals, owner


def _interpolation_rows(model: Model, F: np.ndarray | None, N: int):
    X = model.mesh.nodes
    out = []
    for k, it in enumerate(model.interpolations):
        where = it.where or f"interpolation #{k}"
        ref = int(it.reference)
        nodes = np.asarray(it.nodes, dtype=np.int64).reshape(-1)
        w = np.asarray(it.weights, float).reshape(-1)
        comp = np.asarray(it.components, bool).reshape(len(nodes), 3)
        if not 0 <= ref < N or np.any((nodes < 0) | (nodes >= N)):
            raise FemError(f"{where}: a node does not exist (model has {N} nodes)")
        if len(w) != len(nodes) or np.any(~np.isfinite(w)) or np.any(w < 0):
            raise FemError(f"{where}: weights must be one finite value >= 0 per node")
        rd = np.asarray(it.ref_dofs, dtype=np.int64).reshape(-1)
        if rd.size == 0 or np.any((rd < 0) | (rd > 5)):
            raise FemError(f"{where}: reference DOFs must be in 0..5, got {it.ref_dofs!r}")
        if ref in set(nodes.tolist()):
            raise FemError(f"{where}: the reference node is also an independent node")
        B = np.zeros((len(nodes), 3, 6))
        B[:, :, :3] = np.eye(3)
        B[:, :, 3:] = -_cross(X[nodes] - X[ref])
        if F is not None:
            B = np.einsum("nji,njk->nik", F[nodes], B)  # node-frame translations of the fit
        G_rows, G_cols, G_w = [], [], []
        for i in range(len(nodes)):
            for c in np.flatnonzero(comp[i]):
                G_rows.append(B[i, c])
                G_cols.append(6 * nodes[i] + c)
                G_w.append(w[i])
        if not G_rows:
            raise FemError(f"{where}: no independent components")
        G = np.asarray(G_rows)
        Wt = np.asarray(G_w)
        H = G.T @ (Wt[:, None] * G)
        # DOF scaling (translations vs rotations) so that the rank test is unit-free
        s = np.sqrt(np.maximum(np.diag(H), 1e-300))
        Hs = H / np.outer(s, s)
        lam, V = np.linalg.eigh(Hs)
        null = V[:, lam < 1e-10 * lam.max()]
        Ps = (V[:, lam >= 1e-10 * lam.max()] / lam[lam >= 1e-10 * lam.max()]) @ V[:, lam >= 1e-10 * lam.max()].T
        P = (Ps / np.outer(s, s)) @ (G.T * Wt[None, :])  # (6, m): q_global = P u_sel (min norm)
        Lref = np.kron(np.eye(2), F[ref]) if F is not None else np.eye(6)
        if null.size:  # collinear nodes: only DOFs orthogonal to the undetermined motions are defined
            undetermined = np.abs(Lref.T @ (null / s[:, None])).max(axis=1) > 1e-8 * np.abs(null / s[:, None]).max()
            bad = [int(d) for d in rd if undetermined[d]]
            if bad:
                raise FemError(f"{where}: the independent nodes do not determine DOF(s) {[d + 1 for d in bad]} of "
                               "the reference (too few, or collinear, nodes or components)")
        P = Lref.T @ P  # reference DOFs in its own frame
        out.append((k, where, ref, rd, np.asarray(G_cols), P[rd]))
    return out


def reduction_map(model: Model, N: int, supports: list[np.ndarray]) -> tuple[sp.csr_matrix | None, np.ndarray,
                                                                              np.ndarray, dict]:
    """``(T, dependent, fixed, info)``.

    ``supports``: the fixed local DOF indices of each :class:`Support` (validated by the
    caller). ``T`` is None when nothing but supports reduces the model (then ``T`` selects the
    free DOFs, which the caller does more cheaply); ``dependent``/``fixed`` (6N,) masks.

    Raises
    ------
    FemError
        A DOF made dependent twice, a support on a dependent DOF, a constraint cycle,
        degenerate interpolations, bad node frames.
    """
    n6 = 6 * N
    F = _frames(model, N)
    dep_l, rows_l, cols_l, vals_l, owner_l = _rigid_rows(model, F, N)
    kinds = ["rigid body"] * len(model.rigid_bodies)
    offset = sum(len(d) for d in dep_l)
    for k, where, ref, rd, gcols, P in _interpolation_rows(model, F, N):
        dep_l.append(6 * ref + rd)
        owner_l.append(np.full(rd.size, len(kinds)))
        kinds.append(where)
        rows_l.append(offset + np.repeat(np.arange(rd.size), gcols.size))
        cols_l.append(np.tile(gcols, rd.size))
        vals_l.append(P.reshape(-1))
        offset += rd.size
    for k, c in enumerate(model.constraints):
        where = c.where or f"linear constraint #{k}"
        (n, d) = c.dependent
        ok = 0 <= n < N and 0 <= d <= 5 and all(0 <= t[0] < N and 0 <= t[1] <= 5 for t in c.terms)
        if not ok:
            raise FemError(f"{where}: a node or DOF does not exist")
        if any((t[0], t[1]) == (n, d) for t in c.terms):
            raise FemError(f"{where}: the dependent DOF also appears among its terms")
        dep_l.append(np.array([6 * n + d]))
        owner_l.append(np.array([len(kinds)]))
        kinds.append(where)
        rows_l.append(np.full(len(c.terms), offset))
        cols_l.append(np.array([6 * t[0] + t[1] for t in c.terms], dtype=np.int64))
        vals_l.append(np.array([float(t[2]) for t in c.terms]))
        offset += 1
    fixed = np.zeros(n6, bool)
    for f in supports:
        fixed[f] = True
    dependent = np.zeros(n6, bool)
    info = {"n_dependent": 0}
    if not dep_l:
        if F is None:
            return None, dependent, fixed, info
        cand = np.flatnonzero(~fixed)
        Tl = sp.csr_matrix((np.ones(cand.size), (cand, np.arange(cand.size))), shape=(n6, cand.size))
        return (_block_rotation(F) @ Tl).tocsr(), dependent, fixed, info
    dep = np.concatenate(dep_l)
    owner = np.concatenate(owner_l)
    order = np.argsort(dep, kind="stable")
    twice = np.flatnonzero(dep[order][1:] == dep[order][:-1])
    if twice.size:
        a, b = owner[order][twice[0]], owner[order][twice[0] + 1]
        node = int(dep[order][twice[0]] // 6)
        if kinds[a] == kinds[b] == "rigid body":
            raise FemError(f"rigid body #{b}: node [{node}] is already a slave of rigid body #{a}")
        raise FemError(f"node {node} DOF {int(dep[order][twice[0]] % 6)} is made dependent twice "
                       f"({_name(kinds, a)} and {_name(kinds, b)})")
    dependent[dep] = True
    bad = np.flatnonzero(dependent & fixed)
    if bad.size:
        raise FemError(f"support: node {np.unique(bad // 6)[:5].tolist()} is a rigid-body slave or a "
                       "dependent DOF of a constraint; support the master (independent) DOFs instead")
    R = sp.csr_matrix((np.concatenate(vals_l), (np.concatenate(rows_l), np.concatenate(cols_l))),
                      shape=(offset, n6))
    # G: identity on independent DOFs, the constraint rows on dependent ones
    indep = np.flatnonzero(~dependent)
    Ri = R.tocoo()
    G = sp.csr_matrix((np.concatenate([np.ones(indep.size), Ri.data]),
                       (np.concatenate([indep, dep[Ri.row]]), np.concatenate([indep, Ri.col]))),
                      shape=(n6, n6))
    G.eliminate_zeros()
    for _ in range(_MAX_ROUNDS):
        if G[:, dependent].nnz == 0:
            break
        G = (G @ G).tocsr()
        G.eliminate_zeros()
    else:
        d = np.flatnonzero(np.asarray(abs(G[:, dependent]).sum(axis=0)).ravel() > 0)
        node = int(np.flatnonzero(dependent)[d[0]] // 6)
        raise FemError(f"constraints form a cycle through node {node} (a dependent DOF depends on itself)")
    cand = np.flatnonzero(~dependent & ~fixed)
    Tl = G[:, cand].tocsr()
    info["n_dependent"] = int(dependent.sum())
    T = (_block_rotation(F) @ Tl).tocsr() if F is not None else Tl
    return T, dependent, fixed, info


def _name(kinds: list[str], k: int) -> str:
    return f"rigid body #{k}" if kinds[k] == "rigid body" else kinds[k]
