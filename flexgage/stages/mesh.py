"""The mesh stage: the parametric suspension (:func:`meshes.suspension`, or the bundled
:func:`meshes.default_suspension` when no parameter is given) or a mesh file
(:func:`meshes.read`).

Inputs: the suspension parameters, or the mesh file's absolute path, its length unit and the
SHA-256 of its bytes and of every file it includes (Abaqus ``*INCLUDE``). The cache entry of
a generated suspension holds the mesh (``mesh.npz``, no pickles) and its parameters, from
which :func:`meshes.suspension_from_mesh` restores the discrete data of the model; the entry
of a mesh file holds a copy of the file(s), read again on load, so that the deck cards
(sections, materials, boundaries) reach the modes stage exactly as hashed.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import meshes
from meshes import Mesh, Suspension, SuspensionParameterError, SuspensionParameters
from meshes.suspension import make_parameters

from ..errors import DesignError
from ..meshstore import load_mesh, mesh_summary, save_mesh
from ..serialize import json_text
from .base import DesignView, Stage

__all__ = ["STAGE", "MeshValue", "input_files", "shell_region_names"]

READS = ("geometry.kind", "geometry.suspension", "geometry.file", "geometry.units")

_INCLUDE = re.compile(r"^\s*\*\s*INCLUDE\s*,(.*)$", re.IGNORECASE)


@dataclass
class MeshValue:
    """The mesh stage's value: the mesh, its summary (:func:`flexgage.meshstore.mesh_summary`),
    what the model needs beyond the mesh (``info``) and, for the parametric geometry, the
    :class:`meshes.Suspension`."""

    mesh: Mesh
    summary: dict
    info: dict
    suspension: Suspension | None = None
    dir: Path | None = None
    files: dict[str, Path] = field(default_factory=dict)  # only while freshly computed


def input_files(path: Path) -> list[Path]:
    """``path`` and every file it includes: for a Nastran deck the files its reader reads
    (:func:`meshes.nastran.deckfile.read_deck_text`, every ``INCLUDE``); for an Abaqus/CalculiX
    deck every ``*INCLUDE, INPUT=`` target, recursively and resolved as :mod:`meshes.abaqus`
    does (relative to the including file) — over-approximating (a misspelt include still
    counts), never under-: a changed include must change the key.
    """
    from meshes.nastran.deckfile import read_deck_text
    from meshes.read import deck_format

    fmt = deck_format(path)
    if fmt == "nastran":
        return list(dict.fromkeys(Path(f) for f in read_deck_text(path).files))
    if fmt == "abaqus":
        return _abaqus_includes(path, 0)
    return [path]


def _abaqus_includes(path: Path, depth: int) -> list[Path]:
    out = [path]
    if depth > 10 or not path.is_file():
        return out
    for line in path.read_text(errors="replace").splitlines():
        m = _INCLUDE.match(line)
        if m:
            for p in m.group(1).split(","):
                k, _, v = p.partition("=")
                if k.strip().upper() == "INPUT" and v.strip():
                    out += _abaqus_includes((path.parent / v.strip().strip('"')).resolve(),
                                            depth + 1)
    return list(dict.fromkeys(out))


def _inputs(v: DesignView) -> dict[str, Any]:
    kind = v["geometry.kind"]
    if kind == "suspension":
        params = v["geometry.suspension"]
        try:
            make_parameters(**params)
        except SuspensionParameterError as exc:
            raise DesignError(f"geometry.suspension: {exc}") from None
        return {"kind": kind, "parameters": params}
    from fem.modal_data import file_sha256

    path = v.path("geometry.file").absolute()
    if not path.is_file():
        raise DesignError(f"geometry.file = {v['geometry.file']!r}: no such file ({path})")
    files = input_files(path)
    missing = [p for p in files if not p.is_file()]
    if missing:
        raise DesignError(f"{path}: included file {missing[0]} does not exist")
    return {"kind": kind, "file": str(path), "units": v["geometry.units"],
            "sha256": {str(p): file_sha256(p) for p in files}}


def _build(inputs: Mapping[str, Any]) -> MeshValue:
    if inputs["kind"] == "suspension":
        params = inputs["parameters"]
        s = meshes.default_suspension() if not params else meshes.suspension(**params)
        info = {"kind": "suspension", "parameters": s.parameters.to_dict()}
        return MeshValue(s.mesh, mesh_summary(s.mesh), info, suspension=s)
    path = Path(inputs["file"])
    mesh = meshes.read(str(path), units=inputs["units"])
    root = Path(os.path.commonpath([Path(p).parent for p in inputs["sha256"]]))
    files = {Path(p).relative_to(root).as_posix(): Path(p) for p in inputs["sha256"]}
    info = {"kind": "file", "source": mesh.source, "units": inputs["units"],
            "main": path.relative_to(root).as_posix()}
    return MeshValue(mesh, mesh_summary(mesh), info, files=files)


def _compute(inputs: Mapping[str, Any], upstream: Mapping[str, Any], prog) -> MeshValue:
    """Build or read the mesh. gmsh leaves SIGINT at its default action (kill, no cleanup);
    the previous handler is restored so that Ctrl-C later in the run still cleans up."""
    handler = signal.getsignal(signal.SIGINT)
    what = ("building the geometry" if inputs["kind"] == "suspension"
            else f"reading {Path(inputs['file']).name}")
    try:
        with prog.ticker(what):
            value = _build(inputs)
    finally:
        main = threading.current_thread() is threading.main_thread()
        if main and handler is not None and signal.getsignal(signal.SIGINT) != handler:
            signal.signal(signal.SIGINT, handler)
    deck = value.mesh.deck
    value.info["has_deck_sections"] = bool(deck and deck.shell_sections)
    value.info["has_deck_supports"] = bool(deck and deck.boundaries)
    value.info["inputs"] = dict(inputs)
    s = value.suspension
    if s is not None:
        value.info["head_point"] = np.asarray(s.head_point).tolist()
        value.info["pivot"] = np.asarray(s.pivot).tolist()
        value.info["thickness"] = dict(sorted(s.thickness.items()))
        value.info["material"] = {"name": s.material.name, "E": s.material.E,
                                  "nu": s.material.nu, "rho": s.material.rho}
    return value


def _save(value: MeshValue, d: Path) -> None:
    if value.suspension is not None:
        save_mesh(value.mesh, d / "mesh.npz")
    for rel, src in value.files.items():
        dst = d / "input" / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
    (d / "mesh.json").write_text(json_text(value.summary))
    (d / "geometry.json").write_text(json_text(value.info))


def _load(d: Path) -> MeshValue:
    info = json.loads((d / "geometry.json").read_text())
    summary = json.loads((d / "mesh.json").read_text())
    if info["kind"] == "suspension":
        mesh = load_mesh(d / "mesh.npz")
        s = meshes.suspension_from_mesh(mesh, SuspensionParameters(**info["parameters"]))
        return MeshValue(s.mesh, summary, info, suspension=s, dir=d)
    mesh = meshes.read(str(d / "input" / info["main"]), units=info["units"])
    mesh.source = info["source"]
    return MeshValue(mesh, summary, info, dir=d)


def shell_region_names(value: MeshValue) -> list[str]:
    """Regions with shell elements (candidate regions of the placement)."""
    return [r for r, s in value.summary["regions"].items() if s["area_mm2"] > 0]


#: Design keys the mesh stage's check compares with the mesh's names (they enter no key: the
#: check cannot change a value, it refuses a design before the modal stage).
CHECK_READS = ("geometry.kind", "geometry.sections", "geometry.head_node_set", "placement.regions",
               "supports")


def _check_names(v: DesignView, regions: list[str], node_sets: list[str],
                 has_deck_sections: bool = False, has_deck_supports: bool = False) -> None:
    """Region and node-set references of the design against the mesh's names.

    Raised before the (expensive) modal stage; the message lists the available names.
    """
    sections, supports = v["geometry.sections"], v["supports"]
    head_node_set = v["geometry.head_node_set"]
    rs = sorted(regions)
    for r in sections:
        if r not in regions:
            raise DesignError(f"geometry.sections.{r}: the mesh has no region {r!r}; regions are "
                              + (", ".join(rs) or "none"))
    for r in v["placement.regions"]:
        if r not in regions:
            raise DesignError(f"placement.regions: the mesh has no region {r!r}; regions are "
                              + (", ".join(rs) or "none"))
    ns = sorted(node_sets)
    for i, s in enumerate(supports):
        if s["node_set"] not in node_sets:
            raise DesignError(f"supports[{i}].node_set: the mesh has no node set "
                              f"{s['node_set']!r}; node sets are " + (", ".join(ns) or "none"))
    if head_node_set and head_node_set not in node_sets:
        raise DesignError(f"geometry.head_node_set: the mesh has no node set "
                          f"{head_node_set!r}; node sets are " + (", ".join(ns) or "none"))
    if v["geometry.kind"] == "file":
        if not sections and not has_deck_sections:
            raise DesignError("geometry.sections: the mesh file defines no shell sections; map "
                              "every shell region to a section, e.g. [geometry.sections."
                              f"{rs[0] if rs else 'REGION'}] material = \"steel\" thickness = 5e-5")
        if not supports and not has_deck_supports:
            raise DesignError("supports: the mesh file defines no boundary conditions; add "
                              "[[supports]] node_set = \"...\" (node sets are "
                              + (", ".join(ns) or "none") + ")")


# ----------------------------------------------------------------------------------------
# hashing
# ----------------------------------------------------------------------------------------


def _check(v: DesignView, value: MeshValue) -> None:
    """Region and node-set names of the design (:data:`CHECK_READS`) against the mesh
    (before the modal stage)."""
    _check_names(v, list(value.mesh.regions), list(value.mesh.node_sets),
                 value.info["has_deck_sections"], value.info["has_deck_supports"])
    shells = shell_region_names(value)
    for r in v["placement.regions"]:
        if r not in shells:
            raise DesignError(f"placement.regions: region {r!r} has no shell elements; shell "
                              f"regions are {', '.join(sorted(shells))}")


def _publish(value: MeshValue, upstream: Mapping[str, Any], rf, options: Mapping[str, Any]) -> None:
    rf.copy(value.dir / "mesh.json", "mesh.json")
    if options["vtu"]:
        meshes.write_vtu(value.mesh, rf.path("mesh.vtu"))


def _section(value: MeshValue) -> dict[str, Any]:
    return {"summary": value.summary, "info": value.info}


STAGE = Stage(
    name="mesh", needs=(), reads=READS, inputs=_inputs, compute=_compute, save=_save,
    load=_load, section=_section, code=("meshes", "flexgage.meshstore", "flexgage.design"),
    check=_check, check_reads=CHECK_READS, publish=_publish, module=__name__,
)
