"""One handler per Nastran bulk card, from the dispatch table :data:`HANDLERS`.

Every card is applied (a handler here or in :mod:`.elements`, :mod:`.properties`,
:mod:`.constraints`), skipped because it cannot change the normal modes (:data:`SKIPPED`,
listed in one note), or refused with ``file, line n, CARD`` and why; element families the
solver does not have are refused once, with their counts (:data:`REFUSED_ELEMENTS`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import MeshError
from . import constraints, elements, properties
from .state import NastranState
from .tokens import BulkCard, FastBlock, bulk_cards, number

__all__ = ["HANDLERS", "SKIPPED", "REFUSED_ELEMENTS", "dispatch"]

Handler = Callable[[NastranState, BulkCard], None]


def grid(st: NastranState, c: BulkCard) -> None:
    """``GRID, ID, CP, X1, X2, X3, CD, PS, SEID`` (blank CP/CD/PS/SEID from GRDSET)."""
    w = c.where
    gid = number(c.field(1), w + " id", int)
    d = st.grdset
    cp = number(c.field(2), w + f" {gid} CP", int, d.get("cp", 0))
    cd = number(c.field(6), w + f" {gid} CD", int, d.get("cd", 0))
    ps = c.field(7).strip() or d.get("ps", "")
    seid = number(c.field(8), w + f" {gid} SEID", int, d.get("seid", 0))
    if seid:
        raise MeshError(f"{w} {gid}: superelement {seid} is not supported")
    if cd < 0:
        raise MeshError(f"{w} {gid}: CD = {cd} (fluid grid) is not supported")
    from .tokens import components

    st.grid_ps.append(components(ps, w + f" {gid} PS", allow_zero=True))
    st.grid_ids.append(gid)
    st.grid_cp.append(cp)
    st.grid_cd.append(cd)
    st.grid_x.append(tuple(number(c.field(i), w + f" {gid} X{i - 2}", float, 0.0) for i in (3, 4, 5)))
    st.grid_where.append(w)
    st.grid_seq.append(c.seq)


def grdset(st: NastranState, c: BulkCard) -> None:
    """``GRDSET, , CP, , , , CD, PS, SEID``: defaults for the blank GRID fields."""
    w = c.where
    if st.grdset:
        raise MeshError(f"{w}: only one GRDSET is allowed")
    st.grdset = {"cp": number(c.field(2), w + " CP", int, 0), "cd": number(c.field(6), w + " CD", int, 0),
                 "ps": c.field(7).strip(), "seid": number(c.field(8), w + " SEID", int, 0)}


def cord2(st: NastranState, c: BulkCard) -> None:
    """``CORD2R/C/S, CID, RID, A1, A2, A3, B1, B2, B3, C1, C2, C3`` (two per card allowed
    only for CORD1; CORD2 is one system)."""
    w = c.where
    cid = number(c.field(1), w + " CID", int)
    rid = number(c.field(2), w + f" {cid} RID", int, 0)
    pts = [[number(c.field(3 + 3 * k + j), w + f" {cid} {'ABC'[k]}{j + 1}", float, 0.0) for j in range(3)]
           for k in range(3)]
    st.coords.add(cid, c.name[-1], 2, rid, pts, w)


def cord1(st: NastranState, c: BulkCard) -> None:
    """``CORD1R/C/S, CIDA, G1A, G2A, G3A, CIDB, G1B, G2B, G3B``."""
    w = c.where
    for base in (1, 5):
        if not c.field(base).strip():
            continue
        cid = number(c.field(base), w + " CID", int)
        g = [number(c.field(base + k), w + f" {cid} G{k}", int) for k in (1, 2, 3)]
        st.coords.add(cid, c.name[-1], 1, 0, g, w)


def param(st: NastranState, c: BulkCard) -> None:
    """``PARAM, NAME, V1, V2``: collected, applied by the builder (WTMASS, COUPMASS, ...)."""
    name = c.field(1).strip().upper()
    if not name:
        raise MeshError(f"{c.where}: PARAM without a name")
    st.params.append((name, [c.field(2).strip().upper(), c.field(3).strip().upper()], c.where))


def eigrl(st: NastranState, c: BulkCard) -> None:
    """``EIGRL, SID, V1, V2, ND``: frequency range (Hz) and number of roots."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    v1 = number(c.field(2), w + " V1", float, np.nan)
    v2 = number(c.field(3), w + " V2", float, np.nan)
    nd = number(c.field(4), w + " ND", int, 0)
    _method(st, sid, nd, v1, v2, w)


def eigr(st: NastranState, c: BulkCard) -> None:
    """``EIGR, SID, METHOD, F1, F2, NE, ND`` (any method: the range and the count)."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    f1 = number(c.field(3), w + " F1", float, np.nan)
    f2 = number(c.field(4), w + " F2", float, np.nan)
    nd = number(c.field(6), w + " ND", int, 0) or number(c.field(5), w + " NE", int, 0)
    _method(st, sid, nd, f1, f2, w)


def _method(st: NastranState, sid: int, nd: int, f1: float, f2: float, w: str) -> None:
    if sid in st.methods:
        raise MeshError(f"{w}: eigenvalue method {sid} is defined twice")
    if nd < 0:
        raise MeshError(f"{w}: number of roots must be >= 0, got {nd}")
    lo = None if np.isnan(f1) else f1
    hi = None if np.isnan(f2) else f2
    if lo is not None and hi is not None and hi <= lo:
        raise MeshError(f"{w}: upper frequency {hi} <= lower {lo}")
    if nd == 0 and hi is None:
        raise MeshError(f"{w}: neither a number of roots nor an upper frequency")
    st.methods[sid] = (nd or None, lo, hi, w)


def enddata(st: NastranState, c: BulkCard) -> None:  # pragma: no cover - ENDDATA ends the text
    """``ENDDATA``."""


#: bulk cards that cannot change the normal modes of a linear structure: loads and their
#: tables, dynamic-response and output data, damping, thermal materials, optimisation.
SKIPPED = frozenset({
    "FORCE", "FORCE1", "FORCE2", "MOMENT", "MOMENT1", "MOMENT2", "PLOAD", "PLOAD1", "PLOAD2", "PLOAD4",
    "PLOADX1", "GRAV", "LOAD", "ACCEL", "ACCEL1", "RFORCE", "TEMP", "TEMPD", "TEMPP1", "TEMPRB", "DAREA",
    "DLOAD", "RLOAD1", "RLOAD2", "TLOAD1", "TLOAD2", "DPHASE", "DELAY", "FREQ", "FREQ1", "FREQ2", "FREQ3",
    "FREQ4", "FREQ5", "TSTEP", "TSTEPNL", "NLPARM", "TABLED1", "TABLED2", "TABLED3", "TABLED4",
    "TABDMP1", "SPCD", "SUPORT", "SUPORT1", "PLOTEL", "CDAMP1", "CDAMP2", "PDAMP", "CVISC", "PVISC",
    "MAT4", "MAT5", "DESVAR", "DRESP1", "DRESP2", "DCONSTR", "DCONADD", "DVPREL1", "DVPREL2",
    "DOPTPRM", "DLINK", "DEQATN", "DTABLE", "SET1", "SET3", "MONPNT1", "EPOINT", "USET", "USET1",
    "RANDPS", "RANDT1", "SDAMP", "DTI",
})

#: element cards of families the solver does not have (solids, composites' elements, ...)
REFUSED_ELEMENTS = {
    "CHEXA": "solid", "CTETRA": "solid", "CPENTA": "solid", "CPYRAM": "solid", "CPYRA": "solid",
    "CSHEAR": "shear panel", "CQUADX": "axisymmetric", "CTRIAX": "axisymmetric", "CTRIAX6": "axisymmetric",
    "CQUAD": "9-node shell", "CBEND": "curved beam", "CGAP": "gap", "CWELD": "weld", "CFAST": "fastener",
    "CBUSH1D": "1-D bush", "CBUSH2D": "2-D bush", "CELAS3": "scalar-point spring",
    "CELAS4": "scalar-point spring", "CMASS1": "scalar mass", "CMASS2": "scalar mass",
    "CMASS3": "scalar mass", "CMASS4": "scalar mass", "GENEL": "general element", "CRAC2D": "crack",
    "CRAC3D": "crack", "CSEAM": "seam",
}

#: cards that change the modal problem and are not supported, with why
_REFUSED_CARDS = {
    "PCOMP": "composite laminates (PCOMP/MAT8) are not supported",
    "PCOMPG": "composite laminates are not supported", "MAT2": "anisotropic shell materials are not supported",
    "MAT8": "orthotropic materials are not supported", "MAT9": "anisotropic materials are not supported",
    "MATT1": "temperature-dependent materials are not supported", "MATS1": "nonlinear materials are not supported",
    "RBE1": "RBE1 is not supported (use RBE2/RBAR)", "RSPLINE": "RSPLINE is not supported",
    "RROD": "RROD is not supported", "RBAR1": "RBAR1 is not supported (use RBAR)",
    "RTRPLT": "RTRPLT is not supported", "SPOINT": "scalar points are not supported",
    "DMIG": "direct matrix input is not supported", "ASET": "Guyan reduction (ASET) changes the modes",
    "ASET1": "Guyan reduction (ASET1) changes the modes", "OMIT": "Guyan reduction (OMIT) changes the modes",
    "OMIT1": "Guyan reduction (OMIT1) changes the modes", "QSET": "component modes are not supported",
    "QSET1": "component modes are not supported", "BSET": "component modes are not supported",
    "BSET1": "component modes are not supported", "CSET": "component modes are not supported",
    "CSET1": "component modes are not supported", "SEBSET": "superelements are not supported",
    "CONV": "heat transfer is not supported", "BCTSET": "contact is not supported",
    "BSURF": "contact is not supported", "BCPROP": "contact is not supported",
    "PBEAM3": "3-node beams are not supported", "PBRSECT": "arbitrary bar sections are not supported",
    "PBMSECT": "arbitrary beam sections are not supported", "PSOLID": "solid properties are not supported",
    "PSHEAR": "shear panels are not supported", "PCOMPLS": "composite solids are not supported",
    "PBCOMP": "composite beams are not supported", "PBEND": "curved beams are not supported",
    "PWELD": "welds are not supported", "PFAST": "fasteners are not supported", "PGAP": "gaps are not supported",
}


def _refused_card(st: NastranState, c: BulkCard) -> None:
    raise MeshError(f"{c.where}: {_REFUSED_CARDS[c.name]}")


def _refused_element(st: NastranState, c: BulkCard) -> None:
    n, first = st.refused.get(c.name, (0, c.where))
    st.refused[c.name] = (n + 1, first)


def _skipped(st: NastranState, c: BulkCard) -> None:
    st.skipped[c.name] = st.skipped.get(c.name, 0) + 1


#: MYSTRAN ``DEBUG`` switches read in MYSTRAN's source to leave the eigenvalues alone: 185 (also
#: seek eigenvalues of massless DOFs), 192 (grid point force balance summary; thermal loads of
#: solids), 200 (the ANS output file); any switch at 0 is MYSTRAN's default
DEBUG_QUIET = frozenset({185, 192, 200})


def debug(st: NastranState, c: BulkCard) -> None:
    """MYSTRAN's ``DEBUG, INDEX, VALUE`` (not a Nastran card): the switches of
    :data:`DEBUG_QUIET` and any at 0 are skipped (noted); others are refused, naming them."""
    w = c.where
    index = number(c.field(1), w + " DEBUG index", int)
    value = number(c.field(2), w + f" DEBUG {index} value", int, 0)
    if value and index not in DEBUG_QUIET:
        raise MeshError(f"{w}: MYSTRAN DEBUG {index} = {value} is not known to leave the modes unchanged "
                        f"(skipped: DEBUG {', '.join(map(str, sorted(DEBUG_QUIET)))})")
    key = f"DEBUG {index} (MYSTRAN)"
    st.skipped[key] = st.skipped.get(key, 0) + 1


HANDLERS: dict[str, Handler] = {
    "GRID": grid, "GRDSET": grdset,
    "CORD2R": cord2, "CORD2C": cord2, "CORD2S": cord2, "CORD1R": cord1, "CORD1C": cord1, "CORD1S": cord1,
    "PARAM": param, "EIGRL": eigrl, "EIGR": eigr, "DEBUG": debug,
    **elements.HANDLERS, **properties.HANDLERS, **constraints.HANDLERS,
    **{name: _skipped for name in SKIPPED},
    **{name: _refused_element for name in REFUSED_ELEMENTS},
    **{name: _refused_card for name in _REFUSED_CARDS if _REFUSED_CARDS[name]},
}


def fast(st: NastranState, b: FastBlock) -> None:
    """GRID/CQUAD4/CTRIA3 lines read as one array; rows that do not parse cleanly (or use
    fields the fast path leaves alone) go through the card handlers."""
    from .fastpath import grid_fields, shell_fields

    if b.name == "GRID":
        gid, cp, xyz, cd, ok = grid_fields(b.lines, b.rows)
        d = st.grdset
        cp = np.where(cp < 0, d.get("cp", 0), cp)
        cd = np.where(cd < 0, d.get("cd", 0), cd)
        if d.get("ps") or d.get("seid"):
            ok[:] = False
        if ok.any():
            st.grid_blocks.append({"ids": gid[ok], "cp": cp[ok], "x": xyz[ok], "cd": cd[ok], "file": b.file,
                                   "lines": b.line_numbers[ok], "seq": b.seq[ok]})
    else:
        k = 4 if b.name == "CQUAD4" else 3
        eid, pid, g, ok = shell_fields(b.lines, b.rows, k)
        pid = np.where(pid < 0, eid, pid)
        if ok.any():
            st.shell_blocks["quad4" if k == 4 else "tri3"].append(
                {"eid": eid[ok], "pid": pid[ok], "conn": g[ok], "file": b.file,
                 "lines": b.line_numbers[ok], "seq": b.seq[ok]})
    for i in np.flatnonzero(~ok).tolist():  # the card-by-card path names what is wrong
        line = int(b.line_numbers[i])
        for c in bulk_cards([(b.file, line, b.text(i))], fast=False):
            c.seq = int(b.seq[i])
            dispatch(st, c)


def dispatch(st: NastranState, c: BulkCard) -> None:
    """Apply ``c`` by its handler; a card without one is refused."""
    handler = HANDLERS.get(c.name)
    if handler is None:
        raise MeshError(f"{c.where}: unsupported card {c.name} (it might change the modes; "
                        "see docs/meshes.md for the supported cards)")
    handler(st, c)
