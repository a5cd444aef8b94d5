"""Statistics of a study table: which outputs to show, percentiles, rank correlations,
Sobol' indices and where the best gage lands (the numbers behind ``study.html``, also
written to ``study.json``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .figures import PERCENTILES, numeric
from .sensitivity import rank_correlation, sobol_indices
from .spec import Study

__all__ = ["key_outputs", "percentiles", "correlations", "sobol", "gage_counts"]

#: Outputs shown first, when present and varying.
PREFERRED = ("f_B1_hz", "f_T1_hz", "f_S1_hz", "f_B2_hz", "f_T2_hz", "f_G1_hz", "gage_cost",
             "gage_theta_deg", "gage_validity", "required_resolution", "pes_sigma_nm",
             "phase_margin_deg", "gain_margin_db", "crossover_hz")


def key_outputs(rows: list[dict[str, Any]], limit: int = 8) -> list[str]:
    """Numeric outputs that vary across the successful variants, preferred ones first."""
    ok = [r for r in rows if r.get("status") == "ok"]
    cands = list(PREFERRED)
    if not any(c.startswith("f_") and any(c in r for r in ok) for c in PREFERRED):
        cands = [f"f{i}_hz" for i in range(1, 7)] + cands
    out = []
    for c in cands:
        y = numeric(ok, c)
        y = y[np.isfinite(y)]
        if y.size >= 2 and np.ptp(y) > 0:
            out.append(c)
    return out[:limit]


def percentiles(rows: list[dict[str, Any]], outputs: list[str]) -> list[dict[str, Any]]:
    """Per output: n, mean, std, min, P1, P5, P50, P95, P99, max over successful variants."""
    out = []
    for c in outputs:
        y = numeric(rows, c)
        y = y[np.isfinite(y)]
        if not y.size:
            continue
        p = np.percentile(y, PERCENTILES)
        out.append({"output": c, "n": int(y.size), "mean": float(y.mean()),
                    "std": float(y.std(ddof=1)) if y.size > 1 else 0.0, "min": float(y.min()),
                    **{f"P{q}": float(v) for q, v in zip(PERCENTILES, p)}, "max": float(y.max())})
    return out


def correlations(rows: list[dict[str, Any]], inputs: list[str], outputs: list[str]
                 ) -> dict[str, dict[str, float]]:
    """Spearman's rho of each output (key) with each input."""
    return {o: {i: rank_correlation(numeric(rows, i), numeric(rows, o)) for i in inputs}
            for o in outputs}


def sobol(study: Study, rows: list[dict[str, Any]], outputs: list[str]) -> dict[str, dict]:
    """Sobol' indices per output from a Saltelli design (empty otherwise)."""
    if not (study.kind == "sample" and study.options["sobol_indices"]):
        return {}
    blocks = [r["block"] for r in rows]
    base = np.array([r["base"] for r in rows])
    out = {}
    for o in outputs:
        y = numeric(rows, o)
        y[[r["status"] != "ok" for r in rows]] = np.nan
        s = sobol_indices(blocks, base, y, len(study.parameters), seed=study.options["seed"])
        out[o] = {"first": s.first.tolist(), "total": s.total.tolist(),
                  "first_ci": s.first_ci.tolist(), "total_ci": s.total_ci.tolist(),
                  "n_used": s.n_used.tolist()}
    return out


def gage_counts(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """How often each gage (element, region, surface, angle) is the best one, most often
    first; with the mean centroid of its element (m)."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        if r.get("status") == "ok" and r.get("gage_element") is not None:
            k = (r["gage_element"], r.get("gage_region"), r.get("gage_surface"), r.get("gage_theta_deg"))
            groups.setdefault(k, []).append(r)
    n = sum(len(g) for g in groups.values())
    out = []
    for (el, reg, surf, th), g in groups.items():
        xy = [(r.get("gage_x_m"), r.get("gage_y_m")) for r in g if r.get("gage_x_m") is not None]
        out.append({"element": el, "region": reg, "surface": surf, "theta_deg": th,
                    "count": len(g), "share": len(g) / n,
                    "x_m": float(np.mean([p[0] for p in xy])) if xy else None,
                    "y_m": float(np.mean([p[1] for p in xy])) if xy else None})
    out.sort(key=lambda d: (-d["count"], d["element"], str(d["surface"]), d["theta_deg"] or 0))
    return out
