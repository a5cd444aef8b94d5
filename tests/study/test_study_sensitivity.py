"""Sensitivity estimators against closed forms: Sobol' indices of the Ishigami function
(Ishigami & Homma 1990; analytic indices e.g. in Saltelli et al. 2010 sec. 4) and Spearman's
rho against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import spearmanr

from flexgage.study.sampling import saltelli_blocks, unit_samples
from flexgage.study.sensitivity import rank_correlation, sobol_indices

A, B = 7.0, 0.1


def ishigami(x: np.ndarray) -> np.ndarray:
    return np.sin(x[:, 0]) + A * np.sin(x[:, 1]) ** 2 + B * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices() -> tuple[np.ndarray, np.ndarray]:
    v = A**2 / 8 + B * np.pi**4 / 5 + B**2 * np.pi**8 / 18 + 0.5
    v1 = 0.5 * (1 + B * np.pi**4 / 5) ** 2
    v2 = A**2 / 8
    v13 = B**2 * np.pi**8 * (1 / 18 - 1 / 50)
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def _design(n: int, seed: int):
    X, blocks, base = saltelli_blocks(unit_samples("sobol", n, 6, seed=seed))
    return -np.pi + 2 * np.pi * X, blocks, base


def test_sobol_indices_of_ishigami_match_the_analytic_values():
    x, blocks, base = _design(4096, seed=3)
    s = sobol_indices(blocks, base, ishigami(x), 3, n_boot=100, seed=0)
    s1, st = ishigami_indices()
    # Sobol' QMC with N = 4096 base samples: the estimators' error is ~1e-2 (Saltelli 2010,
    # Fig. 1 shows ~5e-3..2e-2 at this N for the Ishigami function).
    assert np.allclose(s.first, s1, atol=0.03), (s.first, s1)
    assert np.allclose(s.total, st, atol=0.03), (s.total, st)
    # the 95 % bootstrap intervals hold the true values and are narrow
    assert np.all((s.first_ci[:, 0] - 0.02 <= s1) & (s1 <= s.first_ci[:, 1] + 0.02))
    assert np.all(s.total_ci[:, 1] - s.total_ci[:, 0] < 0.1)
    assert s.n_used.tolist() == [4096] * 3


def test_sobol_indices_drop_failed_base_samples_per_input():
    x, blocks, base = _design(1024, seed=5)
    y = ishigami(x)
    y[::37] = np.nan  # failed variants scattered over the blocks
    s = sobol_indices(blocks, base, y, 3, n_boot=20)
    s1, st = ishigami_indices()
    assert np.all(s.n_used < 1024) and np.all(s.n_used > 900)
    assert np.allclose(s.first, s1, atol=0.07) and np.allclose(s.total, st, atol=0.07)


def test_rank_correlation_matches_scipy_and_handles_gaps():
    rng = np.random.default_rng(0)
    x = rng.random(50)
    y = np.exp(3 * x) + 0.3 * rng.random(50)
    assert rank_correlation(x, y) == pytest.approx(spearmanr(x, y).statistic, abs=1e-12)
    y[[3, 7]] = np.nan
    ok = np.isfinite(y)
    assert rank_correlation(x, y) == pytest.approx(spearmanr(x[ok], y[ok]).statistic, abs=1e-12)
    assert np.isnan(rank_correlation(x, np.ones(50)))
