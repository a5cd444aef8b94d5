"""Vectorized reading of the bulk lines that make up large decks: single-line small-field
``GRID``, ``CQUAD4`` and ``CTRIA3`` cards (no commas, tabs, comments or continuation).

Their fields are cut from the chunk's bytes at fixed columns and parsed with numpy (Nastran reals
such as ``7.85-9`` and ``1.+5`` included, :func:`parse_reals`); a line whose fields do not all
parse cleanly, or that uses a field the fast path does not handle, goes back to the card-by-card
path (which names the problem). No Python object is made per line.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FAST_CARDS", "Lines", "split_fast", "parse_reals", "parse_ints", "grid_fields", "shell_fields"]

#: card name fields (8 columns) read by the fast path
FAST_CARDS = ("GRID    ", "CQUAD4  ", "CTRIA3  ")
_SPACE = 32


class Lines:
    """The lines of a text chunk as byte offsets into one array (no per-line objects)."""

    def __init__(self, text: str) -> None:
        raw = text.encode("latin-1", "replace")
        self.arr = np.frombuffer(raw + b" " * 96, dtype=np.uint8)  # padded: fields past the end
        nl = np.flatnonzero(self.arr[:len(raw)] == 10)
        self.starts = np.concatenate([[0], nl + 1])
        self.ends = np.concatenate([nl, [len(raw)]])

    def __len__(self) -> int:
        return len(self.starts)

    def text(self, i: int) -> str:
        return self.arr[self.starts[i]:self.ends[i]].tobytes().decode("latin-1")

    def field(self, rows: np.ndarray, col: int, width: int = 8) -> np.ndarray:
        """Columns ``col .. col + width`` of the lines ``rows``, (n, width) bytes (spaces past
        the end of a line)."""
        start = self.starts[rows] + col
        out = self.arr[start[:, None] + np.arange(width)[None, :]]
        out[np.arange(width)[None, :] >= (self.ends[rows] - start)[:, None]] = _SPACE
        return out


def split_fast(lines: Lines) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``({card name: line indices}, indices of the lines left to the card path)``: single-line
    small-field FAST_CARDS cards without commas, tabs, comments or a continuation."""
    n = len(lines)
    rows = np.arange(n)
    head = lines.field(rows, 0, 8)
    code = np.full(n, -1, np.int64)
    h64 = np.ascontiguousarray(head).view(np.uint64).ravel()
    for k, name in enumerate(FAST_CARDS):
        code[h64 == np.frombuffer(name.encode(), dtype=np.uint64)[0]] = k
    length = lines.ends - lines.starts
    code[length > 72] = -1
    body = lines.arr[:lines.ends[-1]]
    special = np.flatnonzero((body == 44) | (body == 9) | (body == 36))  # , \t $
    if special.size:
        code[np.searchsorted(lines.starts, special, side="right") - 1] = -1
    # a card followed by a continuation line is not a single-line card
    first = head[:, 0]
    cont = (first == 43) | (first == 42) | ((head == _SPACE).all(axis=1) & (length > 8))
    code[:-1][cont[1:]] = -1
    blocks = {name.strip(): np.flatnonzero(code == k) for k, name in enumerate(FAST_CARDS)}
    return {k: v for k, v in blocks.items() if v.size}, np.flatnonzero(code < 0)


_P10 = 10 ** np.arange(19, dtype=np.int64)


def _try_astype(b: np.ndarray, dtype) -> np.ndarray | None:
    """numpy's own conversion of (n, w) byte fields (blank ones as 0), or None if any fails."""
    blank = (b == _SPACE).all(axis=1)
    f = np.ascontiguousarray(b).copy()
    f[blank, 0] = 48  # '0'
    try:
        return f.view(f"S{b.shape[1]}").ravel().astype(dtype)
    except (ValueError, OverflowError):
        return None


def parse_ints(b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(values, ok, blank)`` of integer fields (n, w) bytes (spaces around, optional sign)."""
    fast = _try_astype(b, np.int64)
    if fast is not None and not (b == 46).any():
        blank = (b == _SPACE).all(axis=1)
        return fast, ~blank, blank
    n, w = b.shape
    sp = b == 32
    blank = sp.all(axis=1)
    dig = (b >= 48) & (b <= 57)
    sign = (b == 43) | (b == 45)
    pos = np.arange(w)
    first = np.argmax(~sp, axis=1)
    last = w - 1 - np.argmax(~sp[:, ::-1], axis=1)
    inside = (pos >= first[:, None]) & (pos <= last[:, None])
    lead = pos == first[:, None]
    ok = ~blank & ~(inside & ~dig & ~(sign & lead)).any(axis=1) & (dig & inside).any(axis=1)
    d = np.where(dig & inside, b - 48, 0).astype(np.int64)
    rank = np.cumsum((dig & inside)[:, ::-1], axis=1)[:, ::-1] - 1  # digits to the right
    val = (d * np.where(dig & inside, _P10[np.clip(rank, 0, 18)], 0)).sum(axis=1)
    neg = (b[np.arange(n), first] == 45)
    return np.where(neg, -val, val), ok, blank


def parse_reals(b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(values, ok, blank)`` of Nastran real fields (n, w) bytes: ``1.5``, ``-.5``, ``1.E-3``,
    ``2.5D+2``, ``7.85-9`` (implied exponent), ``1.+5``; a real must have a decimal point.

    Values are correctly rounded (mantissa digits and a power of ten, both exact, in one
    multiplication or division).
    """
    fast = _try_astype(b, np.float64)
    if fast is not None and (b == 46).any(axis=1)[~(b == _SPACE).all(axis=1)].all():
        blank = (b == _SPACE).all(axis=1)
        return fast, ~blank & np.isfinite(fast), blank
    n, w = b.shape
    rows = np.arange(n)
    sp = b == 32
    blank = sp.all(axis=1)
    dig = (b >= 48) & (b <= 57)
    dot = b == 46
    sign = (b == 43) | (b == 45)
    ech = (b == 69) | (b == 101) | (b == 68) | (b == 100)
    pos = np.arange(w)
    first = np.argmax(~sp, axis=1)
    last = w - 1 - np.argmax(~sp[:, ::-1], axis=1)
    inside = (pos >= first[:, None]) & (pos <= last[:, None])
    ok = ~blank & ~(inside & ~(dig | dot | sign | ech)).any(axis=1)
    prev_e = np.zeros_like(ech)
    prev_e[:, 1:] = ech[:, :-1]
    exp_sign = sign & inside & (pos > first[:, None]) & ~prev_e
    mark = (ech & inside) | exp_sign
    n_mark = mark.sum(axis=1)
    ok &= n_mark <= 1
    k = np.where(n_mark == 1, np.argmax(mark, axis=1), last + 1)  # exponent marker position
    mant = inside & (pos < k[:, None])
    ok &= (dot & mant).sum(axis=1) == 1
    ok &= ~(sign & mant & (pos != first[:, None])).any(axis=1)
    mdig = dig & mant
    ok &= mdig.any(axis=1) & (mdig.sum(axis=1) <= 17)
    dpos = np.argmax(dot & mant, axis=1)
    decimals = (mdig & (pos > dpos[:, None])).sum(axis=1)
    rank = np.cumsum(mdig[:, ::-1], axis=1)[:, ::-1] - 1
    M = (np.where(mdig, b - 48, 0).astype(np.int64) * np.where(mdig, _P10[np.clip(rank, 0, 18)], 0)).sum(axis=1)
    # exponent: after an E/D (with an optional sign) or from the implied sign on
    ex = inside & (pos > k[:, None])
    ex_start_sign = ex & sign & (pos == (k + 1)[:, None]) & ech[rows, np.minimum(k, w - 1)][:, None]
    edig = dig & ex
    ok &= ~(ex & ~dig & ~ex_start_sign).any(axis=1)
    has_exp = n_mark == 1
    ok &= ~has_exp | edig.any(axis=1)
    erank = np.cumsum(edig[:, ::-1], axis=1)[:, ::-1] - 1
    E = (np.where(edig, b - 48, 0).astype(np.int64) * np.where(edig, _P10[np.clip(erank, 0, 18)], 0)).sum(axis=1)
    kk = np.minimum(k, w - 1)
    neg_e = (b[rows, kk] == 45) | (ech[rows, kk] & (b[rows, np.minimum(kk + 1, w - 1)] == 45))
    E = np.where(has_exp, np.where(neg_e, -E, E), 0)
    p = E - decimals
    ok &= np.abs(p) <= 300
    p = np.clip(p, -300, 300)
    with np.errstate(over="ignore", invalid="ignore"):
        mag = np.where(p >= 0, M.astype(float) * 10.0 ** np.maximum(p, 0), M.astype(float) / 10.0 ** np.maximum(-p, 0))
    neg = b[rows, first] == 45
    val = np.where(neg, -mag, mag)
    ok &= np.isfinite(val)
    return val, ok, blank


def grid_fields(lines: Lines, rows: np.ndarray):
    """GRID fields: id, CP (blank -> -1), X1..X3 (blank -> 0), CD (blank -> -1), and the rows that
    parsed and use no PS/SEID (the others go to the card path)."""
    gid, ok, bl = parse_ints(lines.field(rows, 8))
    ok &= ~bl
    cp, ok_cp, bl_cp = parse_ints(lines.field(rows, 16))
    ok &= ok_cp | bl_cp
    xyz = np.zeros((len(rows), 3))
    for j in range(3):
        v, okv, blv = parse_reals(lines.field(rows, 24 + 8 * j))
        ok &= okv | blv
        xyz[:, j] = np.where(blv, 0.0, v)
    cd, ok_cd, bl_cd = parse_ints(lines.field(rows, 48))
    ok &= ok_cd | bl_cd
    ok &= (lines.field(rows, 56, 16) == _SPACE).all(axis=1)  # PS, SEID blank
    return gid, np.where(bl_cp, -1, cp), xyz, np.where(bl_cd, -1, cd), ok


def shell_fields(lines: Lines, rows: np.ndarray, k: int):
    """CQUAD4/CTRIA3 fields: id, PID (blank -> -1), grids; rows with blank THETA/ZOFFS only."""
    eid, ok, bl = parse_ints(lines.field(rows, 8))
    ok &= ~bl
    pid, okp, blp = parse_ints(lines.field(rows, 16))
    ok &= okp | blp
    g = np.zeros((len(rows), k), np.int64)
    for j in range(k):
        v, okg, blg = parse_ints(lines.field(rows, 24 + 8 * j))
        ok &= okg & ~blg
        g[:, j] = v
    ok &= (lines.field(rows, 24 + 8 * k, 72 - 24 - 8 * k) == _SPACE).all(axis=1)  # THETA, ZOFFS blank
    return eid, np.where(blp, -1, pid), g, ok
