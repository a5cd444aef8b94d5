"""One handler per Nastran bulk card, from the dispatch table :data:`HANDLERS`.

Each handler ``handler(state, card)`` reads one :class:`~.tokens.BulkCard` into the
:class:`~.state.NastranState`; problems are :class:`~meshes.errors.MeshError` naming the file,
line and card.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import MeshError
from ..mesh import Material
from .state import NastranState
from .tokens import BulkCard, number

__all__ = ["HANDLERS", "dispatch"]

_SHELLS = {"CTRIA3": ("tri3", 3), "CQUAD4": ("quad4", 4)}
_LINES = {"CBAR": "PBAR", "CBEAM": "PBEAM", "CROD": "PROD"}

Handler = Callable[[NastranState, BulkCard], None]


def grid(st: NastranState, c: BulkCard) -> None:
    """``GRID, ID, CP, X1, X2, X3, CD`` (basic system only)."""
    w = c.where
    gid = number(c.field(1), w + " id", int)
    cp = number(c.field(2), w + f" {gid} CP", int, 0)
    cd = number(c.field(6), w + f" {gid} CD", int, 0)
    if cp != 0 or cd != 0:
        raise MeshError(f"{w} {gid}: coordinate system {cp or cd} is not supported; "
                        f"export the grid in the basic system (CP = CD = 0)")
    st.xyz.append(tuple(number(c.field(i), w + f" {gid} X{i - 2}", float, 0.0) for i in (3, 4, 5)))
    st.grid_ids.append(gid)


def shell_element(st: NastranState, c: BulkCard) -> None:
    """``CTRIA3``/``CQUAD4, EID, PID, G1 ...``."""
    kind, k = _SHELLS[c.name]
    w = c.where
    eid = number(c.field(1), w + " id", int)
    pid = number(c.field(2), w + f" {eid} PID", int, eid)
    g = [number(c.field(3 + i), w + f" {eid} G{i + 1}", int) for i in range(k)]
    st.elements[kind].append((eid, pid, g))


def line_element(st: NastranState, c: BulkCard) -> None:
    """``CBAR``/``CBEAM``/``CROD, EID, PID, GA, GB``."""
    w = c.where
    eid = number(c.field(1), w + " id", int)
    pid = number(c.field(2), w + f" {eid} PID", int, eid)
    g = [number(c.field(3 + i), w + f" {eid} G{i + 1}", int) for i in range(2)]
    st.elements["line2"].append((eid, pid, g))
    st.line_property[pid] = _LINES[c.name]


def pshell(st: NastranState, c: BulkCard) -> None:
    """``PSHELL, PID, MID1, T``."""
    w = c.where
    pid = number(c.field(1), w + " id", int)
    mid = number(c.field(2), w + f" {pid} MID1", int)
    t = number(c.field(3), w + f" {pid} T", float)
    if not t > 0:
        raise MeshError(f"{w} {pid}: thickness must be positive, got {t}")
    if pid in st.pshell:
        raise MeshError(f"{w}: PSHELL {pid} is defined twice")
    st.pshell[pid] = (mid, t)


def mat1(st: NastranState, c: BulkCard) -> None:
    """``MAT1, MID, E, G, NU, RHO``."""
    w = c.where
    mid = number(c.field(1), w + " id", int)
    E = number(c.field(2), w + f" {mid} E", float, np.nan)
    G = number(c.field(3), w + f" {mid} G", float, np.nan)
    nu = number(c.field(4), w + f" {mid} NU", float, np.nan)
    rho = number(c.field(5), w + f" {mid} RHO", float, 0.0)
    if np.isnan(E) and not (np.isnan(G) or np.isnan(nu)):
        E = 2 * G * (1 + nu)
    if np.isnan(nu) and not (np.isnan(G) or np.isnan(E)):
        nu = E / (2 * G) - 1
    if np.isnan(nu) and np.isnan(G):
        nu = 0.0
    if not (np.isfinite(E) and E > 0):
        raise MeshError(f"{w} {mid}: Young's modulus missing or not positive")
    if not -1 < nu < 0.5:
        raise MeshError(f"{w} {mid}: Poisson's ratio {nu} outside (-1, 0.5)")
    if rho < 0 or not np.isfinite(rho):
        raise MeshError(f"{w} {mid}: density {rho} is negative")
    st.mat1[mid] = Material(f"MAT1_{mid}", float(E), float(nu), float(rho))


def spc1(st: NastranState, c: BulkCard) -> None:
    """``SPC1, SID, C, G1, G2, ...`` or ``G1, THRU, G2``."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    comp = c.field(2).strip()
    rest = [x for x in c.fields[2:] if x.strip()]
    if len(rest) == 3 and rest[1].strip().upper() == "THRU":
        a, b = (number(rest[0], w, int), number(rest[2], w, int))
        if b < a or b - a > 10_000_000:
            raise MeshError(f"{w}: bad THRU range {a} THRU {b}")
        nodes = list(range(a, b + 1))
    else:
        nodes = [number(x, w + " G", int) for x in rest]
    st.spcs.append((sid, comp, nodes))


def spc(st: NastranState, c: BulkCard) -> None:
    """``SPC, SID, G1, C1, D1, G2, C2, D2``."""
    w = c.where
    sid = number(c.field(1), w + " SID", int)
    for j in (2, 5):
        if c.field(j).strip():
            st.spcs.append((sid, c.field(j + 1).strip(), [number(c.field(j), w + " G", int)]))


def eigrl(st: NastranState, c: BulkCard) -> None:
    """``EIGRL, SID, V1, V2, ND``."""
    w = c.where
    v1 = number(c.field(2), w + " V1", float, np.nan)
    v2 = number(c.field(3), w + " V2", float, np.nan)
    nd = number(c.field(4), w + " ND", int, 0)
    st.eigrl = (nd or None, None if np.isnan(v1) else v1, None if np.isnan(v2) else v2)


HANDLERS: dict[str, Handler] = {
    "GRID": grid,
    **{name: shell_element for name in _SHELLS},
    **{name: line_element for name in _LINES},
    "PSHELL": pshell,
    "MAT1": mat1,
    "SPC1": spc1,
    "SPC": spc,
    "EIGRL": eigrl,
}


def dispatch(st: NastranState, c: BulkCard) -> None:
    """Apply ``c`` by its handler; cards without one are counted in ``state.ignored``."""
    handler = HANDLERS.get(c.name)
    if handler is None:
        st.ignored[c.name] = st.ignored.get(c.name, 0) + 1
        return
    handler(st, c)
