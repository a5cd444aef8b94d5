"""Oldham, Kon & Horowitz (2003): optimal strain-gage placement, repeated on the bundled
suspension.

The paper's numbers belong to the HTI 3430 suspension, which flexgage does not have; so its
results are repeated on the bundled suspension (records of kind ``analogue``: the paper's
*claim* is compared, its number shown beside ours), in two regimes:

* **paper** — Table 1's v, K_sense and b, the paper's modal setup (six modes, one disturbance,
  hinge candidates, top and bottom, 0–179° in 1° steps) and w chosen so that the validity
  measure (28) at the exact optimum is the paper's 0.16 (Table 1's w is in mN² of the paper's
  VCM force; as printed it gives (28) = 3e-4 here and a gage that sees nothing, J/J_open ≈ 1 —
  reported as the ``table1_literal`` regime);
* **default** — the default design run (8 modes, b = 1, every shell region, 2°, w scaled to a
  5 nm open-loop off-track σ).

Tables 3–4 (gage resolution) depend only on the printed inputs and are reproduced as seed
values (:mod:`._oldham_tables`).  ``results.json`` has every record, the regime studies and
the printed tables; ``report.html`` the figures (Fig. 5–7 analogues), Table 2, the gramian
comparison, the requirement, Tables 3–4 and the paper's conclusions set against ours.
"""

from __future__ import annotations

from pathlib import Path

NAME = "oldham"
SEED = "oldham"
TITLE = "Oldham, Kon & Horowitz: strain-gage placement on the bundled suspension (Tables 1-4, Fig. 5-7)"

#: Table 2 as printed (HTI 3430): mode, frequency (Hz, modes 5-6 garbled), exact, approx, error.
TABLE2_PRINTED = [(1, "5275", "1.27", "1.38", "7.9%"), (2, "6457", "1.58", "1.78", "12.7%"),
                  (3, "9144", "1.12", "1.49", "33.3%"), (4, "10698", "0.0271", "0.0274", "1.1%"),
                  (5, "5275 (garbled)", "0.208", "0.215", "3.5%"),
                  (6, "5275 (garbled)", "0.0368", "0.0385", "4.6%")]
#: Materials the paper finds sufficient for its 56 nε/nm (sections 4.1, 5.1, 6).
PAPER_SUFFICIENT = sorted(["SCS", "p-poly", "n-poly", "a-Si:H", "PZT", "ZnO", "PVDF"])
#: (31) "m_ii ≫ m_ij" is taken to hold when |m_ij| < OFFDIAG √(m_ii m_jj) (the paper's own
#: m_7,9 is 2e-7 of √(m_77 m_99)).
OFFDIAG = 0.25


def _analogues(value, tag: str, st: dict, lit: dict | None) -> list[dict]:
    """The paper's claims tested in one regime (kind ``analogue``)."""
    from placement.optima import axial_difference_deg as _axial

    p = f"[{tag}] "
    b, t2, gr, f7, rq = st["best"], st["table2"], st["gramian"], st["fig7"], st["requirement"]
    out = [
        value(p + "best gage region", b["region"], "hinge", "§3.2, §6",
              f"element {b['element']}, {b['surface']}, θ = {b['theta_deg']:g}° ('upper inside "
              "of the hinge region' on the HTI 3430)", kind="analogue"),
        value(p + "exact and approximate maps pick the same element", st["same_element"], True,
              "§3.2 (element 1346 by both)",
              f"approximate optimum: element {st['approx_best']['element']} "
              f"{st['approx_best']['surface']} θ = {st['approx_best']['theta_deg']:g}°"
              + (" (mirror image of the exact one)" if st["mirror_pair"] else ""),
              kind="analogue"),
        value(p + "exact vs approximate optimal angle at the best element (deg)",
              _axial(f7["theta_opt_exact"], f7["theta_opt_approx"]), 1.0, "§3.2, Fig. 7 (11° vs 10°)",
              f"minima of the two J(θ) curves at element {b['element']}: {f7['theta_opt_exact']:g}° "
              f"and {f7['theta_opt_approx']:g}° (angles modulo 180°); the two maps' own optima "
              f"are {st['theta_difference_deg']:g}° apart", kind="analogue",
              atol=1.0, tol=0.0, tol_reason="the paper's angles differ by 1° on a 1° grid: "
              "agrees within 2°"),
        value(p + "largest Table 2 error of the approximate m_{2i-1,2i-1}",
              max(abs(e) for e in t2["error"]), 0.333, "Table 2 (up to 33 %)",
              "relative error of eq. 30 vs the Riccati solution at the exact optimum, per mode: "
              + ", ".join(f"{100 * e:+.0f} %" for e in t2["error"]), kind="analogue",
              bound="upper"),
        value(p + "off-diagonal m_{2i-1,2j-1} negligible (31)",
              bool(t2["largest_offdiag"]["correlation"] < OFFDIAG), True,
              "(31), §3.2 (m_7,9 = 1.7e-8)",
              f"largest |m_ij|/√(m_ii m_jj) = {t2['largest_offdiag']['correlation']:.2f} (modes "
              f"{t2['largest_offdiag']['modes'][0]} and {t2['largest_offdiag']['modes'][1]}; "
              f"negligible: < {OFFDIAG}); "
              f"the mode-spacing condition (125) is {st['validity_125']:.3g}", kind="analogue"),
        value(p + "sharp bad orientations in the cost vs angle", len(f7["bad_orientations_exact"]),
              2, "Fig. 7 (75° and 122°)",
              f"local maxima ≥ 2× the neighbouring minima: {f7['bad_orientations_exact']} (exact), "
              f"{f7['bad_orientations_approx']} (approximate); max/min of J(θ) = "
              f"{f7['max_over_min_exact']:.3g}", kind="analogue"),
        value(p + "gramian eigenvalues follow (33)", gr["max_rel_error_33"], 0.1, "(33)",
              "largest relative error of Σc²/(4ζω) against the exact gramian (26) eigenvalues "
              "at the best gage", kind="analogue", bound="upper"),
        value(p + "LQG cost of the gramian optimum (34) / LQG optimum", gr["obs_best_J_over_best"],
              None, "§2.1, (34)", f"max-min-eigenvalue optimum: element {gr['obs_best']['element']} "
              f"{gr['obs_best']['surface']} θ = {gr['obs_best']['theta_deg']:g}° — the paper argues "
              "the gramian ignores the modes' off-track importance", kind="derived"),
        value(p + "hardest mode to detect: type", rq["hardest_mode_type"], "torsion",
              "§3.2 (mode 5, a torsion mode)", f"mode {rq['hardest_mode']} "
              f"({st['frequencies_hz'][rq['hardest_mode'] - 1] / 1e3:.2f} kHz)", kind="analogue"),
        value(p + "strain per nm off-track of the hardest mode (nanostrain/nm)",
              rq["nanostrain_per_nm"], 56.0, "§3.2, §4 (56 nε/nm)", "at the best gage",
              kind="analogue", tol=2.0, tol_reason="another suspension: the claim is the order "
              "of magnitude (tens of nε per nm); agrees within a factor 3"),
        value(p + "materials that meet the requirement", sorted(
              k for k, m in st["materials"].items() if m["meets"]), PAPER_SUFFICIENT,
              "§4.1, §5.1, §6", "resolutions of Tables 3-4 (electronics noise fitted to the "
              "printed totals) against the hardest mode's strain per nm", kind="analogue"),
    ]
    if lit is not None:
        la = lit["approx_best"]
        out.append(value(p + "approximate optimum independent of the noise levels",
                         bool(la["element"] == st["approx_best"]["element"]
                              and la["surface"] == st["approx_best"]["surface"]
                              and abs(la["theta_deg"] - st["approx_best"]["theta_deg"]) <= 1),
                         True, "§2.2 (diagonal of M scales with √(wv))",
                         f"Table 1's literal w: element {la['element']} {la['surface']} "
                         f"θ = {la['theta_deg']:g}° (eq. 29 scales exactly; eq. 30 with damping "
                         "does not)", kind="analogue"))
    return out


def _why(paper: dict, sep: dict, default: dict) -> str:
    f = paper["frequencies_hz"]
    return (f"Why the regimes differ. With the paper's (28) = {paper['validity_28']:.2f} the best "
            f"gage removes {100 * (1 - paper['J_best_over_open']):.0f} % of the open-loop "
            f"off-track variance; the default run's w (5 nm open-loop σ) makes the gage far more "
            f"informative ({100 * (1 - default['J_best_over_open']):.0f} %) and puts (28) at "
            f"{default['validity_28']:.2f}, outside the regime of eq. 30 (errors up to "
            f"{100 * max(abs(e) for e in default['table2']['error']):.0f} %). The default run also "
            f"weights every mode with b = 1 (Table 1 lowers modes 5-6 to 0.5 and 0.1) and adds "
            f"modes 7-8. But the approximation fails in the paper regime too, and not because of "
            f"(28): the bundled suspension's modes 4 and 5 ({f[3] / 1e3:.1f} and {f[4] / 1e3:.1f} "
            f"kHz, both moving the head) violate condition (27). Their estimation errors are "
            f"correlated (|m_45|/√(m_44 m_55) = {paper['table2']['largest_offdiag']['correlation']:.2f}, "
            f"default {default['table2']['largest_offdiag']['correlation']:.2f}) and the "
            f"mode-spacing form (125) is {paper['validity_125']:.3g} (default "
            f"{default['validity_125']:.3g}), not ≪ 1. Dropping mode 5 (the 'separated' regime, "
            f"same (28) = {sep['validity_28']:.2f}) restores the paper's findings: exact and "
            f"approximate optima {'coincide' if sep['same_element'] else 'still differ'} "
            f"(element {sep['best']['element']} {sep['best']['surface']} "
            f"{sep['best']['theta_deg']:g}° vs {sep['approx_best']['element']} "
            f"{sep['approx_best']['surface']} {sep['approx_best']['theta_deg']:g}°), the Table 2 "
            f"errors are at most {100 * max(abs(e) for e in sep['table2']['error']):.0f} % and "
            f"(125) is {sep['validity_125']:.2g}.")


def run(out_dir: Path, theta_step: float = 1.0, default_theta_step: float | None = None) -> dict:
    """Run the study; ``theta_step`` (paper regime) and ``default_theta_step`` (default
    regime, None: the design's 2°) coarsen the angle grids for quick checks."""
    import time

    import numpy as np

    from . import _oldham_figures as figs
    from . import value, write_report, write_results
    from ._oldham_study import (PAPER_VALIDITY, SEPARATED, TABLE1, bundled_suspension,
                                default_regime, paper_regime, study)
    from ._oldham_tables import table_records

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    susp = bundled_suspension()
    cal, lit = paper_regime(susp, theta_step=theta_step)
    sep, _ = paper_regime(susp, theta_step=theta_step, name="separated", **SEPARATED)
    dflt = default_regime(susp, theta_step=default_theta_step)
    studies = {"paper": study(susp, cal), "separated": study(susp, sep),
               "default": study(susp, dflt)}
    st_lit = study(susp, lit)
    vals = [
        value("Table 1 w (mN^2)", cal.config["w"], "1e-7", "Table 1",
              f"input; as printed in the table1_literal regime ((28) = {st_lit['validity_28']:.1e}, "
              f"J/J_open = {st_lit['J_best_over_open']:.6f}); the paper regime uses the w giving "
              f"(28) = {PAPER_VALIDITY}", kind="input"),
        value("Table 1 v (V^2)", cal.config["v"], "1e-15", "Table 1", "input", kind="input"),
        value("Table 1 K_sense (V/strain)", cal.config["k_sense"], "60", "Table 1", "input",
              kind="input"),
        value("Table 1 b_11..b_61", cal.config["b"], TABLE1["b"], "Table 1", "input", kind="input"),
        value("[paper] validity (28) at the exact optimum", studies["paper"]["validity_28"],
              PAPER_VALIDITY, "§3.2", "w is chosen for it", kind="code_parameter"),
    ]
    for tag, st in studies.items():
        vals += _analogues(value, tag, st, st_lit if tag == "paper" else None)
        vals.append(value(f"[{tag}] J(best gage) / J_open", st["J_best_over_open"], None, "(24)",
                          "share of the open-loop off-track variance left by the best gage",
                          kind="derived"))
    trecs, tables = table_records(value)
    vals += trecs
    figures = {}
    for tag, reg in (("paper", cal), ("separated", sep), ("default", dflt)):
        mod = (susp.modal.select_modes(np.asarray(reg.config["modes"]) - 1)
               if reg.config.get("modes") else susp.modal)
        figures[f"fig5_{tag}"] = figs.maps_figure(out, tag, reg.result, mod)
        figures[f"fig6_{tag}"] = figs.response_figure(out, tag, reg.result.plant,
                                                      np.asarray(studies[tag]["row_at_best"]),
                                                      reg.config["k_sense"])
    figures["fig7"] = figs.theta_figure(out, studies)
    figures["requirement"] = figs.requirement_figure(out, studies)
    extra = {"regimes": {**studies, "table1_literal": st_lit},
             "w_calibration": {"paper": cal.facts["w_calibration"],
                               "separated": sep.facts["w_calibration"]},
             "table2_printed": [dict(zip(("mode", "f_hz", "exact", "approx", "error"), r))
                                for r in TABLE2_PRINTED],
             "tables_3_4": tables, "mode_labels": susp.mode_labels, "figures": figures,
             "why_the_regimes_differ": _why(studies["paper"], studies["separated"],
                                            studies["default"]),
             "time_s": time.perf_counter() - t0}
    res = write_results(out, NAME, TITLE, vals, extra)
    from ._oldham_report import sections

    write_report(out, res, sections(res))
    return res
