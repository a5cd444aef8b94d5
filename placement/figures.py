"""The placement figures, drawn on Agg canvases from a few element-sized arrays
(:func:`placement.report.figure_data`) and the part of the summary they show
(:func:`figure_summary`): heatmap of the best-over-angle ranking criterion on the element
centroids (Gouraud-shaded triangulation, log colour scale, best candidates marked, region
outlines), cost vs gage angle at the best element with the exact and approximate curves
(Oldham Fig. 7 analogue), and the per-mode strain per nm of off-track at the best gage.

Only numpy, matplotlib and :mod:`placement.config` are imported: this is what
``flexgage place``'s drawing worker (:mod:`flexgage.drawing`) loads. :mod:`placement.report`
re-exports every public name.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .config import CRITERIA

__all__ = ["FIGURE_NAMES", "convex_hull", "figure_summary", "plain_log_label", "plain_log_ticks",
           "figure_pngs", "figure_job", "warm_figures"]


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
    """Prepare this process for :func:`figure_pngs` without drawing: import the matplotlib
    modules the figures use and load the font with the glyphs of their labels (the extent of
    one title on an Agg canvas), the first-use costs that would otherwise fall on the first
    figures. Measured 2026-12-25 (load 6-7, CPU): 0.15 s, after which the figures take the
    same 1.02-1.07 s as after drawing a whole warm-up figure (0.33-0.41 s; the session-5
    version). Returns ``[]`` (a drawing job without pictures, submitted to ``flexgage
    place``'s drawing worker while the map runs)."""
    import matplotlib.collections  # noqa: F401
    import matplotlib.colorbar  # noqa: F401
    import matplotlib.colors  # noqa: F401
    import matplotlib.ticker  # noqa: F401
    import matplotlib.tri  # noqa: F401
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 2))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.set_yscale("log")
    ax.set_title("θ ★ ☆ nε 2×10⁻¹⁸ (m²)").get_window_extent(fig.canvas.get_renderer())
    return []
