"""Gawronski ch. 7 placement indices: 100-element clamped-clamped beam (Ex 7.2/7.6 node
numbers, REFERENCES.md) and the 2D truss of Ex 7.1 (corrected K of appendix C.1)."""

import numpy as np
import pytest
import scipy.linalg as sl

from placement.gawronski import combine, correlation_filter, modal_norms, placement_indices, unit_mode_norms


def _beam(n_el=100, L=1.5, EI=1.0, rhoA=1.0):
    """Clamped-clamped Euler-Bernoulli beam (Hermite elements, consistent mass)."""
    le = L / n_el
    k = EI / le**3 * np.array([[12, 6 * le, -12, 6 * le], [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                               [-12, -6 * le, 12, -6 * le], [6 * le, 2 * le**2, -6 * le, 4 * le**2]])
    m = rhoA * le / 420 * np.array([[156, 22 * le, 54, -13 * le], [22 * le, 4 * le**2, 13 * le, -3 * le**2],
                                    [54, 13 * le, 156, -22 * le], [-13 * le, -3 * le**2, -22 * le, 4 * le**2]])
    N = 2 * (n_el + 1)
    K = np.zeros((N, N))
    M = np.zeros((N, N))
    for e in range(n_el):  # assembly of a 100-element test model
        s = slice(2 * e, 2 * e + 4)
        K[s, s] += k
        M[s, s] += m
    free = np.arange(2, N - 2)  # clamp nodes 0 and n_el (y and rotation)
    return K[np.ix_(free, free)], M[np.ix_(free, free)]


@pytest.fixture(scope="module")
def beam_modes():
    K, M = _beam()
    lam, phi = sl.eigh(K, M, subset_by_index=[0, 3])
    return np.sqrt(lam), phi  # mass-normalized; interior node j (1..99) has y dof 2(j-1)


def _lobes(x):
    x = np.concatenate([[0.0], x, [0.0]])
    return [j for j in range(1, x.size - 1) if x[j] >= x[j - 1] and x[j] >= x[j + 1] and x[j] > 0.5 * x.max()]


def _within(found, expected, tol=2):
    return len(found) == len(expected) and all(abs(f - e) <= tol for f, e in zip(found, expected))


def test_place_beam_lobes_and_h2_combinations(beam_modes):
    omega, phi = beam_modes
    zeta = 0.5e-5 * omega  # D = 1e-5 K as in code B.6
    ydof = 2 * (np.arange(1, 100) - 1)
    force = phi[ydof[39]]  # vertical force at node n_a = 40 (Ex 7.2)
    rows = phi[ydof]  # (99, 4) displacement sensors at nodes 1..99
    sig = placement_indices(modal_norms(rows, force, omega, zeta, "h2"), "h2", normalization="mode")
    nodes = lambda idx: [i + 1 for i in idx]  # noqa: E731
    # single-mode lobes (REFERENCES.md, +-1-2 nodes)
    assert _within(nodes(_lobes(sig[:, 0])), [50])
    assert _within(nodes(_lobes(sig[:, 1])), [29, 71])
    assert _within(nodes(_lobes(sig[:, 2])), [21, 50, 79])
    assert _within(nodes(_lobes(sig[:, 3])), [16, 40, 60, 84])
    # H2 rms combinations of Ex 7.2: maxima at 33/67, 25/75, 20/80
    for m, exp in ((2, [33, 67]), (3, [25, 75]), (4, [20, 80])):
        c = combine(sig, "h2", modes=range(m))
        top = sorted(nodes(np.flatnonzero(c >= c.max() - 1e-9 * c.max())))
        # the index is symmetric: the two maxima are mirror nodes
        best = int(np.argmax(c)) + 1
        assert min(abs(best - e) for e in exp) <= 2, (m, best, top)
        assert abs(c[best - 1] - c[100 - best - 1]) < 1e-6 * c.max()
    # without per-mode normalization mode 1 dominates (why B.6 normalizes)
    glob = placement_indices(modal_norms(rows, force, omega, zeta, "h2"), "h2", normalization="global")
    assert int(np.argmax(combine(glob, "h2", modes=range(4)))) + 1 == 50


def test_place_hinf_combination_is_flatter(beam_modes):
    omega, phi = beam_modes
    zeta = 0.5e-5 * omega
    ydof = 2 * (np.arange(1, 100) - 1)
    n_hi = modal_norms(phi[ydof], phi[ydof[39]], omega, zeta, "hinf")
    s = placement_indices(n_hi, "hinf", "mode")
    c = combine(s, "hinf", modes=range(3))
    # maxima (value 1) at the single-mode lobes 21, 29, 50, 71, 79 (Ex 7.2, H-infinity)
    peaks = [j + 1 for j in np.flatnonzero(c > 0.999)]
    for e in (21, 29, 50, 71, 79):
        assert min(abs(p - e) for p in peaks) <= 2


def _truss():
    """Bar assembly of the 4-bay X-braced truss of appendix C.1 (REFERENCES.md errata)."""
    xy = np.array([[0.2 * i, 0.0] for i in range(5)] + [[0.2 * i, 0.15] for i in range(5)])
    bars = [(i, i + 1) for i in range(4)] + [(i + 5, i + 6) for i in range(4)] + [(i, i + 5) for i in range(1, 5)]
    bars += [(i, i + 6) for i in range(4)] + [(i + 5, i + 1) for i in range(4)]
    EA = 2e5
    K = np.zeros((20, 20))
    for a, b in bars:
        d = xy[b] - xy[a]
        L = np.hypot(*d)
        c = d / L
        k = EA / L * np.outer(c, c)
        idx = [2 * a, 2 * a + 1, 2 * b, 2 * b + 1]
        K[np.ix_(idx, idx)] += np.block([[k, -k], [-k, k]])
    free = [d for d in range(20) if d // 2 not in (0, 5)]
    K = K[np.ix_(free, free)]
    m = np.array([0.41277] * 6 + [0.23587] * 2)
    M = np.diag(np.concatenate([m, m]))
    return K, M


def test_place_truss_matrix_matches_corrected_appendix():
    K, _ = _truss()
    # first K1 and K2 blocks as printed, with the errata: K1(1,2) = 0, K1(1,3) = -1, K1(7,8) = -0.384
    assert K[0, 0] / 1e6 == pytest.approx(3.024, abs=1e-3)
    assert K[0, 1] == pytest.approx(0.0, abs=1e-6) and K[0, 2] / 1e6 == pytest.approx(-1.0, abs=1e-3)
    assert K[1, 1] / 1e6 == pytest.approx(1.909, abs=1e-3)
    assert K[6, 7] / 1e6 == pytest.approx(-0.384, abs=1e-3) and K[7, 7] / 1e6 == pytest.approx(1.621, abs=1e-3)
    assert K[0, 10] / 1e6 == pytest.approx(-0.512, abs=1e-3) and K[1, 9] / 1e6 == pytest.approx(-1.333, abs=1e-3)
    assert np.all(np.linalg.eigvalsh(K) > 0)


def test_place_truss_ex71_best_accelerometers():
    K, M = _truss()
    lam, phi = sl.eigh(K, M)
    omega = np.sqrt(lam)
    zeta = 0.5e-5 * omega  # D = 1e-5 K
    names = [f"{n}{d}" for n in (2, 3, 4, 5, 7, 8, 9, 10) for d in "xy"]
    force = phi[names.index("4y")]
    rows = phi  # accelerometer at every dof (16 candidates)
    sig = placement_indices(modal_norms(rows, force, omega, zeta, "h2", sensor="acceleration"), "h2", "global")
    idx = combine(sig, "h2")
    best = {names[i] for i in np.argsort(-idx)[:4]}
    assert best == {"4y", "5y", "9y", "10y"}
    # the correlation filter (sec. 7.4, Ex 7.3 with eps = 0.15) removes the tip duplicates
    # 9y/10y of 4y/5y.  The truss is mirror-symmetric (node k <-> k + 5): mirror locations
    # have equal indices and fully correlated norms, so exactly one of each pair survives
    # (the lower node: ties are visited in candidate order), and Ex 7.3's picks 2y, 5y, 8y,
    # 7x are among the accepted ones up to that mirror (which one of a pair the book
    # prints is round-off)
    norms = modal_norms(rows, force, omega, zeta, "h2", sensor="acceleration")
    acc = correlation_filter(norms, idx, eps=0.15)
    got = [names[i] for i in acc]
    assert not {"9y", "10y"} & set(got)

    def mirror(name):
        k = int(name[:-1])
        return f"{k + 5 if k < 6 else k - 5}{name[-1]}"

    for pick in ("2y", "5y", "8y", "7x"):
        assert (pick in got) != (mirror(pick) in got), (pick, got)
    assert all(int(g[:-1]) < 6 for g in got)  # ties go to the lower node
    g = norms[acc] ** 2
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    corr = g @ g.T
    assert np.all(corr[~np.eye(len(acc), dtype=bool)] <= 1 - 0.15)


def test_place_unit_norms_exact_vs_gawronski_approx():
    w, z = np.array([3.0, 40.0]), np.array([0.005, 0.01])
    for kind, rel in (("h2", 1e-9), ("hinf", 1e-3), ("hankel", 2e-2)):
        ex = unit_mode_norms(w, z, kind)
        ap = unit_mode_norms(w, z, kind, approx=True)
        # the H2 form is exact for a displacement output; H-infinity and Hankel are
        # approximations of order zeta
        np.testing.assert_allclose(ap, ex, rtol=rel)
    # discrete time (ZOH): H2 tends to sqrt(dt) times the continuous value as dt -> 0
    dt = 1e-3
    np.testing.assert_allclose(unit_mode_norms(w, z, "h2", dt=dt) / np.sqrt(dt), unit_mode_norms(w, z, "h2"), rtol=0.03)
    np.testing.assert_allclose(unit_mode_norms(w, z, "hinf", dt=dt), unit_mode_norms(w, z, "hinf"), rtol=0.03)
