"""The computations of ``flexgage example oldham``: Oldham, Kon & Horowitz's study repeated on
the bundled suspension in two regimes (see :mod:`flexgage.examples.oldham`).

Everything here calls the library (``meshes``, ``fem``, ``placement``); this module only
chooses the settings of each regime and collects the analogues of the paper's results.
SI units throughout; strain per nm in strain/nm.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Suspension", "Regime", "bundled_suspension", "paper_regime", "default_regime",
           "study", "TABLE1", "PAPER_VALIDITY", "SEPARATED"]

#: Oldham Table 1 (printed): w (mN²), v (V²), K_sense (V/ε), b_11..b_61.
TABLE1 = {"w": 1e-7, "v": 1e-15, "k_sense": 60.0, "b": [1.0, 1.0, 1.0, 1.0, 0.5, 0.1]}
#: The paper's largest value of the validity measure (28) (section 3.2).
PAPER_VALIDITY = 0.16


@dataclass
class Suspension:
    """The bundled suspension's modal data with mode types (what the design run's modes stage
    computes for the default design)."""

    modal: Any                       # placement-ready ModalData (n flexible modes)
    mode_types: list[str]            # e.g. "torsion" per mode
    mode_labels: list[str]


@dataclass
class Regime:
    """One set of placement settings and what they give."""

    name: str
    description: str
    config: dict                     # the placement.toml mapping used
    result: Any = None               # placement.run.PlacementResult (ranked by the exact cost)
    facts: dict = field(default_factory=dict)


def bundled_suspension(n_modes: int = 8, damping: float = 0.02) -> Suspension:
    """Mesh → modes of the bundled suspension, as the default design's modes stage does
    (``meshes.default_suspension`` → ``fem.suspension_model`` → ``fem.modal_analysis``)."""
    import fem
    import meshes
    from fem.modal_analysis import modal_analysis
    from fem.mode_type import classify_modes

    s = meshes.default_suspension()
    model = fem.suspension_model(s)
    ma = modal_analysis(model, n=n_modes, damping=damping)
    if ma.n_rigid:
        ma = modal_analysis(model, n=n_modes + ma.n_rigid, damping=damping)
    modal = ma.to_modal_data()
    mesh = model.mesh
    ref = ("loadbeam",) if "loadbeam" in mesh.regions else tuple(sorted(mesh.regions))
    types = classify_modes(mesh, np.asarray(ma.nodal_shapes(ma.flexible)), reference=ref)
    return Suspension(modal, [t.kind for t in types], [f"{t.label} ({t.name})" for t in types])


def _run(modal, raw: dict):
    from placement.config import parse_config
    from placement.run import run_placement

    crit = ["lqg_exact", "lqg_approx", "obs_min_eig"]
    return run_placement(modal, parse_config({**raw, "criteria": crit}))


def _best_validity(res) -> float:
    return float(res.summary["exact_vs_approx"]["exact_best"]["validity"])


def paper_regime(susp: Suspension, theta_step: float = 1.0, target: float = PAPER_VALIDITY,
                 max_iter: int = 6, modes=(1, 2, 3, 4, 5, 6), b=None,
                 name: str = "paper") -> tuple[Regime, Regime]:
    """Table 1's v, K_sense and b, the paper's modal setup (six modes, one disturbance, hinge
    candidates, 0–180°), and w chosen so that the validity measure (28) at the exact optimum
    is the paper's 0.16.  Returns ``(calibrated, literal)``: the second uses Table 1's w as
    printed (its unit, mN² of the paper's VCM force, has no counterpart in a model whose
    input is the base angular acceleration).  ``modes``/``b`` select another mode set (the
    widely spaced variant drops mode 5, the close neighbour of mode 4)."""
    b = list(TABLE1["b"] if b is None else b)
    base = {"v": TABLE1["v"], "k_sense": TABLE1["k_sense"], "b": b, "modes": list(modes),
            "regions": ["hinge"], "theta_step_deg": theta_step, "n_best": 20}
    literal = Regime(f"{name}_table1_literal", "Table 1 exactly as printed (w = 1e-7)",
                     {**base, "w": TABLE1["w"]})
    literal.result = _run(susp.modal, literal.config)
    w = TABLE1["w"]
    val = _best_validity(literal.result)
    res = literal.result
    history = [(w, val)]
    for _ in range(max_iter):  # (28) ∝ sqrt(w) at a fixed gage; the optimum may move
        if abs(val / target - 1) < 0.01:
            break
        w = w * (target / val) ** 2
        res = _run(susp.modal, {**base, "w": w})
        val = _best_validity(res)
        history.append((w, val))
    cal = Regime(name, f"Table 1's v, K_sense; modes {', '.join(map(str, modes))} with b = "
                 f"{', '.join(f'{x:g}' for x in b)}; hinge, θ step {theta_step:g}°; w scaled so "
                 f"that (28) = {target:g} at the exact optimum", {**base, "w": w})
    cal.result = res
    cal.facts["w_calibration"] = [{"w": a, "validity_at_exact_best": v} for a, v in history]
    return cal, literal


#: The widely spaced variant of the paper regime: mode 5 (13.4 kHz, 6 % above mode 4, both
#: moving the head) dropped, so that condition (27) holds; b as Table 1 for the rest.
SEPARATED = {"modes": (1, 2, 3, 4, 6), "b": (1.0, 1.0, 1.0, 1.0, 0.1)}


def default_regime(susp: Suspension, theta_step: float | None = None) -> Regime:
    """The default design run's placement: every setting from :func:`flexgage.design.default_design`
    (all modes, b = 1, every shell region, its angle step) and w scaled so that the open-loop
    off-track σ of the flexible modes is ``placement.open_loop_offtrack_nm`` (5 nm)."""
    from flexgage.design import default_design
    from placement.config import parse_config
    from placement.lqg import Eigenbasis
    from placement.run import _plant

    pl = default_design()["placement"]
    raw: dict[str, Any] = {"w": pl["w"], "v": pl["v"], "k_sense": pl["k_sense"],
                           "theta_step_deg": theta_step or pl["theta_step_deg"], "n_best": 20}
    if pl["regions"]:
        raw["regions"] = list(pl["regions"])
    if pl["b"]:
        raw["b"] = list(pl["b"])
    target = pl["open_loop_offtrack_nm"] * 1e-9
    j0 = float(Eigenbasis.of(_plant(susp.modal, parse_config(raw))).J0)
    raw["w"] = pl["w"] * target**2 / j0
    r = Regime("default", f"the default design run: {susp.modal.n_modes} modes, b = 1, every "
               f"shell region, θ step {raw['theta_step_deg']:g}°, w scaled to "
               f"{pl['open_loop_offtrack_nm']:g} nm open-loop off-track σ", raw)
    r.result = _run(susp.modal, raw)
    return r


#: A "sharp bad orientation" (Oldham Fig. 7) is a local maximum of J(θ) at least this many
#: decades (a factor 2) above the neighbouring minima.
SHARP_DECADES = 0.3


def _peaks_deg(theta: np.ndarray, J: np.ndarray, decades: float = SHARP_DECADES) -> list[float]:
    """Angles of the sharp maxima of a cost curve over [0, 180) (periodic): local maxima of
    log10 J that stand ``decades`` above both neighbouring minima."""
    from scipy.signal import find_peaks

    y = np.log10(J)
    n = y.size
    yy = np.concatenate([y, y, y])
    idx, _ = find_peaks(yy, prominence=decades)
    return sorted({float(theta[i - n]) for i in idx if n <= i < 2 * n})


def study(susp: Suspension, reg: Regime) -> dict[str, Any]:
    """The analogues of the paper's results in one regime (numbers only, SI)."""
    from placement.lqg import riccati_reference
    from placement.observability import gramian, mode_weights
    from placement.approx import oldham_mdiag, validity_spacing

    res, mod = reg.result, susp.modal
    if reg.config.get("modes"):
        mod = mod.select_modes(np.asarray(reg.config["modes"]) - 1)
    plant, cands = res.plant, res.candidates
    ev = res.summary["exact_vs_approx"]
    best = res.summary["best"][0]
    s0 = cands.surfaces.index(best["surface"])
    e0 = int(np.flatnonzero(cands.element == best["element_index"])[0])
    t0 = int(np.flatnonzero(cands.theta_deg == best["theta_deg"])[0])
    row = cands.rows(mod, best["surface"], slice(e0, e0 + 1))[0, t0]
    J, M = riccati_reference(plant, row)
    # Table 2 in the paper's normalization nu_i = q_i omega_i^2 / g_i (eq. 3)
    scale = (plant.omega**2 / np.abs(plant.vcm_gain) if plant.vcm_gain is not None
             else np.ones(plant.n_modes))
    m_ex = np.diag(M)[0::2] * scale**2
    m_ap = oldham_mdiag(plant, row) * scale**2
    Md = M[0::2, 0::2] * np.outer(scale, scale)
    off = np.abs(Md - np.diag(np.diag(Md)))
    corr = off / np.sqrt(np.outer(np.diag(Md), np.diag(Md)))
    i_off = np.unravel_index(np.argmax(corr), corr.shape)
    # gramian (26) vs its closed form (33) at the best gage
    Q = gramian(plant, row)
    lam = np.sort(np.linalg.eigvalsh(Q))
    cw = row * mode_weights(plant)
    lam33 = np.sort(np.repeat(cw**2 / (4 * plant.zeta * plant.omega), 2))
    be_obs, so_obs, to_obs = res.per_element_best("obs_min_eig")
    e_obs = int(np.argmax(be_obs))
    J_obs = float(res.maps["lqg_exact"][so_obs[e_obs], e_obs, to_obs[e_obs]])
    # Fig. 7: cost vs angle at the best element, sharp bad orientations
    th = cands.theta_deg
    J_th, Ja_th = res.maps["lqg_exact"][s0, e0], res.maps["lqg_approx"][s0, e0]
    req = res.summary["requirement"]
    spn = np.asarray(req["strain_per_nm"], float)
    hard = int(req["hardest_mode"]) - 1
    mode_index = (np.asarray(reg.config["modes"]) - 1) if reg.config.get("modes") else np.arange(mod.n_modes)
    types = [susp.mode_types[i] for i in mode_index]
    # the approximate ranking of all candidates vs the exact one (Fig. 5a vs 5b)
    be, _, _ = res.per_element_best("lqg_exact")
    ba, _, _ = res.per_element_best("lqg_approx")
    top_e, top_a = set(np.argsort(be)[:20].tolist()), set(np.argsort(ba)[:20].tolist())
    return {
        "regime": reg.name, "description": reg.description, "config": reg.config,
        "n_modes": int(plant.n_modes), "n_candidate_elements": int(cands.element.size),
        "frequencies_hz": (plant.omega / (2 * np.pi)).tolist(), "mode_types": types,
        "mode_numbers": (mode_index + 1).tolist(),
        "J_open": float(res.J_open), "J_best": float(J), "J_best_over_open": float(J / res.J_open),
        "best": best, "approx_best": ev["approx_best"],
        "same_element": bool(ev["same_element"]), "mirror_pair": bool(ev["mirror_pair"]),
        "theta_difference_deg": float(ev["theta_difference_deg"]),
        "validity_28": float(best["validity"]),
        "validity_125": float(validity_spacing(plant, row)),
        "top20_overlap": len(top_e & top_a),
        "table2": {"m_exact": m_ex.tolist(), "m_approx": m_ap.tolist(),
                   "error": ((m_ap - m_ex) / m_ex).tolist(),
                   "largest_offdiag": {"modes": [int(i_off[0]) + 1, int(i_off[1]) + 1],
                                       "value": float(Md[i_off]),
                                       "correlation": float(corr[i_off])}},
        "gramian": {"eig_exact": lam.tolist(), "eig_33": lam33.tolist(),
                    "max_rel_error_33": float(np.max(np.abs(lam33 / lam - 1))),
                    "obs_best": {"element": int(cands.element_id[e_obs]),
                                 "surface": cands.surfaces[int(so_obs[e_obs])],
                                 "theta_deg": float(th[to_obs[e_obs]]),
                                 "region": str(cands.region[e_obs])},
                    "obs_best_J_over_best": float(J_obs / J)},
        "fig7": {"theta_deg": th.tolist(), "J_exact": J_th.tolist(), "J_approx": Ja_th.tolist(),
                 "bad_orientations_exact": _peaks_deg(th, J_th),
                 "bad_orientations_approx": _peaks_deg(th, Ja_th),
                 "max_over_min_exact": float(J_th.max() / J_th.min()),
                 "theta_opt_exact": float(th[np.argmin(J_th)]),
                 "theta_opt_approx": float(th[np.argmin(Ja_th)]),
                 "max_rel_difference": float(np.max(np.abs(Ja_th / J_th - 1)))},
        "row_at_best": row.tolist(),
        "requirement": {"strain_per_nm": spn.tolist(), "hardest_mode": int(mode_index[hard]) + 1,
                        "hardest_mode_type": types[hard],
                        "nanostrain_per_nm": float(spn[hard] * 1e9)},
        "materials": res.summary["materials"],
    }
