"""LTI robust track following over real parametric uncertainty of modal frequencies: the
structured-uncertainty route against the multi-model route, on the same plant family.

The plant family is :func:`synthesis.periodic.track_following_plant` with ``pes_divisor=1``
(single-rate, LTI: a 1-periodic system): every selected mode's frequency is
``ω_i (1 + ε_i δ_i)``, ``|δ_i| ≤ 1``, represented as an LFT affine in δ on the discrete
state matrix (the ZOH matrices at ``±ε`` interpolated).

- **Structured route** — Theorem 5 of Conway & Horowitz with ``N = 1``
  (:func:`synthesis.periodic.track_following_from_modal`): block-diagonal D-scalings over the
  repeated real scalars δ_i, one convex step at a time (steps 1–6). The result is a
  *certificate*: the ℓ2 (H2) norm of the weighted closed loop is at most the guaranteed cost
  for every δ in the box — even time-varying — and the loop is stable for all of them.
- **Multi-model route** — :func:`synthesis.multimodel.multimodel_syn` (Karimi & Kammer 2017)
  over the vertices and the centre of the δ box: the worst H2 cost of those plants is
  minimized, with the cost matrices of the generalized plant (:func:`generalized_cost`); no
  statement between the models.

:func:`grid_check` evaluates any controller independently of both: closed-loop spectral
radius and exact H2 norm (Lyapunov) of the LFT at every point of a dense δ grid.
"""

from __future__ import annotations

import itertools
import math
import time

import control as ct
import numpy as np

from .errors import SynthesisError
from .multimodel import check_multimodel, frequency_response, multimodel_syn
from .periodic.montecarlo import monte_carlo
from .periodic.riccati import periodic_h2_riccati
from .periodic.system import PeriodicSS
from .periodic.uncertain import UncertainPeriodicSS, close_uncertain_loop

__all__ = ["generalized_cost", "lti_models", "grid_check", "compare_routes", "design_grid"]


def generalized_cost(P: ct.StateSpace, nz: int, ncon: int, omega: np.ndarray):
    """Multi-model data of a generalized plant with one measurement.

    ``P``: discrete, inputs ``[w (n_w); u (p = ncon)]``, outputs ``[z (nz); y (1)]``, the loop
    ``u = K_gp y``. With ``K = −K_gp`` (:func:`~synthesis.multimodel.multimodel_syn`'s
    convention ``u = K e``, ``e = −y``), ``K = X Y^{-1}`` and ``P_c = Y + P_yu X``::

        z = [P_zw Y + Σ_j (P_zw P_yu,j − P_zu,j P_yw) X_j] / P_c · w

    so ``‖T_zw‖²_2 = (1/π) ∫_0^π v^H M v / |P_c|² dθ`` with ``v = [Y, X_1..X_p]`` and
    ``M = conj(Σ_{z,w} V V^H)``, ``V = [P_zw; P_zw P_yu,j − P_zu,j P_yw]``.

    Returns ``(G, M)``: ``G = P_yu`` as ``control.StateSpace`` (the plant the controller sees)
    and ``M`` of shape ``(n_ω, 1+p, 1+p)`` on ``omega`` (rad/s), without quadrature weights.
    """
    ny = P.noutputs - nz
    if ny != 1:
        raise SynthesisError(f"generalized_cost: one measurement needed, the plant has {ny}")
    nw, p = P.ninputs - ncon, ncon
    Fr = frequency_response(P, omega)               # (nω, nz+1, nw+p)
    Pzw, Pzu = Fr[:, :nz, :nw], Fr[:, :nz, nw:]
    Pyw, Pyu = Fr[:, nz:, :nw], Fr[:, nz:, nw:]
    V = np.empty((omega.size, 1 + p, nz, nw), complex)
    V[:, 0] = Pzw
    for j in range(p):
        V[:, 1 + j] = Pzw * Pyu[:, :, j:j + 1] - Pzu[:, :, j:j + 1] * Pyw
    M = np.conj(np.einsum("kazw,kbzw->kab", V, np.conj(V)))
    A, B, C, D = (np.asarray(X) for X in (P.A, P.B, P.C, P.D))
    G = ct.ss(A, B[:, nw:], C[nz:], D[nz:, nw:], P.dt)
    return G, M


def lti_models(Pu: UncertainPeriodicSS, deltas) -> list[ct.StateSpace]:
    """The 1-periodic uncertain plant at every δ of ``deltas`` ((S, q)) as discrete
    ``control.StateSpace`` (inputs ``[w; u]``, outputs ``[z; y]``)."""
    if Pu.N != 1:
        raise SynthesisError(f"lti_models: the plant must be LTI (period 1), it has period {Pu.N}")
    out = []
    for d in np.atleast_2d(deltas):
        S = Pu.sample(d) if Pu.nd else Pu.sample(None)
        out.append(ct.ss(S.A[0], S.B[0], S.C[0], S.D[0], S.dt))
    return out


def _mm_form(K: PeriodicSS) -> ct.StateSpace:
    """A 1-periodic controller ``u = K_gp y`` as ``control.StateSpace`` in the multi-model
    convention ``u = K e``, ``e = −y`` (``K = −K_gp``)."""
    return ct.ss(K.A[0], K.B[0], -K.C[0], -K.D[0], K.dt)


def _as_periodic(K: ct.StateSpace) -> PeriodicSS:
    return PeriodicSS([np.asarray(K.A)], [np.asarray(K.B)], [np.asarray(K.C)], [np.asarray(K.D)], float(K.dt))


def grid_check(Pu: UncertainPeriodicSS, K_gp: PeriodicSS, n_per_axis: int = 21) -> dict:
    """Closed loop with ``K_gp`` (``u = K_gp y``) at every point of the δ grid
    ``linspace(−1, 1, n_per_axis)^q``: ``worst_total`` (largest ℓ2 norm of the weighted
    closed loop), ``worst_delta``, ``max_spectral_radius``, ``all_stable``, ``n_points``."""
    axes = [np.linspace(-1.0, 1.0, n_per_axis)] * len(Pu.blocks)
    grid = np.array(list(itertools.product(*axes))) if axes else np.zeros((1, 0))
    mc = monte_carlo(close_uncertain_loop(Pu, K_gp), deltas=grid)
    total = np.sqrt(np.sum(np.asarray(mc["rms"]) ** 2, axis=1))
    i = int(np.argmax(total))
    return {"worst_total": float(total[i]), "worst_delta": grid[i].tolist(),
            "nominal_total": float(np.sqrt(np.sum(np.asarray(mc["nominal"]) ** 2))),
            "max_spectral_radius": float(np.max(mc["spectral_radius"])),
            "all_stable": bool(mc["all_stable"]), "n_points": int(grid.shape[0])}


def design_grid(dt: float, f_modes_hz, n_log: int = 300) -> tuple[np.ndarray, np.ndarray]:
    """``(omega, weight)``: a log grid from 10 Hz to the Nyquist frequency, refined within ±15 %
    of every mode, with trapezoid weights ``Δθ/π`` (so that ``Σ weight·|T|² ≈ ‖T‖²_2``)."""
    f_nyq = 0.5 / dt
    f = [np.logspace(1.0, math.log10(f_nyq), n_log)]
    for fm in f_modes_hz:
        f.append(np.linspace(0.85 * fm, min(1.15 * fm, f_nyq), 120))
    fg = np.unique(np.concatenate(f))
    fg = fg[(fg > 0) & (fg < f_nyq)]
    theta = 2 * math.pi * fg * dt
    return 2 * math.pi * fg, np.gradient(theta) / math.pi


def compare_routes(modal, *, modes=None, n_modes: int = 2, freq_uncertainty=0.02, n_grid: int = 21,
                   max_iter: int = 1, mm_iter: int = 8, rate_hz: float = 50e3, rounds: int = 0,
                   refine_grid: int = 11, **plant_kw) -> dict:
    """Both routes on the VCM-only PES loop of ``modal`` (no gage, no microactuator; one
    measurement, as the multi-model design requires), sampled at ``rate_hz``.

    ``rounds > 0``: after each multi-model design the worst point of a ``refine_grid``-per-axis
    δ grid joins the models when it exceeds the worst model by > 0.1 % (at most ``rounds``
    points; the returned grid check uses the finer ``n_grid``).

    Costs are ℓ2 (H2) norms of the weighted closed loop ``w → z`` of
    :func:`~synthesis.plant.hdd_plant` (PES in nm and the effort weights). Returns a dict with,
    per route (``"structured"``, ``"multimodel"``): the controller (``K_gp``, ``u = K_gp y``
    in the plant's conditioned signals), the CPU time of its design (s), ``certified`` and the
    guaranteed cost (structured only; ``certified=False`` with the message when Theorem 5
    finds no controller for the range), the worst cost over the design vertices, the
    :func:`grid_check` result and the nominal |S| peak / disk margin of the PES loop; the
    multi-model route also its start (``"nominal H2"`` or ``"structured"``) and iterations.
    """
    from .periodic.track_following import track_following_from_modal, track_following_plant

    out = {}
    Pu, book = track_following_plant(modal, None, modes=modes, n_modes=n_modes, freq_uncertainty=freq_uncertainty,
                                     microactuator=False, pes_divisor=1, rate_hz=rate_hz, **plant_kw)
    t0 = time.process_time()
    try:
        des = track_following_from_modal(modal, None, modes=modes, n_modes=n_modes,
                                         freq_uncertainty=freq_uncertainty, microactuator=False,
                                         pes_divisor=1, max_iter=max_iter, rate_hz=rate_hz, n_samples=50,
                                         **plant_kw)
    except SynthesisError as exc:               # no certificate for this range
        des, failure = None, str(exc)
    t_struct = time.process_time() - t0
    q = len(Pu.blocks)
    vertices = np.array([np.zeros(q)] + [list(v) for v in itertools.product((-1.0, 1.0), repeat=q)])
    models = lti_models(Pu, vertices)
    nz = Pu.nz
    f_modes = [m["f_hz"] for m in book["uncertain_modes"]]
    omega, weight = design_grid(Pu.plant.dt, f_modes)
    data = [generalized_cost(G, nz, Pu.ncon, omega) for G in models]
    costs = [M * weight[:, None, None] for _, M in data]
    G0s = [G for G, _ in data]
    # the multi-model route starts from the nominal H2 controller (step 1 of the structured
    # route, the same plant), or from the certified one when H2 does not stabilize every model
    K_h2 = periodic_h2_riccati(Pu.sample(None), Pu.nmeas, Pu.ncon)[0]
    start = "nominal H2"
    if not all(c.stable for c in check_multimodel(G0s, _mm_form(K_h2))):
        if des is None:
            raise SynthesisError("compare_routes: the nominal H2 controller does not stabilize every "
                                 "vertex and the structured route found no controller")
        K_h2, start = des.result.K, "structured"
    t0 = time.process_time()
    Kc, added = _mm_form(K_h2), []
    for _ in range(1 + rounds):
        res = multimodel_syn(G0s, Kc, omega, costs, max_iter=mm_iter)
        Kc = res.K
        if not rounds:
            break
        # refinement: the worst point of a coarse δ grid joins the models if it exceeds the
        # worst model by more than 0.1 % (the final check below uses the finer n_grid)
        chk = grid_check(Pu, _as_periodic(ct.ss(Kc.A, Kc.B, -Kc.C, -Kc.D, Kc.dt)), refine_grid)
        if chk["worst_total"] <= (1 + 1e-3) * math.sqrt(max(res.cost)) or len(added) >= rounds:
            break
        added.append(chk["worst_delta"])
        G, M = generalized_cost(lti_models(Pu, [chk["worst_delta"]])[0], nz, Pu.ncon, omega)
        G0s.append(G)
        costs.append(M * weight[:, None, None])
    t_mm = time.process_time() - t0
    Kmm = _as_periodic(ct.ss(res.K.A, res.K.B, -res.K.C, -res.K.D, res.K.dt))
    routes = [("multimodel", Kmm, t_mm)]
    if des is not None:
        routes.insert(0, ("structured", des.result.K, t_struct))   # conditioned signals of Pu
    else:
        out["structured"] = {"certified": False, "message": failure, "cpu_s": float(t_struct)}
    for name, K, t in routes:
        chk = check_multimodel([G0s[0]], _mm_form(K))[0]
        vert = grid_check(Pu, K, 2) if q else None
        out[name] = {"K_gp": K, "cpu_s": float(t), "grid": grid_check(Pu, K, n_grid),
                     "vertices_worst_total": None if vert is None else vert["worst_total"],
                     "nominal_s_peak_db": 20 * math.log10(chk.s_peak) if chk.stable else math.inf,
                     "nominal_disk_alpha": chk.disk_alpha}
    if des is not None:
        out["structured"].update(certified=True, guaranteed_total=float(des.result.total))
    out["multimodel"].update(design_worst_cost_grid=float(math.sqrt(max(res.cost))),
                             iterations=int(res.info["iterations"]), start=start,
                             added_models=added, n_models=len(G0s))
    out["plant"] = {"uncertain_modes": book["uncertain_modes"], "states": int(Pu.nstates),
                    "blocks": list(Pu.blocks), "rate_hz": rate_hz, "n_vertices": len(models)}
    return out
