"""The state of a Nastran deck while its bulk cards are read (filled by the handlers of
:mod:`.cards`, turned into a mesh by :mod:`.build`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..mesh import Material

__all__ = ["NastranState"]


@dataclass
class NastranState:
    """Cards collected from the bulk data, in deck ids and deck units."""

    src: str
    grid_ids: list[int] = field(default_factory=list)
    xyz: list[tuple[float, float, float]] = field(default_factory=list)
    #: cell kind -> (element id, property id, grid ids)
    elements: dict[str, list[tuple[int, int, list[int]]]] = field(
        default_factory=lambda: {"tri3": [], "quad4": [], "line2": []})
    #: property id of line elements -> property card name (PBAR, PBEAM, PROD)
    line_property: dict[int, str] = field(default_factory=dict)
    pshell: dict[int, tuple[int, float]] = field(default_factory=dict)
    mat1: dict[int, Material] = field(default_factory=dict)
    #: (set id, components, grid ids)
    spcs: list[tuple[int, str, list[int]]] = field(default_factory=list)
    ignored: dict[str, int] = field(default_factory=dict)
    eigrl: tuple[int | None, float | None, float | None] | None = None
