"""Largest certified frequency-uncertainty range of the bundled suspension (periodic design).

Runs the design run's periodic track-following design
(:func:`synthesis.periodic.track_following_from_modal`, gage (1093, bottom, 10°), the two
off-track modes uncertain) along a range continuation up to ``--max-range`` (relative
frequency uncertainty ±ε on both modes), each step warm-started from the last and every
range rebuilt from the modal data (``plant_at``). With ``strict=False`` the largest
certified range is returned; it is then re-checked by an independent Theorem 5 analysis of
the reconstructed controller on the plant rebuilt at that range, and by the Monte Carlo
analysis (``--samples``) of the design.

    nice python benchmarks/periodic_range.py [--max-range 0.10] [--fractions 0.2,0.3,...]
        [--max-iter 2] [--common] [--json out.json]

``--common``: one δ moves both frequencies together (a temperature or modulus shift)
instead of one independent δ per mode.

Long: one continuation step is a 3–4 cycle (two LMI solves, ~40 s on a quiet 2-core
machine, several hundred under load); progress is logged per step.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time

# keep the script directory off sys.path (benchmarks/synthesis.py shadows the package)
_here = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _here]

#: ±2, 2.5, 3, 3.5, 4, 5, 6, 7, 8, 10 % of a ±10 % target
DEFAULT_FRACTIONS = (0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-range", type=float, default=0.10, help="target relative uncertainty ε")
    ap.add_argument("--fractions", default=",".join(map(str, DEFAULT_FRACTIONS)))
    ap.add_argument("--max-iter", type=int, default=2, help="3-4 cycles per continuation step")
    ap.add_argument("--max-splits", type=int, default=1)
    ap.add_argument("--samples", type=int, default=400)
    ap.add_argument("--gage", default="1093:bottom:10")
    ap.add_argument("--common", action="store_true",
                    help="one δ for both modes (frequencies move together, e.g. temperature)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(name)s %(message)s")
    logging.getLogger("synthesis.periodic.continuation").setLevel(logging.INFO)

    import fem
    import meshes
    from fem.modal_analysis import modal_analysis
    from synthesis.periodic import Continuation, close_uncertain_loop, gc_analysis
    from synthesis.periodic import track_following_from_modal

    el, surf, th = args.gage.split(":")
    gage = (int(el), surf, float(th))
    t0 = time.perf_counter()
    modal = modal_analysis(fem.suspension_model(meshes.default_suspension()), n=8,
                           damping=0.02).to_modal_data()
    cont = Continuation(fractions=tuple(float(f) for f in args.fractions.split(",")),
                        max_iter=args.max_iter, max_splits=args.max_splits, strict=False)
    d = track_following_from_modal(modal, gage=gage, freq_uncertainty=args.max_range,
                                   continuation=cont, n_samples=args.samples,
                                   common_uncertainty=args.common)
    out = {k: v for k, v in d.to_dict().items() if k != "history"}
    out["certified_range"] = args.max_range * d.certified_fraction
    out["common_uncertainty"] = bool(args.common)
    out["max_iter_per_step"] = args.max_iter
    # independent check: Theorem 5 analysis of the reconstructed controller on the plant
    # rebuilt at the certified range (d.plant is that plant, conditioned coordinates)
    CL = close_uncertain_loop(d.plant, d.result.K)
    an = gc_analysis(CL)
    out["analysis"] = {"rms": [float(v) for v in an["rms"]], "total": float(an["total"]),
                       "synthesis_total": float(d.result.total)}
    out["wall_s"] = time.perf_counter() - t0
    out["load"] = os.getloadavg()
    text = json.dumps(out, indent=2, default=float)
    print(text)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()
