"""Sections of the ``flexgage example oldham`` report page (see :func:`write_report`)."""

from __future__ import annotations

__all__ = ["sections"]


def _g(x, d: int = 3) -> str:
    return "" if x is None else f"{x:.{d}g}"


def _gage(b: dict) -> str:
    return f"{b['element']} {b['surface']} {b['theta_deg']:g}°"


def _fig(res: dict, key: str, caption: str) -> dict:
    return {"file": res["figures"][key], "caption": caption}


def _by_key(res: dict) -> dict:
    return {v["key"]: v for v in res["values"]}


def sections(res: dict) -> list[dict]:
    """Report sections: regimes, Fig. 5–7, Table 2, gramian, requirement, Tables 3–4,
    conclusions."""
    R = res["regimes"]
    P, S, D, L = R["paper"], R["separated"], R["default"], R["table1_literal"]
    tags = (("Table 1 literal", L), ("paper regime", P), ("paper, mode 5 dropped", S),
            ("default design run", D))
    regimes = {
        "header": ["", *[t for t, _ in tags]],
        "rows": [
            ["modes / candidate elements",
             *[f"{s['n_modes']} / {s['n_candidate_elements']}" for _, s in tags]],
            ["w", *[_g(s["config"]["w"]) for _, s in tags]],
            ["validity (28) at the exact optimum", *[_g(s["validity_28"]) for _, s in tags]],
            ["mode-spacing form (125)", *[_g(s["validity_125"]) for _, s in tags]],
            ["J(best) / J_open", *[_g(s["J_best_over_open"], 4) for _, s in tags]],
            ["exact optimum (element, surface, θ)",
             *[_gage(s["best"]) for _, s in tags]],
            ["approximate optimum",
             *[_gage(s["approx_best"]) for _, s in tags]],
            ["top-20 elements shared by the two maps", *[str(s["top20_overlap"]) for _, s in tags]],
        ],
    }
    t2 = {"header": ["mode", "f (kHz)", "type", "printed exact", "printed approx",
                     "printed error", "paper regime exact", "approx", "error",
                     "mode 5 dropped: error", "default regime exact", "approx", "error"],
          "rows": []}
    sep_modes = S["config"]["modes"]
    for i, pr in enumerate(res["table2_printed"] + [None] * max(0, D["n_modes"] - 6)):
        row = [str(i + 1), f"{D['frequencies_hz'][i] / 1e3:.2f}", D["mode_types"][i]]
        row += [pr["exact"], pr["approx"], pr["error"]] if pr else ["", "", ""]
        if i < P["n_modes"]:
            row += [_g(P["table2"]["m_exact"][i], 4), _g(P["table2"]["m_approx"][i], 4),
                    f"{100 * P['table2']['error'][i]:+.1f} %"]
        else:
            row += ["", "", ""]
        row.append(f"{100 * S['table2']['error'][sep_modes.index(i + 1)]:+.1f} %"
                   if i + 1 in sep_modes else "")
        row += [_g(D["table2"]["m_exact"][i], 4), _g(D["table2"]["m_approx"][i], 4),
                f"{100 * D['table2']['error'][i]:+.1f} %"]
        t2["rows"].append(row)
    by = _by_key(res)
    concl = {"header": ["the paper concludes", "paper regime", "mode 5 dropped",
                        "default design run"], "rows": []}
    for claim, key in (("the best gage lies on the upper inside of the hinge", "best gage region"),
                       ("exact and approximate optimization agree (element 1346, 11° / 10°)",
                        "exact and approximate maps pick the same element"),
                       ("the hardest mode is mode 5, a torsion mode", "hardest mode to detect: type"),
                       ("56 nε per nm of off-track",
                        "strain per nm off-track of the hardest mode (nanostrain/nm)"),
                       ("semiconductor (SCS, poly-Si, α-Si:H) or piezoelectric films suffice; "
                        "metal gages (Constantan) do not", "materials that meet the requirement")):
        cells = []
        for tag in ("paper", "separated", "default"):
            v = by.get(f"[{tag}] {key}")
            c = v["computed"] if v else ""
            cells.append(f"{c if not isinstance(c, float) else _g(c)} ({v['status']})" if v else "")
        concl["rows"].append([claim, *cells])
    return [
        {"heading": "Regimes",
         "paragraphs": [f"Paper regime: {P['description']}.", f"Default: {D['description']}.",
                        "Table 1's w is in mN² of the paper's VCM force; the bundled suspension's "
                        "input is the base angular acceleration, so w = 1e-7 as printed leaves "
                        "the gage blind (first column).", res["why_the_regimes_differ"]],
         "table": regimes},
        {"heading": "Fig. 5–6: placement maps and frequency response",
         "figures": [_fig(res, "fig5_paper", "paper regime: best-over-angle cost, exact (left) "
                          "and approximate (right), top and bottom surfaces"),
                     _fig(res, "fig5_separated", "paper regime without mode 5"),
                     _fig(res, "fig5_default", "default regime, every shell region"),
                     _fig(res, "fig6_paper", "disturbance → off-track and → gage strain at the "
                          "paper regime's best gage"),
                     _fig(res, "fig6_separated", "the same without mode 5"),
                     _fig(res, "fig6_default", "the same at the default regime's best gage")]},
        {"heading": "Fig. 7: cost versus gage angle",
         "paragraphs": ["The paper shows two sharp bad orientations (75°, 122°) and close "
                        "agreement of exact and approximate costs elsewhere."],
         "figures": [_fig(res, "fig7", "J(θ)/min J at each regime's best element")]},
        {"heading": "Table 2: exact and approximate m_{2i−1,2i−1} (Oldham's normalization ν = q ω²/g)",
         "paragraphs": ["Printed columns: HTI 3430 (the frequency column is garbled for modes "
                        "5-6). flexgage columns: the bundled suspension at each regime's exact "
                        "optimum; the approximation is eq. 30."],
         "table": t2},
        {"heading": "Observability gramian (26) and its closed form (33)",
         "table": {"header": ["", "paper regime", "mode 5 dropped", "default"],
                   "rows": [["max rel. error of (33) vs (26) eigenvalues",
                             *[_g(s["gramian"]["max_rel_error_33"]) for s in (P, S, D)]],
                            ["gramian optimum (34)",
                             *[f"{s['gramian']['obs_best']['element']} {s['gramian']['obs_best']['surface']} "
                               f"{s['gramian']['obs_best']['theta_deg']:g}°" for s in (P, S, D)]],
                            ["its LQG cost / the LQG optimum",
                             *[_g(s["gramian"]["obs_best_J_over_best"]) for s in (P, S, D)]]]}},
        {"heading": "Section 5: strain per nm of off-track",
         "figures": [_fig(res, "requirement", "gage strain per nm of head off-track per mode at "
                          "the best gage")]},
        {"heading": "Tables 3–4: gage resolution (printed | recomputed | flexgage)",
         "paragraphs": ["Bridge voltage 12 V (implied by the S column, not stated). Noise and "
                        "resolution are shown with the stated 5 nV/√Hz and with 7.6 nV/√Hz, "
                        "which the printed totals need."],
         "table": res["tables_3_4"]["table3"]},
        {"heading": "Table 4", "table": res["tables_3_4"]["table4"]},
        {"heading": "The paper's conclusions set against ours", "table": concl},
    ]
