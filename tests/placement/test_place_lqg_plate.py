"""Exact LQG cost at a very high gage signal-to-noise ratio: the NAFEMS FV16 cantilever plate
deck (meshes/data/cantilever_plate.inp) with ``w`` scaled as the application scales it.

The plate's bending modes hardly move the head laterally (off-track gains at round-off
level), so scaling ``w`` until the open-loop off-track sigma is 5 nm makes every gage
enormously informative (signal-to-noise ratio ``c^2 P0 / (v omega)`` up to ~1e28).  The
batched solver used to stop with "Riccati iteration failed" from ~1e8 on.  References:
scipy's ``solve_continuous_are`` on a well-scaled realization (per candidate) and, where
scipy's own accuracy runs out, the same Riccati fixed point solved in 80-digit mpmath
arithmetic (itself checked against scipy at a moderate ratio).
"""

import dataclasses
from importlib.resources import files
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest

from placement.candidates import candidate_set
from placement.errors import PlacementError
from placement.lqg import J_RESOLUTION, Eigenbasis, lqg_cost, riccati_reference, snr
from placement.model import ModalPlant

_OFFTRACK = np.array([4.589e-21, -6.993e-20, 1.993e-19, -3.660e-20, 1.785e-19, -2.456e-19, -4.687e-20, -3.540e-20])  # m
_VCM_GAIN = np.array([-1.746e-15, 2.649e-14, -7.662e-14, 1.228e-14, -7.677e-14, 1.083e-13, 4.275e-14, 2.306e-14])


_DATA = Path(__file__).parent / "data" / "fv16_plate_rows.npz"


def _fe_rows():
    """Gage rows (100 elements x 12 angles x 8 modes, top surface, K_sense = 60) and the
    frequencies of the FV16 plate from the FE (how ``_DATA`` was made)."""
    import fem.deck
    import meshes
    from fem.modal_analysis import modal_analysis

    mesh = meshes.read(str(files("meshes") / "data" / "cantilever_plate.inp"))
    model, _ = fem.deck.model_from_deck(mesh)
    model.head_point = np.array([10.0, 5.0, 0.0])  # as tests/app/test_app_geometry.py
    model.head_node = int(np.argmin(np.linalg.norm(mesh.nodes - model.head_point, axis=1)))
    model.pivot = np.array([-10.0, 5.0, 0.0])
    md = modal_analysis(model, n=8, damping=0.02).to_modal_data()
    flat_top = md.strain_top.reshape(md.n_modes, -1)  # mode signs: largest top strain > 0
    sign = np.sign(flat_top[np.arange(md.n_modes), np.argmax(np.abs(flat_top), axis=1)])
    md = dataclasses.replace(md, strain_top=md.strain_top * sign[:, None, None],
                             strain_bottom=md.strain_bottom * sign[:, None, None])
    cands = candidate_set(md, None, ("top",), np.arange(0.0, 180.0, 15.0), 60.0)
    return md.omega, cands.rows(md, "top", slice(0, cands.shape[1]))


@pytest.fixture(scope="module")
def plate():
    """(omega, w5, rows): frozen FE data of the plate, and w for a 5 nm open-loop sigma.

    Frozen because at these signal-to-noise ratios J is ``J_open`` minus an estimate
    variance that agrees with it to 11-21 digits, so J changes by ``delta J_open / J`` for a
    relative change ``delta`` of the data: the FE's own round-off (~1e-12 in the shapes,
    different for every LAPACK build and eigensolver) moves costs near ``J_RESOLUTION
    J_open`` across it.  The plate's off-track and VCM gains are round-off too (zero in
    exact arithmetic: it bends in z, off-track is y): fixed values of that size.
    ``test_place_plate_frozen_data_is_the_fe`` checks the frozen rows against the FE.
    """
    d = np.load(_DATA)
    omega, rows = d["omega"], d["rows"]
    j1 = Eigenbasis.of(_plant_w(omega, 1e-7)).J0
    return omega, 1e-7 * (5e-9) ** 2 / j1, rows


def _plant_w(omega, w):
    return ModalPlant(omega, 0.02, _OFFTRACK, _VCM_GAIN[:, None], w=w, v=1e-15, vcm_gain=_VCM_GAIN)


def _plant(plate, factor):
    omega, w5, _ = plate
    return _plant_w(omega, w5 * factor)


def test_place_plate_frozen_data_is_the_fe():
    omega, rows = _fe_rows()
    d = np.load(_DATA)
    np.testing.assert_allclose(omega, d["omega"], rtol=1e-9)
    # a mode's sign is arbitrary: the plate is mirror-symmetric, so the largest strain that
    # _fe_rows' convention keys on is tied between mirror elements of opposite sign in the
    # antisymmetric modes and round-off (solver, factorization backend) picks one -- compare
    # up to the sign of each mode
    sign = np.sign(np.sum(rows * d["rows"], axis=(0, 1)))  # (n_modes,)
    np.testing.assert_allclose(rows * sign, d["rows"], rtol=1e-6, atol=1e-9 * np.abs(rows).max())


def _mp_cost(plant, row, dps=80, max_iter=400):
    """J of one gage from the eigenbasis fixed point (module docstring of placement.lqg),
    Newton from the zero gain, in ``dps``-digit arithmetic: round-off ~1e-80 leaves the
    cancellation J = J_open - (estimate variance) ~60 digits even at J/J_open ~ 1e-21."""
    mp.mp.dps = dps
    n = plant.n_modes
    om = [mp.mpf(float(x)) for x in plant.omega]
    ze = [mp.mpf(float(x)) for x in plant.zeta]
    w, v = mp.mpf(float(plant.w)), mp.mpf(float(plant.v))
    lam1 = [-z * o + 1j * o * mp.sqrt(1 - z * z) for o, z in zip(om, ze)]
    lam = lam1 + [mp.conj(x) for x in lam1]
    N = 2 * n
    V = mp.matrix(N, N)
    for i in range(n):  # state (q_i, q_i'/omega_i): V[:, i] = omega e_2i + lambda e_2i+1
        V[2 * i, i], V[2 * i + 1, i] = om[i], lam1[i]
        V[2 * i, n + i], V[2 * i + 1, n + i] = om[i], mp.conj(lam1[i])
    VB = V**-1 * mp.matrix([[mp.mpf(float(x)) for x in r] for r in plant.Bw()])
    Qt = w * VB * VB.T
    H = mp.matrix(N, N)
    for a in range(N):
        for b in range(N):
            H[a, b] = 1 / (lam[a] + lam[b])
    P0t = mp.matrix(N, N)
    for a in range(N):
        for b in range(N):
            P0t[a, b] = -H[a, b] * Qt[a, b]
    ct = [mp.mpf(float(row[i % n])) * om[i % n] for i in range(N)]  # C V
    dt = [mp.mpf(float(plant.offtrack[i % n])) * om[i % n] for i in range(N)]  # D V
    rhs0 = [mp.fsum(P0t[a, b] * ct[b] for b in range(N)) for a in range(N)]
    G = [mp.mpc(0)] * N
    for _ in range(max_iter):
        s = [mp.fsum(H[a, b] * G[b] * ct[b] for b in range(N)) for a in range(N)]
        Jm = mp.matrix(N, N)
        for a in range(N):
            for b in range(N):
                Jm[a, b] = -H[a, b] * G[a] * ct[b] / v
            Jm[a, a] += 1 - s[a] / v
        Gn = mp.lu_solve(Jm, mp.matrix([rhs0[a] - G[a] * s[a] / v for a in range(N)]))
        Gn = [Gn[i] for i in range(N)]
        step = max(abs(x - y) for x, y in zip(Gn, G)) / max(abs(x) for x in Gn)
        G = Gn
        if step < mp.mpf(10) ** (-dps // 2 - 5):
            break
    J0 = mp.fsum(dt[a] * P0t[a, b] * dt[b] for a in range(N) for b in range(N)).real
    z = [dt[a] * G[a] for a in range(N)]
    return float(J0 + mp.fsum(z[a] * H[a, b] * z[b] for a in range(N) for b in range(N)).real / v)


def test_place_plate_mp_reference_matches_scipy(plate):
    # the high-precision reference itself, where scipy is accurate (ratio ~5: J/J_open ~ 0.3)
    p = _plant(plate, 1e-28)
    row = plate[2][0, 0]
    assert _mp_cost(p, row, dps=40) == pytest.approx(riccati_reference(p, row)[0], rel=1e-10)


def test_place_plate_high_snr_matches_scipy(plate):
    # signal-to-noise ratio ~5e8: the old batched solver failed ("Riccati iteration failed")
    # here; scipy's scaled reference is still accurate to ~1e-9.  Every candidate must get a
    # cost (none dropped), the app path (angle continuation) included.
    p = _plant(plate, 1e-20)
    rows = plate[2]
    eb = Eigenbasis.of(p)
    assert 1e8 < snr(eb, rows).max() < 1e10
    res = lqg_cost(eb, rows, continuation=True)
    assert res.J.shape == rows.shape[:2] and np.all(np.isfinite(res.J))
    assert res.n_fallback > 0  # the Newton-Kleinman fallback path is what is exercised
    flat, J = rows.reshape(-1, p.n_modes), res.J.ravel()
    pick = np.unique(np.concatenate([np.argsort(J)[:4], np.linspace(0, J.size - 1, 12).astype(int)]))
    ref = np.array([riccati_reference(p, flat[k])[0] for k in pick])
    # 1e-7: our stalled Newton steps settle J to 1e-5 relative at worst, typically 1e-9;
    # scipy's Schur method at this ratio is good to ~1e-9 (checked against _mp_cost)
    assert np.allclose(J[pick], ref, rtol=1e-7, atol=0)
    assert np.all(J > 0) and np.all(J <= eb.J0)


@pytest.mark.slow
def test_place_plate_very_high_snr_matches_mp(plate):
    # ratio ~6e14: scipy's reference degrades to ~1e-3 on the smallest costs (both compute
    # J as J_open minus the estimate variance); the 80-digit reference decides.  Tolerances:
    # 1e-8 on ordinary costs (as elsewhere), ~2e-3 at the smallest J/J_open ~ 5e-12
    # (round-off ~10 eps J_open / J).
    p = _plant(plate, 3e-15)
    rows = plate[2]
    eb = Eigenbasis.of(p)
    res = lqg_cost(eb, rows, continuation=True)
    flat, J = rows.reshape(-1, p.n_modes), res.J.ravel()
    pick = [int(np.argmin(J)), 0, J.size // 2]
    ref = np.array([_mp_cost(p, flat[k]) for k in pick])
    rtol = 1e-8 + 1e-14 * eb.J0 / ref
    assert np.all(np.abs(J[pick] / ref - 1) <= rtol), (J[pick], ref)
    # scipy agrees within its own (looser) accuracy
    sc = np.array([riccati_reference(p, flat[k])[0] for k in pick])
    assert np.allclose(sc, ref, rtol=1e-2)


@pytest.mark.slow
def test_place_plate_5nm_resolved_or_reported(plate):
    # the application's scaling (open-loop sigma 5 nm): w ~ 3e48, ratios up to ~1e28.  Where
    # the cost is resolvable the batched result matches the 80-digit reference; where the
    # true cost is below J_RESOLUTION J_open (here ~1e-21 J_open) no double-precision
    # evaluation of J_open - (estimate variance) has a digit left, and lqg_cost says so
    # instead of returning a number (never a silent wrong answer or a dropped candidate).
    p = _plant(plate, 1.0)
    rows = plate[2]
    eb = Eigenbasis.of(p)
    assert eb.J0 == pytest.approx(25e-18, rel=1e-9)
    with pytest.raises(PlacementError, match="not resolved .* signal-to-noise ratio"):
        lqg_cost(eb, rows, continuation=True)
    flat = rows.reshape(-1, p.n_modes)
    ok = [28, 560]  # ordinary costs (J/J_open ~ 0.13, 0.13; ratios 5e27, 3e28)
    res = lqg_cost(eb, flat[ok])
    ref = np.array([_mp_cost(p, flat[k]) for k in ok])
    assert np.allclose(res.J, ref, rtol=1e-7)  # stalled Newton: settled to ~1e-8 here
    bad = 7  # one of the unresolvable candidates
    with pytest.raises(PlacementError, match="not resolved"):
        lqg_cost(eb, flat[[bad]])
    assert _mp_cost(p, flat[bad]) < J_RESOLUTION * eb.J0
