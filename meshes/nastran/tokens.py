"""Tokenizer of Nastran bulk data: small-field (8-character), large-field (``GRID*``,
16-character) and free-field (comma-separated) cards with their continuation lines (``+``/``*``
markers or a blank first field), and Nastran's real numbers (``7.85-9`` = 7.85e-9, ``1.+5``)."""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import MeshError

__all__ = ["BulkCard", "bulk_cards", "number"]

_REAL = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+))([+-]\d+)$")


@dataclass
class BulkCard:
    """One logical bulk-data card: ``name`` (upper case, without a large-field ``*``), its data
    fields (continuations appended, markers dropped) and where it starts."""

    name: str
    fields: list[str]
    file: str
    line: int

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
            return int(t)
        t = t.upper().replace("D", "E")
        m = _REAL.match(t)
        if m:
            t = f"{m.group(1)}E{m.group(2)}"
        v = float(t)
    except ValueError:
        raise MeshError(f"{where}: {text.strip()!r} is not a {'integer' if kind is int else 'number'}") from None
    return v


def bulk_cards(lines: list[str], src: str, first_line: int = 1) -> list[BulkCard]:
    """Join continuation lines into logical cards (``lines[0]`` is line ``first_line``)."""
    cards: list[BulkCard] = []
    for lineno, raw in enumerate(lines, first_line):
        line = raw.rstrip("\r\n").expandtabs(8)
        if "$" in line:
            line = line[: line.index("$")]
        if not line.strip():
            continue
        if len(line) > 200 * 8:
            raise MeshError(f"{src}, line {lineno}: line too long")
        if "," in line:
            # free field: name or continuation marker, 8 data fields, continuation marker
            fields = [f.strip() for f in line.split(",")][:9]
            fields += [""] * (9 - len(fields))
        else:
            h8 = line[:8].strip()
            large = h8.endswith("*") or h8.startswith("*")
            width = 16 if large else 8
            fields = [line[:8].strip()]
            body = line[8:72].ljust(64)
            fields += [body[i:i + width].strip() for i in range(0, len(body), width)]
        head = fields[0]
        if head.startswith("+") or head.startswith("*") or head == "":
            if not cards:
                raise MeshError(f"{src}, line {lineno}: continuation line without a card")
            cards[-1].fields.extend(fields[1:])
        else:
            cards.append(BulkCard(head.upper().rstrip("*"), fields[1:], src, lineno))
    return cards
