"""Placement outputs: the candidate table (:mod:`placement.table`: ``placement.parquet``,
``placement.csv``), ``placement.json``, figures and a VTU point file.

Figures (matplotlib, Agg): heatmap of the best-over-angle cost on the element centroids
(squares of the element area, log colour scale, best candidates marked, region outlines),
cost vs gage angle at the best element with the exact and approximate curves (Oldham
Fig. 7 analogue), and the per-mode strain per nm of off-track at the best gage.  The VTU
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
from .run import PlacementResult

__all__ = ["write_json", "write_figures", "figure_data", "figure_summary", "figure_pngs", "FIGURE_NAMES", "write_vtu",
           "write_all", "plain_log_label", "plain_log_ticks", "figure_job", "warm_figures", "convex_hull"]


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


def convex_hull(xy: np.ndarray) -> np.ndarray:
    """Vertices (k, 2) of the convex hull of the points ``xy`` (N, 2), counter-clockwise from
    the lowest (x, then y) point; points on a straight edge (cross product below 1e-12 of the
    edge lengths' product) are left out.  Fewer than 3 rows when the points are collinear or
    fewer than 3 distinct.

    Andrew's monotone chain (A. M. Andrew, Inf. Process. Lett. 9, 216-219, 1979), O(N log N),
    after the Akl-Toussaint filter (points strictly inside the hull of the extreme points in
    x, y, x + y and x - y cannot be vertices).  Replaces ``scipy.spatial.ConvexHull`` for the
    region outlines (same vertices in the same cyclic order on the bundled suspension's
    regions; tested), whose import (~0.5 s CPU) was half of the drawing worker's warm-up."""
    import math

    def chain(points: list) -> list:
        h: list = []
        for x, y in points:
            # pop the last point while it does not turn counter-clockwise towards (x, y):
            # cross product <= 1e-12 of |a| |b| (points on a straight edge, up to rounding)
            while len(h) >= 2:
                ax_, ay_ = h[-1][0] - h[-2][0], h[-1][1] - h[-2][1]
                bx_, by_ = x - h[-2][0], y - h[-2][1]
                if ax_ * by_ - ay_ * bx_ > 1e-12 * math.hypot(ax_, ay_) * math.hypot(bx_, by_):
                    break
                h.pop()
            h.append((x, y))
        return h

    def hull(a: np.ndarray) -> list:
        a = a[np.lexsort((a[:, 1], a[:, 0]))]  # by x, then y; duplicates dropped
        a = a[np.r_[True, np.any(a[1:] != a[:-1], axis=1)][: a.shape[0]]].tolist()
        if len(a) < 3:
            return a
        lower, upper = chain(a), chain(a[::-1])
        return lower[:-1] + upper[:-1]

    a = np.asarray(xy, dtype=float).reshape(-1, 2)
    if a.shape[0] > 64:  # Akl-Toussaint: drop the points strictly inside the extreme points' hull
        s, d = a.sum(axis=1), a[:, 0] - a[:, 1]
        q = np.asarray(hull(a[[f(v) for v in (a[:, 0], a[:, 1], s, d) for f in (np.argmin, np.argmax)]]))
        if q.shape[0] >= 3:
            e = np.roll(q, -1, axis=0) - q  # (k, 2) edges, counter-clockwise
            cross = e[:, 0] * (a[:, None, 1] - q[:, 1]) - e[:, 1] * (a[:, None, 0] - q[:, 0])  # (N, k)
            a = a[~np.all(cross > 1e-9 * np.ptp(a, axis=0).max() ** 2, axis=1)]
    return np.asarray(hull(a), dtype=float).reshape(-1, 2)


def _outline(ax, xy: np.ndarray, label: str) -> None:
    """The convex hull of a region's element centroids ``xy`` (N, 2) (mm) drawn on ``ax``, and
    the region's name at their mean; nothing for fewer than 3 non-collinear points."""
    h = convex_hull(xy)
    if h.shape[0] < 3:
        return
    v = np.vstack([h, h[:1]])
    ax.plot(v[:, 0], v[:, 1], "-", lw=0.8, color="0.3")
    c = xy.mean(axis=0)
    ax.annotate(label, c, fontsize=7, color="0.2", ha="center", va="center")


_SHORT = {
    "lqg_exact": "exact LQG cost J (m²)",
    "lqg_approx": "approximate J, eq. 32 (m²)",
    "lqg_discrete": "sampled-system J_d, eq. 159 (m²)",
    "obs_min_eig": "min gramian eigenvalue",
    "obs_closed_form": "min eigenvalue, eq. 33",
    "obs_offtrack": "weighted min eigenvalue",
    "h2": "H2 index (7.16)",
    "hinf": "H∞ index (7.17)",
    "hankel": "Hankel index",
}


def _triangulation(xy: np.ndarray, size: np.ndarray):
    """Delaunay triangulation of element centroids without the triangles that bridge gaps
    (windows, slots): an edge longer than twice the larger element size of its ends."""
    import matplotlib.tri as mtri

    if xy.shape[0] < 3 or np.ptp(xy[:, 0]) == 0 or np.ptp(xy[:, 1]) == 0:
        return None
    try:
        tri = mtri.Triangulation(xy[:, 0], xy[:, 1])
    except (ValueError, RuntimeError):
        return None
    t = tri.triangles
    p = xy[t]  # (nt, 3, 2)
    edges = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)  # (nt, 3)
    lim = 2.0 * np.maximum(size[t], np.roll(size[t], 1, axis=1))
    tri.set_mask(np.any(edges > lim, axis=1))
    return tri


#: The figures of :func:`figure_pngs`, in order.
FIGURE_NAMES = ("placement_map", "placement_theta", "sensor_requirement")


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


def figure_summary(summary: dict[str, Any]) -> dict[str, Any]:
    """The part of a placement summary that :func:`figure_pngs` reads: ``rank_by``, the first
    10 ``best`` candidates (``element``, ``element_index``, ``region``, ``surface``,
    ``theta_deg``), the requirement's ``frequency_hz`` and ``strain_per_nm``, and each
    material's ``resolution``. The same for the ranking of ``run_placement(ranked=)`` as for
    the final summary (``flexgage place`` checks it before using figures drawn early)."""
    keys = ("element", "element_index", "region", "surface", "theta_deg")
    req = summary["requirement"]
    return {
        "rank_by": summary["rank_by"],
        "best": [{k: b[k] for k in keys} for b in summary["best"][:10]],
        "requirement": {k: req[k] for k in ("frequency_hz", "strain_per_nm")},
        "materials": {name: {"resolution": m["resolution"]} for name, m in summary["materials"].items()},
    }


_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def plain_log_label(label: str) -> str:
    """A log-axis tick label of matplotlib's ``LogFormatterSciNotation`` (mathtext such as
    ``$\\mathdefault{2\\times10^{-18}}$``) as plain text (``2×10⁻¹⁸``)."""
    import re

    if not label.startswith("$"):
        return label
    body = label.strip("$").removeprefix("\\mathdefault{").removesuffix("}")
    body = body.replace("\\times", "×").replace("{", "").replace("}", "")
    return re.sub(r"\^(-?\d+)", lambda m: m.group(1).translate(_SUPERSCRIPT), body)


def plain_log_ticks(fig) -> None:
    """Log-scaled axes of ``fig`` (colorbars included) labelled in plain text: matplotlib's
    default labels are mathtext, parsed by pyparsing at ~20-50 ms per label -- most of the
    time of drawing these figures (``flexgage place``: 3 figures, ~2.5 s CPU). Also applied
    to every figure of the design run (:func:`flexgage.serialize.png_bytes`)."""
    from matplotlib.ticker import LogFormatterSciNotation

    class Plain(LogFormatterSciNotation):
        def __call__(self, x, pos=None):
            return plain_log_label(super().__call__(x, pos))

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if axis.get_scale() == "log":
                axis.set_major_formatter(Plain(base=10.0))
                axis.set_minor_formatter(Plain(base=10.0, labelOnlyBase=False))


def _png(fig) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, dpi=120, format="png", metadata={"Software": None})
    return buf.getvalue()


def figure_pngs(fd: dict[str, np.ndarray], summary: dict[str, Any]) -> dict[str, bytes]:
    """The PNG files (by :data:`FIGURE_NAMES`) of :func:`figure_data` and the placement
    summary (``rank_by``, ``best``, ``requirement``, ``materials``), drawn on Agg canvases.
    The same arrays give the same bytes (``flexgage place`` and the design run)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    def new(figsize, rows: int = 1):
        fig = Figure(figsize=figsize)
        FigureCanvasAgg(fig)
        return fig, fig.subplots(rows, 1, squeeze=False)[:, 0]

    out: dict[str, bytes] = {}
    rank = summary["rank_by"]
    minimize = CRITERIA[rank][0] == "min"
    cent, half, region = fd["centroid_mm"], fd["half_mm"], fd["region"]
    element, surfaces = fd["element"], [str(x) for x in fd["surfaces"]]
    # -- heatmap per surface -------------------------------------------------------------
    S = len(surfaces)
    fig, axes = new((9, 2.6 * S + 0.8), S)
    val_all = fd["best_over_angle"]  # (S, Ec)
    pos = val_all[np.isfinite(val_all) & (val_all > 0)]
    norm = LogNorm(vmin=pos.min(), vmax=pos.max()) if pos.size else None
    best_list = summary["best"][:10]
    tri = _triangulation(cent[element], 2 * half[element])
    cmap = "viridis_r" if minimize else "viridis"
    for s, ax in enumerate(axes):
        vals = val_all[s]
        if tri is not None:
            pc = ax.tripcolor(tri, np.clip(vals, norm.vmin, norm.vmax) if norm else vals, cmap=cmap, norm=norm, shading="gouraud")
        else:  # too few candidates for a triangulation: squares of the element area
            xy = cent[element]
            h = half[element][:, None]
            sq = np.stack([xy + np.hstack([-h, -h]), xy + np.hstack([h, -h]), xy + np.hstack([h, h]), xy + np.hstack([-h, h])], axis=1)
            pc = PolyCollection(sq, array=vals, cmap=cmap, norm=norm, edgecolors="none")
            ax.add_collection(pc)
        for r in sorted(set(region.tolist())):
            _outline(ax, cent[region == r], r)
        for k, b in enumerate(best_list):
            if b["surface"] == surfaces[s]:
                p = cent[b["element_index"]]
                ax.plot(*p, marker="*", ms=14 if k == 0 else 7, mfc="red" if k == 0 else "orange", mec="k", mew=0.5)
        ax.autoscale_view()
        ax.set_aspect("equal")
        ax.set_xlabel("x along the suspension (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"{surfaces[s]} surface: best-over-angle {rank} (★ best, ☆ next 9)")
        fig.colorbar(pc, ax=ax, label=_SHORT.get(rank, rank), fraction=0.05, pad=0.02)
    plain_log_ticks(fig)
    fig.tight_layout()
    out["placement_map"] = _png(fig)
    # -- cost vs theta at the best element (Oldham Fig. 7) ---------------------------------
    b = summary["best"][0]
    fig, (ax,) = new((7, 4))
    labels = {"lqg_exact": "exact (Riccati eq. 22)", "lqg_approx": "approximation (eq. 30)"}
    for name, curve in zip(fd["curve_names"], fd["curves"]):
        name = str(name)
        if name in labels:
            ax.semilogy(fd["theta_deg"], curve, "-" if name == "lqg_exact" else "--", label=labels[name])
        else:
            ax.plot(fd["theta_deg"], curve, label=name)
    ax.set_xlabel("gage angle θ from the model x axis (deg)")
    ax.set_ylabel("LQG cost J = off-track estimation variance (m²)")
    ax.set_title(f"Cost vs orientation, element {b['element']} ({b['region']}, {b['surface']})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    plain_log_ticks(fig)
    fig.tight_layout()
    out["placement_theta"] = _png(fig)
    # -- strain per nm off-track per mode ----------------------------------------------------
    req = summary["requirement"]
    spn = np.asarray(req["strain_per_nm"], dtype=float) * 1e9  # nanostrain per nm
    fig, (ax,) = new((7, 4))
    labels_ = [f"{i + 1}\n{f / 1e3:.1f} kHz" for i, f in enumerate(req["frequency_hz"])]
    ax.bar(range(spn.size), spn, color="tab:blue")
    ax.set_yscale("log")
    ax.set_xticks(range(spn.size), labels_, fontsize=7)
    for name in ("SCS", "ZnO"):
        r = summary["materials"][name]["resolution"] * 1e9
        ax.axhline(r, ls="--", lw=1, color="k")
        ax.annotate(f"{name} resolution {r:.2g} nε", (-0.4, r), ha="left", va="bottom", fontsize=7)
    ax.set_xlabel("mode (number, frequency)")
    ax.set_ylabel("gage strain per nm of off-track (nε/nm)")
    ax.set_title(f"Sensor requirement at element {b['element']}, θ = {b['theta_deg']:g}°")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    plain_log_ticks(fig)
    fig.tight_layout()
    out["sensor_requirement"] = _png(fig)
    return out


def figure_job(fd: dict[str, np.ndarray], summary: dict[str, Any]) -> list[tuple[str, bytes, str]]:
    """:func:`figure_pngs` as a drawing job (:class:`flexgage.drawing.Job`): a list of
    ``(name, png bytes, "")``, for ``flexgage place``'s drawing worker."""
    return [(name, png, "") for name, png in figure_pngs(fd, summary).items()]


def warm_figures() -> list:
    """Draw one small figure of the placement figures' kind (log axes, plain-text labels,
    title glyphs, a Gouraud ``tripcolor`` with a log colour bar, a region outline, tight
    layout, PNG), so that the first-use costs (font loading, ``matplotlib.figure``'s and
    ``matplotlib.tri``'s imports: ~0.5 s CPU) are paid before the real figures. Returns ``[]`` (a drawing job
    without pictures, submitted to the drawing worker while the map runs)."""
    import matplotlib.tri as mtri
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 2))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(2, 1)
    ax1.semilogy([0.0, 1.0], [1.0, 10.0])
    ax1.set_title("θ ★ ☆ nε")
    ax1.set_xlabel("x (mm)")
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    pc = ax2.tripcolor(mtri.Triangulation(xy[:, 0], xy[:, 1]), [1.0, 2.0, 3.0, 4.0], norm=LogNorm(1.0, 4.0),
                       shading="gouraud")
    _outline(ax2, xy, "r")
    fig.colorbar(pc, ax=ax2)
    plain_log_ticks(fig)
    fig.tight_layout()
    _png(fig)
    return []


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
