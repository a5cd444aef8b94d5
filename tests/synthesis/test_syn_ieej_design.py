"""The robust multi-rate IEEJ design (synthesis.hdd.ieej_design, flexgage example ieej): its
cost model against the exact multi-rate evaluation, and the stored controller against the
issue's targets, every figure recomputed from state space (no design grid)."""

import json
import math
from importlib import resources

import control as ct
import numpy as np
import pytest

from synthesis.hdd import ieej
from synthesis.hdd import ieej_data as data
from synthesis.hdd import ieej_design as d
from synthesis.multimodel import frequency_response


def test_grid_cost_is_the_exact_fast_grid_3sigma():
    """The design's cost (lifted intersample variance + RRO through T, on the design grid)
    gives the benchmark controller's 3σ of case 4 within 0.5 % of the periodic-Lyapunov
    expectation (the difference is the grid's quadrature)."""
    K0, _ = ieej.benchmark_controller()
    lc = d.lifted_case(4)
    om, w, ri = d.design_grid()
    M = d.cost_matrices(lc, om, w, ri)
    Kf = frequency_response(K0, om)[:, :, 0]
    G = frequency_response(lc.G0, om)[:, 0, :]
    v = np.hstack([np.ones((om.size, 1)), Kf])
    J = np.real(np.einsum("za,zab,zb->z", np.conj(v), M, v)) / np.abs(1 + np.sum(G * Kf, axis=1)) ** 2
    grid = 3 * math.sqrt(J.sum()) / data.TRACK_PITCH * 100
    exact = ieej.expected_3sigma(ieej.benchmark_loop(4))
    assert grid == pytest.approx(exact["3sigma_pct"], rel=5e-3)
    assert math.sqrt(J[ri > 0].sum()) == pytest.approx(exact["rro_sigma"], rel=1e-6)  # RRO lines exact


def _stored():
    s = json.loads(resources.files("flexgage").joinpath("data/ieej_controller.json").read_text("utf-8"))
    return ct.ss(np.array(s["A"]), np.array(s["B"]), np.array(s["C"]), np.array(s["D"]), s["dt"])


@pytest.mark.parametrize("case", [3, 8])
def test_stored_design_meets_the_targets(case):
    """flexgage's stored design on the cases with the largest 3σ/|S| (LT and HT, PZT −5 %):
    3σ ≤ 7.5 % of the track pitch, |S| ≤ 8 dB, disk margin ≥ 0.5, the multi-rate loop stable."""
    r = d.evaluate(_stored(), cases=[case])[0]
    assert r["stable"] and r["spectral_radius"] < 1.0
    # the stored realization (real Schur, balanced) is well conditioned: the exact
    # expectation agrees with the quadrature within 1 % and is the one reported
    assert r["three_sigma_method"] == "periodic Lyapunov"
    assert r["three_sigma_pct"] <= 7.5 and r["s_peak_db"] <= 8.0 and r["disk_alpha"] >= 0.5
    assert r["three_sigma_pct"] < 0.6 * ieej.expected_3sigma(ieej.benchmark_loop(case))["3sigma_pct"]


def test_benchmark_controller_margins_by_state_space_and_by_a_dense_sweep():
    """|S| peak and disk margin of the lifted multi-rate loop (hinfnorm of a ~130-state loop;
    its balancing overflowed to NaN before the scale factors' mean was taken in logs) agree
    with a dense frequency sweep, and the benchmark's worst |S| is the published-era 6.4 dB."""
    K0, _ = ieej.benchmark_controller()
    lc = d.lifted_case(3)
    r = d.evaluate(K0, cases=[3], lifted=[lc])[0]
    f = np.linspace(1.0, 0.5 / data.TS, 40000)
    G = frequency_response(lc.G0, 2 * np.pi * f)[:, 0, :]
    S = 1.0 / (1.0 + np.sum(G * frequency_response(K0, 2 * np.pi * f)[:, :, 0], axis=1))
    assert r["s_peak_db"] == pytest.approx(20 * np.log10(np.max(np.abs(S))), abs=0.02)
    assert r["disk_alpha"] == pytest.approx(1.0 / np.max(np.abs(S - 0.5)), rel=2e-3)
    assert r["s_peak_db"] == pytest.approx(6.38, abs=0.01)
    # the provided controller's loop is well conditioned: the exact expectation is used and
    # the quadrature agrees with it
    assert r["three_sigma_method"] == "periodic Lyapunov"
    assert r["three_sigma_quadrature_pct"] == pytest.approx(r["three_sigma_lyapunov_pct"], rel=0.01)


@pytest.mark.slow
def test_flexgage_example_ieej_quick(tmp_path):
    """``flexgage example ieej --quick``: the provided controller by the benchmark's protocol
    within 1 % of its published 12.8 % / 14.6 %, and the stored design evaluated on all nine
    cases against the issue's targets, with the report's per-case figures written."""
    from flexgage.examples import load_example

    mod = load_example("ieej")
    res = mod.run(tmp_path, **mod.QUICK)
    by = {v["key"]: v for v in res["values"]}
    lo = by["provided controller 3σ, RT, PZT +5 % (% track pitch)"]
    hi = by["provided controller 3σ, HT, PZT -5 % (% track pitch)"]
    assert lo["status"] == "reproduced" and hi["status"] == "reproduced", (lo, hi)
    assert len(res["flexgage"]) == len(res["benchmark"]) == 9
    met = res["targets_met"]
    assert met["stable_all_cases"]
    worst = res["worst_flexgage"]
    assert met["three_sigma_pct"] == (worst["three_sigma_pct"] <= 7.5)
    # recomputed here: the example's worst case is the max over its nine rows
    assert worst["s_peak_db"] == max(r["s_peak_db"] for r in res["flexgage"])
    assert worst["three_sigma_pct"] < 0.6 * res["worst_benchmark"]["three_sigma_pct"]
    # the periodic (T/2) design's rows (synthesis.hdd.ieej_periodic): nine, all stable, the
    # issue's targets met with |S| / α the worse of hinfnorm and the refined sweep
    assert len(res["periodic"]) == 9 and all(res["targets_met_periodic"].values())
    assert all(r["s_peak_db"] == max(r["s_peak_db_hinfnorm"], r["s_peak_db_sweep"]) for r in res["periodic"])
    assert res["worst_periodic"]["monodromy_radius"] == max(r["monodromy_radius"] for r in res["periodic"]) < 1.0
    for f in ("report.html", "results.json", "ieej_bode.png", "ieej_sensitivity.png", "ieej_pes_spectrum.png"):
        assert (tmp_path / f).stat().st_size > 0


@pytest.mark.slow
def test_robust_design_reproduces_the_stored_controller():
    """The full run's design path (``flexgage example ieej`` without ``--quick``): one round
    over LT/HT with PZT +5 %, no case of the nine misses a bound afterwards (checked inside
    by hinfnorm of every lifted loop), the worst-case cost never increases, and the result has
    the stored controller's |S| peaks (the stored file is this run's output)."""
    res, lcs, log = d.robust_design()
    assert [r["cases"] for r in log] == [[3, 5]] and log[0]["violating"] == []
    assert all(np.diff(res.history) <= 1e-12 * res.history[0])
    assert res.history[-1] < 0.25 * res.history[0]          # variance: 3σ halved at least
    from synthesis.multimodel import check_multimodel
    new = check_multimodel([lc.G0 for lc in lcs], res.K)
    old = check_multimodel([lc.G0 for lc in lcs], _stored())
    for a, b in zip(new, old):
        assert a.stable and 20 * np.log10(a.s_peak) == pytest.approx(20 * np.log10(b.s_peak), abs=0.05)
