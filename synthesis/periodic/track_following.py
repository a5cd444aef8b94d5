"""Multi-rate robust track following for the project's own suspension (from ``ModalData``).

The continuous generalized plant is :func:`synthesis.plant.hdd_plant` (VCM, the suspension
modes, optional microactuator with RPES, one strain gage chosen by the placement stage);
it is discretized (ZOH) at the fast rate (RPES, gage and actuation, default 50 kHz) and the
PES is sampled at half that rate by Ω_k (period N = 2), as in Conway & Horowitz section 3.

Uncertain modal frequencies: each selected mode's ω_i becomes ω_i(1 + ε_i δ_i), |δ_i| ≤ 1.
As in the paper's Table 1 (ā + m δ), the discrete state matrix is represented affinely in
δ_i about the centre of the range: Ā = (A⁺ + A⁻)/2, ΔA_i = (A⁺ − A⁻)/2 with A^± the ZOH
matrices at ω_i(1 ± ε_i); ΔA_i (rank ≤ 2) is factored by SVD as B¹_i C¹_i, so δ_i is a
repeated real scalar of multiplicity rank(ΔA_i). Input matrices are kept at their nominal
values (as the paper's B^i).

Signals are scaled for conditioning: positions in nm (PES and the effort weights of
``hdd_plant``); then states, measurements and controls are rescaled exactly to unit RMS
under the nominal periodic H2 controller (:func:`_condition`) and the ΔA_i re-split in
those coordinates. This is what makes the LMIs solvable at all: in SI units the states
span ~20 decades and Clarabel stopped with a numerical error on every step — even the
nominal LMI H2 problem — which ``periodic_gcsyn`` reported as "no robustly stabilizing
controller found" (issue 6). The returned controller takes the *physical* measurements of
``hdd_plant`` (m, m, V) and outputs V.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import SynthesisError
from .continuation import Continuation, gcsyn_continuation
from .gcsyn import GCResult, gcsyn_full
from .montecarlo import monte_carlo
from .system import PeriodicSS, apply_output_sampling, sampling_operator
from .uncertain import UncertainPeriodicSS

__all__ = ["TrackFollowingDesign", "track_following_plant", "track_following_from_modal",
           "CONTINUATION"]


@dataclass
class TrackFollowingDesign:
    """Result of :func:`track_following_from_modal`.

    ``K`` takes the physical measurements (``measurement_names``: m, m, V) and returns the
    controls (``control_names``, V); ``guaranteed``/``nominal``/``worst_case`` map the
    performance output names to RMS values in ``units`` (nm: PES and the efforts times their
    weights). ``physical_plant`` is the uncertain plant in those physical signals (inputs
    [w∞; w; u (V)], outputs [z∞; z (nm); y (m, V)]) that ``K`` closes;
    ``max_spectral_radius`` the largest monodromy spectral radius over the Monte Carlo
    samples; ``time_s`` the wall time of the design; ``effort_weights`` the weight (m/V)
    of every ``zu_*`` output, so that u [V] RMS = zu [nm] · 1e-9 / weight.
    """

    K: PeriodicSS
    result: GCResult
    plant: UncertainPeriodicSS
    guaranteed: dict
    nominal: dict
    worst_case: dict
    all_stable: bool
    measurement_names: list
    control_names: list
    units: dict
    uncertain_modes: list
    history: list
    physical_plant: UncertainPeriodicSS | None = None
    max_spectral_radius: float = float("nan")
    time_s: float = float("nan")
    effort_weights: dict | None = None
    continuation: list | None = None
    certified_fraction: float = 1.0

    def to_dict(self) -> dict:
        """JSON-ready summary (no matrices)."""
        return {"guaranteed": self.guaranteed, "nominal": self.nominal, "worst_case": self.worst_case,
                "all_samples_stable": bool(self.all_stable),
                "max_sample_spectral_radius": self.max_spectral_radius,
                "measurements": self.measurement_names,
                "controls": self.control_names, "units": self.units,
                "uncertain_modes": self.uncertain_modes, "history": self.history,
                "effort_weights_m_per_V": dict(self.effort_weights or {}),
                "certified_fraction": self.certified_fraction,
                "continuation": [{k: v for k, v in st.items() if k != "history"}
                                 for st in (self.continuation or [])] or None,
                "time_s": self.time_s}


def _default_modes(modal, rate_hz, n_max):
    f = modal.omega / (2 * math.pi)
    ok = np.flatnonzero(f < rate_hz / 2)
    if modal.offtrack is None:
        raise SynthesisError("ModalData has no 'offtrack' (head off-track displacement per mode)")
    w = np.abs(modal.offtrack[ok]) / modal.omega[ok] ** 2
    if modal.vcm_gain is not None:
        w = w * (np.abs(modal.vcm_gain[ok]) + 1e-300)
    return np.sort(ok[np.argsort(-w)[:n_max]])


def _condition(P: PeriodicSS, nd: int, ny: int, nu: int, passes: int = 2):
    """Exact rescaling of states, measurements and controls for the LMI solver.

    The physical states span ~20 decades (VCM resonance state ~1e-2, modal coordinates
    ~1e-12, microactuator states ~1e-12 m): the closed-loop covariances, the balancing
    Cholesky factors of :func:`~.gcsyn.balance_plant` and hence every LMI then lose all
    accuracy in the small states, and Clarabel stops with a numerical error even for the
    *nominal* LMI H2 problem. Here x = diag(s_x) x̃, y = diag(1/s_y) ỹ, u = diag(s_u) ũ with
    s the RMS values of the nominal closed loop with the periodic H2-optimal controller
    (periodic Riccati, coordinate-free), so that every state, measurement and control has
    unit RMS. The first Riccati solve is itself done in coordinates pre-scaled by the
    open-loop finite-horizon state covariance (in SI units it can fail: "symplectic pencil
    has eigenvalues too close to the unit circle"), and a second pass repeats the closed-
    loop scaling in the rescaled coordinates.

    Returns ``(P̃, s_x, s_y, s_u)``; a controller ũ = K̃ ỹ of P̃ is u = diag(s_u) K̃ diag(s_y) y.
    """
    from .riccati import periodic_h2_riccati
    from .system import periodic_lft, periodic_lyapunov

    n = P.nstates
    sx, sy, su = np.ones(n), np.ones(ny), np.ones(nu)
    # pass 0: open-loop finite-horizon state covariance (every input unit white, 500 steps;
    # the rigid body is marginally stable) so that the first Riccati solve is well scaled
    X = np.zeros((n, n))
    for j in range(500):
        k = j % P.N
        Bk = P.B[k][:, nd:]
        X = P.A[k] @ X @ P.A[k].T + Bk @ Bk.T
    dx = np.sqrt(np.diag(X))
    if not np.all(dx > 0):
        raise SynthesisError("track_following_plant: a plant state is not excited by any input")
    P = PeriodicSS([a * (1 / dx)[:, None] * dx[None, :] for a in P.A], [b / dx[:, None] for b in P.B],
                   [c * dx[None, :] for c in P.C], [d.copy() for d in P.D], P.dt)
    sx = sx * dx
    for _ in range(passes):
        Pn = P.subsystem(outputs=slice(nd, None), inputs=slice(nd, None))
        nzw = Pn.noutputs - ny
        K0, CL0, _ = periodic_h2_riccati(Pn, ny, nu)
        # plant-state RMS
        X = periodic_lyapunov(CL0.A, CL0.B)
        dx = np.sqrt(np.mean([np.diag(x)[:n] for x in X], axis=0))
        # measurement and control RMS: extra outputs [y; u] of the closed loop
        Caug = [np.vstack([c[:nzw], c[nzw:], np.zeros((nu, n)), c[nzw:]]) for c in Pn.C]
        Daug = []
        for d in Pn.D:
            eu = np.hstack([np.zeros((nu, d.shape[1] - nu)), np.eye(nu)])
            Daug.append(np.vstack([d[:nzw], d[nzw:], eu, d[nzw:]]))
        rms = periodic_lft(PeriodicSS(Pn.A, Pn.B, Caug, Daug, Pn.dt), K0, ny, nu).output_rms()
        dy, du = rms[nzw:nzw + ny], rms[nzw + ny:nzw + ny + nu]
        if not (np.all(dx > 0) and np.all(dy > 0) and np.all(du > 0)):
            raise SynthesisError("track_following_plant: a state, measurement or control has zero "
                                 "RMS under the nominal H2 controller (unexcited or unused signal)")
        ri = nd + nzw                      # first measurement row of P
        A = [a * (1 / dx)[:, None] * dx[None, :] for a in P.A]
        B = [b / dx[:, None] for b in P.B]
        C = [c * dx[None, :] for c in P.C]
        D = [d.copy() for d in P.D]
        for k in range(P.N):
            B[k][:, -nu:] *= du[None, :]
            D[k][:, -nu:] *= du[None, :]
            C[k][ri:] /= dy[:, None]
            D[k][ri:] /= dy[:, None]
        P = PeriodicSS(A, B, C, D, P.dt)
        sx, sy, su = sx * dx, sy / dy, su * du
    return P, sx, sy, su


def _refactor_uncertainty(P: PeriodicSS, blocks) -> PeriodicSS:
    """Re-split every ΔA_i = B¹_i C¹_i by SVD (B¹ = U S^½, C¹ = S^½ Vᵀ) in the current
    (rescaled) state coordinates, so that B¹ and C¹ are balanced there. Exact: the product
    B¹_i C¹_i, hence the uncertain plant, is unchanged (rank ΔA_i = m(i))."""
    if not blocks:
        return P
    B = [b.copy() for b in P.B]
    C = [c.copy() for c in P.C]
    off = 0
    for r in blocks:
        sl = slice(off, off + r)
        for k in range(P.N):
            U, sv, Vt = np.linalg.svd(B[k][:, sl] @ C[k][sl])
            B[k][:, sl] = U[:, :r] * np.sqrt(sv[:r])
            C[k][sl] = np.sqrt(sv[:r])[:, None] * Vt[:r]
        off += r
    return PeriodicSS(P.A, B, C, P.D, P.dt)


def track_following_plant(modal, gage=None, *, rate_hz: float = 50e3, pes_divisor: int = 2,
                          modes=None, n_modes: int = 2, freq_uncertainty: float | list = 0.02,
                          microactuator=True, vcm=None, common_uncertainty: bool = False,
                          **plant_kw):
    """Uncertain multi-rate periodic plant from ``ModalData``.

    Parameters
    ----------
    modal : fem.ModalData
    gage : (element, surface, theta_deg) or None
        One strain gage (element id of ``modal.element_id``), measured at the fast rate.
    rate_hz : float
        Fast rate (RPES, gage, actuation), Hz; PES at ``rate_hz / pes_divisor``.
    modes : index array, optional
        Modes to keep (default: the ``n_modes`` modes below the fast Nyquist frequency with
        the largest static off-track response to the VCM).
    freq_uncertainty : float or list
        Relative natural-frequency uncertainty ε_i of every kept mode (0 = certain).
    microactuator : bool or synthesis.plant.Microactuator
        Add the dual-stage microactuator (RPES measured at the fast rate).
    common_uncertainty : bool
        One δ for all kept modes (ω_i(1 + ε_i δ), e.g. a temperature or modulus shift that
        moves every frequency together; one repeated-scalar block of multiplicity rank ΔA)
        instead of one independent δ_i per mode (default).

    Returns
    -------
    (UncertainPeriodicSS, dict) — the plant and its bookkeeping (names, scalings, modes).
    """
    from ..plant import Gage, Microactuator, discretize, hdd_plant

    if not (rate_hz > 0):
        raise SynthesisError(f"rate_hz must be > 0, got {rate_hz!r}")
    modes = _default_modes(modal, rate_hz, n_modes) if modes is None else np.asarray(modes, dtype=int)
    if modes.size == 0:
        raise SynthesisError(f"no suspension mode below the Nyquist frequency {rate_hz / 2:g} Hz")
    sub = modal.select_modes(modes)
    eps = np.broadcast_to(np.asarray(freq_uncertainty, dtype=float), (sub.n_modes,))
    if np.any(eps < 0) or np.any(eps >= 1):
        raise SynthesisError(f"freq_uncertainty must be in [0, 1), got {freq_uncertainty!r}")
    gages = []
    if gage is not None:
        try:
            el, surf, th = gage
        except (TypeError, ValueError):
            raise SynthesisError(f"gage must be (element, surface, theta_deg), got {gage!r}") from None
        gages = [Gage(int(el), str(surf), float(th))]
    ma = Microactuator() if microactuator is True else (microactuator or None)

    def build(omega_scale):
        m = sub.select_modes(slice(None))
        m.omega = sub.omega * omega_scale
        P, info = hdd_plant(m, gages, vcm=vcm, microactuator=ma, **plant_kw)
        return discretize(P, info, rate_hz)

    Pd, info = build(np.ones(sub.n_modes))
    A0 = np.asarray(Pd.A)
    dA, Bl, Cl, blocks = [], [], [], []
    uncertain = [i for i in range(sub.n_modes) if eps[i] > 0]
    groups = [uncertain] if common_uncertainty and uncertain else [[i] for i in uncertain]
    for g in groups:
        s = np.ones(sub.n_modes)
        s[g] = 1 + eps[g]
        Ap = np.asarray(build(s)[0].A)
        s[g] = 1 - eps[g]
        Am = np.asarray(build(s)[0].A)
        dA.append((Ap + Am) / 2 - A0)
        U, sv, Vt = np.linalg.svd((Ap - Am) / 2)
        r = int(np.sum(sv > 1e-9 * sv[0]))
        Bl.append(U[:, :r] * np.sqrt(sv[:r]))
        Cl.append(np.sqrt(sv[:r])[:, None] * Vt[:r])
        blocks.append(r)
    Abar = A0 + sum(dA) if dA else A0
    nd = sum(blocks)
    B1 = np.hstack(Bl) if Bl else np.zeros((A0.shape[0], 0))
    C1 = np.vstack(Cl) if Cl else np.zeros((0, A0.shape[0]))
    # ---- partition and scaling ----------------------------------------------------------
    inputs, outputs = list(Pd.input_labels), list(Pd.output_labels)
    u_names = info.inputs["control"]
    y_names = info.outputs["measurement"]
    z_names = info.outputs["performance"]
    w_names = [n for n in inputs if n not in u_names and n not in info.inputs.get("runout", [])]
    iw = [inputs.index(n) for n in w_names]
    iu = [inputs.index(n) for n in u_names]
    iz = [outputs.index(n) for n in z_names]
    iy = [outputs.index(n) for n in y_names]
    B, C, D = np.asarray(Pd.B), np.asarray(Pd.C), np.asarray(Pd.D)
    zs = np.full(len(iz), 1e9)                       # m -> nm for pes and the weighted efforts
    ysig = np.array([np.linalg.norm(D[i, iw]) for i in iy])
    if np.any(ysig <= 0):
        raise SynthesisError("every measurement needs a noise input")
    ys = 1.0 / ysig
    n = A0.shape[0]
    Bf = np.hstack([B1, B[:, iw], B[:, iu]])
    Cf = np.vstack([C1, zs[:, None] * C[iz], ys[:, None] * C[iy]])
    Df = np.zeros((nd + len(iz) + len(iy), nd + len(iw) + len(iu)))
    Df[nd:nd + len(iz), nd:] = zs[:, None] * D[np.ix_(iz, iw + iu)]
    Df[nd + len(iz):, nd:nd + len(iw)] = ys[:, None] * D[np.ix_(iy, iw)]
    P = PeriodicSS([Abar], [Bf], [Cf], [Df], 1.0 / rate_hz)
    div = [pes_divisor if name == "pes_meas" else 1 for name in y_names]
    P = apply_output_sampling(P, sampling_operator(div), slice(nd + len(iz), None))
    dnames = ["omega_" + "_".join(f"mode{int(modes[i]) + 1}" for i in g) for g in groups]
    ri = nd + len(iz)
    Pphys = PeriodicSS(P.A, P.B, [np.vstack([c[:ri], c[ri:] / ys[:, None]]) for c in P.C],
                       [np.vstack([d[:ri], d[ri:] / ys[:, None]]) for d in P.D], P.dt)
    Pphys = UncertainPeriodicSS(Pphys, blocks, nmeas=len(iy), ncon=len(iu), output_names=z_names,
                                input_names=w_names, delta_names=dnames)
    P, sx, sy, su = _condition(P, nd, len(iy), len(iu))
    P = _refactor_uncertainty(P, blocks)
    del n
    Pu = UncertainPeriodicSS(P, blocks, nmeas=len(iy), ncon=len(iu), output_names=z_names,
                             input_names=w_names, delta_names=dnames)
    book = {"measurement_names": y_names, "control_names": u_names, "meas_scale": ys * sy,
            "ctrl_scale": su, "state_scale": sx, "physical_plant": Pphys,
            "z_names": z_names, "units": {z: "nm" for z in z_names},
            "modes": [int(m) for m in modes], "zeta": [float(z) for z in sub.zeta],
            "effort_weights": {z: float(D[outputs.index(z), inputs.index("u" + z[2:])])
                               for z in z_names if z.startswith("zu_") and "u" + z[2:] in inputs},
            "uncertain_modes": [{"mode": int(modes[i]) + 1, "f_hz": float(sub.omega[i] / (2 * math.pi)),
                                 "rel_uncertainty": float(eps[i])} for i in range(sub.n_modes)]}
    return Pu, book


#: The range continuation of the design run's periodic method (fractions of the frequency
#: uncertainty; each step warm-started from the last, see :mod:`.continuation`).
CONTINUATION = (0.5, 1.0)

#: Initial scalings F = τ·I tried in order (first feasible wins). On the suspension plants
#: of this project the H2 controller is never robust under time-varying δ (step 2 is
#: infeasible) and τ = 10 is the value that is feasible in the conditioned coordinates.
TAU_GRID = (10.0, 1.0, 100.0, 0.1, 1000.0)


def _rescale(K: PeriodicSS, meas: np.ndarray, ctrl: np.ndarray) -> PeriodicSS:
    """K with its measurements multiplied by ``meas`` and its controls by ``ctrl`` on the way
    in and out: the conditioned plant's controller in physical signals (and back with the
    reciprocals)."""
    S, Su = np.diag(np.asarray(meas, float)), np.diag(np.asarray(ctrl, float))
    return PeriodicSS(K.A, [b @ S for b in K.B], [Su @ c for c in K.C], [Su @ d @ S for d in K.D], K.dt)


def track_following_from_modal(modal, gage=None, *, rate_hz: float = 50e3, pes_divisor: int = 2,
                               modes=None, n_modes: int = 2, freq_uncertainty=0.02,
                               microactuator=True, max_iter: int = 1, n_samples: int = 400,
                               seed: int = 0, tau_grid=TAU_GRID, initial_analysis: bool = False,
                               continuation=None, **plant_kw) -> TrackFollowingDesign:
    """Periodic guaranteed-cost track-following design for a suspension (Conway & Horowitz).

    Builds :func:`track_following_plant` (PES at ``rate_hz/pes_divisor``; RPES, gage and
    actuation at ``rate_hz``; uncertain modal frequencies), runs steps 1–6
    (:func:`gcsyn_full`) and a Monte Carlo analysis over ``n_samples`` uncertainty samples.

    Defaults (an interactive run, ~1–2 min on 2 cores): the ``n_modes = 2`` modes with the
    largest static off-track response, natural frequencies uncertain by ±2 %
    (``freq_uncertainty``), one 3–4 cycle (``max_iter``), scalings initialized by the line
    search over F = τ·I (``tau_grid``) without the step-2 analysis of the H2 controller
    (``initial_analysis``; it is infeasible for these plants and costs one LMI solve).

    Why ±2 %: Theorem 5 certifies the cost for arbitrarily *time-varying* δ_k with
    D-scalings only, which bounds the effect of δ as if it were complex: a mode of damping
    ratio ζ whose frequency is uncertain by ±ε can then be certified only if the controller
    damps it to ζ_cl ≳ ε. On the default suspension (ζ = 0.02; modes 4 and 5 at 12.7 and
    13.4 kHz, above the 12.5 kHz PES Nyquist frequency, seen at the fast rate by the gage)
    ±2 % on both modes is certifiable, ±3 % is not (no feasible initial scaling); mode 5
    alone tolerates ±10 % with the gage (table in docs/periodic.md).

    ``continuation`` — a range continuation in the frequency uncertainty
    (:class:`~.continuation.Continuation` or increasing fractions of ``freq_uncertainty``, e.g.
    :data:`CONTINUATION`): each step is warm-started from the last, which certifies ranges the
    alternation from the H2 controller cannot reach. With ``Continuation(strict=False)`` the
    largest certified fraction is returned (``certified_fraction``; the Monte Carlo then samples
    that range) instead of an error; ``continuation`` lists the guaranteed cost of every step.

    Returns
    -------
    TrackFollowingDesign

    Raises
    ------
    SynthesisError
        Invalid input, or no robustly stabilizing controller for the uncertainty given.
    """
    t0 = time.perf_counter()

    def build(fraction: float = 1.0):
        eps = np.asarray(freq_uncertainty, dtype=float) * fraction
        return track_following_plant(modal, gage, rate_hz=rate_hz, pes_divisor=pes_divisor,
                                     modes=modes, n_modes=n_modes, freq_uncertainty=eps,
                                     microactuator=microactuator, **plant_kw)

    def plant_at(fraction: float):
        # the LFT interpolates the ±ε models, so every range is rebuilt (scaling the ±ε LFT
        # would keep its centre, shifted by the curvature at ε); controllers move between
        # the differently conditioned plants in physical signals
        P, b = build(fraction)
        S, Su = b["meas_scale"], b["ctrl_scale"]
        return P, lambda K: _rescale(K, S, Su), lambda K: _rescale(K, 1.0 / S, 1.0 / Su)

    Pu, book = build()
    try:
        if continuation is not None:
            c = continuation if isinstance(continuation, Continuation) else Continuation(
                fractions=tuple(continuation), max_iter=max_iter)
            res = gcsyn_continuation(Pu, c, tau_grid=tau_grid, initial_analysis=initial_analysis,
                                     plant_at=plant_at)
            if res.fraction != 1.0:
                Pu, book = build(res.fraction)
        else:
            res = gcsyn_full(Pu, max_iter=max_iter, tau_grid=tau_grid,
                             initial_analysis=initial_analysis)
    except SynthesisError as exc:
        if "no robustly stabilizing controller" not in str(exc) and "continuation:" not in str(exc):
            raise
        um = ", ".join(f"mode {m['mode']} ({m['f_hz']:.0f} Hz, zeta {z:.3g}, +-{100 * m['rel_uncertainty']:g} %)"
                       for m, z in zip(book["uncertain_modes"], book["zeta"]))
        if "continuation:" in str(exc):
            raise SynthesisError(f"periodic track following, uncertain {um}: {exc}") from None
        raise SynthesisError(
            f"periodic track following: no controller with a guaranteed cost for the frequency "
            f"uncertainty of {um} (gage {gage!r}). Theorem 5 treats the uncertainty as time-varying: "
            f"a mode can be certified only if the loop damps it to about zeta >= its relative "
            f"frequency uncertainty. Lower freq_uncertainty, add a gage that sees these modes, or "
            f"choose other modes.") from None
    mc = monte_carlo(res.CL, n_samples, seed=seed) if Pu.nd else monte_carlo(res.CL, deltas=np.zeros((1, 0)))
    K = _rescale(res.K, book["meas_scale"], book["ctrl_scale"])
    names = book["z_names"]
    as_d = lambda v: {n: float(x) for n, x in zip(names, v)}  # noqa: E731
    return TrackFollowingDesign(
        K=K, result=res, plant=Pu, guaranteed=as_d(res.cost), nominal=as_d(mc["nominal"]),
        worst_case=as_d(mc["worst"]), all_stable=mc["all_stable"],
        measurement_names=book["measurement_names"], control_names=book["control_names"],
        units=book["units"], uncertain_modes=book["uncertain_modes"], history=res.history,
        physical_plant=book["physical_plant"],
        max_spectral_radius=float(np.max(mc["spectral_radius"])) if len(mc["spectral_radius"]) else 0.0,
        effort_weights=book["effort_weights"], time_s=time.perf_counter() - t0,
        continuation=res.continuation, certified_fraction=float(res.fraction))
