"""The state of a Nastran deck while its bulk cards are read (filled by the handlers of
:mod:`.cards`, :mod:`.elements`, :mod:`.properties` and :mod:`.constraints`; turned into a mesh
by :mod:`.build`). Deck ids and deck units throughout."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .coords import CoordSystems

__all__ = ["NastranState", "ElementRow", "LineRow"]


@dataclass
class ElementRow:
    """A shell element: id, property id, grids, ZOFFS (None: blank), corner thicknesses
    (TFLAG, T1..Tn; None: blank), where."""

    eid: int
    pid: int
    grids: list[int]
    zoffs: float | None
    tflag: int
    corners: list[float | None]
    where: str
    seq: int = 0


@dataclass
class LineRow:
    """A bar/beam/rod element: id, property id, grids, orientation (vector, or G0 grid id),
    OFFT, offsets at A and B, where; ``card`` is CBAR/CBEAM/CROD/CTUBE/CONROD."""

    card: str
    eid: int
    pid: int
    grids: list[int]
    vector: np.ndarray | None
    g0: int | None
    offt: str
    wa: np.ndarray
    wb: np.ndarray
    where: str


@dataclass
class NastranState:
    """Cards collected from the bulk data."""

    src: str
    grid_ids: list[int] = field(default_factory=list)
    grid_cp: list[int] = field(default_factory=list)
    grid_x: list[tuple[float, float, float]] = field(default_factory=list)
    grid_cd: list[int] = field(default_factory=list)
    grid_ps: list[str] = field(default_factory=list)
    grid_where: list[str] = field(default_factory=list)
    grid_seq: list[int] = field(default_factory=list)
    #: GRIDs and shells read by the fast path: dicts of arrays (see fastpath)
    grid_blocks: list[dict] = field(default_factory=list)
    shell_blocks: dict[str, list[dict]] = field(default_factory=lambda: {"tri3": [], "quad4": []})
    grdset: dict[str, Any] = field(default_factory=dict)
    coords: CoordSystems = field(default_factory=CoordSystems)
    shells: dict[str, list[ElementRow]] = field(default_factory=lambda: {"tri3": [], "quad4": []})
    #: CQUAD8 / CTRIA6 (``"quad8"``/``"tri6"``), split into facets by the builder
    quadratic: dict[str, list[ElementRow]] = field(default_factory=lambda: {"tri6": [], "quad8": []})
    lines: list[LineRow] = field(default_factory=list)
    #: property id -> (card name, values dict, where)
    properties: dict[int, tuple[str, dict, str]] = field(default_factory=dict)
    materials: dict[int, tuple[dict, str]] = field(default_factory=dict)
    #: other cards by kind: lists of (values dict, where)
    conm2: list[tuple[dict, str]] = field(default_factory=list)
    conm1: list[tuple[dict, str]] = field(default_factory=list)
    celas: list[tuple[dict, str]] = field(default_factory=list)
    cbush: list[tuple[dict, str]] = field(default_factory=list)
    rigid: list[tuple[dict, str]] = field(default_factory=list)
    rbe3: list[tuple[dict, str]] = field(default_factory=list)
    #: SPC sets: sid -> [(grid ids, components, where)]; SPCADD: sid -> ([sids], where)
    spcs: dict[int, list[tuple[list[int], str, str]]] = field(default_factory=dict)
    spcadd: dict[int, tuple[list[int], str]] = field(default_factory=dict)
    mpcs: dict[int, list[tuple[list[tuple[int, int, float]], str]]] = field(default_factory=dict)
    mpcadd: dict[int, tuple[list[int], str]] = field(default_factory=dict)
    #: EIGRL/EIGR: sid -> (n modes, f1, f2, where)
    methods: dict[int, tuple[int | None, float | None, float | None, str]] = field(default_factory=dict)
    params: list[tuple[str, list[str], str]] = field(default_factory=list)
    bar_default: dict[str, Any] = field(default_factory=dict)
    beam_default: dict[str, Any] = field(default_factory=dict)
    #: skipped cards: name -> count; refused element cards: name -> (count, first where)
    skipped: dict[str, int] = field(default_factory=dict)
    refused: dict[str, tuple[int, str]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    element_ids: dict[int, str] = field(default_factory=dict)

    def new_element(self, eid: int, where: str) -> None:
        """Register an element id (unique over all element cards)."""
        if eid in self.element_ids:
            from ..errors import MeshError

            raise MeshError(f"{where}: element id {eid} is used twice (first at {self.element_ids[eid]})")
        self.element_ids[eid] = where
