"""Property and material cards: PSHELL, PBAR, PBARL, PBEAM, PBEAML, PROD, PTUBE, PELAS, PBUSH,
MAT1. Each is checked and stored as a values dict; the builder turns the referenced ones into
sections (unreferenced properties cannot change the modes)."""

from __future__ import annotations

import numpy as np

from ..sections import NASTRAN_SHAPES

from ..errors import MeshError
from .state import NastranState
from .tokens import BulkCard, number

__all__ = ["HANDLERS", "mat1_constants"]


def _new(st: NastranState, pid: int, card: str, values: dict, w: str) -> None:
    if pid in st.properties:
        raise MeshError(f"{w}: property {pid} is defined twice (first at {st.properties[pid][2]})")
    st.properties[pid] = (card, values, w)


def pshell(st: NastranState, c: BulkCard) -> None:
    """``PSHELL, PID, MID1, T, MID2, 12I/T**3, MID3, TS/T, NSM`` + ``Z1, Z2, MID4``."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    v = {"mid1": number(c.field(2), w + f" {pid} MID1", int, 0),
         "t": number(c.field(3), w + f" {pid} T", float, np.nan),
         "mid2": number(c.field(4), w + f" {pid} MID2", int, 0),
         "ratio": number(c.field(5), w + f" {pid} 12I/T**3", float, 1.0),
         "mid3": number(c.field(6), w + f" {pid} MID3", int, 0),
         "nsm": number(c.field(8), w + f" {pid} NSM", float, 0.0),
         "mid4": number(c.field(11), w + f" {pid} MID4", int, 0)}
    _new(st, pid, "PSHELL", v, w)


def pbar(st: NastranState, c: BulkCard) -> None:
    """``PBAR, PID, MID, A, I1, I2, J, NSM`` + ``C1..F2`` + ``K1, K2, I12``."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    v = {"mid": number(c.field(2), w + f" {pid} MID", int),
         "A": number(c.field(3), w + f" {pid} A", float, 0.0),
         "I1": number(c.field(4), w + f" {pid} I1", float, 0.0),
         "I2": number(c.field(5), w + f" {pid} I2", float, 0.0),
         "J": number(c.field(6), w + f" {pid} J", float, 0.0),
         "nsm": number(c.field(7), w + f" {pid} NSM", float, 0.0),
         "I12": number(c.field(19), w + f" {pid} I12", float, 0.0),
         # K1, K2: shear area factors; blank = infinite shear stiffness (MSC QRG PBAR remark 4)
         "K": tuple(number(c.field(i), w + f" {pid} K{i - 16}", float, 0.0) for i in (17, 18))}
    _new(st, pid, "PBAR", v, w)


def _shape(c: BulkCard, w: str, pid: int) -> tuple[str, int]:
    group = c.field(3).strip().upper()
    if group and group not in ("MSCBML0", "MSCBMLO"):
        raise MeshError(f"{w} {pid}: GROUP {group} (user cross-sections) is not supported")
    shape = c.field(4).strip().upper()
    if shape not in NASTRAN_SHAPES:
        raise MeshError(f"{w} {pid}: section type {shape or '(blank)'} is not supported; use "
                        f"{', '.join(NASTRAN_SHAPES)}")
    return shape, NASTRAN_SHAPES[shape]


def pbarl(st: NastranState, c: BulkCard) -> None:
    """``PBARL, PID, MID, GROUP, TYPE`` + ``DIM1 ... DIMn, NSM``."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    shape, n = _shape(c, w, pid)
    dims = [number(c.field(9 + i), w + f" {pid} DIM{i + 1}", float) for i in range(n)]
    v = {"mid": number(c.field(2), w + f" {pid} MID", int), "shape": shape, "dims": dims,
         "nsm": number(c.field(9 + n), w + f" {pid} NSM", float, 0.0)}
    _new(st, pid, "PBARL", v, w)


def pbeam(st: NastranState, c: BulkCard) -> None:
    """``PBEAM`` of constant section: end A (``A, I1, I2, I12, J, NSM``), optional stations that
    repeat it, ``K1, K2, S1, S2, NSI, CW`` and the ``M/N`` offsets (must be 0)."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    names = ("A", "I1", "I2", "I12", "J", "nsm")
    a = {k: number(c.field(3 + i), w + f" {pid} {k}", float, 0.0) for i, k in enumerate(names)}
    f = c.fields
    so_words = ("YES", "YESA", "NO")
    pos = 8 if len(f) > 8 and f[8].strip().upper() in so_words else 16  # after end A (+ C..F)
    tail: list[str] = []
    while pos < len(f):
        block = f[pos:pos + 8]
        so = block[0].strip().upper() if block else ""
        if so in so_words:
            st_vals = [number(x, w + f" {pid} station", float, np.nan) for x in block[2:8]]
            for k, x in zip(names, st_vals):
                if not np.isnan(x) and not np.isclose(x, a[k], rtol=1e-9, atol=0.0):
                    raise MeshError(f"{w} {pid}: tapered PBEAM (a station with {k} = {x:g} vs {a[k]:g} at "
                                    "end A) is not supported")
            pos += 16 if so == "YES" else 8
            continue
        tail = f[pos:]
        break
    tail = tail + [""] * 16
    k1, k2 = (number(tail[i], w + f" {pid} K", float, 1.0) for i in (0, 1))
    extra = [number(x, w + f" {pid} NSI/CW/M/N", float, 0.0) for x in tail[4:16]]
    if any(extra):
        raise MeshError(f"{w} {pid}: non-structural inertia, warping (CW) or neutral-axis / mass "
                        "offsets from the shear centre are not supported (Euler-Bernoulli beam)")
    v = {"mid": number(c.field(2), w + f" {pid} MID", int), **a, "K": (k1, k2)}  # PBEAM: K default 1.0
    _new(st, pid, "PBEAM", v, w)


def pbeaml(st: NastranState, c: BulkCard) -> None:
    """``PBEAML, PID, MID, GROUP, TYPE`` + ``DIM1(A) ... NSM(A)`` [+ ``SO, X/XB, DIM1 ... NSM``]*
    of constant section."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    shape, n = _shape(c, w, pid)
    f = c.fields + [""] * 8
    dims = [number(f[8 + i], w + f" {pid} DIM{i + 1}(A)", float) for i in range(n)]
    nsm = number(f[8 + n], w + f" {pid} NSM(A)", float, 0.0)
    pos = 9 + n
    while pos < len(c.fields) and any(x.strip() for x in c.fields[pos:]):
        so = f[pos].strip().upper()
        if so not in ("YES", "NO", ""):
            raise MeshError(f"{w} {pid}: expected SO (YES/NO) of a station, got {so!r}")
        other = [number(f[pos + 2 + i], w + f" {pid} DIM{i + 1}", float, np.nan) for i in range(n + 1)]
        ref = dims + [nsm]
        for i, x in enumerate(other):
            if not np.isnan(x) and not np.isclose(x, ref[i], rtol=1e-9, atol=0.0):
                raise MeshError(f"{w} {pid}: tapered PBEAML (station dimensions differ from end A) is not "
                                "supported")
        pos += n + 3
    v = {"mid": number(c.field(2), w + f" {pid} MID", int), "shape": shape, "dims": dims, "nsm": nsm}
    _new(st, pid, "PBEAML", v, w)


def prod(st: NastranState, c: BulkCard) -> None:
    """``PROD, PID, MID, A, J, C, NSM``; ``PTUBE, PID, MID, OD, T, NSM, OD2``."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    mid = number(c.field(2), w + f" {pid} MID", int)
    if c.name == "PROD":
        v = {"mid": mid, "A": number(c.field(3), w + f" {pid} A", float),
             "J": number(c.field(4), w + f" {pid} J", float, 0.0),
             "nsm": number(c.field(6), w + f" {pid} NSM", float, 0.0)}
    else:
        od = number(c.field(3), w + f" {pid} OD", float)
        t = number(c.field(4), w + f" {pid} T", float, od / 2)
        od2 = number(c.field(6), w + f" {pid} OD2", float, od)
        if not np.isclose(od2, od):
            raise MeshError(f"{w} {pid}: tapered PTUBE is not supported")
        if not (od > 0 and 0 < t <= od / 2):
            raise MeshError(f"{w} {pid}: OD must be > 0 and 0 < T <= OD/2")
        ro, ri = np.float64(od) / 2, np.float64(od) / 2 - t  # numpy floats: overflow is inf, not an error
        v = {"mid": mid, "A": np.pi * (ro**2 - ri**2), "J": np.pi * (ro**4 - ri**4) / 2,
             "nsm": number(c.field(5), w + f" {pid} NSM", float, 0.0)}
    _new(st, pid, c.name, v, w)


def pelas(st: NastranState, c: BulkCard) -> None:
    """``PELAS, PID1, K1, GE1, S1, PID2, K2, GE2, S2``."""
    w = c.where
    for base in (1, 5):
        if c.field(base).strip():
            pid = number(c.field(base), w + " id", int)
            _new(st, pid, "PELAS", {"k": number(c.field(base + 1), w + f" {pid} K", float)}, w)


def pbush(st: NastranState, c: BulkCard) -> None:
    """``PBUSH, PID, "K", K1..K6`` (``"B"``, ``"GE"``, ``"RCV"`` lines: damping and stress
    recovery, skipped; ``"M"``: refused)."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    f = c.fields + [""] * 8
    k = None
    for pos in range(1, len(c.fields), 8):
        key = f[pos].strip().upper()
        if not key:
            continue
        if key == "K":
            k = [number(f[pos + 1 + i], w + f" {pid} K{i + 1}", float, 0.0) for i in range(6)]
        elif key == "M":
            raise MeshError(f"{w} {pid}: PBUSH mass (M) is not supported")
        elif key not in ("B", "GE", "RCV"):
            raise MeshError(f"{w} {pid}: PBUSH keyword {key!r} is not supported")
    if k is None:
        raise MeshError(f"{w} {pid}: PBUSH without stiffness (K) line")
    _new(st, pid, "PBUSH", {"k": k}, w)


def mat1(st: NastranState, c: BulkCard) -> None:
    """``MAT1, MID, E, G, NU, RHO, A, TREF, GE``."""
    w = c.where
    mid = number(c.field(1), w + " id", int)
    if mid in st.materials:
        raise MeshError(f"{w}: material {mid} is defined twice")
    v = {"E": number(c.field(2), w + f" {mid} E", float, np.nan),
         "G": number(c.field(3), w + f" {mid} G", float, np.nan),
         "nu": number(c.field(4), w + f" {mid} NU", float, np.nan),
         "rho": number(c.field(5), w + f" {mid} RHO", float, 0.0)}
    st.materials[mid] = (v, w)


def mat1_constants(v: dict, w: str) -> tuple[float, float, float, bool]:
    """``(E, G, nu, consistent)`` as Nastran completes MAT1: one of E, G, NU blank is computed
    from ``E = 2 (1 + NU) G``; E alone (NU = G = 0 in Nastran: no shear stiffness) or G alone
    is refused; all three given are used as given (``consistent`` says whether they agree).
    """
    E, G, nu = v["E"], v["G"], v["nu"]
    given = [not np.isnan(x) for x in (E, G, nu)]
    if given == [True, False, False] or given == [False, True, False]:
        raise MeshError(f"{w}: MAT1 with only {'E' if given[0] else 'G'}: Nastran sets the other two to 0 "
                        "(no shear or no extension stiffness); give NU as well")
    if not given[0] and not given[1]:
        raise MeshError(f"{w}: MAT1 needs E or G")
    if np.isnan(E):
        E = 2 * (1 + nu) * G
    elif np.isnan(G):
        G = E / (2 * (1 + nu))
    elif np.isnan(nu):
        nu = E / (2 * G) - 1
    if not (E > 0 and G > 0):
        raise MeshError(f"{w}: E and G must be > 0 (E = {E:g}, G = {G:g})")
    if not -1 < nu < 0.5:
        raise MeshError(f"{w}: Poisson's ratio {nu:g} outside (-1, 0.5)")
    consistent = bool(np.isclose(G, E / (2 * (1 + nu)), rtol=1e-3))
    return float(E), float(G), float(nu), consistent


HANDLERS = {"PSHELL": pshell, "PBAR": pbar, "PBARL": pbarl, "PBEAM": pbeam, "PBEAML": pbeaml,
            "PROD": prod, "PTUBE": prod, "PELAS": pelas, "PBUSH": pbush, "MAT1": mat1}

