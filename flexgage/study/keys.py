"""Dotted design keys: which keys of the design schema a study may vary, their nominal
values and how a variant's design tables are built from the base design.

A dotted key names one value of the design file the way its TOML tables do:
``synthesis.effort_weight``, ``modes.count``, ``geometry.suspension.hinge_thickness``
(a keyword of :func:`meshes.suspension`), ``materials.steel.E``,
``geometry.sections.plate.thickness``. Arrays of tables (``[[supports]]``) cannot be varied.

>>> from flexgage.design import default_design
>>> d = default_design()
>>> design_key(d, "geometry.suspension.hinge_thickness").nominal
5.1e-05
>>> design_key(d, "placement.theta_stepdeg")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
flexgage.errors.DesignError: unknown key placement.theta_stepdeg; allowed are b, ..., theta_step_deg, ...
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass, field
from typing import Any

from ..design import Design, design_from_mapping
from ..schema import MATERIAL, SCHEMA, SECTION
from ..errors import DesignError

__all__ = ["DesignKey", "design_key", "variant_tables", "variant_design", "base_tables",
           "suspension_defaults"]

#: Key kinds that can be sampled or optimized over an interval.
NUMERIC = ("float", "int")


@dataclass(frozen=True)
class DesignKey:
    """One variable design key.

    ``path`` the table path (``("geometry", "suspension", "hinge_thickness")``); ``kind``
    ``"float"``, ``"int"``, ``"bool"``, ``"str"`` or ``"list"``; ``nominal`` its value in
    the base design (defaults filled in; SI units).
    """

    name: str
    path: tuple[str, ...]
    kind: str
    nominal: Any = field(compare=False, hash=False)


def _kind_of(schema_kind: str) -> str:
    return {"float": "float", "optfloat": "float", "int": "int", "bool": "bool",
            "str": "str"}.get(schema_kind, "list")


def _unknown(name: str, allowed: Any) -> DesignError:
    return DesignError(f"unknown key {name}; allowed are {', '.join(sorted(allowed))}")


def design_key(design: Design, name: str) -> DesignKey:
    """Resolve the dotted key ``name`` against the schema and ``design``.

    Raises
    ------
    DesignError
        Unknown table or key (the message lists the allowed ones), or a key that cannot be
        varied (arrays of tables, whole tables).
    """
    path = tuple(name.split("."))
    if not all(path):
        raise DesignError(f"{name!r}: not a dotted design key such as synthesis.effort_weight")
    table = path[0]
    if table not in SCHEMA:
        raise DesignError(f"unknown table [{table}] in {name}; allowed are "
                          + ", ".join(sorted(SCHEMA)))
    data = design.data
    if table == "supports":
        raise DesignError(f"{name}: [[supports]] is an array of tables and cannot be varied")
    if table == "materials":
        if len(path) != 3:
            raise DesignError(f"{name}: expected materials.NAME.KEY (e.g. materials.steel.E)")
        if path[1] not in data["materials"]:
            raise DesignError(f"{name}: the design has no table [materials.{path[1]}]; materials "
                              f"are {', '.join(sorted(data['materials'])) or 'none defined'}")
        if path[2] not in MATERIAL:
            raise _unknown(name, MATERIAL)
        return DesignKey(name, path, "float", data["materials"][path[1]][path[2]])
    if table == "geometry" and len(path) > 1 and path[1] == "suspension":
        return _suspension_key(design, name, path)
    if table == "geometry" and len(path) > 1 and path[1] == "sections":
        if len(path) != 4:
            raise DesignError(f"{name}: expected geometry.sections.REGION.KEY")
        secs = data["geometry"]["sections"]
        if path[2] not in secs:
            raise DesignError(f"{name}: the design has no table [geometry.sections.{path[2]}]; "
                              f"sections are {', '.join(sorted(secs)) or 'none defined'}")
        if path[3] not in SECTION:
            raise _unknown(name, SECTION)
        return DesignKey(name, path, _kind_of(SECTION[path[3]].kind), secs[path[2]][path[3]])
    schema = SCHEMA[table]
    if len(path) != 2:
        raise DesignError(f"{name}: expected {table}.KEY")
    if path[1] not in schema:
        raise _unknown(name, schema)
    return DesignKey(name, path, _kind_of(schema[path[1]].kind), data[table][path[1]])


def _suspension_key(design: Design, name: str, path: tuple[str, ...]) -> DesignKey:
    if design["geometry"]["kind"] != "suspension":
        raise DesignError(f'{name}: only with geometry.kind = "suspension"')
    if len(path) != 3:
        raise DesignError(f"{name}: expected geometry.suspension.PARAMETER")
    known = suspension_defaults()
    if path[2] not in known:
        raise _unknown(name, known)
    given = design["geometry"]["suspension"]
    nominal = given[path[2]] if path[2] in given else known[path[2]]
    kind = ("bool" if isinstance(nominal, bool) else "int" if isinstance(nominal, int)
            else "float" if isinstance(nominal, float) else "str" if isinstance(nominal, str)
            else "list")
    return DesignKey(name, path, kind, nominal)


def suspension_defaults() -> dict[str, Any]:
    """Parameters of :func:`meshes.suspension` with their defaults (SI units)."""
    import dataclasses

    from meshes.suspension import SuspensionParameters

    return {f.name: f.default for f in dataclasses.fields(SuspensionParameters)}


def base_tables(design: Design) -> dict[str, Any]:
    """The tables the user wrote in the base design file (no defaults filled in), so that a
    variant is validated exactly as if its values had been written into that file."""
    return tomllib.loads(design.text) if design.text else {}


def variant_tables(base: dict[str, Any], values: dict[DesignKey, Any]) -> dict[str, Any]:
    """A deep copy of ``base`` with each key of ``values`` set (tables created as needed)."""
    raw = copy.deepcopy(base)
    for key, v in values.items():
        t = raw
        for p in key.path[:-1]:
            t = t.setdefault(p, {})
        t[key.path[-1]] = _plain(v)
    return raw


def _plain(v: Any) -> Any:
    """numpy scalars -> Python numbers (TOML values)."""
    if hasattr(v, "item") and not isinstance(v, (list, str)):
        return v.item()
    return v


def variant_design(base_design: Design, base: dict[str, Any],
                   values: dict[DesignKey, Any]) -> Design:
    """The validated :class:`Design` of one variant (same file location as the base, so
    relative mesh paths resolve alike).

    Raises
    ------
    DesignError
        A value the schema refuses; the message names the key.
    """
    d = design_from_mapping(variant_tables(base, values), base_design.path)
    d.base_dir = base_design.base_dir
    return d
