"""``report.html``: one self-contained page (figures embedded as base64 PNG, no scripts, no
external resources) that a suspension or servo engineer reads top to bottom.

The page is rendered from the jinja2 templates in ``flexgage/templates/report/`` with
autoescaping on: the stages hand over data only (:attr:`flexgage.stages.base.Stage.section`),
so names from a user's mesh or design file (regions, materials, files) reach the page as
text, never as markup.

Sections (their ``id`` attributes are stable and tested): ``summary`` (model summary),
``modes`` (mode table with mode types and mode-shape pictures), ``placement`` (heatmap,
orientation curve, ranked candidates), ``sensor`` (sensor requirement), ``controller``
(controller summary, Bode, sensitivity, PES), ``inputs`` (the exact inputs used) and
``provenance`` (stage cache keys). The page contains no timings or dates, so a rerun of the
same input renders byte-identical HTML.
"""

from __future__ import annotations

import base64
import functools
from collections.abc import Mapping
from typing import Any

import jinja2

from . import __version__

__all__ = ["SECTIONS", "render_report", "fmt"]

#: (id, heading) of the report's sections, in page order.
SECTIONS: tuple[tuple[str, str], ...] = (
    ("summary", "Model summary"),
    ("modes", "Modes"),
    ("placement", "Strain-gage placement"),
    ("sensor", "Sensor requirement"),
    ("controller", "Controller"),
    ("inputs", "Inputs"),
    ("provenance", "Provenance"),
)

#: Section id -> (stage whose value it shows, how the note names the stage).
_SOURCE = {"summary": ("mesh", "mesh"), "modes": ("modes", "modal"),
           "placement": ("placement", "placement"), "sensor": ("placement", "placement"),
           "controller": ("synthesis", "synthesis")}


def fmt(x: Any, digits: int = 4) -> str:
    """Numbers with ``digits`` significant digits; other values as text.

    >>> fmt(12345.678), fmt(1.5e-9), fmt(None), fmt(3), fmt(True)
    ('1.235e+04', '1.5e-09', '–', '3', 'yes')
    """
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _num(x: Any, spec: str) -> str:
    """``format(x, spec)`` (the templates' ``num`` filter), '∞' for None/inf."""
    if x is None or (isinstance(x, float) and x != x):
        return "–"
    if isinstance(x, float) and abs(x) == float("inf"):
        return "∞" if x > 0 else "−∞"
    return format(x, spec)


@functools.lru_cache(maxsize=1)
def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("flexgage", "templates/report"),
        autoescape=True, undefined=jinja2.StrictUndefined, trim_blocks=True,
        lstrip_blocks=True, keep_trailing_newline=True)
    env.filters["fmt"] = fmt
    env.filters["num"] = _num
    return env


def _summary(design, mesh_value) -> dict[str, Any]:
    s, info = mesh_value.summary, mesh_value.info
    geo = design["geometry"]
    src = ("the parametric suspension (meshes.suspension)" if geo["kind"] == "suspension"
           else f"mesh file {geo['file']} (units {geo['units']})")
    kv = [
        ["geometry", src],
        ["nodes", s["nodes"]],
        ["shell elements", s["shell_elements"]],
        ["cells by kind", ", ".join(f"{k}: {v}" for k, v in s["cells"].items())],
        ["bounding box (mm)", " – ".join("(" + ", ".join(f"{c:.3f}" for c in p) + ")"
                                         for p in s["bounding_box_mm"])],
    ]
    if info.get("head_point"):
        kv.append(["head point (mm)", ", ".join(f"{1e3 * c:.3f}" for c in info["head_point"])])
    if info.get("pivot"):
        kv.append(["actuator pivot (mm)", ", ".join(f"{1e3 * c:.3f}" for c in info["pivot"])])
    mat = info.get("material")
    if mat:
        kv.append(["material", f"{mat['name']}: E = {mat['E'] / 1e9:.4g} GPa, ν = {mat['nu']:.3g}, "
                               f"ρ = {mat['rho']:.5g} kg/m³"])
    for name, m in sorted(design["materials"].items()):
        kv.append([f"material {name}", f"E = {m['E'] / 1e9:.4g} GPa, ν = {m['nu']:.3g}, "
                                       f"ρ = {m['rho']:.5g} kg/m³"])
    thick = dict(info.get("thickness", {}))
    for r, sec in geo["sections"].items():
        thick[r] = sec["thickness"]
    return {
        "kv": kv,
        "regions": [[r, v["cells"], v["area_mm2"], 1e6 * thick[r] if r in thick else None]
                    for r, v in s["regions"].items()],
        "node_sets": [[k, v] for k, v in s["node_sets"].items()],
        # what the reader skipped or chose (decks): the same notes as `flexgage modes FILE`
        "notes": list(s.get("info", {}).get("notes", [])),
    }


def _subtitle(summary: Mapping[str, Any]) -> str:
    bits = []
    if summary.get("modes"):
        m = summary["modes"]
        bits.append(f"{len(m)} modes, {m[0]['frequency_hz']:.0f}–{m[-1]['frequency_hz']:.0f} Hz")
    if summary.get("best_gage"):
        b = summary["best_gage"]
        bits.append(f"best gage: element {b['element']} ({b['region']}, {b['surface']}, "
                    f"θ = {b['theta_deg']:g}°)")
    if summary.get("pes"):
        bits.append(f"PES σ = {summary['pes']['sigma_nm']:.3g} nm ({summary['pes']['method']})")
    return "; ".join(bits) if bits else "geometry summary"


def _note(record, what: str, name: str) -> str:
    if record.status == "disabled":
        return f"The {what} stage is disabled in the design ({name}.enabled = false)."
    return f"The {what} stage was not run ({record.note or record.status})."


def render_report(design, values: Mapping[str, Any], records, summary: Mapping[str, Any]) -> str:
    """The HTML text of the report (deterministic for the same inputs).

    Parameters
    ----------
    design : flexgage.design.Design
    values : mapping
        Stage name -> value of the stages that ran (``report``: the figures).
    records : list of flexgage.pipeline.StageRecord
    summary : mapping
        The run summary (:func:`flexgage.pipeline.run_design`).
    """
    from .stages import REGISTRY

    status = {r.name: r for r in records}
    data: dict[str, Any] = {}
    for name, value in values.items():
        section = REGISTRY[name].section
        if section is not None:
            data.update(section(value))
    data["summary"] = _summary(design, values["mesh"])
    data["inputs"] = {"name": design.path.name if design.path else
                      "the embedded default design (no design file)", "toml": design.to_toml()}
    data["provenance"] = {"rows": [[r.name, "done" if r.status in ("ran", "cached") else r.status,
                                    r.key[:16] or "–"] for r in records]}
    notes = {sid: _note(status[stage], what, stage) for sid, (stage, what) in _SOURCE.items()
             if stage not in values and stage in status}
    figs = values.get("report")
    figures = {} if figs is None else {
        name: {"base64": base64.b64encode(png).decode("ascii"), "caption": figs.captions.get(name, "")}
        for name, png in figs.png.items()}
    return _environment().get_template("report.html.j2").render(
        title="flexgage design report — " + design.name, subtitle=_subtitle(summary),
        sections=SECTIONS, data=data, notes=notes, figures=figures, version=__version__)
