"""``study.html``: one self-contained page (figures embedded as base64 PNG, no scripts, no
external resources) from the template ``flexgage/templates/study.html`` (jinja2 with
autoescape: key names, region names and reasons from the user's files are text, never
markup).

Sections (stable ``id`` attributes): ``definition``, ``responses``, ``distributions``
(Monte Carlo and samples), ``sensitivity``, ``gage`` (where the best gage lands),
``optimization``, ``failed``, ``table`` and ``provenance``.
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np

from .. import __version__
from ..schema import _show
from ..serialize import png_bytes
from . import analysis, figures
from .optimize import history

__all__ = ["render_study_html", "study_analysis"]

#: Rows of the table shown on the page (all of them are in study.csv).
PAGE_ROWS = 200


def _img(fig, dpi: int = 90) -> str:
    return "data:image/png;base64," + base64.b64encode(png_bytes(fig, dpi=dpi)).decode()


def fmt(x: Any, digits: int = 4) -> str:
    """Numbers with ``digits`` significant digits; other values as text; '–' for none."""
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def study_analysis(study, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The statistics of the page (also written to ``study.json``)."""
    outs = analysis.key_outputs(rows)
    ok = [r for r in rows if r["status"] == "ok"]
    out: dict[str, Any] = {"outputs": outs, "gage_counts": analysis.gage_counts(rows),
                           "gage_spread": analysis.gage_spread(rows)}
    if study.kind in ("montecarlo", "sample"):
        out["percentiles"] = analysis.percentiles(ok, outs)
    if study.kind != "optimize" and len(ok) >= 3:
        out["rank_correlation"] = analysis.correlations(ok, study.names, outs)
    out["sobol"] = analysis.sobol(study, rows, outs)
    return out


def render_study_html(study, result, stats: dict[str, Any], mesh: tuple | None) -> str:
    """The page of a finished study. ``mesh`` is ``(nodes, conn)`` of a successful variant
    for the gage map (or None)."""
    from jinja2 import Environment, PackageLoader, select_autoescape

    rows, names = result.rows, study.names
    outs = stats["outputs"]
    ok = [r for r in rows if r["status"] == "ok"]
    figs: dict[str, Any] = {"responses": [], "histograms": [], "sobol": []}
    grid = study.kind == "grid"
    for o in outs[:6]:
        figs["responses"].append(_img(figures.response_figure(ok, names, o, lines=grid)))
    if study.kind in ("montecarlo", "sample"):
        figs["histograms"] = [_img(figures.histogram_figure(ok, o)) for o in outs[:8]]
    for o, s in stats["sobol"].items():
        figs["sobol"].append(_img(figures.sobol_figure(
            names, o, np.array(s["first"]), np.array(s["total"]), np.array(s["first_ci"]),
            np.array(s["total_ci"]))))
    gc = stats["gage_counts"]
    figs["gage"] = None
    if gc and mesh is not None and all(g["x_m"] is not None for g in gc):
        xy = np.array([[g["x_m"], g["y_m"]] for g in gc])
        figs["gage"] = _img(figures.gage_map_figure(
            mesh[0], mesh[1], xy, np.array([g["count"] for g in gc], float),
            [",".join(map(str, g["elements"])) for g in gc]))
    opt = None
    if study.kind == "optimize":
        hist = history(study, rows)
        opt = {"figure": _img(figures.convergence_figure(hist, study.options["objective"])),
               "best": result.best, "info": result.optimizer,
               "constraints": study.constraints, "toml": result.best_toml,
               "evaluations": len(rows), "feasible": sum(h["feasible"] for h in hist)}
    shown = [c for c in result.columns if c not in ("reason",)]
    env = Environment(loader=PackageLoader("flexgage", "templates"),
                      autoescape=select_autoescape(["html"]), trim_blocks=True, lstrip_blocks=True)
    env.filters["fmt"] = fmt
    env.filters["show"] = _show
    return env.get_template("study.html").render(
        version=__version__, study=study, result=result, rows=rows, ok=ok, names=names,
        outputs=outs, stats=stats, figs=figs, opt=opt, failed=result.failed,
        columns=shown, page_rows=rows[:PAGE_ROWS], more_rows=max(0, len(rows) - PAGE_ROWS),
        gage_counts=gc[:15])
