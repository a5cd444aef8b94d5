"""The γ iteration of :func:`synthesis.hinfsyn` — the part that never lies.

One iteration (:func:`_gamma_iteration`) on the continuous, scaled (optionally
ε-regularized) problem of a plant (:func:`_prepare`: the bilinear map of a discrete plant,
Chen (4.150)-(4.152); :func:`synthesis._lti.scale_plant`; :mod:`synthesis.regularize`):
bisection on the existence test of :class:`synthesis.hinf_central.HinfProblem` (Glover &
Doyle 1988; Zhou, Doyle & Glover 1996, Thm 17.1) with every test recorded in a
:class:`_Run`, the bracket confirmed by probing below it, the central controller at the
upper bracket verified by an independent closed-loop norm
(:func:`synthesis.lti_norms.hinfnorm`), and state rebalancing from the Riccati solutions
(:func:`_prebalance` from the H2 limits, :func:`_rebalance` at a level). The numerical
strategies :data:`_STRATEGIES` are tried in turn by :mod:`synthesis.hinf`, which also owns
the ε continuation and the LMI fallback.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from ._lti import (
    bilinear_c2d,
    bilinear_d2c,
    closed_loop,
    loop_shift_d22,
    partition,
    scale_plant,
    signal_names,
    ssdata,
    timebase,
)
from .errors import SynthesisError
from .hinf_central import HinfProblem
from .lti_norms import hinfnorm
from .regularize import augment, weights

__all__: list[str] = []  # private to synthesis.hinf

_log = logging.getLogger("synthesis.hinf")  # the messages are hinfsyn's


#: numerical strategies of the Riccati route, cheapest first: (pre-balance the states with
#: the H2 Riccati solutions, re-solve doubtful X/Y with SciPy's balanced pencil solver)
_STRATEGIES = ((False, False), (True, False), (True, True), (False, True))


@dataclass
class _Run:
    """One γ iteration: controller, verified norm and the record of existence tests."""

    K: ct.StateSpace
    CL: ct.StateSpace
    bound: float        # level of the central controller (plant units)
    verified: float     # independent ||CL||_inf (plant units), nan if not verified
    lower: float        # largest γ declared infeasible below the bracket (plant units, 0: none)
    calls: int
    record: list = field(default_factory=list)  # (gamma, ok) in plant units
    notes: tuple = ()

    @property
    def gamma(self) -> float:
        return self.bound if math.isnan(self.verified) else max(self.bound, self.verified)

    def contradiction(self, tol: float) -> str:
        """Why the record is inconsistent with a monotone existence test ("" if it is not)."""
        feas = [g for g, ok in self.record if ok]
        infeas = [g for g, ok in self.record if not ok]
        if feas and infeas and max(infeas) > min(feas) * (1 + 1e-9):
            return (f"existence test not monotone: infeasible at {max(infeas):.6g} but feasible at "
                    f"{min(feas):.6g}")
        achieved = self.verified if not math.isnan(self.verified) else self.bound
        if infeas and max(infeas) > achieved * (1 + 10 * tol):
            return (f"a controller achieves {achieved:.6g} but the existence test declared "
                    f"{max(infeas):.6g} infeasible")
        return ""


def _prepare(P, nmeas, ncon, eps12: float = 0.0, eps21: float = 0.0):
    """Continuous, scaled (and optionally ε-regularized) problem of a plant ``P``."""
    part = partition(P, nmeas, ncon)
    dt = timebase(P)
    A, B, C, D = ssdata(P)
    if dt:
        alpha = 2.0 / dt
        A, B, C, D = bilinear_d2c(A, B, C, D, alpha)
    else:
        alpha = 0.0
    D22 = part.split(B, C, D)[7]
    As, Bs, Cs, Ds, sc = scale_plant(A, B, C, D, part)
    part_r, e12, e21 = part, np.zeros(part.nu), np.zeros(part.ny)
    if eps12 or eps21:
        e12, e21 = weights(Bs, Cs, Ds, part, eps12 or eps21, bool(eps12), bool(eps21))
        As, Bs, Cs, Ds, part_r = augment(As, Bs, Cs, Ds, part, e12, e21)
    return dt, alpha, D22, HinfProblem(As, Bs, Cs, Ds, part_r), sc, (e12, e21)


def _rebalance(hp: HinfProblem, gamma: float, data):
    """Rescale states so that ``T X T`` and ``T^-1 Y T^-1`` have equal diagonals and return
    the Riccati data at ``gamma`` in the new coordinates (unchanged if that fails)."""
    X, Y = data[0], data[1]
    dx, dy = np.abs(np.diag(X)), np.abs(np.diag(Y))
    if not (np.all(dx > 0) and np.all(dy > 0)):
        return data
    tb = 2.0 ** np.round(np.log2((dy / dx) ** 0.25))
    if np.all(tb == 1.0):
        return data
    old_t = hp.t.copy()
    hp.rescale_states(tb)
    ex = hp.existence(gamma)
    if ex.ok:
        return ex.data
    hp.rescale_states(old_t / hp.t)  # undo
    return data


def _prebalance(hp: HinfProblem) -> None:
    """State scaling from the H2 (γ = ∞) Riccati solutions so that ``T X2 T`` and
    ``T^-1 Y2 T^-1`` have equal diagonals, before any H∞ Riccati is solved."""
    lim = hp.h2_limits()
    if lim is None:
        return
    dx, dy = np.abs(np.diag(lim[0])), np.abs(np.diag(lim[1]))
    if np.all(dx > 0) and np.all(dy > 0):
        hp.rescale_states(2.0 ** np.round(np.log2((dy / dx) ** 0.25)))


class _Iteration:
    """State of one γ iteration on the scaled continuous problem ``hp`` (γ in its units)."""

    def __init__(self, P, nmeas, ncon, verify, prebalance, fallback, eps12, eps21):
        self.P, self.nmeas, self.ncon, self.verify = P, nmeas, ncon, verify
        self.eps = (eps12, eps21)
        self.dt, self.alpha, self.D22, self.hp, self.sc, e = _prepare(P, nmeas, ncon, eps12, eps21)
        self.hp.fallback = fallback
        if prebalance:
            _prebalance(self.hp)
        self.gain = self.sc.gain
        self.record = []  # (gamma in plant units, ok)
        _, self.u, _, self.y = signal_names(P, nmeas, ncon)
        self.Pa = _augmented_plant(P, nmeas, ncon, *e, self.sc) if (eps12 or eps21) else P

    def test(self, g):
        ex = self.hp.existence(g)
        self.record.append((g * self.gain, ex.ok))
        return ex

    def build(self, g, data):
        """Central controller at ``g`` (rebalanced first), its closed loop on ``P`` and the
        independently verified norm of the (regularized) closed loop, in scaled units."""
        hp, sc = self.hp, self.sc
        t_old = hp.t.copy()
        data = _rebalance(hp, g, data)  # temporarily: the caller's data stay valid
        Ak, Bk, Ck, Dk = hp.controller(g, data)
        if not np.array_equal(hp.t, t_old):
            hp.rescale_states(t_old / hp.t)
        Ak, Bk, Ck, Dk = sc.controller(Ak, Bk, Ck, Dk)  # controller states stay in hp coordinates
        Ak, Bk, Ck, Dk = loop_shift_d22(Ak, Bk, Ck, Dk, self.D22)
        if self.dt:
            Ak, Bk, Ck, Dk = bilinear_c2d(Ak, Bk, Ck, Dk, self.alpha)
        K = ct.ss(Ak, Bk, Ck, Dk, self.P.dt, inputs=self.y, outputs=self.u, name="K_hinf")
        CL = closed_loop(self.P, K, self.nmeas, self.ncon)
        if not self.verify:
            return K, CL, math.nan
        CLa = CL if self.Pa is self.P else closed_loop(self.Pa, K, self.nmeas, self.ncon)
        return K, CL, hinfnorm(CLa)[0] / self.gain

    def bisect(self, lo, hi, hi_data, tol):
        """Bisection on ``[lo, hi]`` (geometric while the bracket is wide)."""
        for _ in range(200):
            if hi - lo <= tol * hi:
                break
            mid = math.sqrt(lo * hi) if lo > 0 and hi / lo > 4 else 0.5 * (lo + hi)
            ex = self.test(mid)
            if ex.ok:
                hi, hi_data = mid, ex.data
            else:
                lo = mid
        return lo, hi, hi_data


def _central(it: _Iteration, hi: float, hi_data, verify: bool):
    """Central controller at the upper bracket, checked by an independent closed-loop norm;
    near γ_opt ``I - YX/γ²`` is ill conditioned, so γ is relaxed in small steps until
    ``||CL||∞ <= γ`` holds. Returns ``(K, CL, level, verified norm)`` (scaled units)."""
    best = None
    for k, fac in enumerate((1.0, 1 + 1e-3, 1 + 3e-3, 1e-2 + 1, 3e-2 + 1, 1.1, 1.3)):
        g_k = hi * fac
        if k:
            ex = it.test(g_k)
            if not ex.ok:
                continue
            data = ex.data
        else:
            data = hi_data
        K, CL, gcl = it.build(g_k, data)
        if not verify:
            return K, CL, g_k, math.nan
        if best is None or max(g_k, gcl) < max(best[2], best[3]):
            best = (K, CL, g_k, gcl)
        if gcl <= g_k * (1 + 1e-7) or (math.isfinite(gcl) and gcl >= max(best[2], best[3]) * 1.05):
            break  # achieved, or relaxing makes it worse (an unstable loop: keep relaxing)
    return best


#: probes below the lower bracket (fractions of it) that confirm it
_PROBES = (0.999, 0.995, 0.98, 0.95, 0.9, 0.8)


def _gamma_iteration(P, nmeas, ncon, gmin, gmax, tol, verify, prebalance, fallback, eps12=0.0, eps21=0.0):
    """One γ iteration (see :func:`hinfsyn`) with the given numerical options."""
    it = _Iteration(P, nmeas, ncon, verify, prebalance, fallback, eps12, eps21)
    hp, gain = it.hp, it.gain
    g0 = hp.gamma_floor()
    lo = max(g0, 0.0 if gmin is None else float(gmin) / gain)
    # 1. a feasible gamma by quadrupling from a guess
    hi = max(2.0 * g0, 1.0, 2.0 * lo)
    hi_data, last, lo0 = None, "", lo
    for _ in range(80):
        ex = it.test(hi)
        if ex.ok:
            hi_data = ex.data
            break
        last, lo0 = ex.reason, max(lo0, hi)
        hi *= 4.0
    if hi_data is None:
        raise SynthesisError(f"hinfsyn: no gamma up to {hi * gain:.3g} is feasible ({last})")
    # 2. balance the Riccati solutions (X and Y of lightly damped/rigid-body plants span
    # many decades and the central controller needs I - XY/gamma^2 accurately)
    hi_data = _rebalance(hp, hi, hi_data)
    # 3. the bracket
    if gmax is not None:
        g_user = float(gmax) / gain
        if g_user < hi:
            ex = it.test(g_user)
            if not ex.ok:
                raise SynthesisError(f"hinfsyn: gmax={gmax:.6g} is not achievable ({ex.reason})")
            hi, hi_data = g_user, ex.data
        lo = max(lo, lo0 if lo0 < hi else lo)
    else:
        lo = max(lo, lo0)
        while gmin is None and hi > max(g0, 1e-300) * (1 + tol) and lo <= max(g0, lo0):
            trial = hi / 4.0 if hi / 4.0 > g0 else 0.5 * (hi + g0)
            if trial <= lo:
                break
            ex = it.test(trial)
            if not ex.ok:
                lo = trial
                break
            hi, hi_data = trial, ex.data
            if hi < 1e-12:
                break
    if lo >= hi:
        lo = max(g0, 0.0)
    # 4. bisection, then confirm the bracket: (a) probe below the lower bracket — a probe
    # the test declares feasible is accepted only if its central controller verifies; (b) a
    # verified controller proves gamma_opt <= its norm, so levels declared infeasible above
    # that norm are false: restart just above the norm. A non-monotone oracle cannot stop
    # the search early.
    lo, hi, hi_data = it.bisect(lo, hi, hi_data, tol)
    notes = []
    best = None
    floor_g = max(g0 * (1 + 1e-9), 0.0 if gmin is None else gmin / gain)
    for _ in range(6):
        moved = False
        probes = [lo * f for f in _PROBES if lo * f > floor_g]
        hit = None
        for p in probes:
            ex = it.test(p)
            if ex.ok:
                hit = (p, ex.data)  # keep the smallest
            elif hit is not None:
                break
        if hit is not None:
            p, data = hit
            _, _, gp = it.build(p, data)
            if gp <= p * (1 + 1e-6) or not verify:
                notes.append(f"bracket moved below {lo * gain:.6g}: feasible and verified at {p * gain:.6g}")
                below = [q for q in probes if q < p]
                lo, hi, hi_data = it.bisect(below[0] if below else max(g0, 0.0), p, data, tol)
                moved = True
            else:
                notes.append(f"existence test feasible at {p * gain:.6g} below the bracket, not confirmed by its controller")
        best = _central(it, hi, hi_data, verify)
        achieved = best[3] if verify else best[2]  # what the controller achieves: gamma_opt <= it
        false_neg = [g / gain for g, ok in it.record if not ok and g / gain > achieved * (1 + 10 * tol)]
        if verify and false_neg and math.isfinite(achieved):
            ex = it.test(achieved * (1 + tol))
            if ex.ok and achieved * (1 + tol) < hi:
                notes.append(f"verified norm {achieved * gain:.6g} lies below levels declared infeasible "
                             f"(up to {max(false_neg) * gain:.6g}): bisection restarted below it")
                below = [g / gain for g, ok in it.record if not ok and g / gain < achieved]
                lo, hi, hi_data = it.bisect(max(below) if below else max(g0, 0.0), achieved * (1 + tol), ex.data, tol)
                moved = True
        if not moved:
            break
    K, CL, g_k, gcl = best if not moved else _central(it, hi, hi_data, verify)
    if not math.isnan(gcl) and max(g_k, gcl) > hi * (1 + 1e-7):
        _log.info("hinfsyn: central controller achieves %.6g x the bisection gamma", max(g_k, gcl) / hi)
        notes.append(f"central controller built at {g_k / hi:.6g} x the bisection gamma")
    if not (eps12 or eps21):
        gcl_plant = gcl
    else:
        gcl_plant = hinfnorm(CL)[0] / gain if verify else math.nan
    return _Run(K, CL, float(g_k * gain), float(gcl_plant * gain), float(lo * gain) if lo > g0 else 0.0,
                hp.calls, it.record, tuple(notes))


def _augmented_plant(P, nmeas, ncon, e12, e21, sc) -> ct.StateSpace:
    """The ε-regularized plant in the units of ``P`` (for checking the augmented closed loop)."""
    part = partition(P, nmeas, ncon)
    A, B, C, D = ssdata(P)
    # the augmentation was applied to the scaled plant: e = eps12 u~ = eps12 u / du and
    # y~ = y / dy gets eps21 v, i.e. y gets eps21 dy v; w and z carry the scalings cw, cz
    B1, B2, C1, C2, D11, D12, D21, D22 = part.split(B, C, D)
    n, nu, ny = part.n, part.nu, part.ny
    if np.any(e12):
        C1 = np.vstack([C1, np.zeros((nu, n))])
        D11 = np.vstack([D11, np.zeros((nu, D11.shape[1]))])
        D12 = np.vstack([D12, sc.cz * np.diag(e12 / sc.du)])
    if np.any(e21):
        B1 = np.hstack([B1, np.zeros((n, ny))])
        D11 = np.hstack([D11, np.zeros((D11.shape[0], ny))])
        D21 = np.hstack([D21, np.diag(e21 * sc.dy) / sc.cw])
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]), P.dt)
