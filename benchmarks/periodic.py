"""Benchmark: periodic guaranteed-cost synthesis on the Conway & Horowitz HDD example.

Reports the wall time of every convex step (Clarabel, through cvxpy: compile + solve), of
the full design (steps 1–6) and of the Monte Carlo analysis (400 samples), with the LMI
sizes (scalar variables, dimension of every LMI). Target: each convex step < 30 s.

    python benchmarks/periodic.py [--scale 0.2] [--max-iter 4] [--json out.json]

``--suspension MODAL.npz`` instead times the project's default design
``track_following_from_modal(modal, gage=...)`` (e.g. on ``flexgage run --out /tmp/run1``'s
``modal.npz``; gage ``--gage 1093:bottom:10``). Target: < 2 min (interactive).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import time

import numpy as np

# benchmarks/ holds scripts named like the packages (benchmarks/synthesis.py): keep the
# script directory off sys.path so that ``import synthesis`` finds the package
_here = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _here]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=None, help="fraction of the printed uncertainty ranges")
    ap.add_argument("--max-iter", type=int, default=4)
    ap.add_argument("--json", default=None)
    ap.add_argument("--suspension", default=None, help="modal.npz: time track_following_from_modal instead")
    ap.add_argument("--gage", default="1093:bottom:10", help="ELEMENT:SURFACE:THETA (or 'none')")
    args = ap.parse_args()
    if args.suspension:
        _suspension(args)
        return

    from flexgage.examples.conway import UNCERTAINTY_SCALE
    from synthesis.periodic import UncertainPeriodicSS, gc_synthesis_step, gcsyn_full, monte_carlo
    from synthesis.periodic import balance_plant, periodic_h2_riccati
    from synthesis.periodic.conway import L_WEIGHT, TABLE1, conway_plant

    scale = UNCERTAINTY_SCALE if args.scale is None else args.scale
    table = copy.deepcopy(TABLE1)
    table["m"] = [(a * scale, b * scale) for a, b in table["m"]]
    Pu = conway_plant(table)
    out: dict = {"plant_states": Pu.nstates, "period": Pu.N, "uncertainty_scale": scale}

    # nominal periodic H2: Riccati vs one LMI step (Lemma 2 + (11))
    Pn = Pu.sample(None)
    Pw = type(Pn)(Pn.A, Pn.B, [np.vstack([L_WEIGHT @ c[:4], c[4:]]) for c in Pn.C],
                  [np.vstack([L_WEIGHT @ d[:4], d[4:]]) for d in Pn.D], Pn.dt)
    t = time.perf_counter()
    K0, _, c0 = periodic_h2_riccati(Pw, 2, 2)
    out["h2_riccati_s"] = time.perf_counter() - t
    P0 = balance_plant(UncertainPeriodicSS(Pw, [], 2, 2), K0)
    t = time.perf_counter()
    s = gc_synthesis_step(P0)
    out["h2_lmi_step_s"] = time.perf_counter() - t
    out["h2_lmi_sizes"] = s["sizes"]
    out["h2_riccati_cost"] = c0
    out["h2_lmi_cost"] = s["total"]

    t = time.perf_counter()
    res = gcsyn_full(Pu, L=L_WEIGHT, max_iter=args.max_iter)
    out["design_s"] = time.perf_counter() - t
    steps = [h for h in res.history if h["step"] in (2, 3, 4)]
    out["convex_steps"] = [{"step": h["step"], "iteration": h["iteration"], "time_s": h["time_s"],
                            "n_variables": h["sizes"]["n_variables"], "lmi_dims": h["sizes"]["lmi_dims"],
                            "guaranteed": h["rms"]} for h in steps]
    out["max_convex_step_s"] = max(h["time_s"] for h in steps)
    t = time.perf_counter()
    mc = monte_carlo(res.CL, 400)
    out["monte_carlo_400_s"] = time.perf_counter() - t
    out["guaranteed"] = res.cost.tolist()
    out["mc_nominal"] = mc["nominal"].tolist()
    out["mc_worst"] = mc["worst"].tolist()
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")


def _suspension(args) -> None:
    import fem
    from synthesis.periodic import track_following_from_modal

    modal = fem.load_modal(args.suspension)
    gage = None
    if args.gage.lower() != "none":
        el, surf, th = args.gage.split(":")
        gage = (int(el), surf, float(th))
    t = time.perf_counter()
    d = track_following_from_modal(modal, gage=gage)
    wall = time.perf_counter() - t
    out = {k: v for k, v in d.to_dict().items() if k != "history"}
    out["wall_s"] = wall
    out["convex_steps"] = [{"step": h["step"], "time_s": h["time_s"], "lmi_dims": h["sizes"]["lmi_dims"],
                            "n_variables": h["sizes"]["n_variables"]}
                           for h in d.history if h["step"] in (2, 3, 4)]
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()
