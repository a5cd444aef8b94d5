"""Modal solver (fem.modal.solve_modes) against analytic chains/beams, dense eigh, Sturm
counts, free models and band requests."""

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
from _fem_modal_helpers import BETA_L, beam, chain, chain_exact, lattice

from fem.errors import FemError
from fem.factor import available_backends
from fem.modal import check_sturm, solve_modes, sturm_count


@pytest.mark.parametrize("n_dof, dense_below", [(60, 600), (4000, 600), (300, 0)])
def test_chain_matches_closed_form(n_dof, dense_below):
    # fixed-free spring-mass chain, exact eigenvalues 4 sin^2((2j-1)pi/(2(2n+1))); both the
    # dense and the Lanczos paths must agree to ~1e-10 (round-off only)
    K, M = chain(n_dof)
    r = solve_modes(K, M, n=8, dense_below=dense_below)
    exact = chain_exact(n_dof, 8)
    np.testing.assert_allclose(r.eigenvalues, exact, rtol=1e-9)
    assert r.n_rigid == 0 and r.sturm.passed and r.sturm.count == 8
    assert r.method == ("dense" if n_dof <= dense_below else "lanczos")


def test_cantilever_beam_frequencies_and_mass_normalization():
    # Hermite beam, 200 elements: discretization error ~1e-10, so 1e-7 covers beta_L's
    # 10 significant digits and round-off
    K, M = beam(200, L=1.0, EI=1.0, rhoA=1.0)
    r = solve_modes(K, M, n=4, dense_below=0)
    assert r.method == "lanczos"
    np.testing.assert_allclose(r.omega, BETA_L**2, rtol=1e-7)
    phi = r.shapes
    np.testing.assert_allclose(phi.T @ (M @ phi), np.eye(4), atol=1e-10)
    np.testing.assert_allclose(phi.T @ (K @ phi), np.diag(r.eigenvalues), atol=1e-8 * r.eigenvalues.max())
    # residual relative to ||K phi||: round-off in K @ phi is ~eps * lambda_max/lambda_1 ~ 1e-6
    assert r.residual < 1e-5


def test_lanczos_matches_dense_eigh_shapes_and_signs():
    rng = np.random.default_rng(3)
    K, M = beam(150)
    # random positive diagonal mass perturbation so that no accidental structure helps
    M = (M + sp.diags(rng.uniform(0.0, 1e-3, M.shape[0]))).tocsr()
    lam_ref, V_ref = sla.eigh(K.toarray(), M.toarray(), subset_by_index=[0, 11])
    r = solve_modes(K, M, n=12, dense_below=0)
    # dense eigh's own error on the lowest mode is ~3e-7 here (K is ill-conditioned:
    # lambda_max / lambda_1 ~ 1e12); its Rayleigh quotients are accurate to ~1e-9
    np.testing.assert_allclose(r.eigenvalues, lam_ref, rtol=1e-6)
    rq = np.einsum("ij,ij->j", V_ref, K @ V_ref) / np.einsum("ij,ij->j", V_ref, M @ V_ref)
    np.testing.assert_allclose(r.eigenvalues, rq, rtol=1e-8)
    # same shapes up to sign; the sign convention makes the largest component positive
    for i in range(12):
        v = V_ref[:, i] * np.sign(V_ref[np.argmax(np.abs(V_ref[:, i])), i])
        np.testing.assert_allclose(r.shapes[:, i], v, atol=1e-5 * np.abs(v).max())
        assert r.shapes[np.argmax(np.abs(r.shapes[:, i])), i] > 0
    r2 = solve_modes(K, M, n=12, dense_below=0)
    np.testing.assert_array_equal(r.shapes, r2.shapes)  # deterministic


def test_sturm_check_catches_a_missed_mode():
    K, M = beam(300)
    r = solve_modes(K, M, n=6, dense_below=0)
    lam = r.eigenvalues
    missed = np.delete(lam, 2)  # pretend the solver skipped mode 3
    chk = check_sturm(K, M, missed)
    assert not chk.passed and chk.count == 6 and chk.found == 5
    assert check_sturm(K, M, lam).passed
    # sparse paths (SuperLU / CHOLMOD, no pivoting) and dense LDL^T agree on the inertia
    s = 0.5 * (lam[3] + lam[4])
    big_K, big_M = chain(3000)
    assert sturm_count(K, M, s)[0] == 4
    for backend in available_backends():
        assert sturm_count(big_K, big_M, 0.5 * chain_exact(3000, 11)[9:].sum(), backend=backend) == (10, backend)


def test_free_lattice_has_six_rigid_modes():
    # free 3-D truss: 6 rigid-body modes at ~0; repeated flexible frequencies (cubic
    # symmetry) must not break the Sturm check
    K, M = lattice(6, 6, 6)
    r = solve_modes(K, M, n=12, dense_below=0)
    assert r.n_rigid == 6
    assert np.all(np.abs(r.eigenvalues[:6]) < 1e-10)
    assert r.eigenvalues[6] > 0.1
    assert r.sturm.passed
    d = solve_modes(K, M, n=12, dense_below=10_000)
    np.testing.assert_allclose(r.eigenvalues[6:], d.eigenvalues[6:], rtol=1e-9)
    assert d.n_rigid == 6


def test_free_chain_one_rigid_mode():
    K, M = chain(2000, free=True)
    r = solve_modes(K, M, n=3)
    assert r.n_rigid == 1
    j = np.arange(1, 3)
    np.testing.assert_allclose(r.eigenvalues[1:], 4 * np.sin(j * np.pi / (2 * 2000)) ** 2, rtol=1e-9)


@pytest.mark.parametrize("dense_below", [0, 10_000])
def test_band_requests(dense_below):
    K, M = beam(200)
    f = BETA_L**2 / (2 * np.pi)
    r = solve_modes(K, M, f_max=0.5 * (f[2] + f[3]), dense_below=dense_below)
    assert r.n_modes == 3 and r.sturm.count == 3 and r.sturm.passed
    np.testing.assert_allclose(r.omega, BETA_L[:3] ** 2, rtol=1e-7)
    assert solve_modes(K, M, f_max=0.5 * f[0], dense_below=dense_below).n_modes == 0
    both = solve_modes(K, M, n=2, f_max=0.5 * (f[2] + f[3]), dense_below=dense_below)
    assert both.n_modes == 2
    wide = solve_modes(K, M, f_max=40 * f[3], dense_below=dense_below)
    # modes below 40*f4: (beta_n L) ~ (n - 1/2) pi; count checked against the Sturm count
    assert wide.sturm.passed and wide.n_modes == wide.sturm.count > 10


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(), "give the number of modes"),
        (dict(n=0), "positive integer"),
        (dict(n=2.5), "positive integer"),
        (dict(n=10_000), "has 40 DOFs"),
        (dict(f_max=-1.0), "positive frequency"),
        (dict(n=2, sigma=1.0), "must be negative"),
    ],
)
def test_bad_requests(kwargs, match):
    K, M = beam(20)
    with pytest.raises(FemError, match=match):
        solve_modes(K, M, **kwargs)


def test_bad_matrices():
    K, M = beam(20)
    with pytest.raises(FemError, match="not symmetric"):
        solve_modes(K + sp.csr_matrix(([1.0], ([0], [1])), shape=K.shape), M, n=2)
    # symmetric pattern, asymmetric values (the check's fast path), in every input form
    A = sp.csr_matrix(K, copy=True)
    upper = A.indices > np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
    A.data[upper] *= 1.0 + 1e-6
    for form in (A, A.tocsc(), A.toarray()):
        with pytest.raises(FemError, match="not symmetric"):
            solve_modes(form, M, n=2)
    # an explicit zero on one side only: asymmetric pattern, symmetric values - accepted
    C = K.tocoo()
    Z = sp.csr_matrix((np.append(C.data, 0.0), (np.append(C.row, 0), np.append(C.col, 5))), shape=K.shape)
    assert Z.nnz == K.nnz + 1
    np.testing.assert_allclose(solve_modes(Z, M, n=2).eigenvalues, solve_modes(K, M, n=2).eigenvalues, rtol=1e-12)
    with pytest.raises(FemError, match="but M is"):
        solve_modes(K, M[:-1, :-1], n=2)
    bad = K.copy()
    bad.data[0] = np.nan
    with pytest.raises(FemError, match="NaN"):
        solve_modes(bad, M, n=2)
    with pytest.raises(FemError, match="not positive definite"):
        solve_modes(-K, M, n=2)
