"""The record of one example value and its honest label (see the package docstring).

A record compares what flexgage computes with what a seed *prints*.  Where the printed value
is known to be wrong or garbled, the corrected value sits in its own column (``recomputed``,
with ``recomputed_reason``) and the comparison is made against it; values that are not
results of a seed (inputs, round trips, self-comparisons, figure readings, code parameters)
carry their kind and are never counted as reproductions.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["KINDS", "COUNTED", "STATUSES", "DEFAULT_TOL", "DEFAULT_APPROX", "value", "count",
           "agreement", "plain", "half_unit"]

#: What a record is.  Only ``seed`` records (a number or statement the seed prints) enter
#: the reproduced / approximate / missed counts; ``analogue`` records test a seed's claim on
#: a different structure (Oldham's results on the bundled suspension) and are tallied as
#: agrees / differs; every other kind is listed, not counted.
KINDS = {
    "seed": "a value or statement printed in the seed",
    "analogue": "a seed result recomputed on another structure (the claim is compared, not "
                "the number)",
    "input": "a seed parameter used as an input (printed, not a result)",
    "round_trip": "a round trip of flexgage's own computation (e.g. balanced twice)",
    "self_check": "a check of flexgage against itself or a second method, no seed number",
    "figure_reading": "a value read off a seed figure (no printed digits)",
    "code_parameter": "a parameter of the seed's code or of the reconstruction",
    "derived": "a flexgage result the seed does not print (shown for information)",
    "alternative": "a seed value computed under another reading of the seed (the primary "
                   "record of the same value is the one counted)",
}
COUNTED = ("seed",)
STATUSES = ("reproduced", "approximate", "missed", "agrees", "differs", "not counted")

#: Default relative tolerances: within ``DEFAULT_TOL`` a seed value is reproduced, within
#: ``DEFAULT_APPROX`` approximate, beyond it missed.  A record states its own tolerance (and
#: why) when the seed's digits or a reconstruction justify another one.
DEFAULT_TOL = 0.01
DEFAULT_APPROX = 0.05


def plain(x):
    """JSON-ready copy of ``x`` (numpy arrays and scalars to lists and floats)."""
    if x is None:
        return None
    if hasattr(x, "tolist"):
        x = x.tolist()
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, dict):
        return {k: plain(v) for k, v in x.items()}
    if isinstance(x, (bool, str)):
        return x
    if isinstance(x, int):
        return x
    return float(x)


def _flat(x) -> list:
    return [e for v in x for e in _flat(v)] if isinstance(x, list) else [x]


def _rel(c, p):
    """Element-wise |c - p| / |p| (|c - p| where p = 0), or None if not comparable numbers."""
    if p is None or c is None:
        return None
    ca, pa = _flat(c), _flat(p)
    if len(ca) != len(pa) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                     for v in ca + pa):
        return None
    rel = [abs(a - b) / abs(b) if b != 0 else abs(a - b) for a, b in zip(ca, pa)]
    return rel if isinstance(c, list) else rel[0]


def half_unit(text: str) -> float:
    """Half a unit of the last printed digit of a number written as in the seed.

    >>> half_unit("0.0040"), half_unit("1.7e-8"), half_unit("125.1"), half_unit("3")
    (5e-05, 5e-10, 0.05, 0.5)
    """
    mant, _, exp = text.strip().lower().partition("e")
    dec = len(mant.split(".")[1]) if "." in mant else 0
    return float(f"5e{-dec - 1 + (int(exp) if exp else 0)}")


def _printed(x):
    """(floats, half units) of a number or list written as strings, else (x, None)."""
    def num(t):
        try:
            return float(t)
        except ValueError:
            return None
    if isinstance(x, str) and num(x) is not None:
        return num(x), half_unit(x)
    if isinstance(x, (list, tuple)) and x and all(isinstance(t, str) and num(t) is not None
                                                 for t in x):
        return [num(t) for t in x], [half_unit(t) for t in x]
    return x, None


def _within(c, p, tol: float, atol: float, halves=None) -> bool:
    """Every element within ``atol + tol |p|`` — or equal to ``p`` to the printed digits
    (|c − p| ≤ half a unit of the last printed digit) where ``halves`` gives them."""
    ca, pa = _flat(c), _flat(p)
    hs = _flat(halves) if halves is not None else [0.0] * len(pa)
    return all(math.isfinite(a) and (abs(a - b) <= atol + tol * abs(b) or abs(a - b) <= h * (1 + 1e-9))
               for a, b, h in zip(ca, pa, hs))


def _status(kind: str, c, ref, tol: float, atol: float, approx: float, halves,
            bound: str | None = None) -> str:
    if kind not in ("seed", "analogue") or ref is None or c is None:
        return "not counted"
    good, bad = ("reproduced", "missed") if kind == "seed" else ("agrees", "differs")
    if bound is not None:  # the seed states a limit ("less than 90 V")
        sign = 1.0 if bound == "upper" else -1.0
        ok = all(math.isfinite(a) and sign * (a - b) <= 0 for a, b in zip(_flat(c), _flat(ref)))
        if ok:
            return good
        near = all(sign * (a - b) <= approx * abs(b) for a, b in zip(_flat(c), _flat(ref)))
        return "approximate" if kind == "seed" and near else bad
    if _rel(c, ref) is None:  # booleans, names, lists of names: equality
        return good if c == ref else bad
    if _within(c, ref, tol, atol, halves):
        return good
    if kind == "seed" and _within(c, ref, approx, atol):
        return "approximate"
    return bad


def value(key: str, computed, published=None, source: str = "", note: str = "", *,
          kind: str | None = None, recomputed=None, recomputed_reason: str = "",
          tol: float | None = None, atol: float = 0.0, approx: float | None = None,
          tol_reason: str = "", bound: str | None = None) -> dict[str, Any]:
    """One labelled example value.

    Parameters
    ----------
    key : str
        What the value is (``"Ex 11.13.1 diag Se"``).
    computed : float | list | bool | str
        flexgage's value.
    published : optional
        The value exactly as the seed prints it (None: the seed prints none).
    source : str
        Where the seed prints it (``"Table 2"``, ``"Ex 6.2"``, ``"eq. 56"``).
    note : str
        How flexgage computed it and any assumption (reconstructed data, settings).
    kind : str, optional
        One of :data:`KINDS`; default ``"seed"`` when ``published`` is given, else
        ``"derived"``.
    recomputed, recomputed_reason : optional
        The corrected reference value where the printed one is wrong, garbled or rounded
        inconsistently (REFERENCES.md errata), and why.  When given, the status compares
        with it; ``rel_error_published`` still shows the distance to the printed value.
    tol, atol, approx, tol_reason : optional
        Reproduced when, for every element, ``|c − ref| ≤ atol + tol·|ref|`` (default
        :data:`DEFAULT_TOL`) or — when ``published`` is given as the printed strings
        (``"0.0039"``, ``["3.1210", ...]``) and is the reference — ``c`` agrees with it to
        the printed digits (within half a unit of the last one, :func:`half_unit`);
        approximate within ``approx`` (default :data:`DEFAULT_APPROX`).  Booleans, names
        and lists of them must be equal.  Give ``tol_reason`` with a non-default tolerance.
    bound : ``"upper"`` or ``"lower"``, optional
        The seed states a limit ("less than 3 ms"): reproduced when ``computed`` is on the
        stated side of ``published`` (approximate within ``approx`` beyond it).

    Returns
    -------
    dict with ``key, kind, source, published, printed_half_unit, recomputed,
    recomputed_reason, computed, reference, rel_error, rel_error_published, tolerance,
    bound, status, note``.
    """
    kind = kind or ("seed" if published is not None else "derived")
    if bound not in (None, "upper", "lower"):
        raise ValueError(f"value {key!r}: bound must be 'upper' or 'lower', got {bound!r}")
    if kind not in KINDS:
        raise ValueError(f"value {key!r}: kind {kind!r} is not one of {', '.join(KINDS)}")
    published, halves = _printed(published)
    c, p, r = plain(computed), plain(published), plain(recomputed)
    if r is not None and not recomputed_reason:
        raise ValueError(f"value {key!r}: a recomputed reference needs recomputed_reason")
    tol_ = DEFAULT_TOL if tol is None else float(tol)
    approx_ = max(DEFAULT_APPROX if approx is None else float(approx), tol_)
    if (tol is not None or approx is not None or atol) and not tol_reason:
        raise ValueError(f"value {key!r}: a non-default tolerance needs tol_reason")
    ref_name = "recomputed" if r is not None else ("published" if p is not None else None)
    ref = r if r is not None else p
    return {
        "key": key, "kind": kind, "source": source,
        "published": p, "printed_half_unit": plain(halves),
        "recomputed": r, "recomputed_reason": recomputed_reason,
        "computed": c, "reference": ref_name,
        "rel_error": _rel(c, ref),
        "rel_error_published": _rel(c, p) if r is not None else None,
        "tolerance": {"rel": tol_, "abs": float(atol), "approx_rel": approx_,
                      "reason": tol_reason or "default"},
        "bound": bound,
        "status": _status(kind, c, ref, tol_, float(atol), approx_, halves if r is None else None,
                          bound),
        "note": note,
    }


def count(values: list[dict]) -> dict[str, int]:
    """Tally of ``status`` over records: ``reproduced, approximate, missed`` (seed values),
    ``agrees, differs`` (analogues) and ``not counted``."""
    out = dict.fromkeys(STATUSES, 0)
    for v in values:
        st = v.get("status")
        if st is None:  # a record written before the labels existed
            st = "not counted"
        out[st] = out.get(st, 0) + 1
    return out


def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def agreement(values: list[dict]) -> dict[str, Any]:
    """How close flexgage is to the values *as printed*, whatever the stated tolerance.

    Over the ``seed`` records only: a printed number (or list of numbers, judged by its
    largest element-wise relative error against the printed value, never the recomputed one)
    is within 1 %, within 5 % (cumulative) or beyond; a stated limit ("less than 3 ms") is met
    or not; a printed statement (boolean, name, list of names) is equal or not.  Records with
    a ``recomputed`` column are the errata and listed by key with their reason.

    Returns
    -------
    dict with ``numbers, within_1pct, within_5pct, beyond_5pct, bounds, bounds_met,
    statements, statements_equal, errata`` (list of ``{"key", "reason"}``).

    >>> agreement([value("a", 1.004, 1.0), value("b", 1.03, 1.0), value("c", 2.0, 1.0),
    ...            value("d", True, True), value("e", 80.0, 90.0, bound="upper")])["within_5pct"]
    2
    """
    out: dict[str, Any] = {"numbers": 0, "within_1pct": 0, "within_5pct": 0, "beyond_5pct": 0,
                           "bounds": 0, "bounds_met": 0, "statements": 0, "statements_equal": 0,
                           "errata": []}
    for v in values:
        if v.get("kind", "seed") != "seed" or v.get("published") is None:
            continue
        if v.get("recomputed") is not None:
            out["errata"].append({"key": v["key"], "reason": v.get("recomputed_reason", "")})
        p, c = v["published"], v["computed"]
        if v.get("bound"):
            out["bounds"] += 1
            out["bounds_met"] += v.get("status") == "reproduced"
            continue
        rel = _rel(c, p)
        if rel is None or not all(_num(e) for e in _flat(p)):
            out["statements"] += 1
            out["statements_equal"] += c == p
            continue
        e = max((x if math.isfinite(x) else math.inf) for x in _flat(rel))
        out["numbers"] += 1
        if e <= 0.01:
            out["within_1pct"] += 1
        if e <= 0.05:
            out["within_5pct"] += 1
        else:
            out["beyond_5pct"] += 1
    return out
