"""The synthesis stage on the small design: two independent library routes to the
H2-optimal controller (Riccati h2syn vs the LQG of the same plant) agree, and the
results folder carries a controller that MATLAB/scipy can load."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.io

from app_fixtures import SMALL, small_copy, small_run  # noqa: F401
from flexgage.design import load_design
from flexgage.pipeline import run_design


def test_app_lqg_equals_h2(small_run, small_copy):
    d = small_copy
    h2 = json.loads((d / "res" / "synthesis.json").read_text())
    assert h2["method"] == "h2"
    (d / "lqg.toml").write_text(SMALL + '[synthesis]\nmethod = "lqg"\n')
    res = run_design(load_design(d / "lqg.toml"), d / "res", quiet=True)
    st = {r.name: r.status for r in res.records}
    assert st["modes"] == "cached" and st["placement"] == "cached" and st["synthesis"] == "ran"
    lqg = json.loads((d / "res" / "synthesis.json").read_text())
    # Discrete H2 output feedback (current-estimator form) = LQG with QN = I, RN = D21 D21',
    # Q = C1'C1, R = D12'D12 on the same generalized plant; both come from Riccati
    # solutions, so they agree to solver accuracy (1e-6 relative leaves room for the
    # Riccati residual of a 16-state plant with strongly scaled signals).
    assert np.isclose(lqg["pes_sigma_nm"], h2["pes_sigma_nm"], rtol=1e-6), (lqg, h2)
    # the stochastic PES sigma from the integrated spectrum agrees with the H2 value
    # (trapezoid rule on 600 log-spaced points from 10 Hz to 0.999 Nyquist: within 2 %)
    assert np.isclose(h2["pes_sigma_psd_nm"], h2["pes_sigma_stochastic_nm"], rtol=0.02)


def test_app_controller_files(small_run):
    d, _ = small_run
    m = scipy.io.loadmat(d / "res" / "controller.mat")
    cj = json.loads((d / "res" / "controller.json").read_text())
    assert np.allclose(m["A"], np.array(cj["A"])) and np.allclose(m["D"], np.array(cj["D"]))
    assert float(m["Ts"][0, 0]) == cj["dt"] == 1 / 25e3
    n = m["A"].shape[0]
    assert m["B"].shape == (n, len(cj["inputs"])) and m["C"].shape == (len(cj["outputs"]), n)
    assert cj["inputs"][0] == "pes_meas" and cj["outputs"] == ["u_vcm"]


def _without_comparison(d: dict) -> dict:
    """``d`` without what only a run with a placement map has (the gage comparison)."""
    from flexgage.stages.synthesis_loop import CASES

    drop = {"gage_comparison"} | {k for k in d if any(f"_{c}_" in k for c in CASES)}
    return {k: (_without_comparison(v) if k == "figures" else v) for k, v in d.items()
            if k not in drop}


def test_app_synth_command_is_the_synthesis_stage(small_run, tmp_path):
    """``flexgage synth`` on the run's modal data and gage, with the design's options,
    writes byte-identical controller files and figures (one synthesis entry, one writer);
    its figures are the run's but the gage comparison, which needs the placement map (the
    no-gage reference is designed by both)."""
    from flexgage.cli import main

    d, res = small_run
    out = d / "res"
    g = res.values["placement"].chosen[0]
    assert main(["-q", "synth", str(out / "modal.npz"), "--gage",
                 f"{g['element']}:{g['surface']}:{g['theta_deg']:g}", "--dpi", "60",
                 "--out", str(tmp_path / "s")]) == 0
    assert (tmp_path / "s" / "controller.mat").read_bytes() == (out / "controller.mat").read_bytes()
    for name in ("controller.json", "synthesis.json"):
        a, b = (json.loads((p / name).read_text()) for p in (tmp_path / "s", out))
        assert "gage_comparison" in b.get("figures", b) and "gage_comparison" not in a.get("figures", a)
        assert a == _without_comparison(b), name
    for name in ("bode", "sensitivity", "pes"):
        assert (tmp_path / "s" / f"{name}.png").read_bytes() == \
            (out / "figures" / f"{name}.png").read_bytes(), name


def test_app_shifted_resonances(small_run):
    """Chen et al.'s robustness check (sec. 6.3, Fig. 6.4): the nominal controller on plants
    whose resonances are at 75 % and 150 % of their frequency, in synthesis.json and the
    report. The shifted plant's poles are exactly the nominal ones times the factor (every
    pole of the plant is a resonance or the VCM's double integrator), and the factor 1
    reproduces the nominal PES σ through the other closed-loop route (lft vs h2syn)."""
    from fem import load_modal
    from flexgage.stages.synthesis import _perturbed
    from flexgage.stages.synthesis_loop import plant

    d, res = small_run
    sv = res.values["synthesis"]
    rows = sv.figures["perturbed_resonances"]
    assert [r["scale"] for r in rows] == [0.75, 1.5]
    for r in rows:
        assert isinstance(r["stable"], bool) and "spectral_radius" in r
        assert (r["pes_sigma_nm"] is not None) == r["stable"] == (r["spectral_radius"] < 1)
    html = (d / "res" / "report.html").read_text()
    assert "every resonance at 75 % of its frequency" in html
    # (the white disturbance model: the drive model's RV filter is not a resonance)
    spec = dict(sv.info["inputs"], sample_rate_hz=0.0, disturbance_model="white",
                windage=1e-13, vcm_disturbance=1e-8)
    modal = load_modal(d / "res" / "modal.npz")
    gages = res.values["placement"].chosen
    P, _, _ = plant(spec, modal, gages)
    P2, _, _ = plant(spec, modal, gages, resonance_scale=1.3)
    e1, e2 = (np.sort_complex(np.linalg.eigvals(np.asarray(p.A))) for p in (P, P2))
    assert np.allclose(e2, 1.3 * e1, rtol=1e-9, atol=1e-9 * np.abs(e1).max())
    nominal = _perturbed(dict(sv.info["inputs"]), modal, gages, sv.system("K"), 1.0)
    assert nominal["stable"]
    assert np.isclose(nominal["pes_sigma_nm"], sv.figures["pes_sigma_nm"], rtol=1e-9)


def _freq_response_schur(A, B, C, D, theta) -> np.ndarray:
    """Frequency response (len(theta), p, m) of the discrete system (A, B, C, D) at
    ``z = e^{jθ}``: ``C (zI − A)⁻¹ B + D`` by one complex Schur form ``A = Z T Zᴴ`` of the
    diagonally balanced A and a back substitution in ``(zI − T) X = Zᴴ B`` vectorized over
    every z (O(n²) per point instead of a dense O(n³) solve per point). Shares nothing with
    the stage's Gramians or flexgage's frequency responses. Without the balancing the Schur
    route was 3e-5 off in σ² on the small design's loops (|A| spans 1e9); balanced it agrees
    with the dense solve per point within 5e-8 in σ² (2^12 points, all three loops)."""
    import scipy.linalg as sla

    _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)  # SI states span decades:
    A, B, C = A / sc[:, None] * sc[None, :], B / sc[:, None], C * sc[None, :]  # balanced first
    T, Z = sla.schur(A, output="complex")
    Bt, Ct = Z.conj().T @ B, C @ Z
    z = np.exp(1j * np.asarray(theta, float))
    n, nz, m = A.shape[0], z.size, B.shape[1]
    X = np.empty((n, nz, m), complex)
    for i in range(n - 1, -1, -1):  # row i: (z − T_ii) X_i = (Zᴴ B)_i + Σ_{j>i} T_ij X_j
        r = Bt[i][None, :] + (T[i, i + 1:] @ X[i + 1:].reshape(n - i - 1, nz * m)).reshape(nz, m)
        X[i] = r / (z - T[i, i])[:, None]
    return np.einsum("pn,nzm->zpm", Ct, X) + D[None]


def _pes_3sigma_by_spectrum(P, info, K) -> float:
    """PES 3σ of the loop (P, K) evaluated independently of the stage's H2 Gramians and
    harmonic routine: the stochastic variance as the integral of the PES spectrum over
    [0, π] on a uniform grid of 2^16 points (σ² = (1/π) ∫ Σ_j |T_j(e^{jθ})|² dθ for unit
    variance inputs), the RRO as Σ_k |T_runout(e^{jω_k dt})|² a_k² / 2; the responses by
    :func:`_freq_response_schur` (a dense solve per point took 19 of the test's 21 s)."""
    from synthesis.h2 import closed_loop
    from synthesis.hdd.drive import rro

    CL = closed_loop(P, K, info.nmeas, info.ncon)
    ins, io = list(CL.input_labels), list(CL.output_labels).index("pes")
    stoch = [ins.index(n) for n in info.inputs["disturbance"] + info.inputs["noise"]]
    A, B, C, D = (np.asarray(x, float) for x in (CL.A, CL.B, CL.C, CL.D))
    theta = np.linspace(0.0, np.pi, 2**16 + 1)
    T = _freq_response_schur(A, B[:, stoch], C[io:io + 1], D[io:io + 1][:, stoch], theta)
    s2 = np.trapezoid(np.sum(np.abs(T[:, 0, :]) ** 2, axis=1), theta) / np.pi
    f, a = rro()
    j = ins.index("runout")
    R = _freq_response_schur(A, B[:, j:j + 1], C[io:io + 1], D[io:io + 1, j:j + 1],
                             2 * np.pi * f * CL.dt)
    return 3.0 * float(np.sqrt(s2 + np.sum(np.abs(R[:, 0, 0]) ** 2 * a**2) / 2.0)) * 1e9


def test_app_gage_worth(small_run):
    """The default run designs the loop three times — no gage, the map's best gage, a poor
    gage (the worst-ranked element that still observes every mode) — and reports each one's
    bandwidth, margins, |S| peak and PES 3σ under the documented summary keys. Every 3σ is
    re-evaluated by an independent route (the integrated PES spectrum plus the RRO through
    the loop at its harmonics): within 0.5 % (the trapezoid rule on 2^16 points resolves the
    ζ = 0.02 resonances), and the ranking of the map holds in closed loop as computed:
    best < poor <= none (on the small design: 9.78, 10.127, 10.129 nm for the H2 optimum;
    every loop is the margin-constrained design, whose recipe the test repeats)."""
    from flexgage.stages.synthesis_loop import CASES, SUMMARY_KEYS, design, frequency_grid, plant
    from flexgage.study.columns import synthesis_fragment
    from fem import load_modal

    d, res = small_run
    sv = res.values["synthesis"]
    f = sv.figures
    for key in SUMMARY_KEYS:
        for case in CASES:
            assert isinstance(f[key.format(case=case)], float), key.format(case=case)
    rows = {r["case"]: r for r in f["gage_comparison"]}
    pl = res.values["placement"]
    best, poor = pl.best[0], rows["poor_gage"]["map"]
    assert rows["best_gage"]["gages"] == [f"{best['element']}:{best['surface']}:{best['theta_deg']:g}"]
    assert poor["rank"] > 0.5 * poor["of"] and poor["cost"] > best[pl.summary["rank_by"]]
    spec = sv.info["inputs"]
    modal = load_modal(d / "res" / "modal.npz")
    indep = {}
    for case, gages in (("no_gage", []), ("best_gage", [best]), ("poor_gage", [poor])):
        P, info, _ = plant(spec, modal, gages, runout=True)
        K = sv.system("K") if case == "best_gage" else design(
            spec["method"], P, info, spec, frequency_grid(P.dt))[0]
        indep[case] = _pes_3sigma_by_spectrum(P, info, K)
        assert indep[case] == pytest.approx(f[f"pes_3sigma_{case}_nm"], rel=5e-3), case
        r = rows[case]
        assert r["pes_3sigma_nm"] == f[f"pes_3sigma_{case}_nm"]
        assert math.sqrt(sum(v * v for v in r["pes_budget_nm"].values())) * 3 == pytest.approx(
            r["pes_3sigma_nm"], rel=1e-12)
    assert indep["best_gage"] < indep["poor_gage"] <= indep["no_gage"] * (1 + 1e-6)
    assert f["pes_3sigma_best_gage_nm"] == f["pes_3sigma_nm"]  # the main design is the best gage's
    # the report shows the table; the study table carries the summary keys
    html = (d / "res" / "report.html").read_text()
    assert "The gage's worth in closed loop" in html and f"element {poor['element']}" in html
    frag = synthesis_fragment(json.loads((d / "res" / "synthesis.json").read_text()))
    assert frag["pes_3sigma_poor_gage_nm"] == f["pes_3sigma_poor_gage_nm"]


def test_app_gage_worth_poor_gage_that_cannot_be_designed(small_run, tmp_path, monkeypatch):
    """A comparison loop the library cannot design does not fail the run: that row says why
    ("not designed: ..." in the report), its summary keys are None, and the run's own design
    (the best gage's) completes. The refusal is injected for the poor gage's plant: the real
    case that found this (``criteria = ["lqg_exact"]``, whose poor gage is the map's worst
    element) is designed since the channel-scaling fix, see
    tests/synthesis/test_syn_units.py::test_h2syn_measurement_that_sees_almost_nothing."""
    import flexgage.stages.synthesis_loop as loop
    from synthesis.errors import SynthesisError

    real_plant = loop.plant

    def plant(spec, modal, gages, **kw):
        if any("rule" in g for g in gages):  # the poor gage's dict carries the map's rule
            raise SynthesisError("discrete H2 filter Riccati (Chen 4.86): refused (injected)")
        return real_plant(spec, modal, gages, **kw)

    monkeypatch.setattr(loop, "plant", plant)
    # mesh, modes and placement from a copy of the small run's cache; the synthesis stage (and
    # the report) computed here, with the injected refusal
    import shutil

    shutil.copytree(small_run[0] / "res" / ".flexgage-cache", tmp_path / "cache", ignore=lambda _, names: [
        n for n in names if n.startswith(("synthesis-", "report-"))])
    (tmp_path / "d.toml").write_text(SMALL)
    res = run_design(load_design(tmp_path / "d.toml"), tmp_path / "res", quiet=True,
                     cache_dir=tmp_path / "cache")
    st = {r.name: r.status for r in res.records}
    assert st["placement"] == "cached" and st["synthesis"] == "ran", st
    f = res.values["synthesis"].figures
    rows = {r["case"]: r for r in f["gage_comparison"]}
    assert "Riccati" in rows["poor_gage"]["error"] and "pes_3sigma_nm" not in rows["poor_gage"]
    assert f["pes_3sigma_poor_gage_nm"] is None and f["phase_margin_poor_gage_deg"] is None
    assert isinstance(f["pes_3sigma_best_gage_nm"], float) and f["pes_3sigma_nm"] == f["pes_3sigma_best_gage_nm"]
    assert isinstance(f["pes_3sigma_no_gage_nm"], float)
    assert "not designed: discrete H2 filter Riccati" in (tmp_path / "res" / "report.html").read_text()


def _independent_margins(P, info, K) -> dict:
    """Margins of the loop (P, K) by a route that shares nothing with the stage's: closed-loop
    eigenvalues (numpy) for stability, and a dense sweep — 2^13 log points from 1 Hz to
    Nyquist, one scipy.linalg.solve of ``(zI - A) X = B`` per point for the plant and the
    controller — of the loop broken at the VCM input ``L = -K G`` for the classical margins
    (``|L| = 1`` and ``Im L = 0, Re L < 0`` crossings at the nearest grid point), the symmetric
    disk margin ``1/max|1/(1+L) - 1/2|`` and the PES sensitivity ``[(I - G K)^{-1}]_pes``
    (the state-space data diagonally balanced first)."""
    import scipy.linalg as sla
    from synthesis.h2 import closed_loop

    CL = closed_loop(info.synthesis_plant(P), K, info.nmeas, info.ncon)
    stable = bool(np.max(np.abs(np.linalg.eigvals(np.asarray(CL.A)))) < 1)
    G = info.loop_plant(P)
    dt = float(P.dt)
    z = np.exp(2j * np.pi * np.logspace(0, np.log10(0.5 / dt), 2**13) * dt)

    def fr(sys):
        A, B, C, D = (np.asarray(x, float) for x in (sys.A, sys.B, sys.C, sys.D))
        _, (sc, _) = sla.matrix_balance(A, permute=False, separate=True)  # SI states span
        A, B, C = A / sc[:, None] * sc[None, :], B / sc[:, None], C * sc[None, :]  # decades
        eye = np.eye(A.shape[0])
        return np.array([C @ sla.solve(zk * eye - A, B) + D for zk in z])

    Gf, Kf = fr(G), fr(K)
    L = -(Kf @ Gf)[:, 0, 0]
    iy = list(info.outputs["measurement"]).index("pes_meas")
    S = np.linalg.inv(np.eye(Gf.shape[1])[None] - Gf @ Kf)[:, iy, iy]
    gc = np.flatnonzero(np.diff(np.sign(np.abs(L) - 1.0)))
    pm = min(180.0 - abs(np.degrees(np.angle(L[k]))) for k in gc)
    pc = [k for k in np.flatnonzero(np.diff(np.sign(L.imag))) if L[k].real < 0]
    gm = min(abs(20 * np.log10(abs(L[k]))) for k in pc) if pc else np.inf
    return {"stable": stable, "phase_margin_deg": pm, "gain_margin_db": gm,
            "disk_alpha": 1.0 / np.max(np.abs(1.0 / (1.0 + L) - 0.5)),
            "max_sensitivity_db": 20 * np.log10(np.max(np.abs(S)))}


def test_app_margin_targets_verified_independently(small_run):
    """The default design (margin_design = "ltr") meets the track-following targets — PM ≥
    30°, GM ≥ 6 dB, |S| ≤ 8 dB, disk α ≥ 0.5 — as verified by closed-loop eigenvalues and a
    dense scipy sweep of L(e^{jωT}) (:func:`_independent_margins`; grid tolerance 0.5° /
    0.1 dB against the stage's refined crossings). The unconstrained H2 optimum of the same
    loop (margin_design = "none", the default before) fails them: PM ≈ 16°, |S| ≈ 11.7 dB."""
    from fem import load_modal
    from flexgage.stages.synthesis_loop import design, frequency_grid, plant

    d, res = small_run
    sv = res.values["synthesis"]
    f = sv.figures
    assert f["margin_targets"]["met"] and not f["margin_targets"]["violations"]
    md = f["margin_design"]
    assert md["recipe"] == "ltr" and md["met_by_sweep"]
    # the gage's shaping: the default and the guard's 100 x stronger one were both tried
    gains = {st["gage_shape_gain"] for st in md["steps"] if st["ltr"]}
    assert gains == {md["gage_shape_gain"], 100 * md["gage_shape_gain"]}
    assert md["chosen_gage_shape_gain"] in gains
    rows = {r["case"]: r for r in f["gage_comparison"]}
    assert all(r["targets_met"] for r in rows.values()), rows
    spec = sv.info["inputs"]
    modal = load_modal(d / "res" / "modal.npz")
    P, info, _ = plant(spec, modal, res.values["placement"].chosen, runout=True)
    m = _independent_margins(P, info, sv.system("K"))
    assert m["stable"]
    assert m["phase_margin_deg"] >= 30 - 0.5 and m["gain_margin_db"] >= 6 - 0.1
    assert m["max_sensitivity_db"] <= 8 + 0.1 and m["disk_alpha"] >= 0.5 - 0.005
    vcm = f["margins"][0]
    assert vcm["loop"] == "u_vcm"
    assert m["phase_margin_deg"] == pytest.approx(vcm["phase_margin_deg"], abs=0.5)
    assert m["gain_margin_db"] == pytest.approx(abs(vcm["gain_margin_db"]), abs=0.1)
    assert m["max_sensitivity_db"] == pytest.approx(f["max_sensitivity_db"], abs=0.1)
    # the 3σ price of the margins is stated and is the unconstrained optimum's
    K0 = design(spec["method"], P, info, dict(spec, margin_design="none"), frequency_grid(P.dt))[0]
    m0 = _independent_margins(P, info, K0)
    assert m0["stable"] and m0["phase_margin_deg"] < 25 and m0["max_sensitivity_db"] > 10
    from flexgage.stages.synthesis_loop import pes_3sigma_nm

    assert f["margin_design"]["optimum_pes_3sigma_nm"] == pytest.approx(
        pes_3sigma_nm(P, info, K0), rel=1e-9)
    html = (d / "res" / "report.html").read_text()
    assert "margin targets (PM ≥ 30°, GM ≥ 6 dB, |S| ≤ 8 dB, disk α ≥ 0.5)" in html
    assert "loop-transfer recovery at the VCM input" in html
