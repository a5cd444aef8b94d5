"""Return type of the LTI synthesis functions (:func:`synthesis.h2syn`, :func:`synthesis.hinfsyn`
and their LMI routes).

``SynthesisResult`` is a ``NamedTuple`` ``(K, CL, gamma, info)``, so python-control's idiom
``K, CL, gam, rcond = hinfsyn(P, nmeas, ncon)`` unpacks it (the fourth item is a
:class:`SynthesisInfo` here, the diagnostic record of the run, instead of python-control's
reciprocal condition numbers), and ``result.K`` / ``result.gamma`` read by name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import control as ct

__all__ = ["SynthesisInfo", "SynthesisResult"]


@dataclass(frozen=True)
class SynthesisInfo:
    """How a controller was obtained and how its norm was checked.

    Attributes
    ----------
    method : str
        ``"riccati"`` or ``"lmi"`` (the route that produced ``K``).
    norm : str
        ``"h2"`` or ``"hinf"``.
    gamma_verified : float
        The closed-loop norm recomputed independently of the synthesis formulas
        (:func:`synthesis.analysis.h2norm` / :func:`synthesis.analysis.hinfnorm`) in the
        plant's units; ``nan`` when verification was switched off.
    gamma_bound : float or None
        H∞ only: the level at which the central controller was built (the bisection's upper
        bracket). ``gamma = max(gamma_bound, gamma_verified)``.
    gamma_lower : float or None
        H∞ only: the largest level the existence test declared infeasible (a lower bound of
        the optimum as far as the numerical oracle can tell), ``None`` if never bracketed.
    iterations : int
        Number of existence tests (H∞) or 1 (H2).
    epsilon : float
        Regularization added to make a singular problem regular (0: none was needed).
    notes : tuple of str
        Human-readable record of what the numerics had to do (fallbacks, relaxations,
        regularization continuation), empty for a clean run.
    """

    method: str
    norm: str
    gamma_verified: float
    gamma_bound: float | None = None
    gamma_lower: float | None = None
    iterations: int = 1
    epsilon: float = 0.0
    notes: tuple[str, ...] = field(default_factory=tuple)


class SynthesisResult(NamedTuple):
    """``(K, CL, gamma, info)``: controller ``u = K y``, closed loop ``w -> z``, its norm, and
    the :class:`SynthesisInfo` record."""

    K: ct.StateSpace
    CL: ct.StateSpace
    gamma: float
    info: SynthesisInfo
