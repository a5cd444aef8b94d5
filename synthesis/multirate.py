"""Multi-rate position loops: slow PES sampling, a discrete controller, per-actuator
interpolation (multi-rate) filters and a continuous plant, evaluated exactly on a fast grid.

The loop (the structure of the IEEJ HDD benchmark and of most multi-rate drive servos)::

    e[m] = r[m] - y_c(m T)                                  PES, every T = N dt
    u_d  = K e                                              controller, rate T (held)
    u_c,i = F_i u_d,i                                       filter i, rate T / M (held)
    x_P' = A_P x_P + B_P [u_c; d_in],  y = C_P x_P          plant, ZOH on the fast grid dt
    y_c  = y + d_out                                        head position

with disturbance generators (fast-rate discrete filters driven by unit-variance white
noise) summed into the plant's disturbance inputs (``d_in``) and into the position
(``d_out``). On the fast grid the closed loop is a linear periodic system of period ``N``
(:class:`synthesis.periodic.PeriodicSS`), so that

- PES/position variances are exact periodic-Lyapunov expectations (:func:`loop_rms`);
- the response to a periodic reference such as RRO is its periodic steady state
  (:func:`periodic_response`), computed from the lifted system at the harmonics;
- the loop broken at the PES sampler is an LTI SISO system at the slow rate (lifting), whose
  classical and disk margins are those of the multi-rate loop (:func:`lifted_loop`);
- a time simulation with given noise sequences runs on the lifted system (:func:`simulate`).

Units: SI (m, s); the controller's and filters' time bases must be ``T`` and ``T/M``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import control as ct
import numpy as np
import scipy.linalg as sla

from .errors import SynthesisError
from .periodic.system import PeriodicSS
from .threads import small_dense_kernel

__all__ = ["MultirateLoop", "zoh", "loop_rms", "periodic_response", "lifted_loop", "simulate"]


def zoh(sys_c: ct.StateSpace, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order-hold discretization ``(Ad, Bd, C, D)`` of a continuous system (exact, by
    the matrix exponential of ``[[A, B], [0, 0]] dt``)."""
    A, B, C, D = (np.asarray(M, float) for M in (sys_c.A, sys_c.B, sys_c.C, sys_c.D))
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * dt, B * dt
    E = sla.expm(M)
    return E[:n, :n], E[:n, n:], C, D


def _dss(sys_d):
    return tuple(np.atleast_2d(np.asarray(M, float)) for M in (sys_d.A, sys_d.B, sys_d.C, sys_d.D))


@dataclass
class MultirateLoop:
    """A multi-rate PES loop (see the module docstring).

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant, inputs ``[u_c,1..p, d_in,1..q]``, first output the position ``y``
        (m), strictly proper from ``u``.
    controller : control.StateSpace
        Discrete controller at ``T`` (``dt = T``): input the PES ``e``, outputs ``u_d,1..p``.
    filters : sequence of control.StateSpace or None
        Per actuator, a discrete filter at ``T / M`` from ``u_d,i`` to ``u_c,i`` (None: hold).
    N : int
        Fast steps per controller period (the evaluation grid, ``dt = T / N``); a multiple of
        ``M``.
    M : int
        Filter rate multiple.
    dist_in, dist_out : sequences of (index or None, control.StateSpace)
        Disturbance generators on the fast grid (``dt`` time base, unit-variance white input):
        ``(q, G)`` adds ``G``'s output to plant disturbance input ``q``; ``dist_out`` entries
        (index ignored) add to the position.
    lifted_outputs : bool
        The controller is a periodic controller at ``T/M`` (PES sampled at ``T``) in lifted
        form: ``p·M`` outputs, actuator-major (output ``i·M + r`` is actuator ``i``'s value
        at the ``r``-th instant of the period, held for ``T/M``); ``filters`` are then
        ignored (the controller replaces them).
    """

    plant: ct.StateSpace
    controller: ct.StateSpace
    filters: Sequence
    N: int
    M: int = 1
    dist_in: Sequence = field(default_factory=list)
    dist_out: Sequence = field(default_factory=list)
    lifted_outputs: bool = False

    @property
    def T(self) -> float:
        return float(self.controller.dt)

    @property
    def dt(self) -> float:
        return self.T / self.N

    @property
    def p(self) -> int:
        """Number of actuators."""
        if self.lifted_outputs:
            if self.controller.noutputs % self.M:
                raise SynthesisError(f"MultirateLoop: a lifted controller needs p·M outputs, got "
                                     f"{self.controller.noutputs} with M = {self.M}")
            return self.controller.noutputs // self.M
        return self.controller.noutputs

    def periodic(self, open_at_pes: bool = False) -> PeriodicSS:
        """The closed loop on the fast grid: inputs ``[r, w_in..., w_out...]`` (``r`` used at
        the sampling instants), outputs ``[y_c, e, u_c,1..p]``. With ``open_at_pes`` the loop
        is broken at the sampler: input 0 is then the PES fed to the controller and output 1
        the sampled position ``y_c`` (for :func:`lifted_loop`)."""
        N, M, p = self.N, self.M, self.p
        if N % M:
            raise SynthesisError(f"MultirateLoop: N = {N} is not a multiple of M = {M}")
        T, dt = self.T, self.dt
        if self.controller.ninputs != 1:
            raise SynthesisError("MultirateLoop: the controller must have one input (the PES)")
        Ap, Bp, Cp, Dp = zoh(self.plant, dt)
        Cp, Dp = Cp[:1], Dp[:1]
        if np.any(Dp[:, :p]):
            raise SynthesisError("MultirateLoop: the plant must be strictly proper from its controls")
        q = self.plant.ninputs - p
        Ak, Bk, Ck, Dk = _dss(self.controller)
        nd = self.controller.noutputs          # held controller outputs (p, or p·M lifted)
        filt = []
        for i, F in enumerate([None] * p if self.lifted_outputs else self.filters):
            if F is None:
                filt.append((np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))))
            else:
                if abs(float(F.dt) - T / M) > 1e-9 * T:
                    raise SynthesisError(f"MultirateLoop: filter {i} has dt = {F.dt}, expected T/M = {T / M}")
                filt.append(_dss(F))
        gins = [(qi, _dss(G)) for qi, G in self.dist_in]
        gouts = [_dss(G) for _, G in self.dist_out]
        # state layout
        sizes = [Ap.shape[0], Ak.shape[0]] + [f[0].shape[0] for f in filt] + [nd, p] \
            + [g[0].shape[0] for _, g in gins] + [g[0].shape[0] for g in gouts]
        off = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        n = int(off[-1])
        iP, iK = slice(off[0], off[1]), slice(off[1], off[2])
        iF = [slice(off[2 + i], off[3 + i]) for i in range(p)]
        iHd, iHc = slice(off[2 + p], off[3 + p]), slice(off[3 + p], off[4 + p])
        iGi = [slice(off[4 + p + j], off[5 + p + j]) for j in range(len(gins))]
        iGo = [slice(off[4 + p + len(gins) + j], off[5 + p + len(gins) + j]) for j in range(len(gouts))]
        nw_in = [g[1].shape[1] for _, g in gins]
        nw_out = [g[1].shape[1] for g in gouts]
        m = 1 + sum(nw_in) + sum(nw_out)
        woff = np.concatenate([[1], 1 + np.cumsum(nw_in + nw_out)]).astype(int)
        wGi = [slice(woff[j], woff[j + 1]) for j in range(len(gins))]
        wGo = [slice(woff[len(gins) + j], woff[len(gins) + j + 1]) for j in range(len(gouts))]

        def sig(rows=1):
            return np.zeros((rows, n)), np.zeros((rows, m))

        # disturbance generator outputs (functions of x and w at this step)
        din_x, din_w = sig(q)
        for j, (qi, (Ag, Bg, Cg, Dg)) in enumerate(gins):
            din_x[qi, iGi[j]] += Cg[0]
            din_w[qi, wGi[j]] += Dg[0]
        dout_x, dout_w = sig()
        for j, (Ag, Bg, Cg, Dg) in enumerate(gouts):
            dout_x[0, iGo[j]] += Cg[0]
            dout_w[0, wGo[j]] += Dg[0]
        yc_x, yc_w = dout_x.copy(), dout_w.copy()
        yc_x[0, iP] += Cp[0]
        yc_w += 0.0
        if q:
            yc_x += Dp[:, p:] @ din_x
            yc_w += Dp[:, p:] @ din_w
        As, Bs, Cs, Ds = [], [], [], []
        for j in range(N):
            A = np.zeros((n, n))
            B = np.zeros((n, m))
            # PES and controller
            if open_at_pes:
                e_x, e_w = np.zeros((1, n)), np.zeros((1, m))
                e_w[0, 0] = 1.0
            else:
                e_x, e_w = -yc_x, -yc_w.copy()
                e_w[0, 0] += 1.0
            if j == 0:
                ud_x = Ck @ _sel(n, iK) + Dk @ e_x
                ud_w = Dk @ e_w
                A[iK] = Ak @ _sel(n, iK) + Bk @ e_x
                B[iK] = Bk @ e_w
                A[iHd] = ud_x
                B[iHd] = ud_w
            else:
                ud_x, ud_w = _sel(n, iHd), np.zeros((nd, m))
                A[iK, iK] = np.eye(iK.stop - iK.start)
                A[iHd, iHd] = np.eye(nd)
            # filters
            uc_x, uc_w = np.zeros((p, n)), np.zeros((p, m))
            fires = j % (N // M) == 0
            for i, (Af, Bf, Cf, Df) in enumerate(filt):
                if fires and self.lifted_outputs:   # actuator i's value at instant r
                    r = i * M + j // (N // M)
                    uc_x[i], uc_w[i] = ud_x[r], ud_w[r]
                    A[iHc.start + i] = uc_x[i]
                    B[iHc.start + i] = uc_w[i]
                elif fires:
                    uc_x[i] = Cf[0] @ _sel(n, iF[i]) + Df[0, 0] * ud_x[i]
                    uc_w[i] = Df[0, 0] * ud_w[i]
                    A[iF[i]] = Af @ _sel(n, iF[i]) + Bf @ ud_x[i:i + 1]
                    B[iF[i]] = Bf @ ud_w[i:i + 1]
                    A[iHc.start + i] = uc_x[i]
                    B[iHc.start + i] = uc_w[i]
                else:
                    uc_x[i, iHc.start + i] = 1.0
                    A[iF[i], iF[i]] = np.eye(iF[i].stop - iF[i].start)
                    A[iHc.start + i, iHc.start + i] = 1.0
            # plant and disturbance generators
            A[iP] = Ap @ _sel(n, iP) + Bp[:, :p] @ uc_x
            B[iP] = Bp[:, :p] @ uc_w
            if q:
                A[iP] += Bp[:, p:] @ din_x
                B[iP] += Bp[:, p:] @ din_w
            for jj, (_, (Ag, Bg, Cg, Dg)) in enumerate(gins):
                A[iGi[jj], iGi[jj]] = Ag
                B[iGi[jj], wGi[jj]] = Bg
            for jj, (Ag, Bg, Cg, Dg) in enumerate(gouts):
                A[iGo[jj], iGo[jj]] = Ag
                B[iGo[jj], wGo[jj]] = Bg
            C = np.vstack([yc_x, (yc_x if open_at_pes else e_x), uc_x])
            D = np.vstack([yc_w, (yc_w if open_at_pes else e_w), uc_w])
            As.append(A), Bs.append(B), Cs.append(C), Ds.append(D)
        return PeriodicSS(As, Bs, Cs, Ds, dt)


def _order(loop, *a, **k) -> int:
    """Rough order of the loop's dense kernels (for the BLAS thread choice)."""
    filters = [] if loop.lifted_outputs else loop.filters
    return loop.plant.nstates + loop.controller.nstates + sum(F.nstates for F in filters if F is not None) \
        + sum(G.nstates for _, G in list(loop.dist_in) + list(loop.dist_out))


def _sel(n: int, s: slice) -> np.ndarray:
    E = np.zeros((s.stop - s.start, n))
    E[:, s] = np.eye(s.stop - s.start)
    return E


@small_dense_kernel(_order)
def loop_rms(loop: MultirateLoop) -> dict:
    """Exact RMS (1σ) of the head position, PES and actuator inputs over all fast steps for
    the stochastic disturbances (periodic Lyapunov; the reference input is excluded).

    Returns ``{"y": σ_y, "e": σ_e, "u": [σ_u,i]}`` in the plant's units.
    """
    H = loop.periodic()
    Hs = PeriodicSS(H.A, [b[:, 1:] for b in H.B], H.C, [d[:, 1:] for d in H.D], H.dt)
    if not Hs.is_stable():
        raise SynthesisError(f"multi-rate loop is unstable (spectral radius {Hs.spectral_radius():.6g})")
    rms = Hs.output_rms()
    return {"y": float(rms[0]), "e": float(rms[1]), "u": [float(v) for v in rms[2:]]}


@small_dense_kernel(_order)
def periodic_response(loop: MultirateLoop, r: np.ndarray) -> np.ndarray:
    """Periodic steady-state head position on the fast grid for a reference ``r`` repeated
    every ``len(r)`` controller samples (e.g. RRO, one value per servo sector).

    Computed from the lifted system at the ``len(r)`` harmonics of the period (exact).
    Returns ``y`` of shape ``(len(r) * N,)``.
    """
    H = loop.periodic()
    L = PeriodicSS(H.A, [b[:, :1] for b in H.B], [c[:1] for c in H.C], [d[:1, :1] for d in H.D], H.dt).lift()
    Phi, G, Psi, Xi = (np.asarray(M, float) for M in (L.A, L.B, L.C, L.D))
    N = loop.N
    # r enters only at the first fast step of each period
    g, xi = G[:, :1], Xi[:, :1]
    K = len(r)
    R = np.fft.fft(np.asarray(r, float))
    z = np.exp(2j * np.pi * np.arange(K) / K)
    n = Phi.shape[0]
    lam, V = np.linalg.eig(Phi)
    if np.linalg.cond(V) < 1e8:  # modal form: O(n N) per harmonic
        PV, Vg = Psi @ V, np.linalg.solve(V, g[:, 0])
        Y = ((Vg[None, :] / (z[:, None] - lam[None, :])) @ PV.T + xi[None, :, 0]) * R[:, None]
    else:
        Y = np.empty((K, N), complex)
        for k in range(K):
            X = np.linalg.solve(z[k] * np.eye(n) - Phi, g[:, 0] * R[k])
            Y[k] = Psi @ X + xi[:, 0] * R[k]
    return np.real(np.fft.ifft(Y, axis=0)).reshape(-1)


@small_dense_kernel(_order)
def lifted_loop(loop: MultirateLoop) -> ct.StateSpace:
    """The loop broken at the PES sampler, ``L(z)`` at the slow rate ``T`` (SISO LTI by
    lifting, negative-feedback form: ``e = r - y``, ``y = L e``), disturbance generators
    removed. Its classical and disk margins are the margins of the multi-rate loop."""
    lp = MultirateLoop(loop.plant, loop.controller, loop.filters, loop.N, loop.M,
                       lifted_outputs=loop.lifted_outputs)
    H = lp.periodic(open_at_pes=True)
    # output: sampled position at the next sampling instant, i.e. y_c at fast step 0 of the
    # following period = C_0 x_{k+1}: an LTI system with input e[k]
    Lf = PeriodicSS(H.A, [b[:, :1] for b in H.B], [c[:1] for c in H.C], [d[:1, :1] for d in H.D], H.dt).lift()
    Phi, G = np.asarray(Lf.A), np.asarray(Lf.B)[:, :1]
    C0 = np.asarray(H.C[0][:1])
    return ct.ss(Phi, G, C0, np.zeros((1, 1)), loop.T)


def _outputs(Phi, GW, x0, Psi):
    """``Psi x_k`` for ``x_{k+1} = Φ x_k + GW[k]``, ``x_0 = x0`` (k = 0..K-1): mode by mode
    with ``scipy.signal.lfilter`` when ``Φ`` is diagonalizable with well-conditioned
    eigenvectors (the projection done in modal coordinates), else step by step."""
    from scipy.signal import lfilter

    K, n = GW.shape
    lam, V = np.linalg.eig(Phi) if n else (np.zeros(0), np.zeros((0, 0)))
    if n and np.linalg.cond(V) < 1e6:
        U = np.linalg.solve(V, GW.T).T            # modal inputs (K, n)
        u0 = np.linalg.solve(V, x0)
        Xm = np.empty((K, n), complex)
        for i in range(n):  # xm_{k+1} = lam xm_k + U_k, xm_0 = u0
            Xm[:, i] = lfilter([0.0, 1.0], [1.0, -lam[i]], U[:, i]) + u0[i] * lam[i] ** np.arange(K)
        return np.real(Xm @ (Psi @ V).T)
    X = np.empty((K, n))
    x = x0
    for k in range(K):
        X[k] = x
        x = Phi @ x + GW[k]
    return X @ Psi.T


@small_dense_kernel(_order)
def simulate(loop: MultirateLoop, r: np.ndarray, w: np.ndarray, x0=None, outputs: str = "all") -> dict:
    """Time simulation on the fast grid.

    Parameters
    ----------
    r : (K,) array
        Reference at the controller samples (e.g. the RRO per sector).
    w : (K * N, nw) array
        Disturbance-generator inputs on the fast grid (columns in the order of
        ``dist_in`` then ``dist_out`` generators' inputs).
    outputs : {"all", "y"}
        ``"y"``: the head position only (a third of the work).

    Returns
    -------
    dict with ``y`` (head position), ``e`` (PES) and ``u`` (actuator inputs, (K N, p)) on
    the fast grid.
    """
    H = loop.periodic()
    L = H.lift()
    Phi, G, Psi, Xi = (np.asarray(M, float) for M in (L.A, L.B, L.C, L.D))
    N, m, pout = loop.N, H.ninputs, H.noutputs
    K = len(r)
    if w.shape != (K * N, m - 1):
        raise SynthesisError(f"simulate: w must have shape {(K * N, m - 1)}, got {w.shape}")
    W = np.zeros((K, N, m))
    W[:, 0, 0] = r
    W[:, :, 1:] = w.reshape(K, N, m - 1)
    W = W.reshape(K, N * m)
    x = np.zeros(Phi.shape[0]) if x0 is None else np.asarray(x0, float)
    rows = np.arange(N * pout) if outputs == "all" else np.arange(N) * pout  # position only
    Y = _outputs(Phi, W @ G.T, x, Psi[rows]) + W @ Xi[rows].T
    if outputs != "all":
        return {"y": Y.reshape(-1)}
    Y = Y.reshape(K * N, pout)
    return {"y": Y[:, 0], "e": Y[:, 1], "u": Y[:, 2:]}
