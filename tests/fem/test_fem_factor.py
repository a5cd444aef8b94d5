"""Sparse factorization backends of the modal solver (fem.factor): SuperLU and, when
installed, CHOLMOD (scikit-sparse) and PARDISO (pypardiso) -- the same inertia as a dense
count and the same modes to round-off."""

import numpy as np
import pytest
import scipy.linalg as sla
from _fem_modal_helpers import chain, lattice, plate_model

from fem.assembly import assemble
from fem.errors import FemError
from fem.factor import (ENV_VAR, INERTIA_BACKENDS, PD_BACKENDS, Backend, available_backends, factor_inertia,
                        factor_pd, resolve_backend)
from fem.modal import solve_modes, sturm_count
from fem.modal_analysis import _dof_nodes

AVAILABLE = available_backends()
PD = [b for b in PD_BACKENDS if b in AVAILABLE]
INERTIA = [b for b in INERTIA_BACKENDS if b in AVAILABLE]


def _dense_negative(A) -> int:
    return int(np.count_nonzero(sla.eigvalsh(A) < 0))


@pytest.mark.parametrize("backend", INERTIA)
def test_inertia_matches_dense_on_a_free_lattice(backend):
    # free 3-D truss (6 rigid modes, repeated eigenvalues from the cubic symmetry): at points
    # between eigenvalues the negative pivots are the dense count of eigenvalues of K - s M
    K, M = lattice(6, 6, 5)  # 540 DOFs: above the dense Sturm path
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    gaps = np.flatnonzero(np.diff(lam) > 1e-6 * lam[-1])[[8, 20, 40]]
    for g in gaps:
        s = 0.5 * (lam[g] + lam[g + 1])
        A = (K - s * M).tocsc()
        f = factor_inertia(A, None, Backend("superlu", backend))
        assert f.negative_pivots == _dense_negative(A.toarray()) == g + 1
        assert sturm_count(K, M, s, backend=f"superlu+{backend}") == (g + 1, backend)


@pytest.mark.skipif("pardiso" not in AVAILABLE, reason="PARDISO (pypardiso) not installed")
def test_pardiso_count_in_a_given_ordering():
    # PARDISO counts in an ordering it is handed (CHOLMOD's of K - sigma M, as solve_modes
    # does, or any permutation: P A P^T is congruent to A) and gives the dense count
    from fem.factor import _Pardiso

    K, M = lattice(6, 6, 5)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    g = np.flatnonzero(np.diff(lam) > 1e-6 * lam[-1])[30]
    s = 0.5 * (lam[g] + lam[g + 1])
    A = (K - s * M).tocsc()
    perms = [np.random.default_rng(3).permutation(A.shape[0]), np.arange(A.shape[0])[::-1].copy()]
    if "cholmod" in AVAILABLE:
        like = factor_pd((K + 1e-3 * M).tocsc(), None, Backend("cholmod", "pardiso"))
        assert factor_inertia(A, None, Backend("cholmod", "pardiso"), like=like).negative_pivots == g + 1
        perms.append(like.order())
    for perm in perms:
        assert _Pardiso(A, perm).negative_pivots == _dense_negative(A.toarray()) == g + 1


@pytest.mark.skipif("pardiso" not in AVAILABLE, reason="PARDISO (pypardiso) not installed")
def test_pardiso_pencil_counts_at_many_points_after_one_analysis():
    # PardisoPencil: one symbolic analysis (from K's values), then K - s M factored for each s
    # on the union pattern: the dense count at points in gaps across the spectrum (rigid modes
    # and repeated eigenvalues included), in a random ordering and PARDISO's own
    from fem.factor import PardisoPencil

    K, M = lattice(6, 6, 5)
    lam = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    gaps = np.flatnonzero(np.diff(lam) > 1e-6 * lam[-1])[[3, 8, 20, 40, 90]]
    for perm in (np.random.default_rng(5).permutation(K.shape[0]), None):
        pencil = PardisoPencil(K, M, perm)
        try:
            for g in gaps:
                s = 0.5 * (lam[g] + lam[g + 1])
                assert pencil.negative_pivots(s) == g + 1  # the dense eigenvalues below s
        finally:
            pencil.free()


@pytest.mark.skipif("pardiso" not in AVAILABLE, reason="PARDISO (pypardiso) not installed")
def test_the_overlapped_count_uses_the_prepared_analysis(monkeypatch):
    # solve_modes prepares PARDISO's analysis on the second thread after the shift-invert
    # factorization; the early count then only factors - same modes and count as serially
    import fem.modal

    K, M = lattice(6, 6, 5)
    on = solve_modes(K, M, n=12, dense_below=0)
    assert "sturm_prepare" in on.timings and "sturm_thread" in on.timings
    assert on.sturm.method == "pardiso" and on.sturm.passed
    monkeypatch.setattr(fem.modal, "OVERLAP_STURM", False)
    off = solve_modes(K, M, n=12, dense_below=0)
    assert "sturm_prepare" not in off.timings and off.sturm.count == on.sturm.count
    np.testing.assert_array_equal(on.eigenvalues, off.eigenvalues)


@pytest.mark.skipif("pardiso" not in AVAILABLE, reason="PARDISO (pypardiso) not installed")
def test_a_failing_prepared_count_falls_back_to_the_whole_factorization(monkeypatch):
    # PardisoPencil uses pypardiso's phase-wise call, not its documented API: if it fails (a
    # changed pypardiso, a PARDISO error), the overlapped count factors K - s M as before
    from fem.factor import PardisoPencil

    K, M = lattice(6, 6, 5)
    ref = solve_modes(K, M, n=12, dense_below=0)
    calls = []

    def broken(self, phase):
        calls.append(phase)
        self.free()
        raise FemError("solve_modes: PARDISO could not factor K - s M (test)")

    monkeypatch.setattr(PardisoPencil, "_phase", broken)
    r = solve_modes(K, M, n=12, dense_below=0)
    assert calls == [11] and r.sturm.passed and r.sturm.count == ref.sturm.count
    np.testing.assert_array_equal(r.eigenvalues, ref.eigenvalues)


@pytest.mark.parametrize("backend", PD)
def test_pd_factor_solves(backend):
    K, M = chain(2000)
    A = (K + 1e-3 * M).tocsc()
    f = factor_pd(A, None, Backend(backend, "superlu"))
    b = np.random.default_rng(0).standard_normal((2000, 3))
    x = f.solve(b)
    assert np.linalg.norm(A @ x - b) <= 1e-10 * np.linalg.norm(b)
    assert f.negative_pivots == 0


@pytest.mark.skipif("cholmod" not in AVAILABLE, reason="CHOLMOD (scikit-sparse) not installed")
def test_cholmod_nested_dissection_same_modes_less_fill(monkeypatch):
    # large models are ordered by nested dissection: the same modes as with AMD (to round-off)
    # and, on a folded shell, less fill in L than AMD
    import fem.factor as ff

    system = assemble(plate_model(24, 20, flange=3.0, nz=4))
    A = (system.K + 1e3 * system.M).tocsc()
    amd = factor_pd(A, None, Backend("cholmod", "superlu"))
    r_amd = solve_modes(system.K, system.M, n=12, backend="cholmod+superlu")
    monkeypatch.setattr(ff, "NESTED_DISSECTION_FROM", 1000)
    nd = factor_pd(A, None, Backend("cholmod", "superlu"))
    r_nd = solve_modes(system.K, system.M, n=12, backend="cholmod+superlu")
    assert not np.array_equal(nd.order(), amd.order())
    assert nd.f.L().nnz < amd.f.L().nnz
    b = np.random.default_rng(1).standard_normal(A.shape[0])
    assert np.linalg.norm(A @ nd.solve(b) - b) <= 1e-10 * np.linalg.norm(b)
    assert r_nd.sturm.passed
    np.testing.assert_allclose(r_nd.eigenvalues, r_amd.eigenvalues, rtol=1e-10)


def test_backends_give_the_same_plate_modes():
    # a folded L-section shell (web + flange), 20 modes, Sturm check on: every available backend returns the
    # same frequencies to 1e-10 (round-off of two factorizations of K - sigma M; the
    # eigenvalues are Rayleigh quotients, accurate to ~eps cond) and shapes to 1e-6
    model = plate_model(20, 16, flange=3.0, nz=4)
    system = assemble(model)
    groups = _dof_nodes(system.T)
    combos = [Backend(p, i) for p in PD for i in INERTIA]
    res = {b: solve_modes(system.K, system.M, n=20, dof_groups=groups, backend=b) for b in combos}
    ref = res[Backend("superlu", "superlu")]
    for b, r in res.items():
        assert r.backend == str(b) and r.sturm.passed and r.sturm.method == b.inertia
        np.testing.assert_allclose(r.eigenvalues, ref.eigenvalues, rtol=1e-10)
        overlap = np.abs(np.einsum("ij,ij->j", r.shapes, system.M @ ref.shapes))
        assert np.all(overlap > 1 - 1e-6)


def test_resolve_backend(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)
    assert resolve_backend() == (PD[0], INERTIA[0])
    assert resolve_backend("superlu") == ("superlu", "superlu")
    assert str(resolve_backend("superlu")) == "superlu"
    monkeypatch.setenv(ENV_VAR, "superlu")
    assert resolve_backend() == ("superlu", "superlu")
    monkeypatch.setenv(ENV_VAR, "mumps")
    with pytest.raises(FemError, match=f"{ENV_VAR}='mumps'"):
        resolve_backend()
    with pytest.raises(FemError, match="backend='nope'"):
        resolve_backend("nope")
    with pytest.raises(FemError, match="unknown"):
        resolve_backend("pardiso+superlu")  # PARDISO counts only
    for b in ("cholmod", "pardiso"):
        if b in AVAILABLE:
            assert b in str(resolve_backend(b))
        else:
            with pytest.raises(FemError, match="not installed"):
                resolve_backend(b)
