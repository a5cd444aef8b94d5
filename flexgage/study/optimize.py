"""Design optimization: minimize or maximize one output over bounded design keys, with
constraints on other outputs, every evaluated design kept as a row of the study table.

* ``differential_evolution`` -- :func:`scipy.optimize.differential_evolution` with
  ``updating="deferred"``, ``vectorized=True`` and the design's own values as ``x0`` (a
  member of the first population, so the table holds the baseline): each generation's trial
  population is one
  batch of variants run on the study's executor (in parallel, deduplicated by stage key).
  scipy's ``workers=`` map would parallelize the objective only -- it evaluates constraint
  functions member by member outside that map -- whereas the vectorized hook hands the
  constraints the whole population too, so constrained studies run in parallel alike. The
  batch is evaluated once and both the objective and the constraints read its rows.
  Infeasible members are handled by scipy's constraint machinery (Lampinen's rule); a
  failed variant has objective +inf and violates every constraint. No gradient polish (the
  objective of an FE model with remeshing is not smooth at the finite-difference scale).
* ``nelder-mead`` -- :func:`scipy.optimize.minimize` (Nelder-Mead with bounds) from the
  design's values, one variant per evaluation, for smooth objectives and few keys.

Both work in unit coordinates ``u in [0, 1]^d`` of the bounds (log-scaled keys in log),
so that keys of very different magnitude (a 51 um thickness, a 1e-6 m/V weight) are
treated alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .columns import evaluate
from .spec import Study

__all__ = ["run_optimization", "best_row"]


def _unit_to_values(study: Study, u: np.ndarray) -> dict[str, Any]:
    return {p.name: p.from_unit(np.array([min(max(x, 0.0), 1.0)]))[0]
            for p, x in zip(study.parameters, u)}


def _values_to_unit(study: Study) -> np.ndarray:
    """The design's own values in unit coordinates (clipped into the bounds)."""
    out = []
    for p in study.parameters:
        lo, hi = p.bounds
        x = min(max(float(p.key.nominal), lo), hi)
        out.append((math.log(x / lo) / math.log(hi / lo)) if p.log else (x - lo) / (hi - lo))
    return np.array(out)


def objective_value(study: Study, row: dict[str, Any]) -> float:
    """The objective of a row, as a quantity to minimize (+inf for a failed variant)."""
    if row.get("status") != "ok":
        return math.inf
    v = evaluate(study.options["objective"], row)
    if not math.isfinite(v):
        return math.inf
    return -v if study.options["sense"] == "maximize" else v


def feasible(study: Study, row: dict[str, Any]) -> bool:
    return row.get("status") == "ok" and all(
        c.violation(evaluate(c.output, row)) == 0 for c in study.constraints)


def run_optimization(study: Study, evaluate_batch: Callable[[list[dict], dict], list[dict]]
                     ) -> dict[str, Any]:
    """Run the optimizer; ``evaluate_batch(values, tags)`` runs a batch of variants (input
    values by dotted key; ``tags`` the generation) and returns their rows.

    Returns
    -------
    dict
        ``history`` (per evaluation: objective as defined by ``sense``, feasible, best so
        far), ``message`` and ``iterations`` of the optimizer.
    """
    opts = study.options
    d = len(study.parameters)
    memo: dict[bytes, dict[str, Any]] = {}
    generation = [0]

    def rows_for(U: np.ndarray) -> list[dict[str, Any]]:
        """Rows for unit points U (S, d), evaluating the ones not seen yet as one batch."""
        U = np.clip(np.atleast_2d(U), 0.0, 1.0)
        new = []
        for u in U:
            k = u.tobytes()
            if k not in memo and k not in {n.tobytes() for n in new}:
                new.append(u)
        if new:
            rows = evaluate_batch([_unit_to_values(study, u) for u in new],
                                  {"generation": generation[0]})
            for u, r in zip(new, rows):
                memo[u.tobytes()] = r
            generation[0] += 1
        return [memo[u.tobytes()] for u in U]

    from scipy import optimize

    if study.method == "differential_evolution":
        def energies(X: np.ndarray) -> np.ndarray:  # X (d, S) -> (S,)
            return np.array([objective_value(study, r) for r in rows_for(X.T)])

        cons = []
        for c in study.constraints:
            def fun(X: np.ndarray, c=c) -> np.ndarray:
                X = X.reshape(d, -1)
                bad = math.inf if c.max is not None else -math.inf
                vals = [evaluate(c.output, r) if r.get("status") == "ok" else bad
                        for r in rows_for(X.T)]
                return np.atleast_2d([v if math.isfinite(v) else bad for v in vals])

            cons.append(optimize.NonlinearConstraint(
                fun, -np.inf if c.min is None else c.min, np.inf if c.max is None else c.max))
        res = optimize.differential_evolution(
            energies, [(0.0, 1.0)] * d, maxiter=opts["maxiter"], popsize=opts["popsize"],
            tol=opts["tol"], rng=opts["seed"], polish=False, updating="deferred",
            vectorized=True, constraints=cons or (), init="latinhypercube",
            x0=_values_to_unit(study))  # the design itself is a member of the first population
    else:
        x0 = _values_to_unit(study)
        simplex = np.vstack([x0] + [x0 + np.where(np.arange(d) == i, 0.1 if x0[i] <= 0.9 else -0.1, 0.0)
                                    for i in range(d)])
        f0 = objective_value(study, rows_for(x0)[0])
        res = optimize.minimize(
            lambda u: objective_value(study, rows_for(u)[0]), x0, method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * d,
            options={"maxiter": opts["maxiter"], "maxfev": opts["max_evaluations"],
                     "initial_simplex": simplex, "xatol": opts["tol"],
                     "fatol": opts["tol"] * abs(f0) if math.isfinite(f0) else opts["tol"]})
    return {"message": str(res.message), "iterations": int(getattr(res, "nit", 0)),
            "success": bool(res.success)}


def best_row(study: Study, rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The best feasible evaluated design (the first of equals), or None."""
    best, best_v = None, math.inf
    for r in rows:
        if feasible(study, r):
            v = objective_value(study, r)
            if v < best_v:
                best, best_v = r, v
    return best


def history(study: Study, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per evaluated design: its objective (in the study's sense), feasibility and the best
    feasible objective so far."""
    out, best = [], math.inf
    for r in rows:
        f = objective_value(study, r)
        ok = feasible(study, r)
        if ok:
            best = min(best, f)
        sign = -1.0 if study.options["sense"] == "maximize" else 1.0
        out.append({"variant": r["variant"], "generation": r.get("generation"),
                    "objective": sign * f if math.isfinite(f) else None, "feasible": ok,
                    "best": sign * best if math.isfinite(best) else None})
    return out
