"""H2-optimal output feedback, continuous and discrete time (Chen et al., sec. 4.3).

``h2syn(P, nmeas, ncon)`` follows python-control: ``P`` has inputs ``[w; u]`` and outputs
``[z; y]`` (controls and measurements last), the controller closes ``u = K y`` and the call
returns the named tuple ``(K, CL, gamma, info)`` (:class:`synthesis.result.SynthesisResult`)
with ``CL = F_l(P, K)`` and ``gamma = ||CL||_2``. Unlike
python-control's ``h2syn`` it needs no slycot and also solves discrete-time plants.

Regular case (Chen's assumptions): ``D12`` full column rank (every control is penalized in
``z``) and ``D21`` full row rank (every measurement is noisy); a singular problem is
ε-regularized with continuation (:mod:`synthesis.regularize`, each step's controller judged
on the original plant) unless ``regularize=False``. A nonzero ``D22`` is handled by a loop
shift. In continuous time ``D11`` must be zero (else the H2 norm is infinite).

Continuous time, Chen (4.23)-(4.27) in python-control's names::

    X: A'X + XA - (XB2 + C1'D12)(D12'D12)^-1(B2'X + D12'C1) + C1'C1 = 0      (4.26)
    Y: AY + YA' - (YC2' + B1D21')(D21D21')^-1(C2Y + D21B1') + B1B1' = 0      (4.27)
    F = -(D12'D12)^-1 (B2'X + D12'C1),  L = -(YC2' + B1D21')(D21D21')^-1
    K:  xk' = (A + B2F + LC2) xk - L y,  u = F xk                             (4.23), (4.59)

(Chen's (4.23) sign convention is corrected as REFERENCES.md says: use (4.59)'s B = -K, C = F.)

Discrete time, Chen (4.81)-(4.86) with the erratum (4.84) ``D2'D2 -> D2'C2``, plus the
``D12'D11`` term of a nonzero ``D11``::

    F = -(B2'XB2 + D12'D12)^-1 (B2'XA + D12'C1)                                  (4.82)
    L = -(AYC2' + B1D21')(D21D21' + C2YC2')^-1                                   (4.83)
    N = -(B2'XB2 + D12'D12)^-1 [(B2'XA + D12'C1) Y C2' + (B2'XB1 + D12'D11) D21']
        (D21D21' + C2YC2')^-1                                                    (4.84)
    K:  xk+ = (A + B2F + LC2 - B2NC2) xk + (B2N - L) y,  u = (F - NC2) xk + N y  (4.81)

Examples
--------
>>> import control as ct, numpy as np
>>> P = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0, 0, 0], [1, 0, 1]],
...           [[1, 0], [0, 0], [1, 0]], [[0, 0, 0], [0, 0, 1], [0, 1, 0]])
>>> K, CL, gamma, info = h2syn(P, 1, 1)
>>> round(gamma, 6)  # equals python-control/slycot h2syn on this plant
2.912951
"""

from __future__ import annotations

import control as ct
import numpy as np

from ._lti import (
    Partition,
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
from .lti_norms import h2norm
from .regularize import EPS_STEPS, augment, rank_deficient, weights
from .result import SynthesisInfo, SynthesisResult
from .threads import small_dense_kernel
from .riccati import solve_care, solve_dare

__all__ = ["h2syn", "h2_controller"]

_D12_HINT = (
    "every control input must be penalized in the performance outputs (add a control-effort "
    "weight), or use regularize=True or method='lmi'"
)
_D21_HINT = "every measurement needs its own noise input (add sensor noise), or use regularize=True or method='lmi'"


@small_dense_kernel(lambda P, *a, **k: 2 * P.nstates)
def h2syn(P, nmeas: int, ncon: int, method: str = "riccati", regularize: bool = True) -> SynthesisResult:
    """H2-optimal output-feedback controller.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, continuous (``dt=0``) or discrete (``dt>0``), inputs ``[w; u]``,
        outputs ``[z; y]``.
    nmeas, ncon : int
        Number of measurements (last outputs) and controls (last inputs).
    method : {"riccati", "lmi"}
        Riccati formulas (default) or the LMI of :func:`synthesis.lmi.h2syn_lmi`.
    regularize : bool
        ε-regularize a singular problem (default); False raises naming ``D12``/``D21``.

    Returns
    -------
    K : control.StateSpace
        Controller ``u = K y`` (same time base as ``P``; inputs named like ``y``, outputs like
        ``u``).
    CL : control.StateSpace
        Closed loop ``w -> z``.
    gamma : float
        ``||CL||_2`` (Gramian based, :func:`synthesis.analysis.h2norm`).
    info : SynthesisInfo
        ``method``, ``norm = "h2"``, ``gamma_verified`` (= ``gamma``), ``epsilon`` and the
        continuation in ``notes`` for a regularized problem.

    The four are returned as a :class:`~synthesis.result.SynthesisResult` named tuple.
    """
    if method == "lmi":
        from .lmi import h2syn_lmi

        return h2syn_lmi(P, nmeas, ncon)
    if method != "riccati":
        raise SynthesisError(f"h2syn: method must be 'riccati' or 'lmi', got {method!r}")
    part = partition(P, nmeas, ncon)
    dt = timebase(P)
    A, B, C, D = ssdata(P)
    bad12, bad21 = rank_deficient(*part.split(B, C, D)[5:7])
    if (bad12 or bad21) and regularize:
        return _regularized(P, nmeas, ncon, bad12, bad21)
    Ak, Bk, Ck, Dk = _h2_matrices(A, B, C, D, part, dt)
    K = _named_controller(P, nmeas, ncon, Ak, Bk, Ck, Dk, "K_h2")
    CL = closed_loop(P, K, nmeas, ncon)
    gamma = h2norm(CL)
    return SynthesisResult(K, CL, gamma, SynthesisInfo("riccati", "h2", gamma))


@small_dense_kernel(lambda P, *a, **k: 2 * P.nstates)
def h2_controller(P, nmeas: int, ncon: int):
    """The controller of :func:`h2syn` (Riccati method, regularized when singular) without
    its closed loop and norm: for callers that judge the controller on another plant (the
    margin search scores every design on the plant with its runout input), the regular
    problem costs the two Riccati equations only. A singular problem goes through
    :func:`h2syn` (its ε continuation compares closed-loop norms)."""
    part = partition(P, nmeas, ncon)
    A, B, C, D = ssdata(P)
    if any(rank_deficient(*part.split(B, C, D)[5:7])):
        return h2syn(P, nmeas, ncon).K
    return _named_controller(P, nmeas, ncon, *_h2_matrices(A, B, C, D, part, timebase(P)),
                             "K_h2")


def _regularized(P, nmeas, ncon, bad12: bool, bad21: bool) -> SynthesisResult:
    """ε continuation of a singular H2 problem (:mod:`synthesis.regularize`)."""
    part = partition(P, nmeas, ncon)
    dt = timebase(P)
    As, Bs, Cs, Ds, sc = scale_plant(*ssdata(P), part)
    best, steps = None, []
    for eps in EPS_STEPS:
        e12, e21 = weights(Bs, Cs, Ds, part, eps, bad12, bad21)
        Aa, Ba, Ca, Da, pa = augment(As, Bs, Cs, Ds, part, e12, e21)
        try:
            Ak, Bk, Ck, Dk = sc.controller(*_h2_matrices(Aa, Ba, Ca, Da, pa, dt))
        except SynthesisError as exc:
            steps.append(f"{eps:.0e}: {exc}")
            break
        K = _named_controller(P, nmeas, ncon, Ak, Bk, Ck, Dk, "K_h2")
        CL = closed_loop(P, K, nmeas, ncon)
        g = h2norm(CL)
        steps.append(f"{eps:.0e} -> {g:.6g}")
        if best is None or g < best[2] * (1 - 1e-6):
            improved = best is None or g < best[2] * (1 - 1e-4)
            best = (K, CL, g, eps)
            if not improved:
                break
        else:
            break
    if best is None:
        raise SynthesisError(f"h2syn: the regularized problem has no solution ({steps[-1]})")
    K, CL, g, eps = best
    which = " and ".join(n for n, b in (("D12 (controls -> z)", bad12), ("D21 (w -> measurements)", bad21)) if b)
    note = f"eps-regularized ({which}), continuation " + ", ".join(steps)
    return SynthesisResult(K, CL, g, SynthesisInfo("riccati", "h2", g, epsilon=eps, notes=(note,)))


def _named_controller(P, nmeas, ncon, Ak, Bk, Ck, Dk, name):
    _, u, _, y = signal_names(P, nmeas, ncon)
    return ct.ss(Ak, Bk, Ck, Dk, P.dt, inputs=y, outputs=u, name=name)


def _h2_matrices(A, B, C, D, part: Partition, dt: float):
    """Controller matrices of the regular H2 problem (unscaled plant in, unscaled K out)."""
    B1, B2, C1, C2, D11, D12, D21, D22 = part.split(B, C, D)
    rank_check(D12, "col", "D12 (controls -> performance outputs)", _D12_HINT)
    rank_check(D21, "row", "D21 (disturbances -> measurements)", _D21_HINT)
    if not dt and np.any(D11 != 0):
        bad = np.argwhere(D11 != 0)[0]
        raise SynthesisError(
            "continuous H2: D11 must be zero (the H2 norm of a closed loop with direct "
            f"feedthrough w->z is infinite); D11[{bad[0]}, {bad[1]}] = {D11[tuple(bad)]:.3g}"
        )
    As, Bs, Cs, Ds, sc = scale_plant(A, B, C, D, part)
    B1, B2, C1, C2, D11, D12, D21, D22 = part.split(Bs, Cs, Ds)
    R = D12.T @ D12
    V = D21 @ D21.T
    if not dt:
        X = solve_care(As, B2, C1.T @ C1, R, C1.T @ D12, name="H2 control Riccati (Chen 4.26)")
        Y = solve_care(As.T, C2.T, B1 @ B1.T, V, B1 @ D21.T, name="H2 filter Riccati (Chen 4.27)")
        F = -np.linalg.solve(R, B2.T @ X + D12.T @ C1)
        L = -np.linalg.solve(V, C2 @ Y + D21 @ B1.T).T
        Ak, Bk, Ck, Dk = As + B2 @ F + L @ C2, -L, F, np.zeros((part.nu, part.ny))
    else:
        X = solve_dare(As, B2, C1.T @ C1, R, C1.T @ D12, name="discrete H2 control Riccati (Chen 4.85)")
        Y = solve_dare(As.T, C2.T, B1 @ B1.T, V, B1 @ D21.T, name="discrete H2 filter Riccati (Chen 4.86)")
        Rx = B2.T @ X @ B2 + R
        Vy = C2 @ Y @ C2.T + V
        F = -np.linalg.solve(Rx, B2.T @ X @ As + D12.T @ C1)
        L = -np.linalg.solve(Vy, C2 @ Y @ As.T + D21 @ B1.T).T
        N = -np.linalg.solve(Rx, (B2.T @ X @ As + D12.T @ C1) @ Y @ C2.T + (B2.T @ X @ B1 + D12.T @ D11) @ D21.T)
        N = np.linalg.solve(Vy.T, N.T).T
        Ak = As + B2 @ F + L @ C2 - B2 @ N @ C2
        Bk = B2 @ N - L
        Ck = F - N @ C2
        Dk = N
    # controller states are plant (scaled) states; undo the signal scaling and the D22 shift
    Ak, Bk, Ck, Dk = sc.controller(Ak, Bk, Ck, Dk)
    return loop_shift_d22(Ak, Bk, Ck, Dk, part.split(B, C, D)[7])
