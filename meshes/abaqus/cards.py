"""One handler per Abaqus/CalculiX card, from the dispatch table :data:`HANDLERS`.

Each handler ``handler(state, card)`` reads one :class:`~.tokens.Card` into the
:class:`~.state.DeckState`; every data problem is a :class:`~meshes.errors.MeshError` naming
``file:line`` and the card. A card without a handler is refused by :func:`dispatch`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import MeshError
from . import discrete, materials, steps
from .discrete import DISCRETE_TYPES
from .state import DeckState, ElementBlock
from .tokens import MAX_ID, Card, numeric_table, set_members, to_float, to_int

__all__ = ["HANDLERS", "ELEMENT_TYPES", "dispatch"]

#: Abaqus element type -> (project cell kind, nodes in the deck, split): shells and beams the
#: solver has; quadratic ones are split into linear facets through their mid-side nodes (see
#: :mod:`meshes.split`), thin-shell and hybrid variants read as their plain element (noted).
ELEMENT_TYPES: dict[str, tuple[str, int, str | None]] = {
    "S3": ("tri3", 3, None), "S3R": ("tri3", 3, None), "STRI3": ("tri3", 3, None), "US3": ("tri3", 3, None),
    "S4": ("quad4", 4, None), "S4R": ("quad4", 4, None), "S4R5": ("quad4", 4, None),
    "B31": ("line2", 2, None), "B31H": ("line2", 2, None),
    "S8": ("quad4", 8, "quad8"), "S8R": ("quad4", 8, "quad8"), "S8R5": ("quad4", 8, "quad8"),
    "S9R5": ("quad4", 9, "quad9"), "S6": ("tri3", 6, "tri6"), "STRI65": ("tri3", 6, "tri6"),
    "B32": ("line2", 3, "line3"), "B32R": ("line2", 3, "line3"), "B32H": ("line2", 3, "line3"),
}
#: read as another element, with a note
_READ_AS = {"STRI3": "S3", "US3": "S3", "S4R5": "S4", "B31H": "B31", "S8R5": "S8R", "B32H": "B32"}
_REJECTED = {"M3D3": "membrane", "M3D4": "membrane", "M3D4R": "membrane", "SC8R": "continuum shell",
             "C3D8": "solid", "C3D8R": "solid", "C3D8I": "solid", "C3D20": "solid", "C3D20R": "solid",
             "C3D4": "solid", "C3D10": "solid", "C3D6": "solid", "C3D15": "solid", "T3D2": "truss",
             "B21": "planar beam", "B22": "planar beam", "S4R5T": "shell", "PIPE31": "pipe"}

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
        st.nsets.add(card.params["NSET"], ids)


def element(st: DeckState, card: Card) -> None:
    """``*ELEMENT, TYPE= [, ELSET=]``: shells, beams and discrete elements."""
    et = card.params.get("TYPE", "").upper()
    if not et:
        raise MeshError(f"{card.where()}: *ELEMENT without TYPE=")
    if et in DISCRETE_TYPES:
        discrete.discrete_elements(st, card, et)
        return
    if et not in ELEMENT_TYPES:
        what = _REJECTED.get(et)
        hint = f" ({what})" if what else ""
        raise MeshError(f"{card.where()}: element type {et}{hint} is not supported; "
                        f"use {', '.join(ELEMENT_TYPES)}")
    kind, nn, split = ELEMENT_TYPES[et]
    table = numeric_table(card, nn + 1)
    if table is not None and _integral(table):
        ids, conn = table[:, 0].astype(np.int64), table[:, 1:].astype(np.int64)
        rows = np.arange(len(ids))
    else:
        ids, conn, rows = _element_rows(card, et, nn)
    st.elements.append(ElementBlock(kind, ids, conn, card, rows, split))
    if et in _READ_AS:
        st.note_skip(f"{et} read as {_READ_AS[et]}")
    if "ELSET" in card.params:
        st.elsets.add(card.params["ELSET"], ids)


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


def node_or_element_set(st: DeckState, card: Card) -> None:
    """``*NSET, NSET=`` / ``*ELSET, ELSET=``: ids, set names, ``GENERATE``."""
    nm = card.name
    sets, what = (st.nsets, "node") if nm == "NSET" else (st.elsets, "element")
    name = card.params.get(nm)
    if not name:
        raise MeshError(f"{card.where()}: *{nm} without {nm}=")
    sets.add(name, set_members(card, sets, what))


HANDLERS: dict[str, Handler] = {
    "HEADING": heading,
    "NODE": node,
    "ELEMENT": element,
    "NSET": node_or_element_set,
    "ELSET": node_or_element_set,
    **materials.HANDLERS,
    **steps.HANDLERS,
    **discrete.HANDLERS,
}


def dispatch(st: DeckState, card: Card) -> None:
    """Apply ``card`` to ``st`` by its handler; a card without one is refused."""
    handler = HANDLERS.get(card.name)
    if handler is None:
        raise MeshError(f"{card.where()}: unsupported card *{card.name} (it might change the modes; "
                        "see docs/meshes.md for the supported cards)")
    handler(st, card)
