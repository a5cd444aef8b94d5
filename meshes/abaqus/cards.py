"""One handler per Abaqus/CalculiX card, from the dispatch table :data:`HANDLERS`.

Each handler ``handler(state, card)`` reads one :class:`~.tokens.Card` into the
:class:`~.state.DeckState`; every data problem is a :class:`~meshes.errors.MeshError` naming
``file:line`` and the card. A card without a handler is refused by :func:`dispatch`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import MeshError
from ..mesh import BoundaryCard, Material, ShellSectionCard
from .discrete import DISCRETE_TYPES, RigidBodyCard
from .state import CELL_NODES, DeckState, ElementBlock
from .tokens import MAX_ID, Card, isnum, numeric_table, set_members, to_float, to_int

__all__ = ["HANDLERS", "ELEMENT_TYPES", "dispatch"]

#: Abaqus element type -> project cell kind.
ELEMENT_TYPES: dict[str, str] = {"S3": "tri3", "S3R": "tri3", "S4": "quad4", "S4R": "quad4", "B31": "line2"}
_REJECTED = {
    "S6": "6-node triangular shell", "S8": "8-node shell", "S8R": "8-node shell",
    "S9R5": "9-node shell", "STRI3": "thin triangular shell", "STRI65": "6-node triangular shell",
    "S4R5": "4-node shell with 5 DOFs", "B32": "3-node beam", "B31H": "hybrid beam",
}
_OUTPUT_CARDS = ("NODE FILE", "EL FILE", "NODE PRINT", "EL PRINT", "OUTPUT", "NODE OUTPUT",
                 "ELEMENT OUTPUT", "CONTACT FILE", "CONTACT PRINT")

Handler = Callable[[DeckState, Card], None]


def _tokens(row: list[str]) -> list[str]:
    return [t for t in row if t != ""]


def _integral(a: np.ndarray) -> bool:
    return bool(np.all(a == np.round(a)) and np.all(np.abs(a) <= MAX_ID))


def heading(st: DeckState, card: Card) -> None:
    """``*HEADING``: the title, ignored."""


def node(st: DeckState, card: Card) -> None:
    """``*NODE [, NSET=]``: ``id, x, y[, z]``."""
    table = numeric_table(card, 4)
    if table is not None and _integral(table[:, 0]):
        ids, xyz = table[:, 0].astype(np.int64), table[:, 1:]
    else:
        ids_l, xyz_l = [], []
        for k, row in enumerate(card.data):
            toks = _tokens(row)
            if len(toks) < 3 or len(toks) > 4:
                raise MeshError(f"{card.where(k)}: *NODE: expected 'id, x, y[, z]', got {','.join(row)!r}")
            ids_l.append(to_int(toks[0], card, k, "node id"))
            xyz_l.append([to_float(t, card, k, "coordinate") for t in toks[1:]] + [0.0] * (4 - len(toks)))
        ids, xyz = np.asarray(ids_l, dtype=np.int64), np.asarray(xyz_l, dtype=float).reshape(-1, 3)
    st.node_ids.append(ids)
    st.coords.append(xyz)
    st.node_cards.append(card)
    if "NSET" in card.params:
        st.nsets.add(card.params["NSET"], ids.tolist())


def element(st: DeckState, card: Card) -> None:
    """``*ELEMENT, TYPE= [, ELSET=]``: shells, beams and discrete elements."""
    et = card.params.get("TYPE", "").upper()
    if not et:
        raise MeshError(f"{card.where()}: *ELEMENT without TYPE=")
    if et in DISCRETE_TYPES:
        _discrete_elements(st, card, et)
        return
    if et not in ELEMENT_TYPES:
        what = _REJECTED.get(et)
        hint = f" ({what})" if what else ""
        raise MeshError(f"{card.where()}: element type {et}{hint} is not supported; "
                        f"use {', '.join(ELEMENT_TYPES)}")
    kind = ELEMENT_TYPES[et]
    nn = CELL_NODES[kind]
    table = numeric_table(card, nn + 1)
    if table is not None and _integral(table):
        ids, conn = table[:, 0].astype(np.int64), table[:, 1:].astype(np.int64)
        rows = np.arange(len(ids))
    else:
        ids, conn, rows = _element_rows(card, et, nn)
    st.elements.append(ElementBlock(kind, ids, conn, card, rows))
    if "ELSET" in card.params:
        st.elsets.add(card.params["ELSET"], ids.tolist())


def _element_rows(card: Card, et: str, nn: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Elements line by line, with continuation lines (an element may span several)."""
    ids, conn, rows = [], [], []
    pending: list[str] = []
    start = 0
    for k, row in enumerate(card.data):
        if not pending:
            start = k
        pending.extend(_tokens(row))
        if len(pending) < nn + 1:
            continue  # continuation line
        if len(pending) > nn + 1:
            raise MeshError(f"{card.where(start)}: *ELEMENT TYPE={et}: expected id and "
                            f"{nn} nodes, got {len(pending) - 1} nodes")
        ids.append(to_int(pending[0], card, start, "element id"))
        conn.append([to_int(t, card, start, "node id") for t in pending[1:]])
        rows.append(start)
        pending = []
    if pending:
        raise MeshError(f"{card.where(start)}: *ELEMENT: incomplete element {pending!r}")
    return (np.asarray(ids, dtype=np.int64), np.asarray(conn, dtype=np.int64).reshape(-1, nn),
            np.asarray(rows, dtype=np.int64))


def _discrete_elements(st: DeckState, card: Card, et: str) -> None:
    nn = DISCRETE_TYPES[et]
    ids_here = []
    for k, row in enumerate(card.data):
        toks = _tokens(row)
        if len(toks) != nn + 1:
            raise MeshError(f"{card.where(k)}: *ELEMENT TYPE={et}: expected id and {nn} node(s)")
        eid = to_int(toks[0], card, k, "element id")
        if eid in st.discrete:
            raise MeshError(f"{card.where(k)}: element {eid} defined twice")
        st.discrete[eid] = (et, [to_int(t, card, k, "node id") for t in toks[1:]], card.where(k))
        ids_here.append(eid)
    if "ELSET" in card.params:
        st.elsets.add(card.params["ELSET"], ids_here)


def node_or_element_set(st: DeckState, card: Card) -> None:
    """``*NSET, NSET=`` / ``*ELSET, ELSET=``: ids, set names, ``GENERATE``."""
    nm = card.name
    sets, what = (st.nsets, "node") if nm == "NSET" else (st.elsets, "element")
    name = card.params.get(nm)
    if not name:
        raise MeshError(f"{card.where()}: *{nm} without {nm}=")
    sets.add(name, set_members(card, sets, what))


def material(st: DeckState, card: Card) -> None:
    """``*MATERIAL, NAME=``: opens a material for ``*ELASTIC``/``*DENSITY``."""
    name = card.params.get("NAME")
    if not name:
        raise MeshError(f"{card.where()}: *MATERIAL without NAME=")
    st.material = Material(name=name, E=np.nan, nu=np.nan, rho=np.nan)
    st.deck.materials[name.upper()] = st.material


def _material_line(st: DeckState, card: Card) -> list[str]:
    if st.material is None:
        raise MeshError(f"{card.where()}: *{card.name} outside a *MATERIAL")
    if len(card.data) != 1:
        raise MeshError(f"{card.where()}: *{card.name}: exactly one data line expected "
                        "(temperature-dependent data is not supported)")
    return [t for t in card.data[0] if t]


def elastic(st: DeckState, card: Card) -> None:
    """``*ELASTIC`` (isotropic): ``E, nu``."""
    toks = _material_line(st, card)
    typ = card.params.get("TYPE", "ISOTROPIC").upper()
    if typ != "ISOTROPIC":
        raise MeshError(f"{card.where()}: *ELASTIC, TYPE={typ} is not supported (isotropic only)")
    if len(toks) not in (2, 3):
        raise MeshError(f"{card.where(0)}: *ELASTIC: expected 'E, nu'")
    st.material.E = to_float(toks[0], card, 0, "E") * st.stress
    st.material.nu = to_float(toks[1], card, 0, "nu")


def density(st: DeckState, card: Card) -> None:
    """``*DENSITY``: ``rho``."""
    toks = _material_line(st, card)
    if len(toks) not in (1, 2):
        raise MeshError(f"{card.where(0)}: *DENSITY: expected 'rho'")
    st.material.rho = to_float(toks[0], card, 0, "density") * st.density


def shell_section(st: DeckState, card: Card) -> None:
    """``*SHELL SECTION, ELSET=, MATERIAL= [, OFFSET=]``: thickness line."""
    bad = set(card.params) - {"ELSET", "MATERIAL", "OFFSET", "SECTION INTEGRATION"}
    if bad:
        raise MeshError(f"{card.where()}: *SHELL SECTION parameter(s) {sorted(bad)} not supported")
    if "ELSET" not in card.params or "MATERIAL" not in card.params:
        raise MeshError(f"{card.where()}: *SHELL SECTION needs ELSET= and MATERIAL=")
    if len(card.data) < 1:
        raise MeshError(f"{card.where()}: *SHELL SECTION: missing thickness line")
    toks = [t for t in card.data[0] if t]
    t = to_float(toks[0], card, 0, "thickness") * st.length
    off_text = card.params.get("OFFSET", "0")
    off = float(off_text) if isnum(off_text) else {"SNEG": -0.5, "SPOS": 0.5}.get(off_text.upper())
    if off is None:
        raise MeshError(f"{card.where()}: *SHELL SECTION OFFSET={card.params['OFFSET']!r} not understood")
    st.deck.shell_sections.append(ShellSectionCard(card.params["ELSET"], card.params["MATERIAL"], t, off))


def boundary(st: DeckState, card: Card) -> None:
    """``*BOUNDARY``: ``node|set, first[, last[, value]]`` or ``ENCASTRE``/``PINNED``."""
    bad = set(card.params) - {"OP"}
    if bad or card.params.get("OP", "MOD").upper() != "MOD":
        raise MeshError(f"{card.where()}: *BOUNDARY parameters {sorted(card.params)} not supported")
    for k, row in enumerate(card.data):
        toks = [t for t in row if t]
        if len(toks) < 2 or len(toks) > 4:
            raise MeshError(f"{card.where(k)}: *BOUNDARY: expected 'node|set, first[, last[, value]]'")
        tgt = toks[0]
        try:
            target = f"#{int(tgt)}"
        except ValueError:
            target = tgt
        word = toks[1].upper()
        if word in ("ENCASTRE", "PINNED"):
            a, b, v = 1, 6 if word == "ENCASTRE" else 3, 0.0
        elif not isnum(toks[1]):
            raise MeshError(f"{card.where(k)}: *BOUNDARY type {toks[1]!r} not supported "
                            "(use DOF numbers, ENCASTRE or PINNED)")
        else:
            a = to_int(toks[1], card, k, "first DOF")
            b = to_int(toks[2], card, k, "last DOF") if len(toks) >= 3 and toks[2] else a
            v = to_float(toks[3], card, k, "value") if len(toks) == 4 else 0.0
            if not (1 <= a <= b <= 6):
                raise MeshError(f"{card.where(k)}: *BOUNDARY: DOFs {a}..{b} not within 1..6")
            if a <= 3 and v != 0.0:
                v *= st.length
        st.deck.boundaries.append(BoundaryCard(target, a, b, v))


def step(st: DeckState, card: Card) -> None:
    """``*STEP [, PERTURBATION, NAME=, INC=]`` (linear: no NLGEOM)."""
    if st.in_step:
        raise MeshError(f"{card.where()}: *STEP inside a step (missing *END STEP)")
    bad = set(card.params) - {"PERTURBATION", "NAME", "NLGEOM", "INC"}
    if bad:
        raise MeshError(f"{card.where()}: *STEP parameter(s) {sorted(bad)} not supported")
    if card.params.get("NLGEOM", "NO").upper() not in ("NO", ""):
        raise MeshError(f"{card.where()}: *STEP, NLGEOM is not supported (linear modal analysis)")
    st.in_step = True


def end_step(st: DeckState, card: Card) -> None:
    """``*END STEP``."""
    if not st.in_step:
        raise MeshError(f"{card.where()}: *END STEP without *STEP")
    st.in_step = False


def frequency(st: DeckState, card: Card) -> None:
    """``*FREQUENCY``: ``n[, f_min[, f_max]]`` (Hz), one per deck."""
    if not st.in_step:
        raise MeshError(f"{card.where()}: *FREQUENCY outside a *STEP")
    st.n_frequency += 1
    if st.n_frequency > 1:
        raise MeshError(f"{card.where()}: only one *FREQUENCY step is supported")
    bad = set(card.params) - {"SOLVER", "STORAGE", "EIGENSOLVER", "NORMALIZATION", "GLOBAL", "CYCMPC"}
    if bad:
        raise MeshError(f"{card.where()}: *FREQUENCY parameter(s) {sorted(bad)} not supported")
    if not card.data:
        raise MeshError(f"{card.where()}: *FREQUENCY: missing data line (number of modes)")
    toks = card.data[0]
    cnt = to_int(toks[0], card, 0, "number of modes") if toks and toks[0] else None
    if cnt is not None and cnt < 1:
        raise MeshError(f"{card.where(0)}: *FREQUENCY: number of modes must be >= 1")
    lo = to_float(toks[1], card, 0, "lower frequency") if len(toks) > 1 and toks[1] else None
    hi = to_float(toks[2], card, 0, "upper frequency") if len(toks) > 2 and toks[2] else None
    if len(toks) > 3 and any(toks[3:]):
        st.notes.append(f"{card.where(0)}: *FREQUENCY shift/block entries ignored (solver settings)")
    st.deck.frequency = cnt
    if lo is not None or hi is not None:
        if lo is not None and hi is not None and hi <= lo:
            raise MeshError(f"{card.where(0)}: *FREQUENCY: upper frequency {hi} <= lower {lo}")
        st.deck.frequency_band = (lo, hi)


def mass_or_spring(st: DeckState, card: Card) -> None:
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


def equation(st: DeckState, card: Card) -> None:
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
        st.deck.equations.append((terms, card.where(start)))


def normal(st: DeckState, card: Card) -> None:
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


def rigid_body(st: DeckState, card: Card) -> None:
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


def output_request(st: DeckState, card: Card) -> None:
    """Output requests (``*NODE FILE``, ``*EL PRINT``, ...): accepted, ignored."""


HANDLERS: dict[str, Handler] = {
    "HEADING": heading,
    "NODE": node,
    "ELEMENT": element,
    "NSET": node_or_element_set,
    "ELSET": node_or_element_set,
    "MATERIAL": material,
    "ELASTIC": elastic,
    "DENSITY": density,
    "SHELL SECTION": shell_section,
    "BOUNDARY": boundary,
    "STEP": step,
    "END STEP": end_step,
    "FREQUENCY": frequency,
    "MASS": mass_or_spring,
    "SPRING": mass_or_spring,
    "EQUATION": equation,
    "NORMAL": normal,
    "RIGID BODY": rigid_body,
    **{name: output_request for name in _OUTPUT_CARDS},
}


def dispatch(st: DeckState, card: Card) -> None:
    """Apply ``card`` to ``st`` by its handler; a card without one is refused."""
    handler = HANDLERS.get(card.name)
    if handler is None:
        raise MeshError(f"{card.where()}: unsupported card *{card.name}")
    handler(st, card)
