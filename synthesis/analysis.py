"""Closed-loop analysis of servo loops: norms, PES sigma, sensitivity, frequency-response
plots, simulation (the loops' stability margins: :mod:`synthesis.margins`).

Conventions: a controller closes ``u = K y`` (positive feedback, as returned by
:func:`synthesis.h2syn`/:func:`synthesis.hinfsyn`/:func:`synthesis.lqg`); for a plant ``G``
(``u -> y``) the loop broken at the plant output is ``L = -G K`` so that the classical
negative-feedback formulas apply: ``S = (I + L)^-1 = (I - G K)^-1``, ``T = I - S``.

Noise convention (see :mod:`synthesis.plant`): continuous-time exogenous inputs are white
with unit intensity, discrete-time ones white with unit variance, so the RMS (1 sigma) value
of an output is the H2 norm of its row of the closed loop, Chen (4.16)-(4.22)/(4.76)-(4.80).

Examples
--------
>>> import control as ct
>>> G = ct.tf([4.0], [1.0, 0.4, 4.0])   # w = 2, zeta = 0.1
>>> round(h2norm(ct.ss(G)), 4)           # sqrt(w/(4 zeta)) (REFERENCES.md)
2.2361
>>> round(hinfnorm(ct.ss(G))[0], 4)      # 1/(2 zeta sqrt(1 - zeta^2))
5.0252
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from ._lti import balance_states, is_stable, ssdata, timebase
from .errors import SynthesisError
from .lti_norms import _gramian_c, h2norm, hinfnorm

__all__ = [
    "h2norm",
    "hinfnorm",
    "pes_sigma",
    "output_rms",
    "sensitivity",
    "freqresp_sv",
    "plot_bode",
    "plot_sensitivity",
    "simulate",
    "step_metrics",
    "StepMetrics",
    "runout_rejection",
    "perturb_modes",
]


# --------------------------------------------------------------------------------------
# PES statistics
# --------------------------------------------------------------------------------------
def output_rms(CL, outputs=None, inputs=None) -> dict[str, float]:
    """RMS (1 sigma) of closed-loop outputs driven by unit-intensity (or unit-variance) white
    exogenous inputs: the H2 norm of each output row. ``outputs``/``inputs`` select by name."""
    outs = list(CL.output_labels) if outputs is None else list(outputs)
    ins = list(CL.input_labels) if inputs is None else list(inputs)
    for name in outs:
        if name not in CL.output_labels:
            raise SynthesisError(f"closed loop has no output {name!r}; it has {list(CL.output_labels)}")
    for name in ins:
        if name not in CL.input_labels:
            raise SynthesisError(f"closed loop has no input {name!r}; it has {list(CL.input_labels)}")
    sub = CL[[CL.output_labels.index(o) for o in outs], [CL.input_labels.index(i) for i in ins]]
    A, B, C, D = ssdata(sub)
    dt = timebase(CL)
    if not is_stable(A, dt):
        return {o: math.inf for o in outs}
    if A.shape[0]:
        A, B, C, _ = balance_states(A, B, C)
    W = _gramian_c(A, B, dt) if A.shape[0] else np.zeros((0, 0))
    var = np.einsum("ij,jk,ik->i", C, W, C) + (np.sum(D**2, axis=1) if dt else 0.0)
    if not dt:
        var = np.where(np.any(D != 0, axis=1), math.inf, var)
    return {o: float(np.sqrt(max(v, 0.0))) for o, v in zip(outs, var)}


def pes_sigma(CL, output: str = "pes", inputs=None) -> tuple[float, float]:
    """(sigma, 3 sigma) of the PES (or any named output) from the noise intensities.

    The exogenous inputs of the plant are normalized to unit intensity (continuous) or unit
    variance (discrete), so ``sigma = ||T_{w -> pes}||_2`` (Chen sec. 6.4.2: 3 sigma_pes less
    than 10 % of the track pitch is the usual guideline).
    """
    s = output_rms(CL, [output], inputs)[output]
    return s, 3.0 * s


# --------------------------------------------------------------------------------------
# sensitivity (margins: :mod:`synthesis.margins`)
# --------------------------------------------------------------------------------------
def sensitivity(G, K):
    """Output sensitivity ``S = (I - G K)^-1`` and ``T = I - S`` of the loop ``u = K y``.

    ``G``: plant ``u -> y`` (ny x nu), ``K``: controller ``y -> u``. Returns ``(S, T)`` as
    StateSpace objects (inputs: output disturbances, outputs: y).
    """
    if G.noutputs != K.ninputs or G.ninputs != K.noutputs:
        raise SynthesisError(
            f"sensitivity: plant is {G.noutputs}x{G.ninputs} but controller is {K.noutputs}x{K.ninputs}"
        )
    L = -(G * K)  # negative-feedback loop transfer at the plant output
    I = ct.ss([], [], [], np.eye(G.noutputs), G.dt)
    S = ct.feedback(I, L, sign=-1)
    T = ct.feedback(L, I, sign=-1)
    return S, T


# --------------------------------------------------------------------------------------
# frequency responses and plots
# --------------------------------------------------------------------------------------
def _freqs(systems, f=None):
    if f is not None:
        return np.asarray(f, dtype=float)
    fmax = 1e5
    dts = [timebase(s) for s in systems if timebase(s)]
    if dts:
        fmax = min(fmax, 0.499 / max(dts))
    return np.logspace(1, np.log10(fmax), 800)


def freqresp_sv(sys, f_hz) -> np.ndarray:
    """Largest singular value of ``sys`` at frequencies ``f_hz`` (Hz): (F,)."""
    A, B, C, D = ssdata(sys)
    dt = timebase(sys)
    w = 2 * np.pi * np.asarray(f_hz, dtype=float)
    s = np.exp(1j * w * dt) if dt else 1j * w
    out = np.empty(s.size)
    n = A.shape[0]
    for k, sk in enumerate(s):
        G = D + (C @ np.linalg.solve(sk * np.eye(n) - A, B) if n else 0.0)
        out[k] = np.linalg.norm(G, 2)
    return out


def plot_bode(systems: dict, path, f_hz=None, title: str = "", ylabel: str = "magnitude") -> None:
    """Bode magnitude/phase (SISO) or largest singular value (MIMO) of named systems to ``path``.

    ``systems``: {label: StateSpace}. Axes in Hz and dB/degrees, labelled with units.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    f = _freqs(list(systems.values()), f_hz)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for label, sys in systems.items():
        dt = timebase(sys)
        w = 2 * np.pi * f
        if sys.ninputs == 1 and sys.noutputs == 1:
            resp = sys(np.exp(1j * w * dt) if dt else 1j * w)
            resp = np.asarray(resp).reshape(-1)
            ax1.semilogx(f, 20 * np.log10(np.maximum(np.abs(resp), 1e-300)), label=label)
            ax2.semilogx(f, np.degrees(np.unwrap(np.angle(resp))), label=label)
        else:
            ax1.semilogx(f, 20 * np.log10(np.maximum(freqresp_sv(sys, f), 1e-300)), label=f"{label} (max sv)")
    ax1.set_ylabel(f"{ylabel} [dB]")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax1.grid(True, which="both", alpha=0.3)
    ax2.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    if title:
        ax1.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sensitivity(S, T, path, f_hz=None, title: str = "Sensitivity") -> None:
    """|S| and |T| (largest singular values) in dB over frequency in Hz, to ``path``."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    f = _freqs([S, T], f_hz)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogx(f, 20 * np.log10(np.maximum(freqresp_sv(S, f), 1e-300)), label="|S| (error sensitivity)")
    ax.semilogx(f, 20 * np.log10(np.maximum(freqresp_sv(T, f), 1e-300)), label="|T| (complementary)")
    ax.axhline(6.0, color="gray", lw=0.8, ls="--", label="6 dB")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------------------
# time simulation with saturation
# --------------------------------------------------------------------------------------
@dataclass
class StepMetrics:
    """Step-response figures of one output."""

    final: float
    overshoot: float  # relative to the step size (0.05 = 5 %)
    settling_time: float  # s, last entry into the band
    band: float  # absolute band half-width used
    peak_control: dict


def simulate(G, K, t_end: float, dt_sim: float, r=None, r_input: str | None = None,
             u_limit=None, x0=None):
    """Time response of the loop ``u = sat(K y)`` with a plant ``G`` driven by a signal ``r``.

    Parameters
    ----------
    G : StateSpace
        Plant with inputs ``[r_input (optional), u]`` and outputs ``[..., y]``: the last
        ``K.noutputs`` inputs are the controls, the last ``K.ninputs`` outputs are measured.
    K : StateSpace
        Controller (continuous or discrete). A continuous controller is discretized (ZOH) at
        ``dt_sim``; a discrete one runs at its own rate with zero-order hold on ``u``.
    t_end, dt_sim : float
        Duration and plant integration step, s (the plant is discretized exactly by ZOH at
        ``dt_sim``; a discrete ``K`` needs ``K.dt`` to be an integer multiple of ``dt_sim``).
    r : callable t -> (nr,) array, or None
        Exogenous input (e.g. a reference/runout step) entering the first inputs of ``G``.
    u_limit : float or (nu,) array, optional
        Symmetric actuator saturation ``|u_j| <= u_limit_j``.

    Returns
    -------
    t : (T,) array, y : (T, noutputs) array, u : (T, nu) array
    """
    nu, ny = K.noutputs, K.ninputs
    nr = G.ninputs - nu
    A, B, C, D = ssdata(G)
    Dyu = D[-ny:, nr:]
    if np.any(Dyu):
        raise SynthesisError("simulate: the plant must be strictly proper from u to y")
    Gd = ct.c2d(ct.ss(A, B, C, D), dt_sim, "zoh") if not timebase(G) else ct.ss(A, B, C, D, timebase(G))
    if timebase(G) and abs(timebase(G) - dt_sim) > 1e-12 * dt_sim:
        raise SynthesisError("simulate: a discrete plant must be simulated at its own sample time")
    Ad, Bd, Cd, Dd = ssdata(Gd)
    kdt = timebase(K)
    if kdt:
        ratio = kdt / dt_sim
        hold = int(round(ratio))
        if abs(ratio - hold) > 1e-9 * ratio or hold < 1:
            raise SynthesisError(f"simulate: controller sample time {kdt} is not a multiple of dt_sim={dt_sim}")
        Ka, Kb, Kc, Kd = ssdata(K)
    else:
        hold = 1
        Ka, Kb, Kc, Kd = ssdata(ct.c2d(ct.ss(*ssdata(K)), dt_sim, "zoh"))
    lim = None if u_limit is None else np.broadcast_to(np.asarray(u_limit, dtype=float), (nu,))
    nsteps = int(round(t_end / dt_sim)) + 1
    t = np.arange(nsteps) * dt_sim
    x = np.zeros(Ad.shape[0]) if x0 is None else np.asarray(x0, dtype=float)
    xk = np.zeros(Ka.shape[0])
    Y = np.empty((nsteps, Cd.shape[0]))
    U = np.empty((nsteps, nu))
    u = np.zeros(nu)
    for k in range(nsteps):
        rk = np.asarray(r(t[k]), dtype=float).reshape(nr) if (r is not None and nr) else np.zeros(nr)
        yk = Cd @ x + Dd[:, :nr] @ rk
        if k % hold == 0:
            ymeas = yk[-ny:]
            u = Kc @ xk + Kd @ ymeas
            if lim is not None:
                u = np.clip(u, -lim, lim)
            xk = Ka @ xk + Kb @ ymeas
        Y[k], U[k] = yk, u
        x = Ad @ x + Bd[:, :nr] @ rk + Bd[:, nr:] @ u
    return t, Y, U


def step_metrics(t, y, step: float, band: float = 0.05, u=None, u_names=None) -> StepMetrics:
    """Overshoot and settling time into ``+-band*|step|`` of a step response ``y(t)``."""
    y = np.asarray(y, dtype=float)
    err = np.abs(y - step)
    tol = band * abs(step)
    outside = np.flatnonzero(err > tol)
    if outside.size == 0:
        ts = float(t[0])
    elif outside[-1] == len(t) - 1:
        ts = math.inf
    else:
        ts = float(t[outside[-1] + 1])
    over = float(max(0.0, (np.max(np.sign(step) * y) - abs(step)) / abs(step)))
    pk = {}
    if u is not None:
        names = u_names or [f"u{j}" for j in range(u.shape[1])]
        pk = {n: float(np.max(np.abs(u[:, j]))) for j, n in enumerate(names)}
    return StepMetrics(final=float(y[-1]), overshoot=over, settling_time=ts, band=tol, peak_control=pk)


def runout_rejection(S, f_hz) -> np.ndarray:
    """Attenuation ``|S(j 2 pi f)|`` of output runout at frequencies ``f_hz`` (e.g. spindle
    harmonics): the PES/runout ratio of the closed loop (SISO ``S``), (F,)."""
    return freqresp_sv(S, f_hz)


def perturb_modes(sys, scale_freq: float = 1.0, scale_damping: float = 1.0, states=None):
    """A plant with its lightly damped modes moved: every complex pole pair ``s`` of the state
    matrix becomes ``scale_freq * |s|`` with damping ``scale_damping * zeta`` (modal-form
    similarity transform, residues kept). Used for nominal vs perturbed comparisons (Chen
    Fig. 6.4: resonance at 75 % and 150 %)."""
    A, B, C, D = ssdata(sys)
    if timebase(sys):
        raise SynthesisError("perturb_modes: give the continuous-time plant")
    lam, V = np.linalg.eig(A)
    new = lam.copy()
    for k, l in enumerate(lam):
        if abs(l.imag) > 0 and (states is None or k in states):
            wn = abs(l)
            z = -l.real / wn
            z2 = min(scale_damping * z, 0.999)
            wn2 = scale_freq * wn
            new[k] = -z2 * wn2 + 1j * np.sign(l.imag) * wn2 * np.sqrt(1 - z2**2)
    try:
        Vi = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        raise SynthesisError("perturb_modes: state matrix is not diagonalizable") from None
    A2 = np.real(V @ np.diag(new) @ Vi)
    return ct.ss(A2, B, C, D, 0, inputs=sys.input_labels, outputs=sys.output_labels)
