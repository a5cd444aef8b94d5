"""The placement stage, wired to :func:`placement.run.run_placement`.

The design's ``[placement]`` table becomes a :class:`placement.config.PlacementConfig`
(validated by the library's own :func:`~placement.config.parse_config`); the library
evaluates every criterion on every candidate (elements × surfaces × angles), ranks them,
selects gages greedily and computes the sensor requirement with the gage-resolution tables
(Oldham eqs. 39-44). Its writers produce ``placement.parquet`` / ``placement.csv`` /
``placement.json`` and the
figures, so the design run and ``flexgage place`` give the same files; the VTU carries the
per-element fields on the real shell mesh (:func:`meshes.write_vtu`).

``placement.open_loop_offtrack_nm`` > 0 scales the disturbance intensity ``w`` so that the
off-track variance of the flexible modes without any gage (``J_open``, linear in ``w``)
equals the given σ², which puts the criteria on a physically calibrated scale.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import DesignError
from .outputs import json_text
from .stages import _lib

__all__ = ["PlacementValue", "compute_placement", "load_entry", "placement_figures", "FILES"]

#: Files of a placement cache entry that are copied into the results folder.
FILES = ("placement.parquet", "placement.csv", "placement.json", "placement.vtu")
#: Figures of the library's writer, embedded in the report.
FIGURES = {
    "placement_map": "Placement map: best-over-angle value of the ranking criterion per candidate "
                     "element (log scale) on each surface; ★ best candidate, ☆ the next nine.",
    "placement_theta": "Cost versus gage angle θ at the best element: exact (Riccati, eq. 22) and "
                       "Oldham's approximation (eq. 30) — the analogue of Oldham et al. Fig. 7.",
    "sensor_requirement": "Gage strain per nanometre of head off-track motion in each mode at the "
                          "best gage, with the resolution of two gage materials (Tables 3-4).",
}


def config_dict(design, modal, w: float) -> dict[str, Any]:
    """The ``placement.toml`` mapping of the design (input of ``parse_config``)."""
    pl = design["placement"]
    raw: dict[str, Any] = {
        "w": w, "v": pl["v"], "k_sense": pl["k_sense"], "surfaces": list(pl["surfaces"]),
        "theta_step_deg": pl["theta_step_deg"], "criteria": list(pl["criteria"]),
        "n_gages": pl["n_gages"], "n_best": 10, "figures": True, "vtu": False,
        "gawronski_normalization": pl["gawronski_normalization"],
    }
    if pl["regions"]:
        raw["regions"] = list(pl["regions"])
    if pl["b"]:
        raw["b"] = list(pl["b"])
    if pl["disturbances"]:
        raw["disturbances"] = list(pl["disturbances"])
    if pl["time"] == "discrete":
        raw["dt"] = 1.0 / design["synthesis"]["sample_rate_hz"]
    return raw


@dataclass
class PlacementValue:
    """The placement stage as later stages see it: the library's summary and parameters,
    the files it wrote, and the chosen gage(s)."""

    summary: dict
    parameters: dict
    design_params: dict
    dir: Path | None = None
    files: dict[str, bytes] = field(default_factory=dict)  # only while freshly computed
    available: bool = True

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

    def write_results(self, rf, design, mv, vtu: bool) -> None:
        for name in FILES:
            p = self.dir / name
            if p.is_file() and (vtu or not name.endswith(".vtu")):
                rf.copy(p, name)

    # -- report ------------------------------------------------------------------------------
    def report_html(self, design, figs, img, table) -> str:
        s, p, dp = self.summary, self.parameters, self.design_params
        rank = s["rank_by"]
        w_note = (f" (scaled so that the open-loop off-track σ of the flexible modes is "
                  f"{dp['open_loop_offtrack_nm']:g} nm)" if dp["open_loop_offtrack_nm"] else "")
        dist = ("Oldham-style, b = " + (", ".join(f"{x:g}" for x in np.ravel(p["b"]))
                if p.get("b") is not None else "")) if p["disturbance_style"] == "oldham" \
            else "FE patterns " + ", ".join(p["disturbances"])
        th = p["theta_deg"]
        out = [f"<p>{p['n_candidates']:,} candidates: {p['n_elements']} elements of "
               f"{', '.join(p['regions'])} × {', '.join(p['surfaces'])} surface × {th['count']} "
               f"angles ({th['first']:g}° to {th['last']:g}°). Noise model (Oldham et al. eqs. "
               f"3-15): disturbance intensity w = {p['w']:.4g}{w_note}, gage noise v = {p['v']:g} "
               f"V² s, K_sense = {p['k_sense']:g} V/ε; disturbance {dist}. Ranked by {rank}. "
               f"Off-track variance without a gage J_open = {s['J_open']:.4g} m² "
               f"(σ = {1e9 * s['J_open'] ** 0.5:.3g} nm).</p>"]
        crit = list(p["criteria"])
        rows = [[b["rank"], b["element"], b["region"], b["surface"], b["theta_deg"]]
                + [b.get(c) for c in crit] + [b.get("validity")] for b in s["best"]]
        out.append("<h3>Best candidates</h3>")
        out.append(table(["rank", "element", "region", "surface", "θ (deg)"] + crit
                         + ["validity (28)"], rows, left=4))
        g = s.get("greedy")
        if g and len(g) > 1:
            out.append("<h3>Gage set (greedy on the joint exact cost)</h3>")
            out.append(table(["gage", "element", "region", "surface", "θ (deg)", "joint J (m²)"],
                             [[i + 1, x["element"], x["region"], x["surface"], x["theta_deg"],
                               x["joint_cost"]] for i, x in enumerate(g)], left=4))
        ev = s.get("exact_vs_approx")
        if ev:
            e, a = ev["exact_best"], ev["approx_best"]
            mirror = bool(dp.get("approx_is_mirror"))
            # the mirror image (y -> -y) of a gage at θ lies at -θ
            te = -e["theta_deg"] if mirror else e["theta_deg"]
            dth = abs(te - a["theta_deg"]) % 180.0
            dth = min(dth, 180.0 - dth)  # gage directions are axial: θ and θ + 180° coincide
            same = ("the same element" if ev["same_element"] else
                    "mirror-image elements across the centre line y = 0 (compared after "
                    "mirroring)" if mirror else "different elements")
            out.append(
                f"<p>Exact vs approximate: the exact criterion picks element {e['element']} "
                f"({e['surface']}, θ = {e['theta_deg']:g}°), the approximation element "
                f"{a['element']} ({a['surface']}, θ = {a['theta_deg']:g}°) — "
                f"{same}, gage "
                f"directions {dth:g}° apart; validity measure (28) at the exact "
                f"optimum {e['validity']:.3g} (small = approximation valid).</p>")
        out.append(img(figs, "placement_map"))
        out.append(img(figs, "placement_theta"))
        return "\n".join(out)

    def sensor_html(self, design, figs, img, table) -> str:
        req = self.summary["requirement"]
        g = req["gage"]
        labels = self.design_params.get("mode_labels") or [""] * len(req["frequency_hz"])
        out = [f"<p>At the best gage (element {g['element']}, {g['region']}, {g['surface']} "
               f"surface, θ = {g['theta_deg']:g}°): gage strain per nanometre of head off-track "
               "motion caused by each mode (Oldham et al. sec. 5). The hardest mode is mode "
               f"{req['hardest_mode']}: the gage must resolve "
               f"{1e9 * req['required_resolution']:.3g} nε to see 1 nm of its off-track "
               "motion.</p>"]
        rows = [[i + 1, labels[i] if i < len(labels) else "", f, 1e9 * x if x is not None else None]
                for i, (f, x) in enumerate(zip(req["frequency_hz"], req["strain_per_nm"]))]
        out.append(table(["mode", "type", "frequency (Hz)", "strain per off-track (nε/nm)"],
                         rows, left=2))
        mats = self.summary.get("materials", {})
        if mats:
            out.append("<h3>Gage resolution (Oldham eqs. 39-44, Tables 3-4)</h3>")
            out.append(table(["gage material", "kind", "resolution (nε)", "meets the requirement"],
                             [[k, v["kind"], 1e9 * v["resolution"], v["meets"]]
                              for k, v in sorted(mats.items())], left=2))
        out.append(img(figs, "sensor_requirement"))
        return "\n".join(out)


def _w_for_target(design, modal, w: float) -> float:
    """``w`` scaled so that sqrt(J_open) = placement.open_loop_offtrack_nm."""
    from placement.config import parse_config
    from placement.lqg import Eigenbasis
    from placement.run import _plant

    target = design["placement"]["open_loop_offtrack_nm"]
    if target <= 0:
        return w
    cfg = parse_config(config_dict(design, modal, w), source="design [placement]")
    j0 = float(Eigenbasis.of(_plant(modal, cfg)).J0)
    return w * (target * 1e-9) ** 2 / j0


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


def compute_placement(design, modes, prog, mesh_value=None) -> PlacementValue:
    import tempfile

    run_placement = _lib("placement.run", "run_placement")
    parse_config = _lib("placement.config", "parse_config")
    from placement import report as prep
    from placement import table as ptab

    modal = modes.modal
    pl = design["placement"]
    if pl["open_loop_offtrack_nm"] > 0:
        _check_offtrack_observable(modal, modes.shapes)
    w = _w_for_target(design, modal, pl["w"])
    cfg = parse_config(config_dict(design, modal, w), source="design [placement]")
    res = run_placement(modal, cfg, progress=lambda d, t: prog.update(d, t, "candidate elements"))
    files: dict[str, bytes] = {}
    with prog.ticker("writing the placement table and figures"), \
            tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        ptab.write_table(res, t / ptab.TABLE)
        ptab.write_best_csv(res, t / ptab.BEST_CSV)
        prep.write_json(res, t / "placement.json")
        for f in prep.write_figures(res, modal, t):
            files[f.name] = f.read_bytes()
        for name in (ptab.TABLE, ptab.BEST_CSV, "placement.json"):
            files[name] = (t / name).read_bytes()
        if mesh_value is not None:
            write_vtu = _lib("meshes", "write_vtu")
            fields = prep.cell_fields(res, modal.n_elements)
            write_vtu(mesh_value.mesh, t / "placement.vtu", cell_data=fields)
            files["placement.vtu"] = (t / "placement.vtu").read_bytes()
    dp = {"open_loop_offtrack_nm": pl["open_loop_offtrack_nm"], "w_design": pl["w"],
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


def load_entry(d: Path) -> PlacementValue:
    st = json.loads((d / "stage.json").read_text())
    return PlacementValue(st["summary"], st["parameters"], st["design_params"], d)


def placement_figures(design, mv, modes, pv: PlacementValue):
    """The library's figures (already rendered in the cache entry)."""
    for name, caption in FIGURES.items():
        p = pv.dir / f"{name}.png"
        if p.is_file():
            yield name, p.read_bytes(), caption
