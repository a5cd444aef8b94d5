"""The schema of the design file: every table, key, type, default, meaning and check.

:data:`SCHEMA` maps a table name to its keys (:class:`Key`); ``[placement]`` is the
placement library's own schema (:data:`placement.config.OPTIONS`) plus the run's switches
(:data:`PLACEMENT_RUN`). :func:`schema_markdown` renders the key tables of
``docs/design-file.md`` (a test checks that the document contains them verbatim).
:mod:`flexgage.design` validates a design file against it.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from meshes import UNITS as MESH_UNITS
from placement.config import OPTIONS as PLACEMENT_OPTIONS

from .errors import DesignError

__all__ = ["Key", "SCHEMA", "UNITS", "PLACEMENT_RUN", "SET_BY_THE_RUN", "schema_markdown"]

#: Length units accepted for mesh files (value: metres per unit): those of :func:`meshes.read`.
UNITS: dict[str, float] = dict(MESH_UNITS)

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
#: ``[placement]``: the application's switches ...
PLACEMENT_RUN = {
    "enabled": Key("bool", True, "run the placement stage"),
    "time": Key("str", "continuous", "continuous- or discrete-time (ZOH at "
                "synthesis.sample_rate_hz) criteria: the Gawronski indices and lqg_discrete",
                choices=("continuous", "discrete")),
    "open_loop_offtrack_nm": Key("float", 5.0, "scale w so that the open-loop off-track σ of "
                                 "the flexible modes (no gage) is this value, nm; 0: use w as given",
                                 check=_nonneg),
}
#: ... and the placement library's parameters (:data:`placement.config.OPTIONS`, validated by
#: the library) except those the run sets itself: ``dt`` (from ``time``), figures and VTU.
SET_BY_THE_RUN = ("dt", "figures", "vtu")
PLACEMENT = {**PLACEMENT_RUN, **{
    k: Key(o.kind, [] if o.default is None and o.kind not in ("optfloat",) else o.default,
           o.doc, o.choices, o.check)
    for k, o in PLACEMENT_OPTIONS.items() if k not in SET_BY_THE_RUN}}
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
    "disturbance_model": Key("str", "drive", "lqg/h2/hinf disturbances: `drive` (rotational "
                             "vibration, windage at the fan level and RRO of the IEEJ HDD "
                             "benchmark, PES noise; synthesis.hdd.drive) or `white` (white VCM "
                             "input disturbance and windage of the intensities below)",
                             choices=("drive", "white")),
    "compare_gages": Key("bool", True, "lqg/h2/hinf: also design the loop without gage and "
                         "with a poor gage of the placement map, beside the best gage (the "
                         "gage's worth in closed loop)"),
    "margin_design": Key("str", "ltr", "h2/lqg: `ltr` — the H2 optimum if it meets the margin "
                         "targets below, else loop-transfer recovery at the VCM input and a "
                         "search on the effort weight for the smallest PES 3σ that meets them "
                         "(synthesis.margin_h2; every loop of the gage comparison alike); "
                         "`none` — the H2 optimum as it is. The report says whether each loop "
                         "meets the targets", choices=("ltr", "none")),
    "min_phase_margin_deg": Key("float", 30.0, "lqg/h2/hinf margin target: phase margin at "
                                "every control input, degrees", check=_nonneg),
    "min_gain_margin_db": Key("float", 6.0, "margin target: gain margin (up and down) at every "
                              "control input, dB", check=_nonneg),
    "max_sensitivity_db": Key("float", 8.0, "margin target: peak of the PES sensitivity |S|, dB "
                              "(the IEEJ benchmark's robustness target)"),
    "min_disk_margin": Key("float", 0.5, "margin target: symmetric disk margin alpha at every "
                           "control input (0.5: gain -4.4/+4.4 dB with 28 deg phase at once; "
                           "the IEEJ benchmark's target)", check=_nonneg),
    "robust_resonance_scales": Key("bool", False, "margin_design = `ltr`: the design must also "
                                   "be stable with every resonance at each of resonance_scales "
                                   "(Chen's check), at a large PES price"),
    "pes_noise_nm": Key("float", 1.0, "RMS PES measurement noise at the PES sample rate, nm "
                        "(1 nm: Conway & Horowitz's; the IEEJ benchmark has none)",
                        check=_positive),
    "windage": Key("float", 1e-13, "disturbance_model = `white`: intensity of each FE "
                   "disturbance pattern (the lateral head force), N^2 s", check=_nonneg),
    "resonance_scales": Key("floats", [0.75, 1.5], "lqg/h2/hinf: the nominal controller is "
                            "closed again around plants with every resonance (the suspension's "
                            "modes and the VCM arm's) at these factors of its frequency: "
                            "stability and PES σ (Chen et al. sec. 6.3, Fig. 6.4: 75 % and "
                            "150 %); [] for none", check=_all_positive),
    "vcm_disturbance": Key("float", 1e-8, "disturbance_model = `white` and periodic: intensity "
                           "of the VCM input disturbance, V^2 s", check=_positive),
    "effort_weight": Key("float", 1e-6, "weight of the VCM voltage in the cost, m/V: of the "
                         "H2 optimum, and where margin_design = `ltr` starts its search",
                         check=_positive),
    "max_control_v": Key("float", 3.0, "VCM voltage limit, V", check=_positive),
    "arm_length_m": Key("optfloat", None, "pivot-to-head distance of the VCM, m (default: from "
                        "the head point and pivot of the modal data)", check=_positive),
    "uncertain_modes": Key("int", 2, "periodic: number of suspension modes with uncertain "
                           "frequency (those with the largest off-track response)", check=_atleast(0)),
    "freq_uncertainty": Key("float", 0.02, "periodic: relative natural-frequency uncertainty of "
                            "those modes (Theorem 5 certifies ±2 % on the two off-track modes of "
                            "the bundled suspension, also with the range continuation; ±2.5 % is "
                            "not certified, see docs/periodic.md)", check=_between(0.0, 0.5)),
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
    "figures": Key("bool", False, "also write every figure of the report as figures/NAME.png "
                   "(report.html embeds them either way)"),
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
# documentation
# ----------------------------------------------------------------------------------------
_KIND_TEXT = {"int": "integer", "float": "number", "optfloat": "number", "bool": "boolean",
              "str": "string", "floats": "array of numbers", "strs": "array of strings",
              "float|floats": "number or array", "ints": "array of integers",
              "b": "array of numbers or of rows"}


def key_table(head: str, keys: dict[str, Key], blank: tuple[Any, ...] = (None,)) -> list[str]:
    """Markdown lines of one key table: a ``####`` heading ``head``, then key, type, default
    (``(none)`` for a default in ``blank``) and meaning with the allowed choices."""
    out = [f"#### {head}\n", "| key | type | default | meaning |", "|---|---|---|---|"]
    for k, key in keys.items():
        d = "(none)" if key.default in blank else f"`{_show(key.default)}`"
        allowed = (" Allowed: " + ", ".join(f"`{c}`" for c in key.choices) + ".") if key.choices else ""
        out.append(f"| `{k}` | {_KIND_TEXT[key.kind]} | {d} | {key.doc}.{allowed} |")
    return out + [""]


def schema_markdown() -> str:
    """The key tables of ``docs/design-file.md`` (generated from :data:`SCHEMA`; a test
    checks that the document contains them verbatim)."""
    out = []
    for table, keys in SCHEMA.items():
        head = {"materials": "[materials.NAME]", "supports": "[[supports]]"}.get(table, f"[{table}]")
        out += key_table(f"`{head}`", keys)
    return "\n".join(out)
