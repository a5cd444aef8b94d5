"""The line of a TOML input file (design or study) an error is about.

The checks of :mod:`flexgage.design` and :mod:`flexgage.study.spec` name the key they
refuse the way the file spells its tables (``modes.count``, ``supports[0].node_set``,
``study.n``, ``parameters."geometry.suspension.hinge_thickness".bounds``,
``constraints[1].min``, ``unknown table [studies]``); :func:`error_line` finds the line of
that key in the file's text -- the key's own line, else the line of its table -- and
:func:`locate` prefixes the message with ``FILE:LINE:``, so that the one-line refusal reads
``study.toml:7: study.n = 0: must be an integer >= 1``.

>>> text = '[study]\\nkind = "sample"\\nn = 0\\n\\n[parameters."a.b"]\\nbounds = [1, 0]\\n'
>>> error_line(text, "study.n = 0: must be an integer >= 1")
3
>>> error_line(text, 'parameters."a.b".bounds = [1, 0]: low must be < high')
6
>>> error_line(text, 'parameters."a.b": the value 9 is impossible')
5
>>> error_line('[[constraints]]\\noutput = "x"\\n[[constraints]]\\nmin = 1\\n', "constraints[1].min")
4
>>> error_line('# typo\\n[paramters."modes.count"]\\nvalues = [3]\\n', "unknown table [paramters]; allowed")
2
>>> tables = ('modes', 'supports')
>>> design = '[modes]\\ncount = 0\\n[[supports]]\\ndofs = [1]\\n'
>>> locate("modes.count = 0: must be an integer >= 1", design, "d.toml", tables)
'd.toml:2: modes.count = 0: must be an integer >= 1'
>>> locate("supports[0].node_set is required", design, "d.toml", tables)
'd.toml:3: supports[0].node_set is required'
>>> locate("a message naming no key", design, "d.toml", tables)
'd.toml: a message naming no key'
>>> locate("d.toml: modes.count = 0: ...", design, "d.toml", tables)
'd.toml:2: modes.count = 0: ...'
"""

from __future__ import annotations

import re

__all__ = ["error_line", "key_paths", "locate", "STUDY_TABLES"]

_PART = r'(?:"(?:[^"\\]|\\.)*"|\'[^\']*\'|[A-Za-z0-9_\-]+)'
_DOTTED = rf"{_PART}(?:\s*\.\s*{_PART})*"
_HEADER = re.compile(rf"^\s*(\[\[?)\s*({_DOTTED})\s*\]\]?\s*(?:#.*)?$")
_KEYVAL = re.compile(rf"^\s*({_DOTTED})\s*=")
_SPLIT = re.compile(_PART)
#: the top-level tables of the study file: where its error messages name a location
#: (``study.KEY``, ``parameters."K".KEY``, ``constraints[i]``); a design file's are its
#: schema's (``modes.KEY``, ``supports[i]``)
STUDY_TABLES = ("study", "parameters", "constraints")


def _location(tables: tuple[str, ...]) -> re.Pattern[str]:
    names = "|".join(map(re.escape, tables))
    return re.compile(rf'(?<![\w.])({names})((?:\.{_PART}|\[\d+\])*)')
_TABLE = re.compile(r"unknown table \[([^\]]+)\]")


def _parts(dotted: str) -> list[str]:
    return [p[1:-1] if p[:1] in "\"'" else p for p in _SPLIT.findall(dotted)]


def key_paths(text: str) -> list[tuple[int, str]]:
    """(line number, flat path) of every table header and key of a TOML text: the path's
    parts joined by dots, quotes removed (``parameters."a.b"`` and ``parameters.a.b``
    alike), the i-th ``[[constraints]]`` as ``constraints[i]``."""
    out: list[tuple[int, str]] = []
    table = ""
    arrays: dict[str, int] = {}
    in_string = False
    for n, line in enumerate(text.splitlines(), start=1):
        if line.count('"""') % 2 or line.count("'''") % 2:  # a multi-line string opens/closes
            in_string = not in_string
            continue
        if in_string:
            continue
        m = _HEADER.match(line)
        if m:
            name = ".".join(_parts(m.group(2)))
            if m.group(1) == "[[":
                arrays[name] = arrays.get(name, -1) + 1
                name = f"{name}[{arrays[name]}]"
            table = name
            out.append((n, table))
            continue
        m = _KEYVAL.match(line)
        if m:
            key = ".".join(_parts(m.group(1)))
            out.append((n, f"{table}.{key}" if table else key))
    return out


def _target(message: str, tables: tuple[str, ...]) -> str | None:
    m = _TABLE.search(message)
    if m:
        return ".".join(_parts(m.group(1)))
    m = _location(tables).search(message)
    if not m:
        return None
    tail = m.group(2)
    path = m.group(1)
    for piece in re.findall(rf"\.{_PART}|\[\d+\]", tail):
        path += piece if piece.startswith("[") else "." + _parts(piece[1:])[0]
    return path


def error_line(text: str, message: str, tables: tuple[str, ...] = STUDY_TABLES) -> int | None:
    """The line (1-based) of the key or table ``message`` names in the TOML ``text`` whose
    top-level tables are ``tables``: the key's line when the file has it, else its table's
    (a missing key, a check on the whole table); None when the message names no place of
    the file (a combination of values, a missing table)."""
    target = _target(message, tables)
    if not target:
        return None
    paths = key_paths(text)
    while target:
        for n, p in paths:
            if p == target:
                return n
        for n, p in paths:  # the first table under it: [paramters."x"] for [paramters]
            if p.startswith((target + ".", target + "[")):
                return n
        if "." not in target and "[" not in target:
            return None
        cut = max(target.rfind("."), target.rfind("["))
        target = target[:cut]
    return None


def locate(message: str, text: str, path: str | object, tables: tuple[str, ...]) -> str:
    """``message`` as a one-line refusal naming the file and, where it can be found, the
    line: ``FILE:LINE: message``, else ``FILE: message``. A message that already names
    the file is returned as it is."""
    where = str(path)
    named = re.match(rf"{re.escape(where)}:(\d+:)? ?", message)
    if named and named.group(1):
        return message
    if named:  # "FILE: key ...": find the key's line
        message = message[named.end():]
    line = error_line(text, message, tables)
    return f"{where}:{line}: {message}" if line else f"{where}: {message}"
