"""The stored periodic (T/2) IEEJ controller (flexgage/data/ieej_periodic_controller.json, the
output of synthesis.hdd.ieej_periodic.periodic_design): stable on all nine cases with the
issue's margins — stability by two constructions (the lifted loop's closed-loop eigenvalues and
the monodromy of the fast-grid periodic loop) — its 3σ on the design's worst case and on the
case outside the design set with the largest 3σ, and a step-by-step time simulation."""

import json
import math
from importlib import resources

import control as ct
import numpy as np
import pytest

from synthesis.hdd import ieej
from synthesis.hdd import ieej_data as data
from synthesis.hdd import ieej_design as d
from synthesis.hdd import ieej_periodic as ip
from synthesis.multimodel import check_multimodel
from synthesis.multirate import simulate


def _noise(K, seed=0):
    rs = np.random.default_rng(seed)
    return data.RRO_SCALE * data.RRO[np.arange(K) % data.NUM_SECTOR], rs.standard_normal((K * data.MR_P, 14))


def _stored():
    s = json.loads(resources.files("flexgage").joinpath("data/ieej_periodic_controller.json").read_text("utf-8"))
    return ct.ss(np.array(s["A"]), np.array(s["B"]), np.array(s["C"]), np.array(s["D"]), s["dt"])


def test_stored_periodic_design_is_stable_on_all_nine_cases():
    """Every case: the lifted closed loop's eigenvalues and the fast-grid monodromy both inside
    the unit circle (two constructions, same radius), |S| ≤ 8 dB and disk margin ≥ 0.5 (the
    issue's bounds) on the loop broken at the PES sampler, by hinfnorm (state space, no grid)
    and by the refined sweep of peak_sweep (hinfnorm can miss a sharp peak)."""
    KL = _stored()
    assert (KL.ninputs, KL.noutputs) == (1, 4)
    for c in range(9):
        G0 = d.lifted_case(c, lifted_outputs=True).G0
        chk, pk = check_multimodel([G0], KL)[0], ip.peak_sweep([G0], KL)[0]
        rho = ip.monodromy_radius(c, KL)
        assert chk.stable and rho < 1.0
        # the lifted LTI loop at T and the 20-periodic loop at T/20: radius ρ_lift = ρ_mono
        assert rho == pytest.approx(chk.spectral_radius, rel=1e-6)
        assert 20 * math.log10(max(chk.s_peak, pk["s_peak"])) <= 8.0, (c, chk, pk)
        assert min(chk.disk_alpha, pk["disk_alpha"]) >= 0.5, (c, chk, pk)


@pytest.fixture(scope="module")
def stored_rows():
    KL = _stored()
    return KL, d.evaluate(KL, cases=WORST, lifted_outputs=True)


#: the largest 3σ (HT, PZT −5 %, outside the design set) and the largest |S| (HT, PZT +5 %, in
#: it) — from the example's full evaluation of the stored controller
WORST = (8, 5)


def test_stored_periodic_design_3sigma(stored_rows):
    """3σ ≤ 7.5 % (the issue's target) by the exact periodic-Lyapunov expectation (it agrees
    with the quadrature within 1 %), below the provided controller's."""
    _, rows = stored_rows
    for r in rows:
        assert r["stable"] and r["three_sigma_method"] == "periodic Lyapunov", r
        assert r["three_sigma_pct"] <= 7.5
        assert r["three_sigma_pct"] < 0.6 * ieej.expected_3sigma(ieej.benchmark_loop(r["case"]))["3sigma_pct"]


def test_stored_periodic_design_in_the_time_domain(stored_rows):
    """Worst case: the T/2 periodic controller stepped on the fast grid equals the lifted
    simulation, and the benchmark's own protocol (1.1 s, its random sequences) gives the
    expected 3σ within 3 % (finite-record scatter: the provided controller's is 1.4 %)."""
    KL, rows = stored_rows
    worst = max(rows, key=lambda r: r["three_sigma_pct"])
    c = worst["case"]
    r, w = _noise(400, seed=3)
    y_step = ip.simulate_periodic(c, ip.periodic_form(KL), r, w)
    y_lift = simulate(ip.loop(c, KL), r, w, outputs="y")["y"]
    assert np.max(np.abs(y_step - y_lift)) <= 1e-9 * np.max(np.abs(y_lift))
    proto = ieej.protocol_3sigma(ip.loop(c, KL))["3sigma_pct"]
    assert math.isfinite(proto)
    assert proto == pytest.approx(worst["three_sigma_pct"], rel=0.03)
