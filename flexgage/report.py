"""``report.html``: one self-contained page (figures embedded as base64 PNG, no scripts, no
external resources) that a suspension or servo engineer reads top to bottom.

Sections (their ``id`` attributes are stable and tested): ``summary`` (model summary),
``modes`` (mode table with mode types and mode-shape pictures), ``placement`` (heatmap,
orientation curve, ranked candidates), ``sensor`` (sensor requirement), ``controller``
(controller summary, Bode, sensitivity, PES), ``inputs`` (the exact inputs used) and
``provenance`` (stage cache keys). The page contains no timings or dates, so a rerun of the
same input renders byte-identical HTML.
"""

from __future__ import annotations

import base64
import html
from importlib import resources
from string import Template
from typing import Any

from . import __version__

__all__ = ["SECTIONS", "render_report"]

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


def esc(x: Any) -> str:
    """HTML-escaped text.

    >>> esc("<a & b>")
    '&lt;a &amp; b&gt;'
    """
    return html.escape(str(x), quote=True)


def fmt(x: Any, digits: int = 4) -> str:
    """Numbers with ``digits`` significant digits; other values as text.

    >>> fmt(12345.678), fmt(1.5e-9), fmt(None), fmt(3)
    ('1.235e+04', '1.5e-09', '–', '3')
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


def table(header: list[str], rows: list[list[Any]], left: int = 1, cls: str = "") -> str:
    """An HTML table; the first ``left`` columns are left-aligned."""
    c = f' class="{cls}"' if cls else ""
    th = "".join(f'<th class="l">{esc(h)}</th>' if i < left else f"<th>{esc(h)}</th>"
                 for i, h in enumerate(header))
    body = []
    for r in rows:
        tds = "".join(f'<td class="l">{esc(fmt(v))}</td>' if i < left else f"<td>{esc(fmt(v))}</td>"
                      for i, v in enumerate(r))
        body.append(f"<tr>{tds}</tr>")
    return f"<table{c}><thead><tr>{th}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def img(figs, name: str, alt: str | None = None) -> str:
    """A ``<figure>`` with the PNG embedded as a data URI (empty if the figure is absent)."""
    if figs is None or name not in figs.png:
        return ""
    b64 = base64.b64encode(figs.png[name]).decode("ascii")
    cap = figs.captions.get(name, "")
    return (f'<figure id="fig-{esc(name)}"><img alt="{esc(alt or cap)}" '
            f'src="data:image/png;base64,{b64}"><figcaption>{esc(cap)}</figcaption></figure>')


def _section(sid: str, heading: str, inner: str) -> str:
    return f'<section id="{sid}">\n<h2>{esc(heading)}</h2>\n{inner}\n</section>\n'


def _note(text: str) -> str:
    return f'<p class="note">{esc(text)}</p>'


def _status(records, name: str):
    for r in records:
        if r.name == name:
            return r
    return None


def _not_done(records, name: str, what: str) -> str | None:
    r = _status(records, name)
    if r is None or r.status in ("ran", "cached"):
        return None
    if r.status == "disabled":
        return _note(f"The {what} stage is disabled in the design ({name}.enabled = false).")
    return _note(f"The {what} stage was not run ({r.note or r.status}).")


# ----------------------------------------------------------------------------------------
def _summary(design, ctx) -> str:
    mv = ctx["mesh"]
    s, info = mv.summary, mv.info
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
    for r, sec in design["geometry"]["sections"].items():
        thick[r] = sec["thickness"]
    rows = [[r, v["cells"], v["area_mm2"], 1e6 * thick[r] if r in thick else None]
            for r, v in s["regions"].items()]
    out = [table(["quantity", "value"], kv, left=2, cls="kv"),
           "<h3>Regions</h3>",
           table(["region", "cells", "shell area (mm²)", "thickness (µm)"], rows),
           "<h3>Node sets</h3>",
           table(["node set", "nodes"], [[k, v] for k, v in s["node_sets"].items()]),
           img(ctx.get("figures"), "mesh")]
    # what the reader skipped or chose (decks): the same notes as `flexgage modes FILE`
    out += [_note(f"Reader: {n}") for n in s.get("info", {}).get("notes", [])]
    return "\n".join(out)


def _modes(design, ctx, records) -> str:
    nd = _not_done(records, "modes", "modal")
    if nd:
        return nd
    mv = ctx["modes"]
    info = mv.info
    off = info.get("offtrack_m")
    vcm = info.get("vcm_gain")
    rows = []
    for k, f in enumerate(info["frequencies_hz"]):
        m = info["mode_type_measures"][k]
        w2 = (2 * 3.141592653589793 * f) ** 2
        # quasi-static head off-track of mode k per unit base angular acceleration:
        # |d_k b_k| / w_k^2 (independent of the mode normalization)
        part = None if off is None or vcm is None else abs(off[k] * vcm[k]) / w2 * 1e9
        rows.append([k + 1, info["mode_labels"][k], f, info["zeta"][k], part,
                     m.get("bending"), m.get("torsion"), m.get("sway")])
    head = ["mode", "type", "frequency (Hz)", "damping ζ",
            "off-track per base accel. (nm s²/rad)",
            "bending", "torsion", "sway"]
    txt = (f"<p>{len(rows)} flexible modes; rigid-body modes: {info.get('n_rigid', 0)}; "
           f"{info.get('n_dof', '?')} degrees of freedom. Mode type from the shape on the "
           "load beam (fem.mode_type): per slice along x the out-of-plane motion is split into "
           "a uniform part (bending) and a part linear in y (torsion); in-plane lateral motion "
           "is sway; a mode whose motion is concentrated off the load beam is local (gimbal). "
           "The last three columns are the fractions of each measure. The off-track column is "
           "the quasi-static head off-track motion a mode contributes per rad/s² of actuator "
           "base acceleration, |offtrack·vcm_gain|/ω² — how strongly the VCM excites the mode "
           "in the off-track direction.</p>")
    pics = "".join(img(ctx.get("figures"), f"mode{k + 1:02d}") for k in range(len(rows)))
    return txt + table(head, rows, left=2) + f'<div class="modes">{pics}</div>'


def _stage_section(design, ctx, records, stage: str, label: str, render: str) -> str:
    """A section drawn by the stage value ``ctx[stage]`` (method ``render``), or the note
    saying why the stage has no result."""
    nd = _not_done(records, stage, stage)
    if nd:
        return nd
    value = ctx[stage]
    if not getattr(value, "available", True):
        return _note(f"{label} is not available in this installation: {value.reason}")
    return getattr(value, render)(design, ctx.get("figures"), img, table)


def _inputs(design) -> str:
    where = design.path.name if design.path else "the embedded default design (no design file)"
    return (f"<p>Design: {esc(where)}. Every key with the value used (defaults filled in); "
            "<code>design.toml</code> next to this report holds the same settings (with the "
            "mesh file, if any, as an absolute path) and reruns this exact design with "
            "<code>flexgage run design.toml --out OTHER</code>.</p>"
            f"<pre>{esc(design.to_toml())}</pre>")


def _provenance(records) -> str:
    rows = [[r.name, "done" if r.status in ("ran", "cached") else r.status, r.key[:16] or "–"]
            for r in records]
    return ("<p>Stage results are cached by the SHA-256 of their inputs (design tables, "
            "input file bytes, library source code).</p>"
            + table(["stage", "status", "input hash"], rows, left=3))


def render_report(design, ctx: dict, records, summary: dict) -> str:
    """The HTML text of the report (deterministic for the same inputs)."""
    parts = {
        "summary": _summary(design, ctx),
        "modes": _modes(design, ctx, records),
        "placement": _stage_section(design, ctx, records, "placement", "Placement", "report_html"),
        "sensor": _stage_section(design, ctx, records, "placement", "Placement", "sensor_html"),
        "controller": _stage_section(design, ctx, records, "synthesis", "Synthesis", "report_html"),
        "inputs": _inputs(design),
        "provenance": _provenance(records),
    }
    body = "".join(_section(sid, head, parts[sid]) for sid, head in SECTIONS)
    toc = "\n".join(f'<li><a href="#{sid}">{esc(head)}</a></li>' for sid, head in SECTIONS)
    tpl = Template(resources.files("flexgage").joinpath("templates/report.html").read_text("utf-8"))
    sub = _subtitle(design, summary)
    return tpl.substitute(title=esc("flexgage design report — " + design.name), subtitle=sub,
                          toc=toc, body=body, version=esc(__version__))


def _subtitle(design, summary: dict) -> str:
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
    return esc("; ".join(bits) if bits else "geometry summary")
