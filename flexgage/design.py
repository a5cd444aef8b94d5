"""The design file: a TOML description of one geometry-in design run, validated up front.

A design file has the tables ``[geometry]``, ``[materials.NAME]``, ``[[supports]]``,
``[modes]``, ``[placement]``, ``[synthesis]`` and ``[output]`` (schema in
``docs/design-file.md``). Every key is optional; an empty file (or no file at all) is the
embedded default design: the bundled example suspension of :func:`meshes.suspension`.

Validation happens before any work starts. Unknown keys, wrong types, impossible values
and references to missing regions or node sets raise :class:`~flexgage.errors.DesignError`
with a message that names the key (``placement.theta_step_deg``) and what is allowed.

All quantities are SI (m, Pa, kg/m^3, s) except where the key name carries a unit
(``f_max_hz``, ``theta_step_deg``, ``pes_noise_nm``). Mesh-file coordinates are in
``geometry.units`` and are converted once, by the reader.

Examples
--------
>>> d = parse_design('[modes]\\ncount = 8\\n')
>>> d["modes"]["count"], d["geometry"]["kind"]
(8, 'suspension')
>>> parse_design('[modes]\\ncount = -1\\n')
Traceback (most recent call last):
...
flexgage.errors.DesignError: modes.count = -1: must be an integer >= 1
>>> parse_design('[mode]\\ncount = 8\\n')
Traceback (most recent call last):
...
flexgage.errors.DesignError: unknown table [mode]; allowed are geometry, materials, modes, output, placement, supports, synthesis
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import json
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import DesignError

__all__ = [
    "Design",
    "Key",
    "SCHEMA",
    "UNITS",
    "load_design",
    "parse_design",
    "design_from_dict",
    "default_design",
    "canonical_json",
]

#: Length units accepted for mesh files (value: metres per unit): those of :func:`meshes.read`.
try:
    from meshes import UNITS as _MESH_UNITS
except ImportError:  # pragma: no cover - meshes without its reader
    _MESH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "in": 0.0254}
UNITS: dict[str, float] = dict(_MESH_UNITS)

_DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")


# ----------------------------------------------------------------------------------------
# schema machinery
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Key:
    """One key of the schema.

    ``kind`` is one of ``"int"``, ``"float"``, ``"bool"``, ``"str"``, ``"floats"`` (list of
    numbers), ``"strs"`` (list of strings), ``"float|floats"`` and ``"optfloat"``
    (a number, or absent meaning None). ``check`` returns an error text or None.
    """

    kind: str
    default: Any
    doc: str
    choices: tuple[Any, ...] | None = None
    check: Callable[[Any], str | None] | None = None
    length: int | None = None


def _positive(v: float) -> str | None:
    return None if v > 0 else "must be > 0"


def _nonneg(v: float) -> str | None:
    return None if v >= 0 else "must be >= 0"


def _atleast(lo: int) -> Callable[[int], str | None]:
    return lambda v: None if v >= lo else f"must be an integer >= {lo}"


def _between(lo: float, hi: float, open_lo: bool = False) -> Callable[[float], str | None]:
    def chk(v: float) -> str | None:
        ok = (v > lo if open_lo else v >= lo) and v <= hi
        return None if ok else f"must be in {'(' if open_lo else '['}{lo:g}, {hi:g}]"

    return chk


def _zeta_check(v: Any) -> str | None:
    vals = v if isinstance(v, list) else [v]
    if not vals:
        return "must not be empty"
    return None if all(0 <= x < 1 for x in vals) else "damping ratios must be in [0, 1)"


def _all_positive(v: list[float]) -> str | None:
    return None if all(x > 0 for x in v) else "all values must be > 0"


def _all_nonneg(v: list[float]) -> str | None:
    return None if all(x >= 0 for x in v) else "all values must be >= 0"


GEOMETRY = {
    "kind": Key("str", "suspension", "`suspension` (parametric generator) or `file` (a mesh file)",
                choices=("suspension", "file")),
    "file": Key("str", "", "mesh file (kind = `file`), relative to the design file"),
    "units": Key("str", "m", "length unit of the mesh file's coordinates", choices=tuple(UNITS)),
    "head_point": Key("floats", [], "read/write head point [x, y, z] in m (kind = `file`)", length=3),
    "head_node_set": Key("str", "", "node set rigidly carrying the head point (kind = `file`)"),
    "pivot": Key("floats", [], "actuator pivot [x, y, z] in m (kind = `file`; VCM input)", length=3),
}
MATERIAL = {
    "E": Key("float", 193e9, "Young's modulus, Pa", check=_positive),
    "nu": Key("float", 0.29, "Poisson's ratio", check=_between(-1.0, 0.5, open_lo=True)),
    "rho": Key("float", 7930.0, "density, kg/m^3", check=_positive),
}
SECTION = {
    "material": Key("str", "", "name of a `[materials.NAME]` table (required)"),
    "thickness": Key("float", 0.0, "shell thickness, m (required)", check=_positive),
}
SUPPORT = {
    "node_set": Key("str", "", "node set to support (required)"),
    "dofs": Key("strs", list(_DOF_NAMES), "fixed DOFs, any of ux uy uz rx ry rz", choices=_DOF_NAMES),
}
MODES = {
    "count": Key("int", 8, "number of flexible modes to compute", check=_atleast(1)),
    "f_max_hz": Key("optfloat", None, "compute every mode up to this frequency instead (Hz)",
                    check=_positive),
    "damping": Key("float|floats", 0.02, "modal damping ratio: one value, or one per mode",
                   check=_zeta_check),
    "rayleigh": Key("floats", [], "Rayleigh damping [alpha (1/s), beta (s)] instead of `damping`",
                    length=2, check=_all_nonneg),
    "strain_at": Key("str", "centroid", "where surface strain is evaluated",
                     choices=("centroid", "gauss")),
}
PLACEMENT = {
    "enabled": Key("bool", True, "run the placement stage"),
    "regions": Key("strs", [], "regions holding candidate gages (empty: every shell region)"),
    "surfaces": Key("strs", ["top", "bottom"], "sheet surfaces holding candidates",
                    choices=("top", "bottom")),
    "theta_step_deg": Key("float", 2.0, "gage-angle grid step over [0, 180), degrees",
                          check=_between(0.0, 90.0, open_lo=True)),
    "criteria": Key("strs", ["lqg_exact", "lqg_approx", "obs_min_eig"],
                    "criteria evaluated on every candidate (the first one ranks)",
                    choices=("lqg_exact", "lqg_approx", "obs_min_eig", "obs_closed_form",
                             "obs_offtrack", "h2", "hinf", "hankel")),
    "w": Key("float", 1e-7, "disturbance intensity w (Oldham Table 1): intensity of the VCM-"
             "equivalent base angular acceleration, (rad/s^2)^2 s", check=_positive),
    "open_loop_offtrack_nm": Key("float", 5.0, "scale w so that the open-loop off-track σ of "
                                 "the flexible modes (no gage) is this value, nm; 0: use w as given",
                                 check=_nonneg),
    "v": Key("float", 1e-15, "gage noise intensity v (Oldham Table 1), V^2 s", check=_positive),
    "k_sense": Key("float", 60.0, "gage sensitivity K_sense, V per unit strain", check=_positive),
    "b": Key("floats", [], "Oldham-style per-mode disturbance ratios b_i (empty: 1 for every "
             "mode)", check=_all_nonneg),
    "disturbances": Key("strs", [], "FE disturbance patterns of the modal data instead of b "
                        "(e.g. \"head_lateral_force\")"),
    "n_gages": Key("int", 1, "number of gages chosen (greedy on the ranking criterion)",
                   check=_atleast(1)),
    "time": Key("str", "continuous", "continuous- or discrete-time (ZOH at "
                "synthesis.sample_rate_hz) Gawronski indices", choices=("continuous", "discrete")),
    "gawronski_normalization": Key("str", "mode", "normalization of the Gawronski indices",
                                   choices=("mode", "global")),
}
SYNTHESIS = {
    "enabled": Key("bool", True, "run the synthesis stage"),
    "method": Key("str", "h2", "controller synthesis method",
                  choices=("lqg", "h2", "hinf", "periodic")),
    "sample_rate_hz": Key("float", 25e3, "PES sample rate, Hz (0: continuous-time design)",
                          check=_nonneg),
    "fast_rate_hz": Key("float", 50e3, "gage/RPES/actuation rate of the periodic design, Hz",
                        check=_positive),
    "vcm": Key("str", "chen6", "VCM actuator model (Chen et al. ch. 6)", choices=("chen6",)),
    "microactuator": Key("str", "none", "second-stage actuator",
                         choices=("none", "chen9.2")),
    "use_gages": Key("bool", True, "feed the chosen gage signals to the controller"),
    "pes_noise_nm": Key("float", 1.0, "RMS PES measurement noise at the PES sample rate, nm",
                        check=_positive),
    "windage": Key("float", 1e-13, "intensity of each FE disturbance pattern (the lateral head "
                   "force), N^2 s", check=_nonneg),
    "vcm_disturbance": Key("float", 1e-8, "intensity of the VCM input disturbance, V^2 s",
                           check=_positive),
    "effort_weight": Key("float", 1e-6, "weight of the VCM voltage in the cost, m/V (1e-6: "
                         "about 1.2 kHz crossover, 5 dB gain and 35 deg phase margin on the "
                         "bundled suspension; smaller is faster but fragile)",
                         check=_positive),
    "max_control_v": Key("float", 3.0, "VCM voltage limit, V", check=_positive),
    "uncertain_modes": Key("int", 2, "periodic: number of suspension modes with uncertain "
                           "frequency (those with the largest off-track response)", check=_atleast(0)),
    "freq_uncertainty": Key("float", 0.02, "periodic: relative natural-frequency uncertainty of "
                            "those modes (Theorem 5 certifies about ±2 % on two lightly damped "
                            "modes of the bundled suspension, see docs/periodic.md)", check=_between(0.0, 0.5)),
    "max_iterations": Key("int", 1, "periodic: iterations of the D-K-like alternation",
                          check=_atleast(1)),
    "monte_carlo_samples": Key("int", 400, "periodic: uncertainty samples of the Monte Carlo "
                               "analysis", check=_atleast(1)),
}
OUTPUT = {
    "dir": Key("str", "flexgage-results", "results folder (relative to the design file)"),
    "vtu": Key("bool", True, "write VTU files for ParaView"),
    "mode_pictures": Key("int", 6, "number of modes drawn in the report", check=_atleast(0)),
    "dpi": Key("int", 100, "figure resolution", check=_between(30, 400)),
}

#: The schema: table name -> key -> :class:`Key`. ``materials`` and ``geometry.sections``
#: are tables of tables; ``supports`` is an array of tables; ``geometry.suspension`` holds
#: the keyword arguments of :func:`meshes.suspension`.
SCHEMA: dict[str, dict[str, Key]] = {
    "geometry": GEOMETRY,
    "materials": MATERIAL,
    "supports": SUPPORT,
    "modes": MODES,
    "placement": PLACEMENT,
    "synthesis": SYNTHESIS,
    "output": OUTPUT,
}


def _typename(v: Any) -> str:
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array",
            dict: "table"}.get(type(v), type(v).__name__)


def _coerce(where: str, key: Key, v: Any) -> Any:
    """Check type, choices and value of one key; return the normalized value."""

    def bad(allowed: str) -> DesignError:
        return DesignError(f"{where} = {_show(v)}: {allowed}")

    def number(x: Any) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise bad(f"expected a number, got {_typename(x)}")
        x = float(x)
        if not math.isfinite(x):
            raise bad("must be a finite number")
        return x

    kind = key.kind
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad(f"expected an integer, got {_typename(v)}")
        out: Any = v
    elif kind in ("float", "optfloat"):
        out = number(v)
    elif kind == "bool":
        if not isinstance(v, bool):
            raise bad(f"expected true or false, got {_typename(v)}")
        out = v
    elif kind == "str":
        if not isinstance(v, str):
            raise bad(f"expected a string, got {_typename(v)}")
        out = v
    elif kind in ("floats", "strs", "float|floats"):
        if kind == "float|floats" and not isinstance(v, list):
            out = number(v)
        else:
            if not isinstance(v, list):
                raise bad(f"expected an array, got {_typename(v)}")
            if kind == "strs":
                for x in v:
                    if not isinstance(x, str):
                        raise bad(f"expected an array of strings, got an element {_typename(x)}")
                out = list(v)
            else:
                out = [number(x) for x in v]
            if key.length is not None and out and len(out) != key.length:
                raise bad(f"expected {key.length} values, got {len(out)}")
    else:  # pragma: no cover - schema error
        raise AssertionError(kind)
    if key.choices is not None:
        vals = out if isinstance(out, list) else [out]
        for x in vals:
            if x not in key.choices:
                raise DesignError(
                    f"{where} = {_show(v)}: {_show(x)} is not allowed; allowed are "
                    + ", ".join(_show(c) for c in key.choices)
                )
        if isinstance(out, list) and len(set(out)) != len(out):
            raise bad("values must not repeat")
    if key.check is not None:
        msg = key.check(out)
        if msg:
            raise bad(msg)
    return out


def _show(v: Any) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{...}"
    return repr(v)


def _table(where: str, schema: dict[str, Key], raw: Any, free: tuple[str, ...] = ()) -> dict:
    """Validate one table against ``schema``; keys in ``free`` are passed through."""
    if not isinstance(raw, dict):
        raise DesignError(f"{where}: expected a table, got {_typename(raw)}")
    out: dict[str, Any] = {}
    for k in raw:
        if k not in schema and k not in free:
            allowed = ", ".join(sorted(list(schema) + list(free)))
            raise DesignError(f"unknown key {where}.{k}; allowed are {allowed}")
    for k, key in schema.items():
        if k in raw:
            out[k] = _coerce(f"{where}.{k}", key, raw[k])
        else:
            out[k] = copy.deepcopy(key.default)
    for k in free:
        if k in raw:
            out[k] = raw[k]
    return out


# ----------------------------------------------------------------------------------------
# the design value
# ----------------------------------------------------------------------------------------
@dataclass
class Design:
    """A validated design: ``data`` holds every table with defaults filled in.

    ``path`` is the design file (None for the embedded default); ``base_dir`` resolves
    relative paths (the design file's folder, or the current folder).
    """

    data: dict[str, Any]
    path: Path | None = None
    base_dir: Path = field(default_factory=Path.cwd)
    text: str = ""

    def __getitem__(self, table: str) -> Any:
        return self.data[table]

    @property
    def name(self) -> str:
        return self.path.name if self.path else "(embedded default design)"

    def resolve(self, p: str) -> Path:
        """A path from the design file, relative to :attr:`base_dir`."""
        q = Path(p).expanduser()
        return q if q.is_absolute() else (self.base_dir / q)

    @property
    def mesh_file(self) -> Path | None:
        g = self.data["geometry"]
        return self.resolve(g["file"]) if g["kind"] == "file" else None

    def to_json(self) -> str:
        """The resolved design (defaults filled) as canonical JSON."""
        return canonical_json(self.data)

    def to_toml(self) -> str:
        """The resolved design as TOML (the exact inputs used, for the report)."""
        return to_toml(self.data)


def canonical_json(obj: Any) -> str:
    """Deterministic JSON (sorted keys, no whitespace variation) used for hashing.

    >>> canonical_json({"b": 1, "a": [1.0, "x"]})
    '{"a":[1.0,"x"],"b":1}'
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def to_toml(data: dict[str, Any]) -> str:
    """Serialize a resolved design (as produced by :func:`parse_design`) to TOML.

    >>> d = default_design()
    >>> parse_design(d.to_toml()).data == d.data
    True
    """
    lines: list[str] = []

    def emit_table(header: str, tab: dict[str, Any]) -> None:
        scalars = {k: v for k, v in tab.items() if not isinstance(v, dict) and v is not None}
        lines.append(f"[{header}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {_toml_value(v)}")
        lines.append("")
        for k, v in tab.items():
            if isinstance(v, dict):
                if all(isinstance(x, dict) for x in v.values()) and v:
                    for name, sub in v.items():
                        emit_table(f"{header}.{k}.{_toml_key(name)}", sub)
                else:
                    emit_table(f"{header}.{k}", v)

    for table in ("geometry", "materials", "supports", "modes", "placement", "synthesis", "output"):
        v = data[table]
        if table == "materials":
            for name, sub in v.items():
                emit_table(f"materials.{_toml_key(name)}", sub)
        elif table == "supports":
            for sub in v:
                lines.append("[[supports]]")
                for k, x in sub.items():
                    lines.append(f"{k} = {_toml_value(x)}")
                lines.append("")
        else:
            emit_table(table, v)
    return "\n".join(lines).rstrip() + "\n"


def _toml_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def parse_design(text: str, path: str | Path | None = None) -> Design:
    """Parse and validate a design file's text (the schema checks; see :func:`check_design`
    for the checks against the geometry)."""
    where = str(path) if path else "design"
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{where}: not valid TOML ({exc})") from None
    return design_from_dict(raw, path, text)


def design_from_dict(raw: dict[str, Any], path: str | Path | None = None, text: str = "") -> Design:
    """Validate a design given as the parsed TOML tables (what :func:`parse_design` does
    after reading the text; design studies validate each variant's tables with it)."""
    for t in raw:
        if t not in SCHEMA:
            raise DesignError(f"unknown table [{t}]; allowed are {', '.join(sorted(SCHEMA))}")
    data: dict[str, Any] = {}

    g = raw.get("geometry", {})
    data["geometry"] = _table("geometry", GEOMETRY, g, free=("suspension", "sections"))
    geo = data["geometry"]
    susp = geo.get("suspension", {})
    if not isinstance(susp, dict):
        raise DesignError(f"geometry.suspension: expected a table, got {_typename(susp)}")
    for k, v in susp.items():
        if isinstance(v, (dict,)) or (isinstance(v, list) and any(isinstance(x, dict) for x in v)):
            raise DesignError(f"geometry.suspension.{k}: expected a number, string or array")
    geo["suspension"] = dict(susp)
    secs = geo.get("sections", {})
    if not isinstance(secs, dict):
        raise DesignError(f"geometry.sections: expected a table of regions, got {_typename(secs)}")
    geo["sections"] = {r: _table(f"geometry.sections.{r}", SECTION, s) for r, s in secs.items()}
    for r, s in geo["sections"].items():
        for k in ("material", "thickness"):
            if k not in secs[r]:
                raise DesignError(f"geometry.sections.{r}.{k} is required")
    if geo["kind"] == "file":
        if not geo["file"]:
            raise DesignError('geometry.file is required when geometry.kind = "file"')
        if susp:
            raise DesignError('geometry.suspension is only allowed with geometry.kind = "suspension"')
    else:
        for k in ("file", "head_node_set"):
            if geo[k]:
                raise DesignError(f'geometry.{k} is only allowed with geometry.kind = "file"')
        for k in ("head_point", "pivot"):
            if geo[k]:
                raise DesignError(f'geometry.{k} is only allowed with geometry.kind = "file" '
                                  "(the suspension generator places them)")
        if geo["sections"]:
            raise DesignError('geometry.sections is only allowed with geometry.kind = "file" '
                              "(set thicknesses as geometry.suspension parameters)")

    mats = raw.get("materials", {})
    if not isinstance(mats, dict):
        raise DesignError(f"materials: expected tables [materials.NAME], got {_typename(mats)}")
    data["materials"] = {}
    for name, m in mats.items():
        data["materials"][name] = _table(f"materials.{name}", MATERIAL, m)
    for r, s in geo["sections"].items():
        if s["material"] not in data["materials"]:
            allowed = ", ".join(sorted(data["materials"])) or "none defined"
            raise DesignError(
                f"geometry.sections.{r}.material = {_show(s['material'])}: no table "
                f"[materials.{s['material']}]; materials are {allowed}"
            )

    sup = raw.get("supports", [])
    if not isinstance(sup, list):
        raise DesignError("supports: expected an array of tables [[supports]]")
    data["supports"] = []
    for i, s in enumerate(sup):
        t = _table(f"supports[{i}]", SUPPORT, s)
        if not t["node_set"]:
            raise DesignError(f"supports[{i}].node_set is required")
        if not t["dofs"]:
            raise DesignError(f"supports[{i}].dofs must name at least one DOF")
        data["supports"].append(t)
    if sup and geo["kind"] != "file":
        raise DesignError('supports are only allowed with geometry.kind = "file" '
                          "(the suspension is clamped at its base plate)")

    data["modes"] = _table("modes", MODES, raw.get("modes", {}))
    m = data["modes"]
    if isinstance(m["damping"], list) and m["f_max_hz"] is None and len(m["damping"]) != m["count"]:
        raise DesignError(
            f"modes.damping has {len(m['damping'])} values for modes.count = {m['count']}; "
            "give one value or one per mode"
        )
    if m["rayleigh"] and "damping" in raw.get("modes", {}):
        raise DesignError("modes.damping and modes.rayleigh exclude each other; give one")

    data["placement"] = _table("placement", PLACEMENT, raw.get("placement", {}))
    p = data["placement"]
    if not p["surfaces"]:
        raise DesignError("placement.surfaces must name at least one of top, bottom")
    if not p["criteria"]:
        raise DesignError("placement.criteria must name at least one criterion")
    if p["b"] and m["f_max_hz"] is None and len(p["b"]) != m["count"]:
        raise DesignError(
            f"placement.b has {len(p['b'])} values for modes.count = {m['count']}; "
            "give one ratio per mode (or none)"
        )
    if p["b"] and p["disturbances"]:
        raise DesignError("placement.b and placement.disturbances exclude each other: Oldham-"
                          "style ratios or FE disturbance patterns")
    if p["n_gages"] > 1 and "lqg_exact" not in p["criteria"]:
        raise DesignError(f"placement.n_gages = {p['n_gages']} needs \"lqg_exact\" in "
                          "placement.criteria (gages are added greedily on the joint exact cost)")
    data["synthesis"] = _table("synthesis", SYNTHESIS, raw.get("synthesis", {}))
    s = data["synthesis"]
    if s["method"] == "periodic":
        if s["sample_rate_hz"] <= 0:
            raise DesignError("synthesis.sample_rate_hz must be > 0 for method = \"periodic\"")
        ratio = s["fast_rate_hz"] / s["sample_rate_hz"]
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise DesignError(
                f"synthesis.fast_rate_hz = {s['fast_rate_hz']!r} must be an integer multiple of "
                f"synthesis.sample_rate_hz = {s['sample_rate_hz']!r} (the period N)"
            )
    if geo["kind"] == "file" and not geo["head_point"]:
        for table, enabled in (("placement", p["enabled"]), ("synthesis", s["enabled"])):
            if enabled:
                raise DesignError(f"{table} needs the head off-track output: set "
                                  f"geometry.head_point (and geometry.pivot for the VCM input), "
                                  f"or {table}.enabled = false")
    if geo["kind"] == "file" and geo["head_point"] and not geo["pivot"]:
        for table, enabled in (("placement", p["enabled"] and not p["disturbances"]),
                               ("synthesis", s["enabled"])):
            if enabled:
                raise DesignError(f"{table} needs the VCM input: set geometry.pivot (the actuator "
                                  f"pivot, m){' or placement.disturbances' if table == 'placement' else ''}")
    if p["time"] == "discrete" and s["sample_rate_hz"] <= 0:
        raise DesignError("placement.time = \"discrete\" needs synthesis.sample_rate_hz > 0")
    if s["enabled"] and s["use_gages"] and not p["enabled"]:
        raise DesignError("synthesis.use_gages = true needs placement.enabled = true "
                          "(or set synthesis.use_gages = false)")
    data["output"] = _table("output", OUTPUT, raw.get("output", {}))
    if not data["output"]["dir"]:
        raise DesignError("output.dir must not be empty")
    p_ = Path(path) if path else None
    base = p_.parent if p_ else Path.cwd()
    return Design(data=data, path=p_, base_dir=base.resolve(), text=text)


def load_design(path: str | Path | None) -> Design:
    """Read and validate a design file; ``None`` gives the embedded default design."""
    if path is None:
        return default_design()
    p = Path(path)
    if not p.is_file():
        raise DesignError(f"{p}: no such design file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise DesignError(f"{p}: not a UTF-8 text file") from None
    d = parse_design(text, p)
    d.path = p
    return d


def default_design() -> Design:
    """The embedded default design: the bundled example suspension with every default."""
    return parse_design("", None)


# ----------------------------------------------------------------------------------------
# checks against the libraries and the geometry (still before any heavy work)
# ----------------------------------------------------------------------------------------
def suspension_parameters() -> dict[str, inspect.Parameter] | None:
    """Keyword parameters of :func:`meshes.suspension` (None while it does not exist)."""
    try:
        import meshes
    except ImportError:  # pragma: no cover
        return None
    fn = getattr(meshes, "suspension", None)
    if fn is None:
        return None
    sig = inspect.signature(fn)
    return {
        k: p for k, p in sig.parameters.items()
        if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
    }


def check_suspension_parameters(design: Design) -> None:
    """Unknown or mistyped ``geometry.suspension`` parameters -> DesignError."""
    params = design["geometry"]["suspension"]
    if not params:
        return
    known = suspension_parameters()
    if known is None:
        raise DesignError("geometry.suspension: the suspension generator (meshes.suspension) "
                          "is not available in this installation")
    for k, v in params.items():
        if k not in known:
            raise DesignError(f"unknown key geometry.suspension.{k}; allowed are "
                              + ", ".join(sorted(known)))
        default = known[k].default
        if default is inspect.Parameter.empty or default is None:
            continue
        if isinstance(default, bool):
            if not isinstance(v, bool):
                raise DesignError(f"geometry.suspension.{k} = {_show(v)}: expected true or false")
        elif isinstance(default, (int, float)):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise DesignError(f"geometry.suspension.{k} = {_show(v)}: expected a number, "
                                  f"got {_typename(v)}")
            if isinstance(default, int) and not isinstance(v, int):
                raise DesignError(f"geometry.suspension.{k} = {_show(v)}: expected an integer")
        elif isinstance(default, str):
            if not isinstance(v, str):
                raise DesignError(f"geometry.suspension.{k} = {_show(v)}: expected a string")
        elif isinstance(default, (tuple, list)):
            if not isinstance(v, list) or len(v) != len(default):
                raise DesignError(f"geometry.suspension.{k} = {_show(v)}: expected an array of "
                                  f"{len(default)} values")


def check_against_mesh(design: Design, regions: list[str], node_sets: list[str],
                       has_deck_sections: bool = False, has_deck_supports: bool = False) -> None:
    """Region and node-set references of the design against the mesh's names.

    Raised before the (expensive) modal stage; the message lists the available names.
    """
    geo = design["geometry"]
    rs = sorted(regions)
    for r in geo["sections"]:
        if r not in regions:
            raise DesignError(f"geometry.sections.{r}: the mesh has no region {r!r}; regions are "
                              + (", ".join(rs) or "none"))
    for r in design["placement"]["regions"]:
        if r not in regions:
            raise DesignError(f"placement.regions: the mesh has no region {r!r}; regions are "
                              + (", ".join(rs) or "none"))
    ns = sorted(node_sets)
    for i, s in enumerate(design["supports"]):
        if s["node_set"] not in node_sets:
            raise DesignError(f"supports[{i}].node_set: the mesh has no node set "
                              f"{s['node_set']!r}; node sets are " + (", ".join(ns) or "none"))
    if geo["head_node_set"] and geo["head_node_set"] not in node_sets:
        raise DesignError(f"geometry.head_node_set: the mesh has no node set "
                          f"{geo['head_node_set']!r}; node sets are " + (", ".join(ns) or "none"))
    if geo["kind"] == "file":
        if not geo["sections"] and not has_deck_sections:
            raise DesignError("geometry.sections: the mesh file defines no shell sections; map "
                              "every shell region to a section, e.g. [geometry.sections."
                              f"{rs[0] if rs else 'REGION'}] material = \"steel\" thickness = 5e-5")
        if not design["supports"] and not has_deck_supports:
            raise DesignError("supports: the mesh file defines no boundary conditions; add "
                              "[[supports]] node_set = \"...\" (node sets are "
                              + (", ".join(ns) or "none") + ")")


# ----------------------------------------------------------------------------------------
# hashing
# ----------------------------------------------------------------------------------------
def sha256_text(*parts: str) -> str:
    """SHA-256 of the parts joined by NUL.

    >>> sha256_text("a", "b")[:12]
    '59b271ae1bbc'
    """
    h = hashlib.sha256()
    for i, p in enumerate(parts):
        if i:
            h.update(b"\0")
        h.update(p.encode())
    return h.hexdigest()


# ----------------------------------------------------------------------------------------
# documentation
# ----------------------------------------------------------------------------------------
_KIND_TEXT = {"int": "integer", "float": "number", "optfloat": "number", "bool": "boolean",
              "str": "string", "floats": "array of numbers", "strs": "array of strings",
              "float|floats": "number or array"}


def schema_markdown() -> str:
    """The key tables of ``docs/design-file.md`` (generated from :data:`SCHEMA`; a test
    checks that the document contains them verbatim)."""
    out = []
    for table, keys in SCHEMA.items():
        head = {"materials": "[materials.NAME]", "supports": "[[supports]]"}.get(table, f"[{table}]")
        out.append(f"#### `{head}`\n")
        out.append("| key | type | default | meaning |")
        out.append("|---|---|---|---|")
        for k, key in keys.items():
            d = "(none)" if key.default is None else f"`{_show(key.default)}`"
            allowed = (" Allowed: " + ", ".join(f"`{c}`" for c in key.choices) + ".") if key.choices else ""
            out.append(f"| `{k}` | {_KIND_TEXT[key.kind]} | {d} | {key.doc}.{allowed} |")
        out.append("")
    return "\n".join(out)
