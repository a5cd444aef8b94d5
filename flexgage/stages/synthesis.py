"""The synthesis stage, wired to :mod:`synthesis`.

Plant: :func:`synthesis.plant.hdd_plant` from the modal data, the chosen gage(s) of the
placement stage (``synthesis.use_gages``), the VCM of Chen et al. (6.4) and optionally the
microactuator (9.2); ZOH-discretized at ``synthesis.sample_rate_hz`` by
:func:`synthesis.plant.discretize` (0: continuous-time design).

Controllers: ``h2`` (:func:`synthesis.h2syn`), ``hinf`` (:func:`synthesis.hinfsyn`, γ
iteration), ``lqg`` (:func:`synthesis.lqg.lqg` with the weights and noise intensities of the
generalized plant: Q = C1ᵀC1, R = D12ᵀD12, N = C1ᵀD12, QN = B1B1ᵀ, RN = D21D21ᵀ,
NN = B1D21ᵀ — the LQG reading of the same H2 problem, solved independently) and
``periodic`` (:func:`synthesis.periodic.track_following.track_following_from_modal`).

Inputs: the plant specification of the ``[synthesis]`` table (method, rates, noise and
disturbance intensities, VCM weight and limit, microactuator) and, when gages are fed back,
their sensitivity and noise from ``[placement]``; the gages themselves arrive with the
placement stage's value.

Analysis: PES σ and 3σ (:func:`synthesis.pes_sigma`), RMS control effort, loop margins
(:func:`synthesis.loop_margins`), output sensitivity (:func:`synthesis.sensitivity`);
frequency responses for the Bode, sensitivity and PES-spectrum figures.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..serialize import json_text
from .base import DesignView, Stage
from .synthesis_loop import LTR_NOISE_V, OBSERVABLE_FLOOR
from .synthesis_value import SynthesisValue, ss_arrays

__all__ = ["STAGE", "SynthesisValue", "synthesize"]

#: Keys of ``[synthesis]`` that every method reads.
_COMMON = ("method", "sample_rate_hz", "use_gages", "vcm", "microactuator", "effort_weight",
           "max_control_v", "arm_length_m")
#: ... and those of the LTI methods (lqg, h2, hinf), of their ``white`` disturbance model,
#: or of the periodic design.
_LTI = ("pes_noise_nm", "resonance_scales", "disturbance_model", "compare_gages",
        "margin_design", "min_phase_margin_deg", "min_gain_margin_db", "max_sensitivity_db",
        "min_disk_margin", "robust_resonance_scales")
_WHITE = ("windage", "vcm_disturbance")
_PERIODIC = ("fast_rate_hz", "uncertain_modes", "freq_uncertainty", "max_iterations",
             "monte_carlo_samples", "vcm_disturbance")

READS = ("synthesis", "placement.k_sense", "placement.v")


def _num(x) -> str:
    """A margin for the report: 3 significant digits, '∞' for none or infinite."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "∞"
    return f"{x:.3g}"


def _inputs(v: DesignView) -> dict[str, Any]:
    method = v["synthesis.method"]
    if method == "periodic":
        keys = _COMMON + _PERIODIC
    else:
        keys = _COMMON + _LTI + (_WHITE if v["synthesis.disturbance_model"] == "white" else ())
    spec = {k: v[f"synthesis.{k}"] for k in keys}
    if spec["use_gages"] or (method != "periodic" and spec["compare_gages"]):
        spec["k_sense"] = v["placement.k_sense"]
        if method != "periodic":
            spec["gage_noise"] = v["placement.v"]
    return spec


def _enabled(v: DesignView) -> bool:
    return bool(v["synthesis.enabled"])


def synthesize(spec: Mapping[str, Any], modal, gages: list[Mapping[str, Any]], prog,
               placement=None) -> "SynthesisValue":
    """The synthesis computation of ``flexgage run`` and ``flexgage synth``.

    Parameters
    ----------
    spec : mapping
        The plant specification and method (the stage's inputs, see :func:`_inputs`).
    modal : fem.ModalData
    gages : list of mapping
        ``element`` (id), ``surface`` and ``theta_deg`` of every gage fed back.
    prog : flexgage.progress.Progress
    placement : flexgage.stages.placement.PlacementValue, optional
        The placement map: its best gage and a poor one (:func:`.synthesis_loop.poor_gage`)
        are designed beside the no-gage loop (``compare_gages``).

    Returns
    -------
    SynthesisValue
    """
    spec = dict(spec)
    if spec["method"] == "periodic":
        value = _compute_periodic(spec, modal, gages, prog)
    else:
        from synthesis.threads import dense_threads

        # every matrix of an LTI design is small (plants of tens of states): one BLAS
        # thread throughout, as the library's entry points have (synthesis.threads)
        with dense_threads(0):
            value = _compute_lti(spec, modal, gages, prog, placement)
    value.info["inputs"] = spec
    return value


def _compute(inputs: Mapping[str, Any], upstream: Mapping[str, Any], prog) -> "SynthesisValue":
    placement = upstream.get("placement")
    gages = list(placement.chosen) if placement is not None and inputs["use_gages"] else []
    return synthesize(inputs, upstream["modes"].modal, gages, prog, placement=placement)


def _compute_lti(spec: dict, modal, gages, prog, placement=None) -> "SynthesisValue":
    from synthesis import output_rms, pes_sigma
    from synthesis.errors import SynthesisError

    from .synthesis_loop import (design, design_figures, drive_windage, evaluate,
                                 frequency_grid, gage_comparison, pes_figures, plant, poor_gage,
                                 shifted_plants, targets)

    method = spec["method"]
    drive = spec["disturbance_model"] == "drive"
    with prog.ticker("building the generalized plant"):
        windage = drive_windage(spec, modal) if drive else None
        P, info, g_objs = plant(spec, modal, gages, runout=drive, windage=windage)
    nmeas, ncon = info.nmeas, info.ncon
    dt = float(P.dt or 0.0)
    f_hz = frequency_grid(dt)
    ltr = spec.get("margin_design") == "ltr" and method != "hinf"
    with prog.ticker(f"{method} synthesis ({P.nstates} plant states)"
                     + (", margin-constrained" if ltr else "")):
        K, CL, gamma, record = design(method, P, info, spec, f_hz,
                                      shifted_plants(spec, modal, gages, windage))
    s1 = pes_sigma(CL, "pes")[0]  # the stochastic part (CL has no runout input)
    nw = P.ninputs - ncon
    nz = P.noutputs - nmeas
    G = P[list(range(nz, P.noutputs)), list(range(nw, P.ninputs))]  # P22: u -> y
    Tw = CL  # w -> z
    rms = output_rms(CL)
    stable, rho = _closed_loop_stable(CL)
    if not stable or not math.isfinite(s1):
        raise SynthesisError(
            f"synthesis.method = {method!r}: the controller does not stabilize the plant "
            f"(closed-loop {'spectral radius' if dt else 'largest real part of the poles'} "
            f"{rho:.6g}); try another method or sample rate")
    with prog.ticker("PES budget and loop margins"):
        ev = dict(evaluate(P, info, K, f_hz, targets(spec)),
                  **design_figures(record, spec["effort_weight"]))
    figures: dict[str, Any] = {
        "pes_sigma_nm": ev["pes_sigma_nm"], "pes_3sigma_nm": ev["pes_3sigma_nm"],
        "pes_sigma_stochastic_nm": s1 * 1e9, "pes_budget_nm": ev["pes_budget_nm"],
        "disturbance_model": spec["disturbance_model"], "gamma": float(gamma),
        "controller_states": int(K.nstates), "plant_states": int(P.nstates),
        "closed_loop_stable": stable,
        "margin_targets": dict(ev["targets"], met=ev["targets_met"],
                               violations=ev["target_violations"]),
    }
    if record is not None:
        figures["margin_design"] = _record_summary(record, spec["effort_weight"])
    if drive:
        from synthesis.hdd.drive import SOURCES, fan_sigma

        figures["disturbance_sources"] = dict(SOURCES)
        figures["fan_open_loop_sigma_nm"] = fan_sigma() * 1e9
        if modal.disturbance_gain is None:
            figures["notes"] = ["the modal data have no FE disturbance pattern: no windage "
                                "(the fan level cannot be applied)"]
    if "zu_vcm" in rms:
        figures["u_vcm_sigma_v"] = rms["zu_vcm"] / spec["effort_weight"]
    for k in ("margins", "margins_error"):
        if k in ev:
            figures[k] = ev[k]
    if spec["compare_gages"] and placement is not None:
        best = placement.best[0]
        poor = poor_gage(placement.dir, placement.summary["rank_by"])
        loops = {c: (P, info, K, ev) for c, gs in (("no_gage", []), ("best_gage", [best]))
                 if _gage_keys(gages) == _gage_keys(gs)}  # the main design is one of them
        with prog.ticker("the gage's worth: no gage, best and poor gage"):
            rows, summary = gage_comparison(spec, modal, method, f_hz, loops, best, poor,
                                            windage=windage)
        figures["gage_comparison"] = rows
        figures.update(summary)
        figures["pes_sigma_without_gages_nm"] = rows[0].get("pes_sigma_nm")
    elif gages:
        with prog.ticker("reference design without gage feedback"):
            P0, info0, _ = plant(spec, modal, [], runout=drive, windage=windage)
            K0 = design(method, P0, info0, spec, f_hz,
                        shifted_plants(spec, modal, [], windage))[0]
            figures["pes_sigma_without_gages_nm"] = pes_figures(P0, info0, K0)["pes_sigma_nm"]
    if spec["resonance_scales"]:
        with prog.ticker("the controller on plants with shifted resonances"):
            figures["perturbed_resonances"] = [
                _perturbed(spec, modal, gages, K, b, windage) for b in spec["resonance_scales"]]
    # frequency data for the figures (computed here so the figure stage needs no control)
    from synthesis.freqresp import Response

    w = 2 * np.pi * f_hz
    Gf = Response.of(G).at(w)  # (F, ny, nu)
    Kf = Response.of(K).at(w)  # (F, nu, ny)
    ny = Gf.shape[1]
    I = np.eye(ny)[None]
    So = np.linalg.inv(I - Gf @ Kf)  # output sensitivity of u = K y
    iy = info.outputs["measurement"].index("pes_meas") if "pes_meas" in info.outputs["measurement"] else 0
    iu = 0  # u_vcm
    S_pes = So[:, iy, iy]
    L_in = -(Kf @ Gf)  # loop at the plant input (negative-feedback form)
    ipes = list(CL.output_labels).index("pes")
    Tf = Response(Tw.A, Tw.B, np.asarray(Tw.C)[ipes:ipes + 1], np.asarray(Tw.D)[ipes:ipes + 1],
                  dt).at(w)  # (F, 1, nw): w -> pes
    scale = 2 * dt if dt else 2.0  # one-sided PSD of unit-intensity / unit-variance inputs
    psd = scale * np.sum(np.abs(Tf[:, 0, :]) ** 2, axis=1)  # m^2/Hz
    figures["max_sensitivity_db"] = float(20 * np.log10(np.max(np.abs(S_pes))))
    # the stochastic PES σ again, from the integrated spectrum (check of the covariance)
    figures["pes_sigma_psd_nm"] = float(np.sqrt(np.trapezoid(psd, f_hz)) * 1e9)
    arrays = {**ss_arrays("K", K), **ss_arrays("G", G), **ss_arrays("CL", CL),
              "f_hz": f_hz, "G_pes": Gf[:, iy, iu], "K_pes": Kf[:, iu, iy],
              "L_in": L_in[:, iu, iu], "S_pes": S_pes, "T_pes": 1.0 - S_pes, "pes_psd": psd}
    plant_info = {
        "inputs": list(P.input_labels), "outputs": list(P.output_labels),
        "measurements": list(info.outputs["measurement"]), "controls": list(info.inputs["control"]),
        "gages": [g.label for g in g_objs], "n_modes": int(modal.n_modes),
        "gage_noise": spec.get("gage_noise"), "vcm_disturbance": spec.get("vcm_disturbance"),
        "disturbance_model": spec["disturbance_model"],
        "units": dict(info.units),
    }
    info_out = {"method": method, "dt": dt, "figures": figures, "plant": plant_info,
                "controller_inputs": list(K.input_labels), "controller_outputs": list(K.output_labels)}
    return SynthesisValue(arrays, json.loads(json_text(info_out)))


def _targets_text(t: Mapping[str, Any]) -> str:
    """``margin targets (PM ≥ 30°, GM ≥ 6 dB, |S| ≤ 8 dB, disk α ≥ 0.5)``."""
    return (f"margin targets (PM ≥ {t['phase_margin_deg']:g}°, GM ≥ {t['gain_margin_db']:g} dB, "
            f"|S| ≤ {t['max_sensitivity_db']:g} dB, disk α ≥ {t['disk_alpha']:g})")


def _record_summary(record: dict, effort_weight: float) -> dict[str, Any]:
    """The margin-constrained design's search (:func:`synthesis.margin_h2.margin_h2`) for
    ``synthesis.json``: recipe, the effort weight chosen (m/V), the unconstrained H2
    optimum's PES 3σ (nm), and every design tried (effort weight, 3σ, sweep margins)."""
    return {
        "recipe": record["recipe"], "met_by_sweep": record["met"],
        "effort_weight": effort_weight * record["effort_scale"],
        "optimum_pes_3sigma_nm": record["optimum_score"],
        "shape_hz": record["shape_hz"],
        "ltr_noise_v": LTR_NOISE_V if record["recipe"] == "ltr" else None,
        "gage_shape_gain": record["shape_gain"],
        "chosen_gage_shape_gain": record.get("chosen_shape_gain"),
        "steps": [{"effort_weight": effort_weight * st["effort_scale"], "ltr": st["ltr"],
                   "gage_shape_gain": st.get("shape_gain"),
                   "pes_3sigma_nm": st["score"] if math.isfinite(st["score"]) else None,
                   "stable": st["stable"], **{k: st["figures"].get(k) for k in (
                       "phase_margin_deg", "gain_margin_db", "max_sensitivity_db",
                       "disk_alpha", "crossover_hz")}, "violations": st["violations"]}
                  for st in record["steps"]],
    }


def _gage_keys(gages) -> list[tuple[int, str, float]]:
    return [(int(g["element"]), g["surface"], float(g["theta_deg"])) for g in gages]


def _closed_loop_stable(CL) -> tuple[bool, float]:
    """Whether ``CL`` is stable, and its spectral radius (discrete) or largest real part of
    the poles (continuous)."""
    eig = np.linalg.eigvals(np.asarray(CL.A)) if CL.nstates else np.zeros(0)
    if CL.dt:
        rho = float(np.max(np.abs(eig))) if eig.size else 0.0
        return bool(rho < 1), rho
    rho = float(np.max(eig.real)) if eig.size else -np.inf
    return bool(rho < 0), rho


def _perturbed(spec: dict, modal, gages, K, scale: float, windage: float | None = None
               ) -> dict[str, Any]:
    """The nominal controller ``K`` on the plant whose resonances are all at ``scale`` times
    their frequency (:func:`.synthesis_loop.plant`): stability and the PES σ, nm (None when unstable) —
    Chen et al.'s robustness check of sec. 6.3 (Fig. 6.4), as figures of merit."""
    from synthesis.h2 import closed_loop

    from .synthesis_loop import pes_figures, plant

    P, info, _ = plant(spec, modal, gages, resonance_scale=scale, windage=windage,
                       runout=spec["disturbance_model"] == "drive")
    CL = closed_loop(info.synthesis_plant(P), K, info.nmeas, info.ncon)
    stable, rho = _closed_loop_stable(CL)
    sigma = pes_figures(P, info, K)["pes_sigma_nm"] if stable else None
    return {"scale": float(scale), "stable": stable, "pes_sigma_nm": sigma,
            "pes_3sigma_nm": None if sigma is None else 3 * sigma,
            "spectral_radius" if CL.dt else "max_pole_real": rho}


def _compute_periodic(sy: dict, modal, gages, prog) -> "SynthesisValue":
    """Conway & Horowitz multi-rate guaranteed-cost design of the suspension
    (:func:`synthesis.periodic.track_following.track_following_from_modal`)."""
    from synthesis.periodic.track_following import CONTINUATION, track_following_from_modal

    from .synthesis_loop import _vcm

    N = int(round(sy["fast_rate_hz"] / sy["sample_rate_hz"]))
    gage = (int(gages[0]["element"]), gages[0]["surface"], float(gages[0]["theta_deg"])) \
        if gages else None
    with prog.ticker(f"periodic guaranteed-cost synthesis (N = {N}, up to "
                     f"{sy['max_iterations']} iterations)"):
        d = track_following_from_modal(modal, gage, rate_hz=sy["fast_rate_hz"], pes_divisor=N,
               n_modes=sy["uncertain_modes"], freq_uncertainty=sy["freq_uncertainty"],
               microactuator=sy["microactuator"] != "none", max_iter=sy["max_iterations"],
               n_samples=sy["monte_carlo_samples"], continuation=CONTINUATION,
               vcm=_vcm(sy))
    K = d.K
    arrays = {"K_A": np.stack(K.A), "K_B": np.stack(K.B), "K_C": np.stack(K.C),
              "K_D": np.stack(K.D)}
    pes = next((k for k in d.guaranteed if k.startswith("pes")), None)
    unit = d.units.get(pes, "nm") if pes else "nm"
    to_nm = {"nm": 1.0, "m": 1e9}.get(unit, 1.0)
    figures = {
        "pes_sigma_nm": d.nominal[pes] * to_nm if pes else None,
        "pes_3sigma_nm": 3 * d.nominal[pes] * to_nm if pes else None,
        "pes_guaranteed_nm": d.guaranteed[pes] * to_nm if pes else None,
        "pes_worst_case_nm": d.worst_case[pes] * to_nm if pes else None,
        "gamma": float(d.guaranteed[pes]) if pes else None,
        "controller_states": int(K.nstates), "period": int(K.N),
        "closed_loop_stable": bool(d.all_stable),
        "guaranteed": d.guaranteed, "nominal": d.nominal, "worst_case": d.worst_case,
        "units": d.units, "uncertain_modes": d.uncertain_modes,
        "monte_carlo_samples": sy["monte_carlo_samples"],
        # the range continuation: guaranteed RMS (per output, the units of
        # "guaranteed") and total of every step, at its fraction of freq_uncertainty
        "continuation": [
            {"fraction": st["fraction"],
             "freq_uncertainty": st["fraction"] * sy["freq_uncertainty"],
             "certified": st["certified"], "initial": st.get("initial"),
             "guaranteed": dict(zip(d.guaranteed, st["rms"])) if st.get("rms") else None,
             "total": st.get("total"), "error": st.get("error")}
            for st in (d.continuation or [])],
        "certified_fraction": d.certified_fraction,
    }
    info_out = {"method": "periodic", "dt": float(K.dt) if K.dt is not True else 1.0 / sy["fast_rate_hz"],
                "periodic": True, "figures": figures,
                # wall-clock times are dropped: the results must be identical across reruns
                "history": [{k: v for k, v in h.items() if k != "time_s"} for h in d.history],
                "plant": {"inputs": [], "outputs": [], "measurements": list(d.measurement_names),
                          "controls": list(d.control_names),
                          "gages": [f"gage_{g[0]}_{g[1]}_{g[2]:g}" for g in [gage] if g],
                          "n_modes": int(modal.n_modes),
                          "vcm_disturbance": sy["vcm_disturbance"], "units": d.units},
                "controller_inputs": list(d.measurement_names),
                "controller_outputs": list(d.control_names)}
    return SynthesisValue(arrays, json.loads(json_text(info_out)))


def _load(d: Path) -> SynthesisValue:
    with np.load(d / "synthesis.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return SynthesisValue(arrays, json.loads((d / "synthesis.json").read_text()), d)


def _publish(value: SynthesisValue, upstream: Mapping[str, Any], rf, options: Mapping[str, Any]) -> None:
    value.write_results(rf)


def _section(value: SynthesisValue) -> dict[str, Any]:
    """The controller section of the report."""
    f = value.figures
    d: dict[str, Any] = {"method": value.method, "dt": value.info["dt"],
                         "periodic": bool(value.info.get("periodic")),
                         "spec": value.info["inputs"], "plant": value.info["plant"]}
    if d["periodic"]:
        d.update(period=f["period"], uncertain_modes=f["uncertain_modes"],
                 monte_carlo_samples=f["monte_carlo_samples"],
                 outputs=[[k, f["units"].get(k, ""), f["guaranteed"][k], f["nominal"].get(k),
                           f["worst_case"].get(k)] for k in f["guaranteed"]],
                 rows=[["controller states", f["controller_states"]], ["period N", f["period"]],
                       ["every sampled plant stable", f["closed_loop_stable"]]])
        pes = next((k for k in f["guaranteed"] if k.startswith("pes")), None)
        steps = [st for st in f.get("continuation") or [] if st["certified"] and st["guaranteed"]]
        if pes and steps:
            d["rows"].append([f"guaranteed {pes} ({f['units'].get(pes, '')}) along the range "
                              "continuation", "; ".join(
                                  f"±{100 * st['freq_uncertainty']:.3g} %: {st['guaranteed'][pes]:.4g}"
                                  for st in steps)])
        return {"controller": d}
    rows = [
        ["PES σ (nm)", f["pes_sigma_nm"]],
        ["PES 3σ (nm)", f["pes_3sigma_nm"]],
        ["PES σ of the stochastic sources: covariance / integrated spectrum (nm)",
         f"{f.get('pes_sigma_stochastic_nm', f['pes_sigma_nm']):.4g} / "
         f"{f.get('pes_sigma_psd_nm', float('nan')):.4g}"],
        ["VCM control effort σ (V)", f.get("u_vcm_sigma_v")],
        ["γ (closed-loop norm of the method)", f["gamma"]],
        ["controller states", f["controller_states"]],
        ["plant states", f["plant_states"]],
        ["closed loop stable", f["closed_loop_stable"]],
        ["max |S| (dB)", f.get("max_sensitivity_db")],
    ]
    mt = f.get("margin_targets")
    if mt:
        rows.append([_targets_text(mt), "met" if mt["met"] else
                     "NOT met: " + "; ".join(mt["violations"])])
    md = f.get("margin_design")
    if md:
        rows.append(["design", ("the H2 optimum (it meets the margin targets)" if not mt or mt["met"] else
                                "the H2 optimum (it met the targets on the search's grid, not in the check above)")
                     if md["recipe"] == "optimum" else
                     f"loop-transfer recovery at the VCM input, effort weight "
                     f"{md['effort_weight']:.3g} m/V ({len(md['steps'])} designs searched)"])
        rows.append(["PES 3σ of the unconstrained H2 optimum (nm)", md["optimum_pes_3sigma_nm"]])
    for m in f.get("margins", []):
        rows.append([f"loop {m['loop']}: gain / phase margin",
                     f"{_num(m['gain_margin_db'])} dB / {_num(m['phase_margin_deg'])}°"])
        rows.append([f"loop {m['loop']}: disk margin",
                     f"{_num(m['disk_gain_margin_db'])} dB / {_num(m['disk_phase_margin_deg'])}°"])
        rows.append([f"loop {m['loop']}: gain crossover (Hz)", m["gain_crossover_hz"]])
    for r in f.get("perturbed_resonances", []):
        rows.append([f"PES σ with every resonance at {100 * r['scale']:g} % of its frequency (nm)",
                     r["pes_sigma_nm"] if r["stable"] else "unstable"])
    if f.get("pes_sigma_without_gages_nm") is not None:
        rows.append(["PES σ with the same method but no gage feedback (nm)",
                     f["pes_sigma_without_gages_nm"]])
    d["rows"] = rows
    d["sources"] = f.get("disturbance_sources")
    d["budget"] = [[k, v] for k, v in (f.get("pes_budget_nm") or {}).items()]
    comp = f.get("gage_comparison") or []
    names = {"no_gage": "no gage", "best_gage": "best gage", "poor_gage": "poor gage"}
    d["comparison"] = [[names[r["case"]], ", ".join(r["gages"]) or "—", r["pes_3sigma_nm"],
                        r.get("bandwidth_hz"), _num(r.get("gain_margin_db")),
                        _num(r.get("phase_margin_deg")), _num(r.get("disk_margin_db")),
                        r["max_sensitivity_db"],
                        "met" if r.get("targets_met") else
                        "not met: " + "; ".join(r.get("target_violations") or ["unknown"]),
                        r.get("optimum_pes_3sigma_nm", "")] if "error" not in r else
                       [names[r["case"]], ", ".join(r["gages"]) or "—",
                        f"not designed: {r['error']}", "", "", "", "", "", "", ""] for r in comp]
    d["targets_text"] = _targets_text(mt) if mt else "margin targets"
    poor = next((r["map"] for r in comp if r["case"] == "poor_gage"), None)
    d["poor_why"] = "" if poor is None else (
        f"element {poor['element']} ({poor['region']}), rank {poor['rank']} of {poor['of']}: "
        + ("the worst-ranked element of the map that still observes every mode "
           f"(obs_min_eig ≥ {OBSERVABLE_FLOOR:g} × the map's largest); the worst of all see no "
           "strain and give the no-gage loop by construction"
           if poor.get("rule", "observable") == "observable" else
           "the worst-ranked element of the map (its criteria give no observability measure)"))
    return {"controller": d}


STAGE = Stage(
    name="synthesis", needs=("modes",), uses=("placement",), reads=READS, inputs=_inputs,
    compute=_compute, save=SynthesisValue.save, load=_load,
    code=("fem", "synthesis", "flexgage.figures", "flexgage.stages.synthesis_value",
          "flexgage.stages.synthesis_loop"),
    section=_section, enabled=_enabled,
    publish=_publish, module=__name__, imports=("synthesis",),
)
