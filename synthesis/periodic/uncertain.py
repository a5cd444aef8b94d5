"""Uncertain periodic plants in the LFT form of Conway & Horowitz (section 2.3, form (2)).

The plant ``H^u`` has inputs ``[w∞; w; u]`` and outputs ``[z∞; z; y]``::

    x_{k+1} = A x + B1 w∞ + B2 w + B3 u
    z∞_k    = C1 x + D11 w∞ + D12 w + D13 u
    z_k     = C2 x + D21 w∞ + D22 w + D23 u
    y_k     = C3 x + D31 w∞ + D32 w            (D33 = 0)
    w∞_k    = Δ_k z∞_k,  Δ_k = diag(α¹ I_m(1), ..., α^q I_m(q)),  |αⁱ| ≤ 1

(repeated real scalars). With a controller inside the loop the closed loop has the
realization (2) with E¹¹ = E²¹ = E^x1, E¹² = E²² = E^x2, E¹⁴ = E²⁴ = E^x4.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import SynthesisError
from .system import PeriodicSS, periodic_lft

__all__ = ["UncertainPeriodicSS", "ClosedLoopLFT", "close_uncertain_loop"]


class UncertainPeriodicSS:
    """Periodic plant with structured real parametric uncertainty (LFT form).

    Parameters
    ----------
    plant : PeriodicSS
        Inputs ``[w∞ (nd); w (nw); u (ncon)]``, outputs ``[z∞ (nd); z (nz); y (nmeas)]``.
    blocks : sequence of int
        Multiplicities m(i) of the repeated real scalars; ``sum(blocks) = nd``.
    nmeas, ncon : int
        Numbers of measurements and control inputs.
    output_names, input_names, delta_names : optional lists of str
        Names of the performance outputs z, disturbances w and uncertainties.
    """

    def __init__(self, plant: PeriodicSS, blocks: Sequence[int], nmeas: int, ncon: int,
                 output_names=None, input_names=None, delta_names=None):
        self.plant = plant
        self.blocks = [int(b) for b in blocks]
        if any(b < 1 for b in self.blocks):
            raise SynthesisError(f"UncertainPeriodicSS: block sizes must be >= 1, got {self.blocks}")
        self.nd = sum(self.blocks)
        self.nmeas, self.ncon = int(nmeas), int(ncon)
        self.nw = plant.ninputs - self.nd - self.ncon
        self.nz = plant.noutputs - self.nd - self.nmeas
        if self.nw < 0 or self.nz < 0:
            raise SynthesisError(
                f"UncertainPeriodicSS: plant with {plant.ninputs} inputs/{plant.noutputs} outputs "
                f"is too small for nd={self.nd}, ncon={ncon}, nmeas={nmeas}")
        self.output_names = list(output_names) if output_names else [f"z{i}" for i in range(self.nz)]
        self.input_names = list(input_names) if input_names else [f"w{i}" for i in range(self.nw)]
        self.delta_names = list(delta_names) if delta_names else [f"delta{i}" for i in range(len(self.blocks))]
        for k in range(plant.N):
            D33 = plant.D[k][-self.nmeas:, -self.ncon:]
            if np.any(D33 != 0):
                raise SynthesisError(f"UncertainPeriodicSS: D33 (u to y) must be zero, nonzero at k={k}")

    @property
    def N(self) -> int:
        return self.plant.N

    @property
    def nstates(self) -> int:
        return self.plant.nstates

    def parts(self, k: int) -> dict[str, np.ndarray]:
        """The partitioned matrices A, B1..B3, C1..C3, D11..D33 at time k."""
        P, nd, nw, nz = self.plant, self.nd, self.nw, self.nz
        ci = [0, nd, nd + nw, P.ninputs]
        ro = [0, nd, nd + nz, P.noutputs]
        B, C, D = P.B[k], P.C[k], P.D[k]
        out = {"A": P.A[k]}
        for j in range(3):
            out[f"B{j + 1}"] = B[:, ci[j]:ci[j + 1]]
            out[f"C{j + 1}"] = C[ro[j]:ro[j + 1]]
            for i in range(3):
                out[f"D{j + 1}{i + 1}"] = D[ro[j]:ro[j + 1], ci[i]:ci[i + 1]]
        return out

    def delta_matrix(self, alpha: Sequence[float]) -> np.ndarray:
        """Δ = diag(α¹ I_m(1), ..., α^q I_m(q)) for one uncertainty vector α (q,)."""
        alpha = np.asarray(alpha, dtype=float).reshape(-1)
        if alpha.size != len(self.blocks):
            raise SynthesisError(f"delta has {alpha.size} entries, the plant has {len(self.blocks)} uncertainties")
        return np.diag(np.repeat(alpha, self.blocks))

    def sample(self, alpha: Sequence[float] | None = None) -> PeriodicSS:
        """The plant for a fixed uncertainty α (upper LFT with w∞ = Δ z∞): inputs [w; u],
        outputs [z; y]. ``alpha=None`` gives the nominal plant (Δ = 0)."""
        nd = self.nd
        P = self.plant
        if alpha is None or nd == 0:
            return P.subsystem(outputs=slice(nd, None), inputs=slice(nd, None))
        Dl = self.delta_matrix(alpha)
        A, B, C, D = [], [], [], []
        for k in range(P.N):
            Bk, Ck, Dk = P.B[k], P.C[k], P.D[k]
            D11 = Dk[:nd, :nd]
            try:
                Phi = np.linalg.solve(np.eye(nd) - Dl @ D11, Dl)
            except np.linalg.LinAlgError:
                raise SynthesisError(f"uncertain plant: I - Δ D11 singular at k={k} (ill-posed LFT)") from None
            A.append(P.A[k] + Bk[:, :nd] @ Phi @ Ck[:nd])
            B.append(Bk[:, nd:] + Bk[:, :nd] @ Phi @ Dk[:nd, nd:])
            C.append(Ck[nd:] + Dk[nd:, :nd] @ Phi @ Ck[:nd])
            D.append(Dk[nd:, nd:] + Dk[nd:, :nd] @ Phi @ Dk[:nd, nd:])
        return PeriodicSS(A, B, C, D, P.dt)

    def scaled_uncertainty(self, fraction) -> "UncertainPeriodicSS":
        """The plant with every uncertainty range multiplied by ``fraction`` (one value, or
        one per uncertainty): the w∞ input channels are scaled, which is exactly Δ → sΔ.

        >>> from synthesis.periodic.conway import conway_plant
        >>> P = conway_plant()
        >>> Ph = P.scaled_uncertainty(0.5)
        >>> import numpy as np
        >>> bool(np.allclose(Ph.sample([1, -1, 0.5]).A[0], P.sample([0.5, -0.5, 0.25]).A[0]))
        True
        """
        s = np.asarray(fraction, dtype=float).reshape(-1)
        if s.size == 1:
            s = np.repeat(s, len(self.blocks))
        if s.size != len(self.blocks) or np.any(~np.isfinite(s)) or np.any(s < 0):
            raise SynthesisError(f"scaled_uncertainty: one fraction >= 0 or one per uncertainty "
                                 f"({len(self.blocks)}), got {np.asarray(fraction).tolist()!r}")
        col = np.repeat(s, self.blocks)
        P = self.plant
        B = [b.copy() for b in P.B]
        D = [d.copy() for d in P.D]
        for k in range(P.N):
            B[k][:, :self.nd] *= col
            D[k][:, :self.nd] *= col
        return UncertainPeriodicSS(PeriodicSS(P.A, B, P.C, D, P.dt), self.blocks, self.nmeas,
                                   self.ncon, self.output_names, self.input_names,
                                   self.delta_names)

    def random_deltas(self, n: int, seed: int | None = 0) -> np.ndarray:
        """(n, q) uniform samples of the uncertainties on [-1, 1]."""
        return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(n, len(self.blocks)))


@dataclass
class ClosedLoopLFT:
    """Closed loop with the controller inside, in the form (2) (lists over k).

    A (nx, nx), E13 (nx, nd), B (nx, nw), E11 (nd, nx), E14 (nd, nd), E12 (nd, nw),
    C (nz, nx), E23 (nz, nd), D (nz, nw); ``blocks`` the uncertainty structure.
    """

    A: list
    E13: list
    B: list
    E11: list
    E14: list
    E12: list
    C: list
    E23: list
    D: list
    blocks: list
    dt: float | bool = True

    @property
    def N(self) -> int:
        return len(self.A)

    @property
    def nd(self) -> int:
        return sum(self.blocks)

    def realize(self, alpha: Sequence[float] | None = None) -> PeriodicSS:
        """Closed-loop periodic system w -> z for a fixed uncertainty (None: nominal)."""
        if alpha is None or self.nd == 0:
            return PeriodicSS(self.A, self.B, self.C, self.D, self.dt)
        Dl = np.diag(np.repeat(np.asarray(alpha, dtype=float), self.blocks))
        A, B, C, D = [], [], [], []
        for k in range(self.N):
            Phi = np.linalg.solve(np.eye(self.nd) - Dl @ self.E14[k], Dl)
            A.append(self.A[k] + self.E13[k] @ Phi @ self.E11[k])
            B.append(self.B[k] + self.E13[k] @ Phi @ self.E12[k])
            C.append(self.C[k] + self.E23[k] @ Phi @ self.E11[k])
            D.append(self.D[k] + self.E23[k] @ Phi @ self.E12[k])
        return PeriodicSS(A, B, C, D, self.dt)


def close_uncertain_loop(Pu: UncertainPeriodicSS, K: PeriodicSS) -> ClosedLoopLFT:
    """Bring the controller K (y -> u) inside the uncertain plant: realization (2)."""
    CL = periodic_lft(Pu.plant, K, Pu.nmeas, Pu.ncon)
    nd = Pu.nd
    return ClosedLoopLFT(
        A=CL.A, E13=[b[:, :nd] for b in CL.B], B=[b[:, nd:] for b in CL.B],
        E11=[c[:nd] for c in CL.C], E14=[d[:nd, :nd] for d in CL.D], E12=[d[:nd, nd:] for d in CL.D],
        C=[c[nd:] for c in CL.C], E23=[d[nd:, :nd] for d in CL.D], D=[d[nd:, nd:] for d in CL.D],
        blocks=list(Pu.blocks), dt=CL.dt)
