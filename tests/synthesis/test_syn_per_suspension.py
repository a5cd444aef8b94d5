"""Periodic guaranteed-cost track following on the project's own (bundled default) suspension.

Regression for issue 6: on the real suspension modal data every LMI step used to stop with
a Clarabel numerical error (reported as "no robustly stabilizing controller found") because
the physical states span ~20 decades; :func:`track_following_plant` now rescales states,
measurements and controls exactly (closed-loop RMS of the periodic H2 design) and the
balancing covariances get an eigenvalue floor.
"""

import json

import numpy as np
import pytest

from synthesis.periodic import track_following_from_modal, track_following_plant
from synthesis.periodic.gcsyn import gcsyn_full
from synthesis.periodic.riccati import periodic_h2_riccati
from synthesis.periodic.system import periodic_lft
from synthesis.periodic.uncertain import close_uncertain_loop

pytestmark = pytest.mark.slow

GAGE = (1093, "bottom", 10.0)   # the gage the placement stage picks on the default suspension


@pytest.fixture(scope="module")
def modal():
    import fem
    import meshes
    from fem.modal_analysis import modal_analysis

    model = fem.suspension_model(meshes.default_suspension())
    return modal_analysis(model, n=8, damping=0.02).to_modal_data()


@pytest.fixture(scope="module")
def design(modal):
    # one uncertain mode keeps the test at ~25 s; the default call (2 modes) is the same code
    return track_following_from_modal(modal, gage=GAGE, n_modes=1, n_samples=200)


def test_conditioning_is_exact(modal):
    """The rescaled plant is the physical plant in other units: the periodic H2 controller
    of the rescaled plant, mapped back to physical signals (m, V -> V), gives the same cost
    on the physical plant (periodic Lyapunov by doubling, accurate in SI units; the Riccati
    solver itself fails on the SI plant, which is why the rescaling exists), and the same
    holds for every sampled uncertainty (the ΔA factors were re-split exactly)."""
    Pu, book = track_following_plant(modal, GAGE, n_modes=1)
    Pp = book["physical_plant"]
    assert Pu.nd == Pp.nd == 2 and Pu.blocks == [2]
    K, _, c_scaled = periodic_h2_riccati(Pu.sample(None), Pu.nmeas, Pu.ncon)
    Sy, Su = np.diag(book["meas_scale"]), np.diag(book["ctrl_scale"])
    from synthesis.periodic import PeriodicSS
    Kp = PeriodicSS(K.A, [b @ Sy for b in K.B], [Su @ c for c in K.C], [Su @ d @ Sy for d in K.D], K.dt)
    CL = periodic_lft(Pp.sample(None), Kp, Pp.nmeas, Pp.ncon)
    assert CL.l2seminorm() == pytest.approx(c_scaled, rel=1e-6)
    for a in (-1.0, 0.37, 1.0):
        c1 = periodic_lft(Pu.sample([a]), K, Pu.nmeas, Pu.ncon).output_rms()
        c2 = periodic_lft(Pp.sample([a]), Kp, Pp.nmeas, Pp.ncon).output_rms()
        assert c1 == pytest.approx(c2, rel=1e-6)
    # every state of the conditioned plant has unit RMS under its H2 controller
    from synthesis.periodic.system import periodic_lyapunov
    X = periodic_lyapunov(CL.A, CL.B)    # physical closed loop: plant states in SI
    n = Pp.nstates
    rms_x = np.sqrt(np.mean([np.diag(x)[:n] for x in X], axis=0))
    assert rms_x / book["state_scale"] == pytest.approx(np.ones(n), rel=1e-3)


def test_nominal_lmi_h2_equals_riccati(modal):
    """Without uncertainty the LMI synthesis (Lemma 2 + (11)-(13)) reaches the periodic
    Riccati H2 optimum. Before the fix Clarabel failed on this problem. Tolerance 1e-2: the
    LMI value is an upper bound (>= the Riccati optimum) and Clarabel stops at 1e-7
    relative gap on a problem whose closed-loop covariance is structurally singular."""
    Pu, _ = track_following_plant(modal, GAGE, n_modes=1, freq_uncertainty=0.0)
    assert Pu.nd == 0
    _, _, c_ric = periodic_h2_riccati(Pu.sample(None), Pu.nmeas, Pu.ncon)
    res = gcsyn_full(Pu)
    assert res.total >= c_ric * (1 - 1e-6)
    assert res.total == pytest.approx(c_ric, rel=1e-2)
    cl = close_uncertain_loop(Pu, res.K).realize(None)
    assert cl.is_stable()
    assert cl.l2seminorm() == pytest.approx(c_ric, rel=1e-2)


def test_guaranteed_cost_design_on_the_suspension(design):
    d = design
    assert d.K.N == 2
    assert d.measurement_names == ["pes_meas", "rpes", "gage_1093_bottom_10"]
    assert d.control_names == ["u_vcm", "u_ma"]
    (um,) = d.uncertain_modes
    assert um["rel_uncertainty"] == 0.02 and um["f_hz"] == pytest.approx(13432.1, rel=1e-3)
    # the ordering of Tables 2-3: guaranteed >= sampled worst case >= nominal, per output
    for k in d.guaranteed:
        assert d.guaranteed[k] >= d.worst_case[k] * (1 - 1e-6), k
        assert d.worst_case[k] >= d.nominal[k] * (1 - 1e-6), k
    assert d.all_stable and d.max_spectral_radius < 1.0
    # 1 nm PES noise sampled at 25 kHz: a PES of a few nm
    assert 1.0 < d.nominal["pes"] < 10.0
    # the physical controller (m, V -> V) closes the physical plant with the same nominal cost
    cl = close_uncertain_loop(d.physical_plant, d.K).realize(None)
    rms = cl.output_rms()
    assert rms == pytest.approx([d.nominal[k] for k in d.guaranteed], rel=1e-6)
    out = d.to_dict()
    json.dumps(out)
    assert out["all_samples_stable"] and out["time_s"] > 0
    # hdd_plant's default effort weights (VCM and microactuator: 1e-8 m/V)
    assert out["effort_weights_m_per_V"] == {"zu_vcm": 1e-8, "zu_ma": 1e-8}
    assert [h["step"] for h in out["history"]][0] == 1 and out["history"][-1]["step"] == 6


def test_uncertainty_too_large_fails_clearly(modal):
    """Without the gage only the half-rate PES (which aliases it) sees the 13.4 kHz mode:
    ±10 % on its frequency cannot be certified (with the gage it can: see docs/periodic.md),
    and the error names the mode, its damping and the uncertainty, not a solver message."""
    from synthesis.errors import SynthesisError

    with pytest.raises(SynthesisError, match=r"mode 5 \(13432 Hz, zeta 0.02, \+-10 %\)"):
        track_following_from_modal(modal, gage=None, n_modes=1, freq_uncertainty=0.10,
                                   tau_grid=(10.0, 1.0))
