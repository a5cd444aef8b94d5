"""The stages of the design run, wired to the libraries.

Every stage has ``compute_*`` (runs the library), a value type with ``save(folder)`` (the
cache entry) and ``load_*_entry(folder)`` (the value a later run sees). Only arrays
(``.npz``, no pickles), JSON and text are stored.

A library function the installation does not provide makes its stage *unavailable*: the run
reports that honestly (the report section says so) rather than inventing a result.
"""

from __future__ import annotations

import importlib
import inspect
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .design import Design, check_against_mesh
from .errors import DesignError
from .meshstore import load_mesh, mesh_summary, save_mesh
from .outputs import json_text

log = logging.getLogger("flexgage")

_DOFS = ("ux", "uy", "uz", "rx", "ry", "rz")


class StageUnavailable(Exception):
    """The library function a stage needs is not in this installation."""


@dataclass
class Unavailable:
    """Stands in for the value of an unavailable stage (the report says why)."""

    reason: str
    available: bool = False


def _lib(module: str, name: str, *alternatives: str):
    """``module.name`` (or the first of ``alternatives``, "pkg.mod:name", that exists)."""
    for spec in (f"{module}:{name}",) + alternatives:
        mod_name, attr = spec.split(":")
        try:
            mod = importlib.import_module(mod_name)
        except ImportError:
            continue
        fn = getattr(mod, attr, None)
        if fn is not None and not inspect.ismodule(fn):  # a submodule may shadow the name
            return fn
    raise StageUnavailable(f"{module}.{name} is not available in this installation")


# ----------------------------------------------------------------------------------------
# checks before any work
# ----------------------------------------------------------------------------------------
def precheck(design: Design) -> None:
    """Cheap input checks: the mesh file exists, suspension parameters are valid."""
    geo = design["geometry"]
    if geo["kind"] == "file":
        p = design.mesh_file
        if not p.is_file():
            raise DesignError(f"geometry.file = {geo['file']!r}: no such file ({p})")
    else:
        params = geo["suspension"]
        try:
            mod = importlib.import_module("meshes.suspension")
        except ImportError:
            raise DesignError("geometry.kind = \"suspension\": the suspension generator "
                              "(meshes.suspension) is not available in this installation") from None
        make = getattr(mod, "make_parameters", None)
        if make is not None:
            from meshes.errors import SuspensionParameterError

            try:
                make(**params)
            except SuspensionParameterError as exc:
                raise DesignError(f"geometry.suspension: {exc}") from None


def input_file_hash(design: Design) -> str:
    """SHA-256 of the mesh file's bytes ('' for the parametric suspension)."""
    p = design.mesh_file
    if p is None:
        return ""
    from fem.modal_data import file_sha256

    return file_sha256(p)


# ----------------------------------------------------------------------------------------
# mesh
# ----------------------------------------------------------------------------------------
@dataclass
class Geometry:
    """The mesh stage's fresh output: the mesh plus what the model needs."""

    mesh: Any
    suspension: Any = None

    def save(self, d: Path) -> None:
        save_mesh(self.mesh, d / "mesh.npz")
        (d / "mesh.json").write_text(json_text(mesh_summary(self.mesh)))
        deck = self.mesh.deck
        info = {
            "has_deck_sections": bool(deck and deck.shell_sections),
            "has_deck_supports": bool(deck and deck.boundaries),
        }
        if self.suspension is not None:
            s = self.suspension
            info["head_point"] = np.asarray(s.head_point).tolist()
            info["pivot"] = np.asarray(s.pivot).tolist()
            info["thickness"] = dict(sorted(s.thickness.items()))
            info["material"] = {"name": s.material.name, "E": s.material.E,
                                "nu": s.material.nu, "rho": s.material.rho}
            params = getattr(s, "parameters", None)
            if params is not None and hasattr(params, "to_dict"):
                info["parameters"] = params.to_dict()
        (d / "geometry.json").write_text(json_text(info))


@dataclass
class MeshValue:
    """The mesh stage as later stages see it (from the cache entry)."""

    mesh: Any
    summary: dict
    info: dict
    dir: Path


def build_geometry(design: Design) -> Geometry:
    """Run the suspension generator or read the mesh file.

    gmsh leaves SIGINT at its default action (kill, no cleanup); the previous handler is
    restored so that Ctrl-C later in the run still cleans up.
    """
    import signal
    import threading

    handler = signal.getsignal(signal.SIGINT)
    try:
        return _build_geometry(design)
    finally:
        main = threading.current_thread() is threading.main_thread()
        if main and handler is not None and signal.getsignal(signal.SIGINT) != handler:
            signal.signal(signal.SIGINT, handler)


def _build_geometry(design: Design) -> Geometry:
    geo = design["geometry"]
    if geo["kind"] == "suspension":
        if not geo["suspension"] and hasattr(importlib.import_module("meshes"), "default_suspension"):
            s = _lib("meshes", "default_suspension")()  # the bundled mesh (no gmsh run)
        else:
            s = _lib("meshes.suspension", "suspension")(**geo["suspension"])
        return Geometry(mesh=s.mesh, suspension=s)
    read = _lib("meshes", "read")
    mesh = read(str(design.mesh_file), units=geo["units"])
    return Geometry(mesh=mesh)


def load_mesh_entry(d: Path) -> MeshValue:
    return MeshValue(load_mesh(d / "mesh.npz"), json.loads((d / "mesh.json").read_text()),
                     json.loads((d / "geometry.json").read_text()), d)


def check_design_against_mesh(design: Design, mv: MeshValue) -> None:
    shell_regions = [r for r, s in mv.summary["regions"].items() if s["area_mm2"] > 0]
    check_against_mesh(design, list(mv.mesh.regions), list(mv.mesh.node_sets),
                       mv.info["has_deck_sections"], mv.info["has_deck_supports"])
    for r in design["placement"]["regions"]:
        if r not in shell_regions:
            raise DesignError(f"placement.regions: region {r!r} has no shell elements; shell "
                              f"regions are {', '.join(sorted(shell_regions))}")


# ----------------------------------------------------------------------------------------
# the structural model (file geometry)
# ----------------------------------------------------------------------------------------
def build_model(design: Design, g: Geometry):
    """The :class:`fem.Model` of the design."""
    import fem

    if g.suspension is not None:
        return _lib("fem", "suspension_model")(g.suspension)
    mesh = g.mesh
    geo = design["geometry"]
    sections: dict[str, Any] = {}
    mats = {n: fem.Material(n, m["E"], m["nu"], m["rho"]) for n, m in design["materials"].items()}
    for region, sec in geo["sections"].items():
        sections[region] = fem.ShellSection(sec["thickness"], mats[sec["material"]])
    supports = [
        fem.Support(nodes=np.asarray(mesh.node_sets[s["node_set"]], dtype=np.int64),
                    dofs=tuple(_DOFS.index(d) for d in s["dofs"]))
        for s in design["supports"]
    ]
    # a deck keeps its own beams, masses, springs, rigid elements, frames and mass option
    model = _lib("fem.file_model", "model_from_mesh")(mesh, sections or None, supports or None)
    if geo["head_point"]:
        hp = np.asarray(geo["head_point"], float)
        if geo["head_node_set"]:
            cand = np.asarray(mesh.node_sets[geo["head_node_set"]], dtype=np.int64)
        else:
            cand = np.arange(mesh.n_nodes)
        model.head_point = hp
        model.head_node = int(cand[np.argmin(np.linalg.norm(mesh.nodes[cand] - hp, axis=1))])
    if geo["pivot"]:
        model.pivot = np.asarray(geo["pivot"], float)
    return model


# ----------------------------------------------------------------------------------------
# modes
# ----------------------------------------------------------------------------------------
@dataclass
class ModesValue:
    """Modal stage output: ModalData, nodal shapes (N, 6, n) and a summary."""

    modal: Any
    shapes: np.ndarray
    nodes: np.ndarray
    conn: np.ndarray
    info: dict
    dir: Path | None = None

    def save(self, d: Path) -> None:
        from fem import save_modal

        save_modal(self.modal, d / "modal.npz")
        with open(d / "shapes.npz", "wb") as f:
            np.savez(f, shapes=self.shapes, nodes=self.nodes, conn=self.conn)
        (d / "modes.json").write_text(json_text(self.info))


def _damping_arg(design: Design) -> Any:
    """The ``damping`` argument of :func:`fem.modal_analysis` (constant, per mode, Rayleigh)."""
    m = design["modes"]
    if m["rayleigh"]:
        Rayleigh = _lib("fem", "Rayleigh", "fem.damping:Rayleigh")
        return Rayleigh(alpha=m["rayleigh"][0], beta=m["rayleigh"][1])
    d = m["damping"]
    return np.asarray(d, float) if isinstance(d, list) else float(d)


def compute_modes(design: Design, g: Geometry, prog) -> ModesValue:
    analysis_fn = _lib("fem", "modal_analysis", "fem.modal_analysis:modal_analysis")
    classify = _lib("fem", "classify_modes", "fem.mode_type:classify_modes")
    model = build_model(design, g)
    m = design["modes"]
    damping = _damping_arg(design)
    per_mode = isinstance(damping, np.ndarray)
    with prog.ticker("assembling and solving the eigenproblem"):
        if m["f_max_hz"] is not None:
            ma = analysis_fn(model, n=None, f_max=m["f_max_hz"], damping=0.0 if per_mode else damping)
        else:
            # ``n`` counts rigid-body modes too: ask again if the model has some
            n = m["count"]
            ma = analysis_fn(model, n=n, damping=0.0 if per_mode else damping)
            if ma.n_rigid:
                ma = analysis_fn(model, n=n + ma.n_rigid, damping=0.0 if per_mode else damping)
    if per_mode:
        if damping.size != ma.flexible.size:
            raise DesignError(f"modes.damping has {damping.size} values for "
                              f"{ma.flexible.size} computed modes; give one value or one per mode")
        ma.zeta[ma.flexible] = damping
    with prog.ticker("surface strains and modal data"):
        modal = ma.to_modal_data(at=m["strain_at"])
        shapes = np.asarray(ma.nodal_shapes(ma.flexible))
    mesh = model.mesh
    conn, kind, ids = mesh.shell_cells()
    ref = ("loadbeam",) if "loadbeam" in mesh.regions else tuple(sorted(mesh.regions))
    types = [{"type": t.kind, "label": t.label, "name": t.name, "local": bool(t.local),
              **{k: float(v) for k, v in t.measures.items()}}
             for t in classify(mesh, shapes, reference=ref)]
    res = ma.modes
    sturm = getattr(res, "sturm", None)
    info = {
        "frequencies_hz": modal.frequencies_hz.tolist(),
        "zeta": modal.zeta.tolist(),
        "mode_types": [t["type"] for t in types],
        "mode_labels": [f"{t['label']} ({t['name']})" for t in types],
        "mode_type_measures": types,
        "n_rigid": int(ma.n_rigid),
        "offtrack_m": None if modal.offtrack is None else modal.offtrack.tolist(),
        "vcm_gain": None if modal.vcm_gain is None else modal.vcm_gain.tolist(),
        "n_elements": int(modal.n_elements),
        "n_dof": int(ma.system.n_free),
        "solver": {"method": res.method, "residual": float(res.residual),
                   "sturm_check": _jsonable(sturm.as_dict()) if sturm is not None else None},
    }
    return ModesValue(modal, shapes, mesh.nodes, conn, info)


def _jsonable(obj: Any) -> Any:
    try:
        return json.loads(json_text(obj))
    except (TypeError, ValueError):
        return str(obj)


def load_modes_entry(d: Path) -> ModesValue:
    from fem import load_modal

    modal = load_modal(d / "modal.npz")
    with np.load(d / "shapes.npz", allow_pickle=False) as z:
        shapes, nodes, conn = z["shapes"], z["nodes"], z["conn"]
    return ModesValue(modal, shapes, nodes, conn, json.loads((d / "modes.json").read_text()), d)


# ----------------------------------------------------------------------------------------
# placement and synthesis: see stages_placement / stages_synthesis
# ----------------------------------------------------------------------------------------
def compute_placement(design: Design, modes: ModesValue, prog, mesh_value=None):
    from .stage_placement import compute_placement as fn

    return fn(design, modes, prog, mesh_value)


def load_placement_entry(d: Path):
    from .stage_placement import load_entry

    return load_entry(d)


def compute_synthesis(design: Design, modes: ModesValue, placement, prog):
    from .stage_synthesis import compute_synthesis as fn

    return fn(design, modes, placement, prog)


def load_synthesis_entry(d: Path):
    from .stage_synthesis import load_entry

    return load_entry(d)


# ----------------------------------------------------------------------------------------
# figures (the report's pictures; cached like a stage)
# ----------------------------------------------------------------------------------------
@dataclass
class FiguresValue:
    """PNG files by name (``figures/NAME.png``) plus captions."""

    png: dict[str, bytes] = field(default_factory=dict)
    captions: dict[str, str] = field(default_factory=dict)
    dir: Path | None = None

    def save(self, d: Path) -> None:
        (d / "figs").mkdir()
        for name, data in self.png.items():
            (d / "figs" / f"{name}.png").write_bytes(data)
        (d / "captions.json").write_text(json_text(self.captions))


def load_figures_entry(d: Path) -> FiguresValue:
    caps = json.loads((d / "captions.json").read_text())
    png = {p.stem: p.read_bytes() for p in sorted((d / "figs").glob("*.png"))}
    return FiguresValue(png, caps, d)


def compute_figures(design: Design, ctx: dict, prog) -> FiguresValue:
    from . import figures as F
    from .outputs import png_bytes

    out = FiguresValue()
    dpi = design["output"]["dpi"]

    def add(name: str, fig, caption: str) -> None:
        out.png[name] = fig if isinstance(fig, bytes) else png_bytes(fig, dpi=dpi)
        out.captions[name] = caption

    mv: MeshValue = ctx["mesh"]
    conn, kind, ids = mv.mesh.shell_cells()
    regions = _shell_regions(mv.mesh, len(conn))
    add("mesh", F.mesh_figure(mv.mesh.nodes, conn, regions, "Shell mesh by region (plan view)"),
        "The shell mesh in plan view, coloured by region.")
    modes: ModesValue | None = avail(ctx, "modes")
    if modes is not None:
        n_pic = min(design["output"]["mode_pictures"], modes.modal.n_modes)
        for k in range(n_pic):
            prog.update(k, n_pic, "mode pictures")
            f = modes.info["frequencies_hz"][k]
            label = modes.info["mode_labels"][k]
            add(f"mode{k + 1:02d}",
                F.mode_shape_figure(modes.nodes, modes.conn, modes.shapes[:, :, k],
                                    f"mode {k + 1}: {f:.0f} Hz, {label}"),
                f"Mode {k + 1} ({f:.1f} Hz, {label}), deformation exaggerated, colour = |u|.")
        prog.update(n_pic, n_pic, "mode pictures")
    pv = avail(ctx, "placement")
    if pv is not None:
        from .stage_placement import placement_figures

        for name, fig, cap in placement_figures(design, mv, modes, pv):
            add(name, fig, cap)
    sv = avail(ctx, "synthesis")
    if sv is not None:
        from .stage_synthesis import synthesis_figures

        for name, fig, cap in synthesis_figures(design, modes, sv):
            add(name, fig, cap)
    return out


def avail(ctx: dict, name: str):
    """The value of stage ``name`` if it ran (or came from the cache), else None."""
    v = ctx.get(name)
    return v if v is not None and getattr(v, "available", True) else None


def _shell_regions(mesh, n: int) -> np.ndarray:
    reg = np.full(n, "", dtype=object)
    for name in sorted(mesh.regions):
        try:
            idx = mesh.shell_region_index(name)
        except Exception:  # noqa: BLE001
            continue
        reg[idx] = name
    return reg.astype(str)


# ----------------------------------------------------------------------------------------
# summary and results folder
# ----------------------------------------------------------------------------------------
def summary(design: Design, ctx: dict) -> dict:
    s: dict[str, Any] = {"design": design.name}
    mv = ctx.get("mesh")
    if mv is not None:
        s["mesh"] = {"nodes": mv.summary["nodes"], "shell_elements": mv.summary["shell_elements"]}
    modes = avail(ctx, "modes")
    if modes is not None:
        s["modes"] = [
            {"mode": k + 1, "frequency_hz": f, "label": lab}
            for k, (f, lab) in enumerate(zip(modes.info["frequencies_hz"], modes.info["mode_labels"]))
        ]
    pv = avail(ctx, "placement")
    if pv is not None:
        s["best_gage"] = pv.best[0]
    sv = avail(ctx, "synthesis")
    if sv is not None:
        s["pes"] = {"sigma_nm": sv.figures["pes_sigma_nm"], "method": sv.method}
    return s


def resolved_design_toml(design: Design) -> str:
    """The design with every default filled in and the mesh file as an absolute path, so
    ``flexgage run RESULTS/design.toml --out OTHER`` repeats the run from anywhere."""
    import copy

    from .design import to_toml

    data = copy.deepcopy(design.data)
    if data["geometry"]["kind"] == "file":
        data["geometry"]["file"] = str(design.mesh_file.resolve())
    return "# The exact inputs of this run (defaults filled in).\n" + to_toml(data)


def _stable_status(status: str) -> str:
    """'ran' and 'cached' are the same result: record it as 'done' (byte-identical reruns)."""
    return "done" if status in ("ran", "cached") else status


def write_results(design: Design, ctx: dict, records, rf) -> None:
    """Copy the stage outputs into the results folder being built."""
    rf.write_text("design.toml", resolved_design_toml(design))
    rf.write_json("run.json", {
        "design": design.name,
        "stages": [{"name": r.name, "status": _stable_status(r.status), "key": r.key,
                    "note": r.note} for r in records],
    })
    mv: MeshValue = ctx["mesh"]
    rf.copy(mv.dir / "mesh.json", "mesh.json")
    vtu = design["output"]["vtu"]
    modes: ModesValue | None = avail(ctx, "modes")
    if modes is not None:
        rf.copy(modes.dir / "modal.npz", "modal.npz")
        rf.copy(modes.dir / "modal.json", "modal.json")
        rf.copy(modes.dir / "modes.json", "modes.json")
    if vtu:
        _write_vtu(rf, mv, modes)
    pv = avail(ctx, "placement")
    if pv is not None:
        pv.write_results(rf, design, mv, vtu)
    sv = avail(ctx, "synthesis")
    if sv is not None:
        sv.write_results(rf, design)
    figs: FiguresValue | None = ctx.get("figures")
    if figs is not None:
        for name, data in figs.png.items():
            rf.write_bytes(f"figures/{name}.png", data)


def _write_vtu(rf, mv: MeshValue, modes: ModesValue | None) -> None:
    """``mesh.vtu`` (regions, node sets) and ``modes.vtu`` (mode shapes as point data, top
    surface strains as cell data) through :func:`meshes.write_vtu`."""
    write_vtu = _lib("meshes", "write_vtu")
    write_vtu(mv.mesh, rf.path("mesh.vtu"))
    if modes is not None:
        pd = {f"mode{k + 1:02d}_u": modes.shapes[:, :3, k] for k in range(modes.shapes.shape[2])}
        cd = {f"mode{k + 1:02d}_strain_top": modes.modal.strain_top[k]
              for k in range(modes.modal.n_modes)}
        write_vtu(mv.mesh, rf.path("modes.vtu"), point_data=pd, cell_data=cd)
