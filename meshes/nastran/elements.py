"""Element cards: shells (CQUAD4, CTRIA3 and their R variants), bars/beams/rods (CBAR, CBEAM,
CROD, CTUBE, CONROD with BAROR/BEAMOR defaults), concentrated masses (CONM2, CONM1), springs
(CELAS1, CELAS2, CBUSH). Values are checked and stored; the builder resolves ids, frames and
properties."""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from .state import ElementRow, LineRow, NastranState
from .tokens import BulkCard, components, is_real, number

__all__ = ["HANDLERS"]

_SHELLS = {"CTRIA3": ("tri3", 3), "CQUAD4": ("quad4", 4), "CTRIAR": ("tri3", 3), "CQUADR": ("quad4", 4)}


def shell(st: NastranState, c: BulkCard) -> None:
    """``CQUAD4, EID, PID, G1, G2, G3, G4, THETA/MCID, ZOFFS`` + ``, , TFLAG, T1..T4`` (CTRIA3:
    three grids; ``, , TFLAG, T1..T3`` on the continuation)."""
    kind, k = _SHELLS[c.name]
    w = c.where
    eid = number(c.field(1), w + " id", int)
    pid = number(c.field(2), w + f" {eid} PID", int, eid)
    g = [number(c.field(3 + i), w + f" {eid} G{i + 1}", int) for i in range(k)]
    zo = c.field(4 + k).strip()
    zoffs = number(zo, w + f" {eid} ZOFFS", float) if zo else None
    tflag = number(c.field(11), w + f" {eid} TFLAG", int, 0)
    if tflag not in (0, 1):
        raise MeshError(f"{w} {eid}: TFLAG must be 0 or 1, got {tflag}")
    corners = [number(c.field(12 + i), w + f" {eid} T{i + 1}", float) if c.field(12 + i).strip() else None
               for i in range(k)]
    st.new_element(eid, w)
    st.shells[kind].append(ElementRow(eid, pid, g, zoffs, tflag, corners, w, c.seq))
    if c.name.endswith("R"):
        st.skipped[f"{c.name} (read as {c.name[:-1]})"] = st.skipped.get(f"{c.name} (read as {c.name[:-1]})", 0) + 1


def shell_quadratic(st: NastranState, c: BulkCard) -> None:
    """``CQUAD8, EID, PID, G1..G6`` + ``G7, G8, T1..T4, THETA/MCID, ZOFFS`` + ``TFLAG``; ``CTRIA6,
    EID, PID, G1..G6`` + ``THETA/MCID, ZOFFS, T1..T3, TFLAG``. Mid-side grids are required;
    the builder splits the element into four flat facets through them (``meshes.split``)."""
    quad = c.name == "CQUAD8"
    k = 8 if quad else 6
    w = c.where
    eid = number(c.field(1), w + " id", int)
    pid = number(c.field(2), w + f" {eid} PID", int, eid)
    if any(not c.field(3 + i).strip() for i in range(k)):
        raise MeshError(f"{w} {eid}: blank mid-side grids are not supported (give all {k} grids)")
    g = [number(c.field(3 + i), w + f" {eid} G{i + 1}", int) for i in range(k)]
    zfield, tfirst, tflag_field = (16, 11, 17) if quad else (10, 11, 14)
    zo = c.field(zfield).strip()
    zoffs = number(zo, w + f" {eid} ZOFFS", float) if zo else None
    if any(c.field(tfirst + i).strip() for i in range(k // 2)) or c.field(tflag_field).strip():
        raise MeshError(f"{w} {eid}: corner thicknesses T1..T{k // 2} / TFLAG on {c.name} are not supported "
                        "(use the PSHELL thickness)")
    st.new_element(eid, w)
    st.quadratic["quad8" if quad else "tri6"].append(ElementRow(eid, pid, g, zoffs, 0, [None] * (k // 2), w,
                                                                c.seq))


def _orientation(c: BulkCard, w: str, eid: int, defaults: dict) -> tuple[np.ndarray | None, int | None]:
    f5, f6, f7 = (c.field(i).strip() for i in (5, 6, 7))
    if not (f5 or f6 or f7):
        if "g0" in defaults or "vector" in defaults:
            return defaults.get("vector"), defaults.get("g0")
        return None, None
    if f5 and not is_real(f5) and not f6 and not f7:
        return None, number(f5, w + f" {eid} G0", int)
    return np.array([number(f, w + f" {eid} X{i + 1}", float, 0.0) for i, f in enumerate((f5, f6, f7))]), None


def bar_or_beam(st: NastranState, c: BulkCard) -> None:
    """``CBAR/CBEAM, EID, PID, GA, GB, X1/G0, X2, X3, OFFT`` + ``PA, PB, W1A, W2A, W3A, W1B,
    W2B, W3B`` (CBEAM: + ``SA, SB``)."""
    w = c.where
    d = st.bar_default if c.name == "CBAR" else st.beam_default
    eid = number(c.field(1), w + " id", int)
    pid = number(c.field(2), w + f" {eid} PID", int, d.get("pid", eid))
    g = [number(c.field(3), w + f" {eid} GA", int), number(c.field(4), w + f" {eid} GB", int)]
    vec, g0 = _orientation(c, w, eid, d)
    if vec is None and g0 is None:
        raise MeshError(f"{w} {eid}: no orientation vector (X1-X3 or G0, or a {c.name[1:]}OR default)")
    offt = (c.field(8).strip().upper() or d.get("offt", "GGG"))
    if c.name == "CBEAM" and offt and offt[0].isdigit():
        raise MeshError(f"{w} {eid}: BIT (beam-p) is not supported")
    if len(offt) != 3 or offt[0] not in "GB" or any(ch not in "GBO" for ch in offt[1:]):
        raise MeshError(f"{w} {eid}: OFFT {offt!r} is not one of the Nastran codes (GGG, BGG, GOO, ...)")
    pa, pb = c.field(9).strip(), c.field(10).strip()
    if (pa and pa != "0") or (pb and pb != "0"):
        raise MeshError(f"{w} {eid}: pin flags PA/PB (released end DOFs) are not supported")
    wa = np.array([number(c.field(11 + i), w + f" {eid} W{i + 1}A", float, 0.0) for i in range(3)])
    wb = np.array([number(c.field(14 + i), w + f" {eid} W{i + 1}B", float, 0.0) for i in range(3)])
    if c.name == "CBEAM" and (c.field(17).strip() or c.field(18).strip()):
        raise MeshError(f"{w} {eid}: warping scalar points SA/SB are not supported")
    st.new_element(eid, w)
    st.lines.append(LineRow(c.name, eid, pid, g, vec, g0, offt, wa, wb, w))


def bar_default(st: NastranState, c: BulkCard) -> None:
    """``BAROR/BEAMOR, , PID, , , X1/G0, X2, X3, OFFT``: defaults of blank CBAR/CBEAM fields."""
    w = c.where
    d = st.bar_default if c.name == "BAROR" else st.beam_default
    if d:
        raise MeshError(f"{w}: only one {c.name} is allowed")
    if c.field(2).strip():
        d["pid"] = number(c.field(2), w + " PID", int)
    vec, g0 = _orientation(c, w, 0, {})
    if vec is not None:
        d["vector"] = vec
    if g0 is not None:
        d["g0"] = g0
    if c.field(8).strip():
        d["offt"] = c.field(8).strip().upper()


def rod(st: NastranState, c: BulkCard) -> None:
    """``CROD/CTUBE, EID, PID, G1, G2``; ``CONROD, EID, G1, G2, MID, A, J, C, NSM``."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    zero = np.zeros(3)
    if c.name == "CONROD":
        g = [number(c.field(2), w + f" {eid} G1", int), number(c.field(3), w + f" {eid} G2", int)]
        props = {"mid": number(c.field(4), w + f" {eid} MID", int),
                 "A": number(c.field(5), w + f" {eid} A", float),
                 "J": number(c.field(6), w + f" {eid} J", float, 0.0),
                 "nsm": number(c.field(8), w + f" {eid} NSM", float, 0.0)}
        pid = -eid  # an own property per CONROD
        st.properties[pid] = ("CONROD", props, w)
    else:
        pid = number(c.field(2), w + f" {eid} PID", int, eid)
        g = [number(c.field(3), w + f" {eid} G1", int), number(c.field(4), w + f" {eid} G2", int)]
    st.new_element(eid, w)
    st.lines.append(LineRow(c.name, eid, pid, g, None, None, "GGG", zero, zero, w))


def conm2(st: NastranState, c: BulkCard) -> None:
    """``CONM2, EID, G, CID, M, X1, X2, X3`` + ``I11, I21, I22, I31, I32, I33``."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    v = {"eid": eid, "grid": number(c.field(2), w + f" {eid} G", int),
         "cid": number(c.field(3), w + f" {eid} CID", int, 0),
         "m": number(c.field(4), w + f" {eid} M", float, 0.0),
         "x": np.array([number(c.field(5 + i), w + f" {eid} X{i + 1}", float, 0.0) for i in range(3)]),
         "i": [number(c.field(9 + i), w + f" {eid} I", float, 0.0) for i in range(6)]}
    if v["cid"] < -1:
        raise MeshError(f"{w} {eid}: CID must be >= -1")
    if v["m"] < 0:
        raise MeshError(f"{w} {eid}: negative mass {v['m']}")
    st.new_element(eid, w)
    st.conm2.append((v, w))


def conm1(st: NastranState, c: BulkCard) -> None:
    """``CONM1, EID, G, CID, M11, M21, M22, M31, M32, M33`` + the rest of the lower triangle."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    vals = [number(c.field(4 + i), w + f" {eid} M", float, 0.0) for i in range(21)]
    M = np.zeros((6, 6))
    M[np.tril_indices(6)] = vals  # row-wise lower triangle: M11, M21, M22, M31, ...
    M = M + np.tril(M, -1).T
    st.new_element(eid, w)
    st.conm1.append(({"eid": eid, "grid": number(c.field(2), w + f" {eid} G", int),
                      "cid": number(c.field(3), w + f" {eid} CID", int, 0), "M": M}, w))


def celas(st: NastranState, c: BulkCard) -> None:
    """``CELAS1, EID, PID, G1, C1, G2, C2``; ``CELAS2, EID, K, G1, C1, G2, C2, GE, S``."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    v: dict = {"eid": eid}
    if c.name == "CELAS1":
        v["pid"] = number(c.field(2), w + f" {eid} PID", int, eid)
    else:
        v["k"] = number(c.field(2), w + f" {eid} K", float)
    ends = []
    for j in (3, 5):
        gtxt, ctxt = c.field(j).strip(), c.field(j + 1).strip()
        if not gtxt or gtxt == "0":
            if ctxt and ctxt != "0":
                raise MeshError(f"{w} {eid}: component {ctxt} on a grounded terminal")
            continue
        comp = components(ctxt, w + f" {eid} C", allow_zero=True)
        if len(comp) != 1:
            raise MeshError(f"{w} {eid}: a grid terminal needs one component 1-6 (scalar points are not supported)")
        ends.append((number(gtxt, w + f" {eid} G", int), int(comp) - 1))
    if not ends:
        raise MeshError(f"{w} {eid}: both terminals are grounded")
    v["ends"] = ends
    st.new_element(eid, w)
    st.celas.append((v, w))


def cbush(st: NastranState, c: BulkCard) -> None:
    """``CBUSH, EID, PID, GA, GB, GO/X1, X2, X3, CID`` + ``S, OCID, S1, S2, S3``."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    vec, g0 = _orientation(c, w, eid, {})
    gb = c.field(4).strip()
    v = {"eid": eid, "pid": number(c.field(2), w + f" {eid} PID", int, eid),
         "ga": number(c.field(3), w + f" {eid} GA", int),
         "gb": number(gb, w + f" {eid} GB", int) if gb else None,
         "vector": vec, "g0": g0,
         "cid": number(c.field(8), w + f" {eid} CID", int) if c.field(8).strip() else None,
         "s": number(c.field(9), w + f" {eid} S", float, 0.5),
         "ocid": number(c.field(10), w + f" {eid} OCID", int, -1),
         "soff": np.array([number(c.field(11 + i), w + f" {eid} S{i + 1}", float, 0.0) for i in range(3)])}
    if not 0.0 <= v["s"] <= 1.0:
        raise MeshError(f"{w} {eid}: S must be within 0..1")
    st.new_element(eid, w)
    st.cbush.append((v, w))


HANDLERS = {
    **{name: shell for name in _SHELLS}, "CQUAD8": shell_quadratic, "CTRIA6": shell_quadratic,
    "CBAR": bar_or_beam, "CBEAM": bar_or_beam, "BAROR": bar_default, "BEAMOR": bar_default,
    "CROD": rod, "CTUBE": rod, "CONROD": rod,
    "CONM2": conm2, "CONM1": conm1,
    "CELAS1": celas, "CELAS2": celas, "CBUSH": cbush,
}
