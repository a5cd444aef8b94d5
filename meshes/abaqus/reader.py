"""``read_abaqus``: tokenize, dispatch every card to its handler, build the mesh."""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import MeshError
from ..mesh import Mesh
from .build import build_mesh
from .cards import dispatch
from .state import UNIT_SYSTEMS, DeckState
from .tokens import read_cards

__all__ = ["read_abaqus"]


def read_abaqus(path: str | os.PathLike, units: str = "m") -> Mesh:
    """Read an Abaqus/CalculiX deck into a :class:`Mesh` with ``mesh.deck`` = :class:`DeckCards`.

    Parameters
    ----------
    path : str or PathLike
    units : ``"m"`` or ``"mm"``
        Unit system of the deck (see :mod:`meshes.abaqus`); the result is SI.

    Raises
    ------
    MeshError
        ``file:line: ...`` for unsupported cards or element types, malformed data lines,
        undefined nodes, elements, sets or materials, duplicate ids.
    """
    path = Path(path)
    src = str(path)
    if units not in UNIT_SYSTEMS:
        raise MeshError(f"{src}: units must be 'm' (SI) or 'mm' (mm-tonne-s-MPa), got {units!r}")
    if not path.is_file():
        raise MeshError(f"{src}: no such file")
    st = DeckState(src=src, units=units)
    for card in read_cards(path, warnings=st.notes):
        dispatch(st, card)
    return build_mesh(st)
