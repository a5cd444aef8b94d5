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
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from placement.config import OPTIONS as PLACEMENT_OPTIONS
from placement.config import normalize_options
from placement.errors import PlacementError

from .errors import DesignError
from .where import error_line, locate
from .schema import (GEOMETRY, MATERIAL, MODES, OUTPUT, PLACEMENT, PLACEMENT_RUN, SCHEMA, SECTION,
                     SET_BY_THE_RUN, SUPPORT, SYNTHESIS, _show, _table, _typename)

__all__ = [
    "Design",
    "load_design",
    "parse_design",
    "design_from_mapping",
    "default_design",
    "canonical_json",
]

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

    def refusal(self, message: str) -> str:
        """``message`` (naming a key, ``modes.count = 0: ...``) as a one-line refusal naming
        the design file and the key's line, ``design.toml:4: modes.count = 0: ...``. A
        message that names no line of the file (a command-line option, the embedded default
        design) is returned as it is."""
        if self.path is None:
            return message
        where = str(self.path)
        bare = message.removeprefix(where + ": ")
        if error_line(self.text, bare, tuple(SCHEMA)) is None:
            return message
        return locate(bare, self.text, where, tuple(SCHEMA))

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


def _placement(raw: Any, where: str) -> dict[str, Any]:
    """The ``[placement]`` table: the run's switches validated here, the library's
    parameters by :func:`placement.config.normalize_options` (one schema, one validator)."""
    if not isinstance(raw, dict):
        raise DesignError(f"placement: expected a table, got {_typename(raw)}")
    for k in raw:
        if k not in PLACEMENT:
            hint = " (set by the run)" if k in SET_BY_THE_RUN else ""
            raise DesignError(f"unknown key placement.{k}{hint}; allowed are "
                              + ", ".join(sorted(PLACEMENT)))
    out = _table("placement", PLACEMENT_RUN, {k: v for k, v in raw.items() if k in PLACEMENT_RUN})
    # an empty list is how a design file (and its resolved copy) says "not given"
    lib = {k: v for k, v in raw.items() if k not in PLACEMENT_RUN
           and not (v == [] and PLACEMENT_OPTIONS[k].default is None)}
    if "lqg_discrete" in lib.get("criteria", ()) and out["time"] != "discrete":
        raise DesignError('placement.criteria has "lqg_discrete": set placement.time = '
                          '"discrete" (its dt is 1/synthesis.sample_rate_hz)')
    given = normalize_options({**lib, **({"dt": 1.0} if out["time"] == "discrete" else {})},
                              source=where)
    for k, key in PLACEMENT.items():
        if k not in PLACEMENT_RUN:
            out[k] = given[k] if k in given else copy.deepcopy(key.default)
    return {k: out[k] for k in PLACEMENT}


def parse_design(text: str, path: str | Path | None = None) -> Design:
    """Parse and validate a design file's text (the schema checks; the names of regions and
    node sets are checked against the mesh by the mesh stage)."""
    where = str(path) if path else "design"
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{where}: not valid TOML ({exc})") from None
    if path is None:
        return design_from_mapping(raw, path, text)
    try:
        return design_from_mapping(raw, path, text)
    except (DesignError, PlacementError) as exc:  # the refusal names the file and line
        raise DesignError(locate(str(exc), text, path, tuple(SCHEMA))) from None


def design_from_mapping(raw: dict[str, Any], path: str | Path | None = None,
                        text: str = "") -> Design:
    """Validate a design given as a mapping of tables (what ``tomllib`` returns)."""
    where = str(path) if path else "design"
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
        if g.get("units", "m") != "m":  # the generator never reads it: an error, not silence
            raise DesignError(f'geometry.units = "{g["units"]}" is only read with geometry.kind = '
                              '"file" (the suspension generator\'s parameters are in metres)')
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
    for name in data["materials"]:  # the generator never reads them: an error, not silence
        if geo["kind"] != "file":
            raise DesignError(
                f'materials.{name}: [materials] tables are only read with geometry.kind = "file"; '
                "the suspension generator's material is geometry.suspension.youngs_modulus, "
                "poisson_ratio and density")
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

    data["placement"] = _placement(raw.get("placement", {}), where)
    p = data["placement"]
    if p["b"] and m["f_max_hz"] is None and len(p["b"]) != m["count"]:
        raise DesignError(
            f"placement.b has {len(p['b'])} values for modes.count = {m['count']}; "
            "give one ratio per mode (or none)"
        )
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
    if (s["method"] == "periodic" and s["enabled"] and s["use_gages"] and p["enabled"]
            and p["n_gages"] > 1):
        raise DesignError(f"placement.n_gages = {p['n_gages']}: synthesis.method = \"periodic\" "
                          "feeds back one gage; set placement.n_gages = 1 or "
                          "synthesis.use_gages = false")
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
    if p.is_dir():
        raise DesignError(f"{p}: is a folder, not a design file; give the .toml file")
    if not p.is_file():
        raise DesignError(f"{p}: no such design file")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise DesignError(f"{p}: not a UTF-8 text file") from None
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark (Windows editors), as in decks
    d = parse_design(text, p)
    d.path = p
    return d


def default_design() -> Design:
    """The embedded default design: the bundled example suspension with every default."""
    return parse_design("", None)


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
