"""The periodic (T/2) multi-rate design of the IEEJ example (:mod:`synthesis.hdd.ieej_periodic`):
design or load it, evaluate it on the nine cases, and its part of ``results.json`` and the
report page. Used by :mod:`.ieej`."""

from __future__ import annotations

import json
import math
import time
from importlib import resources
from pathlib import Path

import control as ct
import numpy as np

from synthesis.hdd.ieej_data import CASES

from . import value

STORED = "data/ieej_periodic_controller.json"
#: States of the design's basis: the lifted provided controller (48 states) reduced by
#: balanced truncation (:func:`synthesis.hdd.ieej_periodic.reduce_controller`) to this many
#: stable states, plus its integrator.
ORDER = 10
#: The settings of :func:`synthesis.hdd.ieej_periodic.periodic_design` for the stored
#: controller: working set LT/RT/HT at PZT +5 %, design bounds 7.2 dB / 0.57 (the checks' are
#: 8 dB / 0.5), the LTI design's grid (100 / 8 Hz steps, refined at the off-grid peaks).
DESIGN = {"order": ORDER, "cases": (3, 4, 5), "s_max_db": 7.2, "disk_alpha": 0.57, "step_hz": 100.0,
          "fan_step_hz": 8.0}

def stored_controller() -> ct.StateSpace:
    """The stored lifted periodic controller (1 input, 4 outputs at T)."""
    d = json.loads(resources.files("flexgage").joinpath(STORED).read_text("utf-8"))
    return ct.ss(np.array(d["A"]), np.array(d["B"]), np.array(d["C"]), np.array(d["D"]), d["dt"],
                 inputs=["pes"], outputs=["u_vcm_0", "u_vcm_1", "u_pzt_0", "u_pzt_1"])


def controller_json(K: ct.StateSpace, res, log, cpu_s: float) -> dict:
    """The stored form of a periodic design (lifted at T; :func:`periodic_form` for T/2)."""
    return {"dt": float(K.dt), "A": np.asarray(K.A).tolist(), "B": np.asarray(K.B).tolist(),
            "C": np.asarray(K.C).tolist(), "D": np.asarray(K.D).tolist(),
            "convention": "lifted periodic controller at T/2: input the PES e = r - y sampled at T, "
                          "outputs [u_vcm at T/2 instants 0, 1, u_pzt at instants 0, 1] (no filters)",
            "history_worst_variance_m2": [float(h) for h in res.history],
            "steps": log, "design_cpu_s": cpu_s, "design": DESIGN}


def evaluate_periodic(out_dir: Path, design: bool, steps: int = 3):
    """``(KL, lifted cases, rows, note)``: the periodic design (now, or the stored one) and its
    per-case evaluation: 3σ, |S| and disk margin (the worse of hinfnorm's state-space figure
    and a refined frequency sweep, :func:`synthesis.hdd.ieej_periodic.peak_sweep`, both in the
    row), lifted-loop and monodromy radii."""
    from synthesis.hdd.ieej_design import evaluate, lifted_case
    from synthesis.hdd.ieej_periodic import monodromy_radius, peak_sweep, periodic_design

    if design:
        t0 = time.process_time()
        res, lcs, log = periodic_design(iterations=steps, **DESIGN)
        cpu = time.process_time() - t0
        KL = res.K
        (Path(out_dir) / "ieej_periodic_controller.json").write_text(json.dumps(controller_json(KL, res, log, cpu)))
        note = f"designed now ({cpu:.0f} s CPU): {len(log)} convex steps, the last over the cases {log[-1]['cases']}"
    else:
        KL = stored_controller()
        lcs = [lifted_case(c, lifted_outputs=True) for c in range(9)]
        d = json.loads(resources.files("flexgage").joinpath(STORED).read_text("utf-8"))
        note = (f"the stored periodic controller ({STORED}: {len(d['steps'])} convex steps, "
                f"{d['design_cpu_s']:.0f} s CPU), re-evaluated")
    rows = evaluate(KL, lifted=lcs, lifted_outputs=True)
    for r, pk in zip(rows, peak_sweep([lc.G0 for lc in lcs], KL)):
        r["monodromy_radius"] = monodromy_radius(r["case"], KL) if r["stable"] else math.inf
        r.update(s_peak_db_hinfnorm=r["s_peak_db"], disk_alpha_hinfnorm=r["disk_alpha"],
                 s_peak_db_sweep=20 * math.log10(pk["s_peak"]), disk_alpha_sweep=pk["disk_alpha"],
                 s_peak_hz=pk["s_hz"], disk_hz=pk["d_hz"])
        r["s_peak_db"] = max(r["s_peak_db"], r["s_peak_db_sweep"])
        r["disk_alpha"] = min(r["disk_alpha"], r["disk_alpha_sweep"])
    return KL, lcs, rows, note


def worst(rows) -> dict:
    w = {k: max(r[k] for r in rows) for k in ("three_sigma_pct", "s_peak_db", "monodromy_radius")}
    w["disk_alpha"] = min(r["disk_alpha"] for r in rows)
    w["stable_all_cases"] = all(r["stable"] and r["monodromy_radius"] < 1.0 for r in rows)
    return w


def values_and_section(rows, lti_rows, KL, note, targets) -> tuple[list, dict, dict]:
    """Labelled values, the ``results.json`` entries and the report section."""
    vals = [value(f"flexgage periodic design 3σ, {r['name']} (%)", r["three_sigma_pct"],
                  note=f"T/2 periodic controller (lifted, {KL.nstates} states); "
                       f"{r.get('three_sigma_method', '')} on the fast grid; {note}") for r in rows]
    w = worst(rows)
    met = {"three_sigma_pct": w["three_sigma_pct"] <= targets["three_sigma_pct"],
           "s_peak_db": w["s_peak_db"] <= targets["s_peak_db"],
           "disk_alpha": w["disk_alpha"] >= targets["disk_alpha"],
           "stable_all_cases": w["stable_all_cases"]}
    extra = {"periodic": rows, "worst_periodic": w, "targets_met_periodic": met,
             "periodic_controller_states": int(KL.nstates), "periodic_design": note}
    table = [[r["name"], f"{lt['three_sigma_pct']:.2f}", f"{r['three_sigma_pct']:.2f}", f"{r['s_peak_db']:.2f}",
              f"{r['disk_alpha']:.3f}", f"{r['spectral_radius']:.6f}", f"{r['monodromy_radius']:.6f}",
              str(r["stable"])] for r, lt in zip(rows, lti_rows)]
    lw = max(r["three_sigma_pct"] for r in lti_rows)
    table.append(["worst case", f"{lw:.2f}", f"{w['three_sigma_pct']:.2f}", f"{w['s_peak_db']:.2f}",
                  f"{w['disk_alpha']:.3f}", "", f"{w['monodromy_radius']:.6f}", str(w["stable_all_cases"])])
    section = {
        "heading": "Periodic multi-rate design (controller at T/2), robust on all nine cases",
        "paragraphs": [
            "The controller samples the PES at T and sets both control values of the period "
            "(T/2 instants 0 and 1) of the VCM and the PZT freely — it replaces the benchmark's "
            "controller and its fixed multi-rate filters (synthesis.hdd.ieej_periodic). Lifted to T "
            "it is one LTI system with 1 input and 4 outputs; the design is the same multi-model "
            "design as above over the nine cases as δ = 0 vertices (working set "
            + "; ".join(CASES[c][0] for c in DESIGN["cases"]) + ", violators join), started from "
            "the provided controller and filters lifted "
            f"exactly (48 states) and reduced by balanced truncation of its stable part to {ORDER} "
            f"states plus the integrator (the design's basis: {5 * (ORDER + 1) + 4} parameters); "
            + note + ".",
            "Stability is checked twice per case: the spectral radius of the lifted closed loop at "
            "T and that of the monodromy matrix of the 20-periodic loop on the fast grid T/20 "
            "(they agree); |S| and the disk margin are those of the loop broken at the PES sampler "
            "(the worse of hinfnorm of the state space and a refined frequency sweep). Targets "
            "(issue 14) on every case: "
            + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in met.items()) + "."],
        "table": {"header": ["case", "LTI design 3σ %", "periodic 3σ %", "|S| dB", "disk α",
                             "ρ lifted loop", "ρ monodromy", "stable"], "rows": table}}
    return vals, extra, section
