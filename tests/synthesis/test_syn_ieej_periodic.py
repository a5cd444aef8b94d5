"""The periodic (T/2) multi-rate IEEJ machinery (synthesis.hdd.ieej_periodic): the lifted form
of a controller with its multi-rate filters is exact (same loop by the lifted construction, the
fast-grid monodromy and a step-by-step simulation of its T/2 periodic form)."""

import numpy as np
import pytest

from synthesis.hdd import ieej
from synthesis.hdd import ieej_data as data
from synthesis.hdd import ieej_design as d
from synthesis.hdd import ieej_periodic as ip
from synthesis.multirate import simulate


def _noise(K, seed=0):
    rs = np.random.default_rng(seed)
    return data.RRO_SCALE * data.RRO[np.arange(K) % data.NUM_SECTOR], rs.standard_normal((K * data.MR_P, 14))


def test_lifted_benchmark_controller_is_the_same_loop():
    """The provided controller with its multi-rate filters, lifted to one 1-in/4-out system,
    closes the same loop: equal expected 3σ and monodromy radius, and the step-by-step
    simulation of its T/2 periodic form equals the lifted simulation of the filtered loop."""
    K, F = ieej.benchmark_controller()
    KL = ip.lift_controller(K, F)
    assert (KL.ninputs, KL.noutputs) == (1, 4)
    a = ieej.expected_3sigma(ieej.benchmark_loop(2))["3sigma_pct"]
    b = ieej.expected_3sigma(ip.loop(2, KL))["3sigma_pct"]
    assert b == pytest.approx(a, rel=1e-10)
    assert ip.monodromy_radius(2, KL) == pytest.approx(ieej.benchmark_loop(2).periodic().spectral_radius(), rel=1e-12)
    r, w = _noise(200)
    y_filters = simulate(ieej.benchmark_loop(2), r, w, outputs="y")["y"]
    y_step = ip.simulate_periodic(2, ip.periodic_form(KL), r, w)
    assert np.max(np.abs(y_step - y_filters)) <= 1e-9 * np.max(np.abs(y_filters))


def test_periodic_form_samples_the_pes_once_per_period():
    """At k = 1 the T/2 controller ignores its input (the PES is sampled at T only)."""
    K, F = ieej.benchmark_controller()
    Kp = ip.periodic_form(ip.lift_controller(K, F))
    assert Kp.N == data.MR_F and not np.any(Kp.B[1]) and not np.any(Kp.D[1])
    assert Kp.dt == pytest.approx(data.TS / data.MR_F)


def test_lifted_case_with_four_controls_sees_the_same_loop():
    """lifted_case(lifted_outputs=True) (4 controls, no filters) closed by the lifted provided
    controller: the same |S| peak, disk margin and closed-loop radius (state space) and the
    same design-grid 3σ as the 2-control case closed by the provided controller and filters."""
    from synthesis.multimodel import check_multimodel, frequency_response

    K, F = ieej.benchmark_controller()
    KL = ip.lift_controller(K, F)
    lc2, lc4 = d.lifted_case(5), d.lifted_case(5, lifted_outputs=True)
    assert lc4.G0.ninputs == 4 and lc4.nw == lc2.nw
    a, b = check_multimodel([lc2.G0], K)[0], check_multimodel([lc4.G0], KL)[0]
    assert b.s_peak == pytest.approx(a.s_peak, rel=1e-6) and b.disk_alpha == pytest.approx(a.disk_alpha, rel=1e-6)
    assert b.spectral_radius == pytest.approx(a.spectral_radius, rel=1e-9)
    om, w, ri = d.design_grid(200.0, 16.0)

    def grid_3sigma(lc, Kc):
        M = d.cost_matrices(lc, om, w, ri)
        Kf = frequency_response(Kc, om)[:, :, 0]
        G = frequency_response(lc.G0, om)[:, 0, :]
        v = np.hstack([np.ones((om.size, 1)), Kf])
        return np.sum(np.real(np.einsum("za,zab,zb->z", np.conj(v), M, v)) / np.abs(1 + np.sum(G * Kf, axis=1)) ** 2)

    assert grid_3sigma(lc4, KL) == pytest.approx(grid_3sigma(lc2, K), rel=1e-8)


def test_reduced_lifted_controller_within_glover_bound():
    """reduce_controller on the lifted provided controller (48 states, one integrator): the
    integrator is kept, and the error of the truncated stable part on a dense grid above
    10 Hz is below Glover's bound 2 Σ tail σ_i and at least a tenth of it (a real truncation),
    for three orders; an order beyond the stable states is refused."""
    from synthesis.errors import SynthesisError
    from synthesis.multimodel import frequency_response

    K, F = ieej.benchmark_controller()
    KL = ip.lift_controller(K, F)
    om = np.geomspace(2 * np.pi * 10.0, np.pi / data.TS, 4000)
    full = frequency_response(KL, om)
    for order in (10, 20, 30):
        Kr, info = ip.reduce_controller(KL, order)
        assert Kr.nstates == order + 1 and info["unit_circle_states"] == 1
        assert np.sum(np.abs(np.abs(np.linalg.eigvals(Kr.A)) - 1.0) < 1e-9) == 1  # z = 1 kept
        err = np.linalg.norm(full - frequency_response(Kr, om), ord=2, axis=(1, 2)).max()
        assert 0.1 * info["bound"] <= err <= info["bound"], (order, err, info["bound"])
    with pytest.raises(SynthesisError):
        ip.reduce_controller(KL, 48)


def test_peak_sweep_against_hinfnorm():
    """peak_sweep (2 Hz sweep refined to 0.05 Hz) on the reduced lifted provided controller,
    case LT PZT +5 %: its values are |S| and |S − 1/2| recomputed at its frequencies by direct
    evaluation of G(e^{jωT}) K(e^{jωT}); neither its |S| peak (11955 Hz) nor its |S − 1/2| peak
    is above hinfnorm's (check_multimodel; hinfnorm missed both, 1.7766 and 0.7479, before
    eng-14's fix of its state scaling, 2026-12-25); design_grid keeps frequencies added there."""
    from synthesis.multimodel import check_multimodel

    K, F = ieej.benchmark_controller()
    KL = ip.reduce_controller(ip.lift_controller(K, F), 10)[0]
    G0 = d.lifted_case(3, lifted_outputs=True).G0
    pk, = ip.peak_sweep([G0], KL)
    chk = check_multimodel([G0], KL)[0]
    for f_hz, shift, val in ((pk["s_hz"], 0.0, pk["s_peak"]), (pk["d_hz"], 0.5, 1.0 / pk["disk_alpha"])):
        z = np.exp(2j * np.pi * f_hz * data.TS)
        S = 1.0 / (1.0 + (G0(z) @ KL(z))[0, 0])
        assert abs(S - shift) == pytest.approx(val, rel=1e-9)
    assert pk["disk_alpha"] >= chk.disk_alpha * (1 - 1e-6)  # hinfnorm's peak is never lower
    assert pk["s_peak"] <= chk.s_peak * (1 + 1e-6) and abs(pk["s_hz"] - 11955.2) < 1.0
    om = d.design_grid(100.0, 8.0, extra_hz=[pk["s_hz"], pk["d_hz"]])[0]
    for f_hz in (pk["s_hz"], pk["d_hz"]):
        assert np.min(np.abs(om - 2 * np.pi * f_hz)) < 1e-9 * f_hz
