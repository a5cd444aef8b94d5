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
from ..cards import LinearConstraintCard
from ..mesh import DeckCards
from .tokens import Card, to_float, to_int

__all__ = ["MassCard", "SpringCard", "RigidBodyCard", "AbaqusDeckCards", "DISCRETE_TYPES",
           "DISCRETE_UNITS", "NORMAL_TOL_DEG", "resolve_discrete", "resolve_distributing", "resolve_couplings",
           "check_normals", "HANDLERS"]

#: discrete element types -> number of nodes
DISCRETE_TYPES = {"MASS": 1, "SPRING1": 1, "SPRING2": 2, "DCOUP3D": 1}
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
    missing = [e for e in discrete if e not in assigned and discrete[e][0] != "DCOUP3D"]
    if missing:
        et, _, where = discrete[missing[0]]
        raise MeshError(f"{where}: {et} element {missing[0]} has no *{'MASS' if et == 'MASS' else 'SPRING'}")


def resolve_distributing(deck: AbaqusDeckCards, couplings: list, discrete: dict, elsets, node_sets: dict,
                         nodes: IdIndex) -> int:
    """CalculiX's ``*DISTRIBUTING COUPLING`` (a DCOUP3D element's node is the reference node):
    for each direction d, ``(sum w_i) u_ref,d = sum w_i u_i,d`` over the listed nodes - the
    weighted mean of their translations, wherever the reference node lies (CalculiX manual,
    *DISTRIBUTING COUPLING; rotations are not coupled). Written as linear constraints with the
    first node dependent (CalculiX's order), so a ``*BOUNDARY`` on the reference node acts on
    the mean. Returns the number of couplings."""
    used: dict[int, str] = {}
    names = {k.upper(): v for k, v in node_sets.items()}
    for card, elset, rows in couplings:
        ids = elsets.get(elset)
        if ids is None:
            raise MeshError(f"{card.where()}: *DISTRIBUTING COUPLING: undefined element set {elset!r}")
        ids = list(dict.fromkeys(ids))
        if len(ids) != 1 or ids[0] not in discrete or discrete[ids[0]][0] != "DCOUP3D":
            raise MeshError(f"{card.where()}: *DISTRIBUTING COUPLING: the set {elset!r} must hold exactly one "
                            "DCOUP3D element")
        e = ids[0]
        if e in used:
            raise MeshError(f"{card.where()}: DCOUP3D element {e} already used by the coupling at {used[e]}")
        used[e] = card.where()
        ref = discrete[e][1][0]
        if ref not in nodes:
            raise MeshError(f"{discrete[e][2]}: DCOUP3D element {e} refers to undefined node {ref}")
        weight: dict[int, float] = {}
        for target, w, k in rows:
            if target.upper() in names:
                members = nodes.ids[names[target.upper()]].tolist()
            elif target.lstrip("+-").isdigit() and int(target) in nodes:
                members = [int(target)]
            else:
                raise MeshError(f"{card.where(k)}: *DISTRIBUTING COUPLING: undefined node or node set {target!r}")
            for n_ in members:
                weight[n_] = weight.get(n_, 0.0) + w
        if ref in weight:
            raise MeshError(f"{card.where()}: *DISTRIBUTING COUPLING: the reference node {ref} is one of its nodes")
        framed = [n_ for n_ in [ref, *weight] if n_ in deck.node_frames]
        if framed:
            raise MeshError(f"{card.where()}: *DISTRIBUTING COUPLING on node {framed[0]} with a *TRANSFORM "
                            "frame is not supported")
        first, *rest = weight.items()
        total = sum(weight.values())
        for d in range(3):  # u_first = (total u_ref - sum_rest w u) / w_first
            deck.constraints.append(LinearConstraintCard(
                (first[0], d), [(ref, d, total / first[1]), *[(n_, d, -w / first[1]) for n_, w in rest]],
                card.where()))
    unused = [e for e, v in discrete.items() if v[0] == "DCOUP3D" and e not in used]
    if unused:
        raise MeshError(f"{discrete[unused[0]][2]}: DCOUP3D element {unused[0]} has no *DISTRIBUTING COUPLING")
    return len(couplings)


def distributing_coupling(st, card: Card) -> None:
    """``*DISTRIBUTING COUPLING, ELSET=``: ``node or node set, weight`` lines (weights > 0)."""
    bad = set(card.params) - {"ELSET"}
    if bad or not card.params.get("ELSET"):
        raise MeshError(f"{card.where()}: *DISTRIBUTING COUPLING needs ELSET= (of one DCOUP3D element) and "
                        "nothing else")
    rows = []
    for k, row in enumerate(card.data):
        toks = [t for t in row if t]
        if len(toks) != 2:
            raise MeshError(f"{card.where(k)}: *DISTRIBUTING COUPLING: expected 'node or node set, weight'")
        w = to_float(toks[1], card, k, "weight")
        if not w > 0:
            raise MeshError(f"{card.where(k)}: *DISTRIBUTING COUPLING: weights must be > 0")
        rows.append((toks[0], w, k))
    if not rows:
        raise MeshError(f"{card.where()}: *DISTRIBUTING COUPLING without nodes")
    st.distributing.append((card, card.params["ELSET"], rows))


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


# -- card handlers (state: meshes.abaqus.state.DeckState) -----------------------------------
def discrete_elements(st, card: Card, et: str) -> None:
    nn = DISCRETE_TYPES[et]
    ids_here = []
    for k, row in enumerate(card.data):
        toks = [t for t in row if t != ""]
        if len(toks) != nn + 1:
            raise MeshError(f"{card.where(k)}: *ELEMENT TYPE={et}: expected id and {nn} node(s)")
        eid = to_int(toks[0], card, k, "element id")
        if eid in st.discrete:
            raise MeshError(f"{card.where(k)}: element {eid} defined twice")
        st.discrete[eid] = (et, [to_int(t, card, k, "node id") for t in toks[1:]], card.where(k))
        ids_here.append(eid)
    if "ELSET" in card.params:
        st.elsets.add(card.params["ELSET"], ids_here)


def mass_or_spring(st, card: Card) -> None:
    """``*MASS, ELSET=`` (mass) / ``*SPRING, ELSET=`` (DOF line, stiffness line)."""
    nm = card.name
    bad = set(card.params) - {"ELSET"}
    if bad:
        raise MeshError(f"{card.where()}: *{nm} parameter(s) {sorted(bad)} not supported "
                        "(linear, global-frame properties only)")
    if not card.params.get("ELSET"):
        raise MeshError(f"{card.where()}: *{nm} without ELSET=")
    rows = [[t for t in r if t] for r in card.data]
    if nm == "MASS":
        if len(rows) != 1 or len(rows[0]) != 1:
            raise MeshError(f"{card.where()}: *MASS: expected one data line 'mass'")
        vals = [to_float(rows[0][0], card, 0, "mass")]
    else:
        if len(rows) != 2 or not 1 <= len(rows[0]) <= 2 or len(rows[1]) not in (1, 2):
            raise MeshError(f"{card.where()}: *SPRING: expected a DOF line and one "
                            "'stiffness' line (temperature-dependent data is not supported)")
        dofs = [to_int(t, card, 0, "DOF") for t in rows[0]]
        if any(not 1 <= d <= 3 for d in dofs):
            raise MeshError(f"{card.where(0)}: *SPRING: DOFs {dofs} not within 1..3 (CalculiX "
                            "springs act on translations; a rotation is a ROT NODE's translation)")
        vals = [dofs, to_float(rows[1][0], card, 1, "stiffness")]
    st.discrete_props.append((card, card.params["ELSET"], vals))


def equation(st, card: Card) -> None:
    """``*EQUATION``: number of terms, then ``node, dof, coefficient`` triples."""
    if card.params:
        raise MeshError(f"{card.where()}: *EQUATION parameter(s) {sorted(card.params)} not supported")
    k = 0
    while k < len(card.data):
        toks = [t for t in card.data[k] if t]
        if len(toks) != 1:
            raise MeshError(f"{card.where(k)}: *EQUATION: expected the number of terms")
        nt, start = to_int(toks[0], card, k, "number of terms"), k
        if nt < 2:
            raise MeshError(f"{card.where(k)}: *EQUATION needs at least 2 terms")
        vals: list[str] = []
        k += 1
        while len(vals) < 3 * nt and k < len(card.data):
            vals += [t for t in card.data[k] if t]
            k += 1
        if len(vals) != 3 * nt:
            raise MeshError(f"{card.where(start)}: *EQUATION: expected {nt} terms 'node, dof, coefficient'")
        terms = [(to_int(vals[3 * j], card, start, "node id"), to_int(vals[3 * j + 1], card, start, "DOF"),
                  to_float(vals[3 * j + 2], card, start, "coefficient")) for j in range(nt)]
        for _, d_, _ in terms:
            if not 1 <= d_ <= 6:
                raise MeshError(f"{card.where(start)}: *EQUATION: DOF {d_} not within 1..6")
        if _rigid_link_shape(terms):  # write_abaqus's rigid links: fem.deck_abaqus maps them to rigid bodies
            st.deck.equations.append((terms, card.where(start)))
        else:
            st.deck.constraints.append(_linear_constraint(terms, st.length, card.where(start)))


def _rigid_link_shape(terms: list[tuple[int, int, float]]) -> bool:
    """The shapes of the rigid-link equations :func:`meshes.abaqus.write_abaqus` writes: a
    rotation equal to another node's (2 terms, DOFs 4-6), or ``u_s,d - u_m,d - (theta x r)_d``
    with theta the translations of a ROT NODE or the rotations of ``m`` (4 terms)."""
    (s_, d, c), *rest = terms
    if c == 0 or rest[0][2] != -c:
        return False
    if len(terms) == 2:
        return 4 <= d <= 6 and rest[0][1] == d and rest[0][0] != s_
    if len(terms) != 4 or not 1 <= d <= 3 or rest[0][1] != d or rest[1][1] == rest[2][1]:
        return False
    on_rot = rest[1][0] == rest[2][0] and rest[1][0] not in (s_, rest[0][0]) and all(1 <= t[1] <= 3 for t in rest[1:])
    on_knot = rest[1][0] == rest[2][0] == rest[0][0] and all(4 <= t[1] <= 6 for t in rest[1:])
    return on_rot or on_knot


def _linear_constraint(terms: list[tuple[int, int, float]], length: float, where: str) -> LinearConstraintCard:
    """Abaqus' ``sum c_i u_i = 0`` with the first term's DOF eliminated (as Abaqus and CalculiX
    do): ``u_0 = -sum_{i>0} (c_i / c_0) u_i``, DOFs in the nodes' frames; a rotation's coefficient
    in an equation for a translation (and the reverse) carries the deck's length unit."""
    (n0, d0, c0), *rest = terms
    if c0 == 0:
        raise MeshError(f"{where}: *EQUATION: the first coefficient (its dependent DOF) must not be 0")
    out = []
    for n, d, c in rest:
        f = -c / c0
        if d0 <= 3 < d:
            f *= length  # m per rad
        elif d <= 3 < d0:
            f /= length
        out.append((n, d - 1, f))
    return LinearConstraintCard((n0, d0 - 1), out, where)


def normal(st, card: Card) -> None:
    """``*NORMAL``: ``element, node, nx, ny, nz`` (checked against the facets later)."""
    if card.params:
        raise MeshError(f"{card.where()}: *NORMAL parameter(s) {sorted(card.params)} not supported")
    for k, row in enumerate(card.data):
        toks = [t for t in row if t]
        if len(toks) != 5:
            raise MeshError(f"{card.where(k)}: *NORMAL: expected 'element, node, nx, ny, nz'")
        st.normals.append((to_int(toks[0], card, k, "element id"), to_int(toks[1], card, k, "node id"),
                           np.array([to_float(t, card, k, "normal component") for t in toks[2:]]),
                           card.where(k)))


def rigid_body(st, card: Card) -> None:
    """``*RIGID BODY, NSET=, REF NODE= [, ROT NODE=]``."""
    bad = set(card.params) - {"NSET", "REF NODE", "ROT NODE"}
    if bad:
        raise MeshError(f"{card.where()}: *RIGID BODY parameter(s) {sorted(bad)} not supported "
                        "(use NSET=, REF NODE=, ROT NODE=)")
    if not card.params.get("NSET") or not card.params.get("REF NODE"):
        raise MeshError(f"{card.where()}: *RIGID BODY needs NSET= and REF NODE=")
    members = st.nsets.get(card.params["NSET"])
    if members is None:
        raise MeshError(f"{card.where()}: *RIGID BODY: unknown node set {card.params['NSET']!r}")
    ref = to_int(card.params["REF NODE"], card, None, "REF NODE")
    rot = to_int(card.params["ROT NODE"], card, None, "ROT NODE") if card.params.get("ROT NODE") else None
    st.deck.rigid_bodies.append(RigidBodyCard([i for i in dict.fromkeys(members) if i != ref], ref, rot,
                                              card.where()))




def surface(st, card: Card) -> None:
    """``*SURFACE, NAME= [, TYPE=NODE|ELEMENT]``: kept for the couplings that use it (a surface no
    coupling uses cannot change the modes: noted)."""
    name = card.params.get("NAME")
    if not name:
        raise MeshError(f"{card.where()}: *SURFACE needs NAME=")
    rows = [[t for t in r if t] for r in card.data]
    st.surfaces[name.upper()] = (card.params.get("TYPE", "ELEMENT").upper(), rows, card.where())


def _dofs(toks: list[str], card: Card, k: int | None) -> tuple[int, ...]:
    """``first[, last]`` (1..6) -> 0-based DOFs; none given: all six."""
    if not toks:
        return tuple(range(6))
    a = to_int(toks[0], card, k, "first DOF")
    b = to_int(toks[1], card, k, "last DOF") if len(toks) > 1 and toks[1] else a
    if not 1 <= a <= b <= 6:
        raise MeshError(f"{card.where(k)}: *{card.name}: DOFs {a}..{b} not within 1..6")
    return tuple(range(a - 1, b))


def _ref(card: Card) -> int | str:
    """REF NODE=: a node id, or a node set of one node (as Abaqus/CAE writes it)."""
    text = card.params["REF NODE"].strip()
    return to_int(text, card, None, "REF NODE") if text.lstrip("+-").isdigit() else text


def kinematic_coupling(st, card: Card) -> None:
    """``*KINEMATIC COUPLING, REF NODE=``: ``node or node set, first DOF[, last DOF]`` - the
    listed DOFs of the nodes follow the reference node rigidly (as an RBE2)."""
    bad = set(card.params) - {"REF NODE"}
    if bad or not card.params.get("REF NODE"):
        raise MeshError(f"{card.where()}: *KINEMATIC COUPLING needs REF NODE= (ORIENTATION= is not supported)")
    ref = _ref(card)
    targets = []
    for k, row in enumerate(card.data):
        toks = [t for t in row if t]
        if not 2 <= len(toks) <= 3:
            raise MeshError(f"{card.where(k)}: *KINEMATIC COUPLING: expected 'node or node set, first[, last]'")
        targets.append((toks[0], _dofs(toks[1:], card, k)))
    if not targets:
        raise MeshError(f"{card.where()}: *KINEMATIC COUPLING without nodes")
    st.couplings.append((card.where(), ref, targets))


def coupling(st, card: Card) -> None:
    """``*COUPLING, CONSTRAINT NAME=, REF NODE=, SURFACE=`` followed by ``*KINEMATIC``."""
    if st.open_coupling is not None:
        raise MeshError(f"{st.open_coupling[0].where()}: *COUPLING without *KINEMATIC or *DISTRIBUTING")
    bad = set(card.params) - {"CONSTRAINT NAME", "REF NODE", "SURFACE"}
    if bad:
        raise MeshError(f"{card.where()}: *COUPLING parameter(s) {sorted(bad)} not supported (ORIENTATION=, "
                        "INFLUENCE RADIUS=)")
    if not card.params.get("REF NODE") or not card.params.get("SURFACE"):
        raise MeshError(f"{card.where()}: *COUPLING needs REF NODE= and SURFACE=")
    st.open_coupling = (card, _ref(card), card.params["SURFACE"])


def kinematic(st, card: Card) -> None:
    """``*KINEMATIC`` after ``*COUPLING``: ``first[, last]`` lines (none: all six DOFs)."""
    if st.open_coupling is None:
        raise MeshError(f"{card.where()}: *KINEMATIC without a *COUPLING before it")
    cpl, ref, surf = st.open_coupling
    st.open_coupling = None
    dofs: set[int] = set()
    for k, row in enumerate(card.data):
        dofs.update(_dofs([t for t in row if t], card, k))
    st.couplings.append((cpl.where(), ref, [("@" + surf, tuple(sorted(dofs)) if card.data else tuple(range(6)))]))


def distributing(st, card: Card) -> None:
    raise MeshError(f"{card.where()}: *COUPLING with *DISTRIBUTING is not supported (CalculiX's form is: "
                    "*DISTRIBUTING COUPLING with a DCOUP3D element)")


#: shell edges of Abaqus' element surfaces (``E1``..``E4``): 0-based node positions per element
#: type family (corners, then the mid-side node of quadratic elements)
_EDGES = {4: ((0, 1), (1, 2), (2, 3), (3, 0)), 3: ((0, 1), (1, 2), (2, 0))}


def _face_nodes(rows: list, st, parents: list, where: str) -> list[int]:
    """Nodes of an element-based ``*SURFACE`` on shells: ``element or element set, SPOS|SNEG|E1..E4``
    (faces: all the element's nodes; edges: that edge's corner and mid-side nodes)."""
    by_id = {}
    for ids, conn, typ in parents:
        for k, e in enumerate(ids.tolist()):
            by_id[e] = (conn[k], typ)
    out: list[int] = []
    for r in rows:
        if len(r) != 2:
            raise MeshError(f"{where}: element *SURFACE line {r!r}: expected 'element or element set, face'")
        ids = st.elsets.get(r[0])
        if ids is None:
            if not r[0].lstrip("+-").isdigit():
                raise MeshError(f"{where}: element *SURFACE: undefined element set {r[0]!r}")
            ids = [int(r[0])]
        face = r[1].upper()
        for e in ids:
            if e not in by_id:
                raise MeshError(f"{where}: element *SURFACE: undefined element {e}")
            conn, typ = by_id[e]
            if not typ.startswith(("S", "US3")) or typ.startswith("SPRING"):
                raise MeshError(f"{where}: element *SURFACE on a {typ} element is not supported in a coupling "
                                "(shell faces and edges only)")
            corners = 4 if typ.startswith(("S4", "S8", "S9")) else 3
            if face in ("SPOS", "SNEG"):
                out.extend(conn.tolist())
            elif face in {f"E{i + 1}" for i in range(corners)}:
                i = int(face[1:]) - 1
                out.extend(int(conn[j]) for j in _EDGES[corners][i])
                if len(conn) > corners + i:  # the edge's mid-side node of a quadratic element
                    out.append(int(conn[corners + i]))
            else:
                raise MeshError(f"{where}: element *SURFACE face {r[1]!r} of a shell is not supported "
                                f"(SPOS, SNEG, E1..E{corners})")
    return out


def resolve_couplings(st, deck: AbaqusDeckCards, nodes: IdIndex, parents: list | None = None) -> int:
    """Kinematic couplings -> rigid links (:class:`RigidCard`, one per DOF set); returns how many
    couplings. Surfaces: node-based (``TYPE=NODE``) or element-based on shells (faces SPOS/SNEG,
    edges E1..E4; ``parents`` = (ids, connectivity, type) of the deck's element blocks)."""
    from ..cards import RigidCard

    if st.open_coupling is not None:
        raise MeshError(f"{st.open_coupling[0].where()}: *COUPLING without *KINEMATIC or *DISTRIBUTING")
    used = set()
    for where, ref, targets in st.couplings:
        if isinstance(ref, str):
            ids = st.nsets.get(ref)
            if ids is None or len(set(ids)) != 1:
                raise MeshError(f"{where}: coupling REF NODE={ref}: " + ("undefined node set" if ids is None else
                                f"the set holds {len(set(ids))} nodes, not one"))
            ref = ids[0]
        if ref not in nodes:
            raise MeshError(f"{where}: coupling reference node {ref} is not defined")
        groups: dict[tuple[int, ...], list[int]] = {}
        for target, dofs in targets:
            if target.startswith("@"):
                key = target[1:].upper()
                if key not in st.surfaces:
                    raise MeshError(f"{where}: *COUPLING: undefined surface {target[1:]!r}")
                typ, rows, swhere = st.surfaces[key]
                if typ not in ("NODE", "ELEMENT"):
                    raise MeshError(f"{swhere}: *SURFACE, TYPE={typ} in a coupling is not supported (NODE, ELEMENT)")
                used.add(key)
                members = ([m for r in rows for m in _members(st, r[0], where)] if typ == "NODE"
                           else _face_nodes(rows, st, parents or [], swhere))
            else:
                members = _members(st, target, where)
            groups.setdefault(dofs, []).extend(members)
        for dofs, members in groups.items():
            slaves = [n for n in dict.fromkeys(members) if n != ref]
            bad = [n for n in slaves if n not in nodes]
            if bad:
                raise MeshError(f"{where}: coupling node {bad[0]} is not defined")
            framed = [n for n in [ref, *slaves] if n in deck.node_frames]
            if framed:
                raise MeshError(f"{where}: a coupling on node {framed[0]} with a *TRANSFORM frame is not supported")
            deck.rigid.append(RigidCard(ref, slaves, dofs, where))
    for key in st.surfaces:
        if key not in used:
            st.note_skip("*SURFACE")
    return len(st.couplings)


def _members(st, target: str, where: str) -> list[int]:
    ids = st.nsets.get(target)
    if ids is not None:
        return ids
    if target.lstrip("+-").isdigit():
        return [int(target)]
    raise MeshError(f"{where}: coupling: undefined node or node set {target!r}")


HANDLERS = {"MASS": mass_or_spring, "SPRING": mass_or_spring, "EQUATION": equation, "NORMAL": normal,
            "RIGID BODY": rigid_body, "DISTRIBUTING COUPLING": distributing_coupling, "SURFACE": surface,
            "KINEMATIC COUPLING": kinematic_coupling, "COUPLING": coupling, "KINEMATIC": kinematic,
            "DISTRIBUTING": distributing}
