"""The IEEJ HDD servo benchmark rebuilt from its published parameters (:mod:`.ieej_data`):
the nine dual-stage plants, the RRO/RV/fan disturbances, the provided controller, the
benchmark's own simulation protocol and an exact (expected-value) evaluation.

- :func:`vcm_plant`, :func:`pzt_plant`: the modal models of ``Plant.m`` for one case
  (continuous, input to head position in m);
- :func:`dual_stage_plant`: both in one continuous system, inputs ``[u_vcm, u_pzt, d_rv]``
  (the RV disturbance torque enters at the VCM input), output the head position;
- :func:`disturbances`: the fan and RV generators on the fast grid ``Ts/20`` — the ZOH
  discretizations that the benchmark drives with uniform noise on ``[-0.5, 0.5]`` (variance
  1/12), scaled here to unit-variance inputs;
- :func:`benchmark_loop`: the provided controller and multi-rate filters in a
  :class:`synthesis.multirate.MultirateLoop`;
- :func:`protocol_3sigma`: the benchmark's Function_simulation protocol (same random
  sequences — NumPy's legacy Mersenne twister seeded like MATLAB's ``rng(k, 'twister')``
  gives the same ``rand`` stream — 1.1 s, 0.1 s transient removed, 120 revolutions, 3σ of the
  head position with MATLAB's ``std``), in % of the track pitch;
- :func:`expected_3sigma`: the same quantity as an expectation (periodic Lyapunov for the
  noise, periodic steady state for the RRO), free of the finite-record scatter.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from ..multirate import MultirateLoop, loop_rms, periodic_response, simulate, zoh
from . import ieej_data as data

__all__ = ["vcm_plant", "pzt_plant", "dual_stage_plant", "disturbances", "rv_filter", "benchmark_controller",
           "benchmark_loop", "protocol_3sigma", "expected_3sigma", "CASES"]

CASES = data.CASES


def _modal_sum(f_hz, kappa, zeta, gain, wf, zf) -> ct.StateSpace:
    """Σ_i gain κ_i / (s² + 2 ζ_i zf ω_i wf s + (ω_i wf)²) in modal form (states (q, q'))."""
    n = len(f_hz)
    A = np.zeros((2 * n, 2 * n))
    B = np.zeros((2 * n, 1))
    C = np.zeros((1, 2 * n))
    for i, (f, k, z) in enumerate(zip(f_hz, kappa, zeta)):
        w = 2 * math.pi * f * wf
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, 1.0], [-w * w, -2.0 * z * zf * w]]
        B[2 * i + 1, 0] = 1.0
        C[0, 2 * i] = gain * k
    return ct.ss(A, B, C, np.zeros((1, 1)))


def vcm_plant(case: int) -> ct.StateSpace:
    """VCM of case ``case`` (0..8): input current (A), output head position (m)."""
    _, (wf, zf), _, _ = CASES[case]
    return _modal_sum(data.F_VCM, data.KAPPA_VCM, data.ZETA_VCM, data.KP_VCM, wf, zf)


def pzt_plant(case: int) -> ct.StateSpace:
    """PZT of case ``case``: normalized to unit DC gain (Plant.m), times the case's gain
    factor; input normalized voltage, output head position (m)."""
    _, _, (wf, zf), g = CASES[case]
    P = _modal_sum(data.F_PZT, data.KAPPA_PZT, data.ZETA_PZT, 1.0, wf, zf)
    dc = abs(float(np.real(P(0.0)[0, 0] if np.ndim(P(0.0)) else P(0.0))))
    return ct.ss(P.A, P.B, P.C * (g / dc), P.D)


def dual_stage_plant(case: int) -> ct.StateSpace:
    """Inputs ``[u_vcm, u_pzt, d_rv]``, output head position ``y_vcm + y_pzt`` (m)."""
    V, Z = vcm_plant(case), pzt_plant(case)
    nv, nz = V.nstates, Z.nstates
    A = np.block([[np.asarray(V.A), np.zeros((nv, nz))], [np.zeros((nz, nv)), np.asarray(Z.A)]])
    bv, bz = np.asarray(V.B), np.asarray(Z.B)
    B = np.block([[bv, np.zeros((nv, 1)), bv], [np.zeros((nz, 1)), bz, np.zeros((nz, 1))]])
    C = np.hstack([np.asarray(V.C), np.asarray(Z.C)])
    return ct.ss(A, B, C, np.zeros((1, 3)), inputs=["u_vcm", "u_pzt", "d_rv"], outputs=["y"])


def rv_filter() -> ct.StateSpace:
    """The benchmark's rotational-vibration filter ``RV`` (continuous; input the white
    noise, output the torque disturbance at the VCM input, A)."""
    s = ct.tf("s")
    r = data.RV
    w1, w2 = 2 * math.pi * r["num"][1], 2 * math.pi * r["den"][1]
    G = (r["gain"] * (s + 2 * math.pi * r["zero_hz"]) / (s + 2 * math.pi * r["pole_hz"])
         * (s**2 + 2 * r["num"][0] * w1 * s + w1**2) / (s**2 + 2 * r["den"][0] * w2 * s + w2**2))
    return ct.ss(G)


def _fan_filter(gain, zeta, f) -> ct.StateSpace:
    w = 2 * math.pi * f
    return ct.ss([[0.0, 1.0], [-w * w, -2.0 * zeta * w]], [[0.0], [gain]], [[1.0, 0.0]], [[0.0]])


def disturbances(dt: float | None = None):
    """``(dist_in, dist_out)`` generators for :class:`~synthesis.multirate.MultirateLoop` on
    the fast grid ``dt`` (default ``Ts/20``): RV into plant disturbance input 0, the 13 fan
    resonances onto the position; unit-variance inputs (the benchmark's uniform noise has
    variance 1/12, folded into the input matrices)."""
    dt = data.TS / data.MR_P if dt is None else dt
    sd = math.sqrt(1.0 / 12.0)

    def disc(G):
        Ad, Bd, C, D = zoh(G, dt)
        return ct.ss(Ad, Bd * sd, C, D * sd, dt)

    return [(0, disc(rv_filter()))], [(None, disc(_fan_filter(*p))) for p in data.FAN]


def benchmark_controller():
    """(controller, [F_vcm, F_pzt]): the provided dual-stage controller (input PES, outputs
    ``[u_vcm, u_pzt]`` at Ts) and multi-rate filters (Ts/2)."""
    cv, cp = data.CD_VCM, data.CD_PZT
    A = np.block([[np.array(cv["A"]), np.zeros((9, 5))], [np.zeros((5, 9)), np.array(cp["A"])]])
    B = np.vstack([np.array(cv["B"]), np.array(cp["B"])])
    C = np.block([[np.array(cv["C"]), np.zeros((1, 5))], [np.zeros((1, 9)), np.array(cp["C"])]])
    D = np.vstack([np.array(cv["D"]), np.array(cp["D"])])
    K = ct.ss(A, B, C, D, data.TS, inputs=["pes"], outputs=["u_vcm", "u_pzt"])
    fv = data.fm_vcm()
    F = [ct.ss(fv["A"], fv["B"], fv["C"], fv["D"], data.TS / data.MR_F),
         ct.ss(*(np.array(data.FM_PZT[k]) for k in "ABCD"), data.TS / data.MR_F)]
    return K, F


def benchmark_loop(case: int, controller=None, filters=None, disturbances_on: bool = True,
                   lifted_outputs: bool = False) -> MultirateLoop:
    """The loop of case ``case`` with the given (default: the provided) controller/filters;
    ``lifted_outputs``: the controller is a periodic one at ``T/2`` in lifted form (four
    outputs ``[u_vcm,0, u_vcm,1, u_pzt,0, u_pzt,1]``, no filters; :mod:`.ieej_periodic`)."""
    K0, F0 = benchmark_controller()
    K = K0 if controller is None else controller
    F = F0 if filters is None else filters
    din, dout = disturbances() if disturbances_on else ([], [])
    return MultirateLoop(dual_stage_plant(case), K, F, data.MR_P, data.MR_F, din, dout,
                         lifted_outputs=lifted_outputs)


def _protocol_noise(n: int) -> np.ndarray:
    """The benchmark's 14 uniform sequences (seeds 1..14), unit variance."""
    out = np.empty((n, 14))
    for k in range(14):
        rs = np.random.RandomState(k + 1)
        out[:, k] = (rs.random_sample(n) - 0.5) * math.sqrt(12.0)
    return out


def protocol_3sigma(loop: MultirateLoop) -> dict:
    """3σ of the head position by the benchmark's simulation protocol, % of track pitch.

    Returns ``{"3sigma_pct": ..., "y": head position record (m)}``.
    """
    N = data.MR_P
    n_fast = round(data.T_SIM / (data.TS / N)) + 1
    K = -(-n_fast // N)
    w = _protocol_noise(K * N)
    r = data.RRO_SCALE * data.RRO[np.arange(K) % data.NUM_SECTOR]
    y = simulate(loop, r, w, outputs="y")["y"][:n_fast]
    t = (data.TS / N) * np.arange(n_fast)
    n0 = int(np.argmax(t >= data.T_TRANSIENT))
    rec = y[n0:n0 + N * data.NUM_SECTOR * data.REVOLUTIONS]
    return {"3sigma_pct": float(3.0 * np.std(rec, ddof=1) / data.TRACK_PITCH * 100.0), "y": rec}


def expected_3sigma(loop: MultirateLoop) -> dict:
    """Expected 3σ of the head position (% of track pitch) over the fast grid: the noise part
    from the periodic Lyapunov equation, the RRO part from its periodic steady state.

    Returns ``{"3sigma_pct", "noise_sigma", "rro_sigma"}`` (σ in m)."""
    s_noise = loop_rms(loop)["y"]
    y_rro = periodic_response(loop, data.RRO_SCALE * data.RRO)
    s_rro = float(np.std(y_rro))
    s = math.hypot(s_noise, s_rro)
    return {"3sigma_pct": 3.0 * s / data.TRACK_PITCH * 100.0, "noise_sigma": s_noise, "rro_sigma": s_rro}
