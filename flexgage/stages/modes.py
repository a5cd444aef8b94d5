"""The modes stage: the structural model (:func:`fem.suspension_model`, or shell sections,
supports and head point of the design on a mesh file), :func:`fem.modal_analysis.modal_analysis`,
the surface strains of :meth:`~fem.modal_analysis.ModalAnalysis.to_modal_data` and the mode
types of :func:`fem.classify_modes`.

Inputs: the mode request (count or band), the damping (constant, per mode or Rayleigh), the
strain evaluation point and, on a mesh file, the sections with their materials, the supports,
the head point (and node set) and the pivot. The mesh arrives as the mesh stage's value.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import DesignError
from ..serialize import json_text
from .base import DesignView, Stage
from .mesh import MeshValue

if TYPE_CHECKING:  # fem is imported where it runs (a cached run needs none of it)
    import fem
    import fem.modal_analysis

__all__ = ["STAGE", "ModesValue", "build_model", "modal_data"]

_DOFS = ("ux", "uy", "uz", "rx", "ry", "rz")

READS = ("modes", "geometry.kind", "geometry.sections", "geometry.head_point",
         "geometry.head_node_set", "geometry.pivot", "materials", "supports")


@dataclass
class ModesValue:
    """Modal stage output: :class:`fem.ModalData`, nodal shapes (N, 6, n) of the flexible
    modes, the shell connectivity and node coordinates for pictures, and ``info`` (the
    content of ``modes.json``)."""

    modal: Any
    shapes: np.ndarray
    nodes: np.ndarray
    conn: np.ndarray
    info: dict
    dir: Path | None = None


#: Environment variable choosing the sparse factorizations of the modal solver
#: (:data:`fem.factor.ENV_VAR`; fem.factor is not imported to plan a run).
SPARSE_BACKEND_ENV = "FLEXGAGE_SPARSE_BACKEND"


def _inputs(v: DesignView) -> dict[str, Any]:
    # the backend changes the modes to round-off: its choice is an input, passed to the solver
    # explicitly (what "auto" picks depends on the installed packages, part of every key)
    out: dict[str, Any] = {"strain_at": v["modes.strain_at"],
                           "sparse_backend": os.environ.get(SPARSE_BACKEND_ENV) or "auto"}
    f_max = v["modes.f_max_hz"]
    out["request"] = {"f_max_hz": f_max} if f_max is not None else {"count": v["modes.count"]}
    rayleigh = v["modes.rayleigh"]
    out["damping"] = {"rayleigh": rayleigh} if rayleigh else {"zeta": v["modes.damping"]}
    if v["geometry.kind"] == "file":
        out["model"] = {
            "sections": {r: {"thickness": s["thickness"], "material": s["material"],
                             **v["materials", s["material"]]}
                         for r, s in v["geometry.sections"].items()},
            "supports": v["supports"],
            "head_point": v["geometry.head_point"],
            "head_node_set": v["geometry.head_node_set"],
            "pivot": v["geometry.pivot"],
        }
    return out


def build_model(model_inputs: Mapping[str, Any] | None, mv: MeshValue) -> fem.Model:
    """The :class:`fem.Model`: the suspension's, or the mesh file's (:func:`fem.file_model.model_from_mesh`:
    a deck's whole model) with the design's sections and supports where it gives them."""
    import fem
    from fem.file_model import model_from_mesh

    if mv.suspension is not None:
        return fem.suspension_model(mv.suspension)
    assert model_inputs is not None
    mesh = mv.mesh
    sections = {r: fem.ShellSection(s["thickness"], fem.Material(s["material"], s["E"], s["nu"],
                                                                 s["rho"]))
                for r, s in model_inputs["sections"].items()}
    supports = [fem.Support(nodes=np.asarray(mesh.node_sets[s["node_set"]], dtype=np.int64),
                            dofs=tuple(_DOFS.index(d) for d in s["dofs"]))
                for s in model_inputs["supports"]]
    # a deck keeps its own beams, masses, springs, rigid elements, frames and mass option
    model = model_from_mesh(mesh, sections or None, supports or None)
    hp = model_inputs["head_point"]
    if hp:
        ns = model_inputs["head_node_set"]
        cand = (np.asarray(mesh.node_sets[ns], dtype=np.int64) if ns
                else np.arange(mesh.n_nodes))
        model.head_point = np.asarray(hp, float)
        model.head_node = int(cand[np.argmin(np.linalg.norm(mesh.nodes[cand] - model.head_point,
                                                            axis=1))])
    if model_inputs["pivot"]:
        model.pivot = np.asarray(model_inputs["pivot"], float)
    return model


def modal_data(ma: fem.modal_analysis.ModalAnalysis, at: str = "centroid",
               source: str | None = None, units: str | None = None) -> fem.ModalData:
    """The flexible modes of ``ma`` as :class:`fem.ModalData`
    (:meth:`~fem.modal_analysis.ModalAnalysis.to_modal_data`, strains at ``at``), with the
    length unit a mesh file was read in (``meta["units_input"]``, when ``units`` is given).
    The one form of modal data of both front ends: ``flexgage modes FILE --modal`` and the
    modes stage of ``flexgage run`` on the same deck write the same ``modal.npz`` and sidecar
    (apart from the stand-alone file's ``written_by`` marker)."""
    data = ma.to_modal_data(source=source, at=at)
    if units is not None:
        data.meta["units_input"] = units
    return data


def _compute(inputs: Mapping[str, Any], upstream: Mapping[str, Any], prog) -> ModesValue:
    from fem import classify_modes
    from fem.conditioning import check_materials
    from fem.damping import Rayleigh
    from fem.modal_analysis import modal_analysis

    mv: MeshValue = upstream["mesh"]
    model = build_model(inputs.get("model"), mv)
    check_materials(model, si=True)  # a design run is SI: a mm-tonne-s deck read as m is named
    d = inputs["damping"]
    if "rayleigh" in d:
        damping: Any = Rayleigh(alpha=d["rayleigh"][0], beta=d["rayleigh"][1])
    else:
        damping = np.asarray(d["zeta"], float) if isinstance(d["zeta"], list) else float(d["zeta"])
    per_mode = isinstance(damping, np.ndarray)
    solve_damping = 0.0 if per_mode else damping
    req = inputs["request"]
    solver = {"damping": solve_damping, "backend": inputs["sparse_backend"]}
    with prog.ticker("assembling and solving the eigenproblem"):
        if "f_max_hz" in req:
            ma = modal_analysis(model, n=None, f_max=req["f_max_hz"], **solver)
        else:
            # ``n`` counts rigid-body modes too: ask again if the model has some
            ma = modal_analysis(model, n=req["count"], **solver)
            if ma.n_rigid:
                ma = modal_analysis(model, n=req["count"] + ma.n_rigid, **solver)
    if per_mode:
        if damping.size != ma.flexible.size:
            raise DesignError(f"modes.damping has {damping.size} values for "
                              f"{ma.flexible.size} computed modes; give one value or one per mode")
        ma.zeta[ma.flexible] = damping
    with prog.ticker("surface strains and modal data"):
        modal = modal_data(ma, at=inputs["strain_at"],
                           units=mv.info["units"] if mv.suspension is None else None)
        shapes = np.asarray(ma.nodal_shapes(ma.flexible))
    mesh = model.mesh
    conn, _, _ = mesh.shell_cells()
    ref = ("loadbeam",) if "loadbeam" in mesh.regions else tuple(sorted(mesh.regions))
    types = [{"type": t.kind, "label": t.label, "name": t.name, "local": bool(t.local),
              **{k: float(v) for k, v in t.measures.items()}}
             for t in classify_modes(mesh, shapes, reference=ref)]
    res = ma.modes
    sturm = res.sturm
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
                   "sparse_backend": res.backend,
                   "sturm_check": (json.loads(json_text(sturm.as_dict()))
                                   if sturm is not None else None)},
    }
    return ModesValue(modal, shapes, mesh.nodes, conn, info)


def _save(value: ModesValue, d: Path) -> None:
    from fem import save_modal

    save_modal(value.modal, d / "modal.npz")
    with open(d / "shapes.npz", "wb") as f:
        np.savez(f, shapes=value.shapes, nodes=value.nodes, conn=value.conn)
    (d / "modes.json").write_text(json_text(value.info))


def _load(d: Path) -> ModesValue:
    from fem import load_modal

    modal = load_modal(d / "modal.npz")
    with np.load(d / "shapes.npz", allow_pickle=False) as z:
        shapes, nodes, conn = z["shapes"], z["nodes"], z["conn"]
    return ModesValue(modal, shapes, nodes, conn, json.loads((d / "modes.json").read_text()), d)


def _publish(value: ModesValue, upstream: Mapping[str, Any], rf, options: Mapping[str, Any]) -> None:
    """``modal.npz``/``.json``, ``modes.json`` and ``modes.vtu`` (mode shapes as point data,
    top-surface strains as cell data, on the mesh of the mesh stage)."""
    import meshes

    for name in ("modal.npz", "modal.json", "modes.json"):
        rf.copy(value.dir / name, name)
    if options["vtu"]:
        pd = {f"mode{k + 1:02d}_u": value.shapes[:, :3, k] for k in range(value.shapes.shape[2])}
        cd = {f"mode{k + 1:02d}_strain_top": value.modal.strain_top[k]
              for k in range(value.modal.n_modes)}
        meshes.write_vtu(upstream["mesh"].mesh, rf.path("modes.vtu"), point_data=pd, cell_data=cd)


def _section(value: ModesValue) -> dict[str, Any]:
    """The mode table of the report: type, frequency, damping, the quasi-static head off-track
    motion per unit base angular acceleration |d_k b_k| / w_k^2 (nm s²/rad, independent of
    the mode normalization) and the shape measures."""
    info = value.info
    off, vcm = info.get("offtrack_m"), info.get("vcm_gain")
    rows = []
    for k, f in enumerate(info["frequencies_hz"]):
        m = info["mode_type_measures"][k]
        w2 = (2 * np.pi * f) ** 2
        part = None if off is None or vcm is None else abs(off[k] * vcm[k]) / w2 * 1e9
        rows.append([k + 1, info["mode_labels"][k], f, info["zeta"][k], part,
                     m.get("bending"), m.get("torsion"), m.get("sway")])
    return {"modes": {"rows": rows, "n_rigid": info.get("n_rigid", 0),
                      "n_dof": info.get("n_dof", "?")}}


STAGE = Stage(
    name="modes", needs=("mesh",), reads=READS, inputs=_inputs, compute=_compute, save=_save,
    load=_load, section=_section, code=("meshes", "fem", "flexgage.stages.mesh"),
    publish=_publish, module=__name__,
)
