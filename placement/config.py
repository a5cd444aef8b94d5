"""``placement.toml``: parsing and validation (every error names the key).

Keys may sit at the top level or in a ``[placement]`` table.  Defaults are Oldham's
Table 1 (w = 1e-7, v = 1e-15, K_sense = 60) with one disturbance and b_i = 1 for every mode.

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

import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import PlacementError

__all__ = ["PlacementConfig", "load_config", "parse_config", "CRITERIA"]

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


@dataclass
class PlacementConfig:
    """Validated placement parameters (SI)."""

    w: float = 1e-7
    v: float = 1e-15
    k_sense: float = 60.0
    b: list | None = None
    disturbances: list[str] | None = None
    regions: list[str] | None = None
    surfaces: list[str] = field(default_factory=lambda: ["top", "bottom"])
    theta_deg: list[float] = field(default_factory=lambda: [float(t) for t in range(180)])
    criteria: list[str] = field(default_factory=lambda: ["lqg_exact", "lqg_approx", "obs_min_eig"])
    n_gages: int = 1
    n_best: int = 20
    pool: int = 2000
    modes: list[int] | None = None
    gawronski_normalization: str = "mode"
    correlation_eps: float = 0.1
    dt: float | None = None
    figures: bool = True
    vtu: bool = True

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


_KEYS = set(PlacementConfig.__dataclass_fields__) | {"theta_step_deg"}


def _num(key: str, val: Any, *, positive: bool = True) -> float:
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        raise PlacementError(f"placement.{key} must be a number, got {val!r}")
    val = float(val)
    if not np.isfinite(val) or (positive and val <= 0):
        raise PlacementError(f"placement.{key} must be a finite number > 0, got {val!r}")
    return val


def _int(key: str, val: Any, lo: int = 1) -> int:
    if isinstance(val, bool) or not isinstance(val, int) or val < lo:
        raise PlacementError(f"placement.{key} must be an integer >= {lo}, got {val!r}")
    return val


def _strs(key: str, val: Any, allowed=None) -> list[str]:
    if isinstance(val, str):
        val = [val]
    if not isinstance(val, list) or not val or not all(isinstance(x, str) for x in val):
        raise PlacementError(f"placement.{key} must be a non-empty list of strings, got {val!r}")
    if allowed is not None:
        for x in val:
            if x not in allowed:
                raise PlacementError(f"placement.{key}: {x!r} is not allowed; allowed are {list(allowed)}")
    if len(set(val)) != len(val):
        raise PlacementError(f"placement.{key} has duplicates: {val}")
    return val


def parse_config(raw: dict[str, Any], source: str = "placement.toml") -> PlacementConfig:
    """Validate a parsed TOML mapping into a :class:`PlacementConfig`.

    Examples
    --------
    >>> parse_config({"w": 2e-7, "theta_step_deg": 45}).theta_deg
    [0.0, 45.0, 90.0, 135.0]
    >>> parse_config({"k_sens": 60})
    Traceback (most recent call last):
    ...
    placement.errors.PlacementError: placement.toml: unknown key 'k_sens'; allowed are b, correlation_eps, criteria, disturbances, dt, figures, gawronski_normalization, k_sense, modes, n_best, n_gages, pool, regions, surfaces, theta_deg, theta_step_deg, v, vtu, w
    """
    if "placement" in raw:
        if not isinstance(raw["placement"], dict):
            raise PlacementError(f"{source}: [placement] must be a table")
        rest = sorted(set(raw) - {"placement"})
        if rest:
            raise PlacementError(f"{source}: keys {rest} outside the [placement] table")
        raw = raw["placement"]
    unknown = sorted(set(raw) - _KEYS)
    if unknown:
        raise PlacementError(f"{source}: unknown key {unknown[0]!r}; allowed are {', '.join(sorted(_KEYS))}")
    cfg = PlacementConfig()
    try:
        for key in ("w", "v", "k_sense"):
            if key in raw:
                setattr(cfg, key, _num(key, raw[key]))
        if "b" in raw:
            b = raw["b"]
            ok = isinstance(b, list) and b and (
                all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in b)
                or all(isinstance(r, list) and r and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in r) for r in b)
            )
            if not ok:
                raise PlacementError("placement.b must be a list of numbers (one per mode) or a list of per-mode rows")
            if isinstance(b[0], list) and len({len(r) for r in b}) != 1:
                raise PlacementError("placement.b rows must all have the same length (one value per disturbance)")
            arr = np.asarray(b, dtype=float)
            if not np.all(np.isfinite(arr)):
                raise PlacementError("placement.b must be finite")
            cfg.b = arr.tolist()
        if "disturbances" in raw:
            if cfg.b is not None:
                raise PlacementError("placement.b and placement.disturbances are exclusive: Oldham-style ratios or FE patterns")
            cfg.disturbances = _strs("disturbances", raw["disturbances"])
        if "regions" in raw:
            cfg.regions = _strs("regions", raw["regions"])
        if "surfaces" in raw:
            cfg.surfaces = _strs("surfaces", raw["surfaces"], ("top", "bottom"))
        if "theta_deg" in raw and "theta_step_deg" in raw:
            raise PlacementError("placement.theta_deg and placement.theta_step_deg are exclusive")
        if "theta_step_deg" in raw:
            step = _num("theta_step_deg", raw["theta_step_deg"])
            if step > 90:
                raise PlacementError(f"placement.theta_step_deg must be in (0, 90], got {step}")
            n = int(np.floor(180.0 / step - 1e-9)) + 1
            from fem.resources import require_memory

            require_memory(64.0 * n, f"placement.theta_step_deg = {step:g}: {n:,} angles",
                           "gage alignment is not that precise; use a step of 0.1 deg or more")
            cfg.theta_deg = [round(k * step, 10) for k in range(n)]
        if "theta_deg" in raw:
            t = raw["theta_deg"]
            if not isinstance(t, list) or not t or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in t):
                raise PlacementError(f"placement.theta_deg must be a non-empty list of angles in degrees, got {t!r}")
            cfg.theta_deg = [float(x) for x in t]
        if "criteria" in raw:
            cfg.criteria = _strs("criteria", raw["criteria"], CRITERIA)
        for key in ("n_gages", "n_best", "pool"):
            if key in raw:
                setattr(cfg, key, _int(key, raw[key]))
        if cfg.n_gages > 1 and "lqg_exact" not in cfg.criteria:
            raise PlacementError("placement.n_gages > 1 needs 'lqg_exact' in placement.criteria (greedy on the joint exact cost)")
        if "modes" in raw:
            m = raw["modes"]
            if not isinstance(m, list) or not m or not all(isinstance(x, int) and not isinstance(x, bool) and x >= 1 for x in m):
                raise PlacementError(f"placement.modes must be a list of mode numbers >= 1, got {m!r}")
            cfg.modes = sorted(set(m))
        if "gawronski_normalization" in raw:
            g = raw["gawronski_normalization"]
            if g not in ("mode", "global"):
                raise PlacementError(f"placement.gawronski_normalization must be 'mode' or 'global', got {g!r}")
            cfg.gawronski_normalization = g
        if "correlation_eps" in raw:
            e = _num("correlation_eps", raw["correlation_eps"])
            if e >= 1:
                raise PlacementError(f"placement.correlation_eps must be in (0, 1), got {e}")
            cfg.correlation_eps = e
        if "dt" in raw:
            cfg.dt = _num("dt", raw["dt"])
        if "lqg_discrete" in cfg.criteria and cfg.dt is None:
            raise PlacementError("placement.criteria has 'lqg_discrete': set placement.dt (sample time, s)")
        for key in ("figures", "vtu"):
            if key in raw:
                if not isinstance(raw[key], bool):
                    raise PlacementError(f"placement.{key} must be true or false, got {raw[key]!r}")
                setattr(cfg, key, raw[key])
    except PlacementError as exc:
        raise PlacementError(f"{source}: {exc}") from None
    return cfg


def load_config(path: str | Path | None) -> PlacementConfig:
    """Read and validate ``placement.toml`` (``None``: the defaults)."""
    if path is None:
        return PlacementConfig()
    path = Path(path)
    if not path.is_file():
        raise PlacementError(f"{path}: no such placement config file")
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise PlacementError(f"{path}: invalid TOML ({exc})") from None
    return parse_config(raw, str(path))
