"""The synthesis stage on the small design: two independent library routes to the
H2-optimal controller (Riccati h2syn vs the LQG of the same plant) agree, and the
results folder carries a controller that MATLAB/scipy can load."""

from __future__ import annotations

import json

import numpy as np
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
    # the PES sigma from the integrated spectrum agrees with the H2 value (trapezoid rule
    # on 600 log-spaced points up to 0.999 Nyquist: within 2 %)
    assert np.isclose(h2["pes_sigma_psd_nm"], h2["pes_sigma_nm"], rtol=0.02)


def test_app_controller_files(small_run):
    d, _ = small_run
    m = scipy.io.loadmat(d / "res" / "controller.mat")
    cj = json.loads((d / "res" / "controller.json").read_text())
    assert np.allclose(m["A"], np.array(cj["A"])) and np.allclose(m["D"], np.array(cj["D"]))
    assert float(m["Ts"][0, 0]) == cj["dt"] == 1 / 25e3
    n = m["A"].shape[0]
    assert m["B"].shape == (n, len(cj["inputs"])) and m["C"].shape == (len(cj["outputs"]), n)
    assert cj["inputs"][0] == "pes_meas" and cj["outputs"] == ["u_vcm"]


def test_app_synth_command_is_the_synthesis_stage(small_run, tmp_path):
    """``flexgage synth`` on the run's modal data and gage, with the design's options,
    writes byte-identical controller files and figures (one synthesis entry, one writer)."""
    from flexgage.cli import main

    d, res = small_run
    out = d / "res"
    g = res.values["placement"].chosen[0]
    assert main(["-q", "synth", str(out / "modal.npz"), "--gage",
                 f"{g['element']}:{g['surface']}:{g['theta_deg']:g}", "--dpi", "60",
                 "--out", str(tmp_path / "s")]) == 0
    for name in ("controller.mat", "controller.json", "synthesis.json"):
        assert (tmp_path / "s" / name).read_bytes() == (out / name).read_bytes(), name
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
    from flexgage.stages.synthesis import _perturbed, _plant

    d, res = small_run
    sv = res.values["synthesis"]
    rows = sv.figures["perturbed_resonances"]
    assert [r["scale"] for r in rows] == [0.75, 1.5]
    for r in rows:
        assert isinstance(r["stable"], bool) and "spectral_radius" in r
        assert (r["pes_sigma_nm"] is not None) == r["stable"] == (r["spectral_radius"] < 1)
    html = (d / "res" / "report.html").read_text()
    assert "every resonance at 75 % of its frequency" in html
    spec = dict(sv.info["inputs"], sample_rate_hz=0.0)
    modal = load_modal(d / "res" / "modal.npz")
    gages = res.values["placement"].chosen
    P, _, _ = _plant(spec, modal, gages)
    P2, _, _ = _plant(spec, modal, gages, resonance_scale=1.3)
    e1, e2 = (np.sort_complex(np.linalg.eigvals(np.asarray(p.A))) for p in (P, P2))
    assert np.allclose(e2, 1.3 * e1, rtol=1e-9, atol=1e-9 * np.abs(e1).max())
    nominal = _perturbed(dict(sv.info["inputs"]), modal, gages, sv.system("K"), 1.0)
    assert nominal["stable"]
    assert np.isclose(nominal["pes_sigma_nm"], sv.figures["pes_sigma_nm"], rtol=1e-9)
