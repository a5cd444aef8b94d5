"""Discrete elements as COO triplets on the full 6-DOF-per-node numbering (index 6 node + dof).

- point masses: m on the three translations, the (3, 3) inertia tensor (kg m^2, model frame,
  about the mass centre) on the three rotations; a mass centre at ``node + r`` adds the rigid
  coupling of its kinetic energy ``1/2 m |v - [r x] w|^2 + 1/2 w^T J w``:
  ``M = [[m I, -m [r x]], [m [r x], J + m [r x]^T [r x]]]``;
- mass matrices: a (6, 6) block on one node;
- springs: per-DOF stiffness k_d (N/m or N m/rad) between node a and node b
  (energy 1/2 sum_d k_d (u_a,d - u_b,d)^2) or to ground (1/2 sum_d k_d u_a,d^2);
- DOF springs: ``1/2 k (c . u)^2`` on a combination of DOFs, ``K += k c c^T``.
"""

from __future__ import annotations

import numpy as np

from .errors import FemError
from .model import DofSpring, MassMatrix, PointMass, Spring

__all__ = ["point_mass_triplets", "spring_triplets", "mass_matrix_triplets", "dof_spring_triplets",
           "point_mass_block"]


def _empty():
    return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)


def _cross(r: np.ndarray) -> np.ndarray:
    """[r x]: the matrix with [r x] v = r x v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def point_mass_block(pm: PointMass) -> np.ndarray:
    """The (6, 6) mass matrix of a point mass on its node's DOFs (model frame), kg ...

    >>> B = point_mass_block(PointMass(0, 2.0, offset=np.array([0.0, 0.0, 1.0])))
    >>> float(B[3, 3]), float(B[0, 4]), float(B[5, 5])
    (2.0, 2.0, 0.0)
    """
    m = float(pm.mass)
    J = np.asarray(pm.inertia, float)
    r = np.asarray(getattr(pm, "offset", np.zeros(3)), float).reshape(3)
    X = _cross(r)
    B = np.zeros((6, 6))
    B[:3, :3] = m * np.eye(3)
    B[:3, 3:] = -m * X
    B[3:, :3] = m * X
    B[3:, 3:] = J + m * X.T @ X
    return B


def _blocks(blocks: list[tuple[int, np.ndarray]]):
    rows, cols, vals = [], [], []
    ii, jj = np.meshgrid(np.arange(6), np.arange(6), indexing="ij")
    for node, B in blocks:
        rows.append(6 * node + ii.ravel())
        cols.append(6 * node + jj.ravel())
        vals.append(B.ravel())
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def point_mass_triplets(masses: list[PointMass], n_nodes: int):
    """(rows, cols, values) of the point-mass contributions to M, kg and kg m^2.

    >>> r, c, v = point_mass_triplets([PointMass(1, 2.0)], 3)
    >>> sorted(set(r[v != 0].tolist()))
    [6, 7, 8]
    """
    if not masses:
        return _empty()
    blocks = []
    for k, pm in enumerate(masses):
        node = int(pm.node)
        if not 0 <= node < n_nodes:
            raise FemError(f"point mass #{k}: node {pm.node} does not exist (model has {n_nodes} nodes)")
        J = np.asarray(pm.inertia, float)
        if J.shape != (3, 3) or not np.all(np.isfinite(J)):
            raise FemError(f"point mass #{k} at node {node}: inertia must be a finite (3, 3) array")
        if not np.isfinite(pm.mass) or pm.mass < 0:
            raise FemError(f"point mass #{k} at node {node}: mass must be >= 0, got {pm.mass}")
        if not np.allclose(J, J.T, atol=1e-12 * max(np.abs(J).max(), 1e-300)):
            raise FemError(f"point mass #{k} at node {node}: inertia tensor is not symmetric")
        if np.linalg.eigvalsh(J).min() < -1e-12 * max(np.abs(J).max(), 1e-300):
            raise FemError(f"point mass #{k} at node {node}: inertia tensor is not positive semi-definite")
        r = np.asarray(getattr(pm, "offset", np.zeros(3)), float)
        if r.shape != (3,) or not np.all(np.isfinite(r)):
            raise FemError(f"point mass #{k} at node {node}: offset must be 3 finite values")
        blocks.append((node, point_mass_block(pm)))
    return _blocks(blocks)


def mass_matrix_triplets(items: list[MassMatrix], n_nodes: int):
    """(rows, cols, values) of (6, 6) nodal mass matrices (symmetric, positive semi-definite)."""
    if not items:
        return _empty()
    blocks = []
    for k, mm in enumerate(items):
        node = int(mm.node)
        B = np.asarray(mm.matrix, float)
        if not 0 <= node < n_nodes:
            raise FemError(f"mass matrix #{k}: node {mm.node} does not exist (model has {n_nodes} nodes)")
        scale = max(np.abs(B).max(), 1e-300) if B.size else 1.0
        if B.shape != (6, 6) or not np.all(np.isfinite(B)) or not np.allclose(B, B.T, atol=1e-12 * scale):
            raise FemError(f"mass matrix #{k} at node {node}: must be a finite symmetric (6, 6) array")
        if np.linalg.eigvalsh(B).min() < -1e-9 * scale:
            raise FemError(f"mass matrix #{k} at node {node}: not positive semi-definite")
        blocks.append((node, B))
    return _blocks(blocks)


def dof_spring_triplets(springs: list[DofSpring], n_nodes: int):
    """(rows, cols, values) of ``k c c^T`` for each :class:`DofSpring`.

    >>> r, c, v = dof_spring_triplets([DofSpring(2.0, np.array([0, 1]), np.array([[1.0, 0, 0, 0, 0, 0], [-1.0, 0, 0, 0, 0, 0]]))], 2)
    >>> sorted(zip(r.tolist(), c.tolist(), v.tolist()))
    [(0, 0, 2.0), (0, 6, -2.0), (6, 0, -2.0), (6, 6, 2.0)]
    """
    if not springs:
        return _empty()
    rows, cols, vals = [], [], []
    for k, sp in enumerate(springs):
        nodes = np.asarray(sp.nodes, dtype=np.int64).reshape(-1)
        C = np.asarray(sp.coefficients, float).reshape(len(nodes), 6)
        if not (np.isfinite(sp.stiffness) and sp.stiffness >= 0) or not np.all(np.isfinite(C)):
            raise FemError(f"DOF spring #{k}: stiffness must be >= 0 and coefficients finite")
        if np.any((nodes < 0) | (nodes >= n_nodes)):
            raise FemError(f"DOF spring #{k}: node {nodes[(nodes < 0) | (nodes >= n_nodes)][:3].tolist()} "
                           f"does not exist (model has {n_nodes} nodes)")
        dof = (6 * nodes[:, None] + np.arange(6)).ravel()
        c = C.ravel()
        nz = c != 0
        dof, c = dof[nz], c[nz]
        rows.append(np.repeat(dof, len(dof)))
        cols.append(np.tile(dof, len(dof)))
        vals.append(float(sp.stiffness) * np.outer(c, c).ravel())
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def spring_triplets(springs: list[Spring], n_nodes: int):
    """(rows, cols, values) of the spring contributions to K.

    >>> r, c, v = spring_triplets([Spring(0, 1, [1.0, 0, 0, 0, 0, 0])], 2)
    >>> sorted(zip(r.tolist(), c.tolist(), v.tolist()))[:4]
    [(0, 0, 1.0), (0, 6, -1.0), (6, 0, -1.0), (6, 6, 1.0)]
    """
    if not springs:
        return _empty()
    rows, cols, vals = [], [], []
    for k, sp in enumerate(springs):
        kk = np.asarray(sp.stiffness, float).reshape(-1)
        if kk.shape != (6,) or not np.all(np.isfinite(kk)) or np.any(kk < 0):
            raise FemError(f"spring #{k}: stiffness must be 6 finite values >= 0, got {sp.stiffness!r}")
        a = int(sp.node_a)
        if not 0 <= a < n_nodes:
            raise FemError(f"spring #{k}: node {sp.node_a} does not exist (model has {n_nodes} nodes)")
        d = np.flatnonzero(kk)
        if sp.node_b is None:
            rows.append(6 * a + d)
            cols.append(6 * a + d)
            vals.append(kk[d])
            continue
        b = int(sp.node_b)
        if not 0 <= b < n_nodes:
            raise FemError(f"spring #{k}: node {sp.node_b} does not exist (model has {n_nodes} nodes)")
        if a == b:
            raise FemError(f"spring #{k}: node_a and node_b are the same node {a}")
        for ra, rb, s in ((a, a, 1.0), (b, b, 1.0), (a, b, -1.0), (b, a, -1.0)):
            rows.append(6 * ra + d)
            cols.append(6 * rb + d)
            vals.append(s * kk[d])
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
