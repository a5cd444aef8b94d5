"""Tokenizer of Nastran bulk data: small-field (8-character), large-field (``GRID*``,
16-character) and free-field (comma-separated) cards with their continuation lines (``+``/``*``
markers or a blank first field), and Nastran's real numbers (``7.85-9`` = 7.85e-9, ``1.+5``)."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..errors import MeshError

__all__ = ["BulkCard", "FastBlock", "bulk_cards", "number", "is_real", "components"]

_REAL = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+))([+-]\d+)$")


@dataclass
class BulkCard:
    """One logical bulk-data card: ``name`` (upper case, without a large-field ``*``), its data
    fields (continuations appended, markers dropped) and where it starts."""

    name: str
    fields: list[str]
    file: str
    line: int
    seq: int = 0  # deck order: (chunk index << 32) + line

    def field(self, i: int) -> str:
        """Data field ``i`` (1-based: Nastran field ``i + 1`` of the first line), '' if absent."""
        return self.fields[i - 1] if 0 < i <= len(self.fields) else ""

    @property
    def where(self) -> str:
        """``file, line n, NAME`` for messages."""
        return f"{self.file}, line {self.line}, {self.name}"


def number(text: str, where: str, kind: type = float, blank: float | int | None = None):
    """A field as ``kind`` (int or float), ``blank`` if empty (None: a missing value is an error).

    >>> number("7.85-9", "x"), number("1.+5", "x"), number(" ", "x", int, 0)
    (7.85e-09, 100000.0, 0)
    """
    t = text.strip()
    if t == "":
        if blank is None:
            raise MeshError(f"{where}: missing value")
        return blank
    try:
        if kind is int:
            v = int(t)
            if abs(v) > 2**53:
                raise MeshError(f"{where}: {t!r} is out of range")
            return v
        t = t.upper().replace("D", "E")
        m = _REAL.match(t)
        if m:
            t = f"{m.group(1)}E{m.group(2)}"
        v = float(t)
        if not np.isfinite(v):
            raise MeshError(f"{where}: {text.strip()!r} is not finite")
    except ValueError:
        raise MeshError(f"{where}: {text.strip()!r} is not a {'integer' if kind is int else 'number'}") from None
    return v


def is_real(text: str) -> bool:
    """Whether a field holds a real (a '.' or an exponent), as Nastran tells reals from integers."""
    t = text.strip().upper()
    return bool(t) and ("." in t or ("E" in t[1:] and t[0] != "E")) and not t.isalpha()


def components(text: str, where: str, allow_zero: bool = False) -> str:
    """A Nastran component list (``123456``, digits 1-6 each once), '' if blank."""
    t = text.strip()
    if not t or (allow_zero and t == "0"):
        return ""
    if not t.isdigit() or not set(t) <= set("123456") or len(set(t)) != len(t):
        raise MeshError(f"{where}: component {t!r} is not a combination of 1-6")
    return "".join(sorted(t))


def _fields(line: str, where: str) -> tuple[str, list[str]]:
    """The name/continuation field of one bulk line and its data fields (8; 4 in large field)."""
    if "," in line:  # free field
        fields = [f.strip() for f in line.split(",")]
        if len(fields) > 10 and any(f for f in fields[10:]):
            raise MeshError(f"{where}: free-field line with more than 10 fields")
        fields = (fields + [""] * 10)[:10]
        if fields[0].endswith("*"):  # large field in free format: 4 data fields per line
            return fields[0], fields[1:5]
        return fields[0], fields[1:9]
    h8 = line[:8].strip()
    large = h8.endswith("*") or h8.startswith("*")
    width = 16 if large else 8
    body = line[8:72].ljust(64)
    return h8, [body[i:i + width].strip() for i in range(0, 64, width)]


#: chunks of at least this many lines go through the vectorized path first
FAST_MIN_LINES = 1000


@dataclass
class FastBlock:
    """Single-line small-field cards of one kind, read as arrays (:mod:`.fastpath`): the chunk's
    :class:`~.fastpath.Lines`, the block's line indices, line numbers and deck-order keys."""

    name: str
    file: str
    lines: object
    rows: np.ndarray
    line_numbers: np.ndarray
    seq: np.ndarray

    def text(self, i: int) -> str:
        """Row ``i`` of the block as text (for the card-by-card path)."""
        return self.lines.text(int(self.rows[i]))


def bulk_cards(chunks, max_line: int = 200 * 8, fast: bool = True):
    """Logical cards (continuation lines joined) and :class:`FastBlock` s, in deck order per
    chunk; ``chunks`` (file, first line, text)."""
    from .fastpath import Lines, split_fast

    cards: list = []
    for n_chunk, (src, first, text) in enumerate(chunks):
        base = n_chunk << 32
        if fast and text.count("\n") + 1 >= FAST_MIN_LINES:
            ln = Lines(text)
            blocks, todo = split_fast(ln)
            for name, rows in blocks.items():
                cards.append(FastBlock(name, src, ln, rows, first + rows, base + first + rows))
            items = ((int(i), ln.text(int(i))) for i in todo)
        else:
            items = enumerate(text.split("\n"))
        last = None
        for i, raw in items:
            lineno = first + i
            line = raw.rstrip("\r\n").expandtabs(8)
            if "$" in line:
                line = line[: line.index("$")]
            if not line.strip():
                continue
            if len(line) > max_line:
                raise MeshError(f"{src}, line {lineno}: line too long")
            head, data = _fields(line, f"{src}, line {lineno}")
            if head.startswith("+") or head.startswith("*") or head == "":
                if last is None:
                    raise MeshError(f"{src}, line {lineno}: continuation line without a card")
                last.fields.extend(data)
            else:
                last = BulkCard(head.upper().rstrip("*"), data, src, lineno, base + lineno)
                cards.append(last)
    return cards
