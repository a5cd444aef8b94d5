"""One controller for a list of plants: multi-model H2 design with H∞ bounds by convex
optimization in the frequency domain.

The problem (a drive maker's: the nine cases of a benchmark, a suspension's modes at ± resonance
shifts, or measured frequency responses of several drives)::

    minimize_K   max_i  J_i(K),     J_i = Σ_k  v_ik^H M_ik v_ik / |P_ik|²
    subject to   |S_i(ω_k)| ≤ s_max,  |S_i(ω_k) − 1/2| ≤ 1/α_min,  |T_i(ω_k)| ≤ t_max,
                 closed loop i stable,                            for every plant i, k

for a SISO measurement (the PES) and ``p`` actuators, plant ``i`` given by its frequency
response ``G_i(ω_k)`` (1 × p) on a grid. ``J_i`` is an H2 cost: with ``M_ik = φ_ik e_1 e_1^T``
it is ``Σ_k φ_ik |S_i(ω_k)|²``, the variance of the PES for an output disturbance of spectrum
``φ`` (quadrature weights included); a general Hermitian PSD ``M_ik`` ((1+p) × (1+p)) covers
intersample outputs, RRO through ``T`` and actuator efforts.

Method (Karimi & Kammer, "A data-driven approach to robust control of multivariable systems
by convex optimization", Automatica 85, 2017, Sec. 3-4, for the SISO-output case):

1. **Factorization.** ``K = X Y^{-1}`` with ``Y`` (1 × 1) and ``X`` (p × 1) stable, proper and
   *linear* in the parameters ``θ = (c_y, d_x, C_x)`` on a fixed basis
   ``φ(z) = (zI − A_b)^{-1} b``::

       Y = 1 + c_y φ(z),      X = d_x + C_x φ(z)                                  (1)

   The basis comes from the initial controller ``K0 = [A_k, B_k, C_k, D_k]`` by a right coprime
   factorization: ``F`` stabilizing ``A_k + B_k F`` (a discrete LQR with a tiny state weight,
   which moves only the unit-circle and unstable poles), ``A_b = A_k + B_k F``, ``b = B_k``,
   ``θ_0 = (F, D_k, C_k + D_k F)``. Conversely (1) gives the controller in state space::

       K = [A_b − b c_y | b ; C_x − d_x c_y | d_x]                                (2)

   of the order of ``A_b``: the controller's poles (zeros of ``Y``) are free, not fixed.
2. **Sensitivity.** ``S = Y / P`` and ``T = G X / P`` with ``P = Y + G X``, all linear in θ
   except the division.
3. **Convex inner approximation** around the current ``P_c``: from ``|P − P_c|² ≥ 0`` and
   Cauchy-Schwarz::

       |P|² ≥ q := 2 Re(P_c^* P) − |P_c|²,     |P| ≥ ℓ := Re(P_c^* P) / |P_c|    (3)

   both linear in θ and tight at ``θ_c``. Hence ``|Y| ≤ s_max ℓ`` implies ``|S| ≤ s_max``,
   ``|Y − P/2| ≤ ℓ/α`` implies ``|S − 1/2| ≤ 1/α`` (disk margin ≥ α, skew 0), and
   ``γ_ik ≥ ‖R_ik v_ik‖² / q_ik`` (a rotated second-order cone, ``M = R^H R``) bounds each
   term of ``J_i``. Each step is a second-order cone program (cvxpy, Clarabel); its
   optimum is feasible for the original problem and ``θ_c`` is feasible for it with the
   same cost, so the worst-case cost never increases (a local optimum is reached).
4. **Stability.** ``Re(P_c^* P) > 0`` on the whole unit circle means that ``P`` and ``P_c``
   have the same winding number; with ``P = (M_G Y + N_G X) / M_G`` for a coprime
   factorization ``G = N_G M_G^{-1}`` and ``Y, X`` stable, the closed-loop characteristic
   function ``M_G Y + N_G X`` then has no unstable zero if it had none at ``θ_c``
   (Karimi & Kammer, Theorem 1): a stabilizing ``K0`` stays stabilizing for every plant.
   The condition is imposed on the grid (``ℓ ≥ 0``); where plants are state-space models
   every iterate is also checked by its closed-loop eigenvalues, and a step that fails the
   check is halved (the inner problem is convex, so every point between ``θ_c`` and the new
   optimum is feasible with a cost no larger than at ``θ_c``).

Integral action (``Y(1) = 0``, a linear equality) is kept when ``K0`` has it. The grid is the
user's; between grid points the bounds hold only approximately — :func:`check_multimodel`
recomputes every plant's closed-loop norms from state space, independently of the grid.

Units: any consistent units (the problem is scaled internally: θ by the constraint columns,
the cost by its initial value).
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import control as ct
import numpy as np

from .errors import SynthesisError
from .multimodel_basis import _augment, _conditioned, _controller, _coprime_basis, _unpack
from .multimodel_check import PlantCheck, _closed_loop_stable, _small, check_multimodel, frequency_response
from .threads import small_dense_kernel

__all__ = ["multimodel_syn", "MultiModelResult", "check_multimodel", "PlantCheck", "frequency_response"]


class MultiModelResult(NamedTuple):
    """Result of :func:`multimodel_syn`.

    K : control.StateSpace
        The controller at the plants' sample time (input the PES, outputs the ``p`` controls),
        ``u = K e`` with ``e = r − y`` (negative feedback), in a well-conditioned realization
        (real Schur form, balanced).
    cost : numpy.ndarray
        ``J_i`` per plant on the grid (the H2 cost, in the units of ``M``).
    cost_initial : numpy.ndarray
        ``J_i`` of the initial controller.
    history : list of float
        Worst-case cost after each iteration.
    info : dict
        ``iterations``, ``halvings``, ``converged``, ``solver``, ``fallbacks`` (steps solved
        only with a trust region or by SCS), ``solver_failures`` (the messages of the attempts
        that failed) and the grid peaks ``s_peak``, ``disk_alpha`` per plant.
    """

    K: ct.StateSpace
    cost: np.ndarray
    cost_initial: np.ndarray
    history: list
    info: dict


@small_dense_kernel(_small)
def multimodel_syn(plants: Sequence, K0: ct.StateSpace, omega: np.ndarray, cost: Sequence, *,
                   s_max: float | None = None, disk_alpha: float | None = None,
                   t_max: float | None = None, integral: bool | None = None,
                   keep_integral_gain: bool = False,
                   extra_poles: Sequence[complex] = (), max_iter: int = 30, rtol: float = 1e-3, solver: str = "CLARABEL",
                   verbose: bool = False) -> MultiModelResult:
    """One discrete controller for a list of plants (see the module docstring for the method).

    Parameters
    ----------
    plants : sequence of control.StateSpace or array
        Plant ``i``: a discrete state-space model at ``K0.dt`` (``p`` inputs, 1 output, the
        measured PES sign convention ``e = r − y``), or its frequency response on ``omega``
        as an array ``(len(omega), p)`` (or ``(len(omega), 1, p)``). State-space plants are
        also checked for closed-loop stability at every iterate.
    K0 : control.StateSpace
        Initial controller stabilizing every plant (1 input, ``p`` outputs, ``dt = T``); its
        order is the order of the result.
    omega : array (n_w,)
        Frequency grid, rad/s, in ``(0, π/T]`` (must resolve the resonances of the plants and
        the peaks of the disturbance spectra).
    cost : sequence
        Per plant the weights of ``J_i``: an array ``(n_w,)`` of ``φ_ik ≥ 0`` (``J_i =
        Σ_k φ_ik |S_i|²``) or ``(n_w, 1+p, 1+p)`` Hermitian PSD matrices ``M_ik`` acting on
        ``v = [Y, X_1..X_p]`` (``J_i = Σ_k v^H M v / |P|²``).
    s_max : float, optional
        Bound on ``|S_i|`` (absolute, e.g. ``10**(8/20)`` for 8 dB).
    disk_alpha : float, optional
        Lower bound on the symmetric disk margin ``α = 1 / max |S − 1/2|``.
    t_max : float, optional
        Bound on ``|T_i|``.
    integral : bool, optional
        Keep ``Y(1) = 0`` (integral action); default: when ``K0`` has a pole at ``z = 1``.
        Channels of ``K0`` with a finite DC gain keep it finite (``X_j(1) = 0``).
    keep_integral_gain : bool
        Keep the integral gains ``k_j = lim (z − 1) K_j(z)`` of ``K0`` (linear: ``X_j(1) =
        k_j Y'(1)``); else the optimizer may shrink them, leaving a closed-loop pole next to
        ``z = 1`` (a near pole-zero cancellation: slow rejection of constant input disturbances).
    extra_poles : sequence of complex
        Further basis poles (``|z| < 1``; one of each conjugate pair): the result's order is
        ``K0``'s plus their number (with conjugates). They raise the order, not fix poles —
        the controller's poles are the zeros of ``Y`` — and start with zero weight.
    max_iter, rtol : int, float
        Iteration limit; stop when the worst-case cost decreases by less than ``rtol``
        (relative) in one iteration.
    solver : str
        cvxpy conic solver.

    Returns
    -------
    MultiModelResult
        ``(K, cost, cost_initial, history, info)``.
    """
    import cvxpy as cp

    omega = np.asarray(omega, float)
    dt = float(K0.dt)
    p = K0.noutputs
    if np.any(omega <= 0) or np.any(omega > math.pi / dt * (1 + 1e-12)):
        raise SynthesisError("multimodel_syn: the grid must lie in (0, π/T]")
    Gs, ss_plants = [], []
    for i, G in enumerate(plants):
        if isinstance(G, ct.StateSpace):
            if G.noutputs != 1 or G.ninputs != p:
                raise SynthesisError(f"multimodel_syn: plant {i} must have {p} inputs and 1 output")
            if abs(float(G.dt) - dt) > 1e-12 * dt:
                raise SynthesisError(f"multimodel_syn: plant {i} has dt = {G.dt}, the controller {dt}")
            Gs.append(frequency_response(G, omega)[:, 0, :])
            ss_plants.append(G)
        else:
            Gf = np.asarray(G, complex).reshape(omega.size, p)
            Gs.append(Gf)
            ss_plants.append(None)
    nP, nw = len(Gs), omega.size
    Ab, b, cy0, dx0, Cx0 = _coprime_basis(K0)
    Ab, b, cy0, Cx0 = _augment(Ab, b, cy0, Cx0, extra_poles)
    n = Ab.shape[0]
    theta0 = np.concatenate([cy0, dx0, Cx0.ravel()])
    nth = theta0.size
    z = np.exp(1j * omega * dt)
    phi = (np.linalg.solve(z[:, None, None] * np.eye(n)[None] - Ab[None], np.broadcast_to(b, (nw, n, 1)))[:, :, 0]
           if n else np.zeros((nw, 0), complex))
    # v = [Y, X] = v0 + E θ  per frequency: E (nw, 1+p, nθ)
    E = np.zeros((nw, 1 + p, nth), complex)
    E[:, 0, :n] = phi
    for j in range(p):
        E[:, 1 + j, n + j] = 1.0
        E[:, 1 + j, n + p + j * n:n + p + (j + 1) * n] = phi
    v0 = np.zeros((nw, 1 + p), complex)
    v0[:, 0] = 1.0
    # P = [1, G] v, per plant: (nw, nθ) and (nw,)
    Prow = [np.einsum("kj,kjt->kt", np.hstack([np.ones((nw, 1)), Gi]), E) for Gi in Gs]
    P0 = [np.hstack([np.ones((nw, 1)), Gi]) @ np.array([1.0] + [0.0] * p) for Gi in Gs]  # = 1
    Rs = []
    for i, Ci in enumerate(cost):
        Ci = np.asarray(Ci)
        if Ci.ndim == 1:
            R = np.zeros((nw, 1, 1 + p), complex)
            R[:, 0, 0] = np.sqrt(np.maximum(Ci, 0.0))
        else:
            w_, V_ = np.linalg.eigh(Ci)
            R = np.sqrt(np.maximum(w_, 0.0))[:, :, None] * np.conj(np.swapaxes(V_, 1, 2))
        Rs.append(R)
    if len(Rs) != nP:
        raise SynthesisError("multimodel_syn: one cost entry per plant")
    if integral is None:
        integral = bool(n) and bool(np.any(np.abs(np.linalg.eigvals(np.asarray(K0.A, float)) - 1.0) < 1e-9))
    y1 = (np.linalg.solve(np.eye(n) - Ab, b)[:, 0] if n else np.zeros(0)) if integral else None
    # with integral action (Y(1) = 0) a channel of K0 with finite DC gain has X_j(1) = 0; kept
    # so (a linear equality), else that actuator would integrate too (in a dual-stage loop the
    # microactuator then fights the VCM at DC: a closed-loop pole creeps to z = 1)
    finite_dc = []
    if integral:
        x1 = dx0 + Cx0 @ y1
        scale_x = np.abs(dx0) + np.abs(Cx0) @ np.abs(y1)
        finite_dc = [j for j in range(p) if abs(x1[j]) <= 1e-6 * max(scale_x[j], 1e-300)]
    # integral gains (K ≈ k_j / (z − 1) near z = 1, k_j = X_j(1) / Y'(1), Y'(1) = −c_y y2)
    # of K0 kept when asked: X_j(1) + k_j c_y y2 = 0 is linear in θ
    keep_ki = []
    if integral and keep_integral_gain:
        y2 = np.linalg.solve(np.eye(n) - Ab, y1)
        dY1 = -float(cy0 @ y2)
        keep_ki = [(j, float(x1[j]) / dY1) for j in range(p) if j not in finite_dc]

    def evaluate(theta):
        v = v0 + E @ theta
        P = [P0[i] + Prow[i] @ theta for i in range(nP)]
        J = np.array([float(np.sum(np.linalg.norm(Rs[i] @ v[:, :, None], axis=(1, 2)) ** 2 / np.abs(P[i]) ** 2))
                      for i in range(nP)])
        return v, P, J

    def stable(theta) -> bool:
        K = _controller(Ab, b, *_unpack(theta, n, p), dt, list(K0.output_labels))
        return all(G is None or _closed_loop_stable(G, K) for G in ss_plants)

    if not stable(theta0):
        raise SynthesisError("multimodel_syn: the initial controller does not stabilize every plant")
    theta = theta0.copy()
    v, P, J = evaluate(theta)
    if any(np.min(np.abs(Pi)) == 0 for Pi in P):
        raise SynthesisError("multimodel_syn: 1 + G K0 vanishes on the grid")
    J0 = J.copy()
    Jscale = max(float(J.max()), 1e-300)

    def directions(P):
        """Orthonormalized parameter directions ``θ = θ_c + T δ``: the SVD of the map θ → (P, Y)
        on the grid (each frequency divided by |P_c|); directions that move neither by more
        than 1e-9 of the largest are dropped (near-uncontrollable basis states of a
        realization; they leave the Newton systems of the cone solver singular)."""
        rows = []
        for Pr, Pi in zip(Prow, P):
            w1 = 1.0 / np.abs(Pi)[:, None]
            rows += [Pr * w1, E[:, 0, :] * w1]
        Z = np.vstack(rows)
        _, sv, Vt = np.linalg.svd(np.vstack([Z.real, Z.imag]), full_matrices=False)
        keep = sv > 1e-9 * sv[0]
        return Vt[keep].T / sv[keep][None, :] * math.sqrt(Z.shape[0])

    history, halvings, converged = [float(J.max())], 0, False
    it = 0
    EY_r, EY_i = np.real(E[:, 0, :]), np.imag(E[:, 0, :])
    REs = [np.einsum("krj,kjt->krt", Rs[i], E) / math.sqrt(Jscale) for i in range(nP)]   # (nw, r, nθ)
    Rv0s = [np.einsum("krj,kj->kr", Rs[i], v0) / math.sqrt(Jscale) for i in range(nP)]
    targets = {"s": s_max, "d": None if disk_alpha is None else 1.0 / disk_alpha, "t": t_max}

    def peaks(v, P):
        S = [v[:, 0] / Pi for Pi in P]
        return {"s": max(np.max(np.abs(Si)) for Si in S), "d": max(np.max(np.abs(Si - 0.5)) for Si in S),
                "t": max(np.max(np.abs(1.0 - Si)) for Si in S)}

    def solve_step(bounds, radius=None, solver_name=solver):
        Tdir = directions(P)
        d = cp.Variable(Tdir.shape[1])
        th = theta + Tdir @ d
        t = cp.Variable()
        # trust region: ‖d‖ is the RMS relative change of P and Y over the grid (directions())
        cons = [] if radius is None else [cp.norm(d, 2) <= radius]
        if integral:
            ny1 = float(np.linalg.norm(y1 @ Tdir[:n]))  # row scaled: basis poles near z = 1 make y1 large
            cons.append((1.0 + y1 @ th[:n]) / ny1 == 0)
            for j, kj in keep_ki:   # X_j(1) − k_j Y'(1) = 0
                row = np.zeros(nth)
                row[:n] = kj * y2
                row[n + j] = 1.0
                row[n + p + j * n:n + p + (j + 1) * n] = y1
                cons.append(row @ th / float(np.linalg.norm(row @ Tdir)) == 0)
            for j in finite_dc:   # X_j(1) = d_x[j] + C_x[j] y1 = 0
                row = np.zeros(nth)
                row[n + j] = 1.0
                row[n + p + j * n:n + p + (j + 1) * n] = y1
                cons.append(row @ th / float(np.linalg.norm(row @ Tdir)) == 0)
        Yr = 1.0 + EY_r @ th
        Yi = EY_i @ th
        for i in range(nP):
            # every frequency's cones divided by |P_c| (|P_c|² for the cost): all of order one
            Pc = P[i]
            absPc = np.abs(Pc)
            w1 = 1.0 / absPc
            Pr = cp.multiply(w1, np.real(P0[i]) + np.real(Prow[i]) @ th)
            Pim = cp.multiply(w1, np.imag(P0[i]) + np.imag(Prow[i]) @ th)
            Yrn, Yin = cp.multiply(w1, Yr), cp.multiply(w1, Yi)
            ell = cp.multiply(np.real(Pc) * w1, Pr) + cp.multiply(np.imag(Pc) * w1, Pim)  # Re(Pc^* P)/|Pc|²
            cons.append(ell >= 1e-6)
            if bounds["s"] is not None:
                cons.append(cp.SOC(bounds["s"] * ell, cp.vstack([Yrn, Yin]), axis=0))
            if bounds["d"] is not None:
                cons.append(cp.SOC(bounds["d"] * ell, cp.vstack([Yrn - 0.5 * Pr, Yin - 0.5 * Pim]), axis=0))
            if bounds["t"] is not None:
                cons.append(cp.SOC(bounds["t"] * ell, cp.vstack([Pr - Yrn, Pim - Yin]), axis=0))
            # cost: γ_k ≥ ‖R v‖² / q,  q = 2 Re(Pc^* P) − |Pc|²  (rotated cone, cost scaled)
            q = 2.0 * ell - 1.0
            RE, Rv0 = REs[i], Rv0s[i]
            g = cp.Variable(nw)
            rows = []
            for jr in range(RE.shape[1]):
                rows.append(cp.multiply(2.0 * w1, np.real(Rv0[:, jr]) + np.real(RE[:, jr, :]) @ th))
                rows.append(cp.multiply(2.0 * w1, np.imag(Rv0[:, jr]) + np.imag(RE[:, jr, :]) @ th))
            cons.append(cp.SOC(g + q, cp.vstack(rows + [g - q]), axis=0))
            cons.append(cp.sum(g) <= t)
        prob = cp.Problem(cp.Minimize(t), cons)
        if verbose:
            data_, _, _ = prob.get_problem_data(solver_name)
            A_, b_ = data_["A"], data_["b"]
            print(f"multimodel_syn: |A| max {abs(A_).max():.3g} min {abs(A_.data[A_.data != 0]).min():.3g}, "
                  f"|b| max {abs(b_).max():.3g}")
        try:
            prob.solve(solver=solver_name, verbose=verbose)
        except cp.error.SolverError as exc:
            status[0] = f"{solver_name}: solver error ({exc})"
            return None
        status[0] = f"{solver_name}: {prob.status}"
        if prob.status not in ("optimal", "optimal_inaccurate") or d.value is None:
            return None
        return Tdir @ d.value

    status = [""]
    failures: list[str] = []
    fallbacks = 0
    for it in range(1, max_iter + 1):
        # bounds the current point violates are tightened step by step (a phase 1 that keeps
        # every step feasible): 5 % below the current peak, or at the current peak
        pk = peaks(v, P)
        step = None
        for shrink in (0.95, 1.0 + 1e-6):
            bounds = {k: (None if targets[k] is None else max(targets[k], shrink * pk[k])) for k in targets}
            # the interior-point solver without, then with trust regions (large problems stall
            # far from θ_c where the inner approximation is loose); the first-order SCS last.
            # Every step is judged afterwards on the exact grid figures and by stability, so
            # an inaccurate solution costs optimality only.
            for radius, name in ((None, solver), (1.0, solver), (0.25, solver), (1.0, "SCS")):
                step = solve_step(bounds, radius, name)
                if step is not None:
                    fallbacks += (radius, name) != (None, solver)
                    break
                failures.append(f"iteration {it}: {status[0]}")
            if step is not None or all(targets[k] is None or pk[k] <= targets[k] for k in targets):
                break
        if step is None:
            raise SynthesisError(f"multimodel_syn: the cone program failed at iteration {it}: {status[0]}"
                                 f" (worst-case cost so far {history[-1]:.6g}, initial {history[0]:.6g})")
        new = None
        for _ in range(12):
            cand = theta + step
            _, Pn, Jn = evaluate(cand)
            ok = all(np.all(np.real(np.conj(P[i]) * Pn[i]) > 0) for i in range(nP))
            pn = peaks(v0 + E @ cand, Pn)
            feasible = all(targets[k] is None or pn[k] <= max(targets[k], pk[k]) * (1 + 1e-6) for k in targets)
            if ok and feasible and Jn.max() <= J.max() * (1 + 1e-9) and stable(cand):
                new = cand
                break
            step = 0.5 * step
            halvings += 1
        if new is None:
            break
        improvement = (J.max() - Jn.max()) / J.max()
        theta = new
        v, P, J = evaluate(theta)
        history.append(float(J.max()))
        pk_new = peaks(v, P)
        bounds_met = all(targets[k] is None or pk_new[k] <= targets[k] * (1 + 1e-6) for k in targets)
        if improvement < rtol and bounds_met:
            converged = True
            break
    cy, dx, Cx = _unpack(theta, n, p)
    K = _conditioned(_controller(Ab, b, cy, dx, Cx, dt, list(K0.output_labels)))
    S = [v[:, 0] / Pi for Pi in P]
    info = dict(iterations=it, halvings=halvings, converged=converged, solver=solver,
                integral=integral, finite_dc_channels=finite_dc, fallbacks=fallbacks, solver_failures=failures,
                s_peak=np.array([np.max(np.abs(Si)) for Si in S]),
                disk_alpha=np.array([1.0 / np.max(np.abs(Si - 0.5)) for Si in S]))
    return MultiModelResult(K, J, J0, history, info)
