"""The Conway & Horowitz HDD plant (Table 1, r(z), Ω_k) and the project's own multi-rate
plant from ModalData (track_following_from_modal)."""

import cvxpy as cp
import numpy as np
import pytest

from fem.modal_data import ModalData
from synthesis.errors import SynthesisError
from synthesis.periodic import close_uncertain_loop, monte_carlo, periodic_h2syn
from synthesis.periodic.conway import L_WEIGHT, TABLE1, conway_plant, modal_summary


def test_table1_modes():
    modes = modal_summary()
    # mode 2 is fully legible: 7.39 kHz, zeta 0.015 (50 kHz ZOH companion form)
    assert modes[1]["f_hz"] == pytest.approx(7388, rel=1e-3)
    assert modes[1]["zeta"] == pytest.approx(0.0150, abs=2e-4)
    # reconstructed mode 3 matches mode 2's damping (the stated assumption)
    assert modes[2]["zeta"] == pytest.approx(modes[1]["zeta"], rel=0.03)
    # reconstructed MA mode: 2.2 kHz
    assert modes[3]["f_hz"] == pytest.approx(2247, rel=1e-2)


def test_plant_structure_and_sampler():
    Pu = conway_plant()
    assert (Pu.N, Pu.nstates, Pu.nd, Pu.blocks) == (2, 11, 3, [1, 1, 1])
    d0, d1 = Pu.parts(0), Pu.parts(1)
    # PES measured at k = 0 only, RPES always
    assert np.any(d0["C3"][0]) and not np.any(d1["C3"][0]) and not np.any(d1["D32"][0])
    assert np.any(d1["C3"][1])
    # uncertainty enters A only (E13 != 0, L E23 = 0 -> reduced (8b)); D31 = 0
    assert np.any(d0["B1"]) and not np.any(d0["D21"]) and not np.any(d0["D31"])
    # δ¹ perturbs mode 2's companion coefficients by m = [0.1171, -0.0071]
    A = Pu.sample([1.0, 0.0, 0.0]).A[0]
    assert A[2, 2] == pytest.approx(1.1818 + 0.1171) and A[3, 2] == pytest.approx(-0.9726 - 0.0071)


def _quadratically_stable(a, m, scale):
    P = cp.Variable((2, 2), symmetric=True)
    cons = [P >> np.eye(2)]
    for d in (-scale, scale):
        A = np.array([[a[0] + m[0] * d, 1.0], [a[1] + m[1] * d, 0.0]])
        M = cp.bmat([[P, A.T @ P], [P @ A, P]])
        cons.append(0.5 * (M + M.T) >> 1e-7 * np.eye(4))
    prob = cp.Problem(cp.Minimize(cp.trace(P)), cons)
    prob.solve(solver=cp.CLARABEL)
    return prob.status == cp.OPTIMAL


def test_time_varying_uncertainty_needs_damping():
    # the fact behind the example's uncertainty scale: modes 2 and 3 are not quadratically
    # stable open loop under time-varying δ even at 25 % of the printed range; mode 4 is.
    for i, ok in ((1, False), (2, False), (3, True)):
        assert _quadratically_stable(TABLE1["abar"][i], TABLE1["m"][i], 0.25) is ok


def test_nominal_h2_design_pes_few_nm():
    Pu = conway_plant()
    Pn = Pu.sample(None)
    from synthesis.periodic import PeriodicSS
    Pw = PeriodicSS(Pn.A, Pn.B, [np.vstack([L_WEIGHT @ c[:4], c[4:]]) for c in Pn.C],
                    [np.vstack([L_WEIGHT @ d[:4], d[4:]]) for d in Pn.D], Pn.dt)
    K, CL, c = periodic_h2syn(Pw, 2, 2)
    rms = CL.output_rms()
    # Table 3 nominal PES 4.81 nm, u_m 1.80 V: same order with the reconstructed entries
    assert 3.0 < rms[0] < 7.0 and 1.0 < rms[2] < 3.0
    # the controller ignores the (unavailable) PES at odd k
    assert np.allclose(K.B[1][:, 0], 0) and np.allclose(K.D[1][:, 0], 0)
    mc = monte_carlo(close_uncertain_loop(Pu, K), 100, seed=0)
    assert mc["all_stable"] and np.all(mc["worst"] >= mc["nominal"] - 1e-12)


def small_modal():
    E = 3
    rng = np.random.default_rng(0)
    return ModalData(omega=2 * np.pi * np.array([4000.0, 9000.0]), zeta=[0.02, 0.02],
                     strain_top=rng.normal(size=(2, E, 3)) * 1e-3, strain_bottom=rng.normal(size=(2, E, 3)) * 1e-3,
                     element_centroid=np.zeros((E, 3)), element_area=np.full(E, 1e-8),
                     element_region=np.array(["hinge"] * E), offtrack=np.array([0.3, -0.1]),
                     vcm_gain=np.array([0.02, 0.01]), meta={"head_point": [0.05, 0, 0], "pivot": [0, 0, 0]})


def test_track_following_from_modal_small():
    from synthesis.periodic.track_following import track_following_from_modal
    from synthesis.plant import VCM, Microactuator
    d = track_following_from_modal(
        small_modal(), gage=(2, "top", 30.0), n_modes=1, vcm=VCM(resonance_wn2=None),
        microactuator=Microactuator(model="second_order", gain=1e-8, freq_hz=6000, zeta=0.1),
        max_iter=1, freq_uncertainty=0.05, n_samples=200)
    assert d.K.N == 2 and d.measurement_names == ["pes_meas", "rpes", "gage_2_top_30"]
    assert d.all_stable
    for k in d.guaranteed:
        assert d.guaranteed[k] >= d.worst_case[k] * (1 - 1e-6) >= d.nominal[k] * (1 - 1e-6)
    # 1 nm PES noise at 25 kHz: a PES of a few nm
    assert 0.5 < d.nominal["pes"] < 10
    # the largest (4 kHz) mode is the uncertain one; its δ is a repeated scalar (ΔA rank 2)
    assert d.uncertain_modes[0]["f_hz"] == pytest.approx(4000) and d.plant.blocks == [2]


def test_track_following_continuation_rebuilds_the_plant_per_range():
    """With a continuation every range is rebuilt from the modal data (not the ±ε LFT scaled)
    and the controller moves between the differently conditioned plants in physical signals:
    the result certifies the last range, its guaranteed cost bounds the Monte Carlo."""
    from synthesis.periodic import Continuation, gc_analysis
    from synthesis.periodic.track_following import track_following_from_modal, track_following_plant
    from synthesis.plant import VCM, Microactuator
    kw = dict(n_modes=1, vcm=VCM(resonance_wn2=None),
              microactuator=Microactuator(model="second_order", gain=1e-8, freq_hz=6000, zeta=0.1))
    d = track_following_from_modal(small_modal(), gage=(2, "top", 30.0), max_iter=1, n_samples=200,
                                   freq_uncertainty=0.06,
                                   continuation=Continuation(fractions=(0.5, 1.0), max_iter=1), **kw)
    assert d.certified_fraction == 1.0 and [s["fraction"] for s in d.continuation] == [0.5, 1.0]
    assert all(s["certified"] for s in d.continuation)
    assert d.uncertain_modes[0]["rel_uncertainty"] == pytest.approx(0.06)
    for k in d.guaranteed:
        assert d.guaranteed[k] >= d.worst_case[k] * (1 - 1e-6) >= d.nominal[k] * (1 - 1e-6)
    # an independent Theorem 5 analysis certifies the last step's bound
    an = gc_analysis(d.result.CL)
    assert an["total"] <= d.result.total * (1 + 1e-3)
    # the returned controller, in physical signals, gives the same loop on the physical plant
    mc = monte_carlo(close_uncertain_loop(d.physical_plant, d.K), deltas=np.zeros((1, 1)))
    assert np.allclose(mc["nominal"], [d.nominal[k] for k in d.guaranteed], rtol=1e-6)
    assert d.to_dict()["continuation"][-1]["fraction"] == 1.0
    # the half range is a rebuilt plant: its LFT centre differs from the scaled ±6 % one
    P3, _ = track_following_plant(small_modal(), (2, "top", 30.0), freq_uncertainty=0.03, **kw)
    P6, _ = track_following_plant(small_modal(), (2, "top", 30.0), freq_uncertainty=0.06, **kw)
    assert not np.allclose(P3.sample(None).A[0], P6.scaled_uncertainty(0.5).sample(None).A[0])


def test_track_following_common_uncertainty_is_one_delta_for_all_modes():
    """``common_uncertainty=True``: one repeated scalar δ moves both frequencies together
    (ω_i(1 + ε δ)); its vertices and centre are the independent plant's with δ_1 = δ_2 (the
    modes are decoupled blocks of the ZOH plant, so the two affine LFTs agree there exactly)."""
    from synthesis.periodic.track_following import track_following_plant
    from synthesis.plant import VCM
    kw = dict(n_modes=2, vcm=VCM(resonance_wn2=None), freq_uncertainty=0.05)
    Pc, bc = track_following_plant(small_modal(), (2, "top", 30.0), common_uncertainty=True, **kw)
    Pi, bi = track_following_plant(small_modal(), (2, "top", 30.0), **kw)
    assert Pc.blocks == [4] and Pi.blocks == [2, 2]
    assert Pc.delta_names == ["omega_mode1_mode2"] and Pi.delta_names == ["omega_mode1", "omega_mode2"]
    Qc, Qi = bc["physical_plant"], bi["physical_plant"]
    for a in (-1.0, 0.0, 0.6, 1.0):
        Ac, Ai = Qc.sample([a]).A[0], Qi.sample([a, a]).A[0]
        assert np.allclose(Ac, Ai, rtol=0, atol=1e-12 * np.abs(Ai).max())
    # and not the independent plant at opposite δ
    assert not np.allclose(Qc.sample([1.0]).A[0], Qi.sample([1.0, -1.0]).A[0])


def test_track_following_errors():
    from synthesis.periodic.track_following import track_following_plant
    with pytest.raises(SynthesisError, match="freq_uncertainty"):
        track_following_plant(small_modal(), None, freq_uncertainty=1.5)
    with pytest.raises(SynthesisError, match="gage"):
        track_following_plant(small_modal(), (1, "top"))


def test_conway_example_registered():
    from flexgage.examples import example_names, load_example
    assert "conway" in example_names()
    mod = load_example("conway")
    assert mod.NAME == "conway" and callable(mod.run) and 0 < mod.UNCERTAINTY_SCALE <= 1


@pytest.mark.slow
def test_conway_stored_controller_certified_at_the_printed_ranges(tmp_path):
    """The controller of the example's full run (continuation to 100 % of Table 1's ranges,
    flexgage/data/conway_controller.json) re-certified independently: a Theorem 5 analysis
    (one LMI, no change of variables) and 400 Monte Carlo samples at the printed ranges are
    within 1 % (PES) and 3 % (control RMS) of Tables 2 and 3."""
    from flexgage.examples import conway

    res = conway.run(tmp_path, stored=True)
    cert = res["certified_by_analysis"]
    assert "error" not in cert, cert
    assert cert["pes_nm"] == pytest.approx(5.048, rel=0.01)
    assert cert["uv_V"] == pytest.approx(3.2536, rel=0.03)
    assert cert["um_V"] == pytest.approx(1.8923, rel=0.03)
    g = res["guaranteed"]
    assert cert["total"] <= np.sqrt(g["pes_nm"] ** 2 + g["uv_V"] ** 2 + g["um_V"] ** 2) * (1 + 1e-3)
    assert res["monte_carlo"]["all_stable"]
    by = {v["key"]: v for v in res["values"]}
    for name in ("guaranteed", "nominal", "worst case"):
        for k in ("pes_nm", "uv_V", "um_V"):
            assert by[f"{name} {k}"]["status"] == "reproduced", (name, k, by[f"{name} {k}"])
    assert res["uncertainty_scale"] == 1.0 and res["continuation"][-1]["fraction"] == 1.0
    assert all(g[k] >= res["worst_case"][k] >= res["nominal"][k] for k in ("pes_nm", "uv_V", "um_V"))
