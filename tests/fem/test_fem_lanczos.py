"""Block shift-invert Lanczos (fem.lanczos) against dense eigensolvers."""

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from _fem_modal_helpers import beam, lattice

from fem.lanczos import block_lanczos
from fem.modal import solve_modes


def _op(K, M, sigma):
    lu = spla.splu((K - sigma * M).tocsc())
    return lu.solve


def test_block_lanczos_matches_dense_with_massless_dofs():
    # beam with the rotations massless (M singular: infinite eigenvalues in the pencil)
    K, M = beam(120)
    Md = M.toarray()
    Md[1::2, :] = 0.0
    Md[:, 1::2] = 0.0
    Md[0::2, 0::2] += np.diag(np.full(Md.shape[0] // 2, 1e-3))
    M = sp.csr_matrix(Md)
    sigma = -1e-3
    r = block_lanczos(_op(K, M, sigma), M, 10, sigma, block=3, tol=1e-12)
    # reference: the shifted pencil M x = mu (K - sigma M) x densely (finite modes only)
    mu, _ = sla.eigh(Md, (K - sigma * M).toarray())
    lam_ref = np.sort(sigma + 1.0 / mu[mu > 1e-14 * mu.max()])[:10]
    assert r.converged and r.residuals.max() <= 1e-12
    # 1e-8: the dense reference's own error on the lowest mode (cond(K) ~ 1e11)
    np.testing.assert_allclose(r.eigenvalues, lam_ref, rtol=1e-8)
    # M-orthonormal Ritz vectors that solve the pencil
    np.testing.assert_allclose(r.vectors.T @ (M @ r.vectors), np.eye(10), atol=1e-10)
    R = K @ r.vectors - (M @ r.vectors) * r.eigenvalues
    assert np.linalg.norm(R, axis=0).max() <= 1e-7 * np.linalg.norm(K @ r.vectors, axis=0).max()


def test_block_lanczos_finds_multiplicities_above_the_block_size():
    # free cubic lattice: 6 rigid modes (multiplicity 6) and triple flexible eigenvalues,
    # with a block of 2: every copy must be found (a single-vector Krylov space cannot)
    K, M = lattice(5, 5, 5)
    sigma = -1e-2
    r = block_lanczos(_op(K.tocsc(), M.tocsc(), sigma), M, 14, sigma, block=2, tol=1e-12)
    ref = np.linalg.eigvalsh(K.toarray())[:14]  # M = I
    assert r.converged
    np.testing.assert_allclose(r.eigenvalues[6:], ref[6:], rtol=1e-9)
    assert np.all(np.abs(r.eigenvalues[:6]) < 1e-9)


def test_block_lanczos_reports_non_convergence_and_solve_modes_falls_back(monkeypatch):
    K, M = beam(400)
    sigma = -1e-3
    r = block_lanczos(_op(K, M, sigma), M, 20, sigma, block=2, max_dim=24)
    assert not r.converged and r.dim <= 24
    # solve_modes answers through ARPACK when the block iteration stalls (forced here)
    import fem.modal

    def stalled(*args, **kw):
        kw["max_dim"] = 12
        return block_lanczos(*args, **kw)

    monkeypatch.setattr(fem.modal, "block_lanczos", stalled)
    K, M = beam(150)
    full = solve_modes(K, M, n=8, dense_below=0)
    ref = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True, subset_by_index=[0, 7])
    np.testing.assert_allclose(full.eigenvalues, ref, rtol=1e-6)  # dense eigh's own error ~3e-7
    assert full.timings["solves"] > 0 and full.sturm.passed and full.method == "lanczos"


def test_sturm_count_on_a_second_thread_gives_the_same_modes(monkeypatch):
    # fem.modal.OVERLAP_STURM: the count starts from the Ritz values (fem.lanczos on_values)
    # while the vectors converge; the modes are those of the serial check, bit for bit
    import fem.modal

    K, M = beam(300)
    seen = []

    def spy(*args, **kw):
        if kw.get("on_values") is not None:
            cb = kw["on_values"]
            kw["on_values"] = lambda lam: (seen.append(lam.copy()), cb(lam))
        return block_lanczos(*args, **kw)

    monkeypatch.setattr(fem.modal, "block_lanczos", spy)
    on = solve_modes(K, M, n=12, dense_below=0)
    monkeypatch.setattr(fem.modal, "OVERLAP_STURM", False)
    off = solve_modes(K, M, n=12, dense_below=0)
    assert len(seen) == 1 and on.method == off.method == "lanczos"
    np.testing.assert_array_equal(on.eigenvalues, off.eigenvalues)
    np.testing.assert_array_equal(on.shapes, off.shapes)
    assert on.sturm.passed and off.sturm.passed and on.sturm.count == off.sturm.count == 12
    assert "sturm_thread" in on.timings and "sturm_thread" not in off.timings
    # the early point: from Ritz values with residuals <= 1e-5, in the same gap
    assert abs(on.sturm.point / off.sturm.point - 1) < 1e-6
    np.testing.assert_allclose(seen[0][:12], on.eigenvalues, rtol=1e-5)


def test_an_early_sturm_point_outside_the_final_gap_is_counted_again(monkeypatch):
    import fem.modal

    K, M = beam(300)
    monkeypatch.setattr(fem.modal, "OVERLAP_STURM", False)
    ref = solve_modes(K, M, n=12, dense_below=0)
    monkeypatch.setattr(fem.modal, "OVERLAP_STURM", True)

    def early_wrong(*args, **kw):  # the early point lands just below mode 12 of the final values
        cb = kw["on_values"]
        lam = ref.eigenvalues.copy()
        kw["on_values"] = lambda est: cb(np.concatenate([lam[:11], lam[11] * np.array([1 - 1e-3, 1.0]), est[13:]]))
        return block_lanczos(*args, **kw)

    monkeypatch.setattr(fem.modal, "block_lanczos", early_wrong)
    r = solve_modes(K, M, n=12, dense_below=0)
    assert r.timings["sturm_thread"] > 0  # the early count ran, and was not used
    assert r.sturm.passed and r.sturm.point == ref.sturm.point and r.sturm.count == 12
    np.testing.assert_array_equal(r.eigenvalues, ref.eigenvalues)
