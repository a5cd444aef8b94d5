"""Chen et al. ch. 9: dual-stage (VCM + piezo microactuator) servo with MSC and CNF
VCM laws (Fig. 9.4), compared with the single-stage systems (Tables 9.1a, 9.2a,
simulation)."""

from __future__ import annotations

from pathlib import Path

NAME = "chen_dual"
TITLE = "Chen ch. 9: dual-stage MSC/CNF vs single stage (Tables 9.1, 9.2 simulation)"

TABLE_9_1 = {1: (1.15, 1.05), 10: (3.83, 3.65), 20: (4.43, 4.35)}
TABLE_9_2 = {1: (0.96, 0.83), 10: (2.59, 2.43), 20: (3.25, 3.17)}
KM = {"MSC": {1: 0.4416, 10: 0.4416, 20: 0.3450}, "CNF": {1: 0.3462, 10: 0.3462, 20: 0.2778}}


def run(out_dir: Path, dt: float = 2e-6) -> dict:
    import numpy as np

    from synthesis.hdd.cnf import CNFReducedVCM, cnf_vcm_tuning
    from synthesis.hdd.dual_stage import DualStage, dual_stage_plant
    from synthesis.hdd.msc import MSC
    from synthesis.hdd.ptos import PTOS, ptos_gains_from_poles
    from synthesis.hdd.servo_sim import settling_time, simulate, vcm_plant

    from . import value, write_results

    a = 6.4013e7
    g = ptos_gains_from_poles([-959.19 + 469.98j, -959.19 - 469.98j], a, 3.0)
    vals = []
    for method, table in (("MSC", TABLE_9_1), ("CNF", TABLE_9_2)):
        for SL, (p_single, p_dual) in table.items():
            def law():
                if method == "MSC":
                    return MSC(PTOS(g["k1"], g["k2"], a, 3.0, 0.62))
                return CNFReducedVCM(*cnf_vcm_tuning(SL))
            r1 = simulate(vcm_plant(), law(), float(SL), 0.01, dt, u_max=3.0)
            r2 = simulate(dual_stage_plant(), DualStage(law(), KM[method][SL]), float(SL), 0.01,
                          dt, u_max=np.array([3.0, 2.0]))
            t1 = settling_time(r1["t"], r1["y"], SL, 0.05) * 1e3
            t2 = settling_time(r2["t"], r2["y"], SL, 0.05) * 1e3
            vals.append(value(f"{method} SL={SL} um single-stage settling (ms)", t1, p_single,
                              f"Table 9.{1 if method == 'MSC' else 2}a",
                              "±0.05 µm band assumed"))
            vals.append(value(f"{method} SL={SL} um dual-stage settling (ms)", t2, p_dual,
                              f"Table 9.{1 if method == 'MSC' else 2}a",
                              "Fig. 9.4 wiring reconstructed from the text (the figure is lost)"))
    return write_results(out_dir, NAME, TITLE, vals)
