"""Largest eigenvalue of D K D (placement.top_eig): the compiled kernel (numba, optional)
against numpy's eigvalsh, including its bisection fallback, zero and non-finite inputs."""

import numpy as np
import pytest

from placement.top_eig import TAU, compiled_available, top_eig, top_eig_compiled, top_eig_numpy

needs_numba = pytest.mark.skipif(not compiled_available(), reason="numba (the fast extra) not installed")


def _spd(m: int, rng) -> np.ndarray:
    X = rng.standard_normal((m, m))
    return X @ X.T + 0.1 * np.eye(m)


@needs_numba
@pytest.mark.parametrize("m", [2, 3, 6, 16, 17])
def test_compiled_matches_eigvalsh_on_graded_matrices(m):
    # gains over 16 decades (cond(D K D) up to ~1e32): lambda_max to ~m eps relative on both
    # paths (||P|| = lambda_max), and a batch that is not a multiple of the 8-matrix groups
    rng = np.random.default_rng(m)
    K = _spd(m, rng)
    d = 10.0 ** rng.uniform(-8, 8, size=(203, m)) * rng.choice([-1.0, 1.0], size=(203, m))
    np.testing.assert_allclose(top_eig_compiled(K, d), top_eig_numpy(K, d), rtol=1e-13)


@needs_numba
def test_compiled_bisection_fallback_and_degenerate_rows():
    from placement._top_eig_kernel import top_eig_kernel

    rng = np.random.default_rng(7)
    K = _spd(16, rng)
    d = rng.uniform(0.5, 2.0, size=(40, 16))
    d[3] = 0.0  # zero matrix: lambda_max = 0
    d[5, :15] = 0.0  # rank one: lambda_max = K_ii d_i^2
    ref = top_eig_numpy(K, d)
    out = np.empty(40)
    for lanes in (1, 8, 64):  # full groups, a partial last group, one partial group
        top_eig_kernel(K, d, -1.0, out, lanes)  # a certificate that cannot hold: every matrix by bisection
        np.testing.assert_allclose(out, ref, rtol=1e-14, atol=0)
    got = top_eig_compiled(K, d)
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=0)
    assert got[3] == 0.0 and got[5] == pytest.approx(K[15, 15] * d[5, 15] ** 2, rel=1e-14)
    d[9, 2] = np.nan
    assert np.isnan(top_eig_compiled(K, d)[9]) and np.isfinite(top_eig_compiled(K, d)[10])
    assert 0 < TAU < 1e-12


def test_numpy_path_is_forced_by_the_environment(monkeypatch):
    import placement.top_eig as te

    calls = []
    monkeypatch.setattr(te, "top_eig_compiled", lambda K, d: calls.append(1) or top_eig_numpy(K, d))
    K, d = np.eye(4), np.ones((3, 4))
    monkeypatch.setenv(te.ENV_VAR, "numpy")
    np.testing.assert_allclose(top_eig(K, d), 1.0)
    assert calls == []
    monkeypatch.delenv(te.ENV_VAR)
    top_eig(K, d)
    assert calls == ([1] if compiled_available() else [])
