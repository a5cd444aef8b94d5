"""The controller parametrization of :func:`synthesis.multimodel.multimodel_syn` (Karimi &
Kammer 2017, Sec. 3): the right coprime factorization of the initial controller on a
fixed stable basis ``φ(z) = (zI − A_b)^{-1} b`` (eq. (1) of :mod:`synthesis.multimodel`),
extra basis poles, the controller (2) of the parameters, and its well-conditioned
realization.
"""

from __future__ import annotations

import control as ct
import numpy as np

from .errors import SynthesisError

__all__: list[str] = []  # private to synthesis.multimodel


def _coprime_basis(K0: ct.StateSpace):
    """(A_b, b, θ_0 = (c_y, d_x, C_x)) of the right coprime factorization (1) of ``K0``."""
    import scipy.linalg as sla

    from .riccati import solve_dare

    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(M, float)) for M in (K0.A, K0.B, K0.C, K0.D))
    n = Ak.shape[0]
    if K0.ninputs != 1:
        raise SynthesisError("multimodel_syn: the controller must have one input (the PES)")
    if n == 0:
        return Ak, Bk, np.zeros(0), Dk[:, 0], np.zeros((K0.noutputs, 0))
    F = np.zeros((1, n))
    # real poles on or outside the unit circle (integrators): rank-one shifts to z = 0.95,
    # leaving the other poles where they are (w the left eigenvector: w^T (A + b F) =
    # (λ − δ) w^T, and w^T v_j = 0 for the other right eigenvectors)
    for _ in range(n):
        lam, W = sla.eig(Ak + Bk @ F, left=True, right=False)
        bad = [i for i in range(n) if abs(lam[i]) >= 1.0 - 1e-6 and abs(lam[i].imag) < 1e-9]
        if not bad:
            break
        i = bad[0]
        w = np.real(W[:, i])
        wb = float(w @ Bk[:, 0])
        if abs(wb) < 1e-12 * np.linalg.norm(w) * np.linalg.norm(Bk):
            raise SynthesisError("multimodel_syn: the initial controller has an uncontrollable unit-circle pole")
        F = F - (float(lam[i].real) - 0.95) * w[None, :] / wb
    if max(abs(np.linalg.eigvals(Ak + Bk @ F))) >= 1.0 - 1e-6:
        # complex unit-circle or unstable pairs: LQR with a small state weight
        scale = max(np.linalg.norm(Bk), 1e-300) ** 2
        A1 = Ak + Bk @ F
        X = solve_dare(A1, Bk, 1e-3 * scale * np.eye(n) / n, np.eye(1))
        F = F - np.linalg.solve(np.eye(1) + Bk.T @ X @ Bk, Bk.T @ X @ A1)
    Ab = Ak + Bk @ F
    if max(abs(np.linalg.eigvals(Ab))) >= 1.0:
        raise SynthesisError("multimodel_syn: could not stabilize the initial controller's basis")
    return Ab, Bk, F[0], Dk[:, 0], Ck + Dk @ F


def _augment(Ab, b, cy, Cx, poles):
    """Append basis states with the given poles (2 × 2 real blocks for complex pairs)."""
    blocks, bs = [], []
    for z in poles:
        z = complex(z)
        if abs(z) >= 1.0:
            raise SynthesisError(f"multimodel_syn: extra pole {z} is not inside the unit circle")
        if abs(z.imag) > 1e-12:
            blocks.append(np.array([[z.real, abs(z.imag)], [-abs(z.imag), z.real]]))
            bs.append(np.array([[0.0], [1.0]]))
        else:
            blocks.append(np.array([[z.real]]))
            bs.append(np.array([[1.0]]))
    if not blocks:
        return Ab, b, cy, Cx
    import scipy.linalg as sla

    Ab2 = sla.block_diag(Ab, *blocks)
    b2 = np.vstack([b] + bs)
    k = Ab2.shape[0] - Ab.shape[0]
    return Ab2, b2, np.concatenate([cy, np.zeros(k)]), np.hstack([Cx, np.zeros((Cx.shape[0], k))])


def _controller(Ab, b, cy, dx, Cx, dt, names) -> ct.StateSpace:
    """Equation (2)."""
    A = Ab - b @ cy[None, :]
    C = Cx - dx[:, None] @ cy[None, :]
    return ct.ss(A, b, C, dx[:, None], dt, inputs=["pes"], outputs=names)


def _conditioned(K: ct.StateSpace) -> ct.StateSpace:
    """The same controller in a well-conditioned realization: real Schur form (orthogonal),
    then a diagonal power-of-two balancing (:func:`synthesis._lti.balance_states`). The
    coprime-factor realization (2) is strongly non-normal (‖A‖ ~ 1e7 on the IEEJ design);
    this one had ‖A‖ ~ 2e4, and the periodic-Lyapunov variance of its loops agrees with a
    frequency-domain quadrature to 3e-4 where the raw realization was 2 % off."""
    import scipy.linalg as sla

    from ._lti import balance_states

    A, B, C, D = (np.atleast_2d(np.asarray(M, float)) for M in (K.A, K.B, K.C, K.D))
    if not K.nstates:
        return K
    T, Z = sla.schur(A, output="real")
    A2, B2, C2, _ = balance_states(T, Z.T @ B, C @ Z)
    return ct.ss(A2, B2, C2, D, K.dt, inputs=list(K.input_labels), outputs=list(K.output_labels))


def _unpack(theta, n, p):
    cy = theta[:n]
    dx = theta[n:n + p]
    Cx = theta[n + p:].reshape(p, n)
    return cy, dx, Cx
