"""Chen et al. ch. 9: dual-stage (VCM + piezo microactuator) servo with MSC and CNF
VCM laws (Fig. 9.4), compared with the single-stage systems (Tables 9.1a, 9.2a,
simulation).

Fig. 9.4 is lost; :class:`synthesis.hdd.dual_stage.DualStage` reconstructs it from the text
with the microactuator path driven by the VCM's estimated error r − ŷ_v (the signal the
switch tests).  The other reading, the head error r − y, is computed beside it (kind
``alternative``): it gives about half the printed improvements.  MSC's single-stage rows at
10 and 20 µm are 3-5 % fast with the printed switch level (7.14) of 2 µm and its improvements
there fall short (2.9 / 2.0 % vs 5 / 2 %); with the switch at 1.5 µm (fitted, kind
``alternative``) both rows come within 1.2 % and the improvements are 5.4 / 3.6 %: the switch
instant, not the dual-stage wiring, decides the MSC rows.  Settling: the first time
after which the head stays within ±0.05 µm (5 % of the track pitch, §9.3 requirement 3).
"""

from __future__ import annotations

from pathlib import Path

NAME = "chen_dual"
SEED = "chen"
TITLE = "Chen ch. 9: dual-stage MSC/CNF vs single stage (Tables 9.1, 9.2 simulation)"

#: Tables 9.1a / 9.2a as printed: SL (µm) -> (single, dual) settling (ms), improvement.
TABLE_9_1 = {1: (1.15, 1.05), 10: (3.83, 3.65), 20: (4.43, 4.35)}
TABLE_9_2 = {1: (0.96, 0.83), 10: (2.59, 2.43), 20: (3.25, 3.17)}
IMPROVEMENT = {"MSC": {1: "0.09", 10: "0.05", 20: "0.02"},
               "CNF": {1: "0.14", 10: "0.06", 20: "0.02"}}
KM = {"MSC": {1: 0.4416, 10: 0.4416, 20: 0.3450}, "CNF": {1: 0.3462, 10: 0.3462, 20: 0.2778}}
BAND = 0.05  # µm
#: Switch level of (7.14) that brings the MSC single-stage 10/20 µm rows of Table 9.1a within
#: 1.2 % (the book prints 2 µm; at 2 µm flexgage's MSC is 3-5 % fast there): computed beside
#: the printed setting as kind ``alternative`` to show where the MSC improvements go.
E_SW_FIT = 1.5  # µm


def settling_pair(method: str, SL: int, dt: float = 2e-6, micro_input: str = "vcm_error",
                  t_end: float = 0.01, e_sw: float = 2.0):
    """Settling times (s) of the single- and dual-stage seeks of length ``SL`` µm and the
    peak |u_m| (V); ``e_sw`` (µm) is MSC's switch level (7.14)."""
    import numpy as np

    from synthesis.hdd.cnf import CNFReducedVCM, cnf_vcm_tuning
    from synthesis.hdd.dual_stage import DualStage, dual_stage_plant
    from synthesis.hdd.msc import MSC
    from synthesis.hdd.ptos import PTOS, ptos_gains_from_poles
    from synthesis.hdd.servo_sim import settling_time, simulate, vcm_plant

    a = 6.4013e7
    g = ptos_gains_from_poles([-959.19 + 469.98j, -959.19 - 469.98j], a, 3.0)

    def law():
        if method == "MSC":
            return MSC(PTOS(g["k1"], g["k2"], a, 3.0, 0.62), e_sw=e_sw)
        return CNFReducedVCM(*cnf_vcm_tuning(SL))

    r1 = simulate(vcm_plant(), law(), float(SL), t_end, dt, u_max=3.0)
    r2 = simulate(dual_stage_plant(), DualStage(law(), KM[method][SL], micro_input=micro_input),
                  float(SL), t_end, dt, u_max=np.array([3.0, 2.0]))
    return (settling_time(r1["t"], r1["y"], SL, BAND), settling_time(r2["t"], r2["y"], SL, BAND),
            float(np.abs(r2["u"][:, 1]).max()))


def run(out_dir: Path, dt: float = 2e-6) -> dict:
    from . import value, write_results

    vals = []
    alt = {}
    imp_reason = ("the improvement is the difference of two settling times, each reproduced "
                  "to 1-8 %: compared within 2 percentage points")
    for method, table in (("MSC", TABLE_9_1), ("CNF", TABLE_9_2)):
        src = f"Table 9.{1 if method == 'MSC' else 2}a"
        for SL, (p_single, p_dual) in table.items():
            t1, t2, um = settling_pair(method, SL, dt)
            _, t2h, _ = settling_pair(method, SL, dt, micro_input="head_error")
            alt[(method, SL)] = t2h
            vals.append(value(f"{method} SL={SL} um single-stage settling (ms)", t1 * 1e3,
                              f"{p_single:.2f}", src, "ch. 7 law, ±0.05 µm band"))
            vals.append(value(f"{method} SL={SL} um dual-stage settling (ms)", t2 * 1e3,
                              f"{p_dual:.2f}", src, f"Fig. 9.4 reconstructed (micro path on "
                              f"r − ŷ_v); peak |u_m| {um:.2f} V"))
            vals.append(value(f"{method} SL={SL} um dual-stage improvement", (t1 - t2) / t1,
                              IMPROVEMENT[method][SL], src,
                              f"printed times give {(p_single - p_dual) / p_single:.3f}",
                              atol=0.02, tol_reason=imp_reason))
            vals.append(value(f"{method} SL={SL} um dual-stage improvement, micro path on r − y",
                              (t1 - t2h) / t1, IMPROVEMENT[method][SL], src,
                              "the other reading of Fig. 9.4: the micro path closes a loop "
                              "around the head error", kind="alternative"))
    fit = {}
    for SL in (10, 20):
        p_single, p_dual = TABLE_9_1[SL]
        t1, t2, _ = settling_pair("MSC", SL, dt, e_sw=E_SW_FIT)
        fit[SL] = (t1 * 1e3, t2 * 1e3)
        why = (f"MSC switch (7.14) at |y − r| = {E_SW_FIT:g} µm instead of the printed 2 µm "
               "(fitted to the single-stage row, not a seed setting)")
        vals.append(value(f"MSC SL={SL} um single-stage settling (ms), switch at {E_SW_FIT:g} um",
                          t1 * 1e3, f"{p_single:.2f}", "Table 9.1a", why, kind="alternative"))
        vals.append(value(f"MSC SL={SL} um dual-stage settling (ms), switch at {E_SW_FIT:g} um",
                          t2 * 1e3, f"{p_dual:.2f}", "Table 9.1a", why, kind="alternative"))
        vals.append(value(f"MSC SL={SL} um dual-stage improvement, switch at {E_SW_FIT:g} um",
                          (t1 - t2) / t1, IMPROVEMENT["MSC"][SL], "Table 9.1a", why,
                          kind="alternative"))
    return write_results(out_dir, NAME, TITLE, vals,
                         {"settling_band_um": BAND,
                          "msc_switch_fit_um": E_SW_FIT,
                          "msc_settling_switch_fit_ms": {f"SL={s}": list(v) for s, v in fit.items()},
                          "dual_stage_settling_head_error_ms": {f"{m} SL={s}": t * 1e3
                                                                for (m, s), t in alt.items()}})
