"""The points of a study: grids, space-filling samples, tolerance distributions and the
Saltelli design for Sobol indices.

Every random choice goes through a seeded :class:`numpy.random.Generator`, so the same
study file gives the same points on every machine.

>>> grid_axis({"linspace": [1.0, 2.0, 3]})
[1.0, 1.5, 2.0]
>>> grid_axis({"logspace": [-7, -5, 3]})
[1e-07, 1e-06, 1e-05]
>>> combine([[1, 2], ["a", "b"]], "product")
[(1, 'a'), (1, 'b'), (2, 'a'), (2, 'b')]
>>> unit_samples("sobol", 4, 2, seed=0).shape
(4, 2)
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["grid_axis", "combine", "unit_samples", "scale_unit", "Distribution",
           "saltelli_blocks", "SAMPLERS"]

#: Unit-hypercube samplers: name -> description.
SAMPLERS = {
    "random": "independent uniform draws (plain Monte Carlo)",
    "lhs": "Latin hypercube (scipy.stats.qmc.LatinHypercube)",
    "sobol": "scrambled Sobol' sequence (scipy.stats.qmc.Sobol; n a power of 2)",
    "halton": "scrambled Halton sequence (scipy.stats.qmc.Halton)",
}


def grid_axis(spec: dict[str, Any]) -> list[Any]:
    """The values of one grid axis from exactly one of ``values = [...]``,
    ``linspace = [start, stop, n]``, ``logspace = [start_exp, stop_exp, n]`` (base-10
    exponents, as in numpy and MATLAB) or ``geomspace = [start, stop, n]`` (end values).
    The caller has checked the spec's shape."""
    if "values" in spec:
        return list(spec["values"])
    for name, fn in (("linspace", np.linspace), ("logspace", np.logspace),
                     ("geomspace", np.geomspace)):
        if name in spec:
            a, b, n = spec[name]
            return [float(x) for x in fn(a, b, int(n))]
    raise KeyError("no grid axis")  # pragma: no cover - spec checked by the caller


def combine(axes: list[list[Any]], how: str) -> list[tuple[Any, ...]]:
    """Full factorial (``"product"``, the last axis varies fastest) or ``"zip"`` (the
    i-th value of every axis together; the axes have equal lengths)."""
    if how == "zip":
        return list(zip(*axes))
    return list(itertools.product(*axes))


def unit_samples(method: str, n: int, d: int, seed: int) -> np.ndarray:
    """``(n, d)`` points in the unit hypercube [0, 1)^d.

    Parameters
    ----------
    method : str
        A key of :data:`SAMPLERS`.
    n, d : int
        Number of points and dimensions (``n`` a power of 2 for ``"sobol"``, which keeps
        the sequence's balance properties).
    seed : int
        Seed of the generator (scrambling of the QMC sequences, the random draws).
    """
    rng = np.random.default_rng(seed)
    if method == "random":
        return rng.random((n, d))
    from scipy.stats import qmc

    if method == "lhs":
        return qmc.LatinHypercube(d, rng=rng).random(n)
    if method == "sobol":
        m = int(n).bit_length() - 1
        if 2**m != n:
            raise ValueError(f"n = {n}: a Sobol' sample needs a power of 2")
        return qmc.Sobol(d, scramble=True, rng=rng).random_base2(m)
    if method == "halton":
        return qmc.Halton(d, scramble=True, rng=rng).random(n)
    raise ValueError(f"unknown sampler {method!r}")


def scale_unit(u: np.ndarray, low: float, high: float, log: bool = False) -> np.ndarray:
    """Map unit samples ``u`` to ``[low, high]``, uniformly or log-uniformly."""
    if log:
        return np.exp(np.log(low) + u * (np.log(high) - np.log(low)))
    return low + u * (high - low)


@dataclass(frozen=True)
class Distribution:
    """A tolerance distribution of one input.

    ``kind`` is ``"normal"`` (``mean``, ``std``), ``"uniform"`` (``low``, ``high``) or
    ``"truncnorm"`` (a normal of ``mean``, ``std`` truncated to ``[low, high]``). Samples are
    drawn by the inverse CDF of unit samples, so every sampler of :data:`SAMPLERS` applies.
    """

    kind: str
    mean: float = 0.0
    std: float = 0.0
    low: float = -np.inf
    high: float = np.inf

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Quantiles of the unit samples ``u`` (the inverse CDF)."""
        from scipy import stats

        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        if self.kind == "normal":
            return stats.norm.ppf(u, loc=self.mean, scale=self.std)
        a, b = (self.low - self.mean) / self.std, (self.high - self.mean) / self.std
        return stats.truncnorm.ppf(u, a, b, loc=self.mean, scale=self.std)

    def support(self) -> tuple[float, float]:
        """The interval holding every sample (infinite ends for the normal)."""
        if self.kind == "normal":
            return (-np.inf, np.inf)
        return (self.low, self.high)

    def describe(self) -> str:
        if self.kind == "normal":
            return f"N({self.mean:.6g}, {self.std:.4g}²)"
        if self.kind == "uniform":
            return f"U[{self.low:.6g}, {self.high:.6g}]"
        return f"N({self.mean:.6g}, {self.std:.4g}²) truncated to [{self.low:.6g}, {self.high:.6g}]"


def saltelli_blocks(u2: np.ndarray) -> tuple[np.ndarray, list[str], np.ndarray]:
    """The Saltelli design from ``(n, 2d)`` unit samples.

    ``A = u2[:, :d]``, ``B = u2[:, d:]`` and ``AB_i`` = A with column i taken from B
    (Saltelli et al. 2010, Comput. Phys. Commun. 181, sec. 3). Returns the ``(n (d + 2), d)``
    points ordered base sample by base sample (A_j, B_j, AB_1j, ..., AB_dj), the block name
    of each point (``"A"``, ``"B"``, ``"AB1"``...) and its base-sample index j.
    """
    n, d2 = u2.shape
    d = d2 // 2
    A, B = u2[:, :d], u2[:, d:]
    rows, names, base = [], [], []
    for j in range(n):
        rows += [A[j], B[j]]
        names += ["A", "B"]
        for i in range(d):
            ab = A[j].copy()
            ab[i] = B[j, i]
            rows.append(ab)
            names.append(f"AB{i + 1}")
        base += [j] * (d + 2)
    return np.array(rows), names, np.array(base)
