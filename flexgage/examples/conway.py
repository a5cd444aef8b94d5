"""Conway & Horowitz (section 3): multi-rate dual-stage HDD track following by periodic
guaranteed-cost synthesis with uncertainty scalings (steps 1–6), Tables 2 and 3, at the full
printed uncertainty ranges.

The alternation started from the nominal H2 controller is local; the example reaches the
printed ranges by a continuation in the range (:mod:`synthesis.periodic.continuation`,
fractions :data:`CONTINUATION` of Table 1's m, each step warm-started from the last) and
certifies the final controller independently: a Theorem 5 analysis of the reconstructed
closed loop (no change of variables) and a Monte Carlo analysis over 400 samples.

``flexgage example conway --out DIR`` writes ``results.json`` with ``guaranteed``,
``nominal`` and ``worst_case`` (each ``pes_nm``, ``rpes_nm``, ``uv_V``, ``um_V``), the
continuation (guaranteed cost of every step), the iteration history, the analysis
certificate, the reconstructed Table 1 entries and every other assumption.  A full run takes
tens of minutes on two cores (five steps of about eight LMI solves); ``run(..., stored=True)``
re-certifies the controller of the last full run (``flexgage/data/conway_controller.json``)
instead — one analysis LMI and the Monte Carlo, as the tests do.
"""

from __future__ import annotations

import json
from pathlib import Path

NAME = "conway"
SEED = "conway"
TITLE = "Conway & Horowitz: periodic guaranteed-cost dual-stage track following (Tables 2, 3)"

#: Fraction of the printed uncertainty ranges m of Table 1 certified (the printed ranges).
UNCERTAINTY_SCALE = 1.0
#: The range continuation: fractions of the ranges, each step warm-started from the last.
CONTINUATION = (0.5, 0.6, 0.75, 0.975, 1.0)
#: 3–4 cycles per continuation step.
MAX_ITER = 4
#: ``flexgage example conway --quick``: re-certify the stored controller.
QUICK = {"stored": True}
#: The controller of the last full run (written by :func:`store_controller`).
STORED = Path(__file__).resolve().parent.parent / "data" / "conway_controller.json"

TABLE2 = {"pes_nm": "5.0480", "uv_V": "3.2536", "um_V": "1.8923"}
TABLE3_NOMINAL = {"pes_nm": "4.8133", "rpes_nm": "9.7314", "uv_V": "1.7252", "um_V": "1.8014"}
TABLE3_WORST = {"pes_nm": "4.8969", "rpes_nm": "10.4680", "uv_V": "1.8538", "um_V": "1.8195"}
#: The tolerances the reconstruction allows (issue 16): PES within 1 %, the other signals
#: within 3 % — two Table 1 entries (ā^{1,3}, ā^{1,4}) are reconstructed, and the control and
#: RPES values depend on them most.
TOL = {"pes_nm": 0.01, "rpes_nm": 0.03, "uv_V": 0.03, "um_V": 0.03}
TOL_REASON = ("two Table 1 entries (ā^{1,3}, ā^{1,4}) are reconstructed: the control and RPES "
              "values, which depend on them most, are compared within 3 %")
KEYS = ["pes_nm", "rpes_nm", "uv_V", "um_V"]
LKEYS = ["pes_nm", "uv_V", "um_V"]                   # the outputs weighted by L


def _controller_dict(K) -> dict:
    return {"period": K.N, "order": K.nstates, "A": [a.tolist() for a in K.A],
            "B": [b.tolist() for b in K.B], "C": [c.tolist() for c in K.C],
            "D": [d.tolist() for d in K.D], "dt": K.dt,
            "inputs": ["y_pes (Omega_k)", "y_rpes"], "outputs": ["u_v", "u_m"]}


def _controller_from(d: dict):
    import numpy as np

    from synthesis.periodic import PeriodicSS

    return PeriodicSS([np.asarray(a) for a in d["A"]], [np.asarray(b) for b in d["B"]],
                      [np.asarray(c) for c in d["C"]], [np.asarray(x) for x in d["D"]], d["dt"])


def store_controller(res: dict, path: Path = STORED) -> Path:
    """Write the controller and provenance of a full run's results (``results.json``
    dictionary) to ``path``, for :func:`run` with ``stored=True`` and the tests."""
    keep = {k: res[k] for k in ("controller", "guaranteed", "continuation", "uncertainty_scale",
                                "table1_used", "design_time_s", "continuation_fractions",
                                "max_iter")}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(keep, indent=1) + "\n")
    return path


def run(out_dir: Path, uncertainty_scale: float = UNCERTAINTY_SCALE, fractions=CONTINUATION,
        max_iter: int = MAX_ITER, n_samples: int = 400, seed: int = 0,
        stored: bool = False) -> dict:
    """Design (or, with ``stored``, re-certify the stored controller), certify, compare."""
    import copy
    import time

    import numpy as np

    from synthesis.periodic import (Continuation, close_uncertain_loop, gc_analysis,
                                    gcsyn_continuation, monte_carlo)
    from synthesis.periodic.conway import ASSUMPTIONS, L_WEIGHT, TABLE1, conway_plant, modal_summary

    from . import value, write_results

    table = copy.deepcopy(TABLE1)
    table["m"] = [(a * uncertainty_scale, b * uncertainty_scale) for a, b in table["m"]]
    Pu = conway_plant(table)
    t0 = time.perf_counter()
    if stored:
        st = json.loads(STORED.read_text())
        if st["table1_used"] != json.loads(json.dumps(table)):
            raise ValueError(f"{STORED}: stored for another Table 1 / uncertainty scale; rerun "
                             "the full example and store_controller()")
        K = _controller_from(st["controller"])
        CL = close_uncertain_loop(Pu, K)
        guaranteed = dict(st["guaranteed"])
        steps, history, t_design = st["continuation"], [], st["design_time_s"]
        origin = f"stored controller of a full run ({STORED.name}); synthesis bound as stored"
    else:
        res = gcsyn_continuation(Pu, Continuation(fractions=tuple(fractions), max_iter=max_iter),
                                 L=L_WEIGHT)
        K, CL, t_design = res.K, res.CL, time.perf_counter() - t0
        guaranteed = {k: float(v) for k, v in zip(LKEYS, res.cost)}
        guaranteed["rpes_nm"] = None  # not penalized (L), no bound, as in Table 2
        steps = [{k: v for k, v in s.items() if k != "history"} for s in res.continuation]
        history = res.history
        origin = "continuation " + " → ".join(f"{f:g}" for f in fractions)
    mc = monte_carlo(CL, n_samples, seed=seed)
    t1 = time.perf_counter()
    try:  # independent certificate: Theorem 5 analysis of the reconstructed closed loop
        an = gc_analysis(CL, L=L_WEIGHT)
        certified = {**{k: float(v) for k, v in zip(LKEYS, an["rms"])}, "total": an["total"],
                     "time_s": an["time"]}
    except Exception as exc:  # a numerical failure is reported, not hidden
        certified = {"error": str(exc)}
    t_an = time.perf_counter() - t1
    nominal = {k: float(v) for k, v in zip(KEYS, mc["nominal"])}
    worst = {k: float(v) for k, v in zip(KEYS, mc["worst"])}
    vals = []
    note = f"{origin}; reconstructed Table 1 entries (assumptions)"
    for k in LKEYS:
        vals.append(value(f"guaranteed {k}", guaranteed[k], TABLE2[k], "Table 2", note,
                          tol=TOL[k], tol_reason=TOL_REASON if TOL[k] > 0.01 else
                          "Table 2/3 PES within 1 % (issue 16)"))
    for name, d, pub in (("nominal", nominal, TABLE3_NOMINAL), ("worst case", worst, TABLE3_WORST)):
        for k in KEYS:
            vals.append(value(f"{name} {k}", d[k], pub[k], "Table 3", f"{n_samples} samples",
                              tol=TOL[k], tol_reason=TOL_REASON if TOL[k] > 0.01 else
                              "Table 2/3 PES within 1 % (issue 16)"))
    if "error" not in certified:
        for k in LKEYS:
            vals.append(value(f"certified by the Theorem 5 analysis: {k}", certified[k], None,
                              "Theorem 5", "independent analysis of the reconstructed closed "
                              "loop (step-2 LMIs, no change of variables)", kind="derived"))
        syn_total = float(np.sqrt(sum(guaranteed[k] ** 2 for k in LKEYS)))
        vals.append(value("analysis certifies the synthesis bound (total <= bound)",
                          bool(certified["total"] <= syn_total * (1 + 1e-3)), None, "Theorem 5",
                          f"analysis {certified['total']:.5g} vs synthesis {syn_total:.5g}",
                          kind="self_check"))
    order_ok = all(guaranteed[k] >= worst[k] >= nominal[k] for k in LKEYS)
    vals.append(value("guaranteed >= sampled worst >= nominal (PES, u_v, u_m)", bool(order_ok), None,
                      "section 3", "what a guaranteed cost must satisfy", kind="self_check"))
    vals.append(value("all sampled closed loops stable", bool(mc["all_stable"]), None, "section 3",
                      f"largest monodromy spectral radius {float(np.max(mc['spectral_radius'])):.4f}",
                      kind="self_check"))
    for s in steps:
        if s.get("certified"):
            vals.append(value(f"continuation step {s['fraction']:g}: guaranteed PES (nm)",
                              s["rms"][0], None, "steps 1-6",
                              f"u_v {s['rms'][1]:.4g} V, u_m {s['rms'][2]:.4g} V, "
                              f"{s['time_s']:.0f} s", kind="derived"))
    out = Path(out_dir)
    extra = {
        "guaranteed": guaranteed, "nominal": nominal, "worst_case": worst,
        "certified_by_analysis": certified, "controller_origin": origin,
        "published": {"guaranteed": TABLE2, "nominal": TABLE3_NOMINAL, "worst_case": TABLE3_WORST},
        "continuation": steps, "history": history,
        "monte_carlo": {"n_samples": n_samples, "seed": seed, "all_stable": bool(mc["all_stable"]),
                        "max_spectral_radius": float(np.max(mc["spectral_radius"])),
                        "worst_delta": {k: mc["worst_delta"][i].tolist() for i, k in enumerate(KEYS)}},
        "design_time_s": t_design, "analysis_time_s": t_an,
        "continuation_fractions": list(fractions), "max_iter": max_iter,
        "uncertainty_scale": uncertainty_scale,
        "assumptions": {**ASSUMPTIONS, "continuation": (
            "the printed ranges are reached by a continuation in the range (fractions "
            f"{list(fractions)} of Table 1's m, {max_iter} 3-4 cycles per step, each step "
            "warm-started from the previous controller and its Theorem 5 scalings); started "
            "from the H2 controller at 100 % the alternation stops at a worse local solution")},
        "table1_used": table, "modes": modal_summary(table),
        "controller": _controller_dict(K),
    }
    extra["figures"] = _figures(out, steps, mc, guaranteed)
    return write_results(out, NAME, TITLE, vals, extra)


def _figures(out_dir: Path, steps, mc, guaranteed) -> list[str]:
    """Guaranteed cost per output along the continuation, and the Monte Carlo PES histogram."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    ok = [s for s in steps if s.get("certified")]
    for j, name in enumerate(["PES (nm)", "u_v (V)", "u_m (V)"]):
        ax[0].plot([100 * s["fraction"] for s in ok], [s["rms"][j] for s in ok], "o-", label=name)
    ax[0].set_xlabel("uncertainty range (% of Table 1's m)")
    ax[0].set_ylabel("guaranteed RMS")
    ax[0].legend(fontsize=7)
    ax[0].set_title("guaranteed cost along the continuation", fontsize=9)
    ax[1].hist(mc["rms"][:, 0], bins=30, color="0.6")
    ax[1].axvline(mc["nominal"][0], color="C0", label="nominal")
    ax[1].axvline(mc["worst"][0], color="C3", label="sampled worst")
    ax[1].axvline(guaranteed["pes_nm"], color="k", ls="--", label="guaranteed")
    ax[1].set_xlabel("RMS PES (nm)")
    ax[1].set_title(f"Monte Carlo, {mc['rms'].shape[0]} samples", fontsize=9)
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    name = "conway_design.png"
    fig.savefig(out_dir / name, dpi=120)
    plt.close(fig)
    return [name]
