"""Margin-constrained H2: loop-transfer recovery at the control input and a 1-D search on the
effort weight, with the usual track-following margins as the constraint.

The H2 (minimum-variance) loop of a lightly damped plant spends its margins: on the bundled
suspension with the drive disturbance model it has 16° of phase margin, 3.1 dB of gain margin
and an 11.7 dB sensitivity peak (the VCM arm resonance at 2.5 kHz is phase-stabilized and the
loop is conditionally stable). A scalar effort weight buys margin only at a large PES cost
(PM 26° at twice the 3σ). The recipe here, per loop:

1. the H2 optimum of the plant as given; if it meets the :class:`MarginTargets`, it is kept;
2. otherwise **loop-transfer recovery at the control input** (Doyle & Stein 1979, "Robustness
   with observers", IEEE TAC 24(4); discrete time: Maciejowski 1985): fictitious white noise
   of variance ``ltr_variance`` is added at the (first) control input of the *design* plant
   only, which changes only the filter Riccati equation (Chen (4.27)/(4.83): ``B1``) and
   drives the loop broken at that input towards the state-feedback loop (its margins; the
   2.5 kHz resonance becomes gain-stabilized);
3. measurements that are **vibration sensors** (strain gages) get, in the design plant only,
   extra noise below ``shape_hz`` (a second-order low-pass, ``shape_gain`` times the sensor's
   own noise σ): without it the recovery makes the filter reconstruct the fictitious input
   noise from the nearly noise-free gage and the loop turns into high-gain gage feedback (the
   PES 3σ of the bundled best gage rose from 9.1 to 40-250 nm). ``shape_hz`` is the gain
   crossover of the step-1 optimum: the gage is trusted where the suspension modes are;
4. a **1-D search on the effort weight** (all ``zu_*`` rows of ``z`` scaled by ``s``): ``s = 1``
   first, then halving while the targets hold (at most ``max_down`` times) or doubling until
   they hold (at most ``max_up`` times), then ``bisections`` log-bisections of the bracket;
   with shaped sensors, one more design at the best ``s`` with ``100 × shape_gain`` (a guard
   against a shaping too weak for the plant at hand). Of the designs that meet the targets
   the one with the smallest ``score`` (the caller's PES 3σ) is returned. If none meets them, the design with the fewest violated targets (then
   the smallest score) is returned with ``met = False`` — the caller reports it.

Each step costs one Riccati pair and a frequency sweep of the loop (``f_hz``) and the
caller's score. The margins used in the search are those of the sweep (crossings
interpolated linearly in log frequency); the caller verifies the returned loop by
:func:`synthesis.margins.loop_margins` and reports that verification.

Units: as the plant's (SI inside flexgage); ``ltr_variance`` is the per-sample variance of the
fictitious input (discrete plants, u² units) or its intensity (continuous, u² s).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Callable

import control as ct
import numpy as np

from ._lti import closed_loop
from .errors import SynthesisError
from .freqresp import freqresp as _fr
from .margins import broken_loop
from .threads import small_dense_kernel

__all__ = ["MarginTargets", "loop_response", "grid_margins", "ltr_plant", "margin_h2"]


@dataclass(frozen=True)
class MarginTargets:
    """Track-following margin targets (the issue's IEEJ robustness targets plus classical
    margins): phase margin ≥ ``phase_margin_deg``, gain margin ≥ ``gain_margin_db`` (both
    directions: the smallest distance of ``|L|`` from 0 dB at a phase crossover), sensitivity
    peak at the PES ``≤ max_sensitivity_db`` and symmetric disk margin ``α ≥ disk_alpha``
    (Seiler, Packard & Gahinet 2020, skew 0), loop-at-a-time at every control input."""

    phase_margin_deg: float = 30.0
    gain_margin_db: float = 6.0
    max_sensitivity_db: float = 8.0
    disk_alpha: float = 0.5

    def violations(self, fig: dict) -> list[str]:
        """The targets ``fig`` (keys of :func:`grid_margins`, or the stage's evaluation:
        ``phase_margin_deg``, ``gain_margin_db``, ``max_sensitivity_db``, ``disk_alpha``)
        misses, as short texts; a missing or NaN figure counts as missed."""

        def bad(v, ok) -> bool:
            return v is None or (isinstance(v, float) and math.isnan(v)) or not ok(v)

        out = []
        if bad(fig.get("phase_margin_deg"), lambda v: v >= self.phase_margin_deg):
            out.append(f"phase margin {_fmt(fig.get('phase_margin_deg'))}° < {self.phase_margin_deg:g}°")
        if bad(fig.get("gain_margin_db"), lambda v: v >= self.gain_margin_db):
            out.append(f"gain margin {_fmt(fig.get('gain_margin_db'))} dB < {self.gain_margin_db:g} dB")
        if bad(fig.get("max_sensitivity_db"), lambda v: v <= self.max_sensitivity_db):
            out.append(f"|S| peak {_fmt(fig.get('max_sensitivity_db'))} dB > {self.max_sensitivity_db:g} dB")
        if bad(fig.get("disk_alpha"), lambda v: v >= self.disk_alpha):
            out.append(f"disk margin α {_fmt(fig.get('disk_alpha'))} < {self.disk_alpha:g}")
        return out


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def loop_response(Gf: np.ndarray, Kf: np.ndarray, y_index: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Loops broken at each control input (others closed; negative-feedback form) and the
    output sensitivity at measurement ``y_index`` of the positive-feedback loop ``u = K y``.

    Parameters
    ----------
    Gf : (F, ny, nu) complex, the plant ``u -> y`` (the ``P22`` block) on a frequency grid
    Kf : (F, nu, ny) complex, the controller ``y -> u`` on the same grid
    y_index : int, the measurement whose sensitivity is returned (the PES)

    Returns
    -------
    L : list of nu arrays (F,), complex — ``L_i`` with ``1 + L_i`` the return difference
    S : (F,) complex — ``[(I - G K)^{-1}]_{yy}``
    """
    M = Kf @ Gf  # (F, nu, nu): u -> u through plant and controller (positive feedback)
    Ls = [broken_loop(M, i) for i in range(M.shape[1])]
    So = np.linalg.inv(np.eye(Gf.shape[1])[None] - Gf @ Kf)
    return Ls, So[:, y_index, y_index]


def _crossings(x: np.ndarray, logf: np.ndarray) -> list[tuple[int, float]]:
    """Sign changes of ``x`` between grid points: ``(k, t)`` with the zero at
    ``logf[k] + t (logf[k+1] - logf[k])`` by linear interpolation."""
    k = np.flatnonzero(np.signbit(x[:-1]) != np.signbit(x[1:]))
    return [(int(i), float(x[i] / (x[i] - x[i + 1]))) for i in k]


def grid_margins(L: np.ndarray, S: np.ndarray, f_hz: np.ndarray) -> dict:
    """Classical and disk margins of one loop ``L`` and the peak of ``S`` on the grid ``f_hz``.

    Gain crossovers: ``|L| = 1`` (interpolated in log |L| over log f); phase margin = the
    smallest ``180° - |∠L|`` at a crossover. Phase crossovers: ``Im L = 0`` with ``Re L < 0``;
    gain margin = the smallest ``|20 log10 |L||`` there (upward and downward). Disk margin
    ``α = 1 / max |1/(1+L) - 1/2|``. Returns ``phase_margin_deg``, ``gain_margin_db``,
    ``crossover_hz`` (the lowest gain crossover, NaN if none), ``disk_alpha``,
    ``max_sensitivity_db`` (of ``S``) — ``inf`` for a margin without a crossing.
    """
    f = np.asarray(f_hz, float)
    logf = np.log10(f)
    with np.errstate(divide="ignore"):
        lm = np.log10(np.abs(L))
    pm, fc = math.inf, math.nan
    for k, t in _crossings(lm, logf):
        Lc = L[k] + t * (L[k + 1] - L[k])
        pm = min(pm, 180.0 - abs(math.degrees(np.angle(Lc))))
        if math.isnan(fc):
            fc = float(10 ** (logf[k] + t * (logf[k + 1] - logf[k])))
    gm = math.inf
    for k, t in _crossings(L.imag, logf):
        Lc = L[k] + t * (L[k + 1] - L[k])
        if Lc.real < 0:
            gm = min(gm, abs(20 * math.log10(abs(Lc.real))))
    alpha = float(1.0 / np.max(np.abs(1.0 / (1.0 + L) - 0.5)))
    return {"phase_margin_deg": pm, "gain_margin_db": gm, "crossover_hz": fc,
            "disk_alpha": alpha, "max_sensitivity_db": float(20 * np.log10(np.max(np.abs(S))))}


def _lowpass(fc_hz: float, dt: float) -> ct.StateSpace:
    """Second-order low-pass ``1/(s/ω_c + 1)²`` (ZOH-discretized when ``dt``)."""
    wc = 2 * math.pi * fc_hz
    F = ct.ss(ct.tf([1.0], [1.0 / wc**2, 2.0 / wc, 1.0]))
    return ct.c2d(F, dt, method="zoh") if dt else F


def ltr_plant(P, nmeas: int, ncon: int, variance: float, shaped: list[int] = (),
              shape_hz: float = 0.0, shape_gain: float = 0.0, control: int = 0):
    """The design plant of loop-transfer recovery at control input ``control``.

    A fictitious white input of variance ``variance`` enters like that control (column
    ``sqrt(variance) B2[:, control]``, and ``D22``'s column into the measurements, but no
    direct path into the performance outputs); each measurement in ``shaped`` (indices among the
    ``nmeas`` measurements) gets fictitious noise ``shape_gain σ_k`` through a second-order
    low-pass at ``shape_hz`` (``σ_k``: the measurement's own noise, the norm of its ``D21``
    row). The new inputs are inserted before the controls, the low-pass states appended.
    """
    A, B, C, D = (np.asarray(x, float) for x in (P.A, P.B, P.C, P.D))
    dt = float(P.dt or 0.0)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    nw, ny0 = m - ncon, p - nmeas
    cols_B = [math.sqrt(variance) * B[:, nw + control]]
    cols_D = [np.zeros(p)]  # no direct path to z (D11 = 0: only the filter sees it) ...
    cols_D[0][ny0:] = math.sqrt(variance) * D[ny0:, nw + control]  # ... but to y like u
    blocks = []
    for k in shaped:
        sig = float(np.linalg.norm(D[ny0 + k, :nw]))
        if not sig > 0 or not shape_gain > 0:
            continue
        F = _lowpass(shape_hz, dt)
        blocks.append((k, sig * shape_gain, *(np.asarray(x, float) for x in (F.A, F.B, F.C, F.D))))
    nf = sum(b[2].shape[0] for b in blocks)
    A2 = np.zeros((n + nf, n + nf))
    A2[:n, :n] = A
    B2 = np.zeros((n + nf, m + 1 + len(blocks)))
    C2 = np.zeros((p, n + nf))
    D2 = np.zeros((p, m + 1 + len(blocks)))
    B2[:n, :nw], D2[:, :nw] = B[:, :nw], D[:, :nw]
    B2[:n, nw], D2[:, nw] = cols_B[0], cols_D[0]
    B2[:n, -ncon:], D2[:, -ncon:] = B[:, nw:], D[:, nw:]
    C2[:, :n] = C
    off = n
    for j, (k, amp, Af, Bf, Cf, Df) in enumerate(blocks):
        nf_ = Af.shape[0]
        A2[off:off + nf_, off:off + nf_] = Af
        B2[off:off + nf_, nw + 1 + j] = amp * Bf[:, 0]
        C2[ny0 + k, off:off + nf_] = Cf[0]
        D2[ny0 + k, nw + 1 + j] = amp * Df[0, 0]
        off += nf_
    names_in = list(P.input_labels)
    inputs = names_in[:nw] + ["w_ltr"] + [f"w_shape{j + 1}" for j in range(len(blocks))] + names_in[nw:]
    return ct.ss(A2, B2, C2, D2, P.dt, inputs=inputs, outputs=list(P.output_labels))


def _scale_effort(P, factor: float):
    """``P`` with every effort output (``zu_*``) scaled by ``factor``."""
    C, D = np.array(P.C, float), np.array(P.D, float)
    rows = [i for i, n in enumerate(P.output_labels) if n.startswith("zu_")]
    if not rows:
        raise SynthesisError("margin_h2: the plant has no effort output (zu_*) to weight")
    C[rows] *= factor
    D[rows] *= factor
    return ct.ss(P.A, P.B, C, D, P.dt, inputs=list(P.input_labels),
                 outputs=list(P.output_labels), states=list(P.state_labels))


def _stable(CL) -> bool:
    eig = np.linalg.eigvals(np.asarray(CL.A, float)) if CL.nstates else np.zeros(0)
    return bool(np.all(np.abs(eig) < 1.0)) if CL.dt else bool(np.all(eig.real < 0.0))


@dataclass
class _Step:
    effort_scale: float
    ltr: bool
    score: float
    stable: bool
    figures: dict
    violations: list
    K: object = None
    shape_gain: float | None = None

    def record(self) -> dict:
        return {"effort_scale": self.effort_scale, "ltr": self.ltr, "score": self.score,
                "stable": self.stable, "figures": dict(self.figures),
                "violations": list(self.violations), "shape_gain": self.shape_gain}


@small_dense_kernel(lambda P, *a, **k: P.nstates)
def margin_h2(P, nmeas: int, ncon: int, solve: Callable, score: Callable, f_hz: np.ndarray, *,
              y_index: int, targets: MarginTargets = MarginTargets(), ltr_variance: float = 1.0,
              shaped: list[int] = (), shape_gain: float = 1e3, max_up: int = 6, max_down: int = 2,
              bisections: int = 2, extra: Callable | None = None) -> tuple[object, dict]:
    """``(K, record)``: the controller of the recipe in the module docstring.

    Parameters
    ----------
    P : StateSpace
        Generalized plant ``[w; u] -> [z; y]`` (controls and measurements last), with effort
        outputs named ``zu_*``.
    nmeas, ncon : int
    solve : callable ``(P) -> K``
        The H2 solver (e.g. ``h2syn``'s controller or the LQG reading of the same problem).
    score : callable ``(K) -> float``
        What the search minimizes among the designs that meet the targets (the caller's
        PES 3σ on the real plant). ``K`` is a controller of ``P``'s measurements.
    f_hz : (F,) frequency grid of the margins and the sensitivity peak, Hz
    y_index : int
        The measurement whose sensitivity peak is constrained (the PES).
    targets : MarginTargets
    ltr_variance : float
        Variance (discrete) / intensity (continuous) of the fictitious input noise.
    shaped : list of int
        Measurements (indices among ``nmeas``) that get the low-pass design noise (gages).
    shape_gain : float
        Its level, times the measurement's own noise σ.
    max_up, max_down, bisections : int
        Search limits (doublings, halvings, log-bisections).
    extra : callable ``(K) -> list of str``, optional
        Further requirements of a stabilizing design, as violations (e.g. closed-loop
        stability on plants with shifted resonances); a design meets the targets only with
        none.

    Returns
    -------
    K : StateSpace (inputs/outputs named like ``P``'s measurements/controls)
    record : dict
        ``recipe`` ("optimum": the H2 optimum meets the targets; "ltr": the search),
        ``met`` (bool, by the sweep), ``violations`` (of the returned design), ``targets``,
        ``shape_hz``, ``ltr_variance``, ``shape_gain``, ``effort_scale`` (of the returned
        design), ``steps`` (every design tried: ``effort_scale``, ``ltr``, ``score``,
        ``stable``, ``figures`` and ``violations``), ``optimum_score``.
    """
    nw = P.ninputs - ncon
    nz = P.noutputs - nmeas
    Pyu = P[list(range(nz, P.noutputs)), list(range(nw, P.ninputs))]
    w = 2 * np.pi * np.asarray(f_hz, float)
    Gf = _fr(Pyu, w)  # the plant's response, once for every design of the search
    steps: list[_Step] = []

    def judge(K, s: float, ltr: bool, gain: float | None = None) -> _Step:
        K = ct.ss(K.A, K.B, K.C, K.D, P.dt, inputs=list(P.output_labels[nz:]),
                  outputs=list(P.input_labels[nw:]))
        stable = _stable(closed_loop(P, K, nmeas, ncon))
        if stable:
            Ls, S = loop_response(Gf, _fr(K, w), y_index)
            figs = [grid_margins(L, S, f_hz) for L in Ls]
            fig = dict(figs[0])
            for g in figs[1:]:  # every loop must meet the margins: keep the worst
                for k in ("phase_margin_deg", "gain_margin_db", "disk_alpha"):
                    fig[k] = min(fig[k], g[k])
            viol = targets.violations(fig) + (list(extra(K)) if extra is not None else [])
            sc = float(score(K))
        else:
            fig, viol, sc = {}, ["closed loop unstable"], math.inf
        st = _Step(s, ltr, sc, stable, fig, viol, K, gain)
        steps.append(st)
        return st

    opt = judge(solve(P), 1.0, False)
    base = {"targets": asdict(targets), "ltr_variance": float(ltr_variance),
            "shape_gain": float(shape_gain), "optimum_score": opt.score}
    if opt.stable and not opt.violations:
        return opt.K, {**base, "recipe": "optimum", "met": True, "violations": [],
                       "effort_scale": 1.0, "shape_hz": None, "steps": [opt.record()]}
    fc = opt.figures.get("crossover_hz", math.nan)
    if not (isinstance(fc, float) and fc > 0 and math.isfinite(fc)):
        fc = 0.05 * (0.5 / float(P.dt) if P.dt else 1e5)

    def design(s: float, gain: float = shape_gain) -> _Step:
        Pd = ltr_plant(_scale_effort(P, s), nmeas, ncon, ltr_variance, shaped, fc, gain)
        return judge(solve(Pd), s, True, gain if shaped else None)

    ok = lambda st: st.stable and not st.violations  # noqa: E731
    first = design(1.0)
    lo, hi = None, None  # effort scales: infeasible below / feasible
    if ok(first):
        hi, s = 1.0, 1.0
        for _ in range(max_down):
            s /= 2.0
            if ok(design(s)):
                hi = s
            else:
                lo = s
                break
    else:
        lo, s = 1.0, 1.0
        for _ in range(max_up):
            s *= 2.0
            if ok(design(s)):
                hi = s
                break
            lo = s
    if lo is not None and hi is not None:
        for _ in range(bisections):
            mid = math.sqrt(lo * hi)
            if ok(design(mid)):
                hi = mid
            else:
                lo = mid
    good = [st for st in steps if ok(st)]
    if good and shaped:
        # guard: the shaped sensors trusted less (x 100 design noise below the crossover)
        # at the chosen effort scale — a shaping too weak for this plant shows up here
        s0 = min(good, key=lambda st: st.score).effort_scale
        if ok(design(s0, 100.0 * shape_gain)):
            good.append(steps[-1])
    if good:
        best = min(good, key=lambda st: st.score)
    else:
        best = min(steps, key=lambda st: (len(st.violations), st.score))
    return best.K, {**base, "recipe": "ltr", "met": bool(good), "violations": best.violations,
                    "effort_scale": best.effort_scale, "shape_hz": float(fc),
                    "chosen_shape_gain": best.shape_gain,
                    "steps": [st.record() for st in steps]}
