"""The H∞ existence test and the central controller of a normalized continuous plant.

:class:`HinfProblem` holds a continuous generalized plant after the loop shift removing
``D22`` and the unitary/triangular normalization ``D12 = [0; I]``, ``D21 = [0 I]`` (Zhou,
Doyle & Glover 1996, sec. 17.2), with ``D1. = [D11 D12]``, ``D.1 = [D11; D21]``::

    R  = D1.'D1. - diag(γ² I, 0),     R~ = D.1 D.1' - diag(γ² I, 0)
    X  = Ric([[A, 0], [-C1'C1, -A']] - [[B], [-C1'D1.]] R^-1 [D1.'C1, B'])     (Chen 4.119)
    Y  = Ric([[A', 0], [-B1B1', -A]] - [[C'], [-B1D.1']] R~^-1 [D.1B1', C])    (Chen 4.120)

A controller with ``||CL||∞ < γ`` exists iff ``γ > max(σ[D1111 D1112], σ[D1111; D1121])``,
both Hamiltonians are in dom(Ric) with ``X ≥ 0``, ``Y ≥ 0`` and ``ρ(XY) < γ²`` (ZDG Thm 17.1).

Scale-aware tests (the oracle of the γ iteration must not depend on the size of ``X`` or
``Y``): semidefiniteness is read from the orthonormal basis ``[X1; X2]`` of the stable
invariant subspace, ``X = X2 X1^-1``, through the congruent matrix ``X1' X2 = X1' X X1``
(same inertia, entries bounded by 1/2): an absolute floor there is a floor relative to the
problem, so a numerically zero ``Y`` or exact zero rows of ``Y`` (states that no disturbance
reaches) read as zero, not as negative eigenvalues. The spectral-radius test uses the same
bases, as the finite eigenvalues of a pencil built from ``X1, X2, Y1, Y2`` (no inverse, no
product of the two widely scaled solutions).

The central controller (Chen (4.122)-(4.124), ZDG Thm 17.1)::

    F = -R^-1 (D1.'C1 + B'X) = [F11; F12; F2],   L = -(B1D.1' + YC') R~^-1 = [L11 L12 L2]
    Z = (I - γ^-2 Y X)^-1
    DK = -D1121 D1111'(γ² I - D1111 D1111')^-1 D1112 - D1122
    BK = -Z L2 + Z (B2 + L12) DK,   CK = F2 - DK (C2 + F12),   AK = A + B F - BK (C2 + F12)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ._lti import Partition, rank_check
from .errors import SynthesisError
from .riccati import ric_basis, solve_care

__all__ = ["HinfProblem", "Existence"]

_D12_HINT = "every control input must be penalized in the performance outputs (add a control-effort weight, or use regularize=True)"
_D21_HINT = "every measurement needs its own noise input (add sensor noise, or use regularize=True)"

#: absolute floor of the semidefiniteness test on X1'X2 (entries bounded by 1/2; rounding in
#: the Schur vectors of a 2n x 2n Hamiltonian is ~ n eps cond)
PSD_FLOOR = 1e-9


@dataclass
class Existence:
    """Outcome of the existence test at one γ.

    ``ok``: all conditions hold; ``reason``: the failing condition; ``margin``: how far the
    decisive quantity was from its threshold, relative (small: the verdict is numerically
    fragile); ``data``: the Riccati solutions for the central controller.
    """

    ok: bool
    reason: str = ""
    margin: float = np.inf
    data: tuple | None = None


class HinfProblem:
    """Continuous plant with ``D22`` dropped, ``D12 = [0; I]``, ``D21 = [0 I]`` (ZDG 17.2).

    Parameters
    ----------
    A, B, C, D : arrays
        Scaled continuous generalized plant ``[w; u] -> [z; y]`` (``D22`` is ignored: the
        caller removes it by the loop shift).
    part : Partition
        Its sizes.
    """

    def __init__(self, A, B, C, D, part: Partition):
        B1, B2, C1, C2, D11, D12, D21, _ = part.split(B, C, D)
        p1, m1, m2, p2 = part.nz, part.nw, part.nu, part.ny
        rank_check(D12, "col", "D12 (controls -> performance outputs)", _D12_HINT)
        rank_check(D21, "row", "D21 (disturbances -> measurements)", _D21_HINT)
        Qf, Rf = np.linalg.qr(D12, mode="complete")  # D12 = Qz [0; Ru]
        Ru = Rf[:m2]
        Thz = np.hstack([Qf[:, m2:], Qf[:, :m2]])
        Qf2, Rf2 = np.linalg.qr(D21.T, mode="complete")  # D21 = [0 Ry] Thw'
        Ry = Rf2[:p2].T
        Thw = np.hstack([Qf2[:, p2:], Qf2[:, :p2]])
        self.Rui = np.linalg.inv(Ru)  # u = Rui u~
        self.Ryi = np.linalg.inv(Ry)  # y~ = Ryi y
        self.A = A
        self.B1 = B1 @ Thw
        self.B2 = B2 @ self.Rui
        self.C1 = Thz.T @ C1
        self.C2 = self.Ryi @ C2
        self.D11 = Thz.T @ D11 @ Thw
        self.sizes = (p1, m1, m2, p2)
        n = A.shape[0]
        self.n = n
        self.t = np.ones(n)
        self.fallback = False
        self.calls = 0
        self.B = np.hstack([self.B1, self.B2])
        self.C = np.vstack([self.C1, self.C2])
        D12n = np.vstack([np.zeros((p1 - m2, m2)), np.eye(m2)])
        D21n = np.hstack([np.zeros((p2, m1 - p2)), np.eye(p2)])
        self.D1d = np.hstack([self.D11, D12n])  # D1.
        self.Dd1 = np.vstack([self.D11, D21n])  # D.1
        self.DtD = self.D1d.T @ self.D1d
        self.DDt = self.Dd1 @ self.Dd1.T
        self._products()
        d = self.D11
        self.D1111 = d[: p1 - m2, : m1 - p2]
        self.D1112 = d[: p1 - m2, m1 - p2 :]
        self.D1121 = d[p1 - m2 :, : m1 - p2]
        self.D1122 = d[p1 - m2 :, m1 - p2 :]

    def _products(self) -> None:
        self.Q0 = self.C1.T @ self.C1
        self.P0 = self.B1 @ self.B1.T
        self.SC = self.D1d.T @ self.C1  # D1.'C1
        self.SB = self.Dd1 @ self.B1.T  # D.1 B1'

    def rescale_states(self, t: np.ndarray) -> None:
        """Diagonal state scaling ``x = diag(t) x~`` (γ-independent products updated)."""
        ti = 1.0 / t
        self.A = self.A * ti[:, None] * t[None, :]
        for name in ("B1", "B2", "B"):
            setattr(self, name, getattr(self, name) * ti[:, None])
        for name in ("C1", "C2", "C"):
            setattr(self, name, getattr(self, name) * t[None, :])
        self._products()
        self.t = self.t * t

    def gamma_floor(self) -> float:
        """``max(σ[D1111 D1112], σ[D1111; D1121])`` (0 for D11 = 0)."""
        a = np.hstack([self.D1111, self.D1112])
        b = np.vstack([self.D1111, self.D1121])
        na = np.linalg.norm(a, 2) if a.size else 0.0
        nb = np.linalg.norm(b, 2) if b.size else 0.0
        return float(max(na, nb))

    def hamiltonians(self, gamma: float):
        """(Hx, Jy, R, Rt) at ``gamma`` (None, None, R, Rt if R or R~ is singular)."""
        p1, m1 = self.sizes[:2]
        g2 = gamma * gamma
        R = self.DtD.copy()
        R[:m1, :m1] -= g2 * np.eye(m1)
        Rt = self.DDt.copy()
        Rt[:p1, :p1] -= g2 * np.eye(p1)
        try:
            RiSC = np.linalg.solve(R, self.SC)
            RiB = np.linalg.solve(R, self.B.T)
            RtiSB = np.linalg.solve(Rt, self.SB)
            RtiC = np.linalg.solve(Rt, self.C)
        except np.linalg.LinAlgError:
            return None, None, R, Rt
        Ah = self.A - self.B @ RiSC
        Hx = np.block([[Ah, -self.B @ RiB], [-(self.Q0 - self.SC.T @ RiSC), -Ah.T]])
        Aj = self.A.T - self.C.T @ RtiSB
        Jy = np.block([[Aj, -self.C.T @ RtiC], [-(self.P0 - self.SB.T @ RtiSB), -Aj.T]])
        return Hx, Jy, R, Rt

    def _basis_pencil(self, which: str, R):
        """Stable-subspace basis from SciPy's balanced pencil solver (fallback path)."""
        try:
            if which == "X":
                X = solve_care(self.A, self.B, self.Q0, R, self.SC.T, rtol=1e-6, name="H-inf X Riccati (4.119)")
            else:
                X = solve_care(self.A.T, self.C.T, self.P0, R, self.SB.T, rtol=1e-6, name="H-inf Y Riccati (4.120)")
        except SynthesisError:
            return None
        U, _ = np.linalg.qr(np.vstack([np.eye(self.n), X]))
        return U[: self.n], U[self.n :]

    def existence(self, gamma: float) -> Existence:
        """The existence conditions at ``gamma`` (see the module docstring)."""
        self.calls += 1
        g0 = self.gamma_floor()
        if gamma <= g0 * (1 + 1e-12):
            return Existence(False, "gamma below the D11 bound", (g0 - gamma) / max(g0, 1e-300))
        Hx, Jy, R, Rt = self.hamiltonians(gamma)
        if Hx is None:
            return Existence(False, "R is singular", 0.0)
        bases = {}
        for name, H, Rm in (("X", Hx, R), ("Y", Jy, Rt)):
            b, why = ric_basis(H)
            if b is None and "imaginary axis" in why:
                return Existence(False, f"{name} Riccati: {why}", 0.0)
            if self.fallback and (b is None or _min_eig(b) < -PSD_FLOOR):
                b = self._basis_pencil(name, Rm) or b
            if b is None:
                return Existence(False, f"{name} Riccati ({'4.119' if name == 'X' else '4.120'}): {why}", 0.0)
            lam = _min_eig(b)
            if lam < -PSD_FLOOR:
                return Existence(False, f"{name} is not positive semidefinite (min eig of X1'X2 {lam:.3g})",
                                 -lam / PSD_FLOOR - 1.0)
            bases[name] = b
        (X1, X2), (Y1, Y2) = bases["X"], bases["Y"]
        rho = _spectral_radius_xy(bases["X"], bases["Y"])
        g2 = gamma * gamma
        if not rho < g2 * (1 - 1e-10):
            return Existence(False, f"rho(XY) = {rho:.6g} >= gamma^2 = {g2:.6g}", (rho - g2) / g2)
        X = _sym(sla.solve(X1.T, X2.T).T)
        Y = _sym(sla.solve(Y1.T, Y2.T).T)
        return Existence(True, "", (g2 - rho) / g2, (X, Y, R, Rt))

    def controller(self, gamma: float, data):
        """Central controller ``(AK, BK, CK, DK)`` at ``gamma`` for the un-normalized
        signals of the scaled plant (controller states in this problem's coordinates)."""
        X, Y, R, Rt = data
        n, (p1, m1, m2, p2) = self.n, self.sizes
        F = -np.linalg.solve(R, self.SC + self.B.T @ X)
        L = -np.linalg.solve(Rt.T, (self.SB.T + Y @ self.C.T).T).T
        F1, F2 = F[:m1], F[m1:]
        F12 = F1[m1 - p2 :]
        L1, L2 = L[:, :p1], L[:, p1:]
        L12 = L1[:, p1 - m2 :]
        g2 = gamma * gamma
        if self.D1111.size:
            DK = -self.D1121 @ self.D1111.T @ np.linalg.solve(
                g2 * np.eye(p1 - m2) - self.D1111 @ self.D1111.T, self.D1112
            ) - self.D1122
        else:
            DK = -self.D1122
        Z = np.linalg.inv(np.eye(n) - Y @ X / g2)
        BK = -Z @ L2 + Z @ (self.B2 + L12) @ DK
        CK = F2 - DK @ (self.C2 + F12)
        AK = self.A + self.B @ F - BK @ (self.C2 + F12)
        return AK, BK @ self.Ryi, self.Rui @ CK, self.Rui @ DK @ self.Ryi

    def h2_limits(self):
        """(X2, Y2): the γ → ∞ (H2) Riccati solutions, or None if they do not exist."""
        m1, p1 = self.sizes[1], self.sizes[0]
        D12 = self.D1d[:, m1:]
        D21 = self.Dd1[p1:, :]
        try:
            X2 = solve_care(self.A, self.B2, self.Q0, D12.T @ D12, self.C1.T @ D12, rtol=1e-4)
            Y2 = solve_care(self.A.T, self.C2.T, self.P0, D21 @ D21.T, self.B1 @ D21.T, rtol=1e-4)
        except SynthesisError:
            return None
        return X2, Y2


def _sym(M):
    return 0.5 * (M + M.T)


def _min_eig(basis) -> float:
    """Smallest eigenvalue of ``X1'X2`` (congruent to ``X``; entries bounded by 1/2)."""
    X1, X2 = basis
    return float(np.linalg.eigvalsh(_sym(X1.T @ X2))[0])


def _spectral_radius_xy(bx, by) -> float:
    """``ρ(XY)`` from the stable-subspace bases, without forming ``X``, ``Y`` or their
    product: the finite eigenvalues of the pencil

        [[0, Y2], [X2, -Y1]] - λ [[X1, 0], [0, 0]]

    are those of ``YX`` (``X2 u = Y1 v``, ``Y2 v = λ X1 u`` ⇒ ``Y X w = λ w``, ``w = X1 u``); its
    blocks are bounded by 1, so QZ gives ``ρ`` to an accuracy set by the eigenvalue's own
    conditioning, not by the spread of ``X`` and ``Y`` (which spans 16 decades for lightly
    damped and rigid-body servo plants)."""
    (X1, X2), (Y1, Y2) = bx, by
    n = X1.shape[0]
    Z = np.zeros((n, n))
    al, be = sla.eigvals(np.block([[Z, Y2], [X2, -Y1]]), np.block([[X1, Z], [Z, Z]]),
                         homogeneous_eigvals=True, check_finite=False)
    # the n infinite eigenvalues come out with beta = 0 exactly (zero blocks); keep the n
    # largest |beta/alpha| as the finite ones
    order = np.argsort(-np.abs(be) / np.maximum(np.abs(al), 1e-300))[:n]
    al, be = al[order], be[order]
    if np.any(np.abs(be) <= 1e-14 * np.abs(al)):
        return np.inf
    return float(np.max(np.abs(al / be))) if n else 0.0
