"""Figures of ``study.html``, drawn from the study table (matplotlib Agg, see
:mod:`flexgage.outputs`): outputs against inputs, Monte Carlo histograms with percentiles,
Sobol' indices, where the best gage lands, and the optimizer's convergence.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..figures import _polys
from ..serialize import figure

__all__ = ["PERCENTILES", "numeric", "response_figure", "histogram_figure", "sobol_figure",
           "gage_map_figure", "convergence_figure", "label"]

#: Percentiles reported for Monte Carlo outputs.
PERCENTILES = (1, 5, 50, 95, 99)


def numeric(rows: list[dict[str, Any]], col: str) -> np.ndarray:
    """Column ``col`` as floats (NaN where missing or not a number)."""
    out = np.full(len(rows), np.nan)
    for i, r in enumerate(rows):
        v = r.get(col)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and v is not None:
            out[i] = float(v)
    return out


def label(col: str) -> str:
    """Axis label of a column: SI lengths in the names are shown as they are."""
    return col.replace("geometry.suspension.", "").replace("_", " ")


def _grid_of(n: int) -> tuple[int, int]:
    cols = min(n, 3)
    return math.ceil(n / cols), cols


def response_figure(rows: list[dict[str, Any]], inputs: list[str], output: str,
                    lines: bool = False):
    """``output`` against each input: one panel per input. ``lines`` (grids): one line per
    combination of the other inputs, sorted along the panel's input."""
    nr, nc = _grid_of(len(inputs))
    fig = figure(3.3 * nc, 2.6 * nr)
    y = numeric(rows, output)
    for k, name in enumerate(inputs):
        ax = fig.add_subplot(nr, nc, k + 1)
        x = numeric(rows, name)
        ok = np.isfinite(x) & np.isfinite(y)
        if lines and len(inputs) > 1:
            others = [c for c in inputs if c != name]
            groups: dict[tuple, list[int]] = {}
            for i in np.flatnonzero(ok):
                groups.setdefault(tuple(rows[i].get(c) for c in others), []).append(i)
            for g, idx in sorted(groups.items(), key=lambda t: str(t[0]))[:10]:
                idx = sorted(idx, key=lambda i: x[i])
                ax.plot(x[idx], y[idx], "o-", ms=3, lw=1,
                        label=", ".join(f"{label(c)}={v:.3g}" if isinstance(v, float) else f"{label(c)}={v}"
                                        for c, v in zip(others, g)))
            if len(groups) <= 6:
                ax.legend(fontsize=6)
        elif lines:
            idx = np.flatnonzero(ok)
            idx = idx[np.argsort(x[idx])]
            ax.plot(x[idx], y[idx], "o-", ms=3, lw=1)
        else:
            ax.plot(x[ok], y[ok], "o", ms=3, alpha=0.7)
        if (x[ok] > 0).all() and ok.sum() > 1 and x[ok].max() / max(x[ok].min(), 1e-300) > 50:
            ax.set_xscale("log")
        ax.set_xlabel(label(name))
        ax.set_ylabel(label(output))
    fig.suptitle(f"{label(output)} against the inputs")
    return fig


def histogram_figure(rows: list[dict[str, Any]], output: str):
    """Histogram of ``output`` over the successful variants with P1, P50 and P99 marked."""
    y = numeric(rows, output)
    y = y[np.isfinite(y)]
    fig = figure(3.6, 2.6)
    ax = fig.add_subplot()
    if y.size:
        ax.hist(y, bins=max(5, min(30, int(np.sqrt(y.size)) + 1)), color="#5b8db8", edgecolor="white")
        for p, style in zip((1, 50, 99), (":", "-", ":")):
            ax.axvline(np.percentile(y, p), color="k", ls=style, lw=1, label=f"P{p}")
        ax.legend(fontsize=7)
    ax.set_xlabel(label(output))
    ax.set_ylabel("variants")
    ax.set_title(f"{label(output)} (n = {y.size})")
    return fig


def sobol_figure(inputs: list[str], output: str, first: np.ndarray, total: np.ndarray,
                 first_ci: np.ndarray, total_ci: np.ndarray):
    """First-order and total Sobol' indices of ``output`` with 95 % intervals."""
    fig = figure(max(3.6, 1.1 * len(inputs) + 1.5), 2.8)
    ax = fig.add_subplot()
    x = np.arange(len(inputs))
    for off, val, ci, name in ((-0.18, first, first_ci, "first order S_i"),
                               (0.18, total, total_ci, "total S_Ti")):
        err = np.abs(np.vstack([val - ci[:, 0], ci[:, 1] - val]))
        ax.bar(x + off, np.nan_to_num(val), 0.34, yerr=np.nan_to_num(err), capsize=3, label=name)
    ax.set_xticks(x, [label(n) for n in inputs], rotation=20, fontsize=7)
    ax.set_ylim(min(0.0, float(np.nanmin(first)) - 0.05) if np.isfinite(first).any() else 0, 1.05)
    ax.set_ylabel("index")
    ax.set_title(f"Sobol' indices of {label(output)}")
    ax.legend(fontsize=7)
    return fig


def gage_map_figure(nodes: np.ndarray, conn: np.ndarray, xy: np.ndarray, counts: np.ndarray,
                    names: list[str]):
    """Plan view of a variant's mesh with the best-gage locations of all variants: marker
    area proportional to how often each location is best.

    ``xy`` (k, 2) m, ``counts`` (k,), ``names`` (k,) labels of the locations."""
    from matplotlib.collections import PolyCollection

    fig = figure(7.0, 3.0)
    ax = fig.add_subplot()
    polys = [p[:, :2] * 1e3 for p in _polys(nodes, conn)]
    ax.add_collection(PolyCollection(polys, facecolors="0.9", edgecolors="0.65", linewidths=0.05))
    if len(xy):
        share = counts / counts.sum()
        sc = ax.scatter(xy[:, 0] * 1e3, xy[:, 1] * 1e3, s=30 + 400 * share, c=share * 100,
                        cmap="plasma", edgecolors="k", linewidths=0.5, zorder=3)
        cb = fig.colorbar(sc, ax=ax, shrink=0.9)
        cb.set_label("variants with the best gage here (%)")
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("where the best gage lands across the variants")
    ax.grid(False)
    return fig


def convergence_figure(hist: list[dict[str, Any]], objective: str):
    """Objective of every evaluated design (feasible: filled) and the best feasible so far."""
    fig = figure(6.0, 3.0)
    ax = fig.add_subplot()
    i = np.arange(len(hist))
    f = np.array([np.nan if h["objective"] is None else h["objective"] for h in hist])
    feas = np.array([h["feasible"] for h in hist], bool)
    best = np.array([np.nan if h["best"] is None else h["best"] for h in hist])
    ax.plot(i[feas], f[feas], "o", ms=3, color="#2a6f97", label="feasible")
    ax.plot(i[~feas], f[~feas], "x", ms=4, color="#c0392b", label="infeasible")
    ax.plot(i, best, "-", color="k", lw=1.2, label="best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel(objective)
    ax.set_title("optimization history")
    ax.legend(fontsize=7)
    return fig
