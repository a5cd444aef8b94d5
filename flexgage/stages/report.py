"""The report stage: the report's pictures (mesh, mode shapes, and the figures of the
placement and synthesis stages), cached like any stage. The page itself is rendered from
the stage values by :mod:`flexgage.report` on every run (it holds no timings).

Inputs: the figure resolution and the number of mode pictures; the values of whichever
upstream stages ran.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import figures as F
from ..drawing import Job, collect
from ..serialize import json_text, png_bytes
from . import placement as placement_stage
from .base import DesignView, Stage

__all__ = ["STAGE", "FiguresValue", "jobs", "draw_mesh", "draw_mode", "draw_placement",
           "draw_synthesis"]

READS = ("output.dpi", "output.mode_pictures")


@dataclass
class FiguresValue:
    """PNG files by name (``figures/NAME.png``) plus captions."""

    png: dict[str, bytes] = field(default_factory=dict)
    captions: dict[str, str] = field(default_factory=dict)
    dir: Path | None = None


def _inputs(v: DesignView) -> dict[str, Any]:
    return {"dpi": v["output.dpi"], "mode_pictures": v["output.mode_pictures"]}


def _shell_regions(mesh, n: int) -> np.ndarray:
    """(n,) region name of every shell cell ('' for none)."""
    reg = np.full(n, "", dtype=object)
    for name in sorted(mesh.regions):
        idx = mesh.shell_region_index(name)
        reg[idx] = name
    return reg.astype(str)


def jobs(name: str, value: Any, inputs: Mapping[str, Any]) -> list[Job]:
    """The drawing jobs (:class:`flexgage.drawing.Job`) of the figures that show the value
    of stage ``name`` (``mesh``, ``modes``, ``placement``, ``synthesis``), with the report
    stage's ``inputs``; ``[]`` for a stage without figures or without a value. The design run
    submits them to its drawing worker as soon as the value exists
    (:func:`flexgage.pipeline.run_design`); :func:`_compute` collects or draws them."""
    if value is None:
        return []
    dpi = inputs["dpi"]
    here = __name__
    if name == "mesh":
        conn, _, _ = value.mesh.shell_cells()
        regions = _shell_regions(value.mesh, len(conn))
        return [Job("mesh", f"{here}:draw_mesh", (value.mesh.nodes, conn, regions, dpi))]
    if name == "modes":
        out = []
        for k in range(min(inputs["mode_pictures"], value.modal.n_modes)):
            f, label = value.info["frequencies_hz"][k], value.info["mode_labels"][k]
            out.append(Job(f"mode{k + 1:02d}", f"{here}:draw_mode",
                           (k, value.nodes, value.conn, value.shapes[:, :, k], f, label, dpi)))
        return out
    if name == "placement":
        with np.load(value.dir / placement_stage.FIGURE_DATA, allow_pickle=False) as z:
            fd = {k: z[k] for k in z.files}
        return [Job("placement", f"{here}:draw_placement", (fd, value.summary))]
    if name == "synthesis":  # two jobs: the report stage draws the first while the worker
        # draws the second (the PES spectrum: ~0.5 of the ~1.1 s CPU of the three figures)
        return [Job("synthesis", f"{here}:draw_synthesis", (value, dpi, 0, SYNTHESIS_SPLIT)),
                Job("synthesis-2", f"{here}:draw_synthesis", (value, dpi, SYNTHESIS_SPLIT, None))]
    return []


def draw_mesh(nodes: np.ndarray, conn: np.ndarray, regions: np.ndarray, dpi: int) -> list:
    """``[("mesh", png, caption)]``: the plan view of the shell mesh (``nodes`` (N, 3) m,
    ``conn`` (E, 4) node indices, -1 padded, ``regions`` (E,) names)."""
    fig = F.mesh_figure(nodes, conn, regions, "Shell mesh by region (plan view)")
    return [("mesh", png_bytes(fig, dpi=dpi), "The shell mesh in plan view, coloured by region.")]


def draw_mode(k: int, nodes: np.ndarray, conn: np.ndarray, shape: np.ndarray, f: float,
              label: str, dpi: int) -> list:
    """``[("modeNN", png, caption)]``: mode ``k`` (0-based; ``shape`` (N, 6) nodal, ``f`` Hz)."""
    fig = F.mode_shape_figure(nodes, conn, shape, f"mode {k + 1}: {f:.0f} Hz, {label}")
    return [(f"mode{k + 1:02d}", png_bytes(fig, dpi=dpi),
             f"Mode {k + 1} ({f:.1f} Hz, {label}), deformation exaggerated, colour = |u|.")]


def draw_placement(fd: dict[str, np.ndarray], summary: dict) -> list:
    """The placement figures (:func:`placement.figures.figure_pngs`, as ``flexgage place``
    draws them) of the figure data ``fd`` and the placement summary."""
    from placement.figures import figure_pngs

    pngs = figure_pngs(fd, summary)
    return [(name, pngs[name], caption) for name, caption in placement_stage.FIGURES.items()]


#: The synthesis figures ``[:SYNTHESIS_SPLIT]`` are one drawing job, the rest another.
SYNTHESIS_SPLIT = 2


def draw_synthesis(sv, dpi: int, start: int = 0, stop: int | None = None) -> list:
    """The synthesis figures ``[start:stop]`` (:func:`flexgage.figures.synthesis_figures`) of
    ``sv``, a :class:`~flexgage.stages.synthesis_value.SynthesisValue`; the others are built
    (cheap: ~0.02 s each, plain Agg figures) but not drawn."""
    return [(name, png_bytes(fig, dpi=dpi), cap)
            for k, (name, fig, cap) in enumerate(F.synthesis_figures(sv))
            if k >= start and (stop is None or k < stop)]


def _compute(inputs: Mapping[str, Any], upstream: Mapping[str, Any], prog) -> FiguresValue:
    todo = [j for name in ("mesh", "modes", "placement", "synthesis")
            for j in jobs(name, upstream.get(name), inputs)]
    out = FiguresValue()
    for name, png, caption in collect(todo, lambda d, t: prog.update(d, t, "figures")):
        out.png[name] = png
        out.captions[name] = caption
    return out


def _save(value: FiguresValue, d: Path) -> None:
    (d / "figs").mkdir()
    for name, data in value.png.items():
        (d / "figs" / f"{name}.png").write_bytes(data)
    (d / "captions.json").write_text(json_text(value.captions))


def _load(d: Path) -> FiguresValue:
    caps = json.loads((d / "captions.json").read_text())
    png = {p.stem: p.read_bytes() for p in sorted((d / "figs").glob("*.png"))}
    return FiguresValue(png, caps, d)


def _publish(value: FiguresValue, upstream: Mapping[str, Any], rf, options: Mapping[str, Any]) -> None:
    """``figures/NAME.png`` with ``output.figures`` (report.html embeds the figures either
    way: by default they are not stored twice)."""
    if not options["figures"]:
        return
    for name, data in value.png.items():
        rf.write_bytes(f"figures/{name}.png", data)


STAGE = Stage(
    name="report", needs=("mesh",), uses=("modes", "placement", "synthesis"), reads=READS,
    inputs=_inputs, compute=_compute, save=_save, load=_load,
    code=("flexgage.figures", "flexgage.serialize", "flexgage.drawing", "flexgage.stages.placement", "placement.figures",
          "flexgage.stages.synthesis", "flexgage.stages.synthesis_value"),
    publish=_publish, module=__name__,
)
