"""The placement stage, wired to :func:`placement.run.run_placement`.

Inputs: the resolved :class:`placement.config.PlacementConfig` of the design's
``[placement]`` table (validated by the library's own :func:`~placement.config.parse_config`;
``dt`` = 1 / ``synthesis.sample_rate_hz`` for ``time = "discrete"``) and the open-loop
off-track target. The library evaluates every criterion on every candidate (elements ×
surfaces × angles), ranks them, selects gages greedily and computes the sensor requirement
with the gage-resolution tables (Oldham eqs. 39-44). Its writers produce ``placement.csv`` /
``placement.json`` (with the full candidate table ``placement.parquet``,
:func:`placement.report.write_all`), so the design run and ``flexgage place`` give the same
files; the VTU carries the per-element fields on the real shell mesh (:func:`meshes.write_vtu`).
The stage draws no figure: it keeps the few per-element arrays they show
(:func:`placement.report.figure_data`, ``figure_data.npz``), and the report stage draws them
with ``flexgage place``'s function (:func:`placement.report.figure_pngs`), once per run and
not at all in a run or study that stops before the report.

``placement.open_loop_offtrack_nm`` > 0 scales the disturbance intensity ``w`` so that the
off-track variance of the flexible modes without any gage (``J_open``, linear in ``w``)
equals the given σ², which puts the criteria on a physically calibrated scale.
"""

from __future__ import annotations

import dataclasses
import io
import json
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from placement.config import OPTIONS as PLACEMENT_OPTIONS
from placement.config import PlacementConfig, parse_config

from ..schema import SET_BY_THE_RUN
from ..errors import DesignError
from ..serialize import json_text
from .base import DesignView, Stage

__all__ = ["STAGE", "PlacementValue", "config_mapping"]

READS = ("placement", "synthesis.sample_rate_hz")

#: Files of a placement cache entry that are copied into the results folder.
FILES = ("placement.parquet", "placement.csv", "placement.json", "placement.vtu")
#: The arrays the figures are drawn from (:func:`placement.report.figure_data`), in the entry.
FIGURE_DATA = "figure_data.npz"
#: Figures of the library's writer, embedded in the report.
FIGURES = {
    "placement_map": "Placement map: best-over-angle value of the ranking criterion per candidate "
                     "element (log scale) on each surface; ★ best candidate, ☆ the next nine.",
    "placement_theta": "Cost versus gage angle θ at the best element: exact (Riccati, eq. 22) and "
                       "Oldham's approximation (eq. 30) — the analogue of Oldham et al. Fig. 7.",
    "sensor_requirement": "Gage strain per nanometre of head off-track motion in each mode at the "
                          "best gage, with the resolution of two gage materials (Tables 3-4).",
}


def config_mapping(v: DesignView) -> dict[str, Any]:
    """The ``placement.toml`` mapping of the design (input of ``parse_config``): the library
    keys of ``[placement]`` that are set (an empty list means "not given"), ``dt`` from
    ``time`` and ``synthesis.sample_rate_hz``, no VTU (the stage writes it on the mesh) and
    no figures (the report stage draws them from :func:`placement.report.figure_data`)."""
    raw: dict[str, Any] = {"figures": False, "vtu": False}
    explicit_angles = v["placement.theta_deg"]
    for key in PLACEMENT_OPTIONS:
        if key in SET_BY_THE_RUN or (key == "theta_step_deg" and explicit_angles):
            continue
        value = v[f"placement.{key}"]
        if value != []:
            raw[key] = value
    if v["placement.time"] == "discrete":
        raw["dt"] = 1.0 / v["synthesis.sample_rate_hz"]
    return raw


def _inputs(v: DesignView) -> dict[str, Any]:
    cfg = parse_config(config_mapping(v), source="design [placement]")
    return {"config": cfg.to_dict(), "open_loop_offtrack_nm": v["placement.open_loop_offtrack_nm"]}


def _enabled(v: DesignView) -> bool:
    return bool(v["placement.enabled"])


@dataclass
class PlacementValue:
    """The placement stage as later stages see it: the library's summary and parameters,
    the files it wrote, and the chosen gage(s)."""

    summary: dict
    parameters: dict
    design_params: dict
    dir: Path | None = None
    files: dict[str, bytes] = field(default_factory=dict)  # only while freshly computed

    @property
    def best(self) -> list[dict]:
        b = dict(self.summary["best"][0])
        b["criterion"] = self.summary["rank_by"]
        b["cost"] = b[b["criterion"]]
        return [b] + self.summary["best"][1:]

    @property
    def chosen(self) -> list[dict]:
        """The gages fed to the controller: the greedy set, or the best candidate."""
        return self.summary.get("greedy") or [self.summary["best"][0]]

    def save(self, d: Path) -> None:
        for name, data in self.files.items():
            (d / name).write_bytes(data)
        (d / "stage.json").write_text(json_text({"summary": self.summary,
                                                 "parameters": self.parameters,
                                                 "design_params": self.design_params}))


def _w_for_target(modal, cfg: PlacementConfig, target_nm: float) -> float:
    """``w`` scaled so that sqrt(J_open) = ``target_nm`` (unchanged for a target of 0)."""
    if target_nm <= 0:
        return cfg.w
    from placement.lqg import Eigenbasis
    from placement.run import _plant

    j0 = float(Eigenbasis.of(_plant(modal, cfg)).J0)
    return cfg.w * (target_nm * 1e-9) ** 2 / j0


#: Below this ratio of the head's off-track motion to the largest nodal translation (over all
#: flexible modes) the off-track output is round-off: scaling w to a target off-track would
#: blow round-off up to nanometres (e.g. a flat plate whose modes are all out of plane).
OFFTRACK_ROUNDOFF = 1e-9


def _check_offtrack_observable(modal, shapes: np.ndarray) -> None:
    """Refuse to scale ``w`` to ``placement.open_loop_offtrack_nm`` when no flexible mode moves
    the head off track (``shapes``: (N, 6, n) nodal mode shapes of the flexible modes)."""
    if modal.offtrack is None or shapes.size == 0:
        return
    translation = float(np.max(np.abs(shapes[:, :3, :])))
    ratio = float(np.max(np.abs(modal.offtrack))) / translation if translation > 0 else 0.0
    if ratio < OFFTRACK_ROUNDOFF:
        raise DesignError(
            f"placement.open_loop_offtrack_nm: no flexible mode moves the head off track "
            f"(largest |offtrack| is {ratio:.1e} of the largest modal translation), so w cannot "
            f"be scaled to an off-track target; check geometry.head_point or set "
            f"placement.open_loop_offtrack_nm = 0 to use w as given")


def _compute(inputs: Mapping[str, Any], upstream: Mapping[str, Any], prog) -> PlacementValue:
    import meshes
    from placement import report as prep
    from placement.run import run_placement

    modes, mesh_value = upstream["modes"], upstream["mesh"]
    modal = modes.modal
    target = inputs["open_loop_offtrack_nm"]
    cfg = PlacementConfig(**inputs["config"])
    if target > 0:
        _check_offtrack_observable(modal, modes.shapes)
    cfg = dataclasses.replace(cfg, w=_w_for_target(modal, cfg, target))
    res = run_placement(modal, cfg, progress=lambda d, t: prog.update(d, t, "candidate elements"))
    with prog.ticker("writing the placement table"), tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        written = prep.write_all(res, modal, t)  # what ``flexgage place`` writes, but figures
        fields = prep.cell_fields(res, modal.n_elements)  # ... and the fields on the mesh
        written.append(meshes.write_vtu(mesh_value.mesh, t / "placement.vtu", cell_data=fields))
        files = {f.name: f.read_bytes() for f in written}
        buf = io.BytesIO()
        np.savez(buf, **prep.figure_data(res, modal))  # what the figures draw (report stage)
        files[FIGURE_DATA] = buf.getvalue()
    dp = {"open_loop_offtrack_nm": target, "w_design": inputs["config"]["w"],
          "mode_labels": modes.info["mode_labels"],
          "approx_is_mirror": _mirror_pair(modal, res.summary.get("exact_vs_approx"))}
    return PlacementValue(json.loads(json_text(res.summary)),
                          json.loads(json_text(prep.parameters(res))), dp, files=files)


def _mirror_pair(modal, ev) -> bool:
    """Whether the exact and approximate optima are mirror images across y = 0 (the two legs
    of a symmetric hinge are equally good places)."""
    if not ev or ev["same_element"]:
        return False
    a, b = ev["exact_best"]["element_index"], ev["approx_best"]["element_index"]
    ca, cb = modal.element_centroid[a], modal.element_centroid[b]
    tol = 0.25 * float(np.sqrt(modal.element_area[a]))
    return bool(abs(ca[0] - cb[0]) < tol and abs(ca[1] + cb[1]) < tol and abs(ca[2] - cb[2]) < tol)


def _load(d: Path) -> PlacementValue:
    st = json.loads((d / "stage.json").read_text())
    return PlacementValue(st["summary"], st["parameters"], st["design_params"], d)


def _publish(value: PlacementValue, upstream: Mapping[str, Any], rf, options: Mapping[str, Any]) -> None:
    for name in FILES:
        p = value.dir / name
        if p.is_file() and (options["vtu"] or not name.endswith(".vtu")):
            rf.copy(p, name)


def _section(value: PlacementValue) -> dict[str, Any]:
    """The placement and sensor-requirement sections of the report."""
    s, p, dp = value.summary, value.parameters, value.design_params
    crit = list(p["criteria"])
    placement: dict[str, Any] = {
        "n_candidates": p["n_candidates"], "n_elements": p["n_elements"],
        "regions": p["regions"], "surfaces": p["surfaces"], "theta": p["theta_deg"],
        "w": p["w"], "target_nm": dp["open_loop_offtrack_nm"], "v": p["v"],
        "k_sense": p["k_sense"], "rank_by": s["rank_by"], "criteria": crit,
        "b": (None if p["disturbance_style"] != "oldham" or p.get("b") is None
              else np.ravel(p["b"]).tolist()),
        "disturbances": p.get("disturbances") or [],
        "J_open": s["J_open"], "sigma_open_nm": 1e9 * s["J_open"] ** 0.5,
        "best": [[b["rank"], b["element"], b["region"], b["surface"], b["theta_deg"]]
                 + [b.get(c) for c in crit] + [b.get("validity")] for b in s["best"]],
        "greedy": None, "exact_vs_approx": None,
    }
    g = s.get("greedy")
    if g and len(g) > 1:
        placement["greedy"] = [[i + 1, x["element"], x["region"], x["surface"], x["theta_deg"],
                                x["joint_cost"]] for i, x in enumerate(g)]
    ev = s.get("exact_vs_approx")
    if ev:
        e, a = ev["exact_best"], ev["approx_best"]
        mirror = bool(dp.get("approx_is_mirror"))
        te = -e["theta_deg"] if mirror else e["theta_deg"]  # the mirror image of θ is -θ
        dth = abs(te - a["theta_deg"]) % 180.0
        placement["exact_vs_approx"] = {
            "exact": e, "approx": a, "same_element": ev["same_element"], "mirror": mirror,
            "angle_deg": min(dth, 180.0 - dth)}  # gage directions are axial (θ ≡ θ + 180°)
    req = s["requirement"]
    labels = dp.get("mode_labels") or []
    sensor = {
        "gage": req["gage"], "hardest_mode": req["hardest_mode"],
        "required_nanostrain": 1e9 * req["required_resolution"],
        "rows": [[i + 1, labels[i] if i < len(labels) else "", f,
                  1e9 * x if x is not None else None]
                 for i, (f, x) in enumerate(zip(req["frequency_hz"], req["strain_per_nm"]))],
        "materials": [[k, v["kind"], 1e9 * v["resolution"], v["meets"]]
                      for k, v in sorted(s.get("materials", {}).items())],
    }
    return {"placement": placement, "sensor": sensor}


STAGE = Stage(
    name="placement", needs=("mesh", "modes"), reads=READS, inputs=_inputs, compute=_compute,
    save=PlacementValue.save, load=_load, code=("meshes", "fem", "placement"),
    section=_section, enabled=_enabled, publish=_publish, module=__name__,
)
