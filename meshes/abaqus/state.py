"""The state of an Abaqus/CalculiX deck while its cards are read (one :class:`DeckState` per
:func:`~meshes.abaqus.read_abaqus` call; the card handlers of :mod:`.cards` fill it in deck
order, :mod:`.build` turns it into a :class:`~meshes.mesh.Mesh`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..mesh import Material
from .discrete import AbaqusDeckCards
from .tokens import Card, Sets

__all__ = ["DeckState", "ElementBlock", "UNIT_SYSTEMS", "CELL_NODES"]

#: length, stress and density factors (deck unit -> SI) of the unit systems
UNIT_SYSTEMS: dict[str, tuple[float, float, float]] = {"m": (1.0, 1.0, 1.0), "mm": (1e-3, 1e6, 1e12)}

#: nodes per project cell kind
CELL_NODES = {"tri3": 3, "quad4": 4, "line2": 2}


@dataclass
class ElementBlock:
    """Elements of one ``*ELEMENT`` card: ids (n,), deck node ids (n, nn), and the data row at
    which each element starts (for ``file:line`` in messages)."""

    kind: str
    ids: np.ndarray
    conn: np.ndarray
    card: Card
    rows: np.ndarray
    split: str | None = None  # quadratic element: how it splits into linear ones (meshes.split)


@dataclass
class DeckState:
    """Everything the handlers collect; deck ids throughout, SI after the unit factors."""

    src: str
    units: str
    node_ids: list[np.ndarray] = field(default_factory=list)
    coords: list[np.ndarray] = field(default_factory=list)
    node_cards: list[Card] = field(default_factory=list)
    elements: list[ElementBlock] = field(default_factory=list)
    #: discrete elements: id -> (type, node ids, file:line)
    discrete: dict[int, tuple[str, list[int], str]] = field(default_factory=dict)
    #: ``*MASS``/``*SPRING`` cards: (card, elset, values)
    discrete_props: list[tuple[Card, str, list]] = field(default_factory=list)
    #: ``*NORMAL`` lines: (element, node, n, file:line)
    normals: list[tuple[int, int, np.ndarray, str]] = field(default_factory=list)
    nsets: Sets = field(default_factory=Sets)
    elsets: Sets = field(default_factory=Sets)
    deck: AbaqusDeckCards = field(default_factory=AbaqusDeckCards)
    material: Material | None = None
    in_step: bool = False
    n_frequency: int = 0
    notes: list[str] = field(default_factory=list)
    #: analysis history: current step (0 = model data), the *FREQUENCY step, loaded general steps
    step: int = 0
    step_card: Card | None = None
    frequency_step: int | None = None
    loaded_steps: list[str] = field(default_factory=list)
    general_steps: list[str] = field(default_factory=list)
    #: *BOUNDARY lines with the step they are given in and where
    boundaries: list[tuple[Any, int, str]] = field(default_factory=list)
    beam_sections: list[dict] = field(default_factory=list)
    transforms: list[dict] = field(default_factory=list)
    #: ``*NODAL THICKNESS`` lines (node id or set name, thickness in deck units, where) and the
    #: ``*SHELL SECTION, NODAL THICKNESS`` sections (index into deck.shell_sections)
    nodal_thickness: list[tuple[str, float, str]] = field(default_factory=list)
    #: ``*DISTRIBUTING COUPLING`` cards: (card, elset, [(node or set, weight, data row)])
    distributing: list[tuple[Any, str, list]] = field(default_factory=list)
    #: ``*SURFACE`` cards: upper-case name -> (TYPE, data rows, where)
    surfaces: dict[str, tuple[str, list, str]] = field(default_factory=dict)
    #: kinematic couplings: (where, reference node, [(node, node set or "@SURFACE", DOFs 0-based)])
    couplings: list[tuple[str, int, list]] = field(default_factory=list)
    #: a ``*COUPLING`` waiting for its ``*KINEMATIC``: (card, reference node, surface name)
    open_coupling: Any = None
    nodal_thickness_sections: list[int] = field(default_factory=list)
    skipped: dict[str, int] = field(default_factory=dict)

    def note_skip(self, what: str) -> None:
        """Count a card skipped because it cannot change the modes (one note lists them)."""
        self.skipped[what] = self.skipped.get(what, 0) + 1

    @property
    def length(self) -> float:
        return UNIT_SYSTEMS[self.units][0]

    @property
    def stress(self) -> float:
        return UNIT_SYSTEMS[self.units][1]

    @property
    def density(self) -> float:
        return UNIT_SYSTEMS[self.units][2]
