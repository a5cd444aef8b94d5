"""A robust multi-rate controller for the nine cases of the IEEJ benchmark (:mod:`.ieej`) by the
multi-model design of :func:`synthesis.multimodel.multimodel_syn`.

The structure is the benchmark's: a dual-stage controller at the PES rate ``T`` followed by
the provided multi-rate filters at ``T/2`` and the continuous plant. Broken at the PES
sampler, the loop is LTI at ``T`` (lifting, :mod:`synthesis.multirate`): for every case
the lifted open loop

    x_{m+1} = Φ x_m + B_u u_m + B_w w_m,      y_{k,m} = C_k x_m + D_{k,u} u_m + D_{k,w} w_m

(``u`` the two controller outputs held over the period, ``w`` the lifted unit-variance
disturbance inputs — RV and the 13 fan generators at every fast step — and ``y_k`` the head
position at fast step ``k = 0..N−1``) gives the plant the controller sees,
``G_0(z) = C_0 (zI − Φ)^{-1} B_u``, and the head position everywhere between samples. With
``e = r − y_0``, ``u = K e`` and ``K = X Y^{-1}``::

    y_k = [Y H_k + Σ_j X_j (G_{0j} H_k − G_{kj} H_0)] / P · w + G_k X / P · r,   P = Y + G_0 X

so the variance of the head position averaged over the fast grid (what the benchmark's 3σ
measures) is ``(1/π) ∫_0^π v^H M(θ) v / |P|² dθ`` with ``v = [Y, X_1, X_2]``,
``M = (1/N) Σ_k conj(V_k V_k^H)``, ``V_k = [H_k; G_{01} H_k − G_{k1} H_0; G_{02} H_k − G_{k2} H_0]``
— exactly the cost form of :func:`~synthesis.multimodel.multimodel_syn`. The RRO (the
benchmark's reference ``r``, periodic over the 420 sectors) adds its harmonics ``h`` at
``θ_h = 2π h / 420`` with ``V_k = [0; G_{k1}; G_{k2}] R_h / 420`` (Parseval).

The result is checked independently: per case the exact expected 3σ on the fast grid
(:func:`.ieej.expected_3sigma`, periodic Lyapunov + periodic steady state), the lifted
loop's sensitivity peak and disk margin by :func:`synthesis.multimodel.check_multimodel`
(state space, no grid) and the multi-rate loop's stability (periodic monodromy).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import control as ct
import numpy as np

from ..errors import SynthesisError
from ..multimodel import check_multimodel, frequency_response, multimodel_syn
from ..multirate import MultirateLoop
from ..periodic.system import PeriodicSS
from ..threads import small_dense_kernel
from . import ieej
from . import ieej_data as data

__all__ = ["LiftedCase", "lifted_case", "design_grid", "cost_matrices", "robust_design", "evaluate",
           "quadrature_3sigma", "loop_curves", "DESIGN_CASES"]


class LiftedCase(NamedTuple):
    """The lifted open loop of one case (see the module docstring).

    G0 : control.StateSpace
        ``u (2) → y_0`` at ``T`` (the plant the controller sees).
    lifted : control.StateSpace
        ``[u (2), w (N·n_w)] → [y_0 .. y_{N−1}]`` at ``T``.
    nw : int
        Disturbance inputs per fast step.
    """

    G0: ct.StateSpace
    lifted: ct.StateSpace
    nw: int


def _small(*args, **kw) -> int:
    return 0  # lifted loops of ~100 states: one BLAS thread (synthesis.threads)


@small_dense_kernel(_small)
def lifted_case(case: int, filters=None, lifted_outputs: bool = False) -> LiftedCase:
    """Lift case ``case`` with the given multi-rate filters (default: the benchmark's), or with
    ``lifted_outputs`` for a periodic controller at ``T/2`` (controls ``u`` = the four values
    ``[u_vcm,0, u_vcm,1, u_pzt,0, u_pzt,1]`` of the period, no filters; :mod:`.ieej_periodic`)."""
    _, F0 = ieej.benchmark_controller()
    F = F0 if filters is None else filters
    din, dout = ieej.disturbances()
    nu = 2 * data.MR_F if lifted_outputs else 2
    Hs = []
    for j in range(nu):
        D = np.zeros((nu, 1))
        D[j, 0] = 1.0
        Kst = ct.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((nu, 0)), D, data.TS)
        Hs.append(MultirateLoop(ieej.dual_stage_plant(case), Kst, F, data.MR_P, data.MR_F, din, dout,
                                lifted_outputs=lifted_outputs).periodic(open_at_pes=True))
    H0 = Hs[0]
    B = [np.hstack([H.B[k][:, :1] for H in Hs] + [H0.B[k][:, 1:]]) for k in range(H0.N)]
    D = [np.hstack([H.D[k][:1, :1] for H in Hs] + [H0.D[k][:1, 1:]]) for k in range(H0.N)]
    C = [c[:1] for c in H0.C]
    L = PeriodicSS(H0.A, B, C, D, H0.dt).lift()
    N = data.MR_P
    m = nu + H0.ninputs - 1
    nw = m - nu
    Phi, Bl, Cl, Dl = (np.asarray(M, float) for M in (L.A, L.B, L.C, L.D))
    # inputs: u from step 0 only (the controller output is held); w from every step
    cols_u = list(range(nu))
    cols_w = [j * m + nu + i for j in range(N) for i in range(nw)]
    lifted = ct.ss(Phi, Bl[:, cols_u + cols_w], Cl, Dl[:, cols_u + cols_w], data.TS)
    G0 = ct.ss(Phi, Bl[:, cols_u], Cl[:1], Dl[:1, cols_u], data.TS)
    return LiftedCase(G0, lifted, nw)


def design_grid(step_hz: float = 30.0, fan_step_hz: float = 4.0, extra_hz=()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frequency grid (rad/s) for the design: 150 log-spaced points to 1 kHz, ``step_hz`` steps
    to the PES Nyquist frequency, ``fan_step_hz`` steps within ±40 Hz of every fan resonance
    (ζ = 0.005: half-power width 2ζf ≈ 22-40 Hz), and the RRO harmonics.

    Returns ``(omega, noise_weight, rro_index)``: trapezoid weights ``Δθ/π`` for the
    stochastic part (zero on RRO-only points) and the harmonic number of each point (−1 if none).
    """
    f_nyq = 0.5 / data.TS
    f = [np.logspace(0, 3, 150), np.arange(1000.0, f_nyq, step_hz)]
    for _, _, ff in data.FAN:
        f.append(np.arange(ff - 40.0, ff + 40.0, fan_step_hz))
    fg = np.unique(np.concatenate(f + [np.asarray(extra_hz, float)]))
    fg = fg[(fg > 0) & (fg < f_nyq)]
    f_rev = 1.0 / (data.NUM_SECTOR * data.TS)
    h = np.arange(1, data.NUM_SECTOR // 2 + 1)
    theta_n = 2 * math.pi * fg * data.TS
    wn = np.gradient(theta_n) / math.pi
    omega = np.concatenate([2 * math.pi * fg, 2 * math.pi * f_rev * h])
    weight = np.concatenate([wn, np.zeros(h.size)])
    rro_index = np.concatenate([-np.ones(fg.size, int), h])
    return omega, weight, rro_index


@small_dense_kernel(_small)
def cost_matrices(lc: LiftedCase, omega, weight, rro_index) -> np.ndarray:
    """``M(ω)`` of the module docstring, shape ``(len(omega), 1+p, 1+p)`` (``p`` = the lifted
    case's controls: 2, or 4 for a periodic controller): mean head-position variance over the
    fast grid (m²) = ``Σ_k v^H M_k v / |P_k|²``."""
    N = data.MR_P
    nu = lc.G0.ninputs
    R = np.fft.fft(data.RRO_SCALE * data.RRO) / data.NUM_SECTOR
    out = np.zeros((omega.size, 1 + nu, 1 + nu), complex)
    for k0 in range(0, omega.size, 256):
        sl = slice(k0, min(k0 + 256, omega.size))
        Fr = frequency_response(lc.lifted, omega[sl])        # (nk, N, 2 + N nw)
        Gk, Hk = Fr[:, :, :nu], Fr[:, :, nu:]
        V = np.empty((Fr.shape[0], N, 1 + nu, Hk.shape[2]), complex)
        V[:, :, 0] = Hk
        for j in range(nu):
            V[:, :, 1 + j] = Gk[:, :1, j, None] * Hk - Gk[:, :, j, None] * Hk[:, :1]
        M = np.einsum("zkaw,zkbw->zab", V, np.conj(V)) / N
        out[sl] = np.conj(M) * weight[sl, None, None]
        hh = rro_index[sl]
        sel = np.nonzero(hh > 0)[0]
        if sel.size:
            amp2 = np.abs(R[hh[sel]]) ** 2 * np.where(hh[sel] == data.NUM_SECTOR // 2, 1.0, 2.0)
            Vr = np.zeros((sel.size, N, 1 + nu), complex)
            Vr[:, :, 1:] = Gk[sel]
            Mr = np.einsum("zka,zkb->zab", Vr, np.conj(Vr)) / N
            out[k0 + sel] += np.conj(Mr) * amp2[:, None, None]
    return out


#: The cases the design starts from: LT and HT with PZT +5 % (the largest |S| of a design
#: over LT −5 %/HT +5 % or over the HT cases alone was on the other temperature extreme, at
#: PZT +5 %); cases that miss a bound afterwards join the set. Four cases in one cone program
#: did not finish within 40 min at load 13 on 2 cores; two take ~1 min CPU.
DESIGN_CASES = (3, 5)


@small_dense_kernel(_small)
def robust_design(cases=DESIGN_CASES, s_max_db: float = 7.4, disk_alpha: float = 0.55,
                  extra_poles=(), max_iter: int = 8, rounds: int = 3, step_hz: float = 100.0,
                  fan_step_hz: float = 8.0, accept_s_db: float = 8.0, accept_alpha: float = 0.5,
                  keep_integral_gain: bool = True, verbose: bool = False, K0: ct.StateSpace | None = None,
                  lifted_outputs: bool = False, extra_hz=()):
    """The multi-model design from the benchmark's controller, by rounds: a design over the
    working set ``cases``, then every one of the nine cases evaluated from state space
    (:func:`synthesis.multimodel.check_multimodel`); the cases that miss the acceptance bounds
    ``accept_s_db`` / ``accept_alpha`` (the issue's 8 dB and 0.5; the design bounds
    ``s_max_db`` / ``disk_alpha`` are tighter, a margin for the cases outside the set) join the
    set and the design continues from the current controller (at most ``rounds`` rounds).

    ``keep_integral_gain`` keeps the provided controller's integral gain (without it the
    optimizer shrank it: a closed-loop pole at z = 0.9999928 in every case, a near
    cancellation; with it the slowest pole is the provided controller's, 0.999626).

    ``K0`` (default: the provided controller) is the initial controller; with
    ``lifted_outputs`` it is a periodic controller at ``T/2`` in lifted form (1 input, 4
    outputs; :mod:`.ieej_periodic`) and the design is over its four outputs, without filters.
    ``extra_hz`` are further grid frequencies (:func:`design_grid`).

    Returns ``(MultiModelResult, [LiftedCase] of all nine cases, log)``, ``log`` a list of
    ``{"cases", "iterations", "worst_cost", "violating"}`` per round; the controller keeps the
    benchmark's multi-rate filters (unless ``lifted_outputs``).
    """
    K = ieej.benchmark_controller()[0] if K0 is None else K0
    omega, weight, rro_index = design_grid(step_hz, fan_step_hz, extra_hz)
    lcs = [lifted_case(c, lifted_outputs=lifted_outputs) for c in range(9)]
    costs = {}
    work, log, res, history = list(cases), [], None, []
    for _ in range(rounds):
        for c in work:
            if c not in costs:
                costs[c] = cost_matrices(lcs[c], omega, weight, rro_index)
        res = multimodel_syn([lcs[c].G0 for c in work], K, omega, [costs[c] for c in work],
                             s_max=10 ** (s_max_db / 20), disk_alpha=disk_alpha,
                             extra_poles=extra_poles if res is None else (), max_iter=max_iter,
                             keep_integral_gain=keep_integral_gain, verbose=verbose)
        K = res.K
        history += res.history if not history else res.history[1:]
        checks = check_multimodel([lc.G0 for lc in lcs], K)
        bad = [c for c, ch in enumerate(checks) if not ch.stable or ch.s_peak > 10 ** (accept_s_db / 20)
               or ch.disk_alpha < accept_alpha]
        log.append({"cases": list(work), "iterations": int(res.info["iterations"]),
                    "worst_cost": float(res.history[-1]), "violating": bad})
        new = [c for c in bad if c not in work]
        if not new:
            break
        work += new
    res = res._replace(history=history)
    return res, lcs, log


@small_dense_kernel(_small)
def quadrature_3sigma(lc: LiftedCase, K: ct.StateSpace, step_hz: float = 10.0, fan_step_hz: float = 1.0) -> float:
    """3σ of the head position (% of track pitch, mean over the fast grid) by quadrature of
    the lifted loop's spectrum on a grid 10× (fan: 8×) finer than the design's, RRO at its
    harmonics exactly."""
    omega, weight, rro_index = design_grid(step_hz, fan_step_hz)
    M = cost_matrices(lc, omega, weight, rro_index)
    Kf = frequency_response(K, omega)[:, :, 0]
    G = frequency_response(lc.G0, omega)[:, 0, :]
    v = np.hstack([np.ones((omega.size, 1)), Kf])
    J = np.real(np.einsum("za,zab,zb->z", np.conj(v), M, v)) / np.abs(1.0 + np.sum(G * Kf, axis=1)) ** 2
    return 3.0 * math.sqrt(float(J.sum())) / data.TRACK_PITCH * 100.0


@small_dense_kernel(_small)
def evaluate(K: ct.StateSpace, cases=range(9), lifted=None, lifted_outputs: bool = False) -> list[dict]:
    """Per case: 3σ (% of track pitch), ``‖S‖∞`` (dB) and the disk margin of the lifted loop
    (state space, no grid), the closed loop's spectral radius and the multi-rate loop's
    stability.

    The 3σ is the exact expectation on the fast grid (:func:`.ieej.expected_3sigma`: periodic
    Lyapunov and RRO steady state) when it agrees with the quadrature of
    :func:`quadrature_3sigma` within 1 %; otherwise (slow closed-loop poles with strongly
    non-normal controller realizations make the Lyapunov solution depend on the realization) the
    quadrature, with both in the row (``three_sigma_lyapunov_pct``, ``three_sigma_quadrature_pct``,
    ``three_sigma_method``). ``lifted_outputs``: ``K`` is a periodic controller in lifted form
    (:mod:`.ieej_periodic`); ``lifted`` must then come from ``lifted_case(..., lifted_outputs=True)``.
    """
    _, F0 = ieej.benchmark_controller()
    out = []
    for i, c in enumerate(cases):
        lc = lifted[i] if lifted is not None else lifted_case(c, lifted_outputs=lifted_outputs)
        chk = check_multimodel([lc.G0], K)[0]
        row = dict(case=c, name=data.CASES[c][0], stable=chk.stable, s_peak_db=20 * math.log10(chk.s_peak)
                   if chk.stable else math.inf, disk_alpha=chk.disk_alpha, spectral_radius=chk.spectral_radius,
                   three_sigma_pct=math.inf)
        if chk.stable:
            quad = quadrature_3sigma(lc, K)
            try:
                exact = ieej.expected_3sigma(ieej.benchmark_loop(c, K, F0, lifted_outputs=lifted_outputs))["3sigma_pct"]
            except SynthesisError:
                exact = math.nan
            ok = math.isfinite(exact) and abs(exact / quad - 1.0) <= 0.01
            row.update(three_sigma_pct=exact if ok else quad, three_sigma_lyapunov_pct=exact,
                       three_sigma_quadrature_pct=quad,
                       three_sigma_method="periodic Lyapunov" if ok else "quadrature")
        out.append(row)
    return out


@small_dense_kernel(_small)
def loop_curves(lc: LiftedCase, K: ct.StateSpace, f_hz: np.ndarray) -> dict:
    """Frequency data of one case's lifted loop for the report: the open loop ``L = G_0 K``,
    ``S = 1/(1 + L)`` and the one-sided PSD of the head position averaged over the fast grid
    (m²/Hz; stochastic part; the RRO lines are in :func:`cost_matrices`), on ``f_hz`` in
    ``(0, 1/(2T)]``."""
    omega = 2 * math.pi * np.asarray(f_hz, float)
    M = cost_matrices(lc, omega, np.ones(omega.size), -np.ones(omega.size, int))
    Gf = frequency_response(lc.G0, omega)[:, 0, :]
    Kf = frequency_response(K, omega)[:, :, 0]
    L = np.sum(Gf * Kf, axis=1)
    P = 1.0 + L
    v = np.hstack([np.ones((omega.size, 1)), Kf])
    phi = np.real(np.einsum("za,zab,zb->z", np.conj(v), M, v)) / np.abs(P) ** 2
    return {"L": L, "S": 1.0 / P, "psd": 2.0 * data.TS * phi, "K": Kf}
