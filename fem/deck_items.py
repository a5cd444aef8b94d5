"""The format-neutral deck items (:mod:`meshes.cards`) as model items: deck node ids -> rows.

``PointMassCard`` -> :class:`PointMass` (offset, inertia about the centre), ``MassMatrixCard``
-> :class:`MassMatrix`, ``DofSpringCard`` -> :class:`DofSpring`, ``RigidCard`` ->
:class:`RigidBody` (DOF subsets in the slaves' frames), ``InterpolationCard`` ->
:class:`Interpolation`, ``LinearConstraintCard`` -> :class:`LinearConstraint`, node frames ->
``Model.node_frames``.
"""

from __future__ import annotations

import numpy as np

from .errors import FemError
from .model import DofSpring, Interpolation, LinearConstraint, MassMatrix, PointMass, RigidBody

__all__ = ["deck_items"]


class _Rows:
    def __init__(self, node_ids: np.ndarray, src: str) -> None:
        self.map = {int(i): k for k, i in enumerate(np.asarray(node_ids).tolist())}
        self.src = src

    def __call__(self, ids, where: str) -> np.ndarray:
        try:
            return np.array([self.map[int(i)] for i in np.atleast_1d(ids)], dtype=np.int64)
        except KeyError as e:
            raise FemError(f"{where or self.src}: node {e.args[0]} is not in the mesh") from None


def deck_items(deck, node_ids: np.ndarray, src: str) -> dict:
    """Keyword arguments of :class:`Model` for the deck's neutral items."""
    rows = _Rows(node_ids, src)
    out: dict = {}
    out["point_masses"] = [PointMass(int(rows(p.node, p.where)[0]), float(p.mass), np.asarray(p.inertia, float),
                                     np.asarray(p.offset, float)) for p in deck.point_masses]
    out["mass_matrices"] = [MassMatrix(int(rows(m.node, m.where)[0]), np.asarray(m.matrix, float))
                            for m in deck.mass_matrices]
    out["dof_springs"] = [DofSpring(float(s.stiffness), rows(s.nodes, s.where), np.asarray(s.coefficients, float))
                          for s in deck.dof_springs]
    rigid = []
    for r in deck.rigid:
        slaves = rows(r.slaves, r.where)
        rigid.append(RigidBody(int(rows(r.master, r.where)[0]), slaves, tuple(r.dofs)))
    out["rigid_bodies"] = rigid
    out["interpolations"] = [Interpolation(int(rows(i.reference, i.where)[0]), tuple(i.ref_dofs),
                                           rows(i.nodes, i.where), np.asarray(i.weights, float),
                                           np.asarray(i.components, bool), i.where) for i in deck.interpolations]
    cons = []
    for c in deck.constraints:
        dep = (int(rows(c.dependent[0], c.where)[0]), int(c.dependent[1]))
        cons.append(LinearConstraint(dep, [(int(rows(n, c.where)[0]), int(d), float(v)) for n, d, v in c.terms],
                                     c.where))
    out["constraints"] = cons
    if deck.node_frames:
        F = np.broadcast_to(np.eye(3), (len(node_ids), 3, 3)).copy()
        for nid, R in deck.node_frames.items():
            if int(nid) in rows.map:
                F[rows.map[int(nid)]] = R
        out["node_frames"] = F
    return out
