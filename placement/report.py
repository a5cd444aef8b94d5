"""Placement outputs: the candidate table (:mod:`placement.table`: ``placement.parquet``,
``placement.csv``), ``placement.json``, figures and a VTU point file.

The figures are drawn by :mod:`placement.figures` (re-exported here) from
:func:`figure_data`'s arrays: heatmap of the best-over-angle cost on the element centroids,
cost vs gage angle at the best element (Oldham Fig. 7 analogue), and the per-mode strain
per nm of off-track at the best gage.  The VTU
is written with meshio directly (vertex cells at element centroids; placement does not
depend on ``meshes``).  Every file is written atomically (temporary file, then rename).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from fem.files import atomic_write

from .config import CRITERIA
from .figures import FIGURE_NAMES, figure_pngs, figure_summary, plain_log_label, plain_log_ticks
from .run import PlacementResult

__all__ = ["write_json", "write_figures", "figure_data", "figure_summary", "figure_pngs", "FIGURE_NAMES", "write_vtu",
           "write_all", "plain_log_label", "plain_log_ticks"]


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def parameters(res: PlacementResult) -> dict[str, Any]:
    cfg = res.config
    p = res.plant
    out: dict[str, Any] = {
        "w": cfg.w,
        "v": cfg.v,
        "k_sense": cfg.k_sense,
        "disturbance_style": "oldham" if p.b is not None else "fe_patterns",
        "disturbances": list(p.names),
        "surfaces": list(res.candidates.surfaces),
        "surface": list(res.candidates.surfaces),
        "regions": sorted(set(res.candidates.region.tolist())),
        "theta_deg": {"first": float(res.candidates.theta_deg[0]), "last": float(res.candidates.theta_deg[-1]), "count": int(res.candidates.theta_deg.size)},
        "criteria": list(cfg.criteria),
        "criteria_meaning": {c: CRITERIA[c][1] for c in cfg.criteria},
        "rank_by": res.rank_by,
        "n_modes": p.n_modes,
        "frequencies_hz": (p.omega / (2 * np.pi)).tolist(),
        "zeta": p.zeta.tolist(),
        "n_candidates": int(res.candidates.size),
        "n_elements": int(res.candidates.element.size),
        "gawronski_normalization": cfg.gawronski_normalization,
        "dt": cfg.dt,
        "modes": cfg.modes,
    }
    if p.b is not None:
        out["b"] = p.b.tolist()
    return out


def write_json(res: PlacementResult, path: Path) -> None:
    from .table import BEST_CSV, TABLE, columns

    table = {"file": TABLE, "rows": int(res.candidates.size), "columns": columns(res),
             "best_per_element": BEST_CSV}
    data = {"parameters": parameters(res), "table": table, **res.summary}
    text = json.dumps(_jsonable(data), indent=2, sort_keys=True) + "\n"
    atomic_write(path, lambda tmp: Path(tmp).write_text(text))


def figure_data(res: PlacementResult, data) -> dict[str, np.ndarray]:
    """Everything the figures draw besides ``res.summary``: a few arrays of the size of the
    element count (not the candidate table), so that a design run can store them with its
    placement result and draw the figures later (:func:`figure_pngs`).

    Returns
    -------
    dict of ndarray
        ``centroid_mm`` (E, 2) element centroids in plan view (mm), ``half_mm`` (E,) half
        the square root of the element area (mm), ``region`` (E,) region names,
        ``element`` (Ec,) candidate element indices, ``surfaces`` (S,), ``best_over_angle``
        (S, Ec) the ranking criterion optimized over the angle, ``theta_deg`` (T,),
        ``curve_names`` (K,) and ``curves`` (K, T) the criteria versus angle at the best
        candidate's element and surface.
    """
    c = res.candidates
    m = res.maps[res.rank_by]
    minimize = CRITERIA[res.rank_by][0] == "min"
    b = res.summary["best"][0]
    s0 = c.surfaces.index(b["surface"])
    e0 = int(np.flatnonzero(c.element == b["element_index"])[0])
    names = [k for k in ("lqg_exact", "lqg_approx") if k in res.maps] or [res.rank_by]
    return {
        "centroid_mm": np.asarray(data.element_centroid[:, :2], float) * 1e3,
        "half_mm": np.sqrt(np.asarray(data.element_area, float)) * 1e3 / 2,
        "region": np.asarray(data.element_region, dtype=str),
        "element": np.asarray(c.element, dtype=np.int64),
        "surfaces": np.asarray(c.surfaces, dtype=str),
        "best_over_angle": m.min(axis=2) if minimize else m.max(axis=2),
        "theta_deg": np.asarray(c.theta_deg, float),
        "curve_names": np.asarray(names, dtype=str),
        "curves": np.stack([res.maps[k][s0, e0] for k in names]),
    }


def write_figures(res: PlacementResult, data, outdir: Path,
                  pngs: Callable[[], dict[str, bytes]] | None = None) -> list[Path]:
    """``placement_map.png``, ``placement_theta.png``, ``sensor_requirement.png``
    (:func:`figure_pngs` of :func:`figure_data`; ``pngs()`` gives them when drawn elsewhere,
    e.g. by ``flexgage place``'s drawing worker)."""
    files = []
    drawn = pngs() if pngs is not None else figure_pngs(figure_data(res, data), res.summary)
    for name, png in drawn.items():
        files.append(Path(outdir) / f"{name}.png")
        atomic_write(files[-1], lambda tmp, png=png: Path(tmp).write_bytes(png))
    return files


def cell_fields(res: PlacementResult, n_elements: int) -> dict[str, np.ndarray]:
    """Per-element fields (NaN off the candidates): best value of every criterion, the best
    angle and surface of the ranking criterion, and the validity there."""
    out = {}
    for crit in res.maps:
        best, _, _ = res.per_element_best(crit)
        a = np.full(n_elements, np.nan)
        a[res.candidates.element] = best
        out[f"{crit}_best"] = a
    best, s, t = res.per_element_best()
    for name, v in (("best_theta_deg", res.candidates.theta_deg[t]), ("best_surface_0top_1bottom", np.array([0.0 if res.candidates.surfaces[k] == "top" else 1.0 for k in s])),
                    ("validity_at_best", res.validity[s, np.arange(s.size), t])):
        a = np.full(n_elements, np.nan)
        a[res.candidates.element] = v
        out[name] = a
    return out


def write_vtu(res: PlacementResult, data, path: Path) -> None:
    """Element-centroid point cloud with the per-element fields (ParaView)."""
    import meshio

    E = data.n_elements
    fields = cell_fields(res, E)
    cells = [("vertex", np.arange(E).reshape(-1, 1))]
    mesh = meshio.Mesh(data.element_centroid, cells, point_data={**fields, "element_id": data.element_id.astype(float)})

    def write(tmp):
        meshio.write(tmp, mesh, file_format="vtu")

    atomic_write(Path(path), write)


def write_all(res: PlacementResult, data, outdir: str | Path, full_csv: bool = False,
              pngs: Callable[[], dict[str, bytes]] | None = None) -> list[Path]:
    """Write every output into ``outdir`` (``full_csv``: also every candidate as text);
    returns the files written. The figures come last: ``pngs()`` (figures drawn elsewhere,
    see :func:`write_figures`) is called after the tables and the VTU are written."""
    from .table import BEST_CSV, FULL_CSV, TABLE, write_best_csv, write_full_csv, write_table

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    files = [write_table(res, outdir / TABLE), write_best_csv(res, outdir / BEST_CSV), outdir / "placement.json"]
    write_json(res, files[-1])
    if full_csv:
        files.append(write_full_csv(res, outdir / FULL_CSV))
    if res.config.vtu:
        files.append(outdir / "placement.vtu")
        write_vtu(res, data, files[-1])
    if res.config.figures:
        files += write_figures(res, data, outdir, pngs)
    return files
