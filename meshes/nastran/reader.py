"""``read_nastran``: the bulk section, one handler per card, the mesh."""

from __future__ import annotations

from pathlib import Path

from ..errors import MeshError
from ..mesh import Mesh
from .build import build_mesh
from .cards import dispatch
from .state import NastranState
from .tokens import bulk_cards

__all__ = ["read_nastran"]


def read_nastran(path: str | Path) -> Mesh:
    """Read a Nastran bulk-data deck (``.bdf``, ``.nas``, ``.dat``).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Mesh
        With ``deck`` holding the PSHELL/MAT1/SPC/EIGRL cards, in the deck's units.

    Raises
    ------
    MeshError
        Unreadable file, malformed card (file, line and card named), unknown grid in an
        element (element and grid ids named), duplicate ids, unsupported coordinate systems.
    """
    src = str(path)
    try:
        text = Path(path).read_bytes().decode("latin-1")
    except OSError as e:
        raise MeshError(f"{src}: cannot read: {e}") from None
    lines = text.splitlines()
    up = [ln.strip().upper() for ln in lines]
    heads = [u[:10] for u in up]
    start = heads.index("BEGIN BULK") + 1 if "BEGIN BULK" in heads else 0
    body = lines[start:]
    for i, u in enumerate(up[start:]):
        if u.startswith("ENDDATA"):
            body = lines[start:start + i]
            break
    st = NastranState(src)
    for card in bulk_cards(body, src, start + 1):
        dispatch(st, card)
    return build_mesh(st)
