"""Statistics of a study table: which outputs to show, percentiles, rank correlations,
Sobol' indices and where the best gage lands (the numbers behind ``study.html``, also
written to ``study.json``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .figures import PERCENTILES, numeric
from .sensitivity import rank_correlation, sobol_indices
from .spec import Study

__all__ = ["key_outputs", "percentiles", "correlations", "sobol", "gage_counts", "gage_spread"]

#: Outputs shown first, when present and varying.
PREFERRED = ("f_B1_hz", "f_T1_hz", "f_S1_hz", "pes_sigma_nm", "gage_cost", "phase_margin_deg",
             "f_B2_hz", "f_T2_hz", "f_G1_hz", "gage_theta_deg", "gage_validity",
             "required_resolution", "gain_margin_db", "crossover_hz")


def key_outputs(rows: list[dict[str, Any]], limit: int = 12) -> list[str]:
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


def gage_counts(rows: list[dict[str, Any]], cell_m: float = 0.25e-3) -> list[dict[str, Any]]:
    """How often each gage is the best one, most often first.

    Variants of one mesh are grouped by element, surface and angle. Variants of different
    geometries are different meshes (their element numbers are unrelated), so gages are
    grouped by region, surface, angle and location: element centroids on a ``cell_m`` grid
    (default 0.25 mm, the hinge's element size of the bundled suspension). Each group has
    its elements, count, share and mean centroid (m)."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        if r.get("status") != "ok" or r.get("gage_element") is None:
            continue
        x, y = r.get("gage_x_m"), r.get("gage_y_m")
        where = (r["gage_element"],) if x is None else (round(x / cell_m), round(y / cell_m))
        k = (r.get("gage_region"), r.get("gage_surface"), r.get("gage_theta_deg"), *where)
        groups.setdefault(k, []).append(r)
    n = sum(len(g) for g in groups.values())
    out = []
    for (reg, surf, th, *_), g in groups.items():
        xy = [(r["gage_x_m"], r["gage_y_m"]) for r in g if r.get("gage_x_m") is not None]
        out.append({"elements": sorted({r["gage_element"] for r in g}), "region": reg,
                    "surface": surf, "theta_deg": th, "count": len(g), "share": len(g) / n,
                    "x_m": float(np.mean([p[0] for p in xy])) if xy else None,
                    "y_m": float(np.mean([p[1] for p in xy])) if xy else None})
    out.sort(key=lambda d: (-d["count"], d["elements"], str(d["surface"]), d["theta_deg"] or 0))
    return out


def _spread(xy: np.ndarray, theta_deg: np.ndarray) -> tuple[float, float]:
    """RMS distance from the mean location (m), circular spread of axial angles (deg)."""
    rms = float(np.sqrt(((xy - xy.mean(axis=0)) ** 2).sum(axis=1).mean()))
    a = np.deg2rad(2 * theta_deg)  # a gage direction is an axis: 0 and 180 deg are one
    R = np.hypot(np.cos(a).mean(), np.sin(a).mean())
    return rms, float(np.rad2deg(np.sqrt(max(-2 * np.log(max(R, 1e-12)), 0.0))) / 2)


def gage_spread(rows: list[dict[str, Any]]) -> dict[str, float] | None:
    """Scatter of the best gage over the successful variants: RMS distance of its centroid
    from the mean location (m) and circular standard deviation of its direction (deg); and
    the same with mirror images across y = 0 folded onto y >= 0 ((x, -y, 180 - theta) is the
    mirror image of (x, y, theta): for a symmetric design the two are equally good)."""
    ok = [r for r in rows if r.get("status") == "ok" and r.get("gage_x_m") is not None]
    if len(ok) < 2:
        return None
    xy = np.array([[r["gage_x_m"], r["gage_y_m"]] for r in ok])
    th = np.array([r["gage_theta_deg"] for r in ok], float)
    rms, spread = _spread(xy, th)
    neg = xy[:, 1] < 0
    xy_f, th_f = xy.copy(), th.copy()
    xy_f[neg, 1] *= -1
    th_f[neg] = 180.0 - th_f[neg]
    rms_f, spread_f = _spread(xy_f, th_f)
    return {"rms_distance_m": rms, "theta_spread_deg": spread, "folded_rms_distance_m": rms_f,
            "folded_theta_spread_deg": spread_f, "variants": len(ok)}
