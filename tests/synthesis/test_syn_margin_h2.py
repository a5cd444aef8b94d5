"""synthesis.margin_h2: the margin-constrained H2 recipe on Chen's VCM plant (6.4), PES only,
at 25 kHz. The sweep margins agree with the refined ones of loop_margins; targets the optimum
meets return it unchanged; targets no design of the search can meet are reported as missed,
never passed silently; the loop-transfer-recovery plant only adds inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synthesis import h2norm, h2syn, loop_margins
from synthesis.h2 import closed_loop
from synthesis.margin_h2 import MarginTargets, grid_margins, loop_response, ltr_plant, margin_h2
from synthesis.plant import VCM, discretize, vcm_plant


@pytest.fixture(scope="module")
def chen():
    P, info = vcm_plant(vcm=VCM(weight=1e-6, disturbance=1e-8), pes_noise=(1e-9) ** 2 / 25e3)
    return discretize(P, info, 25e3)


def _solve(P):
    return h2syn(P, 1, 1)[0]


def _score(P):
    def score(K):
        return 3 * h2norm(closed_loop(P, K, 1, 1)[0, :])  # the PES row
    return score


F_HZ = np.logspace(1, np.log10(12500 * 0.999), 600)


def test_grid_margins_agree_with_loop_margins(chen):
    P, info = chen
    K = _solve(P)
    G = info.loop_plant(P)
    from synthesis.margin_h2 import _fr

    w = 2 * np.pi * F_HZ
    Ls, S = loop_response(_fr(G, w), _fr(K, w), 0)
    g = grid_margins(Ls[0], S, F_HZ)
    m = loop_margins(G, K)[0]
    # 600 log points from 10 Hz to Nyquist (1.2 % spacing), crossings interpolated linearly
    assert g["phase_margin_deg"] == pytest.approx(abs(m.phase_margin_deg), abs=0.2)
    assert g["gain_margin_db"] == pytest.approx(abs(m.gain_margin_db), abs=0.05)
    assert g["disk_alpha"] == pytest.approx(m.disk_alpha, rel=5e-3)
    assert g["crossover_hz"] == pytest.approx(m.gain_crossover_hz, rel=5e-3)


def test_optimum_kept_when_it_meets_the_targets(chen):
    P, info = chen
    easy = MarginTargets(phase_margin_deg=1, gain_margin_db=0.5, max_sensitivity_db=30,
                         disk_alpha=0.01)
    K, rec = margin_h2(P, 1, 1, _solve, _score(P), F_HZ, y_index=0, targets=easy)
    assert rec["recipe"] == "optimum" and rec["met"] and len(rec["steps"]) == 1
    K0 = _solve(P)
    assert np.allclose(np.asarray(K.D), np.asarray(K0.D)) and K.nstates == K0.nstates
    assert rec["optimum_score"] == pytest.approx(_score(P)(K0), rel=1e-12)


def test_targets_that_cannot_be_met_are_reported(chen):
    P, info = chen
    hard = MarginTargets(phase_margin_deg=89.0, gain_margin_db=40.0)
    K, rec = margin_h2(P, 1, 1, _solve, _score(P), F_HZ, y_index=0, targets=hard, max_up=2,
                       bisections=0)
    assert rec["recipe"] == "ltr" and rec["met"] is False
    assert any("phase margin" in v for v in rec["violations"])
    assert len(rec["steps"]) == 4  # optimum, s = 1, 2, 4
    # the design returned has the fewest violated targets of those tried
    assert len(rec["violations"]) == min(len(st["violations"]) for st in rec["steps"])
    m = loop_margins(info.loop_plant(P), K)[0]
    assert hard.violations({"phase_margin_deg": abs(m.phase_margin_deg),
                            "gain_margin_db": abs(m.gain_margin_db), "disk_alpha": m.disk_alpha,
                            "max_sensitivity_db": 0.0})


def test_search_meets_usual_targets_at_a_stated_price(chen):
    """The H2 optimum of this plant misses PM 45° and the recipe finds a design that meets it
    (verified by loop_margins); the record's score of the chosen design is its score."""
    P, info = chen
    t = MarginTargets(phase_margin_deg=45.0)
    K0 = _solve(P)
    m0 = loop_margins(info.loop_plant(P), K0)[0]
    assert abs(m0.phase_margin_deg) < 45
    K, rec = margin_h2(P, 1, 1, _solve, _score(P), F_HZ, y_index=0, targets=t)
    assert rec["met"] and rec["recipe"] == "ltr"
    m = loop_margins(info.loop_plant(P), K)[0]
    assert abs(m.phase_margin_deg) >= 45 - 0.2
    chosen = [st for st in rec["steps"] if st["effort_scale"] == rec["effort_scale"] and st["ltr"]]
    assert chosen and chosen[0]["score"] == pytest.approx(_score(P)(K), rel=1e-12)
    assert math.isfinite(rec["shape_hz"]) and rec["shape_hz"] > 0


def test_ltr_plant_only_adds_inputs(chen):
    P, info = chen
    Pd = ltr_plant(P, 1, 1, variance=4.0)
    assert list(Pd.input_labels) == ["d_vcm", "n_pes", "w_ltr", "u_vcm"]
    B, Bd = np.asarray(P.B), np.asarray(Pd.B)
    assert np.allclose(Bd[:, 2], 2.0 * B[:, 2]) and np.allclose(Bd[:, [0, 1, 3]], B)
    assert np.allclose(np.asarray(Pd.A), np.asarray(P.A))


def test_extra_requirements_join_the_targets(chen):
    """``extra`` (here: closed-loop stability with the VCM gain × 4, which the H2 optimum
    and the first recovered designs lack) is a target like the margins: the design returned
    meets it, verified on the perturbed closed loop."""
    P, info = chen
    import control as ct

    B = np.array(P.B, float)
    B[:, -1] *= 4.0
    P4 = ct.ss(P.A, B, P.C, P.D, P.dt)

    def stable_x4(K):
        A = np.asarray(closed_loop(P4, K, 1, 1).A)
        return [] if np.max(np.abs(np.linalg.eigvals(A))) < 1 else ["unstable at VCM gain x 4"]

    K0 = _solve(P)
    assert stable_x4(K0)  # the optimum fails it
    K, rec = margin_h2(P, 1, 1, _solve, _score(P), F_HZ, y_index=0, extra=stable_x4)
    assert rec["met"] and not stable_x4(K)
    assert any("VCM gain x 4" in v for st in rec["steps"] for v in st["violations"])
