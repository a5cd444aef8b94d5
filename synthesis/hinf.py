"""H-infinity output feedback by Riccati equations with gamma iteration (continuous and
discrete time, general ``D11``/``D22``).

``hinfsyn(P, nmeas, ncon)`` returns the named tuple ``(K, CL, gamma, info)`` like
python-control (whose fourth item is ``rcond``; here it is the
:class:`~synthesis.result.SynthesisInfo` record): the central controller at the smallest
feasible ``gamma`` found by bisection, ``CL = F_l(P, K)`` with ``||CL||_inf <= gamma``. No
slycot needed.

Continuous time (Glover & Doyle 1988; Zhou, Doyle & Glover 1996, Thm 17.1; Chen (4.119)-
(4.126) is the special case ``D11 = 0``): after the loop shift removing ``D22`` and the
unitary/ triangular normalization ``D12 = [0; I]``, ``D21 = [0 I]``, with
``D1. = [D11 D12]``, ``D.1 = [D11; D21]``::

    R  = D1.'D1. - diag(gamma^2 I, 0),     R~ = D.1 D.1' - diag(gamma^2 I, 0)
    X  = Ric([[A, 0], [-C1'C1, -A']] - [[B], [-C1'D1.]] R^-1 [D1.'C1, B'])     (Chen 4.119)
    Y  = Ric([[A', 0], [-B1B1', -A]] - [[C'], [-B1D.1']] R~^-1 [D.1B1', C])    (Chen 4.120)

A controller with ``||CL||_inf < gamma`` exists iff (the standard existence checks)
``gamma > max(sigma[D1111 D1112], sigma[D1111; D1121])``, both Hamiltonians are in dom(Ric)
with ``X >= 0``, ``Y >= 0``, and ``rho(XY) < gamma^2``. The central controller is::

    F = -R^-1 (D1.'C1 + B'X) = [F11; F12; F2],   L = -(B1D.1' + YC') R~^-1 = [L11 L12 L2]
    Z = (I - gamma^-2 Y X)^-1
    DK = -D1121 D1111'(gamma^2 I - D1111 D1111')^-1 D1112 - D1122
    BK = -Z L2 + Z (B2 + L12) DK,   CK = F2 - DK (C2 + F12)
    AK = A + B F - BK (C2 + F12)                                     (Chen 4.122-4.124)

Discrete time: the exact bilinear map ``s = (2/T)(z - 1)/(z + 1)`` (Chen (4.150)-(4.152),
Lemma 3.5.1/3.5.2 with prewarped scale) turns the plant into a continuous one with the same
H-infinity norm for every controller; its continuous controller maps back to a discrete one
and the closed loops correspond exactly (Chen sec. 4.4.2, Glover [78]).

Examples
--------
>>> import control as ct
>>> P = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0, 0, 0], [1, 0, 1]],
...           [[1, 0], [0, 0], [1, 0]], [[0, 0, 0], [0, 0, 1], [0, 1, 0]])
>>> K, CL, gamma, info = hinfsyn(P, 1, 1)
>>> from synthesis.analysis import hinfnorm
>>> hinfnorm(CL)[0] <= gamma * (1 + 1e-9)
True
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

import control as ct
import numpy as np

from ._lti import (
    Partition,
    bilinear_c2d,
    bilinear_d2c,
    closed_loop,
    loop_shift_d22,
    partition,
    rank_check,
    scale_plant,
    signal_names,
    ssdata,
    timebase,
)
from .errors import SynthesisError
from .result import SynthesisInfo, SynthesisResult
from .riccati import ric

__all__ = ["hinfsyn", "hinf_feasible"]

_log = logging.getLogger(__name__)

_D12_HINT = "every control input must be penalized in the performance outputs (add a control-effort weight)"
_D21_HINT = "every measurement needs its own noise input (add sensor noise)"


class _Normalized:
    """Continuous plant with ``D22`` dropped, ``D12 = [0; I]``, ``D21 = [0 I]`` (ZDG 17.2)."""

    def __init__(self, A, B, C, D, part: Partition):
        B1, B2, C1, C2, D11, D12, D21, _ = part.split(B, C, D)
        p1, m1, m2, p2 = part.nz, part.nw, part.nu, part.ny
        rank_check(D12, "col", "D12 (controls -> performance outputs)", _D12_HINT)
        rank_check(D21, "row", "D21 (disturbances -> measurements)", _D21_HINT)
        # D12 = Qz [0; Ru]: full QR of D12, columns reordered
        Qf, Rf = np.linalg.qr(D12, mode="complete")
        Ru = Rf[:m2]
        Thz = np.hstack([Qf[:, m2:], Qf[:, :m2]])
        # D21 = [0 Ry] Thw': full QR of D21'
        Qf2, Rf2 = np.linalg.qr(D21.T, mode="complete")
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
        self.t = np.ones(n)
        self.fallback = False
        self.calls = 0
        self.n = n
        self.B = np.hstack([self.B1, self.B2])
        self.C = np.vstack([self.C1, self.C2])
        D12n = np.vstack([np.zeros((p1 - m2, m2)), np.eye(m2)])
        D21n = np.hstack([np.zeros((p2, m1 - p2)), np.eye(p2)])
        self.D1d = np.hstack([self.D11, D12n])  # D1.
        self.Dd1 = np.vstack([self.D11, D21n])  # D.1
        # gamma-independent products
        self.Q0 = self.C1.T @ self.C1
        self.P0 = self.B1 @ self.B1.T
        self.DtD = self.D1d.T @ self.D1d
        self.DDt = self.Dd1 @ self.Dd1.T
        self.SC = self.D1d.T @ self.C1  # D1.'C1
        self.SB = self.Dd1 @ self.B1.T  # D.1 B1'
        d = self.D11
        self.D1111 = d[: p1 - m2, : m1 - p2]
        self.D1112 = d[: p1 - m2, m1 - p2 :]
        self.D1121 = d[p1 - m2 :, : m1 - p2]
        self.D1122 = d[p1 - m2 :, m1 - p2 :]

    def rescale_states(self, t: np.ndarray) -> None:
        """Diagonal state scaling ``x = diag(t) x~`` (gamma-independent products updated)."""
        ti = 1.0 / t
        self.A = self.A * ti[:, None] * t[None, :]
        for name in ("B1", "B2", "B"):
            setattr(self, name, getattr(self, name) * ti[:, None])
        for name in ("C1", "C2", "C"):
            setattr(self, name, getattr(self, name) * t[None, :])
        self.Q0 = self.C1.T @ self.C1
        self.P0 = self.B1 @ self.B1.T
        self.SC = self.D1d.T @ self.C1
        self.SB = self.Dd1 @ self.B1.T
        self.t = self.t * t

    def gamma_floor(self) -> float:
        """``max(sigma[D1111 D1112], sigma[D1111; D1121])`` (0 for D11 = 0)."""
        a = np.hstack([self.D1111, self.D1112])
        b = np.vstack([self.D1111, self.D1121])
        na = np.linalg.norm(a, 2) if a.size else 0.0
        nb = np.linalg.norm(b, 2) if b.size else 0.0
        return float(max(na, nb))

    def riccatis(self, gamma: float):
        """(X, Y, R, Rt, reason): stabilizing solutions or None with the failing condition."""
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
            return None, None, R, Rt, "R is singular"
        Ah = self.A - self.B @ RiSC
        Hx = np.block([[Ah, -self.B @ RiB], [-(self.Q0 - self.SC.T @ RiSC), -Ah.T]])
        Aj = self.A.T - self.C.T @ RtiSB
        Jy = np.block([[Aj, -self.C.T @ RtiC], [-(self.P0 - self.SB.T @ RtiSB), -Aj.T]])
        X, why = ric(Hx)
        if X is None:
            return None, None, R, Rt, f"X Riccati (4.119): {why}"
        Y, why = ric(Jy)
        if Y is None:
            return X, None, R, Rt, f"Y Riccati (4.120): {why}"
        return X, Y, R, Rt, ""

    @staticmethod
    def _psd(M, psd_tol) -> bool:
        dg = np.diag(M)
        if np.any(dg < -psd_tol * max(1.0, np.abs(dg).max())):
            return False
        d = np.sqrt(np.maximum(np.abs(dg), 1e-300 + 1e-10 * np.abs(dg).max()))
        ev = np.linalg.eigvalsh(M / d[:, None] / d[None, :])
        return bool(ev[0] >= -psd_tol * max(1.0, abs(ev[-1])))

    def _care_x(self, R):
        from .riccati import solve_care

        try:
            return solve_care(self.A, self.B, self.Q0, R, self.SC.T, rtol=1e-6, name="H-inf X Riccati (4.119)")
        except SynthesisError:
            return None

    def _care_y(self, Rt):
        from .riccati import solve_care

        try:
            return solve_care(self.A.T, self.C.T, self.P0, Rt, self.SB.T, rtol=1e-6, name="H-inf Y Riccati (4.120)")
        except SynthesisError:
            return None

    def feasible(self, gamma: float, psd_tol: float = 1e-8):
        """(ok, reason, data) of the existence conditions at ``gamma``."""
        self.calls += 1
        if gamma <= self.gamma_floor() * (1 + 1e-12):
            return False, "gamma below the D11 bound", None
        X, Y, R, Rt, why = self.riccatis(gamma)
        if why and "imaginary axis" in why:
            return False, why, None
        # the Schur-based Ric is fast but loses accuracy on very ill-conditioned
        # Hamiltonians; re-solve a doubtful X or Y with SciPy's balanced pencil method
        if self.fallback and (X is None or not self._psd(X, psd_tol)):
            X = self._care_x(R)
        if self.fallback and X is not None and (Y is None or not self._psd(Y, psd_tol)):
            Y = self._care_y(Rt)
        if X is None or Y is None:
            return False, why or "X or Y Riccati has no stabilizing solution", None
        for name, M in (("X", X), ("Y", Y)):
            # scale-invariant test: eigenvalues of D^-1/2 M D^-1/2, D = diag(M) (the solutions
            # of lightly damped/rigid-body plants span many decades)
            dg = np.diag(M)
            if np.any(dg < -psd_tol * max(1.0, np.abs(dg).max())):
                return False, f"{name} is not positive semidefinite (diagonal entry {dg.min():.3g})", None
            d = np.sqrt(np.maximum(np.abs(dg), 1e-300 + 1e-10 * np.abs(dg).max()))
            ev = np.linalg.eigvalsh(M / d[:, None] / d[None, :])
            if ev[0] < -psd_tol * max(1.0, abs(ev[-1])):
                return False, f"{name} is not positive semidefinite (min eig of the scaled matrix {ev[0]:.3g})", None
        rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y))))
        if rho >= gamma * gamma * (1 - 1e-10):
            return False, f"rho(XY) = {rho:.6g} >= gamma^2 = {gamma * gamma:.6g}", None
        return True, "", (X, Y, R, Rt)

    def controller(self, gamma: float, data):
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
        # back to the un-normalized signals u = Rui u~, y~ = Ryi y
        return AK, BK @ self.Ryi, self.Rui @ CK, self.Rui @ DK @ self.Ryi


def _rebalance(nz: _Normalized, gamma: float, data):
    """Rescale states so that ``T X T`` and ``T^-1 Y T^-1`` have equal diagonals and return
    the Riccati data at ``gamma`` in the new coordinates (unchanged if that fails)."""
    X, Y = data[0], data[1]
    dx, dy = np.abs(np.diag(X)), np.abs(np.diag(Y))
    if not (np.all(dx > 0) and np.all(dy > 0)):
        return data
    tb = 2.0 ** np.round(np.log2((dy / dx) ** 0.25))
    if np.all(tb == 1.0):
        return data
    old_t = nz.t.copy()
    nz.rescale_states(tb)
    ok, _, new = nz.feasible(gamma)
    if ok:
        return new
    nz.rescale_states(old_t / nz.t)  # undo
    return data


def _prebalance(nz: _Normalized) -> None:
    """State scaling from the H2 (gamma = inf) Riccati solutions so that ``T X2 T`` and
    ``T^-1 Y2 T^-1`` have equal diagonals, before any H-infinity Riccati is solved."""
    from .riccati import solve_care

    m1 = nz.sizes[1]
    D12 = nz.D1d[:, m1:]
    D21 = nz.Dd1[nz.sizes[0]:, :]
    try:
        X2 = solve_care(nz.A, nz.B2, nz.Q0, D12.T @ D12, nz.C1.T @ D12, rtol=1e-4)
        Y2 = solve_care(nz.A.T, nz.C2.T, nz.P0, D21 @ D21.T, nz.B1 @ D21.T, rtol=1e-4)
    except SynthesisError:
        return
    dx, dy = np.abs(np.diag(X2)), np.abs(np.diag(Y2))
    if np.all(dx > 0) and np.all(dy > 0):
        nz.rescale_states(2.0 ** np.round(np.log2((dy / dx) ** 0.25)))


def _prepare(P, nmeas, ncon):
    part = partition(P, nmeas, ncon)
    dt = timebase(P)
    A, B, C, D = ssdata(P)
    if dt:
        alpha = 2.0 / dt
        A, B, C, D = bilinear_d2c(A, B, C, D, alpha)
    else:
        alpha = 0.0
    D22 = part.split(B, C, D)[7]
    As, Bs, Cs, Ds, sc = scale_plant(A, B, C, D, part)
    return part, dt, alpha, D22, _Normalized(As, Bs, Cs, Ds, part), sc


def hinf_feasible(P, nmeas: int, ncon: int, gamma: float) -> tuple[bool, str]:
    """Whether a stabilizing controller with ``||F_l(P, K)||_inf < gamma`` exists, and if not
    which existence condition fails (continuous or discrete ``P``)."""
    part, dt, alpha, D22, nz, sc = _prepare(P, nmeas, ncon)
    ok, why, _ = nz.feasible(gamma / sc.gain)
    return ok, why


def hinfsyn(P, nmeas: int, ncon: int, method: str = "riccati", gmin: float | None = None,
            gmax: float | None = None, tol: float = 1e-4, verify: bool = True):
    """H-infinity (sub)optimal output-feedback controller with gamma iteration.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant ``[w; u] -> [z; y]``, continuous or discrete.
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    method : {"riccati", "lmi"}
        Riccati with bisection (default) or the LMI of :func:`synthesis.lmi.hinfsyn_lmi`.
    gmin, gmax : float, optional
        Bracket for gamma. Without them the bracket is found by doubling/halving from an
        initial guess; ``gmax`` infeasible raises.
    tol : float
        Relative accuracy of gamma (bisection stops when ``(hi - lo) <= tol * hi``).
    verify : bool
        Recompute ``||CL||_inf``; if the central controller at the bisection's gamma does not
        achieve it (ill-conditioned ``I - YX/gamma^2`` very close to the optimum), rebuild it
        at gamma relaxed by 0.1 %, 0.3 %, 1 %, ... and keep the controller with the smallest
        guaranteed norm ``max(gamma_k, ||CL||_inf)``, which is then the returned gamma.

    Returns
    -------
    K : control.StateSpace
        Central controller ``u = K y`` at ``gamma``.
    CL : control.StateSpace
        Closed loop ``w -> z``.
    gamma : float
        ``||CL||_inf <= gamma`` (checked when ``verify``), ``gamma <= (1 + tol) gamma_opt``
        unless the central controller falls short (then gamma is its verified norm).
    info : SynthesisInfo
        The bisection's level (``gamma_bound``), the independently recomputed closed-loop
        norm (``gamma_verified``), the infeasible lower bracket, the number of existence
        tests and the numerical strategy that succeeded (``notes``).

    The four are returned as a :class:`~synthesis.result.SynthesisResult` named tuple.

    Notes
    -----
    Numerics: the plant is scaled (signals per channel, states balanced, ``z``/``w`` to
    balance the Hamiltonian blocks), the states rebalanced on ``X``/``Y`` after the first
    feasible gamma, positive semidefiniteness tested on the Jacobi-scaled matrices; if the
    iteration fails it is repeated with the states pre-balanced on the H2 solutions and then
    with SciPy's balanced pencil solver for doubtful ``X``/``Y`` (for very ill-conditioned
    servo plants).

    Raises
    ------
    SynthesisError
        Rank conditions on ``D12``/``D21`` fail, no gamma in the bracket is feasible, or the
        plant has ``z = -1`` poles (discrete).
    """
    if method == "lmi":
        from .lmi import hinfsyn_lmi

        return hinfsyn_lmi(P, nmeas, ncon)
    if method != "riccati":
        raise SynthesisError(f"hinfsyn: method must be 'riccati' or 'lmi', got {method!r}")
    if not (tol > 0):
        raise SynthesisError(f"hinfsyn: tol must be > 0, got {tol!r}")
    errors = []
    # numerical strategies, cheapest first: plain, pre-balanced with the H2 solutions, and
    # with SciPy's pencil solver as a fallback for doubtful Riccati solutions
    for prebalance, fallback in ((False, False), (True, False), (True, True), (False, True)):
        try:
            res = _gamma_iteration(P, nmeas, ncon, gmin, gmax, tol, verify, prebalance, fallback)
            if errors:
                notes = (f"strategy prebalance={prebalance}, pencil fallback={fallback} after: "
                         + "; ".join(errors),) + res.info.notes
                res = res._replace(info=replace(res.info, notes=notes))
            return res
        except SynthesisError as exc:
            if "gmax" in str(exc) and gmax is not None and (prebalance, fallback) == (False, True):
                raise
            errors.append(str(exc))
    raise SynthesisError(errors[0])


def _gamma_iteration(P, nmeas, ncon, gmin, gmax, tol, verify, prebalance, fallback):
    """One gamma iteration (see :func:`hinfsyn`) with the given numerical options."""
    part, dt, alpha, D22, nz, sc = _prepare(P, nmeas, ncon)
    nz.fallback = fallback
    nz.calls = 0
    g0 = nz.gamma_floor()
    lo = max(g0, 0.0 if gmin is None else float(gmin) / sc.gain)
    # 0. pre-balance the states with the H2 Riccati solutions (gamma -> inf limits of X, Y)
    if prebalance:
        _prebalance(nz)
    # 1. a feasible gamma by quadrupling from a guess
    hi = max(2.0 * g0, 1.0, 2.0 * lo)
    hi_data, last, lo0 = None, "", lo
    for _ in range(80):
        ok, why, data = nz.feasible(hi)
        if ok:
            hi_data = data
            break
        last, lo0 = why, max(lo0, hi)
        hi *= 4.0
    if hi_data is None:
        raise SynthesisError(f"hinfsyn: no gamma up to {hi * sc.gain:.3g} is feasible ({last})")
    # 2. balance the Riccati solutions (x = T x~ with T X T and T^-1 Y T^-1 of equal
    # diagonals): X and Y of lightly damped/rigid-body plants span many decades and the
    # central controller needs I - XY/gamma^2 accurately
    hi_data = _rebalance(nz, hi, hi_data)
    # 3. the bracket
    if gmax is not None:
        g_user = float(gmax) / sc.gain
        if g_user < hi:
            ok, why, data = nz.feasible(g_user)
            if not ok:
                raise SynthesisError(f"hinfsyn: gmax={gmax:.6g} is not achievable ({why})")
            hi, hi_data = g_user, data
        lo = max(lo, lo0 if lo0 < hi else lo)
    else:
        lo = max(lo, lo0)
        while gmin is None and hi > max(g0, 1e-300) * (1 + tol) and lo <= max(g0, lo0):
            trial = hi / 4.0 if hi / 4.0 > g0 else 0.5 * (hi + g0)
            if trial <= lo:
                break
            ok, why, data = nz.feasible(trial)
            if not ok:
                lo = trial
                break
            hi, hi_data = trial, data
            if hi < 1e-12:
                break
    if lo >= hi:
        lo = max(g0, 0.0)
    # bisection (geometric while the bracket is wide)
    for _ in range(200):
        if hi - lo <= tol * hi:
            break
        mid = math.sqrt(lo * hi) if lo > 0 and hi / lo > 4 else 0.5 * (lo + hi)
        ok, why, data = nz.feasible(mid)
        if ok:
            hi, hi_data = mid, data
        else:
            lo = mid
    # central controller; near gamma_opt, I - YX/gamma^2 is ill conditioned and the
    # formulas lose accuracy, so the closed loop is checked and gamma relaxed in small
    # steps until ||CL||_inf <= gamma holds (verify=True)
    from .analysis import hinfnorm

    _, u, _, y = signal_names(P, nmeas, ncon)
    best = None
    for k, fac in enumerate((1.0, 1 + 1e-3, 1 + 3e-3, 1e-2 + 1, 3e-2 + 1, 1.1, 1.3)):
        g_k = hi * fac
        if k:
            ok, _, data = nz.feasible(g_k)
            if not ok:
                continue
        else:
            data = hi_data
        data = _rebalance(nz, g_k, data)
        Ak, Bk, Ck, Dk = nz.controller(g_k, data)
        Ak, Bk, Ck, Dk = sc.controller(Ak, Bk, Ck, Dk)  # controller states stay in nz coordinates
        Ak, Bk, Ck, Dk = loop_shift_d22(Ak, Bk, Ck, Dk, D22)
        if dt:
            Ak, Bk, Ck, Dk = bilinear_c2d(Ak, Bk, Ck, Dk, alpha)
        K = ct.ss(Ak, Bk, Ck, Dk, P.dt, inputs=y, outputs=u, name="K_hinf")
        CL = closed_loop(P, K, nmeas, ncon)
        if not verify:
            best = (K, CL, g_k, g_k, float("nan"))
            break
        gcl = hinfnorm(CL)[0] / sc.gain
        bound = max(g_k, gcl)  # what this controller guarantees
        if best is None or bound < best[2]:
            best = (K, CL, bound, g_k, gcl)
        if gcl <= g_k * (1 + 1e-7) or gcl >= best[2] * 1.05:
            break  # achieved, or relaxing makes it worse
    notes = ()
    if verify and best[2] > hi * (1 + 1e-7):
        _log.info("hinfsyn: central controller achieves %.6g x the bisection gamma", best[2] / hi)
        notes = (f"central controller built at {best[3] / hi:.6g} x the bisection gamma",)
    K, CL, bound, g_k, gcl = best
    g = sc.gain
    info = SynthesisInfo("riccati", "hinf", float(gcl * g), gamma_bound=float(g_k * g),
                         gamma_lower=float(lo * g) if lo > 0 else None, iterations=nz.calls, notes=notes)
    return SynthesisResult(K, CL, float(bound * g), info)
