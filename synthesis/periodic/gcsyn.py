"""Guaranteed-cost analysis (Theorem 5) and output-feedback synthesis (eqs. (11)–(13),
steps 1–6) of Conway & Horowitz, "A μ-synthesis approach to guaranteed cost control in
track-following servos".

The analysis (Theorem 5: the scalings F_k^{AB}, F_k^{CD} and P_k, G_k, W_k of (8a)–(8c))
is :func:`gc_analysis` (:mod:`.gcanalysis`, where the LMIs are written out).

Synthesis uses the generalized Lyapunov shaping change of variables (11)
(G̃_k = [[X_k, I], [Z_k, Y_k]], P̃_k = [[P¹_k, P²_k], [•, P³_k]], Â, B̂, Ĉ, D̂), which makes
(8b)–(8c) affine once either the scalings F are fixed (step 3) or Y_k (and B̂_k, D̂_k where
D³¹_k ≠ 0) are fixed (step 4). The controller follows from (12) N_k M_k = Z_k − Y_k X_k and
(13).

The work is split by job: :mod:`.gcanalysis` (Theorem 5 analysis, step 2), :mod:`.gcstep`
(one convex synthesis step with (11), steps 3–4, and the reconstruction (12)–(13)) and this
module (the plant balancing and the alternation of steps 1–6, :func:`gcsyn_full`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SynthesisError
from .gcanalysis import COV_FLOOR, _cov_factor, _weights, gc_analysis
from .gcstep import gc_synthesis_step, reconstruct_controller
from .riccati import periodic_h2_riccati
from .system import PeriodicSS
from .uncertain import ClosedLoopLFT, UncertainPeriodicSS, close_uncertain_loop

__all__ = ["gc_analysis", "gc_synthesis_step", "reconstruct_controller", "GCResult",
           "balance_plant", "gcsyn_full", "COV_FLOOR"]

log = logging.getLogger(__name__)


@dataclass
class GCResult:
    """Result of :func:`periodic_gcsyn`.

    Attributes
    ----------
    K : PeriodicSS            controller (y -> u)
    CL : ClosedLoopLFT        uncertain closed loop in the form (2)
    cost : (nzL,) ndarray     guaranteed worst-case RMS of every weighted output
    total : float             guaranteed bound on the worst-case ℓ2 semi-norm
    history : list[dict]      one entry per convex step: step, iteration, rms, total, time, sizes
    analysis : dict           Theorem 5 analysis of the final (reconstructed) closed loop
    F : dict                  final scalings {"AB": [...], "CD": [...]} (balanced coordinates)
    continuation : list[dict] steps of a range continuation (:mod:`.continuation`), else None
    fraction : float          fraction of the plant's uncertainty ranges certified (1.0)
    """

    K: PeriodicSS
    CL: ClosedLoopLFT
    cost: np.ndarray
    total: float
    history: list = field(default_factory=list)
    analysis: dict | None = None
    K0: PeriodicSS | None = None
    F: dict | None = None
    continuation: list | None = None
    fraction: float = 1.0


def balance_plant(Pu: UncertainPeriodicSS, K0: PeriodicSS) -> UncertainPeriodicSS:
    """Periodic state coordinates x = T_k x̃ in which the nominal closed loop with K0 has
    identity plant-state covariance (T_k the Cholesky factor of its periodic covariance).

    The LMIs are invariant to this change of coordinates (inputs and outputs, hence the
    controller, are unchanged) but far better conditioned for lightly damped plants whose
    states span several decades (Conway example: 0.2 ... 600 nm).
    """
    n, N = Pu.nstates, Pu.N
    nom = close_uncertain_loop(Pu, K0).realize(None)
    if not nom.is_stable():
        raise SynthesisError("balance_plant: the initial controller does not stabilize the nominal plant")
    from .system import periodic_lyapunov
    Pc = periodic_lyapunov(nom.A, nom.B)
    T = []
    for k in range(N):
        T.append(_cov_factor(Pc[k % nom.N][:n, :n]))
    P = Pu.plant
    A = [np.linalg.solve(T[(k + 1) % N], P.A[k] @ T[k]) for k in range(N)]
    B = [np.linalg.solve(T[(k + 1) % N], P.B[k]) for k in range(N)]
    C = [P.C[k] @ T[k] for k in range(N)]
    # balance the uncertainty channels too: w∞_i -> w∞_i / s_i, z∞_i -> s_i z∞_i for every
    # block (exact: the scalar commutes with Δ) so that B¹ and C¹ have equal norms
    nd, D = Pu.nd, [d.copy() for d in P.D]
    if nd:
        off = 0
        for b in Pu.blocks:
            sl = slice(off, off + b)
            nb = max(np.linalg.norm(np.hstack([B[k][:, sl] for k in range(N)])), 1e-300)
            nc = max(np.linalg.norm(np.vstack([C[k][sl] for k in range(N)])), 1e-300)
            s = np.sqrt(nb / nc)
            for k in range(N):
                B[k][:, sl] /= s
                C[k][sl] *= s
                D[k][:, sl] /= s
                D[k][sl] *= s
            off += b
    Pt = PeriodicSS(A, B, C, D, P.dt)
    return UncertainPeriodicSS(Pt, Pu.blocks, Pu.nmeas, Pu.ncon, Pu.output_names,
                               Pu.input_names, Pu.delta_names)


def _block_scaling(tau, blocks) -> np.ndarray:
    """diag(τ_i I_m(i)) from one τ or one per uncertainty block (None: I)."""
    nd = int(sum(blocks))
    if tau is None:
        return np.eye(nd)
    t = np.asarray(tau, dtype=float).reshape(-1)
    if t.size == 1:
        t = np.repeat(t, len(blocks))
    if t.size != len(blocks) or np.any(~np.isfinite(t)) or np.any(t <= 0):
        raise SynthesisError(f"initial_scaling: one positive value or one per uncertainty "
                             f"({len(blocks)}), got {np.asarray(tau).tolist()!r}")
    return np.diag(np.repeat(t, blocks))


def _fixed_from(Pu: UncertainPeriodicSS, sol: dict) -> dict:
    nz31 = sol["D31_nonzero"]
    return {"Y": [np.asarray(y) for y in sol["Y"]],
            "Bh": [np.asarray(b) if nz else None for b, nz in zip(sol["Bh"], nz31)],
            "Dh": [np.asarray(d) if nz else None for d, nz in zip(sol["Dh"], nz31)]}


def _rec(history, step, it, res, extra=None):
    entry = {"step": step, "iteration": it, "rms": [float(v) for v in res["rms"]],
             "total": float(res["total"]), "time_s": float(res["time"]), "sizes": res["sizes"]}
    if extra:
        entry.update(extra)
    history.append(entry)
    log.info("step %s it %d: guaranteed total %.6g, per output %s (%.2f s)", step, it,
             entry["total"], np.array2string(np.asarray(entry["rms"]), precision=4), entry["time_s"])


def gcsyn_full(Pu: UncertainPeriodicSS, L=None, R=None, K0=None, max_iter=10, rtol=1e-3,
               eps=1e-8, tau_grid=None, balance: bool = True,
               initial_analysis: bool = True, initial_scaling=None) -> GCResult:
    """:func:`periodic_gcsyn` returning the full :class:`GCResult`.

    ``initial_analysis=False`` skips step 2 (the Theorem 5 analysis of K0) and initializes
    the scalings directly by the line search over F = τ·I (``tau_grid``, first feasible
    value) — for plants where K0 is known not to be robust (an H2 design of lightly damped
    modes under time-varying δ), which saves one infeasible LMI solve.
    """
    Pu_orig = Pu
    history: list[dict] = []
    t_start = time.perf_counter()
    Lw, Rw = _weights(L, R, Pu.nz, Pu.nw)
    # step 1
    if K0 is None:
        Pn = Pu.sample(None)
        Pw = PeriodicSS(Pn.A, [np.hstack([b[:, :Pu.nw] @ Rw, b[:, Pu.nw:]]) for b in Pn.B],
                        [np.vstack([Lw @ c[:Pu.nz], c[Pu.nz:]]) for c in Pn.C],
                        [np.block([[Lw @ dd[:Pu.nz, :Pu.nw] @ Rw, Lw @ dd[:Pu.nz, Pu.nw:]],
                                   [dd[Pu.nz:, :Pu.nw] @ Rw, dd[Pu.nz:, Pu.nw:]]]) for dd in Pn.D], Pn.dt)
        K0, _, c0 = periodic_h2_riccati(Pw, Pu.nmeas, Pu.ncon)
        history.append({"step": 1, "iteration": 0, "nominal_h2": float(c0), "time_s": 0.0})
    if balance:
        Pu = balance_plant(Pu, K0)
    if Pu.nd == 0:
        sol = gc_synthesis_step(Pu, Lw, Rw, eps=eps)
        _rec(history, 3, 1, sol)
    else:
        # step 2
        F = None
        first_s3 = None
        if initial_analysis:
            try:
                an = gc_analysis(close_uncertain_loop(Pu, K0), Lw, Rw, eps=eps)
                _rec(history, 2, 0, an)
                F = {"AB": an["F_AB"], "CD": an["F_CD"]}
            except SynthesisError as exc:
                log.info("step 2 infeasible with the initial controller (%s); line search on F = tau*I", exc)
        def line_search():
            """First feasible step 3 over F = τ·diag(τ_i) (balanced coordinates: τ ~ 1)."""
            base = _block_scaling(initial_scaling, Pu.blocks)
            for tau in (tau_grid if tau_grid is not None else (1.0, 0.1, 10.0, 0.01, 100.0, 1e-3, 1e3)):
                Ft = {"AB": [tau * base] * Pu.N, "CD": [tau * base] * Pu.N}
                try:
                    s = gc_synthesis_step(Pu, Lw, Rw, F_fixed=Ft, eps=eps)
                except SynthesisError as exc:
                    log.info("initial scaling tau = %g: %s", tau, exc)
                    continue
                s["tau"] = float(tau)
                s["initial_scaling"] = np.diag(Ft["AB"][0]).tolist()
                return Ft, s
            raise SynthesisError("periodic_gcsyn: no robustly stabilizing controller found for any "
                                 "initial scaling F = tau*I (uncertainty too large?)")

        if F is None:
            F, first_s3 = line_search()
        sol = None
        prev = np.inf
        for it in range(1, max_iter + 1):
            if it == 1 and first_s3 is not None:   # the line search already solved this step 3
                s3 = first_s3
                _rec(history, 3, it, s3, {"initial_scaling_tau": s3["tau"],
                                          "initial_scaling": s3["initial_scaling"]})
            else:
                try:
                    s3 = gc_synthesis_step(Pu, Lw, Rw, F_fixed=F, eps=eps)
                except SynthesisError as exc:
                    if sol is not None:  # numerical failure later on: keep the last cycle
                        log.info("step 3 failed (%s); keeping the previous cycle", exc)
                        break
                    # the analysis' scalings were feasible for K0 but not for step 3 (a
                    # numerical failure near the boundary): initialize by the line search
                    log.info("step 3 with the step-2 scalings failed (%s); line search", exc)
                    F, s3 = line_search()
                    _rec(history, 3, it, s3, {"initial_scaling_tau": s3["tau"],
                                              "initial_scaling": s3["initial_scaling"]})
                else:
                    _rec(history, 3, it, s3)
            try:
                s4 = gc_synthesis_step(Pu, Lw, Rw, fixed=_fixed_from(Pu, s3), eps=eps)
            except SynthesisError as exc:  # numerical failure of step 4: keep step 3
                log.info("step 4 failed (%s); keeping step 3", exc)
                s4 = s3
            else:
                _rec(history, 4, it, s4)
            if s4["total"] > s3["total"]:
                s4 = s3
            F = {"AB": s4["F_AB"], "CD": s4["F_CD"]}
            sol = s4
            if prev - s4["total"] <= rtol * s4["total"]:
                break
            prev = s4["total"]
    K = reconstruct_controller(Pu, sol)
    cl = close_uncertain_loop(Pu_orig, K)
    nominal = cl.realize(None)
    if not nominal.is_stable():
        raise SynthesisError(f"periodic_gcsyn: reconstructed controller does not stabilize the nominal "
                             f"plant (spectral radius {nominal.spectral_radius():.6g})")
    history.append({"step": 6, "iteration": len(history), "total_time_s": time.perf_counter() - t_start,
                    "controller_spectral_radius": float(nominal.spectral_radius())})
    F_final = {"AB": sol.get("F_AB"), "CD": sol.get("F_CD")} if Pu.nd else None
    return GCResult(K=K, CL=cl, cost=np.asarray(sol["rms"]), total=float(sol["total"]),
                    history=history, K0=K0, F=F_final)
