"""``placement.toml``: the placement parameters, their one schema and its validation.

:data:`OPTIONS` is the schema of the placement parameters (type, default, meaning, allowed
values, check), used by :func:`parse_config` for ``placement.toml`` and ``flexgage place``
and by the ``[placement]`` table of flexgage's design file, which adds only the
application's switches (``enabled``, ``time``, ``open_loop_offtrack_nm``). Every error names
the key and the value: ``placement.w = -1.0: must be > 0``.

Keys may sit at the top level or in a ``[placement]`` table. Defaults are Oldham's Table 1
(w = 1e-7, v = 1e-15, K_sense = 60) with one disturbance and b_i = 1 for every mode, and a
2° gage-angle grid.

Example::

    w = 1e-7
    v = 1e-15
    k_sense = 60.0
    b = [1, 1, 1, 1, 0.5, 0.1]      # Oldham-style ratios (one disturbance); or a list of rows
    # disturbances = ["windage"]    # ... or FE disturbance patterns of the modal data
    regions = ["hinge"]
    surfaces = ["top", "bottom"]
    theta_step_deg = 1.0            # or theta_deg = [0, 15, 30]
    criteria = ["lqg_exact", "lqg_approx", "obs_min_eig"]
    n_gages = 1
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .errors import PlacementError

__all__ = ["PlacementConfig", "Option", "OPTIONS", "load_config", "parse_config",
           "normalize_options", "theta_grid", "CRITERIA"]

#: criterion -> (better, description)
CRITERIA: dict[str, tuple[str, str]] = {
    "lqg_exact": ("min", "exact cheap-control LQG cost tr(M D'D), eqs. 22/24, m^2"),
    "lqg_approx": ("min", "Oldham approximation of the LQG cost, eqs. 30/32, m^2"),
    "lqg_discrete": ("min", "exact cheap-control LQG cost of the ZOH-sampled system, eq. 159 (needs dt), m^2"),
    "obs_min_eig": ("max", "smallest eigenvalue of the observability gramian, eq. 26"),
    "obs_closed_form": ("max", "smallest gramian eigenvalue in closed form, eqs. 33-34"),
    "obs_offtrack": ("max", "off-track-weighted gramian, smallest eigenvalue"),
    "h2": ("max", "Gawronski H2 placement index, rms over modes (7.16)"),
    "hinf": ("max", "Gawronski H-infinity placement index, max over modes (7.17)"),
    "hankel": ("max", "Gawronski Hankel placement index, max over modes"),
}


@dataclass(frozen=True)
class Option:
    """One placement parameter.

    ``kind``: ``float``, ``optfloat`` (a number or absent), ``int``, ``bool``, ``str``,
    ``strs`` (list of strings), ``floats`` (list of numbers), ``ints`` (list of integers) or
    ``b`` (numbers, one per mode, or rows of numbers). ``check`` returns an error text or None.
    """

    kind: str
    default: Any
    doc: str
    choices: tuple[Any, ...] | None = None
    check: Callable[[Any], str | None] | None = None


def _positive(v) -> str | None:
    return None if v > 0 else "must be > 0"


def _in(lo: float, hi: float, closed_hi: bool = True) -> Callable[[float], str | None]:
    def chk(v: float) -> str | None:
        ok = lo < v and (v <= hi if closed_hi else v < hi)
        return None if ok else f"must be in ({lo:g}, {hi:g}{']' if closed_hi else ')'}"
    return chk


def _at_least(lo: int) -> Callable[[int], str | None]:
    return lambda v: None if v >= lo else f"must be an integer >= {lo}"


def _mode_numbers(v: list[int]) -> str | None:
    return None if v and all(x >= 1 for x in v) else "must be mode numbers >= 1"


#: The schema of the placement parameters, in documentation order.
OPTIONS: dict[str, Option] = {
    "w": Option("float", 1e-7, "disturbance intensity w (Oldham Table 1): intensity of the VCM-"
                "equivalent base angular acceleration, (rad/s^2)^2 s", check=_positive),
    "v": Option("float", 1e-15, "gage noise intensity v (Oldham Table 1), V^2 s", check=_positive),
    "k_sense": Option("float", 60.0, "gage sensitivity K_sense, V per unit strain", check=_positive),
    "b": Option("b", None, "Oldham-style per-mode disturbance ratios b_i, or rows of them (one "
                "column per disturbance); absent: 1 for every mode"),
    "disturbances": Option("strs", None, "FE disturbance patterns of the modal data instead of b "
                           "(e.g. \"head_lateral_force\")"),
    "regions": Option("strs", None, "regions holding candidate gages (absent: every shell region)"),
    "surfaces": Option("strs", ["top", "bottom"], "sheet surfaces holding candidates",
                       choices=("top", "bottom")),
    "theta_step_deg": Option("float", 2.0, "gage-angle grid step over [0, 180), degrees",
                             check=_in(0.0, 90.0)),
    "theta_deg": Option("floats", None, "explicit gage angles, degrees, instead of theta_step_deg"),
    "criteria": Option("strs", ["lqg_exact", "lqg_approx", "obs_min_eig"],
                       "criteria evaluated on every candidate (the first one ranks)",
                       choices=tuple(CRITERIA)),
    "n_gages": Option("int", 1, "number of gages chosen (greedy on the joint exact cost)",
                      check=_at_least(1)),
    "n_best": Option("int", 10, "number of ranked candidates reported", check=_at_least(1)),
    "pool": Option("int", 2000, "candidates kept for the greedy multi-gage search",
                   check=_at_least(1)),
    "modes": Option("ints", None, "mode numbers (1-based) used by the criteria (absent: all)",
                    check=_mode_numbers),
    "gawronski_normalization": Option("str", "mode", "normalization of the Gawronski indices",
                                      choices=("mode", "global")),
    "correlation_eps": Option("float", 0.1, "correlation threshold of the Gawronski sensor "
                              "filter", check=_in(0.0, 1.0, closed_hi=False)),
    "dt": Option("optfloat", None, "sample time of the discrete-time criteria, s",
                 check=_positive),
    "figures": Option("bool", True, "write the figures"),
    "vtu": Option("bool", True, "write placement.vtu"),
}


def theta_grid(step_deg: float) -> list[float]:
    """The angles ``0, step, 2 step, ...`` below 180°.

    >>> theta_grid(45.0)
    [0.0, 45.0, 90.0, 135.0]
    """
    n = int(math.floor(180.0 / step_deg - 1e-9)) + 1
    from fem.resources import require_memory

    require_memory(64.0 * n, f"placement.theta_step_deg = {step_deg:g}: {n:,} angles",
                   "gage alignment is not that precise; use a step of 0.1 deg or more")
    return [round(k * step_deg, 10) for k in range(n)]


@dataclass
class PlacementConfig:
    """Validated placement parameters (SI); defaults from :data:`OPTIONS`."""

    w: float = OPTIONS["w"].default
    v: float = OPTIONS["v"].default
    k_sense: float = OPTIONS["k_sense"].default
    b: list | None = None
    disturbances: list[str] | None = None
    regions: list[str] | None = None
    surfaces: list[str] = field(default_factory=lambda: list(OPTIONS["surfaces"].default))
    theta_deg: list[float] = field(
        default_factory=lambda: theta_grid(OPTIONS["theta_step_deg"].default))
    criteria: list[str] = field(default_factory=lambda: list(OPTIONS["criteria"].default))
    n_gages: int = OPTIONS["n_gages"].default
    n_best: int = OPTIONS["n_best"].default
    pool: int = OPTIONS["pool"].default
    modes: list[int] | None = None
    gawronski_normalization: str = OPTIONS["gawronski_normalization"].default
    correlation_eps: float = OPTIONS["correlation_eps"].default
    dt: float | None = None
    figures: bool = OPTIONS["figures"].default
    vtu: bool = OPTIONS["vtu"].default

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _show(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (str, list)):
        return json.dumps(v)
    return repr(v)


def _coerce(key: str, opt: Option, v: Any) -> Any:
    """Type, choices and check of one value; the normalized value."""
    def bad(why: str) -> PlacementError:
        return PlacementError(f"placement.{key} = {_show(v)}: {why}")

    def number(x: Any) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise bad("expected a finite number")
        return float(x)

    def integer(x: Any) -> int:
        if isinstance(x, bool) or not isinstance(x, int):
            raise bad("expected an integer")
        return x

    kind = opt.kind
    if kind in ("float", "optfloat"):
        out: Any = number(v)
    elif kind == "int":
        out = integer(v)
    elif kind == "bool":
        if not isinstance(v, bool):
            raise bad("expected true or false")
        out = v
    elif kind == "str":
        if not isinstance(v, str):
            raise bad("expected a string")
        out = v
    elif kind == "strs":
        vals = [v] if isinstance(v, str) else v
        if not isinstance(vals, list) or not vals or not all(isinstance(x, str) for x in vals):
            raise bad("expected a non-empty array of strings")
        if len(set(vals)) != len(vals):
            raise bad("values must not repeat")
        out = list(vals)
    elif kind in ("floats", "ints"):
        if not isinstance(v, list) or not v:
            raise bad("expected a non-empty array")
        out = [number(x) for x in v] if kind == "floats" else sorted(set(integer(x) for x in v))
    elif kind == "b":
        rows = isinstance(v, list) and v and all(isinstance(r, list) for r in v)
        if not isinstance(v, list) or not v:
            raise bad("expected an array of numbers (one per mode) or of rows")
        out = [[number(x) for x in r] for r in v] if rows else [number(x) for x in v]
        if rows and (not out[0] or len({len(r) for r in out}) != 1):
            raise bad("rows must all have the same length (one value per disturbance)")
    else:  # pragma: no cover - schema error
        raise AssertionError(kind)
    if opt.choices is not None:
        for x in out if isinstance(out, list) else [out]:
            if x not in opt.choices:
                raise bad(f"{_show(x)} is not allowed; allowed are "
                          + ", ".join(_show(c) for c in opt.choices))
    msg = opt.check(out) if opt.check is not None else None
    if msg:
        raise bad(msg)
    return out


def normalize_options(raw: dict[str, Any], source: str = "placement.toml") -> dict[str, Any]:
    """The validated, normalized values of the keys given in ``raw`` (no defaults added).

    Raises
    ------
    PlacementError
        Unknown key, wrong type or value, or keys that exclude each other; the message
        starts with ``source`` and names the key.
    """
    try:
        unknown = sorted(set(raw) - set(OPTIONS))
        if unknown:
            raise PlacementError(f"unknown key placement.{unknown[0]}; allowed are "
                                 + ", ".join(OPTIONS))
        out = {k: _coerce(k, OPTIONS[k], raw[k]) for k in OPTIONS if k in raw}
        for a, b in (("theta_deg", "theta_step_deg"), ("b", "disturbances")):
            if a in out and b in out:
                raise PlacementError(f"placement.{a} and placement.{b} exclude each other")
        criteria = out.get("criteria", OPTIONS["criteria"].default)
        if out.get("n_gages", 1) > 1 and "lqg_exact" not in criteria:
            raise PlacementError(f"placement.n_gages = {out['n_gages']} needs \"lqg_exact\" in "
                                 "placement.criteria (gages are added greedily on the joint "
                                 "exact cost)")
        if "lqg_discrete" in criteria and "dt" not in out:
            raise PlacementError("placement.criteria has \"lqg_discrete\": it needs the sample "
                                 "time placement.dt")
    except PlacementError as exc:
        raise PlacementError(f"{source}: {exc}") from None
    return out


def parse_config(raw: dict[str, Any], source: str = "placement.toml") -> PlacementConfig:
    """Validate a parsed TOML mapping into a :class:`PlacementConfig`.

    Examples
    --------
    >>> parse_config({"w": 2e-7, "theta_step_deg": 45}).theta_deg
    [0.0, 45.0, 90.0, 135.0]
    >>> parse_config({"k_sens": 60})
    Traceback (most recent call last):
    ...
    placement.errors.PlacementError: placement.toml: unknown key placement.k_sens; allowed are w, v, k_sense, b, disturbances, regions, surfaces, theta_step_deg, theta_deg, criteria, n_gages, n_best, pool, modes, gawronski_normalization, correlation_eps, dt, figures, vtu
    >>> parse_config({"w": -1.0})
    Traceback (most recent call last):
    ...
    placement.errors.PlacementError: placement.toml: placement.w = -1.0: must be > 0
    """
    if "placement" in raw:
        if not isinstance(raw["placement"], dict):
            raise PlacementError(f"{source}: [placement] must be a table")
        rest = sorted(set(raw) - {"placement"})
        if rest:
            raise PlacementError(f"{source}: keys {rest} outside the [placement] table")
        raw = raw["placement"]
    values = normalize_options(raw, source)
    step = values.pop("theta_step_deg", None)
    if step is not None:
        values["theta_deg"] = theta_grid(step)
    return PlacementConfig(**values)


def load_config(path: str | Path | None) -> PlacementConfig:
    """Read and validate ``placement.toml`` (``None``: the defaults)."""
    if path is None:
        return PlacementConfig()
    path = Path(path)
    if path.is_dir():
        raise PlacementError(f"{path}: is a folder, not a placement config file")
    if not path.is_file():
        raise PlacementError(f"{path}: no such placement config file")
    try:  # a UTF-8 byte-order mark (Windows editors) is skipped, as in design files and decks
        raw = tomllib.loads(path.read_text(encoding="utf-8").removeprefix("\ufeff"))
    except UnicodeDecodeError:
        raise PlacementError(f"{path}: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise PlacementError(f"{path}: invalid TOML ({exc})") from None
    return parse_config(raw, str(path))
