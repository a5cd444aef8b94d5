"""Executive and case control of a Nastran deck: the solution sequence and the sets a modal
solution uses.

- ``SOL 103`` (``SEMODES``, ``MODES``, the old rigid format ``SOL 3``) is the normal-modes solution; ``SOL 101`` (statics), 111
  and 112 (modal frequency / transient response) are read for their structure with a note
  (their loads do not change the modes); any other sequence is refused.
- ``SPC = n``, ``MPC = n`` and ``METHOD = n`` select the constraint sets and the EIGRL/EIGR
  card, above the first ``SUBCASE`` for all subcases or inside one. Several subcases that
  select different sets are refused (flexgage solves one eigenproblem).
- ``PARAM,name,value`` in the case control counts like a bulk PARAM.
- Statements that change the modal problem and are not supported (``STATSUB`` preloads,
  direct matrix input ``K2GG``/``M2GG``/..., ``TEMPERATURE(MATERIAL)``, ``AUXMODEL``...) are
  refused with ``file:line``; output requests, titles, loads and the rest are listed in a note.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..errors import MeshError

__all__ = ["Control", "parse_control"]

_MODAL_SOL = {"103", "3", "SEMODES", "MODES"}  # 3: the old rigid-format number (MSC, MYSTRAN)
_STRUCTURE_SOL = {"101": "statics", "SESTATIC": "statics", "111": "modal frequency response",
                  "SEMFREQ": "modal frequency response", "112": "modal transient response",
                  "SEMTRAN": "modal transient response"}
#: case-control statements that change K, M or the constraints of the modes (not supported)
_REFUSED = {"STATSUB": "a static preload (differential stiffness)",
            "K2GG": "direct stiffness input", "M2GG": "direct mass input", "K2PP": "direct stiffness input",
            "M2PP": "direct mass input", "K42GG": "direct damping input", "AUXMODEL": "an auxiliary model",
            "SUPER": "superelements", "SEALL": "superelements", "SEMG": "superelements",
            "NLPARM": "a nonlinear solution", "NLSTRESS": "a nonlinear solution",
            "MODSEL": "mode selection", "ADAPT": "p-adaptivity", "RSMETHOD": "residual vectors",
            "DESSUB": "optimisation", "DESGLB": "optimisation"}
_STATEMENT = re.compile(r"^\s*([A-Za-z][A-Za-z0-9]*)\s*(\([^)]*\))?\s*(=\s*(.*))?$")


@dataclass
class Control:
    """What the control parts select (None: not given)."""

    sol: str | None = None
    spc: int | None = None
    mpc: int | None = None
    method: int | None = None
    params: list[tuple[str, list[str], str]] = field(default_factory=list)  # (name, values, where)
    notes: list[str] = field(default_factory=list)
    where: dict[str, str] = field(default_factory=dict)  # selector -> file:line


def _value(text: str, where: str, key: str) -> int | None:
    t = text.split("$")[0].strip().upper()
    if t in ("NONE", ""):
        return None
    try:
        return int(t)
    except ValueError:
        raise MeshError(f"{where}: {key} = {t}: expected a set id") from None


def parse_control(executive: list[tuple[str, int, str]], case: list[tuple[str, int, str]]) -> Control:
    """Solution sequence, SPC/MPC/METHOD selection and case-control PARAMs.

    Raises
    ------
    MeshError
        ``file:line`` of an unsupported solution sequence, of a statement that changes the
        modal problem, of subcases that select different sets, of malformed selections.
    """
    c = Control()
    skipped: dict[str, int] = {}
    for src, ln, raw in executive:
        line = raw.split("$")[0].strip()
        if not line:
            continue
        word = line.split()[0].upper()
        if word == "SOL":
            c.sol = _sol(line, f"{src}:{ln}")
            c.where["SOL"] = f"{src}:{ln}"
        else:
            skipped[word] = skipped.get(word, 0) + 1
    glob: dict[str, int | None] = {}
    subcases: list[tuple[str, dict[str, int | None]]] = []
    current = glob
    pending = ""
    for src, ln, raw in case:
        line = raw.split("$")[0].rstrip()
        if not line.strip():
            continue
        where = f"{src}:{ln}"
        if pending:  # a statement continued by a trailing comma (SET lists)
            line = pending + line.strip()
        if line.rstrip().endswith(","):
            pending = line
            continue
        pending = ""
        up = line.strip().upper()
        word = re.split(r"[\s=(,]", up, maxsplit=1)[0]
        if word == "SOL":
            c.sol = _sol(up, where)
            continue
        if word == "SUBCASE":
            current = {}
            subcases.append((where, current))
            continue
        if word == "PARAM":
            parts = [p.strip() for p in re.split(r"[,\s]+", up.strip()) if p.strip()]
            if len(parts) < 3:
                raise MeshError(f"{where}: PARAM needs a name and a value")
            c.params.append((parts[1], parts[2:], where))
            continue
        if word in _REFUSED:
            raise MeshError(f"{where}: {word}: {_REFUSED[word]} is not supported (it changes the modes)")
        m = _STATEMENT.match(up)
        if word in ("SPC", "MPC", "METHOD") and m and m.group(3):
            opt = (m.group(2) or "").strip("() ")
            if word == "METHOD" and opt and opt not in ("STRUCTURE", "STRUC"):
                skipped[f"METHOD({opt})"] = skipped.get(f"METHOD({opt})", 0) + 1
                continue
            current[word] = _value(m.group(4), where, word)
            c.where[word] = where
            continue
        if word.startswith("TEMP") and "MAT" in up.split("=")[0]:
            raise MeshError(f"{where}: TEMPERATURE(MATERIAL): temperature-dependent materials are not supported")
        skipped[word] = skipped.get(word, 0) + 1
    chosen = dict(glob)
    if subcases:
        picks = []
        for where, sel in subcases:
            eff = {k: sel.get(k, glob.get(k)) for k in ("SPC", "MPC", "METHOD")}
            picks.append((where, eff))
        first_where, first = picks[0]
        for where, eff in picks[1:]:
            if eff != first:
                raise MeshError(f"{where}: this subcase selects {_sets(eff)}, the first ({first_where}) "
                                f"{_sets(first)}; flexgage solves one eigenproblem - keep one subcase")
        chosen = first
        if len(subcases) > 1:
            c.notes.append(f"{len(subcases)} subcases select the same sets ({_sets(first)}): solved once")
    c.spc, c.mpc, c.method = chosen.get("SPC"), chosen.get("MPC"), chosen.get("METHOD")
    if c.sol is not None and c.sol not in _MODAL_SOL:
        c.notes.append(f"SOL {c.sol} ({_STRUCTURE_SOL[c.sol]}): the normal modes of its structure are "
                       "solved (its loads do not change them)")
    if skipped:
        c.notes.append("control statements that do not change the modes, skipped: "
                       + ", ".join(f"{k} x{v}" if v > 1 else k for k, v in sorted(skipped.items())))
    return c


def _sets(sel: dict) -> str:
    return ", ".join(f"{k}={sel.get(k)}" for k in ("SPC", "MPC", "METHOD"))


def _sol(line: str, where: str) -> str:
    parts = re.split(r"[\s,=]+", line.strip().upper())
    if len(parts) < 2:
        raise MeshError(f"{where}: SOL without a solution sequence")
    sol = parts[1]
    if sol in _MODAL_SOL or sol in _STRUCTURE_SOL:
        return sol
    raise MeshError(f"{where}: SOL {sol} is not supported; flexgage solves normal modes (SOL 103) of "
                    "linear structures (SOL 101, 111 and 112 decks are read for their structure)")
