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

__all__ = ["render_study_html", "study_analysis", "figure_jobs", "draw_figure"]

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


def figure_jobs(study, rows: list[dict[str, Any]], stats: dict[str, Any], mesh: tuple | None
                ) -> list[tuple[tuple[str, int], str, tuple]]:
    """The figures of the page as independent drawing jobs ``(slot, figure, args)``:
    ``slot`` is (section, index), ``figure`` a function name of
    :mod:`flexgage.study.figures`, ``args`` its picklable arguments -- so that the driver
    can draw them on the study's executor, several at a time (:func:`draw_figure`). The
    costliest first (the gage map draws the whole mesh). ``mesh`` is ``(nodes, conn)`` of a
    successful variant for the gage map (or None)."""
    names, outs = study.names, stats["outputs"]
    ok = [r for r in rows if r["status"] == "ok"]
    jobs: list[tuple[tuple[str, int], str, tuple]] = []
    gc = stats["gage_counts"]
    if gc and mesh is not None and all(g["x_m"] is not None for g in gc):
        xy = np.array([[g["x_m"], g["y_m"]] for g in gc])
        jobs.append((("gage", 0), "gage_map_figure",
                     (mesh[0], mesh[1], xy, np.array([g["count"] for g in gc], float),
                      [",".join(map(str, g["elements"])) for g in gc])))
    if study.kind == "optimize":
        jobs.append((("optimization", 0), "convergence_figure",
                     (history(study, rows), study.options["objective"])))
    grid = study.kind == "grid"
    cols = sorted({c for o in outs[:6] for c in (o, *names)})
    slim = [{c: r.get(c) for c in cols} for r in ok]  # what the response figures read
    for i, o in enumerate(outs[:6]):
        jobs.append((("responses", i), "response_figure", (slim, names, o, grid)))
    if study.kind in ("montecarlo", "sample"):
        for i, o in enumerate(outs[:8]):
            jobs.append((("histograms", i), "histogram_figure", ([{o: r.get(o)} for r in ok], o)))
    for i, (o, s) in enumerate(stats["sobol"].items()):
        jobs.append((("sobol", i), "sobol_figure",
                     (names, o, np.array(s["first"]), np.array(s["total"]),
                      np.array(s["first_ci"]), np.array(s["total_ci"]))))
    return jobs


def draw_figure(name: str, args: tuple, dpi: int = 90) -> str:
    """Draw figure ``name`` of :mod:`flexgage.study.figures` with ``args``: its PNG as a
    ``data:`` URI (what a study executor runs for :func:`figure_jobs`)."""
    return _img(getattr(figures, name)(*args), dpi=dpi)


def render_study_html(study, result, stats: dict[str, Any], images: dict[tuple[str, int], str]
                      ) -> str:
    """The page of a finished study; ``images`` holds the drawn :func:`figure_jobs` by slot."""
    from jinja2 import Environment, PackageLoader, select_autoescape

    rows, names = result.rows, study.names
    outs = stats["outputs"]
    ok = [r for r in rows if r["status"] == "ok"]

    def section(name: str) -> list[str]:
        return [images[k] for k in sorted(k for k in images if k[0] == name)]

    figs: dict[str, Any] = {"responses": section("responses"),
                            "histograms": section("histograms"), "sobol": section("sobol"),
                            "gage": images.get(("gage", 0))}
    opt = None
    if study.kind == "optimize":
        hist = history(study, rows)
        opt = {"figure": images[("optimization", 0)],
               "best": result.best, "info": result.optimizer,
               "constraints": study.constraints, "toml": result.best_toml,
               "evaluations": len(rows), "feasible": sum(h["feasible"] for h in hist)}
    gc = stats["gage_counts"]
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
