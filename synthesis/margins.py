"""Stability margins of servo loops broken one control input at a time: classical gain and
phase margins and the symmetric disk margin, from the loop's frequency response.

Conventions as in :mod:`synthesis.analysis`: a controller closes ``u = K y`` (positive
feedback); the loop broken at control input ``i`` is written in negative-feedback form,
``L_i = -K_i (I - G_k K_k)^-1 G_i`` (the other loops closed), so that ``S = 1/(1 + L)``.
Frequencies are rad/s inside, Hz in :class:`Margins`.

Examples
--------
>>> import control as ct
>>> a, gm_db, pm_deg = disk_margin(ct.ss(ct.tf([1.0], [1.0, 0.0])))   # L = 1/s
>>> round(float(a), 4), gm_db, round(pm_deg, 2)                         # |S - 1/2| = 1/2
(2.0, inf, 90.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from ._lti import ssdata, timebase
from .freqresp import Response
from .threads import small_dense_kernel

__all__ = ["Margins", "loop_margins", "disk_margin", "classical_margins", "broken_loop"]


def _loop_at_input(G, K, i: int):
    """SISO loop transfer (negative-feedback form) broken at control input ``i``, the other
    loops closed: ``L_i = -K_i (I - G_k K_k)^-1 G_i``."""
    nu = G.ninputs
    Kss, Gss = ct.ss(K), ct.ss(G)
    keep = [j for j in range(nu) if j != i]
    Tyv = _feedback_pos(Gss[:, keep], Kss[keep, :], Gss[:, [i]]) if keep else Gss[:, [i]]
    return -(Kss[[i], :] * Tyv)


def _feedback_pos(Gk, Kk, Gi):
    """``(I - Gk Kk)^-1 Gi`` as a StateSpace."""
    ny = Gk.noutputs
    I = ct.ss([], [], [], np.eye(ny), Gk.dt)
    Sy = ct.feedback(I, Gk * Kk, sign=1)
    return Sy * Gi


@dataclass
class Margins:
    """Classical and disk margins of one loop (broken at one control input)."""

    loop: str
    gain_margin: float  # absolute ratio (inf if none)
    gain_margin_db: float
    phase_margin_deg: float
    gain_crossover_hz: float
    phase_crossover_hz: float
    disk_alpha: float
    disk_gain_margin_db: float
    disk_phase_margin_deg: float
    stable: bool = True
    extra: dict = field(default_factory=dict)


def disk_margin(L, f_min: float = 0.1, f_max: float | None = None, npts: int = 4000,
                evaluator=None) -> tuple[float, float, float]:
    """Symmetric disk margin of a SISO loop ``L`` (negative-feedback form).

    ``alpha = 1/max_w |S(jw) - 1/2|`` with ``S = 1/(1 + L)`` (Seiler, Packard & Gahinet 2020,
    skew 0), evaluated on a log frequency grid refined around the peak (the loop of a
    stable closed loop; closed-loop stability is checked separately). Returns
    ``(alpha, gain margin dB, phase margin deg)`` with the disk-based gain range
    ``[(2 - a)/(2 + a), (2 + a)/(2 - a)]`` and phase ``2 arctan(a/2)``. ``evaluator``: a
    ``w -> L(jw)`` of ``L`` to use (default :func:`_L_evaluator`; :func:`loop_margins` shares
    one with :func:`classical_margins`).
    """
    peak, _ = _disk_peak(L, f_min, f_max, npts, evaluator)
    if not math.isfinite(peak) or peak <= 0:
        return 0.0, 0.0, 0.0
    a = 1.0 / peak
    gm = math.inf if a >= 2 * (1 - 1e-9) else 20 * math.log10((2 + a) / (2 - a))
    pm = math.degrees(2 * math.atan(a / 2))
    return a, gm, pm


def _disk_peak(L, f_min: float, f_max: float | None, npts: int, evaluator=None
               ) -> tuple[float, float]:
    """``(max |S - 1/2|, frequency of the max in rad/s)`` of :func:`disk_margin`: the grid's
    largest value refined by a bounded search between its neighbours (NaN frequency when the
    peak is not finite)."""
    from scipy.optimize import minimize_scalar

    dt = timebase(L)
    if f_max is None:
        f_max = 0.5 / dt if dt else 1e6
    w = 2 * np.pi * np.logspace(np.log10(f_min), np.log10(f_max), npts)
    ev = evaluator or _L_evaluator(L)
    with np.errstate(all="ignore"):
        val = np.abs(1.0 / (1.0 + ev(w)) - 0.5)
    val = np.where(np.isfinite(val), val, np.inf)
    k = int(np.argmax(val))
    if math.isfinite(val[k]) and 0 < k < w.size - 1:
        res = minimize_scalar(lambda x: -abs(1.0 / (1.0 + ev(np.array([x]))[0]) - 0.5),
                              bounds=(w[k - 1], w[k + 1]), method="bounded")
        if -res.fun > val[k]:
            return float(-res.fun), float(res.x)
        return float(val[k]), float(w[k])
    return float(val[k]), float(w[k]) if math.isfinite(val[k]) else math.nan


def _L_eval(L, w):
    """``L`` (SISO) at the frequencies ``w`` (rad/s)."""
    return _L_evaluator(L)(w)


def _L_evaluator(L):
    """A function ``w -> L(jw)`` (or ``L(e^{jw dt})``) of a SISO ``L``, with the choice of
    method and the modal decomposition made once (the margin searches evaluate one point at
    a time; recomputing eig and cond at every point cost ~0.25 s each on the ~100-state loops
    of a dual-stage design): the modal form when its eigenvectors are well conditioned, else
    resolvent solves."""
    A, B, C, D = ssdata(L)
    dt = timebase(L)
    d0 = complex(D[0, 0]) if D.size else 0.0
    n = A.shape[0]

    def points(w):
        return np.exp(1j * np.asarray(w, float) * dt) if dt else 1j * np.asarray(w, float)

    if n == 0:
        return lambda w: np.full(np.shape(w), d0)
    try:
        lam, V = np.linalg.eig(A)
        if np.linalg.cond(V) < 1e10:
            cv, vb = (C @ V)[0], np.linalg.solve(V, B)[:, 0]
            return lambda w: (cv * vb / (points(w)[:, None] - lam[None, :])).sum(axis=1) + d0
    except np.linalg.LinAlgError:
        pass
    # resolvent solves, a block of frequencies at a time ((F, n, n) complex at once is
    # 16 F n^2 bytes: 4000 frequencies at n = 60 would be 230 MB). (A Schur form with
    # triangular solves is O(n^2) a point, but on these badly scaled loops its error reached
    # 5e-4 of |L| where |L| is small, even after balancing; LU of sI - A is exact to 1e-10.)
    eye = np.eye(n)[None]

    def resolvent(w):
        s = points(w)
        out = np.empty(s.shape, dtype=complex)
        for a in range(0, s.size, _EVAL_BLOCK):
            sb = s[a:a + _EVAL_BLOCK]
            x = np.linalg.solve(sb[:, None, None] * eye - A[None],
                                np.broadcast_to(B, (sb.size,) + B.shape))
            out[a:a + _EVAL_BLOCK] = (C[None] @ x)[:, 0, 0] + d0
        return out

    return resolvent


def _grid_memo(ev):
    """``ev`` (a ``w -> L(jw)``) that keeps its last evaluation on a grid (more than one
    frequency) and returns it, read-only, when asked for the same grid again."""
    last: list = [None, None]

    def f(w):
        w = np.asarray(w, float)
        if last[0] is not None and w.shape == last[0].shape and np.array_equal(w, last[0]):
            return last[1]
        out = ev(w)
        if w.size > 1:
            out = np.asarray(out)
            out.flags.writeable = False
            last[0], last[1] = w.copy(), out
        return out

    f.grid = lambda: None if last[0] is None else (last[0], last[1])
    return f


#: Frequencies per block of resolvent solves in :func:`_L_evaluator`.
_EVAL_BLOCK = 256


def classical_margins(L, f_min: float = 0.1, f_max: float | None = None, npts: int = 4000,
                      evaluator=None):
    """Gain margin (ratio), phase margin (deg) and their crossover frequencies (rad/s) of a
    SISO loop ``L`` (negative-feedback form) from its frequency response.

    Crossings are bracketed on a log grid and refined by Brent's method (robust for the
    high-order, badly scaled loops where the polynomial method of
    :func:`control.stability_margins` loses accuracy). Returns
    ``(gm, pm, w_pc, w_gc)``; ``inf``/``nan`` when there is no crossing. ``evaluator``: as
    in :func:`disk_margin`.
    """
    from scipy.optimize import brentq

    dt = timebase(L)
    if f_max is None:
        f_max = 0.5 / dt * 0.9999 if dt else 1e6
    w = 2 * np.pi * np.logspace(np.log10(f_min), np.log10(f_max), npts)
    ev = evaluator or _L_evaluator(L)
    Lw = ev(w)
    mag = np.abs(Lw)

    def Lat(x):
        return ev(np.array([x]))[0]

    pm, wgc = math.inf, math.nan
    d = np.log(np.maximum(mag, 1e-300))
    for k in np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:])):
        wc = brentq(lambda x: np.log(abs(Lat(x))), w[k], w[k + 1], xtol=1e-12 * w[k])
        ph = math.degrees(np.angle(-Lat(wc)))  # phase of L relative to -180 deg
        m = abs(ph)
        if m < abs(pm) or not math.isfinite(pm):
            pm, wgc = (ph if ph >= 0 else ph), wc
    gm, wpc = math.inf, math.nan
    im = Lw.imag
    for k in np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:])):
        if Lw[k].real >= 0 and Lw[k + 1].real >= 0:
            continue
        wc = brentq(lambda x: Lat(x).imag, w[k], w[k + 1], xtol=1e-12 * w[k])
        val = Lat(wc)
        if val.real < 0:
            g = 1.0 / abs(val)
            if abs(math.log(g)) < abs(math.log(gm)) if math.isfinite(gm) else True:
                gm, wpc = g, wc
    return gm, pm, wpc, wgc


def broken_loop(M: np.ndarray, i: int) -> np.ndarray:
    """(F,) complex: the loop broken at control input ``i`` (negative-feedback form, the
    other loops closed) from ``M = K G`` ((F, nu, nu), the positive-feedback ``u -> u``
    response on a grid): ``L_i = -(M_ii + M_io (I - M_oo)^-1 M_oi)`` (push-through form of
    ``-K_i (I - G_o K_o)^-1 G_i``, :func:`_loop_at_input`)."""
    nu = M.shape[1]
    o = [j for j in range(nu) if j != i]
    Mi = M[:, i, i]
    if o:
        X = np.linalg.solve(np.eye(len(o))[None] - M[:, o][:, :, o], M[:, o][:, :, [i]])
        Mi = Mi + (M[:, [i]][:, :, o] @ X)[:, 0, 0]
    return -Mi


def _parts_evaluator(gr: Response, kr: Response, i: int):
    """``w -> L_i`` (:func:`broken_loop`) from the responses of the plant and the controller."""
    return lambda w: broken_loop(kr.at(w) @ gr.at(w), i)


#: The margins located on the grid of :func:`_parts_evaluator` are kept when the broken
#: loop's own state space (per-point LU) agrees at the grid points next to every reported
#: frequency within this, relative to ``max(1, |L|)`` (measured: <= 1e-11 on the default
#: design's loops); else they are recomputed on the broken loop.
PARTS_RTOL = 1e-8


def _margins_on(L, ev) -> tuple:
    """``(gm, pm, w_pc, w_gc, peak, w_peak)`` of the loop ``L`` evaluated by ``ev``: one grid
    for both margins, the disk margin's ending where the classical one does, 1e-4 below the
    Nyquist frequency of a sampled loop (whose response is flat there: the peak of
    ``|S - 1/2|`` moves by ~1e-8 at most)."""
    dt = timebase(L)
    gm, pm, wpc, wgc = classical_margins(L, evaluator=ev)
    peak, wpk = _disk_peak(L, 0.1, 0.5 / dt * 0.9999 if dt else None, 4000, ev)
    return gm, pm, wpc, wgc, peak, wpk


@small_dense_kernel(lambda G, K, *a, **k: G.nstates + K.nstates)
def loop_margins(G, K, names=None) -> list[Margins]:
    """Gain, phase and disk margins loop-at-a-time at every control input.

    Parameters
    ----------
    G : StateSpace
        Plant from controls ``u`` to measurements ``y`` (the ``P22`` block).
    K : StateSpace
        Controller ``u = K y``.
    names : list[str], optional
        Loop names (default ``G.input_labels``).

    Returns
    -------
    list of Margins, one per control input. ``extra["route"]``: ``"parts"`` or ``"loop"``.

    The classical margins (:func:`classical_margins`) and the disk margin
    (:func:`disk_margin`) of each broken loop are located on one 4000-point grid evaluated
    from the frequency responses of ``G`` and ``K`` (:class:`synthesis.freqresp.Response`:
    one Schur form each, ``O(n^2)`` a point; the loop itself, with both sets of states, is
    evaluated less accurately that way: :mod:`synthesis.freqresp`) and refined by Brent's
    method. Then the broken loop's state space (:func:`_loop_at_input`) is solved by LU at
    the grid points next to each reported frequency; if it disagrees by more than
    :data:`PARTS_RTOL`, every figure is recomputed on that state space (``route = "loop"``).
    """
    names = list(G.input_labels) if names is None else list(names)
    gr, kr = Response.of(G), Response.of(K)
    out = []
    for i in range(G.ninputs):
        L = _loop_at_input(G, K, i)
        fast = _grid_memo(_parts_evaluator(gr, kr, i))
        gm, pm, wpc, wgc, peak, wpk = _margins_on(L, fast)
        route = "parts"
        wg = fast.grid()
        ws = [w for w in (wpc, wgc, wpk) if w is not None and np.isfinite(w)]
        if wg is not None and ws:
            k = np.unique(np.clip(np.searchsorted(wg[0], ws), 1, wg[0].size - 1)[:, None]
                          - np.array([[1, 0]]))
            ref = _L_evaluator(L)(wg[0][k])
            if np.any(np.abs(wg[1][k] - ref) > PARTS_RTOL * np.maximum(1.0, np.abs(ref))):
                gm, pm, wpc, wgc, peak, wpk = _margins_on(L, _grid_memo(_L_evaluator(L)))
                route = "loop"
        if not math.isfinite(peak) or peak <= 0:
            a, dgm, dpm = 0.0, 0.0, 0.0
        else:
            a = 1.0 / peak
            dgm = math.inf if a >= 2 * (1 - 1e-9) else 20 * math.log10((2 + a) / (2 - a))
            dpm = math.degrees(2 * math.atan(a / 2))
        fac = 1.0 / (2 * math.pi)
        gm = float(gm) if gm is not None else math.inf
        out.append(
            Margins(
                loop=names[i],
                gain_margin=gm,
                gain_margin_db=20 * math.log10(gm) if 0 < gm < math.inf else math.inf,
                phase_margin_deg=float(pm) if pm is not None else math.inf,
                gain_crossover_hz=float(wgc) * fac if wgc is not None and np.isfinite(wgc) else math.nan,
                phase_crossover_hz=float(wpc) * fac if wpc is not None and np.isfinite(wpc) else math.nan,
                disk_alpha=a,
                disk_gain_margin_db=dgm,
                disk_phase_margin_deg=dpm,
                extra={"route": route},
            )
        )
    return out
