"""``flexgage synth`` end to end on synthetic modal data, and its one-line errors."""

import json

import pytest

from fem import save_modal
from flexgage.cli import main
from synthesis import load_mat
from synthesis.synthetic import synthetic_modal


@pytest.fixture(scope="module")
def modal_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("modal")
    return str(save_modal(synthetic_modal(n_modes=2, n_elements=8), d / "modal.npz"))


def test_synth_hinf_discrete_end_to_end(modal_file, tmp_path):
    out = tmp_path / "out"
    rc = main(["-q", "synth", modal_file, "--gage", "3:top:30", "--method", "hinf", "--rate", "50000",
               "--out", str(out)])
    assert rc == 0
    rep = json.loads((out / "synthesis.json").read_text())
    assert rep["method"] == "hinf" and rep["closed_loop_stable"] is True
    assert rep["plant"]["gages"] == ["gage_3_top_30"]
    assert 0 < rep["pes_3sigma_nm"] == pytest.approx(3 * rep["pes_sigma_nm"])
    # the integrated PES spectrum agrees with the H2 value of the same loop (trapezoid rule)
    assert rep["pes_sigma_psd_nm"] == pytest.approx(rep["pes_sigma_stochastic_nm"], rel=0.02)
    assert rep["margins"][0]["loop"] == "u_vcm"
    for f in ("controller.mat", "controller.json", "bode.png", "sensitivity.png", "pes.png",
              "manifest.json"):
        assert (out / f).is_file()
    K = load_mat(out / "controller.mat")
    assert K.dt == pytest.approx(2e-5)
    assert K.input_labels == ["pes_meas", "gage_3_top_30"] and K.output_labels == ["u_vcm"]


def test_synth_lqg_equals_h2_continuous(modal_file, tmp_path):
    reps = []
    for m in ("lqg", "h2"):
        out = tmp_path / m
        assert main(["-q", "synth", modal_file, "--method", m, "--rate", "0", "--out", str(out)]) == 0
        reps.append(json.loads((out / "synthesis.json").read_text()))
    assert reps[0]["pes_sigma_nm"] == pytest.approx(reps[1]["pes_sigma_nm"], rel=1e-6)


def test_synth_errors(modal_file, tmp_path, capsys):
    assert main(["synth", modal_file, "--gage", "77:top:0", "--out", str(tmp_path / "x")]) == 2
    assert "element 77" in capsys.readouterr().err
    assert main(["synth", modal_file, "--method", "magic", "--out", str(tmp_path / "x")]) == 2
    assert "magic" in capsys.readouterr().err
    assert main(["synth", str(tmp_path / "none.npz"), "--out", str(tmp_path / "x")]) == 2


def test_synth_periodic_end_to_end(modal_file, tmp_path, capsys):
    """--method periodic: multi-rate guaranteed-cost design (PES at half the 50 kHz rate)."""
    from scipy.io import loadmat

    out = tmp_path / "per"
    rc = main(["-q", "synth", modal_file, "--gage", "3:top:30", "--method", "periodic",
               "--uncertain-modes", "1", "--samples", "50", "--out", str(out)])
    assert rc == 0
    rep = json.loads((out / "synthesis.json").read_text())
    assert rep["method"] == "periodic" and rep["period"] == 2
    g, nom, worst = rep["guaranteed"]["pes"], rep["nominal"]["pes"], rep["worst_case"]["pes"]
    # Conway & Horowitz: the guaranteed bound is never below the sampled worst case (tolerance:
    # the LMI solver's relative accuracy), which is never below the nominal cost
    assert g >= worst * (1 - 1e-6) and worst >= nom * (1 - 1e-9) and nom > 0
    assert rep["closed_loop_stable"] is True and rep["pes_sigma_nm"] == nom
    # the design run's range continuation: every step's guaranteed cost, the last one's is the
    # design's (plant rebuilt per range: the half range certifies a smaller bound)
    steps = rep["continuation"]
    assert [s["fraction"] for s in steps] == [0.5, 1.0] and all(s["certified"] for s in steps)
    assert [s["freq_uncertainty"] for s in steps] == pytest.approx([0.01, 0.02])
    assert steps[-1]["guaranteed"] == rep["guaranteed"] and rep["certified_fraction"] == 1.0
    assert steps[0]["total"] <= steps[1]["total"] * (1 + 1e-6)
    from flexgage.stages.synthesis import SynthesisValue, _section
    sec = _section(SynthesisValue({}, {"method": "periodic", "dt": 2e-5, "periodic": True,
                                       "figures": rep, "inputs": {}, "plant": rep["plant"]}))
    row = dict(sec["controller"]["rows"])["guaranteed pes (nm) along the range continuation"]
    assert row == f"±1 %: {steps[0]['guaranteed']['pes']:.4g}; ±2 %: {g:.4g}"
    mat = loadmat(out / "controller.mat")
    n = rep["controller_states"]
    assert mat["A"].shape == (n, n, 2) and float(mat["Ts"].squeeze()) == pytest.approx(2e-5)
    assert int(mat["N"].squeeze()) == 2
    ctrl = json.loads((out / "controller.json").read_text())
    assert ctrl["period"] == 2 and len(ctrl["A"]) == 2 and ctrl["inputs"][0] == "pes_meas"
    assert main(["synth", modal_file, "--method", "periodic", "--gage", "3:top:30",
                 "--gage", "4:top:0", "--out", str(tmp_path / "y")]) == 2
    assert "at most one --gage" in capsys.readouterr().err


def test_synth_margin_targets_options(modal_file, tmp_path):
    """The margin targets are options of ``flexgage synth`` (the design keys): targets no
    design of the recipe can meet are reported as missed in synthesis.json — the command
    still writes its controller, never a silent pass — and ``--margin-design none`` is the
    plain H2 optimum, whose 3σ the recipe records."""
    out = tmp_path / "hard"
    assert main(["-q", "synth", modal_file, "--gage", "3:top:30", "--min-phase-margin", "89",
                 "--min-gain-margin", "40", "--out", str(out)]) == 0
    rep = json.loads((out / "synthesis.json").read_text())
    mt = rep["margin_targets"]
    assert mt["phase_margin_deg"] == 89 and mt["gain_margin_db"] == 40 and mt["met"] is False
    assert any(v.startswith("phase margin") for v in mt["violations"])
    assert rep["margin_design"]["recipe"] == "ltr" and rep["margin_design"]["met_by_sweep"] is False
    opt = tmp_path / "none"
    assert main(["-q", "synth", modal_file, "--gage", "3:top:30", "--margin-design", "none",
                 "--out", str(opt)]) == 0
    rep0 = json.loads((opt / "synthesis.json").read_text())
    assert "margin_design" not in rep0 and "margin_targets" in rep0
    assert rep["margin_design"]["optimum_pes_3sigma_nm"] == pytest.approx(rep0["pes_3sigma_nm"], rel=1e-9)
