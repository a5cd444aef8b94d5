"""Riccati helpers: residuals, stabilizing property, agreement with SciPy, clear errors."""

import numpy as np
import pytest
import scipy.linalg as sla

from synthesis import SynthesisError, care_residual, dare_residual, solve_care, solve_dare
from synthesis.riccati import ric


def _random(n, m, seed):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    Cq = rng.standard_normal((n, n))
    return A, B, Cq @ Cq.T + 0.1 * np.eye(n), np.eye(m) * 0.5, 0.05 * rng.standard_normal((n, m))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_care_matches_scipy_and_residual(seed):
    A, B, Q, R, S = _random(8, 3, seed)
    X = solve_care(A, B, Q, R, S)
    # independent: SciPy without balancing; relative agreement ~ conditioning * eps
    X2 = sla.solve_continuous_are(A, B, Q, R, s=S, balanced=False)
    assert np.allclose(X, X2, rtol=1e-8, atol=1e-10 * np.abs(X2).max())
    assert care_residual(X, A, B, Q, R, S) < 1e-10
    K = np.linalg.solve(R, B.T @ X + S.T)
    assert np.all(np.linalg.eigvals(A - B @ K).real < 0)


@pytest.mark.parametrize("seed", [0, 1])
def test_dare_residual_and_stability(seed):
    A, B, Q, R, S = _random(6, 2, seed)
    A = A / np.max(np.abs(np.linalg.eigvals(A))) * 1.3  # unstable open loop
    X = solve_dare(A, B, Q, R, S)
    assert dare_residual(X, A, B, Q, R, S) < 1e-10
    K = np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + S.T)
    assert np.all(np.abs(np.linalg.eigvals(A - B @ K)) < 1)


def test_scalar_closed_forms():
    # x' = x + u, q = r = 1:  X = 1 + sqrt(2)
    assert solve_care([[1.0]], [[1.0]], [[1.0]], [[1.0]])[0, 0] == pytest.approx(1 + np.sqrt(2), rel=1e-12)
    # x+ = 2x + u, q = r = 1: X^2 - 4X - 1 = 0 -> X = 2 + sqrt(5)
    assert solve_dare([[2.0]], [[1.0]], [[1.0]], [[1.0]])[0, 0] == pytest.approx(2 + np.sqrt(5), rel=1e-12)


def test_ric_hamiltonian_equals_care():
    A, B, Q, R, _ = _random(5, 2, 3)
    H = np.block([[A, -B @ np.linalg.solve(R, B.T)], [-Q, -A.T]])
    X, why = ric(H)
    assert why == ""
    assert np.allclose(X, solve_care(A, B, Q, R), rtol=1e-9)


def test_ric_reports_imaginary_axis():
    # undamped oscillator, no control: Hamiltonian eigenvalues on the imaginary axis
    A = np.array([[0.0, 1.0], [-1.0, 0.0]])
    H = np.block([[A, np.zeros((2, 2))], [-np.zeros((2, 2)), -A.T]])
    X, why = ric(H)
    assert X is None and "imaginary" in why


def test_errors_name_the_equation():
    # (A, B) not stabilizable: unstable mode without input
    A = np.diag([1.0, -1.0])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(SynthesisError, match="my equation"):
        solve_care(A, B, np.eye(2), np.eye(1), name="my equation")
    with pytest.raises(SynthesisError, match="Q is not symmetric"):
        solve_care(A, B, np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(1))
    with pytest.raises(SynthesisError, match="NaN"):
        solve_dare(A, B, np.eye(2) * np.nan, np.eye(1))


def test_repeated_equation_is_solved_once(monkeypatch):
    """The same DARE / CARE asked again is answered from the memo (scipy not called), as a
    copy the caller may modify; one changed entry, another rtol, or another name is a new
    equation."""
    import synthesis.riccati as ric_mod

    calls = []
    for fn in ("solve_discrete_are", "solve_continuous_are"):
        real = getattr(sla, fn)
        monkeypatch.setattr(ric_mod.sla, fn, lambda *a, _r=real, _n=fn, **k: calls.append(_n) or _r(*a, **k))
    A, B, Q, R, S = _random(6, 2, 7)
    Ad = A / np.max(np.abs(np.linalg.eigvals(A))) * 0.9
    X1 = solve_dare(Ad, B, Q, R, S, name="eq")
    X1[0, 0] += 1.0  # the caller's copy
    X2 = solve_dare(Ad, B, Q, R, S, name="eq")
    assert calls == ["solve_discrete_are"]
    assert X2[0, 0] == pytest.approx(X1[0, 0] - 1.0, rel=1e-15)
    assert dare_residual(X2, Ad, B, Q, R, S) < 1e-10
    A2 = Ad.copy()
    A2[1, 2] += 1e-12
    solve_dare(A2, B, Q, R, S, name="eq")
    solve_dare(Ad, B, Q, R, S, name="eq", rtol=1e-8)
    solve_dare(Ad, B, Q, R, S, name="another")
    assert calls == ["solve_discrete_are"] * 4
    solve_care(A, B, Q, R, S)
    solve_care(A, B, Q, R, S)
    assert calls[4:] == ["solve_continuous_are"]
