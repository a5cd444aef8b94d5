"""Weighting functions and mixed-sensitivity generalized plants for any plant
(MATLAB Robust Control Toolbox conventions: ``makeweight``, ``augw``, ``mixsyn``).

``augw(G, W1, W2, W3)`` builds, for a plant ``G`` (u -> y, p outputs, m inputs), the
generalized plant with the error ``e = w - y`` as measurement::

    z1 = W1 e,   z2 = W2 u,   z3 = W3 y,   measurement e = w - G u

so that for ``u = K e`` the closed loop ``w -> [z1; z2; z3]`` is
``[W1 S; W2 K S; W3 T]`` with ``S = (I + G K)^-1``, ``T = G K S`` — the S/KS/T
mixed-sensitivity problem. ``mixsyn`` solves it by :func:`synthesis.hinfsyn`. Any of the
weights may be omitted (``None``); a scalar weight is a constant gain on every channel. In
this package a controller closes ``u = K y`` in positive feedback on the measurement: with
``augw``'s measurement ``e = w - G u`` that is the usual negative-feedback loop ``u = K(r - y)``.

``makeweight(dc, (w_c, mag_c), hf)`` is the first-order (or ``order``-th order) weight with
gain ``dc`` at DC, ``hf`` at high frequency and ``|W(j w_c)| = mag_c`` (Skogestad &
Postlethwaite (2.105); MATLAB's ``makeweight``), continuous or, with ``dt``, its bilinear
(Tustin, prewarped at ``w_c``) discretization.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from .errors import SynthesisError
from .result import SynthesisResult

__all__ = ["makeweight", "augw", "mixsyn"]


def makeweight(dc: float, crossover: tuple[float, float] | float, hf: float, dt: float = 0.0,
               order: int = 1) -> ct.StateSpace:
    """Weight with low-frequency gain ``dc``, high-frequency gain ``hf`` and
    ``|W(j w_c)| = mag_c`` at ``crossover = (w_c, mag_c)`` (rad/s; a bare ``w_c`` means
    ``mag_c = 1``).

    Parameters
    ----------
    dc, hf : float
        Gains at DC and at infinite frequency (either < ``mag_c`` < the other).
    crossover : (float, float) or float
        ``(w_c, mag_c)``.
    dt : float
        0: continuous; > 0: Tustin discretization prewarped at ``w_c`` (``w_c < π/dt``).
    order : int
        Number of identical first-order factors (each the ``order``-th root of the gains).

    Returns
    -------
    control.StateSpace (SISO)
    """
    wc, mc = (crossover, 1.0) if np.isscalar(crossover) else crossover
    if not (min(dc, hf) < mc < max(dc, hf)) or min(dc, hf, mc, wc) <= 0:
        raise SynthesisError(f"makeweight: need min(dc, hf) < mag_c < max(dc, hf), all > 0; got dc={dc}, "
                             f"(w_c, mag_c)=({wc}, {mc}), hf={hf}")
    if order < 1:
        raise SynthesisError(f"makeweight: order must be >= 1, got {order}")
    g0, ginf, gc = (x ** (1.0 / order) for x in (dc, hf, mc))
    # W(s) = (ginf s + w0 g0)/(s + w0) with |W(j wc)| = gc
    w0 = wc * math.sqrt((ginf**2 - gc**2) / (gc**2 - g0**2))
    W1 = ct.tf([ginf, w0 * g0], [1.0, w0])
    W = W1
    for _ in range(order - 1):
        W = W * W1
    W = ct.ss(W)
    if dt:
        if wc >= math.pi / dt:
            raise SynthesisError(f"makeweight: crossover {wc:.4g} rad/s beyond Nyquist {math.pi / dt:.4g} rad/s")
        W = ct.c2d(W, dt, method="tustin", prewarp_frequency=wc)
    return W


def _as_weight(W, n: int, dt, name: str):
    """A weight as an n-input system (None: absent; scalar or matrix: static)."""
    if W is None:
        return None
    if np.isscalar(W) or isinstance(W, np.ndarray):
        M = np.atleast_2d(np.asarray(W, float))
        if M.size == 1:
            M = M[0, 0] * np.eye(n)
        if M.shape[1] != n:
            raise SynthesisError(f"augw: {name} has {M.shape[1]} inputs, expected {n}")
        return ct.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((M.shape[0], 0)), M, dt)
    W = ct.ss(W)
    if W.ninputs == 1 and n > 1:
        W = ct.append(*([W] * n))
    if W.ninputs != n:
        raise SynthesisError(f"augw: {name} has {W.ninputs} inputs, expected {n}")
    if bool(W.dt) != bool(dt) or (dt and W.dt is not True and abs(W.dt - dt) > 1e-12 * dt):
        raise SynthesisError(f"augw: {name} has dt = {W.dt}, the plant dt = {dt}")
    return W


def augw(G, W1=None, W2=None, W3=None) -> ct.StateSpace:
    """Mixed-sensitivity generalized plant (see the module docstring).

    Parameters
    ----------
    G : control.StateSpace
        Plant ``u -> y`` (m inputs, p outputs), continuous or discrete.
    W1, W2, W3 : system, scalar, array or None
        Weights on ``e`` (p inputs), ``u`` (m inputs) and ``y`` (p inputs); a SISO weight is
        repeated on every channel.

    Returns
    -------
    control.StateSpace
        Inputs ``[w (p); u (m)]``, outputs ``[z1; z2; z3; e (p)]`` (named), ``nmeas = p``,
        ``ncon = m``.
    """
    G = ct.ss(G)
    p, m, dt = G.noutputs, G.ninputs, G.dt
    ws = [(_as_weight(W1, p, dt, "W1"), "e"), (_as_weight(W2, m, dt, "W2"), "u"), (_as_weight(W3, p, dt, "W3"), "y")]
    if all(W is None for W, _ in ws):
        raise SynthesisError("augw: at least one weight is needed")
    # signals of the open interconnection: inputs [w; u]
    Ain = np.asarray(G.A)
    n = Ain.shape[0]
    Bw = np.zeros((n, p))
    Bu = np.asarray(G.B)
    Cy, Dy = np.asarray(G.C), np.asarray(G.D)
    # e = w - y, y = Cy x + Dy u
    sig = {"e": (-Cy, np.eye(p), -Dy), "u": (np.zeros((m, n)), np.zeros((m, p)), np.eye(m)),
           "y": (Cy, np.zeros((p, p)), Dy)}
    rows_B = [np.hstack([Bw, Bu])]
    zC, zD, names = [], [], []
    off = n
    weight_states = []
    for k, (W, s) in enumerate(ws):
        if W is None:
            continue
        Aw, Bw_, Cw, Dw = (np.asarray(M, float) for M in (W.A, W.B, W.C, W.D))
        Cs, Dws, Dus = sig[s]
        weight_states.append((off, Aw, Bw_ @ Cs, np.hstack([Bw_ @ Dws, Bw_ @ Dus])))
        zC.append((off, Cw, Dw @ Cs))
        zD.append(np.hstack([Dw @ Dws, Dw @ Dus]))
        names += [f"z{k + 1}[{i}]" for i in range(W.noutputs)]
        off += Aw.shape[0]
    N = off
    A = np.zeros((N, N))
    A[:n, :n] = Ain
    B = np.zeros((N, p + m))
    B[:n] = rows_B[0]
    for o, Aw, BC, BD in weight_states:
        k = Aw.shape[0]
        A[o:o + k, o:o + k] = Aw
        A[o:o + k, :n] = BC
        B[o:o + k] = BD
    C = []
    for o, Cw, DC in zC:
        row = np.zeros((Cw.shape[0], N))
        row[:, o:o + Cw.shape[1]] = Cw
        row[:, :n] += DC
        C.append(row)
    Ce, Dwe, Due = sig["e"]
    C.append(np.hstack([Ce, np.zeros((p, N - n))]))
    D = np.vstack(zD + [np.hstack([Dwe, Due])])
    inputs = [f"w[{i}]" for i in range(p)] + [f"u[{i}]" for i in range(m)]
    outputs = names + [f"e[{i}]" for i in range(p)]
    return ct.ss(A, B, np.vstack(C), D, dt, inputs=inputs, outputs=outputs)


def mixsyn(G, W1=None, W2=None, W3=None, **hinfsyn_options) -> SynthesisResult:
    """S/KS/T mixed-sensitivity H∞ controller: :func:`synthesis.hinfsyn` on
    :func:`augw` ``(G, W1, W2, W3)``. Returns ``(K, CL, gamma, info)`` with ``u = K e``,
    ``e = r - y`` (negative feedback), ``||[W1 S; W2 K S; W3 T]||∞ <= gamma``."""
    from .hinf import hinfsyn

    G = ct.ss(G)
    P = augw(G, W1, W2, W3)
    return hinfsyn(P, G.noutputs, G.ninputs, **hinfsyn_options)
