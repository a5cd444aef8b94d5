"""H-infinity output feedback by Riccati equations with gamma iteration (continuous and
discrete time, general ``D11``/``D22``).

``hinfsyn(P, nmeas, ncon)`` returns the named tuple ``(K, CL, gamma, info)`` like
python-control (whose fourth item is ``rcond``; here it is the
:class:`~synthesis.result.SynthesisInfo` record): the central controller at the smallest
feasible ``gamma`` found by bisection, ``CL = F_l(P, K)`` with ``||CL||_inf <= gamma``. No
slycot needed.

Continuous time (Glover & Doyle 1988; Zhou, Doyle & Glover 1996, Thm 17.1; Chen (4.119)-
(4.126) is the special case ``D11 = 0``): the existence test and the central controller of
:mod:`synthesis.hinf_central` after the loop shift removing ``D22`` and the normalization of
``D12``/``D21``; the γ iteration itself is :mod:`synthesis.hinf_gamma`.

What this module adds is a γ iteration that never lies:

- the bisection's bracket is confirmed: every existence test is recorded, the controller at
  the upper bracket is checked by an independent closed-loop norm
  (:func:`synthesis.lti_norms.hinfnorm`), and a record that contradicts monotonicity (a γ
  declared infeasible above one declared feasible, or above a norm a controller has
  achieved) triggers the next numerical strategy and then the LMI route
  (:func:`synthesis.lmi.hinfsyn_lmi`) — or, for a plant too large for it, a note;
- singular problems (``D12``/``D21`` rank deficient) are ε-regularized
  (:mod:`synthesis.regularize`) with a continuation in ε, every step checked on the original
  plant; where the Riccati route fails altogether (its standing assumptions do not hold) the
  LMI route is used;
- the returned γ is never below the verified closed-loop norm, and ``info`` says how it was
  obtained.

Discrete time: the exact bilinear map ``s = (2/T)(z - 1)/(z + 1)`` (Chen (4.150)-(4.152),
Lemma 3.5.1/3.5.2 with prewarped scale) turns the plant into a continuous one with the same
H-infinity norm for every controller; its continuous controller maps back to a discrete one
and the closed loops correspond exactly (Chen sec. 4.4.2, Glover [78]).

Examples
--------
>>> import control as ct
>>> P = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0, 0, 0], [1, 0, 1]],
...           [[1, 0], [0, 0], [1, 0]], [[0, 0, 0], [0, 0, 1], [0, 1, 0]])
>>> K, CL, gamma, info = hinfsyn(P, 1, 1)
>>> from synthesis.lti_norms import hinfnorm
>>> hinfnorm(CL)[0] <= gamma * (1 + 1e-9)
True
"""

from __future__ import annotations

import logging
import math

from ._lti import closed_loop, partition, ssdata
from .errors import SynthesisError
from .hinf_central import HinfProblem
from .hinf_gamma import _STRATEGIES, _gamma_iteration, _prepare, _Run
from .lti_norms import hinfnorm
from .regularize import EPS_STEPS, rank_deficient
from .result import SynthesisInfo, SynthesisResult
from .threads import small_dense_kernel

__all__ = ["hinfsyn", "hinf_feasible", "LMI_MAX_STATES"]

_log = logging.getLogger(__name__)

#: largest plant (states) for which the LMI route is tried automatically (cvxpy + Clarabel:
#: ~2 s at n = 20, ~1 min at n = 50 on the project's 2-core machine)
LMI_MAX_STATES = 30

def hinf_feasible(P, nmeas: int, ncon: int, gamma: float) -> tuple[bool, str]:
    """Whether a stabilizing controller with ``||F_l(P, K)||_inf < gamma`` exists, and if not
    which existence condition fails (continuous or discrete regular ``P``)."""
    _, _, _, hp, sc, _ = _prepare(P, nmeas, ncon)
    ex = hp.existence(gamma / sc.gain)
    return ex.ok, ex.reason


@small_dense_kernel(lambda P, *a, **k: 2 * P.nstates)
def hinfsyn(P, nmeas: int, ncon: int, method: str = "riccati", gmin: float | None = None,
            gmax: float | None = None, tol: float = 1e-4, verify: bool = True,
            regularize: bool = True, lmi_fallback: bool | None = None) -> SynthesisResult:
    """H∞ (sub)optimal output-feedback controller with γ iteration.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant ``[w; u] -> [z; y]``, continuous or discrete, any units (signals and
        states are scaled internally).
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    method : {"riccati", "lmi"}
        Riccati with bisection (default) or the LMI of :func:`synthesis.lmi.hinfsyn_lmi`.
    gmin, gmax : float, optional
        Bracket for γ. Without them the bracket is found by quadrupling/quartering from an
        initial guess; ``gmax`` infeasible raises.
    tol : float
        Relative accuracy of γ (bisection stops when ``(hi - lo) <= tol * hi``).
    verify : bool
        Recompute ``||CL||∞`` independently; if the central controller at the bisection's γ
        does not achieve it (ill-conditioned ``I - YX/γ²`` very close to the optimum),
        rebuild it at γ relaxed by 0.1 %, 0.3 %, 1 %, … and keep the controller with the
        smallest guaranteed norm ``max(γ_k, ||CL||∞)``.
    regularize : bool
        ε-regularize a singular problem (``D12``/``D21`` rank deficient) with continuation
        (:mod:`synthesis.regularize`); False raises instead.
    lmi_fallback : bool, optional
        Use the LMI route when the Riccati route fails or its record is inconsistent;
        default: for plants with at most :data:`LMI_MAX_STATES` states.

    Returns
    -------
    SynthesisResult
        ``(K, CL, gamma, info)``: central controller ``u = K y``, closed loop ``w -> z``,
        ``gamma`` with ``||CL||∞ <= gamma`` (verified) and ``gamma <= (1 + tol) γ_opt``
        unless the central controller falls short (then ``gamma`` is its verified norm), and
        the :class:`~synthesis.result.SynthesisInfo` record: bisection level
        (``gamma_bound``), verified norm, infeasible lower bracket, number of existence
        tests, regularization ``epsilon`` and ``notes`` (strategy changes, continuation,
        fallbacks).

    Raises
    ------
    SynthesisError
        No γ in the bracket is feasible and no fallback applies, ``gmax`` is not achievable,
        a singular problem with ``regularize=False``, or a discrete plant with ``z = -1``
        poles.
    """
    if method == "lmi":
        from .lmi import hinfsyn_lmi

        return hinfsyn_lmi(P, nmeas, ncon)
    if method != "riccati":
        raise SynthesisError(f"hinfsyn: method must be 'riccati' or 'lmi', got {method!r}")
    if not (tol > 0):
        raise SynthesisError(f"hinfsyn: tol must be > 0, got {tol!r}")
    part = partition(P, nmeas, ncon)
    _, _, _, _, _, D12, D21, _ = part.split(*ssdata(P)[1:])
    bad12, bad21 = rank_deficient(D12, D21)
    use_lmi = (part.n <= LMI_MAX_STATES) if lmi_fallback is None else bool(lmi_fallback)
    if (bad12 or bad21) and not regularize:
        HinfProblem(*ssdata(P), part)  # raises the rank error with its hint
    args = (P, nmeas, ncon, gmin, gmax, tol, verify)
    if bad12 or bad21:
        res, err = _continuation(*args, bad12, bad21)
    else:
        res, err = _riccati_route(*args)
        if res is not None and gmax is None and (res[1] or not res[0].gamma <= res[0].info.gamma_bound * (1 + 10 * tol)):
            # the central controller falls short of its level (a nearly singular problem) or
            # the record is inconsistent: the regularized problems' controllers may do better
            alt, _ = _continuation(*args, True, True)
            if alt is not None and alt[0].gamma < res[0].gamma * (1 - tol):
                note = (f"nearly singular: the regular solution achieved {res[0].gamma:.6g} at level "
                        f"{res[0].info.gamma_bound:.6g}{'; ' + res[1] if res[1] else ''}")
                res = (alt[0]._replace(info=_with_notes(alt[0].info, (note,))), alt[1])
    if res is not None and not res[1]:
        return res[0]
    if use_lmi:
        lmi = _lmi_result(P, nmeas, ncon, verify)
        if lmi is not None:
            why = res[1] if res is not None else err
            if res is None or lmi.gamma < res[0].gamma * (1 - tol):
                note = f"LMI route used ({why})"
                return lmi._replace(info=_with_notes(lmi.info, (note,)))
            return res[0]._replace(info=_with_notes(res[0].info, (f"LMI route confirms gamma ({why})",)))
    if res is None:
        raise SynthesisError(err)
    _log.warning("hinfsyn: %s; returning the verified controller", res[1])
    return res[0]._replace(info=_with_notes(res[0].info, (f"unconfirmed bracket: {res[1]}",)))


def _with_notes(info: SynthesisInfo, notes: tuple) -> SynthesisInfo:
    from dataclasses import replace

    return replace(info, notes=tuple(info.notes) + tuple(notes))


def _lmi_result(P, nmeas, ncon, verify):
    from .lmi import hinfsyn_lmi

    try:
        res = hinfsyn_lmi(P, nmeas, ncon)
    except SynthesisError as exc:
        _log.info("hinfsyn: LMI fallback failed (%s)", exc)
        return None
    return res if math.isfinite(res.gamma) else None


def _info(run: _Run, notes=(), epsilon: float = 0.0) -> SynthesisInfo:
    return SynthesisInfo("riccati", "hinf", run.verified, gamma_bound=run.bound,
                         gamma_lower=run.lower if run.lower > 0 else None, iterations=run.calls,
                         epsilon=epsilon, notes=tuple(run.notes) + tuple(notes))


def _riccati_route(P, nmeas, ncon, gmin, gmax, tol, verify, eps12=0.0, eps21=0.0):
    """Best γ iteration over the numerical strategies: ``((result, contradiction), error)``."""
    errors, runs = [], []
    for prebalance, fallback in _STRATEGIES:
        try:
            run = _gamma_iteration(P, nmeas, ncon, gmin, gmax, tol, verify, prebalance, fallback, eps12, eps21)
        except SynthesisError as exc:
            if "gmax" in str(exc) and gmax is not None and (prebalance, fallback) == _STRATEGIES[-1]:
                raise
            errors.append(str(exc))
            continue
        why = run.contradiction(tol)
        if errors or runs:
            run.notes = (f"strategy prebalance={prebalance}, pencil fallback={fallback} after: "
                         + "; ".join(errors + [r.contradiction(tol) for r in runs]),) + tuple(run.notes)
        runs.append(run)
        if not why:
            break
    if not runs:
        if gmax is not None and any("gmax" in e for e in errors):
            raise SynthesisError(next(e for e in errors if "gmax" in e))
        return None, errors[0]
    best = min(runs, key=lambda r: r.gamma)
    return (SynthesisResult(best.K, best.CL, best.gamma, _info(best)), best.contradiction(tol)), ""


def _continuation(P, nmeas, ncon, gmin, gmax, tol, verify, bad12, bad21):
    """ε continuation of a singular problem; the best verified controller on ``P``."""
    best, steps, err = None, [], ""
    for eps in EPS_STEPS:
        res, e = _riccati_route(P, nmeas, ncon, None, None, tol, True,
                                eps if bad12 else 0.0, eps if bad21 else 0.0)
        if res is None:
            err = err or e
            steps.append(f"{eps:.0e}: {e}")
            break
        r, why = res
        CL = closed_loop(P, r.K, nmeas, ncon)
        g = hinfnorm(CL)[0]
        steps.append(f"{eps:.0e} -> {g:.6g}")
        if best is None or g < best[0].gamma * (1 - tol):
            info = SynthesisInfo("riccati", "hinf", g, gamma_bound=r.info.gamma_bound, iterations=r.info.iterations,
                                 epsilon=eps, notes=r.info.notes)
            best = (SynthesisResult(r.K, CL, g, info), why)
        elif g >= best[0].gamma * (1 - tol):
            break  # no further improvement
    if best is None:
        return None, f"hinfsyn: the regularized problem has no solution ({err})"
    which = " and ".join(n for n, b in (("D12 (controls -> z)", bad12), ("D21 (w -> measurements)", bad21)) if b)
    note = f"eps-regularized ({which}), continuation " + ", ".join(steps)
    r, why = best
    return (r._replace(info=_with_notes(r.info, (note,))), why), ""
