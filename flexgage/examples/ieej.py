"""The IEEJ HDD servo benchmark ("Magnetic-head positioning control system in HDDs", T. Atsumi,
IEEJ technical committee; MATLAB File Exchange 111515): the benchmark's own controller
evaluated by its own protocol, and flexgage's robust multi-rate design for all nine cases.

- Plants, disturbances and the provided controller: :mod:`synthesis.hdd.ieej` rebuilt from
  the benchmark's published parameters (``Plant.m``, ``Function_simulation.m``,
  ``Data_RRO.txt``; controller and multi-rate filters at 4 significant digits from the Python
  port, see :mod:`synthesis.hdd.ieej_data`).
- Published: the provided controller's 3σ of the head position is 12.8-14.6 % of the track
  pitch over the nine cases (low end RT with PZT +5 %, high end HT with PZT −5 %).
- flexgage's design: :func:`synthesis.hdd.ieej_design.robust_design` — one controller at the
  PES rate (the order of the provided one, 14 states), with the benchmark's multi-rate filters,
  by the multi-model design of :func:`synthesis.multimodel.multimodel_syn` over LT and HT
  with PZT +5 %, minimizing the worst case's 3σ on the fast grid under ``|S| ≤ 7.4 dB`` and
  disk margin ``≥ 0.55``; then all nine cases are checked and any that misses the issue's
  bounds (8 dB, 0.5) joins the design (none did). Targets of flexgage issue 14: 3σ ≤ 7.5 %,
  ``|S|`` ≤ 8 dB, disk margin ≥ 0.5 on all nine cases. Every figure of the result is recomputed independently of
  the design grid: ``|S|`` and the disk margin by hinfnorm of the lifted loop's state space,
  the 3σ by the exact periodic-Lyapunov expectation where it is well conditioned, otherwise by
  quadrature on a 10× finer grid (see :func:`synthesis.hdd.ieej_design.evaluate`).
- The periodic multi-rate design (:mod:`synthesis.hdd.ieej_periodic`, helper
  :mod:`._ieej_periodic`): a controller at ``T/2`` that sets both control values of the
  period freely (no fixed filters), by the same multi-model design over the nine cases on its
  lifted form, from the lifted provided controller reduced to 11 states; stable on all nine
  cases (lifted-loop eigenvalues and fast-grid monodromy), |S| and disk margin the worse of
  hinfnorm and a refined frequency sweep.

``QUICK`` re-evaluates the stored controllers (``flexgage/data/ieej_controller.json`` and
``ieej_periodic_controller.json``, the results of the full run) instead of designing them.
"""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import control as ct
import numpy as np

from . import value, write_report, write_results

NAME = "ieej"
SEED = "ieej"
TITLE = "IEEJ HDD benchmark: the provided controller (published 3σ) and a robust multi-rate design for all 9 cases"
QUICK = {"design": False}

TARGETS = {"three_sigma_pct": 7.5, "s_peak_db": 8.0, "disk_alpha": 0.5}
_STORED = "data/ieej_controller.json"


def _stored_controller() -> ct.StateSpace:
    d = json.loads(resources.files("flexgage").joinpath(_STORED).read_text("utf-8"))
    return ct.ss(np.array(d["A"]), np.array(d["B"]), np.array(d["C"]), np.array(d["D"]), d["dt"],
                 inputs=["pes"], outputs=["u_vcm", "u_pzt"])


def controller_json(K: ct.StateSpace, history, info) -> dict:
    """The stored form of a design (``u = K e``, ``e = r − y`` the PES, outputs ``[u_vcm,
    u_pzt]`` into the benchmark's multi-rate filters)."""
    return {"dt": float(K.dt), "A": np.asarray(K.A).tolist(), "B": np.asarray(K.B).tolist(),
            "C": np.asarray(K.C).tolist(), "D": np.asarray(K.D).tolist(),
            "convention": "u = K e, e = r - y (PES); outputs [u_vcm, u_pzt] at T into the "
                          "benchmark's multi-rate filters",
            "history_worst_variance_m2": [float(h) for h in history],
            "iterations": int(info["iterations"])}


def _figures(out_dir: Path, lcs, K0, K1, periodic=None) -> list[dict]:
    """Bode, |S| and PSD per case; ``periodic = (lifted cases, KL)`` adds the periodic
    design (green)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from synthesis.hdd import ieej_data as data
    from synthesis.hdd.ieej_design import loop_curves

    f = np.logspace(1, math.log10(0.5 / data.TS), 700)
    curves = [(loop_curves(lc, K0, f), loop_curves(lc, K1, f)) for lc in lcs]
    pcurves = [loop_curves(lc, periodic[1], f) for lc in periodic[0]] if periodic else [None] * len(lcs)
    figs = []
    specs = [("ieej_bode.png", "Open loop |L| (dB) and phase of every case at the PES sampler "
              "(lifted multi-rate loop): benchmark controller (grey), flexgage (blue), periodic "
             "T/2 design (green)", "bode"),
             ("ieej_sensitivity.png", "Sensitivity |S| (dB) per case; the dashed line is the 8 dB "
              "target", "S"),
             ("ieej_pes_spectrum.png", "One-sided PSD of the head position (nm²/Hz, mean over the "
              "fast grid, RV + fan; RRO lines excluded) per case", "psd")]
    for fname, caption, kind in specs:
        fig, axes = plt.subplots(3, 3, figsize=(12, 9), sharex=True)
        for c, ax in enumerate(axes.ravel()):
            b, m = curves[c]
            pc = pcurves[c]
            if kind == "bode":
                ax.semilogx(f, 20 * np.log10(np.abs(b["L"])), color="0.6", lw=1)
                ax.semilogx(f, 20 * np.log10(np.abs(m["L"])), color="C0", lw=1)
                if pc is not None:
                    ax.semilogx(f, 20 * np.log10(np.abs(pc["L"])), color="C2", lw=0.8)
                ax.axhline(0.0, color="k", lw=0.5)
                ax2 = ax.twinx()
                ax2.semilogx(f, np.degrees(np.angle(m["L"])), color="C1", lw=0.5)
                ax2.set_ylim(-180, 180)
            elif kind == "S":
                ax.semilogx(f, 20 * np.log10(np.abs(b["S"])), color="0.6", lw=1)
                ax.semilogx(f, 20 * np.log10(np.abs(m["S"])), color="C0", lw=1)
                if pc is not None:
                    ax.semilogx(f, 20 * np.log10(np.abs(pc["S"])), color="C2", lw=0.8)
                ax.axhline(TARGETS["s_peak_db"], color="r", ls="--", lw=0.7)
                ax.set_ylim(-60, 15)
            else:
                ax.loglog(f, b["psd"] * 1e18, color="0.6", lw=1)
                ax.loglog(f, m["psd"] * 1e18, color="C0", lw=1)
                if pc is not None:
                    ax.loglog(f, pc["psd"] * 1e18, color="C2", lw=0.8)
            ax.set_title(data.CASES[c][0], fontsize=9)
        for ax in axes[-1]:
            ax.set_xlabel("Hz")
        fig.tight_layout()
        fig.savefig(out_dir / fname, dpi=80)
        plt.close(fig)
        figs.append({"file": fname, "caption": caption})
    return figs


def run(out_dir: Path, design: bool = True, max_iter: int = 8) -> dict:
    """Evaluate the benchmark controller, design (or load) flexgage's controller, evaluate it
    on all nine cases, write ``results.json`` and ``report.html``."""
    from synthesis.hdd import ieej
    from synthesis.hdd import ieej_data as data
    from synthesis.hdd.ieej_design import evaluate, lifted_case, robust_design

    from ._ieej_periodic import evaluate_periodic, values_and_section

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    values = []
    K0, _ = ieej.benchmark_controller()
    proto_lo = ieej.protocol_3sigma(ieej.benchmark_loop(4))["3sigma_pct"]
    proto_hi = ieej.protocol_3sigma(ieej.benchmark_loop(8))["3sigma_pct"]
    src = "benchmark documentation: 3σ of the provided controller over the 9 cases"
    note = "the benchmark's protocol (Function_simulation: same uniform random sequences, 1.1 s, " \
           "120 revolutions after 0.1 s, MATLAB std), on the plants rebuilt from Plant.m"
    values.append(value(f"provided controller 3σ, {data.CASES[4][0]} (% track pitch)", proto_lo, "12.8",
                        src + " (lowest)", note, tol=0.01, tol_reason="the issue's 1 % requirement"))
    values.append(value(f"provided controller 3σ, {data.CASES[8][0]} (% track pitch)", proto_hi, "14.6",
                        src + " (highest)", note, tol=0.01, tol_reason="the issue's 1 % requirement"))
    lcs = [lifted_case(c) for c in range(9)]
    bench = evaluate(K0, lifted=lcs)
    if design:
        res, _, log = robust_design(max_iter=max_iter)
        K1 = res.K
        stored = controller_json(K1, res.history, res.info)
        stored["rounds"] = log
        (out_dir / "ieej_controller.json").write_text(json.dumps(stored))
        design_note = (f"designed now: {len(log)} round(s) over the cases "
                       f"{log[-1]['cases']}, {sum(r['iterations'] for r in log)} iterations")
    else:
        K1 = _stored_controller()
        design_note = f"the stored controller ({_STORED}), re-evaluated"
    ours = evaluate(K1, lifted=lcs)
    KL, plcs, prows, pnote = evaluate_periodic(out_dir, design)
    for b, m in zip(bench, ours):
        values.append(value(f"provided controller expected 3σ, {b['name']} (%)", b["three_sigma_pct"],
                            note="exact expectation on the fast grid (periodic Lyapunov + RRO "
                                 "periodic steady state): no finite-record scatter"))
        values.append(value(f"flexgage design 3σ, {m['name']} (%)", m["three_sigma_pct"],
                            note=f"{m.get('three_sigma_method', '')} on the fast grid (periodic "
                                 f"Lyapunov {m.get('three_sigma_lyapunov_pct', math.nan):.4g} %, "
                                 f"quadrature {m.get('three_sigma_quadrature_pct', math.nan):.4g} %); "
                                 + design_note))
    worst = {k: max(r[k] for r in ours) for k in ("three_sigma_pct", "s_peak_db")}
    worst["disk_alpha"] = min(r["disk_alpha"] for r in ours)
    wb = {k: max(r[k] for r in bench) for k in ("three_sigma_pct", "s_peak_db")}
    wb["disk_alpha"] = min(r["disk_alpha"] for r in bench)
    met = {"three_sigma_pct": worst["three_sigma_pct"] <= TARGETS["three_sigma_pct"],
           "s_peak_db": worst["s_peak_db"] <= TARGETS["s_peak_db"],
           "disk_alpha": worst["disk_alpha"] >= TARGETS["disk_alpha"],
           "stable_all_cases": all(r["stable"] for r in ours)}
    extra = {"benchmark": bench, "flexgage": ours, "worst_flexgage": worst, "worst_benchmark": wb,
             "targets": TARGETS, "targets_met": met, "controller_states": int(K1.nstates),
             "design": design_note}
    pvals, pextra, psection = values_and_section(prows, ours, KL, pnote, TARGETS)
    values += pvals
    extra.update(pextra)
    res_d = write_results(out_dir, NAME, TITLE, values, extra)
    rows = [[b["name"], f"{b['three_sigma_pct']:.2f}", f"{b['s_peak_db']:.2f}", f"{b['disk_alpha']:.3f}",
             f"{m['three_sigma_pct']:.2f}", f"{m['s_peak_db']:.2f}", f"{m['disk_alpha']:.3f}", str(m["stable"])]
            for b, m in zip(bench, ours)]
    rows.append(["worst case", f"{wb['three_sigma_pct']:.2f}", f"{wb['s_peak_db']:.2f}", f"{wb['disk_alpha']:.3f}",
                 f"{worst['three_sigma_pct']:.2f}", f"{worst['s_peak_db']:.2f}", f"{worst['disk_alpha']:.3f}",
                 str(met["stable_all_cases"])])
    sections = [
        {"heading": "Nine cases: the provided controller and flexgage's design",
         "paragraphs": [
             "3σ of the head position in % of the track pitch (mean over the fast grid: the exact "
             "periodic-Lyapunov expectation where it agrees with a quadrature of the lifted "
             "loop's spectrum within 1 %, else the quadrature; the method is in results.json), "
             "sensitivity peak "
             "and symmetric disk margin of the multi-rate loop broken at "
             "the PES sampler (lifted; hinfnorm of the state space, no grid). flexgage's "
             f"controller ({K1.nstates} states, the benchmark's multi-rate filters) is one design "
             "for all nine cases (synthesis.multimodel.multimodel_syn); " + design_note + ".",
             "Targets (issue 14): 3σ ≤ 7.5 %, |S| ≤ 8 dB and disk margin ≥ 0.5 on every case: "
             + ", ".join(f"{k} {'met' if v else 'NOT met'}" for k, v in met.items()) + "."],
         "table": {"header": ["case", "provided 3σ %", "|S| dB", "disk α", "flexgage 3σ %", "|S| dB",
                              "disk α", "stable"], "rows": rows},
         "figures": _figures(out_dir, lcs, K0, K1, periodic=(plcs, KL))},
        psection,
    ]
    write_report(out_dir, res_d, sections)
    return res_d
