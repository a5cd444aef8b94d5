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
from ..serialize import json_text, png_bytes
from . import placement as placement_stage
from .base import DesignView, Stage

__all__ = ["STAGE", "FiguresValue"]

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


def _compute(inputs: Mapping[str, Any], upstream: Mapping[str, Any], prog) -> FiguresValue:
    out = FiguresValue()

    def add(name: str, fig, caption: str) -> None:
        out.png[name] = fig if isinstance(fig, bytes) else png_bytes(fig, dpi=inputs["dpi"])
        out.captions[name] = caption

    mv = upstream["mesh"]
    conn, _, _ = mv.mesh.shell_cells()
    regions = _shell_regions(mv.mesh, len(conn))
    add("mesh", F.mesh_figure(mv.mesh.nodes, conn, regions, "Shell mesh by region (plan view)"),
        "The shell mesh in plan view, coloured by region.")
    modes = upstream.get("modes")
    if modes is not None:
        n_pic = min(inputs["mode_pictures"], modes.modal.n_modes)
        for k in range(n_pic):
            prog.update(k, n_pic, "mode pictures")
            f = modes.info["frequencies_hz"][k]
            label = modes.info["mode_labels"][k]
            add(f"mode{k + 1:02d}",
                F.mode_shape_figure(modes.nodes, modes.conn, modes.shapes[:, :, k],
                                    f"mode {k + 1}: {f:.0f} Hz, {label}"),
                f"Mode {k + 1} ({f:.1f} Hz, {label}), deformation exaggerated, colour = |u|.")
        prog.update(n_pic, n_pic, "mode pictures")
    if upstream.get("placement") is not None:
        for name, fig, cap in placement_stage.figures(upstream["placement"]):
            add(name, fig, cap)
    if upstream.get("synthesis") is not None:
        for name, fig, cap in F.synthesis_figures(upstream["synthesis"]):
            add(name, fig, cap)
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
    for name, data in value.png.items():
        rf.write_bytes(f"figures/{name}.png", data)


STAGE = Stage(
    name="report", needs=("mesh",), uses=("modes", "placement", "synthesis"), reads=READS,
    inputs=_inputs, compute=_compute, save=_save, load=_load,
    code=("flexgage.figures", "flexgage.serialize", "flexgage.stages.placement", "placement.report",
          "flexgage.stages.synthesis", "flexgage.stages.synthesis_value"),
    publish=_publish, module=__name__,
)
