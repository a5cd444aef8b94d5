"""Tokenizer of Abaqus/CalculiX decks: cards, their parameters and data lines, ``*INCLUDE``.

A deck is a sequence of cards ``*NAME, KEY=VALUE, FLAG`` each followed by comma-separated data
lines; ``**`` starts a comment line. :func:`read_cards` returns the cards of a file with the
included files spliced in place (relative to the including file, nested up to 10 deep), each
card knowing its file and line so that every message can name ``file:line``.

Data lines are kept as the raw text of the card's block(s): :attr:`Card.data` splits them into
tokens on first use, :func:`numeric_table` parses a block of equally long numeric lines in one
vectorized call (the ``*NODE`` and ``*ELEMENT`` blocks of large decks).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MeshError

__all__ = ["Card", "read_cards", "to_float", "to_int", "isnum", "MAX_ID", "Sets", "set_members", "numeric_table"]

#: a card or comment line (a line whose first non-blank character is ``*``)
_STAR_LINE = re.compile(r"^[^\S\n]*\*.*$", re.M)
_SPACES = re.compile(r"\s+")
#: largest id magnitude accepted (ids are exact in float64 and int64 below it)
MAX_ID = 2**53
#: most ids one GENERATE line may list
MAX_GENERATE = 50_000_000


@dataclass
class Card:
    """One card: ``name`` (upper case, single spaces), ``params`` (upper-case keys, values as
    written), its data blocks ``(first line number, text)`` and its location."""

    name: str
    params: dict[str, str]
    file: str
    line: int
    blocks: list[tuple[int, str]] = field(default_factory=list)
    _rows: list[list[str]] | None = field(default=None, repr=False)
    _row_lines: list[int] | None = field(default=None, repr=False)

    def _split(self) -> None:
        rows: list[list[str]] = []
        lines: list[int] = []
        for first, text in self.blocks:
            for k, raw in enumerate(text.split("\n")):
                s = raw.strip()
                if s:
                    rows.append([t.strip() for t in s.split(",")])
                    lines.append(first + k)
        self._rows, self._row_lines = rows, lines

    @property
    def data(self) -> list[list[str]]:
        """Data lines as lists of stripped tokens (blank lines dropped)."""
        if self._rows is None:
            self._split()
        return self._rows  # type: ignore[return-value]

    @property
    def data_lines(self) -> list[int]:
        """Line number of each row of :attr:`data`."""
        if self._row_lines is None:
            self._split()
        return self._row_lines  # type: ignore[return-value]

    def where(self, k: int | None = None) -> str:
        """``file:line`` of the card (``k`` None) or of its ``k``-th data row."""
        lines = self.data_lines if k is not None else ()
        ln = self.line if k is None or k >= len(lines) else lines[k]
        return f"{self.file}:{ln}"


def _parse_star_line(line: str) -> tuple[str, dict[str, str]]:
    parts = [p.strip() for p in line[1:].split(",")]
    name = _SPACES.sub(" ", parts[0]).upper()
    params: dict[str, str] = {}
    for p in parts[1:]:
        if not p:
            continue
        k, _, v = p.partition("=")
        params[_SPACES.sub(" ", k.strip()).upper()] = v.strip()
    return name, params


def read_cards(path: Path, depth: int = 0, warnings: list[str] | None = None) -> list[Card]:
    """The cards of ``path`` with ``*INCLUDE, INPUT=`` files spliced in.

    Text before a file's first card is ignored, as CalculiX does, with a line in ``warnings``.

    Raises
    ------
    MeshError
        Unreadable file, includes nested deeper than 10, ``*INCLUDE`` without ``INPUT=``,
        a data line right after an ``*INCLUDE``.
    """
    if depth > 10:
        raise MeshError(f"{path}: *INCLUDE nested too deeply")
    try:
        text = path.read_text(encoding="utf-8-sig", errors="replace")  # a BOM is no card
    except OSError as exc:
        raise MeshError(f"{path}: cannot read ({exc.strerror})") from None
    text = "\n".join(text.splitlines())  # one line separator; numbering as str.splitlines
    src = str(path)
    cards: list[Card] = []
    cur: Card | None = None
    pos, line = 0, 1  # start of the pending data text and its line number

    def data_until(end: int) -> None:
        chunk = text[pos:end]
        if not chunk.strip():
            return
        k = next(i for i, s in enumerate(chunk.split("\n")) if s.strip())
        if not cards:
            if warnings is not None:
                text1 = chunk.split("\n")[k].strip()
                warnings.append(f"{src}:{line + k}: text before the first card ignored (as CalculiX "
                                f"does): {text1[:40]!r}")
            return
        if cur is None:
            raise MeshError(f"{src}:{line + k}: data line after an *INCLUDE (no card to belong to)")
        cur.blocks.append((line, chunk))

    for m in _STAR_LINE.finditer(text):
        data_until(m.start())
        line += text.count("\n", pos, m.start())
        pos = m.end() + 1
        star = m.group().strip()
        here = line
        line += 1
        if star.startswith("**"):
            continue
        name, params = _parse_star_line(star)
        if name == "INCLUDE":
            inc = params.get("INPUT")
            if not inc:
                raise MeshError(f"{src}:{here}: *INCLUDE without INPUT=")
            cards.extend(read_cards((path.parent / inc.strip('"')).resolve(), depth + 1, warnings))
            cur = None
            continue
        cur = Card(name, params, src, here)
        cards.append(cur)
    if pos < len(text):
        data_until(len(text))
    return cards


def to_float(tok: str, card: Card, k: int | None, what: str) -> float:
    """A finite real (Fortran ``d`` exponents accepted) or a MeshError at ``file:line``."""
    try:
        v = float(tok.replace("d", "e").replace("D", "E"))
    except ValueError:
        raise MeshError(f"{card.where(k)}: *{card.name}: {what} {tok!r} is not a number") from None
    if not np.isfinite(v):
        raise MeshError(f"{card.where(k)}: *{card.name}: {what} is {tok.strip()!r} "
                        f"({'NaN' if np.isnan(v) else 'infinite'})")
    return v


def to_int(tok: str, card: Card, k: int | None, what: str) -> int:
    """An integer (``12`` or ``12.0``) or a MeshError at ``file:line``."""
    try:
        v = int(tok)
    except ValueError:
        try:
            f = float(tok)
        except ValueError:
            raise MeshError(f"{card.where(k)}: *{card.name}: {what} {tok!r} is not an integer") from None
        if not np.isfinite(f) or f != int(f):
            raise MeshError(f"{card.where(k)}: *{card.name}: {what} {tok!r} is not an integer") from None
        v = int(f)
    if abs(v) > MAX_ID:
        raise MeshError(f"{card.where(k)}: *{card.name}: {what} {tok!r} is out of range")
    return v


def isnum(s: str) -> bool:
    """Whether ``s`` reads as a float."""
    try:
        float(s)
        return True
    except ValueError:
        return False


def numeric_table(card: Card, width: int) -> np.ndarray | None:
    """The data of ``card`` as a (rows, width) float array, or None.

    The vectorized path for large ``*NODE``/``*ELEMENT`` blocks: every non-blank data line must
    hold exactly ``width`` plain numbers (no Fortran exponents, no empty fields); anything
    else returns None and the caller parses line by line (with precise messages).
    """
    parts = []
    for _, text in card.blocks:
        if "d" in text or "D" in text:
            return None
        parts.append(text.strip("\n"))
    text = "\n".join(parts)
    if not text.strip():
        return np.zeros((0, width))
    b = np.frombuffer(text.encode("latin-1", "replace"), dtype=np.uint8)
    newlines = np.flatnonzero(b == 10)
    n_lines = newlines.size + 1
    # every line holds width - 1 commas (else: line by line); empty fields make the parse fail
    per_line = np.bincount(np.searchsorted(newlines, np.flatnonzero(b == 44)), minlength=n_lines)
    if np.any(per_line != width - 1):
        return None
    digit = (b >= 48) & (b <= 57)
    plain = digit | (b == 44) | (b == 10) | (b == 32) | (b == 45) | (b == 43)
    integers = bool(plain.all())
    if integers:  # digits and signs only: parsed as int64, exact; at most 15 digits per token
        breaks = np.flatnonzero(np.concatenate(([True], ~digit, [True])))
        if np.diff(breaks).max() > 16:
            return None
    import warnings

    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            vals = np.fromstring(text.replace("\n", ","), dtype=np.int64 if integers else float, sep=",")
        except (ValueError, DeprecationWarning):
            return None  # a token that is not a plain number ("1 2", "1.5.2", ...)
    if vals.size != n_lines * width:
        return None
    vals = vals.astype(float)
    if not np.all(np.isfinite(vals)):
        return None
    return vals.reshape(n_lines, width)


class Sets:
    """Case-insensitive named sets of ids (in insertion order, duplicates kept), stored as arrays."""

    def __init__(self) -> None:
        self.names: dict[str, str] = {}
        self._parts: dict[str, list[np.ndarray]] = {}

    def add(self, name: str, ids) -> None:
        key = name.upper()
        if key not in self.names:
            self.names[key] = name
            self._parts[key] = []
        self._parts[key].append(np.asarray(ids, dtype=np.int64).reshape(-1))

    def array(self, key: str) -> np.ndarray:
        """The ids of the set with upper-case name ``key``."""
        parts = self._parts[key]
        if len(parts) > 1:
            self._parts[key] = parts = [np.concatenate(parts)]
        return parts[0] if parts else np.zeros(0, np.int64)

    def get(self, name: str) -> list[int] | None:
        key = name.upper()
        return self.array(key).tolist() if key in self.names else None


def set_members(card: Card, sets: Sets, kind: str) -> list[int]:
    """Ids listed by a ``*NSET``/``*ELSET`` card: ids, set names, or ``GENERATE`` ranges."""
    out: list[int] = []
    generate = "GENERATE" in card.params
    for k, row in enumerate(card.data):
        toks = [t for t in row if t]
        if generate:
            if len(toks) not in (2, 3):
                raise MeshError(f"{card.where(k)}: *{card.name}, GENERATE needs 'first, last[, step]'")
            a, b = to_int(toks[0], card, k, "first"), to_int(toks[1], card, k, "last")
            s = to_int(toks[2], card, k, "step") if len(toks) == 3 else 1
            if s <= 0 or b < a:
                raise MeshError(f"{card.where(k)}: *{card.name}, GENERATE: bad range {a}, {b}, {s}")
            if (b - a) // s > MAX_GENERATE:
                raise MeshError(f"{card.where(k)}: *{card.name}, GENERATE: range {a}, {b}, {s} lists "
                                f"more than {MAX_GENERATE} ids")
            out.extend(range(a, b + 1, s))
            continue
        for t in toks:
            try:
                out.append(int(t))
            except ValueError:
                ids = sets.get(t)
                if ids is None:
                    raise MeshError(f"{card.where(k)}: *{card.name}: unknown {kind} set {t!r}") from None
                out.extend(ids)
    return out
