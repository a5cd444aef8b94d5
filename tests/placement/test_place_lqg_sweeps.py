"""The compiled block-Newton sweeps of the exact LQG cost (placement._lqg_kernel) against the
numpy sweeps and scipy's Riccati solver, in the regime of the design run (informative gages,
w scaled to an off-track target: many sweeps, stragglers, a few fallbacks)."""

import dataclasses

import numpy as np
import pytest

from placement.candidates import candidate_set
from placement.lqg import ENV_VAR, Eigenbasis, _Single, lqg_cost, riccati_reference
from placement.model import plant_from_modal
from placement.synthetic import synthetic_modal_data

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def high_snr():
    md = synthetic_modal_data(n_modes=6, nx=20, ny=6, seed=3)
    p = plant_from_modal(md)
    p = dataclasses.replace(p, w=p.w * 1e2)  # more informative gages: J down to 0.07 J_open
    rows = candidate_set(md, theta_deg=np.arange(0.0, 180.0, 6.0)).all_rows(md)
    return Eigenbasis.of(p), rows.reshape(-1, rows.shape[-2], md.n_modes)  # (P, T, n)


def test_place_lqg_sweeps_compiled_equals_numpy_and_scipy(high_snr, monkeypatch):
    eb, rows = high_snr
    monkeypatch.setenv(ENV_VAR, "numpy")
    ref = lqg_cost(eb, rows, continuation=True)
    monkeypatch.delenv(ENV_VAR)
    got = lqg_cost(eb, rows, continuation=True)
    assert ref.iterations > 6  # the regime this is about: the batch needs many sweeps
    # both stop at a relative step of 1e-10 (the compiled path per candidate, the numpy one
    # per batch, so later): the costs agree to a few 1e-10
    np.testing.assert_allclose(got.J, ref.J, rtol=2e-9)
    np.testing.assert_allclose(got.m_diag, ref.m_diag, rtol=2e-9, atol=1e-12 * np.abs(ref.m_diag).max())
    rng = np.random.default_rng(1)
    flat, J = rows.reshape(-1, rows.shape[-1]), got.J.ravel()
    for k in rng.choice(flat.shape[0], 6, replace=False):
        assert J[k] == pytest.approx(riccati_reference(eb.plant, flat[k])[0], rel=1e-8)


def test_place_lqg_sweeps_kernel_flags_what_it_cannot_solve(high_snr):
    from placement._lqg_kernel import sweeps_kernel

    eb, rows = high_snr
    sg = _Single(eb)
    c = rows[:5, 0] * eb.plant.omega
    e = c * sg.pc(rows[:5, 0])
    u0 = np.zeros_like(e)
    u0[1, 2] = np.nan  # a non-finite start: not converged, whatever the others do
    out, ok = np.empty_like(e), np.empty(5, dtype=bool)
    sw = sweeps_kernel(e, u0, sg.W, sg.h1.astype(complex), sg.h2, 1e-10, 40, out, ok)
    assert not ok[1] and ok[[0, 2, 3, 4]].all() and sw == 40  # counted as the numpy path does
    out1 = np.empty_like(e)
    assert sweeps_kernel(e, u0, sg.W, sg.h1.astype(complex), sg.h2, 1e-10, 2, out1, ok) == 2
    assert not ok.any()  # two sweeps do not converge from zero
    zero = np.zeros((2, e.shape[1]), dtype=complex)  # a gage that sees nothing: u = 0 at once
    assert sweeps_kernel(zero, zero, sg.W, sg.h1.astype(complex), sg.h2, 1e-10, 40, out[:2], ok[:2]) == 1
    assert ok[:2].all() and not out[:2].any()


def test_place_lqg_solve_lanes_groups_and_flags(high_snr):
    # the lane kernel (pc, sweeps, cost and checks on groups of candidates): a group size does
    # not change a candidate's result, a partial last group is handled, a candidate that does
    # not converge is flagged (its neighbours in the group are not affected)
    from placement._lqg_kernel import solve_lanes
    from placement.lqg import _oldham_start

    eb, rows = high_snr
    sg = _Single(eb)
    c = np.ascontiguousarray(rows[:37, 0])
    u0 = _oldham_start(eb, c)
    u0[5, 1] = np.nan
    sg.solve_compiled(c[:1], u0[:1], 1e-10, 40)  # the constants
    out = {}
    for lanes in (1, 16, 64):
        u, J, md = np.empty_like(u0), np.empty(37), np.empty((37, c.shape[1]))
        ok = np.empty(37, dtype=bool)
        sw = solve_lanes(c, u0, *sg._kc, float(eb.plant.v), float(eb.J0), 0.0, sg._md0, 1e-10, 40, lanes,
                         u, J, md, ok)
        out[lanes] = (J.copy(), md.copy(), ok.copy(), sw)
    J1, md1, ok1, sw1 = out[1]
    assert not ok1[5] and ok1[np.arange(37) != 5].all() and sw1 == 40
    for lanes in (16, 64):
        J, md, ok, sw = out[lanes]
        assert np.array_equal(ok, ok1) and sw == sw1
        np.testing.assert_array_equal(J[ok], J1[ok1])
        np.testing.assert_array_equal(md[ok], md1[ok1])
    ref = lqg_cost(eb, c)
    np.testing.assert_allclose(J1[ok1], ref.J[ok1], rtol=2e-9)
