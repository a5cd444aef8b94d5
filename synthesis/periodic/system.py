"""Periodic (LPTV) discrete-time state-space systems (Conway & Horowitz, section 2.1).

A system of period ``N``

    x_{k+1} = A_k x_k + B_k w_k,    z_k = C_k x_k + D_k w_k,    (A_{k+N} = A_k, ...)

is stored as four lists of ``N`` matrices. Time indices are 0-based here (the paper counts
from 1: its ``k = 1`` is our ``k = 0``). Inputs and outputs keep one size over the period; a
signal that is not available at some time step (a slow sampler, :func:`sampling_operator`)
is a zero row, exactly as the multi-rate operator Ω_k of the paper makes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from math import lcm

import control
import numpy as np

from ..errors import SynthesisError

__all__ = [
    "PeriodicSS",
    "sampling_operator",
    "apply_output_sampling",
    "periodic_lft",
    "periodic_series",
    "periodic_feedback",
    "periodic_lyapunov",
]


def _as2d(M) -> np.ndarray:
    return np.atleast_2d(np.asarray(M, dtype=float))


class PeriodicSS:
    """Discrete-time linear periodically time-varying state-space system.

    Parameters
    ----------
    A, B, C, D : sequences of N arrays
        ``A[k]`` (n, n), ``B[k]`` (n, m), ``C[k]`` (p, n), ``D[k]`` (p, m) for k = 0..N-1.
    dt : float or True
        Sampling period of the *fast* clock (one step of k), s; ``True`` if unspecified.

    Examples
    --------
    >>> import numpy as np
    >>> H = PeriodicSS([[[0.5]], [[0.2]]], [[[1.0]], [[1.0]]], [[[1.0]], [[1.0]]], [[[0.0]], [[0.0]]])
    >>> H.N, H.nstates, H.ninputs, H.noutputs
    (2, 1, 1, 1)
    >>> float(H.spectral_radius())
    0.1
    """

    def __init__(self, A, B, C, D, dt: float | bool = True):
        if not (len(A) == len(B) == len(C) == len(D)) or len(A) == 0:
            raise SynthesisError(
                f"PeriodicSS: A, B, C, D need the same positive number of time steps, got "
                f"{len(A)}, {len(B)}, {len(C)}, {len(D)}"
            )
        self.A = [_as2d(a) for a in A]
        self.B = [_as2d(b) for b in B]
        self.C = [_as2d(c) for c in C]
        self.D = [_as2d(d) for d in D]
        self.dt = dt
        n = self.A[0].shape[1]
        m = self.B[0].shape[1]
        p = self.C[0].shape[0]
        for k in range(self.N):
            shapes = {
                "A": (self.A[k].shape, (n, n)),
                "B": (self.B[k].shape, (n, m)),
                "C": (self.C[k].shape, (p, n)),
                "D": (self.D[k].shape, (p, m)),
            }
            for name, (got, want) in shapes.items():
                if got != want:
                    raise SynthesisError(
                        f"PeriodicSS: {name}[{k}] has shape {got}, expected {want}"
                    )
            for name in "ABCD":
                if not np.all(np.isfinite(getattr(self, name)[k])):
                    raise SynthesisError(f"PeriodicSS: {name}[{k}] contains NaN or inf")

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_lti(cls, systems: Sequence[control.StateSpace] | control.StateSpace, N: int | None = None) -> "PeriodicSS":
        """Build from a sequence of N discrete ``control.StateSpace`` (one per time step), or
        from one LTI system repeated ``N`` times.

        >>> import control
        >>> G = control.ss([[0.9]], [[1.0]], [[1.0]], [[0.0]], 1e-4)
        >>> PeriodicSS.from_lti([G, G]).N
        2
        """
        if isinstance(systems, control.StateSpace):
            systems = [systems] * (N or 1)
        systems = list(systems)
        if not systems:
            raise SynthesisError("PeriodicSS.from_lti: empty sequence of systems")
        dts = set()
        for k, s in enumerate(systems):
            if not isinstance(s, control.StateSpace):
                raise SynthesisError(f"PeriodicSS.from_lti: item {k} is {type(s).__name__}, not control.StateSpace")
            if s.dt is None or s.dt == 0:
                raise SynthesisError(f"PeriodicSS.from_lti: item {k} is a continuous-time system (dt={s.dt})")
            dts.add(s.dt)
        if len(dts) > 1:
            raise SynthesisError(f"PeriodicSS.from_lti: systems have different sampling times {sorted(map(str, dts))}")
        return cls([s.A for s in systems], [s.B for s in systems], [s.C for s in systems],
                   [s.D for s in systems], dt=systems[0].dt)

    # -- sizes --------------------------------------------------------------------------
    @property
    def N(self) -> int:
        """Period (number of time steps)."""
        return len(self.A)

    @property
    def nstates(self) -> int:
        return self.A[0].shape[1]

    @property
    def ninputs(self) -> int:
        return self.B[0].shape[1]

    @property
    def noutputs(self) -> int:
        return self.C[0].shape[0]

    def __repr__(self) -> str:
        return (f"PeriodicSS(N={self.N}, states={self.nstates}, inputs={self.ninputs}, "
                f"outputs={self.noutputs}, dt={self.dt})")

    def __getitem__(self, k: int) -> control.StateSpace:
        """The frozen LTI realization at time ``k`` (mod N)."""
        k %= self.N
        return control.ss(self.A[k], self.B[k], self.C[k], self.D[k], self.dt)

    def copy(self) -> "PeriodicSS":
        return PeriodicSS([a.copy() for a in self.A], [b.copy() for b in self.B],
                          [c.copy() for c in self.C], [d.copy() for d in self.D], self.dt)

    def with_period(self, M: int) -> "PeriodicSS":
        """The same system described with period ``M`` (a multiple of N)."""
        if M % self.N:
            raise SynthesisError(f"PeriodicSS.with_period: {M} is not a multiple of the period {self.N}")
        r = M // self.N
        return PeriodicSS(self.A * r, self.B * r, self.C * r, self.D * r, self.dt)

    def shift(self, s: int) -> "PeriodicSS":
        """Time-shifted system: new step k is old step k + s."""
        idx = [(k + s) % self.N for k in range(self.N)]
        return PeriodicSS([self.A[i] for i in idx], [self.B[i] for i in idx],
                          [self.C[i] for i in idx], [self.D[i] for i in idx], self.dt)

    def subsystem(self, outputs=None, inputs=None) -> "PeriodicSS":
        """Select output rows and input columns (index arrays or slices)."""
        o = slice(None) if outputs is None else outputs
        i = slice(None) if inputs is None else inputs
        return PeriodicSS(self.A, [b[:, i] for b in self.B], [c[o, :] for c in self.C],
                          [d[o][:, i] for d in self.D], self.dt)

    # -- stability ----------------------------------------------------------------------
    def monodromy(self, k0: int = 0) -> np.ndarray:
        """State transition over one period from time ``k0``: Φ = A_{k0+N-1} ... A_{k0}."""
        n = self.nstates
        Phi = np.eye(n)
        for j in range(self.N):
            Phi = self.A[(k0 + j) % self.N] @ Phi
        return Phi

    def spectral_radius(self) -> float:
        """Spectral radius of the monodromy matrix (< 1 ⇔ exponentially stable)."""
        if self.nstates == 0:
            return 0.0
        return float(np.max(np.abs(np.linalg.eigvals(self.monodromy()))))

    def is_stable(self) -> bool:
        return self.spectral_radius() < 1.0

    # -- lifting ------------------------------------------------------------------------
    def lift(self, k0: int = 0) -> control.StateSpace:
        """Lifted LTI system (period-N block: inputs w_{k0..k0+N-1}, outputs z_{k0..}).

        ``x_{k0+N} = Φ x_{k0} + Σ_j Φ(k0+N, j+1) B_j w_j`` and
        ``z_k = C_k Φ(k, k0) x_{k0} + Σ_{j<k} C_k Φ(k, j+1) B_j w_j + D_k w_k``; the lifted
        system has sampling time ``N·dt`` and a block lower-triangular (causal) D.
        """
        N, n, m, p = self.N, self.nstates, self.ninputs, self.noutputs
        S = self.shift(k0)
        # transition products T[k] = Φ(k, 0) for k = 0..N
        T = [np.eye(n)]
        for k in range(N):
            T.append(S.A[k] @ T[-1])
        Ab = T[N]
        Bb = np.zeros((n, N * m))
        Cb = np.zeros((N * p, n))
        Db = np.zeros((N * p, N * m))
        for j in range(N):
            # Φ(N, j+1) B_j
            Mj = S.B[j]
            for i in range(j + 1, N):
                Mj = S.A[i] @ Mj
            Bb[:, j * m:(j + 1) * m] = Mj
        for k in range(N):
            Cb[k * p:(k + 1) * p] = S.C[k] @ T[k]
            Db[k * p:(k + 1) * p, k * m:(k + 1) * m] = S.D[k]
            for j in range(k):
                Mj = S.B[j]
                for i in range(j + 1, k):
                    Mj = S.A[i] @ Mj
                Db[k * p:(k + 1) * p, j * m:(j + 1) * m] = S.C[k] @ Mj
        dt = self.dt * N if not isinstance(self.dt, bool) else True
        return control.ss(Ab, Bb, Cb, Db, dt)

    # -- norms --------------------------------------------------------------------------
    def covariance(self) -> list[np.ndarray]:
        """Periodic steady-state output covariances E[z_k z_kᵀ] for unit white noise input."""
        if not self.is_stable():
            raise SynthesisError(
                f"PeriodicSS.covariance: system is unstable (monodromy spectral radius "
                f"{self.spectral_radius():.6g} >= 1)"
            )
        P = periodic_lyapunov(self.A, self.B)
        return [self.C[k] @ P[k] @ self.C[k].T + self.D[k] @ self.D[k].T for k in range(self.N)]

    def output_rms(self) -> np.ndarray:
        """(p,) time-averaged RMS value of every output for unit white noise input."""
        cov = self.covariance()
        return np.sqrt(np.mean([np.diag(c) for c in cov], axis=0))

    def l2seminorm(self) -> float:
        """ℓ2 semi-norm by the periodic Lyapunov equation:
        ``||H||² = (1/N) Σ_k tr(C_k P_k C_kᵀ + D_k D_kᵀ)``, ``P_{k+1} = A_k P_k A_kᵀ + B_k B_kᵀ``.
        """
        return float(np.sqrt(np.mean([np.trace(c) for c in self.covariance()])))


def periodic_lyapunov(A: Sequence[np.ndarray], B: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Periodic solution of ``P_{k+1} = A_k P_k A_kᵀ + B_k B_kᵀ`` (k mod N).

    Solved at k = 0 as an LTI discrete Lyapunov (Stein) equation in the monodromy matrix
    (``P_0 = Φ P_0 Φᵀ + Σ_j Φ(N, j+1) B_j B_jᵀ Φ(N, j+1)ᵀ``, by doubling), then propagated.
    Returns the list ``[P_0, ..., P_{N-1}]``.
    """
    N = len(A)
    n = A[0].shape[1]
    if n == 0:
        return [np.zeros((0, 0)) for _ in range(N)]
    Q = np.zeros((n, n))
    Phi = np.eye(n)
    for k in range(N):
        Q = A[k] @ Q @ A[k].T + B[k] @ B[k].T
        Phi = A[k] @ Phi
    try:
        P0 = _stein_doubling(Phi, Q)
    except (SynthesisError, FloatingPointError):
        P0 = None
    if P0 is None or not np.all(np.isfinite(P0)):
        P0 = _stein_schur(Phi, Q)
    P0 = 0.5 * (P0 + P0.T)
    out = [P0]
    for k in range(N - 1):
        Pk = A[k] @ out[-1] @ A[k].T + B[k] @ B[k].T
        out.append(0.5 * (Pk + Pk.T))
    return out


def _stein_schur(Phi: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Solve P = Φ P Φᵀ + Q in the complex Schur basis of Φ (Φ = U T Uᴴ, column by column
    of the triangular Stein equation, Kitagawa 1977): for monodromies whose powers grow by
    many decades before they decay (strongly non-normal, spectral radius near 1), where the
    doubling overflows. The residual is checked."""
    import warnings

    import scipy.linalg as sla

    T, U = sla.schur(Phi.astype(complex), output="complex")
    Qt = np.conj(U.T) @ Q @ U
    n = T.shape[0]
    X = np.zeros((n, n), complex)
    # X = T X Tᴴ + Qt, T upper triangular: solve for columns j = n−1 .. 0
    Th = np.conj(T.T)
    with warnings.catch_warnings():   # ill-conditioned columns: judged by the residual below
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        for j in range(n - 1, -1, -1):
            # column j: X[:, j] = T (Σ_{l ≥ j} X[:, l] conj(T[j, l])) + Qt[:, j]
            rhs = Qt[:, j] + T @ (X[:, j + 1:] @ Th[j + 1:, j])
            X[:, j] = sla.solve(np.eye(n) - np.conj(T[j, j]) * T, rhs)
    P = np.real(U @ X @ np.conj(U.T))
    res = np.linalg.norm(P - Phi @ P @ Phi.T - Q) / max(np.linalg.norm(P), np.linalg.norm(Q), 1e-300)
    if not np.isfinite(res) or res > 1e-8:
        raise SynthesisError(f"periodic Lyapunov equation: Schur solution has relative residual {res:.3g}")
    return P


def _stein_doubling(Phi: np.ndarray, Q: np.ndarray, max_iter: int = 100) -> np.ndarray:
    """Solve P = Φ P Φᵀ + Q by doubling (P ← P + F P Fᵀ, F ← F²): sums of products of the
    data only, so it keeps full relative accuracy for badly scaled states (where the
    bilinear-transform Lyapunov solver loses it). Non-finite results (powers of a strongly
    non-normal Φ overflow) are left to the caller (:func:`_stein_schur`)."""
    P, F = Q.copy(), Phi.copy()
    for _ in range(max_iter):
        with np.errstate(over="ignore", invalid="ignore"):
            P = P + F @ P @ F.T
            F = F @ F
        if not np.all(np.isfinite(F)):
            return np.full_like(P, np.nan)   # the partial sum is not the solution
        if not np.any(np.abs(F) > 1e-300) or np.max(np.abs(F)) < 1e-17:
            return P
    raise SynthesisError("periodic Lyapunov equation: doubling did not converge "
                         f"(monodromy spectral radius {np.max(np.abs(np.linalg.eigvals(Phi))):.12g})")


def sampling_operator(divisors: Sequence[int], offsets: Sequence[int] | None = None) -> list[np.ndarray]:
    """Multi-rate sampling operator Ω_k (Conway & Horowitz section 3; Nagamune et al. 2005).

    Channel ``i`` is measured when ``(k - offsets[i]) % divisors[i] == 0``; the period is the
    least common multiple of the divisors. Returns ``[Ω_0, ..., Ω_{N-1}]``, diagonal 0/1
    matrices.

    >>> [np.diag(O).tolist() for O in sampling_operator([2, 1])]   # PES at half rate
    [[1.0, 1.0], [0.0, 1.0]]
    """
    div = [int(d) for d in divisors]
    if not div or min(div) < 1:
        raise SynthesisError(f"sampling_operator: divisors must be positive integers, got {list(divisors)}")
    off = [0] * len(div) if offsets is None else [int(o) for o in offsets]
    if len(off) != len(div):
        raise SynthesisError("sampling_operator: offsets and divisors differ in length")
    N = lcm(*div)
    return [np.diag([1.0 if (k - o) % d == 0 else 0.0 for d, o in zip(div, off)]) for k in range(N)]


def apply_output_sampling(P: PeriodicSS, omega: Sequence[np.ndarray], rows: Sequence[int] | slice) -> PeriodicSS:
    """Bring the sampler inside the plant: output rows ``rows`` at time k become Ω_k·y_k.

    The result has period lcm(P.N, len(omega)).
    """
    M = lcm(P.N, len(omega))
    Q = P.with_period(M).copy()
    idx = np.arange(P.noutputs)[rows]
    for k in range(M):
        Om = np.asarray(omega[k % len(omega)], dtype=float)
        if Om.shape != (idx.size, idx.size):
            raise SynthesisError(f"apply_output_sampling: Ω_{k} has shape {Om.shape}, expected {(idx.size, idx.size)}")
        Q.C[k][idx] = Om @ Q.C[k][idx]
        Q.D[k][idx] = Om @ Q.D[k][idx]
    return Q


def _common(P: PeriodicSS, K: PeriodicSS | control.StateSpace) -> tuple[PeriodicSS, PeriodicSS]:
    if isinstance(K, control.StateSpace):
        K = PeriodicSS.from_lti(K, P.N) if K.dt not in (None, 0) else None
        if K is None:
            raise SynthesisError("periodic interconnection: controller is continuous-time")
    M = lcm(P.N, K.N)
    return P.with_period(M), K.with_period(M)


def periodic_lft(P: PeriodicSS, K: PeriodicSS | control.StateSpace, nmeas: int, ncon: int) -> PeriodicSS:
    """Lower LFT F_l(P, K): close the last ``nmeas`` outputs / last ``ncon`` inputs of P
    through K (u = K y). Closed-loop state is [x; x_K].
    """
    P, K = _common(P, K)
    if K.ninputs != nmeas or K.noutputs != ncon:
        raise SynthesisError(f"periodic_lft: controller has {K.ninputs} inputs/{K.noutputs} outputs, "
                             f"expected nmeas={nmeas}/ncon={ncon}")
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    if nw < 0 or nz < 0:
        raise SynthesisError(f"periodic_lft: plant has {P.ninputs} inputs/{P.noutputs} outputs, fewer than ncon/nmeas")
    A, B, C, D = [], [], [], []
    for k in range(P.N):
        A_, B1, B2 = P.A[k], P.B[k][:, :nw], P.B[k][:, nw:]
        C1, C2 = P.C[k][:nz], P.C[k][nz:]
        D11, D12 = P.D[k][:nz, :nw], P.D[k][:nz, nw:]
        D21, D22 = P.D[k][nz:, :nw], P.D[k][nz:, nw:]
        Ak, Bk, Ck, Dk = K.A[k], K.B[k], K.C[k], K.D[k]
        try:
            E = np.linalg.inv(np.eye(ncon) - Dk @ D22)        # u = E (Ck xk + Dk C2 x + Dk D21 w)
        except np.linalg.LinAlgError:
            raise SynthesisError(f"periodic_lft: I - D_K D22 is singular at k={k} (ill-posed loop)") from None
        Ux, Uk, Uw = E @ Dk @ C2, E @ Ck, E @ Dk @ D21
        Yx, Yk, Yw = C2 + D22 @ Ux, D22 @ Uk, D21 + D22 @ Uw  # y
        A.append(np.block([[A_ + B2 @ Ux, B2 @ Uk], [Bk @ Yx, Ak + Bk @ Yk]]))
        B.append(np.vstack([B1 + B2 @ Uw, Bk @ Yw]))
        C.append(np.hstack([C1 + D12 @ Ux, D12 @ Uk]))
        D.append(D11 + D12 @ Uw)
    return PeriodicSS(A, B, C, D, P.dt)


def periodic_series(H1: PeriodicSS, H2: PeriodicSS) -> PeriodicSS:
    """Series connection ``H2 ∘ H1`` (output of H1 feeds H2); state [x1; x2]."""
    H1, H2 = _common(H1, H2)
    if H1.noutputs != H2.ninputs:
        raise SynthesisError(f"periodic_series: H1 has {H1.noutputs} outputs, H2 {H2.ninputs} inputs")
    n1, n2 = H1.nstates, H2.nstates
    A = [np.block([[H1.A[k], np.zeros((n1, n2))], [H2.B[k] @ H1.C[k], H2.A[k]]]) for k in range(H1.N)]
    B = [np.vstack([H1.B[k], H2.B[k] @ H1.D[k]]) for k in range(H1.N)]
    C = [np.hstack([H2.D[k] @ H1.C[k], H2.C[k]]) for k in range(H1.N)]
    D = [H2.D[k] @ H1.D[k] for k in range(H1.N)]
    return PeriodicSS(A, B, C, D, H1.dt)


def periodic_feedback(G: PeriodicSS, K: PeriodicSS | control.StateSpace, sign: float = -1.0) -> PeriodicSS:
    """Feedback interconnection ``y = G (r + sign·K y)`` from r to y (negative by default)."""
    G, K = _common(G, K)
    if K.ninputs != G.noutputs or K.noutputs != G.ninputs:
        raise SynthesisError("periodic_feedback: incompatible dimensions of G and K")
    m, p = G.ninputs, G.noutputs
    # generalized plant [y; y] = [G G] [r; u], u = sign*K y
    P = PeriodicSS(G.A, [np.hstack([b, b]) for b in G.B], [np.vstack([c, c]) for c in G.C],
                   [np.block([[d, d], [d, d]]) for d in G.D], G.dt)
    Ks = PeriodicSS(K.A, K.B, [sign * c for c in K.C], [sign * d for d in K.D], K.dt)
    del m
    return periodic_lft(P, Ks, p, G.ninputs)
