"""Abaqus/CalculiX discrete cards (:class:`meshes.abaqus.AbaqusDeckCards`) as model items.

MASS + ``*MASS`` -> :class:`PointMass` (no rotary inertia); ``*RIGID BODY, NSET=, REF NODE=,
ROT NODE=`` -> :class:`RigidBody` (master = REF NODE, slaves = the set); SPRING1/SPRING2 +
``*SPRING`` -> :class:`Spring` on the translations, or on the rotations of the REF NODE when
the spring acts on a ROT NODE (whose translations are the body's rotations, as in CalculiX); a
``*BOUNDARY`` on a ROT NODE fixes the REF NODE's rotations. ROT NODEs themselves carry no DOF
in the model (:func:`fem.assemble` drops untouched nodes). ``*EQUATION`` s: the rigid links that
:func:`meshes.abaqus.write_abaqus` writes.
"""

from __future__ import annotations

import numpy as np

from .errors import FemError
from .model import PointMass, RigidBody, Spring

__all__ = ["abaqus_items"]


def abaqus_items(deck, id_to_index: dict[int, int], src: str, nodes: np.ndarray):
    """``(rigid bodies, rot_of, point masses, springs)`` of an Abaqus deck; ``rot_of`` maps a ROT
    NODE's index to its REF NODE's."""
    rigid, rot_of = _rigid_bodies(deck, id_to_index, src, nodes)
    masses = [PointMass(id_to_index[m.node], float(m.mass)) for m in getattr(deck, "masses", [])]
    springs = []
    for c in getattr(deck, "springs", []):
        ends = [(c.node_a, c.dof_a)] + ([] if c.node_b is None else [(c.node_b, c.dof_b)])
        mapped = [(rot_of[id_to_index[n]], d + 2) if id_to_index[n] in rot_of else (id_to_index[n], d - 1)
                  for n, d in ends]
        if len({d for _, d in mapped}) != 1:
            raise FemError(f"{c.where or src}: spring from DOF {c.dof_a} to DOF {c.dof_b} is not supported "
                           "(the model's springs act on one DOF of both nodes)")
        k = np.zeros(6)
        k[mapped[0][1]] = c.stiffness
        springs.append(Spring(node_a=mapped[0][0], node_b=mapped[1][0] if len(mapped) > 1 else None, stiffness=k))
    return rigid, rot_of, masses, springs


def _link_equations(deck, id_to_index: dict[int, int], X: np.ndarray, src: str):
    """Rigid links written as linear equations by :func:`meshes.abaqus.write_abaqus`.

    Each slave ``s`` of a body (reference node ``m``, ROT NODE ``R`` whose translations are the
    body's rotation ``theta``) has three 4-term equations ``u_s,d - u_m,d - (theta x r)_d = 0``,
    ``r = x_s - x_m``. Returns ``[(m, R, slaves)]`` (indices); any other ``*EQUATION``, or
    coefficients that do not match the node positions, is an error.
    """
    eqs = getattr(deck, "equations", [])
    if not eqs:
        return []
    L = float(getattr(deck, "length_scale", 1.0))
    size = max(float(np.ptp(X, axis=0).max()), 1e-300)
    per: dict[int, dict[int, tuple[int, int, dict[int, float], str]]] = {}
    for terms, where in eqs:
        (s_, d, c), *rest = terms
        if (len(terms) == 2 and 4 <= d <= 6 and c != 0 and rest[0][1] == d and rest[0][2] == -c
                and rest[0][0] != s_):
            # theta_s = theta_m on the knots of a rigid link between shell nodes
            row = per.setdefault(id_to_index[s_], {})
            if d in row:
                raise FemError(f"{where}: node {s_} DOF {d} is constrained twice")
            row[d] = (id_to_index[rest[0][0]], None, {}, where)
            continue
        on_rot = (len(terms) == 4 and rest[1][0] == rest[2][0] and rest[1][0] not in (s_, rest[0][0])
                  and all(1 <= t[1] <= 3 for t in rest[1:]))
        on_knot = (len(terms) == 4 and rest[1][0] == rest[2][0] == rest[0][0]
                   and all(4 <= t[1] <= 6 for t in rest[1:]))
        ok = ((on_rot or on_knot) and 1 <= d <= 3 and c != 0 and rest[0][1] == d and rest[0][2] == -c
              and rest[1][1] != rest[2][1])
        if ok and on_knot:
            rest = [rest[0], (rest[1][0], rest[1][1] - 3, rest[1][2]), (rest[2][0], rest[2][1] - 3, rest[2][2])]
        if not ok:
            raise FemError(f"{where}: *EQUATION is not supported: only the rigid links that write_abaqus "
                           "writes (u_s - u_ref - theta x r = 0 over a ROT NODE) map to the model; "
                           "translational ties (links='pin') have no model equivalent")
        s_i, m_i, R_i = id_to_index[s_], id_to_index[rest[0][0]], id_to_index[rest[1][0]]
        row = per.setdefault(s_i, {})
        if d in row:
            raise FemError(f"{where}: node {s_} DOF {d} is constrained twice")
        row[d] = (m_i, None if on_knot else R_i,
                  {rest[1][1]: -rest[1][2] / c * L, rest[2][1]: -rest[2][2] / c * L}, where)
    bodies: dict[tuple[int, int | None], list[int]] = {}
    for s_i, row in per.items():
        where = next(iter(row.values()))[3]
        knot = row.get(1, (0, 0))[1] is None
        want = [1, 2, 3, 4, 5, 6] if knot else [1, 2, 3]
        if sorted(row) != want or len({(v[0], v[1]) for v in row.values()}) != 1:
            raise FemError(f"{where}: rigid link of node {int(_deck_id(s_i, id_to_index))} needs the "
                           "equations of DOFs 1-3 on one reference node and ROT NODE, or of DOFs 1-6 "
                           "on one reference node (knots)")
        m_i, R_i = row[1][0], row[1][1]
        r = X[s_i] - X[m_i]
        # (theta x r)_d as coefficients of theta_j: C[d][j]
        C = {1: {2: r[2], 3: -r[1]}, 2: {3: r[0], 1: -r[2]}, 3: {1: r[1], 2: -r[0]}}
        for d in (1, 2, 3):
            for j, v in row[d][2].items():
                if abs(v - C[d].get(j, 0.0)) > 1e-9 * size:
                    raise FemError(f"{row[d][3]}: *EQUATION coefficients do not match a rigid link between "
                                   f"nodes {_deck_id(s_i, id_to_index)} and {_deck_id(m_i, id_to_index)} (offset "
                                   f"{r.tolist()} m)")
        bodies.setdefault((m_i, R_i), []).append(s_i)
    return [(m, R, sl) for (m, R), sl in bodies.items()]


def _deck_id(k: int, id_to_index: dict[int, int]) -> int:
    for i, j in id_to_index.items():
        if j == k:
            return i
    return k


def _rigid_bodies(deck, id_to_index: dict[int, int], src: str, mesh_nodes: np.ndarray) -> tuple[list[RigidBody], dict[int, int]]:
    """Rigid bodies and the map ROT NODE index -> REF NODE index."""
    rigid: list[RigidBody] = []
    rot_of: dict[int, int] = {}
    for master, rot, slaves in _link_equations(deck, id_to_index, mesh_nodes, src):
        if rot is None:  # knots: the rotations are the master's own
            rigid.append(RigidBody(master=master, slaves=np.asarray(slaves, dtype=np.int64)))
            continue
        if rot in rot_of:
            raise FemError(f"{src}: ROT NODE of rigid body at node {master} is shared with another body")
        rot_of[rot] = master
        rigid.append(RigidBody(master=master, slaves=np.asarray(slaves, dtype=np.int64)))
    for rb in getattr(deck, "rigid_bodies", []):
        ref = id_to_index[rb.ref_node]
        slaves = np.array([id_to_index[i] for i in rb.nodes], dtype=np.int64)
        if rb.rot_node is not None:
            rot = id_to_index[rb.rot_node]
            if rot in rot_of or rot == ref or rot in set(slaves.tolist()):
                raise FemError(f"{rb.where or src}: ROT NODE {rb.rot_node} is also another body's ROT NODE, "
                               "the REF NODE or a member of the set")
            rot_of[rot] = ref
        rigid.append(RigidBody(master=ref, slaves=slaves))
    return rigid, rot_of
