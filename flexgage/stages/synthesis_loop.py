"""One LTI loop of the synthesis stage — plant, design, evaluation — and the gage's worth.

- :func:`plant`: the generalized plant of the ``[synthesis]`` specification. Disturbance model
  ``drive`` (default): :func:`synthesis.hdd.drive.drive_plant` — rotational vibration, windage
  at the IEEJ benchmark's fan level, RRO harmonics (deterministic, ``runout`` input), PES and
  gage noise; ``white``: :func:`synthesis.plant.hdd_plant`'s white VCM input disturbance and
  windage intensities as given. ZOH-discretized at ``sample_rate_hz`` (0: continuous).
- :func:`design`: the controller of ``method`` on the plant without the deterministic input.
- :func:`evaluate`: PES σ per source (:func:`synthesis.disturbances.pes_budget`: H2 norm of
  each stochastic column, steady-state response at the RRO harmonics), the total 3σ, the
  loop margins at the VCM input (:func:`synthesis.loop_margins`: bandwidth = gain crossover)
  and the peak of the PES sensitivity on a frequency grid.
- :func:`poor_gage`, :func:`gage_comparison`: the same method and model designed with no
  gage, with the placement map's best gage and with a poor one (Oldham et al. motivate
  the map by the closed-loop PES a gage buys), as the summary keys :data:`SUMMARY_KEYS`.

Part of the synthesis stage's code (:data:`flexgage.stages.synthesis.STAGE`'s fingerprint).
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .synthesis_value import CASES, SUMMARY_KEYS

__all__ = ["plant", "drive_windage", "design", "design_figures", "frequency_grid", "targets",
           "evaluate", "poor_gage", "gage_comparison", "pes_figures", "CASES",
           "SUMMARY_KEYS", "OBSERVABLE_FLOOR"]

#: A candidate of the placement map is *observable* when its smallest observability
#: eigenvalue (``obs_min_eig``, Oldham eqs. 33-34) is at least this fraction of the map's
#: largest: the poor gage is the worst-ranked of those. The worst of the whole map sees no
#: strain at all (cost = the open-loop cost J_open): its loop is the no-gage loop by
#: construction.
OBSERVABLE_FLOOR = 1e-3

#: Loop-transfer recovery of the margin-constrained design (``margin_design = "ltr"``):
#: RMS of the fictitious VCM input noise, V per PES sample (a third of the default 3 V
#: limit; the recovery is saturated there: no gage, effort weight 1e-6, 3σ 10.31-10.38 nm
#: for 0.32-32 V) ...
LTR_NOISE_V = 1.0
#: ... and the gages' design noise below the H2 loop's crossover, times their own noise σ
#: (best gage, 1 V, shaping at 1 kHz: 1e3 keeps the gage's 1.4 % over no gage; 1e2 lets the
#: recovery turn into high-gain gage feedback, 19.7 nm; 1e4 ignores the gage below the
#: crossover, 10.31 nm = no gage); tuned together with LTR_NOISE_V (at 3.2 V, 1e3 gives 11.4 nm).
GAGE_SHAPE_GAIN = 1e3


def _vcm(spec: Mapping[str, Any]):
    """The VCM of Chen et al. (6.4) with the design's limit, weight and disturbance."""
    from synthesis.plant import VCM

    return VCM(u_max=spec["max_control_v"], weight=spec["effort_weight"],
               disturbance=spec.get("vcm_disturbance", 1.0), arm_length=spec["arm_length_m"])


def plant(spec: Mapping[str, Any], modal, gages, resonance_scale: float = 1.0,
          runout: bool = False, windage: float | None = None):
    """``(P, info, gage objects)``: the (discretized) generalized plant of ``spec``.

    ``resonance_scale`` multiplies the frequency of every resonance: the modes of ``modal``
    and the VCM arm's (Chen et al. eq. 6.4). ``runout``: add the deterministic ``runout``
    input (drive model only: the RRO enters there). ``windage``: the drive model's windage
    intensity when already known (:func:`drive_windage`).
    """
    from synthesis.plant import Gage, Microactuator, discretize, hdd_plant

    rate = spec["sample_rate_hz"]
    g_objs = [Gage(int(g["element"]), g["surface"], float(g["theta_deg"]),
                   k_sense=spec["k_sense"], noise=spec["gage_noise"]) for g in gages]
    vcm = _vcm(spec)
    drive = spec.get("disturbance_model", "white") == "drive"
    if drive and windage is None:
        windage = drive_windage(spec, modal)
    if resonance_scale != 1.0:
        b = resonance_scale
        modal = dataclasses.replace(modal, omega=modal.omega * b)
        vcm = dataclasses.replace(vcm, resonance_2zw=vcm.resonance_2zw * b, resonance_wn2=(
            None if vcm.resonance_wn2 is None else vcm.resonance_wn2 * b**2))
    ma = Microactuator(model="chen") if spec["microactuator"] == "chen9.2" else None
    pes_rate = rate if rate > 0 else 5e4
    pes_noise = (spec["pes_noise_nm"] * 1e-9) ** 2 / pes_rate
    if drive:
        from synthesis.hdd.drive import drive_plant

        P, info = drive_plant(modal, g_objs, vcm, pes_noise=pes_noise, windage=windage,
                              runout=runout, microactuator=ma)
    else:
        P, info = hdd_plant(modal, g_objs, vcm, ma, pes_noise=pes_noise, windage=spec["windage"])
    if rate > 0:
        P, info = discretize(P, info, rate)
    return P, info, g_objs


def drive_windage(spec: Mapping[str, Any], modal) -> float:
    """The drive model's windage intensity: the IEEJ benchmark's fan level on the nominal
    modes (:func:`synthesis.hdd.drive.windage_intensity`); 0 without FE disturbance
    patterns (no windage input; the stage notes it)."""
    if modal.disturbance_gain is None:
        return 0.0
    from synthesis.hdd.drive import fan_sigma, windage_intensity

    return windage_intensity(modal, fan_sigma(), _vcm(spec))


def _lqg(P, info):
    """LQG of the generalized plant (weights and noise from its C1, D12, B1, D21), solved on
    the plant rescaled as :func:`synthesis.h2syn` does (:func:`synthesis._lti.scale_plant`:
    the controller is unchanged by the scaling, and the drive model's signals span many
    decades), and scaled back."""
    import control as ct

    from synthesis._lti import partition, scale_plant
    from synthesis.lqg import lqg

    nw = P.ninputs - info.ncon
    nz = P.noutputs - info.nmeas
    A, B, C, D, sc = scale_plant(*(np.asarray(x, float) for x in (P.A, P.B, P.C, P.D)),
                                 partition(P, info.nmeas, info.ncon))
    B1, B2 = B[:, :nw], B[:, nw:]
    C1, C2 = C[:nz], C[nz:]
    D12, D21, D22 = D[:nz, nw:], D[nz:, :nw], D[nz:, nw:]
    sysu = ct.ss(A, B2, C2, D22, P.dt)
    # process noise B1 w, measurement noise D21 w (w white, unit intensity/variance):
    # QN = I, RN = D21 D21', cross term E[w (D21 w)'] = D21'
    cross = B1 @ D21.T  # correlation of process and measurement noise
    Ks, _ = lqg(sysu, C1.T @ C1, D12.T @ D12, np.eye(nw), D21 @ D21.T, G=B1,
                N=C1.T @ D12, NN=D21.T if np.any(cross) else None)
    Ak, Bk, Ck, Dk = sc.controller(*(np.asarray(x, float) for x in (Ks.A, Ks.B, Ks.C, Ks.D)))
    return ct.ss(Ak, Bk, Ck, Dk, P.dt, inputs=list(P.output_labels[nz:]),
                 outputs=list(P.input_labels[nw:]), name="K_lqg")


def design(method: str, P, info, spec: Mapping[str, Any] | None = None,
           f_hz: np.ndarray | None = None, shifted: list | None = None
           ) -> tuple[Any, Any, float, dict | None]:
    """``(K, CL, gamma, record)``: the controller of ``method`` (``h2``, ``hinf``, ``lqg``)
    for the plant ``P`` without its deterministic ``runout`` input, and that closed loop
    (w -> z).

    With ``spec["margin_design"] == "ltr"`` (``h2`` and ``lqg``) the controller is the
    margin-constrained design of :func:`synthesis.margin_h2.margin_h2`: the H2 optimum if it
    meets the ``[synthesis]`` margin targets (:func:`targets`), else loop-transfer recovery at
    the VCM input with the gages' low-frequency design noise and a search on the effort
    weight, scored by the PES 3σ of :func:`pes_figures` (with the RRO when ``P`` has it) on
    the grid ``f_hz`` (Hz). ``shifted`` (:func:`shifted_plants`): plants with shifted
    resonances on which the design must also be stable. ``record`` is the search's (None
    without it); ``gamma`` is the closed-loop H2 norm of the returned controller on the real
    plant.
    """
    from synthesis import h2norm, hinfsyn
    from synthesis.h2 import closed_loop, h2_controller

    Ps = info.synthesis_plant(P)
    record = None
    if method == "hinf":
        K, CL, gamma, _ = hinfsyn(Ps, info.nmeas, info.ncon)
        return K, CL, float(gamma), None
    if spec is not None and spec.get("margin_design", "none") == "ltr" and f_hz is not None:
        from synthesis.margin_h2 import margin_h2

        meas = list(info.outputs["measurement"])

        def solve(Pd):
            return h2_controller(Pd, info.nmeas, info.ncon) if method == "h2" else _lqg(Pd, info)

        dt = float(P.dt or 0.0)
        pes_rate = 1.0 / dt if dt else 5e4
        K, record = margin_h2(
            Ps, info.nmeas, info.ncon, solve, lambda k: pes_3sigma_nm(P, info, k),
            f_hz, y_index=meas.index("pes_meas"), targets=targets(spec),
            ltr_variance=LTR_NOISE_V**2 if dt else LTR_NOISE_V**2 / pes_rate,
            shaped=[i for i, n in enumerate(meas) if n.startswith("gage_")],
            shape_gain=GAGE_SHAPE_GAIN, extra=_shift_check(shifted, info) if shifted else None)
    elif method == "h2":
        K = h2_controller(Ps, info.nmeas, info.ncon)
    else:
        K = _lqg(Ps, info)
    CL = closed_loop(Ps, K, info.nmeas, info.ncon)
    return K, CL, float(h2norm(CL)), record


def shifted_plants(spec: Mapping[str, Any], modal, gages, windage: float | None = None) -> list:
    """``[(scale, synthesis plant)]`` with every resonance at each of ``resonance_scales``
    (:func:`plant`) when ``robust_resonance_scales`` asks the design to be stable on them;
    else ``[]``."""
    if not (spec.get("robust_resonance_scales") and spec.get("resonance_scales")):
        return []
    out = []
    for b in spec["resonance_scales"]:
        Pb, ib, _ = plant(spec, modal, gages, resonance_scale=b, windage=windage)
        out.append((float(b), ib.synthesis_plant(Pb)))
    return out


def _shift_check(shifted: list, info):
    """``K -> violations``: closed-loop instability on each shifted plant."""
    from synthesis.h2 import closed_loop

    def check(K) -> list[str]:
        bad = []
        for b, Pb in shifted:
            A = np.asarray(closed_loop(Pb, K, info.nmeas, info.ncon).A, float)
            ev = np.linalg.eigvals(A)
            if (np.max(np.abs(ev)) >= 1.0) if Pb.dt else (np.max(ev.real) >= 0.0):
                bad.append(f"unstable with every resonance at {100 * b:g} %")
        return bad

    return check


def design_figures(record: dict | None, effort_weight: float) -> dict[str, Any]:
    """What a loop's figures say of its margin-constrained design: the effort weight used
    (m/V) and the PES 3σ (nm) of the unconstrained H2 optimum (empty without the search)."""
    if record is None:
        return {}
    return {"effort_weight": effort_weight * record["effort_scale"],
            "optimum_pes_3sigma_nm": record["optimum_score"], "recipe": record["recipe"]}


def frequency_grid(dt: float) -> np.ndarray:
    """(600,) Hz: the grid of the margins search, the sensitivity peak and the figures — 10 Hz
    to 0.999 × Nyquist (continuous: to 100 kHz), logarithmic."""
    f_max = 0.5 / dt if dt else 1e5
    return np.logspace(1, np.log10(f_max * 0.999), 600)


def targets(spec: Mapping[str, Any]):
    """The margin targets of ``[synthesis]`` (:class:`synthesis.margin_h2.MarginTargets`)."""
    from synthesis.margin_h2 import MarginTargets

    return MarginTargets(phase_margin_deg=spec.get("min_phase_margin_deg", 30.0),
                         gain_margin_db=spec.get("min_gain_margin_db", 6.0),
                         max_sensitivity_db=spec.get("max_sensitivity_db", 8.0),
                         disk_alpha=spec.get("min_disk_margin", 0.5))


def _channels(info) -> dict[str, list[str]]:
    """Stochastic inputs grouped by source (the PES budget's labels)."""
    groups: dict[str, list[str]] = {}
    for name in info.inputs["disturbance"] + info.inputs["noise"]:
        label = ("windage" if name.startswith("f_") else "rv" if name == "d_rv" else
                 "vcm_input" if name == "d_vcm" else "pes_noise" if name == "n_pes" else
                 "rpes_noise" if name == "n_rpes" else "gage_noise")
        groups.setdefault(label, []).append(name)
    return groups


def pes_3sigma_nm(P, info, K) -> float:
    """PES 3σ (nm) of the loop of ``K`` on ``P`` — :func:`pes_figures`' total without the
    budget: one H2 norm over every stochastic input and the RRO's harmonic response."""
    from synthesis import h2norm
    from synthesis.disturbances import harmonic_sigma
    from synthesis.h2 import closed_loop

    CLr = closed_loop(P, K, info.nmeas, info.ncon)
    ins = list(CLr.input_labels)
    io = list(CLr.output_labels).index("pes")
    idx = [ins.index(n) for names in _channels(info).values() for n in names]
    A, B, C, D = (np.asarray(M, float) for M in (CLr.A, CLr.B, CLr.C, CLr.D))
    var = h2norm(ct_ss(A, B[:, idx], C[io:io + 1], D[io:io + 1][:, idx], CLr.dt)) ** 2
    if info.inputs.get("runout"):
        from synthesis.hdd.drive import rro

        j = ins.index("runout")
        f_rro, a_rro = rro()
        var += harmonic_sigma(ct_ss(A, B[:, j:j + 1], C[io:io + 1], D[io:io + 1, j:j + 1],
                                    CLr.dt), f_rro, a_rro) ** 2
    return float(3e9 * np.sqrt(var))


def ct_ss(A, B, C, D, dt):
    """``control.ss`` (imported on use)."""
    import control as ct

    return ct.ss(A, B, C, D, dt)


def pes_figures(P, info, K) -> dict[str, Any]:
    """PES σ per source (``pes_budget_nm``), total σ and 3σ (nm) of the loop of ``K`` on
    ``P``: stochastic sources by the H2 norms of their columns, the RRO (when ``P`` has the
    ``runout`` input) by the steady-state response at its harmonics; the sources are
    uncorrelated, so variances add."""
    from synthesis.disturbances import pes_budget
    from synthesis.h2 import closed_loop

    CLr = closed_loop(P, K, info.nmeas, info.ncon)
    harmonics = {}
    if info.inputs.get("runout"):
        from synthesis.hdd.drive import rro

        f_rro, a_rro = rro()
        harmonics["rro"] = ("runout", f_rro, a_rro)
    b = pes_budget(CLr, "pes", stochastic=_channels(info), harmonics=harmonics)
    return {"pes_budget_nm": {k: v * 1e9 for k, v in b["sigma"].items()},
            "pes_sigma_nm": b["total_sigma"] * 1e9, "pes_3sigma_nm": b["3sigma"] * 1e9}


def evaluate(P, info, K, f_hz: np.ndarray, margin_targets=None) -> dict[str, Any]:
    """Figures of one loop: PES σ per source and 3σ (m), margins at the VCM input, PES
    sensitivity peak on ``f_hz`` (Hz), and whether the loop meets ``margin_targets``.

    Parameters
    ----------
    P, info : the plant of :func:`plant` (with ``runout`` when the model has RRO)
    K : control.StateSpace, y -> u (positive feedback)
    f_hz : (F,) frequency grid of the sensitivity peak, Hz
    margin_targets : synthesis.margin_h2.MarginTargets, optional (default: the defaults)

    The targets are checked on :func:`synthesis.loop_margins` (every control input: the
    smallest gain, phase and disk margin) and the sensitivity peak; a loop whose margins the
    library cannot define misses them. Adds ``targets`` (dict), ``targets_met`` (bool) and
    ``target_violations`` (list of str).
    """
    from synthesis import loop_margins
    from synthesis.errors import SynthesisError
    from synthesis.freqresp import Response
    from synthesis.margin_h2 import MarginTargets

    out: dict[str, Any] = pes_figures(P, info, K)
    G = info.loop_plant(P)
    worst: dict[str, Any] = {}
    try:
        margins = loop_margins(G, K)
        out["margins"] = [{k: getattr(mk, k) for k in (
            "loop", "gain_margin_db", "phase_margin_deg", "gain_crossover_hz",
            "phase_crossover_hz", "disk_alpha", "disk_gain_margin_db", "disk_phase_margin_deg")}
            for mk in margins]
        m = margins[0]  # the VCM input
        out.update(bandwidth_hz=m.gain_crossover_hz, gain_margin_db=m.gain_margin_db,
                   phase_margin_deg=m.phase_margin_deg, disk_alpha=m.disk_alpha,
                   disk_margin_db=m.disk_gain_margin_db)
        worst = {k: min(abs(getattr(mk, k)) for mk in margins)
                 for k in ("gain_margin_db", "phase_margin_deg", "disk_alpha")}
    except SynthesisError as exc:  # margins the library cannot define: reported as such
        out["margins_error"] = str(exc).splitlines()[0]
    w = 2 * np.pi * np.asarray(f_hz, float)
    Gf = Response.of(G).at(w)
    Kf = Response.of(K).at(w)
    iy = list(info.outputs["measurement"]).index("pes_meas")
    So = np.linalg.inv(np.eye(Gf.shape[1])[None] - Gf @ Kf)
    out["max_sensitivity_db"] = float(20 * np.log10(np.max(np.abs(So[:, iy, iy]))))
    tg = margin_targets or MarginTargets()
    viol = tg.violations({**worst, "max_sensitivity_db": out["max_sensitivity_db"]})
    out.update(targets=dataclasses.asdict(tg), targets_met=not viol, target_violations=viol)
    return out


def poor_gage(placement_dir: Path | None, rank_by: str,
              floor: float = OBSERVABLE_FLOOR) -> dict | None:
    """The poor gage of the placement map: the worst-ranked element (best-over-angle
    candidate of each element, ``placement.csv``) among those whose ``obs_min_eig`` is at
    least ``floor`` times the map's largest (:data:`OBSERVABLE_FLOOR`; ``rule`` =
    ``"observable"``), or of all elements when the map has no ``obs_min_eig`` column (``rule``
    = ``"worst"``). None without a map.

    Returns ``{"element", "surface", "theta_deg", "rank", "of", "cost", "obs_min_eig",
    "region", "criterion", "rule"}`` (``of``: elements in the map; ``cost``: the value of the
    ranking criterion ``rank_by``).
    """
    f = None if placement_dir is None else Path(placement_dir) / "placement.csv"
    if f is None or not f.is_file():
        return None
    with open(f, newline="") as fh:
        fh.readline()  # the comment line
        rows = list(csv.DictReader(fh))
    ranks = np.array([int(r["rank"]) for r in rows])
    rule = "worst"  # without the observability column (criteria without it): the worst element
    ok = np.arange(len(rows))
    if "obs_min_eig" in rows[0]:
        obs = np.array([float(r["obs_min_eig"]) for r in rows])
        ok, rule = np.flatnonzero(obs >= floor * obs.max()), "observable"
    k = int(ok[np.argmax(ranks[ok])])
    r = rows[k]
    return {"element": int(r["element"]), "surface": r["surface"],
            "theta_deg": float(r["theta_deg"]), "rank": int(r["rank"]), "of": len(rows),
            "cost": float(r[rank_by]), "criterion": rank_by, "rule": rule,
            "obs_min_eig": float(r["obs_min_eig"]) if "obs_min_eig" in r else None,
            "region": r["region"]}


def gage_comparison(spec: Mapping[str, Any], modal, method: str, f_hz: np.ndarray,
                    loops: Mapping[str, tuple], best: Mapping[str, Any] | None,
                    poor: Mapping[str, Any] | None, windage: float | None = None
                    ) -> tuple[list[dict], dict[str, Any]]:
    """The no-gage / best-gage / poor-gage loops side by side.

    ``loops``: cases already designed and evaluated (``{case: (P, info, K, evaluate(...))}``,
    e.g. the main design);
    the others are designed here. ``best``/``poor``: gage dicts (``element``, ``surface``,
    ``theta_deg``), None to leave the case out; ``windage``: as :func:`plant`. Returns ``(rows, summary)``: one dict per
    case (gages, the figures of :func:`evaluate`, or ``error``: the one-line reason why a case
    other than the run's own design could not be designed) and the flat :data:`SUMMARY_KEYS`
    (None for such a case).
    """
    from synthesis.errors import SynthesisError

    want = {"no_gage": [], "best_gage": [best] if best else None,
            "poor_gage": [poor] if poor else None}
    rows, summary = [], {}
    for case in CASES:
        gages = want[case]
        if gages is None:
            continue
        row = {"case": case, "gages": [f"{int(g['element'])}:{g['surface']}:{float(g['theta_deg']):g}"
                                       for g in gages]}
        if case == "poor_gage":
            row["map"] = dict(poor)
        rows.append(row)
        if case in loops:
            P, info, K, ev = loops[case]
        else:
            try:
                P, info, _ = plant(spec, modal, gages, windage=windage,
                                   runout=spec.get("disturbance_model") == "drive")
                K, _, _, rec = design(method, P, info, spec, f_hz,
                                      shifted_plants(spec, modal, gages, windage))
                ev = dict(evaluate(P, info, K, f_hz, targets(spec)), **design_figures(
                    rec, spec["effort_weight"]))
            except SynthesisError as exc:
                # a comparison loop the library cannot design (e.g. a Riccati equation that
                # fails its residual check): that row says why and its summary keys are
                # None; the run's own design is not affected
                row["error"] = str(exc).splitlines()[0]
                summary.update({key.format(case=case): None for key in SUMMARY_KEYS})
                continue
        row.update({k: v for k, v in ev.items() if k != "margins"})
        for key in SUMMARY_KEYS:
            name = key.split("_{case}")[0]
            summary[key.format(case=case)] = ev.get(
                {"pes_3sigma": "pes_3sigma_nm", "bandwidth": "bandwidth_hz",
                 "gain_margin": "gain_margin_db", "phase_margin": "phase_margin_deg",
                 "disk_margin": "disk_margin_db", "max_sensitivity": "max_sensitivity_db"}[name])
    return rows, summary
