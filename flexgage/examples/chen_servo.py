"""Chen et al. ch. 7: PTOS gains from the poles (7.5), and the seek/settle simulations of
Table 7.2 (continuous time, fourth-order VCM (7.1), estimator pole −4000) for PTOS, MSC and
CNF at seek lengths 1, 50, 100, 300 µm."""

from __future__ import annotations

from pathlib import Path

NAME = "chen_servo"
SEED = "chen"
TITLE = "Chen ch. 7: PTOS gains (7.6), Table 7.2 settling times for PTOS / MSC / CNF"

#: absolute settling bands of §7.5.1 (µm) and published simulated settling times (ms)
BANDS = {1: 0.05, 50: 0.1, 100: 0.2, 300: 0.5}
TABLE_7_2 = {"PTOS": {1: 3.75, 50: 5.50, 100: 5.50, 300: 5.70},
             "MSC": {1: 1.15, 50: 5.00, 100: 5.30, 300: 5.70},
             "CNF": {1: 0.96, 50: 3.70, 100: 3.70, 300: 4.40}}


def seek(method: str, SL: float, dt: float = 2e-6, t_end: float = 0.012,
         tuning: str = "table71"):
    """Simulate one seek; returns (settling time s, overshoot fraction, result dict).
    ``tuning`` selects the CNF (ε, α) variant of :func:`synthesis.hdd.cnf.cnf_vcm_tuning`."""
    from synthesis.hdd.cnf import CNFReducedVCM, cnf_vcm_tuning
    from synthesis.hdd.msc import MSC
    from synthesis.hdd.ptos import PTOS, ptos_gains_from_poles
    from synthesis.hdd.servo_sim import overshoot, settling_time, simulate, vcm_plant

    a = 6.4013e7
    g = ptos_gains_from_poles([-959.19 + 469.98j, -959.19 - 469.98j], a, 3.0)
    if method == "CNF":
        law = CNFReducedVCM(*cnf_vcm_tuning(SL, tuning))
    else:
        p = PTOS(g["k1"], g["k2"], a, 3.0, 0.62)
        law = p if method == "PTOS" else MSC(p)
    res = simulate(vcm_plant(), law, float(SL), t_end, dt, u_max=3.0)
    return settling_time(res["t"], res["y"], SL, BANDS[int(SL)]), overshoot(res["y"], SL), res


def run(out_dir: Path) -> dict:
    from synthesis.hdd.ptos import ptos_gains_from_poles

    from . import value, write_results

    vals = []
    g = ptos_gains_from_poles([-959.19 + 469.98j, -959.19 - 469.98j], 6.4013e7, 3.0)
    vals.append(value("(7.6) k1", g["k1"], "0.0178", "(7.6)"))
    vals.append(value("(7.6) k2", g["k2"], "2.997e-5", "(7.6)"))
    vals.append(value("(7.10) y_l (um)", g["y_l"], "168.32", "(7.10)"))
    vals.append(value("(5.32) PTOS time penalty", g["penalty"], "0.135", "§7.2", "'about 13.5 %'"))
    for method, row in TABLE_7_2.items():
        for SL, pub in row.items():
            ts, os_, _ = seek(method, SL)
            note = "" if method != "CNF" else "(eps, alpha) from (7.18) + Table 7.1; "
            vals.append(value(f"Table 7.2 {method} SL={SL} um settling (ms)", ts * 1e3, f"{pub:.2f}",
                              "Table 7.2 (simulation)", note + f"overshoot {os_:.4f}"))
    for SL, pub in TABLE_7_2["CNF"].items():
        ts, os_, _ = seek("CNF", SL, tuning="fits")
        vals.append(value(f"Table 7.2 CNF SL={SL} um settling (ms), printed fits (7.18)-(7.19)",
                          ts * 1e3, f"{pub:.2f}", "Table 7.2 (simulation)",
                          "does not reproduce: (7.19) contradicts Table 7.1 (errata); "
                          f"overshoot {os_:.4f}", kind="alternative"))
    return write_results(out_dir, NAME, TITLE, vals)
