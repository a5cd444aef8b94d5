"""``read_nastran``: the deck's parts (includes), its control, one handler per bulk card, the
mesh."""

from __future__ import annotations

from pathlib import Path

from ..errors import MeshError
from ..mesh import Mesh
from .build import build_mesh
from .cards import dispatch, fast
from .control import parse_control
from .deckfile import read_deck_text
from .state import NastranState
from .tokens import FastBlock, bulk_cards

__all__ = ["read_nastran"]


def read_nastran(path: str | Path) -> Mesh:
    """Read a Nastran deck (``.bdf``, ``.nas``, ``.dat``, ``.blk``): executive and case control
    (optional), bulk data with ``INCLUDE`` files.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Mesh
        In the deck's units (:func:`meshes.read` converts to SI), ``deck`` holding its
        materials, sections, masses, springs, rigid elements, the selected SPC/MPC sets and
        eigenvalue request; ``info["notes"]`` what was skipped and why.

    Raises
    ------
    MeshError
        ``file, line n, CARD``: a card that cannot be honoured, malformed fields, undefined
        references; element families that are not supported, with their counts.
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise MeshError(f"{src}: no such file")
    text = read_deck_text(path)
    control = parse_control(text.executive, text.case)
    st = NastranState(src)
    for card in bulk_cards([(c.file, c.line, c.text) for c in text.bulk]):
        if isinstance(card, FastBlock):
            fast(st, card)
        elif card.name == "ENDDATA":
            break
        else:
            dispatch(st, card)
    if not text.enddata and text.begin_bulk is not None:
        st.notes.append(f"{src}: no ENDDATA (read to the end of the file)")
    return build_mesh(st, control, bool(text.executive or text.case))
