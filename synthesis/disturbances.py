"""Disturbance and noise models of a servo loop: shaping filters, discretization of continuous
noise intensities, periodic (RRO) harmonics and the PES 3σ budget.

Conventions (as :mod:`synthesis.plant`): a continuous white noise of two-sided intensity
``V`` [unit² s] has ``E[n(t) n(τ)] = V δ(t - τ)``; its one-sided PSD is ``2 V`` [unit²/Hz].
Shaping filters are continuous systems driven by unit-intensity white noise; discrete ones
by unit-variance white noise.

- :func:`resonance`, :func:`first_order`: the usual drive disturbance shapes (fan/windage
  resonances, rotational vibration, sensor noise roll-off), with the gain that gives a
  requested RMS;
- :func:`discretize_noise`: the exact discrete equivalent of a continuously excited filter
  (Van Loan 1978: ``Q_d = ∫_0^dt e^{As} B V B' e^{A's} ds``), for sampled-data designs
  (``plant.discretize`` assumes held inputs; noise is not held);
- :func:`sampled_white_variance`: the variance ``V / dt`` of white noise ``V`` seen through
  an ideal anti-aliasing filter at the sampling rate;
- :func:`rro_harmonics`: Fourier amplitudes of a repeatable runout given per servo sector;
- :func:`pes_budget`: σ of one closed-loop output per disturbance channel (stochastic by the
  H2 norm of its column, periodic by the loop's response at the harmonics) and the total 3σ.
"""

from __future__ import annotations

import math
from typing import Mapping

import control as ct
import numpy as np
import scipy.linalg as sla

from .errors import SynthesisError
from .freqresp import FEW_POINTS, Response
from .threads import small_dense_kernel
from .lti_norms import h2norm

__all__ = ["resonance", "first_order", "discretize_noise", "sampled_white_variance", "rro_harmonics",
           "harmonic_sigma", "pes_budget"]


def resonance(f_hz: float, zeta: float, rms: float | None = None, gain: float = 1.0) -> ct.StateSpace:
    """``gain w² / (s² + 2 ζ w s + w²)`` (``w = 2π f``) driven by unit-intensity white noise;
    with ``rms`` the gain is set so that the output RMS is ``rms`` (``σ² = gain² w /(4 ζ)``,
    the H2 norm of the resonance)."""
    if f_hz <= 0 or zeta <= 0:
        raise SynthesisError(f"resonance: need f > 0 and zeta > 0, got f={f_hz}, zeta={zeta}")
    w = 2.0 * math.pi * f_hz
    if rms is not None:
        gain = rms / math.sqrt(w / (4.0 * zeta))
    return ct.ss([[0.0, 1.0], [-w * w, -2.0 * zeta * w]], [[0.0], [gain * w * w]], [[1.0, 0.0]], [[0.0]])


def first_order(f_hz: float, rms: float) -> ct.StateSpace:
    """Low-pass ``a / (s + w)`` (``w = 2π f``) with output RMS ``rms`` for unit-intensity input
    (``σ² = a² / (2 w)``): e.g. a sensor-noise floor rolled off at ``f``."""
    w = 2.0 * math.pi * f_hz
    return ct.ss([[-w]], [[rms * math.sqrt(2.0 * w)]], [[1.0]], [[0.0]])


def sampled_white_variance(intensity: float, dt: float) -> float:
    """Variance of white noise of two-sided intensity ``V`` sampled every ``dt`` behind an
    ideal anti-aliasing filter at the Nyquist frequency: ``V / dt``."""
    return intensity / dt


def discretize_noise(G: ct.StateSpace, dt: float, intensity=1.0) -> ct.StateSpace:
    """Discrete filter, driven by unit-variance white noise (one input per state), whose
    state and output statistics at the sampling instants equal those of the continuous
    filter ``G`` driven by white noise of intensity ``intensity`` (scalar or (m, m)).

    ``x_{k+1} = e^{A dt} x_k + L v_k``, ``L L' = Q_d`` (Van Loan); ``y_k = C x_k`` (the direct
    feedthrough of ``G`` must be zero: white noise has no finite samples).
    """
    A, B, C, D = (np.asarray(M, float) for M in (G.A, G.B, G.C, G.D))
    if np.any(D):
        raise SynthesisError("discretize_noise: the filter must be strictly proper (sampled white noise is undefined)")
    n, m = B.shape
    V = np.atleast_2d(np.asarray(intensity, float)) * (np.eye(m) if np.ndim(intensity) == 0 else 1.0)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A * dt, B @ V @ B.T * dt, A.T * dt
    E = sla.expm(M)
    Ad = E[n:, n:].T
    Qd = Ad @ E[:n, n:]
    Qd = 0.5 * (Qd + Qd.T)
    w, U = np.linalg.eigh(Qd)
    L = U * np.sqrt(np.maximum(w, 0.0))[None, :]
    return ct.ss(Ad, L, C, np.zeros((C.shape[0], n)), dt)


def rro_harmonics(rro: np.ndarray, rev_hz: float, n_max: int | None = None):
    """Harmonics of a repeatable runout given as one value per servo sector over a revolution.

    Returns ``(f_hz, amplitude, phase)``: frequencies ``k rev_hz`` (k = 1..n_max, default all
    below the sector Nyquist), peak amplitudes and phases (rad) such that
    ``rro(t) = mean + Σ a_k cos(2π f_k t + φ_k)``.
    """
    r = np.asarray(rro, float)
    K = r.size
    X = np.fft.rfft(r - r.mean()) / K
    k = np.arange(X.size)
    keep = (k >= 1) & (k < (K + 1) // 2 if n_max is None else (k >= 1) & (k <= n_max))
    a = 2.0 * np.abs(X[keep])
    return k[keep] * rev_hz, a, np.angle(X[keep])


@small_dense_kernel(lambda H, *a, **k: H.nstates)
def harmonic_sigma(H: ct.StateSpace, f_hz, amplitude) -> float:
    """RMS of the steady-state response of a SISO system ``H`` to ``Σ a_k cos(2π f_k t + φ)``:
    ``sqrt(Σ |H(j2πf_k)|² a_k² / 2)`` (continuous or discrete ``H``).

    ``H`` at the harmonics through one Schur form (:class:`synthesis.freqresp.Response`,
    ``O(n²)`` a harmonic), confirmed by LU solves at the :data:`HARMONIC_CHECKS` harmonics of
    largest ``|H| a``: a disagreement beyond ``1e-9`` of the largest ``|H|`` there (measured
    on the default design's closed loops: ``<= 5e-13``) recomputes every harmonic by LU."""
    f = np.asarray(f_hz, float).reshape(-1)
    a = np.broadcast_to(np.asarray(amplitude, float), f.shape)
    r = Response.of(H)
    w = 2 * np.pi * f
    g = r.at(w)[:, 0, 0]
    if r.n and f.size >= FEW_POINTS:
        k = np.argsort(np.abs(g) * a)[-HARMONIC_CHECKS:]
        e = r.exact(w[k])[:, 0, 0]
        if np.any(np.abs(g[k] - e) > 1e-9 * np.max(np.abs(e))):
            g = r.exact(w)[:, 0, 0]
    return float(np.sqrt(np.sum(np.abs(g) ** 2 * a ** 2) / 2.0))


#: Harmonics of :func:`harmonic_sigma` confirmed by an LU solve.
HARMONIC_CHECKS = 3


def pes_budget(CL: ct.StateSpace, output: str, stochastic: Mapping[str, object] | None = None,
               harmonics: Mapping[str, tuple] | None = None) -> dict:
    """σ of the closed-loop output ``output`` per disturbance channel and the total 3σ.

    Parameters
    ----------
    CL : control.StateSpace
        Closed loop with named inputs/outputs (white unit-intensity or unit-variance inputs).
    output : str
    stochastic : {label: input name or list of names}
        Channels whose σ is the H2 norm of the corresponding column(s).
    harmonics : {label: (input name, f_hz, amplitude)}
        Periodic channels (RRO): σ from the response at the harmonics.

    Returns
    -------
    dict ``{"sigma": {label: σ}, "total_sigma": σ, "3sigma": 3σ}`` (units of ``output``);
    channels are uncorrelated, so the variances add.
    """
    outs, ins = list(CL.output_labels), list(CL.input_labels)
    if output not in outs:
        raise SynthesisError(f"pes_budget: no output {output!r} (outputs: {', '.join(outs)})")
    io = outs.index(output)
    sig = {}
    for label, names in (stochastic or {}).items():
        names = [names] if isinstance(names, str) else list(names)
        bad = [nm for nm in names if nm not in ins]
        if bad:
            raise SynthesisError(f"pes_budget: {label}: no input {bad[0]!r}")
        idx = [ins.index(nm) for nm in names]
        sub = ct.ss(CL.A, np.asarray(CL.B)[:, idx], np.asarray(CL.C)[io:io + 1], np.asarray(CL.D)[io:io + 1][:, idx], CL.dt)
        sig[label] = h2norm(sub)
    for label, (name, f, a) in (harmonics or {}).items():
        if name not in ins:
            raise SynthesisError(f"pes_budget: {label}: no input {name!r}")
        j = ins.index(name)
        sub = ct.ss(CL.A, np.asarray(CL.B)[:, j:j + 1], np.asarray(CL.C)[io:io + 1], np.asarray(CL.D)[io:io + 1, j:j + 1], CL.dt)
        sig[label] = harmonic_sigma(sub, f, a)
    total = float(math.sqrt(sum(v * v for v in sig.values())))
    return {"sigma": sig, "total_sigma": total, "3sigma": 3.0 * total}
