"""A Nastran input file as its three parts: executive control (up to ``CEND``), case control (up
to ``BEGIN BULK``) and bulk data (up to ``ENDDATA``), with ``INCLUDE`` files spliced in.

``INCLUDE`` may appear in any part; its file name may be quoted and continued over several
lines (``INCLUDE '/long/path/``, next line ``name.bdf'``); it is relative to the including
file's folder; includes nest up to 10 deep. A file without ``BEGIN BULK`` is bulk data only.
The bulk data is kept as raw text chunks (no per-line objects) for the card parser.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import MeshError

__all__ = ["DeckText", "Chunk", "read_deck_text"]

_SPECIAL = re.compile(r"^[ \t]*(INCLUDE|ENDDATA|BEGIN|CEND)\b.*$", re.M | re.I)
_MAX_DEPTH = 10


def _specials(text: str) -> list[re.Match]:
    """The INCLUDE/ENDDATA/BEGIN/CEND statements of ``text``: ``str.find`` of the words in the
    upper-cased text (fast on large decks), then the anchored pattern at their line starts."""
    up = text.upper()
    starts = set()
    for word in ("INCLUDE", "ENDDATA", "BEGIN", "CEND"):
        i = up.find(word)
        while i >= 0:
            ls = text.rfind("\n", 0, i) + 1
            if not text[ls:i].strip(" \t"):
                starts.add(ls)
            i = up.find(word, i + 1)
    out = []
    for ls in sorted(starts):
        m = _SPECIAL.match(text, ls)
        if m is not None:
            out.append(m)
    return out


@dataclass
class Chunk:
    """Consecutive lines of one file: ``text`` (lines joined by ``\\n``) starting at ``line``."""

    file: str
    line: int
    text: str


@dataclass
class DeckText:
    """The parts of a deck; control lines as (file, line, text)."""

    executive: list[tuple[str, int, str]] = field(default_factory=list)
    case: list[tuple[str, int, str]] = field(default_factory=list)
    bulk: list[Chunk] = field(default_factory=list)
    begin_bulk: str | None = None  # file:line of BEGIN BULK (None: a bulk-only file)
    enddata: bool = False
    files: list[str] = field(default_factory=list)


class _Reader:
    def __init__(self, root: Path) -> None:
        self.out = DeckText()
        self.phase = "bulk"
        self.done = False
        self.root = root

    def read(self, path: Path, depth: int, where: str) -> None:
        if depth > _MAX_DEPTH:
            raise MeshError(f"{where}: INCLUDE nested more than {_MAX_DEPTH} deep")
        try:
            raw = path.read_bytes()
        except OSError as e:
            raise MeshError(f"{where}: cannot read {path}: {e.strerror or e}") from None
        text = raw.removeprefix(b"\xef\xbb\xbf").decode("latin-1")  # a UTF-8 BOM is no card
        if "\r" in text:
            text = text.replace("\r\n", "\n").replace("\r", "\n")
        src = str(path)
        self.out.files.append(src)
        pos, line = 0, 1
        specials = _specials(text)
        k = 0
        while k < len(specials) and not self.done:
            m = specials[k]
            self._emit(src, line, text[pos:m.start()])
            line += text.count("\n", pos, m.start())
            word = m.group(1).upper()
            stmt = m.group().strip()
            here = f"{src}:{line}"
            end = m.end()
            if word == "INCLUDE":
                name, end, extra = self._include_name(text, m, here)
                line += extra
                target = (path.parent / name) if not Path(name).is_absolute() else Path(name)
                pos = end + 1
                line += 1
                self.read(target.resolve(), depth + 1, here)
                while k + 1 < len(specials) and specials[k + 1].start() < pos:
                    k += 1  # a continued file name swallowed these lines
                k += 1
                continue
            pos, line = end + 1, line + 1
            k += 1
            if word == "ENDDATA":
                if self.phase == "bulk":
                    self.out.enddata = True
                    self.done = True
                else:
                    raise MeshError(f"{here}: ENDDATA before BEGIN BULK")
            elif word == "CEND":
                if self.phase == "executive":
                    self.phase = "case"
                else:
                    raise MeshError(f"{here}: CEND outside the executive control")
            else:  # BEGIN ...
                rest = re.sub(r"\s+", " ", stmt.upper())
                if not rest.startswith("BEGIN BULK"):
                    raise MeshError(f"{here}: {stmt.split('$')[0].strip()} (superelements, auxiliary "
                                    "models) is not supported")
                if self.phase == "bulk":
                    raise MeshError(f"{here}: BEGIN BULK twice")
                self.phase = "bulk"
                self.out.begin_bulk = here
        if not self.done and pos < len(text):
            self._emit(src, line, text[pos:])

    @staticmethod
    def _include_name(text: str, m: re.Match, here: str) -> tuple[str, int, int]:
        """The file name of an INCLUDE (quoted names continue over lines), the end of the
        statement and how many extra lines it took."""
        first = m.group()
        body = first.split(None, 1)[1].strip() if len(first.split(None, 1)) > 1 else ""
        if not body:
            raise MeshError(f"{here}: INCLUDE without a file name")
        if body[0] not in "'\"":
            return body.split("$")[0].strip(), m.end(), 0
        quote = body[0]
        name = body[1:]
        end, extra = m.end(), 0
        while quote not in name:
            nxt = text.find("\n", end + 1)
            seg = text[end + 1:nxt if nxt >= 0 else len(text)]
            if end + 1 > len(text) or extra > 100:
                raise MeshError(f"{here}: INCLUDE file name without its closing quote")
            name += seg.strip()
            end = nxt if nxt >= 0 else len(text)
            extra += 1
        return name[:name.index(quote)].strip(), end, extra

    def _emit(self, src: str, line: int, chunk: str) -> None:
        if not chunk.strip():
            return
        if self.phase == "bulk":
            self.out.bulk.append(Chunk(src, line, chunk))
            return
        target = self.out.executive if self.phase == "executive" else self.out.case
        for k, s in enumerate(chunk.split("\n")):
            if s.strip():
                target.append((src, line + k, s))


def read_deck_text(path: Path) -> DeckText:
    """The executive, case control and bulk parts of ``path`` (see module docstring).

    Raises
    ------
    MeshError
        Unreadable (included) file, includes too deep or without a name, ``BEGIN SUPER`` and
        other parts than ``BEGIN BULK``, misplaced ``CEND``/``ENDDATA``.
    """
    try:
        head = path.read_bytes().removeprefix(b"\xef\xbb\xbf").decode("latin-1")
    except OSError as e:
        raise MeshError(f"{path}: cannot read: {e.strerror or e}") from None
    r = _Reader(path)
    if re.search(r"^[ \t]*BEGIN[ \t]+BULK", head, re.M | re.I):
        has_cend = re.search(r"^[ \t]*CEND\b", head, re.M | re.I) is not None
        r.phase = "executive" if has_cend else "case"
    r.read(path, 0, str(path))
    if r.out.begin_bulk is None and r.phase != "bulk":
        raise MeshError(f"{path}: no BEGIN BULK after the case control")
    return r.out
