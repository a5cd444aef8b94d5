"""Chen et al. §5.6, "Can we beat time-optimal control?": the modified CNF law (5.215) on
the unit-saturated double integrator enters the ±1 % band faster than the time-optimal
bang-bang control (2 − √0.02 = 1.8586 s)."""

from __future__ import annotations

from pathlib import Path

NAME = "chen_cnf"
SEED = "chen"
TITLE = "Chen §5.6: modified CNF (5.215) beats time-optimal 1 % settling (1.8453 s vs 1.8586 s)"


def run(out_dir: Path, dt: float = 1e-4) -> dict:
    import numpy as np

    from synthesis.hdd.cnf import ModifiedCNF215
    from synthesis.hdd.servo_sim import double_integrator, overshoot, settling_time, simulate

    from . import value, write_results

    res = simulate(double_integrator(1.0), ModifiedCNF215(), 1.0, 2.6, dt, u_max=1.0)
    ts = settling_time(res["t"], res["y"], 1.0, 0.01)
    t_toc = 2.0 - np.sqrt(0.02)
    # time-optimal: u = +1 for t < 1, −1 for 1 ≤ t < 2, y = t²/2 then 1 − (2 − t)²/2
    vals = [value("TOC 1 % settling (s), analytic", t_toc, "1.8586", "§5.6",
                  "2 − √0.02 for the bang-bang time-optimal response"),
            value("modified CNF (5.215) 1 % settling (s)", ts, "1.8453", "§5.6",
                  f"control held over dt = {dt:g} s"),
            value("modified CNF overshoot (< 1 %)", overshoot(res["y"], 1.0), 0.01, "§5.6",
                  "the book states 'an overshoot less than 1 %'", bound="upper"),
            value("CNF beats TOC", bool(ts < t_toc), True, "§5.6")]
    return write_results(out_dir, NAME, TITLE, vals)
