"""Byte-stable serialization of results: deterministic JSON and reproducible PNG figures.

Figures are rendered with the Agg canvas (no pyplot state) and saved as PNG without
metadata, with a fixed SVG hash salt, so that a rerun of the same input produces
byte-identical files (the results folder, :mod:`flexgage.outputs`, relies on it: an
unchanged rerun rewrites nothing the user could tell apart).
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["RC", "figure", "json_text", "png_bytes"]

#: rcParams that make matplotlib output reproducible and the figures uniform.
RC = {
    "svg.hashsalt": "flexgage",
    "svg.fonttype": "path",
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "figure.dpi": 100,
}


def json_text(obj: Any) -> str:
    """Deterministic, human-readable JSON (sorted keys, numpy values converted).

    >>> json_text({"b": np.float64(1.5), "a": np.arange(2)})
    '{\\n  "a": [\\n    0,\\n    1\\n  ],\\n  "b": 1.5\\n}\\n'
    """
    return json.dumps(_finite(obj), indent=2, sort_keys=True, default=_json_default,
                      allow_nan=False) + "\n"


def _finite(obj: Any) -> Any:
    """NaN/inf -> None (JSON has no such numbers), recursively.

    >>> _finite({"a": [1.0, float("nan")], "b": np.array([np.inf])})
    {'a': [1.0, None], 'b': [None]}
    """
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return obj


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def figure(width: float = 6.4, height: float = 4.0,
           margins: tuple[float, float, float, float, float] | None = None, rows: int = 1):
    """A new matplotlib Figure on an Agg canvas (no pyplot, no global state), ``width`` x
    ``height`` inches, laid out by matplotlib's constrained layout; or, with ``margins``
    ``(left, right, bottom, top, gap)`` in inches (``gap`` between the ``rows`` of a subplot
    grid), with those fixed margins (no layout
    engine: it was half the drawing time of a two-row figure with log axes, 0.58 -> 0.19 s
    CPU for the Bode plot; the figures that use it are checked for clipping by
    ``tests/app/test_app_figures_layout.py``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if margins is None:
        fig = Figure(figsize=(width, height), layout="constrained")
    else:
        left, right, bottom, top, gap = margins
        fig = Figure(figsize=(width, height))
        axes_h = (height - bottom - top - (rows - 1) * gap) / rows  # inches per row
        fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                            top=1 - top / height, hspace=gap / axes_h)
    FigureCanvasAgg(fig)
    return fig


def png_bytes(fig, dpi: int = 100) -> bytes:
    """Render ``fig`` to PNG bytes deterministically (no Software/date metadata), its
    log-axis labels in plain text (:func:`placement.figures.plain_log_ticks`: mathtext
    labels were most of the drawing time of the Bode, sensitivity and PES figures)."""
    import matplotlib

    from placement.figures import plain_log_ticks

    plain_log_ticks(fig)

    buf = io.BytesIO()
    with matplotlib.rc_context(RC):
        fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()
