"""Conway & Horowitz (section 3): multi-rate dual-stage HDD track following by periodic
guaranteed-cost synthesis with uncertainty scalings (steps 1–6), Tables 2 and 3.

``flexgage example conway --out DIR`` writes ``results.json`` with ``guaranteed``,
``nominal`` and ``worst_case`` (each ``pes_nm``, ``rpes_nm``, ``uv_V``, ``um_V``), the
iteration ``history`` (guaranteed cost per output after every convex step, LMI sizes,
times), the reconstructed Table 1 entries and every other assumption.
"""

from __future__ import annotations

from pathlib import Path

NAME = "conway"
SEED = "conway"
TITLE = "Conway & Horowitz: periodic guaranteed-cost dual-stage track following (Tables 2, 3)"

#: Fraction of the printed uncertainty ranges m of Table 1 used for the design (see
#: ``ASSUMPTION_SCALE``); the Monte Carlo analysis uses the same set.
UNCERTAINTY_SCALE = 0.5
ASSUMPTION_SCALE = (
    "Theorem 5 bounds the cost for arbitrarily time-varying delta_k. With the printed m, modes 2 "
    "and 3 (zeta = 0.015, +-8 % frequency) are not quadratically stable under time-varying "
    "delta even at 25 % of the range (LMI check in tests/synthesis/test_syn_per_conway.py), so "
    "a finite guaranteed cost needs a controller that damps them heavily; with the "
    "reconstructed Table 1 the design LMIs are infeasible at 100 % of the printed ranges (every "
    "initial scaling tau*I, tau = 1e-3..1e3) and feasible at 50 %. The design therefore uses "
    "UNCERTAINTY_SCALE = 0.5 times m; the Monte Carlo samples the same set."
)

TABLE2 = {"pes_nm": 5.0480, "uv_V": 3.2536, "um_V": 1.8923}
TABLE3_NOMINAL = {"pes_nm": 4.8133, "rpes_nm": 9.7314, "uv_V": 1.7252, "um_V": 1.8014}
TABLE3_WORST = {"pes_nm": 4.8969, "rpes_nm": 10.4680, "uv_V": 1.8538, "um_V": 1.8195}


def run(out_dir: Path, uncertainty_scale: float = UNCERTAINTY_SCALE, max_iter: int = 4,
        n_samples: int = 400, seed: int = 0) -> dict:
    import copy
    import time

    import numpy as np

    from synthesis.periodic import gc_analysis, gcsyn_full, monte_carlo
    from synthesis.periodic.conway import ASSUMPTIONS, L_WEIGHT, TABLE1, conway_plant, modal_summary

    from . import value, write_results

    table = copy.deepcopy(TABLE1)
    table["m"] = [(a * uncertainty_scale, b * uncertainty_scale) for a, b in table["m"]]
    Pu = conway_plant(table)
    t0 = time.perf_counter()
    res = gcsyn_full(Pu, L=L_WEIGHT, max_iter=max_iter)
    t_design = time.perf_counter() - t0
    mc = monte_carlo(res.CL, n_samples, seed=seed)
    # independent certificate: Theorem 5 analysis (step 2 LMIs, no change of variables) of
    # the reconstructed controller must not exceed the synthesis bound
    try:
        an = gc_analysis(res.CL, L=L_WEIGHT)
        certified = {"pes_nm": float(an["rms"][0]), "uv_V": float(an["rms"][1]), "um_V": float(an["rms"][2]),
                     "total": an["total"], "synthesis_total": res.total, "time_s": an["time"]}
    except Exception as exc:  # numerical failure is reported, not hidden
        certified = {"error": str(exc)}
    keys = ["pes_nm", "rpes_nm", "uv_V", "um_V"]
    nominal = {k: float(v) for k, v in zip(keys, mc["nominal"])}
    worst = {k: float(v) for k, v in zip(keys, mc["worst"])}
    guaranteed = {k: float(v) for k, v in zip(["pes_nm", "uv_V", "um_V"], res.cost)}
    guaranteed["rpes_nm"] = None  # not penalized (L), no bound, as in Table 2
    h2 = next((h["nominal_h2"] for h in res.history if h["step"] == 1), None)
    vals = []
    for k in ("pes_nm", "uv_V", "um_V"):
        vals.append(value(f"guaranteed {k}", guaranteed[k], TABLE2[k], "Table 2",
                          "reconstructed Table 1 entries; uncertainty scaled, see assumptions"))
    for k in keys:
        vals.append(value(f"nominal {k}", nominal[k], TABLE3_NOMINAL[k], "Table 3", f"{n_samples} samples"))
        vals.append(value(f"worst case {k}", worst[k], TABLE3_WORST[k], "Table 3", f"{n_samples} samples"))
    order_ok = all(guaranteed[k] >= worst[k] >= nominal[k] for k in ("pes_nm", "uv_V", "um_V"))
    vals.append(value("guaranteed >= worst >= nominal (PES, uv, um)", bool(order_ok), True, "section 3"))
    vals.append(value("all sampled closed loops stable", bool(mc["all_stable"]), True, "section 3"))
    steps = [h for h in res.history if h["step"] in (2, 3, 4)]
    extra = {
        "guaranteed": guaranteed, "nominal": nominal, "worst_case": worst,
        "certified_by_analysis": certified,
        "published": {"guaranteed": TABLE2, "nominal": TABLE3_NOMINAL, "worst_case": TABLE3_WORST},
        "history": res.history,
        "iterations": [{"step": h["step"], "iteration": h["iteration"],
                        "guaranteed": dict(zip(["pes_nm", "uv_V", "um_V"], h["rms"])),
                        "time_s": h["time_s"]} for h in steps],
        "lmi_sizes": {f"step{h['step']}": h["sizes"] for h in steps},
        "nominal_h2_initial_controller": h2,
        "monte_carlo": {"n_samples": n_samples, "seed": seed, "all_stable": bool(mc["all_stable"]),
                        "max_spectral_radius": float(np.max(mc["spectral_radius"])),
                        "worst_delta": {k: mc["worst_delta"][i].tolist() for i, k in enumerate(keys)}},
        "design_time_s": t_design,
        "uncertainty_scale": uncertainty_scale,
        "assumptions": {**ASSUMPTIONS, "uncertainty_scale": ASSUMPTION_SCALE},
        "table1_used": table, "modes": modal_summary(table),
        "controller": {"period": res.K.N, "order": res.K.nstates,
                       "A": [a.tolist() for a in res.K.A], "B": [b.tolist() for b in res.K.B],
                       "C": [c.tolist() for c in res.K.C], "D": [d.tolist() for d in res.K.D],
                       "dt": res.K.dt, "inputs": ["y_pes (Omega_k)", "y_rpes"], "outputs": ["u_v", "u_m"]},
    }
    extra["figures"] = _figures(Path(out_dir), steps, mc, guaranteed, keys)
    return write_results(Path(out_dir), NAME, TITLE, vals, extra)


def _figures(out_dir: Path, steps, mc, guaranteed, keys) -> list[str]:
    """Guaranteed cost per output vs convex step, and the Monte Carlo PES histogram."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    labels = [f"{h['step']}.{h['iteration']}" for h in steps]
    for j, name in enumerate(["PES (nm)", "u_v (V)", "u_m (V)"]):
        ax[0].plot(range(len(steps)), [h["rms"][j] for h in steps], "o-", label=name)
    ax[0].set_xticks(range(len(steps)), labels, fontsize=7)
    ax[0].set_xlabel("convex step (step.iteration)")
    ax[0].set_ylabel("guaranteed RMS")
    ax[0].legend(fontsize=7)
    ax[0].set_title("guaranteed cost per output", fontsize=9)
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
