"""Discrete items of Abaqus/CalculiX decks: MASS, SPRING1/SPRING2, ``*RIGID BODY``,
``*EQUATION``; their resolution against the elements and nodes; ``*NORMAL`` checks.

Discrete cards go to ``mesh.deck`` (an :class:`AbaqusDeckCards`: ``masses``, ``springs``,
``rigid_bodies``, ``equations``, SI units); :func:`fem.deck.model_from_deck` turns them into
point masses, springs and rigid bodies. A ROT NODE's translations are its body's rotations
(CalculiX's convention), so a spring or boundary on a ROT NODE acts on rotations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import MeshError
from ..ids import IdIndex
from ..mesh import DeckCards

__all__ = ["MassCard", "SpringCard", "RigidBodyCard", "AbaqusDeckCards", "DISCRETE_TYPES",
           "DISCRETE_UNITS", "NORMAL_TOL_DEG", "resolve_discrete", "check_normals"]

#: discrete element types -> number of nodes
DISCRETE_TYPES = {"MASS": 1, "SPRING1": 1, "SPRING2": 2}
#: mass (kg per deck unit), translational stiffness (N/m per deck unit) and rotational
#: stiffness (N m/rad per deck unit) factors of the unit systems.
DISCRETE_UNITS = {"m": (1.0, 1.0, 1.0), "mm": (1e3, 1e3, 1e-3)}
#: *NORMAL lines may deviate this much (deg) from an element's geometric normal: the knots of
#: write_abaqus tilt by KNOT_TILT_DEG; a real shell normal would change the physics.
NORMAL_TOL_DEG = 2.0


@dataclass
class MassCard:
    """A MASS element with its ``*MASS``: ``mass`` (kg) on the node with deck id ``node``."""

    node: int
    mass: float


@dataclass
class SpringCard:
    """A SPRING1 (``node_b`` None: to ground) or SPRING2 element with its linear ``*SPRING``.

    ``dof_a``/``dof_b`` are 1..3 (translations of the node; of a ROT NODE: its body's
    rotations). ``stiffness`` SI: N/m, or N m/rad when the DOFs are a ROT NODE's.
    """

    node_a: int
    dof_a: int
    node_b: int | None
    dof_b: int | None
    stiffness: float
    where: str = ""


@dataclass
class RigidBodyCard:
    """``*RIGID BODY, NSET=, REF NODE=, ROT NODE=``: deck node ids (``nodes`` without the
    reference node)."""

    nodes: list[int]
    ref_node: int
    rot_node: int | None
    where: str = ""


@dataclass
class AbaqusDeckCards(DeckCards):
    """:class:`DeckCards` plus the discrete cards of an Abaqus/CalculiX deck."""

    masses: list[MassCard] = field(default_factory=list)
    springs: list[SpringCard] = field(default_factory=list)
    rigid_bodies: list[RigidBodyCard] = field(default_factory=list)
    #: ``*EQUATION`` constraints: terms (node id, DOF 1..6, coefficient) in deck units, and
    #: the ``file:line`` of each; ``length_scale`` converts deck lengths to m.
    equations: list[tuple[list[tuple[int, int, float]], str]] = field(default_factory=list)
    length_scale: float = 1.0


def resolve_discrete(deck: AbaqusDeckCards, discrete: dict, props: list, elsets, nodes: IdIndex,
                     units: str, length_scale: float) -> None:
    """Attach ``*MASS``/``*SPRING`` to their elements, check nodes, convert to SI.

    ``discrete``: element id -> (type, deck node ids, file:line); ``props``: (card, elset,
    values) of the ``*MASS``/``*SPRING`` cards.
    """
    fm, fk, fkr = DISCRETE_UNITS[units]
    deck.length_scale = length_scale
    for terms, where in deck.equations:
        for n_, _, _ in terms:
            if n_ not in nodes:
                raise MeshError(f"{where}: *EQUATION refers to undefined node {n_}")
    rot_nodes = {rb.rot_node for rb in deck.rigid_bodies if rb.rot_node is not None}
    rot_nodes |= {t[2][0] for t, _ in deck.equations if len(t) == 4}  # rigid-link equations
    for rb in deck.rigid_bodies:
        for i in [rb.ref_node, *([rb.rot_node] if rb.rot_node is not None else []), *rb.nodes]:
            if i not in nodes:
                raise MeshError(f"{rb.where}: *RIGID BODY refers to undefined node {i}")
    assigned: dict[int, str] = {}
    for card, elset, vals in props:
        ids = elsets.get(elset)
        if ids is None:
            raise MeshError(f"{card.where()}: *{card.name}: undefined element set {elset!r}")
        for e in dict.fromkeys(ids):
            if e not in discrete:
                raise MeshError(f"{card.where()}: *{card.name}: element {e} of set {elset!r} is not a "
                                "MASS/SPRING1/SPRING2 element")
            et, enodes, where = discrete[e]
            if e in assigned:
                raise MeshError(f"{card.where()}: element {e} already has a property ({assigned[e]})")
            assigned[e] = card.where()
            for i in enodes:
                if i not in nodes:
                    raise MeshError(f"{where}: {et} element {e} refers to undefined node {i}")
            if card.name == "MASS":
                if et != "MASS":
                    raise MeshError(f"{card.where()}: *MASS on {et} element {e}")
                if enodes[0] in rot_nodes:
                    raise MeshError(f"{card.where()}: *MASS on ROT NODE {enodes[0]} is not supported")
                deck.masses.append(MassCard(enodes[0], vals[0] * fm))
                continue
            dofs, k = vals
            if et not in ("SPRING1", "SPRING2") or len(dofs) != len(enodes):
                raise MeshError(f"{card.where()}: *SPRING with {len(dofs)} DOF(s) on {et} element {e}")
            on_rot = [i in rot_nodes for i in enodes]
            if len(set(on_rot)) != 1:
                raise MeshError(f"{card.where()}: spring element {e} joins a ROT NODE (rotation) to a "
                                "translation")
            f = fkr if on_rot[0] else fk
            deck.springs.append(SpringCard(enodes[0], dofs[0], enodes[1] if len(enodes) > 1 else None,
                                           dofs[1] if len(dofs) > 1 else None, k * f, card.where()))
    missing = [e for e in discrete if e not in assigned]
    if missing:
        et, _, where = discrete[missing[0]]
        raise MeshError(f"{where}: {et} element {missing[0]} has no *{'MASS' if et == 'MASS' else 'SPRING'}")


def check_normals(normals: list, element_of, coords: np.ndarray, nodes: IdIndex) -> None:
    """Each ``*NORMAL`` line within :data:`NORMAL_TOL_DEG` of its element's facet normal.

    ``element_of(eid)`` gives ``(kind, deck node ids)`` or None; ``coords`` (N, 3) deck units.
    """
    for e, n, v, where in normals:
        el = element_of(e)
        if el is None or el[0] not in ("tri3", "quad4"):
            raise MeshError(f"{where}: *NORMAL on element {e}, which is no S3/S4 shell")
        kind, conn = el
        if n not in conn:
            raise MeshError(f"{where}: *NORMAL: node {n} is not a node of element {e}")
        P = coords[nodes.find(np.asarray(conn))]
        g = np.cross(P[2] - P[0], P[-1] - P[1]) if kind == "quad4" else np.cross(P[1] - P[0], P[2] - P[0])
        cosang = float(g @ v) / max(np.linalg.norm(g) * np.linalg.norm(v), 1e-300)
        ang = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0)))
        if ang > NORMAL_TOL_DEG:
            raise MeshError(f"{where}: *NORMAL of element {e} at node {n} is {ang:.2f} deg off the "
                            f"element normal; only tilts up to {NORMAL_TOL_DEG} deg (CalculiX knots) "
                            "are accepted")
