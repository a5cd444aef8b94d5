"""Sensitivity of study outputs to their inputs: rank correlation and Sobol' indices.

* :func:`rank_correlation` -- Spearman's rho of each output with each input over the
  successful variants (monotonic dependence; any sample).
* :func:`sobol_indices` -- first-order ``S_i`` and total ``S_Ti`` Sobol' indices from the
  Saltelli design (:func:`~flexgage.study.sampling.saltelli_blocks`) with the estimators of
  Saltelli et al. (2010), "Variance based sensitivity analysis of model output",
  Comput. Phys. Commun. 181, 259-270, Table 2:

  - (b)  ``V S_i  = 1/N sum_j f(B)_j (f(AB_i)_j - f(A)_j)``            (Saltelli 2010)
  - (f)  ``V S_Ti = 1/(2N) sum_j (f(A)_j - f(AB_i)_j)^2``              (Jansen 1999)

  with ``V`` the variance of ``f`` over the A and B points; 95 % confidence intervals by
  bootstrap over the base samples j. Written here rather than taken from SALib: the two
  estimators are a few lines, and a base sample whose variant failed is dropped per input
  (SALib needs every model run).

Checked against the Ishigami function's analytic indices (tests/study/test_sensitivity.py).
"""

from __future__ import annotations

import numpy as np

__all__ = ["rank_correlation", "sobol_indices", "SobolIndices"]


def rank_correlation(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation of ``x`` and ``y`` (n,), NaN pairs dropped; NaN when
    fewer than 3 pairs remain or either is constant."""
    from scipy.stats import spearmanr

    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return float("nan")
    return float(spearmanr(x[ok], y[ok]).statistic)


class SobolIndices:
    """First-order and total indices of one output.

    Attributes
    ----------
    first, total : (d,) float
        ``S_i`` and ``S_Ti``.
    first_ci, total_ci : (d, 2) float
        95 % bootstrap intervals.
    n_used : (d,) int
        Base samples used for each input (those whose A, B and AB_i variants succeeded).
    """

    def __init__(self, first, total, first_ci, total_ci, n_used) -> None:
        self.first, self.total = first, total
        self.first_ci, self.total_ci, self.n_used = first_ci, total_ci, n_used


def _estimates(fa: np.ndarray, fb: np.ndarray, fab: np.ndarray) -> tuple[float, float]:
    """(S_i, S_Ti) from matched (N,) arrays, eqs. (b) and (f) of Saltelli 2010 Table 2."""
    v = np.var(np.concatenate([fa, fb]))
    if not v > 0:
        return float("nan"), float("nan")
    s1 = np.mean(fb * (fab - fa)) / v
    st = 0.5 * np.mean((fa - fab) ** 2) / v
    return float(s1), float(st)


def sobol_indices(block: list[str], base: np.ndarray, y: np.ndarray, d: int,
                  n_boot: int = 200, seed: int = 0) -> SobolIndices:
    """Sobol' indices of output ``y`` from a Saltelli design.

    Parameters
    ----------
    block : list of str, length n (d + 2)
        ``"A"``, ``"B"`` or ``"AB<i>"`` (1-based i) for each variant.
    base : (n (d + 2),) int
        Base-sample index j of each variant.
    y : (n (d + 2),) float
        The output, NaN where the variant failed.
    d : int
        Number of inputs.
    n_boot : int
        Bootstrap resamples for the 95 % intervals.
    seed : int
        Seed of the bootstrap.
    """
    y = np.asarray(y, float)
    base = np.asarray(base)
    n = int(base.max()) + 1 if base.size else 0
    table = np.full((n, d + 2), np.nan)
    col = {"A": 0, "B": 1, **{f"AB{i + 1}": i + 2 for i in range(d)}}
    for b, j, v in zip(block, base, y):
        table[j, col[b]] = v
    first, total = np.full(d, np.nan), np.full(d, np.nan)
    first_ci, total_ci = np.full((d, 2), np.nan), np.full((d, 2), np.nan)
    n_used = np.zeros(d, int)
    rng = np.random.default_rng(seed)
    for i in range(d):
        t = table[:, [0, 1, i + 2]]
        t = t[np.all(np.isfinite(t), axis=1)]
        n_used[i] = len(t)
        if len(t) < 3:
            continue
        first[i], total[i] = _estimates(t[:, 0], t[:, 1], t[:, 2])
        boots = np.array([_estimates(*t[rng.integers(0, len(t), len(t))].T) for _ in range(n_boot)])
        boots = boots[np.all(np.isfinite(boots), axis=1)]
        if len(boots):
            first_ci[i] = np.percentile(boots[:, 0], [2.5, 97.5])
            total_ci[i] = np.percentile(boots[:, 1], [2.5, 97.5])
    return SobolIndices(first, total, first_ci, total_ci, n_used)
