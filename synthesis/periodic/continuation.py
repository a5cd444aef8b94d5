"""Range continuation of the guaranteed-cost synthesis (Conway & Horowitz steps 1–6).

The D-K-like alternation of :func:`~.gcsyn.gcsyn_full` is local: from the nominal H2
controller its first step-3 LMI can be infeasible at the full uncertainty although a
controller with a finite guaranteed cost exists.  The continuation solves a sequence of
problems whose uncertainty ranges grow to the full one,

    Δ_k ∈ s_j · {|αⁱ| ≤ 1},   s_1 < s_2 < … < s_m = 1,

each warm-started from the previous one: the previous controller is the initial controller
K0 (step 1, and the coordinates of :func:`~.gcsyn.balance_plant`) and its Theorem 5 analysis
at the new range gives the initial scalings (step 2); where that analysis is infeasible the
scalings are initialized per uncertainty, F = diag(τ_i I_m(i)) with τ_i the previous step's
scalings (:func:`~.gcsyn.gcsyn_full` ``initial_scaling``).  If the warm-started step fails,
the step is solved once more from a cold start (the H2 controller of that range), so a
continuation never does worse at a range than the plain alternation there.  A step that fails is split (its
range halved towards the last certified one) up to ``max_splits`` times.  The guaranteed cost
of every step is recorded; the last step's certificate is the result's.

:func:`periodic_gcsyn` is the front door: steps 1–6 (:func:`~.gcsyn.gcsyn_full`), or over a
range continuation.

The scaling of the range is exact: :meth:`UncertainPeriodicSS.scaled_uncertainty` multiplies
the w∞ input channels by s, i.e. Δ → sΔ.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SynthesisError
from .gcsyn import GCResult, gcsyn_full
from .system import PeriodicSS
from .uncertain import UncertainPeriodicSS

__all__ = ["Continuation", "DEFAULT_FRACTIONS", "gcsyn_continuation", "per_block_scaling",
           "periodic_gcsyn"]

log = logging.getLogger(__name__)

#: The continuation that certifies Conway & Horowitz's example at the full printed ranges.
DEFAULT_FRACTIONS = (0.5, 0.6, 0.75, 0.975, 1.0)


@dataclass(frozen=True)
class Continuation:
    """Options of the range continuation.

    Attributes
    ----------
    fractions : increasing fractions s_j of the plant's uncertainty ranges, in (0, 1];
        the last one is the range certified (1.0: the plant as given).
    max_iter : 3–4 cycles of the alternation per step (one int, or one per fraction).
    max_splits : how often a requested fraction may be split (a midpoint step inserted
        between the last certified fraction and it) before giving up.
    strict : raise :class:`SynthesisError` if the last fraction cannot be certified; with
        ``strict=False`` the result of the largest certified fraction is returned instead
        (``GCResult.fraction`` tells which).
    initial_scaling : F = diag(τ_i) of the first step's line search (one τ, or one per
        uncertainty; default: the line search of :func:`gcsyn_full`).
    """

    fractions: Sequence[float] = DEFAULT_FRACTIONS
    max_iter: int | Sequence[int] = 4
    max_splits: int = 2
    strict: bool = True
    initial_scaling: float | Sequence[float] | None = None

    def __post_init__(self):
        f = np.asarray(self.fractions, dtype=float)
        if f.ndim != 1 or f.size == 0 or np.any(f <= 0) or np.any(f > 1) or np.any(np.diff(f) <= 0):
            raise SynthesisError(f"continuation fractions must increase within (0, 1], got "
                                 f"{list(self.fractions)!r}")
        if not isinstance(self.max_iter, int) and len(self.max_iter) != f.size:
            raise SynthesisError(f"continuation max_iter: one value or one per fraction "
                                 f"({f.size}), got {list(self.max_iter)!r}")

    def iterations(self, j: int) -> int:
        return int(self.max_iter if isinstance(self.max_iter, int) else self.max_iter[j])


def per_block_scaling(res: GCResult, blocks: Sequence[int]) -> np.ndarray:
    """One scaling per uncertainty from a result's F^AB, F^CD (mean of its diagonal entries
    over k and both kinds), for the next step's ``initial_scaling``."""
    out = np.zeros(len(blocks))
    n = np.zeros(len(blocks))
    for F in (res.F or {}).get("AB", []) + (res.F or {}).get("CD", []):
        if F is None:
            continue
        d = np.diag(np.asarray(F, dtype=float))
        off = 0
        for i, b in enumerate(blocks):
            out[i] += d[off:off + b].mean()
            n[i] += 1
            off += b
    return np.where(n > 0, out / np.maximum(n, 1), 1.0)


def _identity(K):
    return K


def gcsyn_continuation(Pu: UncertainPeriodicSS, cont: Continuation | Sequence[float] | None = None,
                       L=None, R=None, K0=None, rtol: float = 1e-3, eps: float = 1e-8,
                       tau_grid=None, balance: bool = True, initial_analysis: bool = True,
                       plant_at: Callable | None = None) -> GCResult:
    """Steps 1–6 along a continuation in the uncertainty range (module docstring).

    ``tau_grid`` and ``initial_analysis`` apply to the first step (as in :func:`gcsyn_full`);
    later steps start from the Theorem 5 analysis of the previous controller, else from the
    previous scalings (line search over 1, 0.1, 10 times them).

    ``plant_at(s) -> (P_s, to_common, from_common)`` builds the problem at fraction s when
    the uncertain plant is not linear in the range (a plant whose LFT is rebuilt from its
    parameters at every range, e.g. :func:`~.track_following.track_following_plant`);
    ``to_common``/``from_common`` map a controller of P_s to and from coordinates shared by
    all steps (identity when the plants share their signals).  Default:
    ``Pu.scaled_uncertainty(s)``.

    Returns
    -------
    GCResult
        of the last certified step, with ``continuation`` — one entry per attempted step:
        ``fraction``, ``certified``, guaranteed ``rms`` per output and ``total``, ``time_s``,
        ``initial`` ("analysis", "line search" or "scaling") and ``history`` — and
        ``fraction`` (the range certified).

    Raises
    ------
    SynthesisError
        The first step has no solution, or (``strict``) the last fraction is not reached.
    """
    cont = cont if isinstance(cont, Continuation) else Continuation(
        fractions=tuple(cont) if cont is not None else DEFAULT_FRACTIONS)
    if Pu.nd == 0:
        raise SynthesisError("continuation: the plant has no uncertainty to continue in")
    targets = [float(s) for s in cont.fractions]
    todo = [(s, j) for j, s in enumerate(targets)]       # (fraction, index of its target)
    splits = [0] * len(targets)
    steps: list[dict] = []
    best: GCResult | None = None
    K_common = None
    last = 0.0
    while todo:
        s, j = todo.pop(0)
        if plant_at is None:
            Ps, to_c, from_c = Pu.scaled_uncertainty(s), _identity, _identity
        else:
            Ps, to_c, from_c = plant_at(s)
        t0 = time.perf_counter()
        kw = dict(L=L, R=R, rtol=rtol, eps=eps, balance=balance, max_iter=cont.iterations(j))
        try:
            if best is None:
                res = gcsyn_full(Ps, K0=K0, tau_grid=tau_grid, initial_scaling=cont.initial_scaling,
                                 initial_analysis=initial_analysis, **kw)
            else:
                try:
                    res = gcsyn_full(Ps, K0=from_c(K_common),
                                     initial_scaling=per_block_scaling(best, Pu.blocks),
                                     tau_grid=(1.0, 0.1, 10.0), **kw)
                except SynthesisError as exc:  # the warm start can fail where a cold one does not
                    log.info("continuation: warm start at %.4g failed (%s); cold start", s, exc)
                    res = gcsyn_full(Ps, K0=K0, tau_grid=tau_grid, initial_scaling=cont.initial_scaling,
                                     initial_analysis=initial_analysis, **kw)
                    res.history.insert(0, {"step": 0, "iteration": 0, "cold_start": True})
        except SynthesisError as exc:
            steps.append({"fraction": s, "certified": False, "error": str(exc),
                          "time_s": time.perf_counter() - t0})
            log.info("continuation: fraction %.4g not certified (%s)", s, exc)
            if best is None:
                raise SynthesisError(f"continuation: no guaranteed cost at the first fraction "
                                     f"{s:g} of the uncertainty ranges ({exc})") from None
            if splits[j] < cont.max_splits:     # halve the step towards the last certified one
                splits[j] += 1
                todo = [(0.5 * (last + s), j), (targets[j], j)] + [t for t in todo if t[1] != j]
                continue
            if cont.strict:
                raise SynthesisError(
                    f"continuation: certified up to {last:g} of the uncertainty ranges (guaranteed "
                    f"total {best.total:.6g}), not {targets[j]:g}: {exc}") from None
            break
        initial = next((("analysis" if h["step"] == 2 else "line search")
                        for h in res.history if h["step"] in (2, 3)), "")
        if res.history and res.history[0].get("cold_start"):
            initial = "cold start (" + initial + ")"
        steps.append({"fraction": s, "certified": True, "rms": [float(v) for v in res.cost],
                      "total": float(res.total), "time_s": time.perf_counter() - t0,
                      "initial": initial, "history": res.history})
        log.info("continuation: fraction %.4g certified, guaranteed %s (%.1f s)", s,
                 np.array2string(np.asarray(res.cost), precision=4), steps[-1]["time_s"])
        best, last = res, s
        K_common = to_c(res.K)
    best.continuation = steps
    best.fraction = last
    # the closed loop and the certificate refer to the range reached
    return best


def periodic_gcsyn(Pu: UncertainPeriodicSS, nmeas: int | None = None, ncon: int | None = None,
                   L=None, R=None, K0: PeriodicSS | None = None, max_iter: int = 10,
                   rtol: float = 1e-3, eps: float = 1e-8, tau_grid=None, balance: bool = True,
                   initial_analysis: bool = True, initial_scaling=None,
                   continuation=None) -> tuple:
    """Guaranteed-cost periodic output-feedback synthesis, steps 1–6 of Conway & Horowitz.

    1. initial controller K0 (default: the periodic H2-optimal design of the nominal plant
       by periodic Riccati equations, :func:`periodic_h2_riccati`);
    2. initial scalings F^AB, F^CD from Theorem 5 with K0 inside the loop (if that analysis is
       infeasible — K0 not robust for any scaling — the scalings are initialized by a line
       search over F = τ·I in step 3 instead; ``initial_analysis=False`` goes to the line
       search directly);
    3. synthesis with the scalings fixed; 4. synthesis with Y_k (and B̂, D̂ where D³¹ ≠ 0)
       fixed, scalings free; 5. stop when the guaranteed cost improved by less than ``rtol``
       (relative) over one 3–4 cycle or after ``max_iter`` cycles; 6. reconstruct K by (12)–(13).

    ``initial_scaling`` — per-uncertainty initial scalings: one τ_i per uncertainty block (or
    one τ for all), so that the line search tries F = g·diag(τ_i I_m(i)) for g in
    ``tau_grid`` (default τ_i = 1: F = τ·I).

    ``continuation`` — a range continuation (:class:`Continuation`, or just the
    increasing fractions of the uncertainty ranges, e.g. ``(0.5, 0.6, 0.75, 0.975, 1.0)``):
    the problem is solved at each fraction of the ranges in turn, each step warm-started
    from the last (its controller as K0, scalings from its Theorem 5 analysis), which
    reaches ranges where the alternation started from the H2 controller has no feasible
    first step (Conway's example at 100 % of the printed ranges). ``max_iter`` is then per
    step unless the Continuation says otherwise; the guaranteed cost of every step is in
    ``history`` (entries with ``"continuation_step"``).

    Returns
    -------
    K : PeriodicSS
    CL : ClosedLoopLFT
    cost : (nzL,) guaranteed worst-case RMS of each weighted performance output
    history : list of dict (one per convex step; ``rms`` per output after every step)
    """
    if nmeas is not None and nmeas != Pu.nmeas or ncon is not None and ncon != Pu.ncon:
        raise SynthesisError(f"periodic_gcsyn: plant declares nmeas={Pu.nmeas}, ncon={Pu.ncon}")
    if continuation is not None:
        c = continuation if isinstance(continuation, Continuation) else Continuation(
            fractions=tuple(continuation), max_iter=max_iter, initial_scaling=initial_scaling)
        res = gcsyn_continuation(Pu, c, L=L, R=R, K0=K0, rtol=rtol, eps=eps, tau_grid=tau_grid,
                                 balance=balance)
        history = [dict(h, continuation_step=j) for j, st in enumerate(res.continuation)
                   for h in st.get("history", [])]
        return res.K, res.CL, res.cost, history
    res = gcsyn_full(Pu, L=L, R=R, K0=K0, max_iter=max_iter, rtol=rtol, eps=eps, tau_grid=tau_grid,
                     balance=balance, initial_analysis=initial_analysis,
                     initial_scaling=initial_scaling)
    return res.K, res.CL, res.cost, res.history
