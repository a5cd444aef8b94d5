"""Constraint cards: SPC, SPC1, SPCADD, MPC, MPCADD (selected by the case control), RBE2, RBAR,
RBE3 (always active)."""

from __future__ import annotations

from ..errors import MeshError
from .state import NastranState
from .tokens import BulkCard, components, is_real, number

__all__ = ["HANDLERS", "id_list"]

#: most ids a THRU range may list
_MAX_THRU = 10_000_000


def id_list(tokens: list[str], w: str, what: str = "G") -> list[int]:
    """Integers with ``a THRU b`` ranges (blank tokens skipped)."""
    toks = [t.strip().upper() for t in tokens if t.strip()]
    out: list[int] = []
    k = 0
    while k < len(toks):
        if k + 2 < len(toks) and toks[k + 1] == "THRU":
            a, b = number(toks[k], w + f" {what}", int), number(toks[k + 2], w + f" {what}", int)
            if b < a or b - a > _MAX_THRU:
                raise MeshError(f"{w}: bad THRU range {a} THRU {b}")
            out.extend(range(a, b + 1))
            k += 3
            continue
        if toks[k] == "THRU":
            raise MeshError(f"{w}: THRU without both ends")
        out.append(number(toks[k], w + f" {what}", int))
        k += 1
    return out


def spc1(st: NastranState, c: BulkCard) -> None:
    """``SPC1, SID, C, G1, G2, ...`` (``G1 THRU G2``)."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    comp = components(c.field(2), w + " C")
    if not comp:
        raise MeshError(f"{w}: SPC1 without components")
    st.spcs.setdefault(sid, []).append((id_list(c.fields[2:], w), comp, w))


def spc(st: NastranState, c: BulkCard) -> None:
    """``SPC, SID, G1, C1, D1, G2, C2, D2`` (enforced values D are zero for the modes)."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    for j in (2, 5):
        if c.field(j).strip():
            comp = components(c.field(j + 1), w + " C", allow_zero=True)
            if not comp:
                raise MeshError(f"{w}: SPC on grid {c.field(j).strip()} without components")
            d = number(c.field(j + 2), w + " D", float, 0.0)
            if d:
                st.notes.append(f"{w}: enforced value {d:g} ignored (a support in the modes)")
            st.spcs.setdefault(sid, []).append(([number(c.field(j), w + " G", int)], comp, w))


def spcadd_or_mpcadd(st: NastranState, c: BulkCard) -> None:
    """``SPCADD/MPCADD, SID, S1, S2, ...``."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    target = st.spcadd if c.name == "SPCADD" else st.mpcadd
    if sid in target:
        raise MeshError(f"{w}: {c.name} {sid} is defined twice")
    target[sid] = (id_list(c.fields[1:], w, "S"), w)


def mpc(st: NastranState, c: BulkCard) -> None:
    """``MPC, SID, G1, C1, A1, G2, C2, A2`` + ``, G3, C3, A3, G4, C4, A4``: ``sum A u = 0``,
    the first term dependent."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    f = c.fields + [""] * 8
    terms = []
    for start in range(1, len(c.fields), 8):  # each line: G C A G C A (fields 2-7 of the line)
        for j in (start, start + 3):
            g = f[j].strip()
            if not g:
                continue
            comp = components(f[j + 1], w + " C", allow_zero=True)
            if len(comp) != 1:
                raise MeshError(f"{w}: MPC term on grid {g} needs one component 1-6")
            terms.append((number(g, w + " G", int), int(comp) - 1, number(f[j + 2], w + " A", float)))
    if len(terms) < 2 or terms[0][2] == 0:
        raise MeshError(f"{w}: MPC needs a dependent term with a non-zero coefficient and another term")
    st.mpcs.setdefault(sid, []).append((terms, w))


def _grids_and_alpha(tokens: list[str], w: str) -> list[int]:
    """RBE2 grid list (THRU allowed) with an optional trailing thermal ALPHA (a real)."""
    toks = [t for t in tokens if t.strip()]
    if toks and is_real(toks[-1]):
        toks = toks[:-1]  # ALPHA: thermal expansion, no effect on the modes
    return id_list(toks, w)


def rbe2(st: NastranState, c: BulkCard) -> None:
    """``RBE2, EID, GN, CM, GM1, GM2, ...[, ALPHA]``: GM's components CM follow GN rigidly."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    gn = number(c.field(2), w + f" {eid} GN", int)
    cm = components(c.field(3), w + f" {eid} CM")
    if not cm:
        raise MeshError(f"{w} {eid}: RBE2 without dependent components CM")
    gms = _grids_and_alpha(c.fields[3:], w)
    if not gms:
        raise MeshError(f"{w} {eid}: RBE2 without dependent grids")
    st.new_element(eid, w)
    st.rigid.append(({"eid": eid, "master": gn, "slaves": gms, "dofs": cm}, w))


def rbar(st: NastranState, c: BulkCard) -> None:
    """``RBAR, EID, GA, GB, CNA, CNB, CMA, CMB, ALPHA``: a rigid bar; supported when one end
    carries all six independent DOFs (CNA = 123456 or CNB = 123456)."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    ga, gb = number(c.field(2), w + f" {eid} GA", int), number(c.field(3), w + f" {eid} GB", int)
    cna, cnb = components(c.field(4), w + f" {eid} CNA"), components(c.field(5), w + f" {eid} CNB")
    cma, cmb = components(c.field(6), w + f" {eid} CMA"), components(c.field(7), w + f" {eid} CMB")
    full = "123456"
    if cna == full and not cnb and not cma:
        master, slave, dep = ga, gb, cmb or full
    elif cnb == full and not cna and not cmb:
        master, slave, dep = gb, ga, cma or full
    else:
        raise MeshError(f"{w} {eid}: RBAR with independent DOFs split between its ends (CNA={cna or '-'}, "
                        f"CNB={cnb or '-'}) is not supported; use CNA=123456")
    st.new_element(eid, w)
    st.rigid.append(({"eid": eid, "master": master, "slaves": [slave], "dofs": dep}, w))


def rbe3(st: NastranState, c: BulkCard) -> None:
    """``RBE3, EID, , REFGRID, REFC, WT1, C1, G1,1, G1,2, ... WT2, C2, G2,1 ...``: the reference
    moves as the weighted rigid fit of the independent translations (``UM``: refused)."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    ref = number(c.field(3), w + f" {eid} REFGRID", int)
    refc = components(c.field(4), w + f" {eid} REFC")
    if not refc:
        raise MeshError(f"{w} {eid}: RBE3 without reference components REFC")
    toks = [t.strip().upper() for t in c.fields[4:] if t.strip()]
    groups: list[tuple[float, str, list[int]]] = []
    k = 0
    while k < len(toks):
        t = toks[k]
        if t in ("UM", "ALPHA", "TREF"):
            if t == "UM":
                raise MeshError(f"{w} {eid}: RBE3 with UM (moved dependent DOFs) is not supported")
            break
        if not is_real(t):
            raise MeshError(f"{w} {eid}: expected a weight (a real), got {t!r}")
        wt = number(t, w + f" {eid} WT", float)
        if k + 1 >= len(toks):
            raise MeshError(f"{w} {eid}: weight {wt:g} without components and grids")
        comp = components(toks[k + 1], w + f" {eid} C")
        k += 2
        grids = []
        while k < len(toks) and not is_real(toks[k]) and toks[k] not in ("UM", "ALPHA", "TREF"):
            grids.append(number(toks[k], w + f" {eid} G", int))
            k += 1
        if not grids:
            raise MeshError(f"{w} {eid}: weight {wt:g} without grids")
        if set(comp) - set("123"):
            raise MeshError(f"{w} {eid}: independent rotations (C = {comp}) are not supported; use "
                            "translations (123)")
        groups.append((wt, comp, grids))
    if not groups:
        raise MeshError(f"{w} {eid}: RBE3 without independent grids")
    st.new_element(eid, w)
    st.rbe3.append(({"eid": eid, "ref": ref, "refc": refc, "groups": groups}, w))


HANDLERS = {"SPC1": spc1, "SPC": spc, "SPCADD": spcadd_or_mpcadd, "MPCADD": spcadd_or_mpcadd,
            "MPC": mpc, "RBE2": rbe2, "RBAR": rbar, "RBE3": rbe3}
