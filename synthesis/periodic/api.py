"""Scripting API mirroring the LTI one: ``periodic_h2syn`` (nominal) and ``periodic_gcsyn``
(guaranteed cost, uncertain).

Units never matter: ``periodic_h2syn`` solves the problem in signals and states rescaled the
way :func:`synthesis._lti.scale_plant` rescales an LTI plant (controls and measurements per
channel, ``w``/``z`` to balance the Riccati data, a diagonal state balancing), computed from
the RMS over the period of each matrix entry; the controller is scaled back and the closed
loop and its cost are those of the plant as given. A plant in m and one in nm give the same
controller (up to the unit conversion), as ``h2syn`` does.
"""

from __future__ import annotations

import numpy as np

from .._lti import Partition, scale_plant
from ..errors import SynthesisError
from ..threads import small_dense_kernel
from .gcsyn import balance_plant, gc_synthesis_step, reconstruct_controller
from .riccati import periodic_h2_riccati
from .system import PeriodicSS, periodic_lft
from .uncertain import UncertainPeriodicSS

__all__ = ["periodic_h2syn", "scale_periodic"]


@small_dense_kernel(lambda P, *a, **k: 2 * P.nstates * P.N)
def periodic_h2syn(P: PeriodicSS, nmeas: int, ncon: int, method: str = "riccati",
                   balance: bool = True):
    """Periodic H2 (ℓ2 semi-norm) optimal output-feedback controller.

    Parameters
    ----------
    P : PeriodicSS
        Generalized plant, inputs [w; u] (last ``ncon`` are controls), outputs [z; y] (last
        ``nmeas`` are measurements); D22 = 0.
    method : ``"riccati"`` or ``"lmi"``
        ``"riccati"``: periodic Riccati difference equations (:mod:`.riccati`);
        ``"lmi"``: Lemma 2 with the change of variables (11) and reconstruction (12)–(13)
        (cvxpy + Clarabel).
    balance : bool
        LMI method only: solve in state coordinates where the Riccati design's closed loop
        has unit state covariance (a conditioning aid; the optimum is coordinate-free).

    Returns
    -------
    K : PeriodicSS (inputs y, outputs u), CL : PeriodicSS (w -> z), cost : float (ℓ2 semi-norm)

    Examples
    --------
    >>> import control, numpy as np
    >>> G = control.ss([[0.9]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], 1.0)
    >>> K, CL, c = periodic_h2syn(PeriodicSS.from_lti(G, 2), 1, 1)
    >>> CL.is_stable(), round(c, 4) == round(CL.l2seminorm(), 4)
    (True, True)
    """
    if method not in ("riccati", "lmi"):
        raise SynthesisError(f"periodic_h2syn: method must be 'riccati' or 'lmi', got {method!r}")
    Ps, sc = scale_periodic(P, nmeas, ncon)
    if method == "riccati":
        Ks, _, _ = periodic_h2_riccati(Ps, nmeas, ncon)
    else:
        Pu = UncertainPeriodicSS(Ps, [], nmeas, ncon)
        if balance:
            K0, _, _ = periodic_h2_riccati(Ps, nmeas, ncon)
            Pu = balance_plant(Pu, K0)
        sol = gc_synthesis_step(Pu)
        Ks = reconstruct_controller(Pu, sol)
    K = PeriodicSS(list(Ks.A), *zip(*(sc.controller(a, b, c, d)[1:] for a, b, c, d in zip(Ks.A, Ks.B, Ks.C, Ks.D))), P.dt)
    CL = periodic_lft(P, K, nmeas, ncon)
    if not CL.is_stable():
        raise SynthesisError(f"periodic_h2syn: {method} controller does not stabilize the plant")
    return K, CL, CL.l2seminorm()


def scale_periodic(P: PeriodicSS, nmeas: int, ncon: int):
    """Signal and (constant diagonal) state scaling of a periodic plant.

    Returns ``(Ps, sc)``: the scaled plant and the :class:`synthesis._lti.Scaling` (``x = T
    x~``, ``u = du u~``, ``y = dy y~``, ``w = cw w~``, ``z = cz z~``) computed by
    :func:`synthesis._lti.scale_plant` on the entrywise RMS of ``A_k, B_k, C_k, D_k`` over the
    period (any scaling is exact; this one makes the Riccati data of SI plants O(1)).
    """
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    if nw < 0 or nz < 0 or ncon < 1 or nmeas < 1:
        raise SynthesisError(f"periodic plant with {P.ninputs} inputs/{P.noutputs} outputs cannot have "
                             f"ncon={ncon}, nmeas={nmeas}")
    part = Partition(P.nstates, nw, ncon, nz, nmeas)
    rms = [np.sqrt(np.mean(np.stack(M) ** 2, axis=0)) for M in (P.A, P.B, P.C, P.D)]
    *_, sc = scale_plant(*rms, part)
    ti = 1.0 / sc.t
    cin = np.concatenate([np.full(nw, sc.cw), sc.du])
    cout = np.concatenate([np.full(nz, 1.0 / sc.cz), 1.0 / sc.dy])
    A = [a * ti[:, None] * sc.t[None, :] for a in P.A]
    B = [b * ti[:, None] * cin[None, :] for b in P.B]
    C = [c * cout[:, None] * sc.t[None, :] for c in P.C]
    D = [d * cout[:, None] * cin[None, :] for d in P.D]
    return PeriodicSS(A, B, C, D, P.dt), sc
