"""LTI robust design over real δ on the bundled suspension's modal frequencies: the structured
route (Theorem 5 with N = 1, D-scalings: a certificate) against the multi-model route (the δ
vertices and centre, optionally refined by the worst points of a coarse δ grid), both checked
on a dense δ grid (:func:`synthesis.robust_lti.compare_routes`).

    nice python benchmarks/robust_lti.py [--ranges 0.02,0.05,0.1] [--grid 41] [--rounds 2]
        [--json out.json]

VCM-only PES loop at 50 kHz (no gage, no microactuator), modes 4 and 5 (12.68 / 13.43 kHz,
ζ = 0.02) uncertain by ±ε each (independent δ). CPU times are user+sys of the process.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

# keep the script directory off sys.path (benchmarks/synthesis.py shadows the package)
_here = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _here]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ranges", default="0.02,0.05,0.1")
    ap.add_argument("--grid", type=int, default=41, help="points per δ axis of the final check")
    ap.add_argument("--rounds", type=int, default=2, help="multi-model refinement rounds")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    import fem
    import meshes
    from fem.modal_analysis import modal_analysis
    from synthesis.robust_lti import compare_routes

    modal = modal_analysis(fem.suspension_model(meshes.default_suspension()), n=8,
                           damping=0.02).to_modal_data()
    rows = []
    print(f"{'±ε':>5} | {'route':<26} | {'guaranteed':>10} | {'models max':>10} | {'grid max':>9} | "
          f"{'worst δ':>14} | {'ρ max':>7} | stable | |S| dB | α     | CPU s")
    for eps in (float(e) for e in args.ranges.split(",")):
        t0 = time.process_time()
        for rounds in sorted({0, args.rounds}):
            out = compare_routes(modal, freq_uncertainty=eps, n_grid=args.grid, rounds=rounds)
            names = (["structured"] if rounds == 0 else []) + ["multimodel"]
            for name in names:
                r = out[name]
                label = name if name == "structured" else f"multimodel (+{len(r['added_models'])} grid pts)"
                if not r.get("certified", True):
                    print(f"{100 * eps:4.1f}% | {label:<26} | no certificate (Theorem 5 infeasible) | CPU {r['cpu_s']:.1f}")
                    rows.append({"eps": eps, "route": name, "certified": False, "cpu_s": r["cpu_s"]})
                    continue
                g = r["grid"]
                models_max = r.get("design_worst_cost_grid")
                print(f"{100 * eps:4.1f}% | {label:<26} | {r.get('guaranteed_total', float('nan')):10.4f} | "
                      f"{(models_max if models_max is not None else r['vertices_worst_total']):10.4f} | "
                      f"{g['worst_total']:9.4f} | {str([round(x, 2) for x in g['worst_delta']]):>14} | "
                      f"{g['max_spectral_radius']:.4f} | {g['all_stable']!s:>6} | {r['nominal_s_peak_db']:5.2f} | "
                      f"{r['nominal_disk_alpha']:.3f} | {r['cpu_s']:.1f}", flush=True)
                rows.append({"eps": eps, "route": name, "rounds": rounds,
                             **{k: v for k, v in r.items() if k != "K_gp"}})
        print(f"      (±{100 * eps:g} %: {time.process_time() - t0:.0f} s CPU in all)", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
