"""Private state-space helpers shared by the LTI synthesis modules.

Plain functions on ``control.StateSpace`` objects (python-control conventions): the
generalized plant ``P`` has inputs ``[w; u]`` and outputs ``[z; y]`` with the *last* ``ncon``
inputs the controls and the *last* ``nmeas`` outputs the measurements; a controller ``K``
closes ``u = K y`` (positive feedback, the lower LFT ``F_l(P, K)``), as in MATLAB's
``hinfsyn`` and python-control's ``hinfsyn``/``h2syn``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg as sla

from .errors import SynthesisError


def ssdata(sys) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Float copies of (A, B, C, D) of a ``StateSpace`` (transfer functions are realized)."""
    if isinstance(sys, ct.TransferFunction):
        sys = ct.tf2ss(sys)
    if not isinstance(sys, ct.StateSpace):
        raise SynthesisError(f"expected a control.StateSpace plant, got {type(sys).__name__}")
    A, B, C, D = (np.array(M, dtype=float, copy=True) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    A = A.reshape(n, n)
    B = B.reshape(n, -1) if n else np.zeros((0, sys.ninputs))
    C = C.reshape(-1, n) if n else np.zeros((sys.noutputs, 0))
    D = D.reshape(sys.noutputs, sys.ninputs)
    for name, M in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(M)):
            raise SynthesisError(f"plant matrix {name} contains NaN or inf")
    return A, B, C, D


def timebase(sys) -> float:
    """0.0 for continuous time, the sample time (s) for discrete time."""
    dt = sys.dt
    if dt is None or dt == 0:
        return 0.0
    if dt is True:
        raise SynthesisError("discrete plant with unspecified sample time (dt=True); give dt in s")
    return float(dt)


def is_stable(A: np.ndarray, dt: float, margin: float = 0.0) -> bool:
    """All eigenvalues in the open left half plane (dt=0) or the open unit disc."""
    if A.size == 0:
        return True
    ev = np.linalg.eigvals(A)
    if dt:
        return bool(np.all(np.abs(ev) < 1.0 - margin))
    return bool(np.all(ev.real < -margin))


@dataclass
class Partition:
    """Sizes of a generalized plant ``[w; u] -> [z; y]``."""

    n: int
    nw: int
    nu: int
    nz: int
    ny: int

    def split(self, B: np.ndarray, C: np.ndarray, D: np.ndarray):
        """(B1, B2, C1, C2, D11, D12, D21, D22)."""
        nw, nz = self.nw, self.nz
        return (B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw], D[nz:, nw:])


def partition(P, nmeas: int, ncon: int) -> Partition:
    """Check ``nmeas``/``ncon`` against the plant and return its partition sizes."""
    if not isinstance(P, ct.StateSpace):
        raise SynthesisError(f"plant P must be a control.StateSpace, got {type(P).__name__}")
    for name, val in (("nmeas", nmeas), ("ncon", ncon)):
        if int(val) != val or val < 1:
            raise SynthesisError(f"{name} must be a positive integer, got {val!r}")
    nmeas, ncon = int(nmeas), int(ncon)
    if ncon >= P.ninputs:
        raise SynthesisError(
            f"ncon={ncon} leaves no disturbance input: the plant has {P.ninputs} inputs"
        )
    if nmeas >= P.noutputs:
        raise SynthesisError(
            f"nmeas={nmeas} leaves no performance output: the plant has {P.noutputs} outputs"
        )
    return Partition(P.nstates, P.ninputs - ncon, ncon, P.noutputs - nmeas, nmeas)


def signal_names(P, nmeas: int, ncon: int) -> tuple[list[str], list[str], list[str], list[str]]:
    """(w, u, z, y) signal names of a partitioned plant."""
    ins, outs = list(P.input_labels), list(P.output_labels)
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    return ins[:nw], ins[nw:], outs[:nz], outs[nz:]


def lft(A, B, C, D, part: Partition, Ak, Bk, Ck, Dk):
    """Closed loop ``F_l(P, K)`` matrices for ``u = K y`` (raises if ill-posed).

    Returns (Acl, Bcl, Ccl, Dcl) with closed-loop state ``[x; xK]``.
    """
    B1, B2, C1, C2, D11, D12, D21, D22 = part.split(B, C, D)
    nk = Ak.shape[0]
    M = np.eye(part.ny) - D22 @ Dk
    try:
        Mi = np.linalg.inv(M)  # (I - D22 Dk)^-1
    except np.linalg.LinAlgError:
        raise SynthesisError("interconnection is ill-posed: I - D22 Dk is singular") from None
    Ni = np.eye(part.nu) + Dk @ Mi @ D22  # (I - Dk D22)^-1
    Acl = np.block(
        [
            [A + B2 @ Ni @ Dk @ C2, B2 @ Ni @ Ck],
            [Bk @ Mi @ C2, Ak + Bk @ Mi @ D22 @ Ck],
        ]
    )
    Bcl = np.vstack([B1 + B2 @ Ni @ Dk @ D21, Bk @ Mi @ D21])
    Ccl = np.hstack([C1 + D12 @ Ni @ Dk @ C2, D12 @ Ni @ Ck])
    Dcl = D11 + D12 @ Ni @ Dk @ D21
    if nk == 0:
        Acl, Bcl, Ccl = Acl[: part.n, : part.n], Bcl[: part.n], Ccl[:, : part.n]
    return Acl, Bcl, Ccl, Dcl


def closed_loop(P, K, nmeas: int, ncon: int):
    """``F_l(P, K)`` as a named ``StateSpace`` (inputs w, outputs z)."""
    part = partition(P, nmeas, ncon)
    A, B, C, D = ssdata(P)
    Ak, Bk, Ck, Dk = ssdata(K)
    if Bk.shape[1] != part.ny or Ck.shape[0] != part.nu:
        raise SynthesisError(
            f"controller has {K.ninputs} inputs and {K.noutputs} outputs; the plant has "
            f"nmeas={part.ny} and ncon={part.nu}"
        )
    w, _, z, _ = signal_names(P, nmeas, ncon)
    Acl, Bcl, Ccl, Dcl = lft(A, B, C, D, part, Ak, Bk, Ck, Dk)
    return ct.ss(Acl, Bcl, Ccl, Dcl, P.dt, inputs=w, outputs=z, name="CL")


def loop_shift_d22(Ak, Bk, Ck, Dk, D22):
    """Controller for the plant with feedthrough ``D22`` from one designed for ``D22 = 0``.

    If ``K0`` stabilizes ``P`` with ``D22`` removed, ``K = K0 (I + D22 K0)^-1`` gives the same
    closed loop on the true plant (Zhou, Doyle & Glover, sec. 17.2.1).
    """
    if not np.any(D22):
        return Ak, Bk, Ck, Dk
    ny = D22.shape[0]
    M = np.eye(ny) + D22 @ Dk
    try:
        Mi = np.linalg.inv(M)
    except np.linalg.LinAlgError:
        raise SynthesisError("loop shift for D22 is ill-posed: I + D22 Dk is singular") from None
    Dn = Dk @ Mi
    Cn = Ck - Dk @ Mi @ D22 @ Ck
    Bn = Bk @ Mi
    An = Ak - Bk @ Mi @ D22 @ Ck
    return An, Bn, Cn, Dn


def bilinear_d2c(A, B, C, D, alpha: float):
    """Discrete -> continuous by ``s = alpha (z - 1)/(z + 1)`` (balanced form, Chen (4.151)).

    With ``alpha = 1`` this is Chen's Lemma 3.5.2 (a = 1); ``alpha = 2/T`` is Tustin. The map
    preserves the H-infinity norm exactly and stability (unit disc <-> left half plane).
    """
    n = A.shape[0]
    I = np.eye(n)
    try:
        lu = sla.lu_factor(A + I, check_finite=False)
    except (ValueError, np.linalg.LinAlgError):
        raise SynthesisError("bilinear transform: A has an eigenvalue at z = -1") from None
    if np.min(np.abs(np.diag(lu[0]))) < 1e-12 * max(1.0, np.linalg.norm(A, 1)):
        raise SynthesisError("bilinear transform: A has an eigenvalue at z = -1")
    AiB = sla.lu_solve(lu, B)
    CAi = sla.lu_solve(lu, C.T, trans=1).T
    Ac = alpha * sla.lu_solve(lu, A - I)
    s = np.sqrt(2.0 * alpha)
    return Ac, s * AiB, s * CAi, D - C @ AiB


def bilinear_c2d(A, B, C, D, alpha: float):
    """Inverse of :func:`bilinear_d2c`: ``z = (alpha + s)/(alpha - s)``."""
    n = A.shape[0]
    I = np.eye(n)
    M = alpha * I - A
    try:
        lu = sla.lu_factor(M, check_finite=False)
    except (ValueError, np.linalg.LinAlgError):
        raise SynthesisError("bilinear transform: A has an eigenvalue at s = alpha") from None
    MiB = sla.lu_solve(lu, B)
    CMi = sla.lu_solve(lu, C.T, trans=1).T
    Ad = sla.lu_solve(lu, alpha * I + A)
    s = np.sqrt(2.0 * alpha)
    return Ad, s * MiB, s * CMi, D + C @ MiB


def balance_states(A, B, C):
    """Diagonal state scaling ``T`` (x = T x~) balancing ``[[A, B], [C, 0]]``.

    Returns (A~, B~, C~, t) with ``A~ = T^-1 A T``, ``B~ = T^-1 B``, ``C~ = C T``, ``T = diag(t)``.
    """
    n = A.shape[0]
    if n == 0:
        return A, B, C, np.ones(0)
    nb, nc = B.shape[1], C.shape[0]
    M = np.zeros((n + nc + nb, n + nc + nb))
    M[:n, :n] = np.abs(A)
    # couple states to inputs/outputs so that the scaling also equalizes B rows and C columns
    M[:n, n + nc :] = np.abs(B)
    M[n : n + nc, :n] = np.abs(C)
    M[n + nc :, :n] = np.abs(B).T
    M[:n, n : n + nc] = np.abs(C).T
    _, (scale, _) = sla.matrix_balance(M, permute=False, separate=True)
    # normalized by (the square root of) the geometric mean, in logs: a product of a hundred
    # scale factors overflows (the lifted multi-rate loops have that many states)
    lg = np.log2(scale[:n])
    t = 2.0 ** np.round(lg - 0.5 * np.mean(lg))  # powers of two: exact scaling
    return A * (1.0 / t)[:, None] * t[None, :], B / t[:, None], C * t[None, :], t


def rms_scale(v: np.ndarray) -> float:
    """A power of two close to the RMS of the nonzero entries of ``v`` (1 if none)."""
    v = np.abs(np.asarray(v, dtype=float))
    v = v[v > 0]
    if v.size == 0:
        return 1.0
    return float(2.0 ** np.round(np.log2(np.sqrt(np.mean(v**2)))))


@dataclass
class Scaling:
    """Signal and state scalings of a generalized plant (see :func:`scale_plant`).

    ``x = diag(t) x~``, ``u = diag(du) u~``, ``y = diag(dy) y~``, ``w = cw w~``, ``z = cz z~``;
    a controller ``K~`` of the scaled plant is ``K = diag(du) K~ diag(1/dy)`` for the original
    one (with controller states kept), and closed-loop norms scale by ``cz / cw``.
    """

    t: np.ndarray
    du: np.ndarray
    dy: np.ndarray
    cw: float
    cz: float

    def controller(self, Ak, Bk, Ck, Dk):
        return Ak, Bk / self.dy[None, :], self.du[:, None] * Ck, self.du[:, None] * Dk / self.dy[None, :]

    @property
    def gain(self) -> float:
        return self.cz / self.cw


def _p2(x: float) -> float:
    """Nearest power of two (exact scaling)."""
    return float(2.0 ** np.round(np.log2(x))) if x > 0 and np.isfinite(x) else 1.0


def _inverse(M: np.ndarray) -> np.ndarray:
    """Pseudo-inverse of a symmetric positive semidefinite ``M`` (k x k), cut relative to
    each channel's own scale: ``M = S N S`` with ``S = diag(M)^1/2``, ``M^+ = S^-1 N^+ S^-1``.

    Not ``pinv(M)``: its cutoff is relative to the largest singular value, and after the
    per-channel scaling a weak measurement (a gage that sees almost no strain) gives one
    channel a noise covariance ~1e16 times the others' -- ``pinv`` then drops the *strong*
    channels and the scalars of :func:`scale_plant` are off by orders of magnitude."""
    d = np.sqrt(np.clip(np.diag(M), 0.0, None))
    s = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
    try:
        return s[:, None] * np.linalg.pinv(s[:, None] * M * s[None, :], hermitian=True) * s[None, :]
    except np.linalg.LinAlgError:  # pragma: no cover - SVD of a tiny matrix
        return np.zeros_like(M)


def scale_plant(A, B, C, D, part: Partition, balance: bool = True):
    """Rescale signals and states of a generalized plant for well-conditioned synthesis.

    Controls and measurements are scaled per channel (geometric mean of the state and
    feedthrough gains), the states by a diagonal balancing, and ``z``/``w`` by the scalars
    that balance the off-diagonal blocks of the two Hamiltonians:
    ``cz^4 = ||C1'C1|| / ||B2 (D12'D12)^-1 B2'||`` and
    ``cw^4 = ||C2'(D21 D21')^-1 C2|| / ||B1 B1'||``.
    The closed loop of the original plant with the back-scaled controller equals the scaled
    closed loop times ``cz/cw``; the optimal controller is unchanged.
    """
    B1, B2, C1, C2, D11, D12, D21, D22 = part.split(B, C, D)

    def nrm(v):
        return float(np.linalg.norm(v)) if np.any(v) else 0.0

    du = np.array([
        _p2(1.0 / np.sqrt(nrm(B2[:, j]) * nrm(D12[:, j]))) if nrm(B2[:, j]) and nrm(D12[:, j])
        else _p2(1.0 / max(nrm(B2[:, j]), nrm(D12[:, j]), 1e-300)) for j in range(part.nu)
    ])
    dy = np.array([
        _p2(np.sqrt(nrm(C2[i]) * nrm(D21[i]))) if nrm(C2[i]) and nrm(D21[i])
        else _p2(max(nrm(C2[i]), nrm(D21[i]), 1e-300)) for i in range(part.ny)
    ])
    B2 = B2 * du[None, :]
    D12 = D12 * du[None, :]
    D22 = D22 * du[None, :] / dy[:, None]
    C2 = C2 / dy[:, None]
    D21 = D21 / dy[:, None]
    Bs = np.hstack([B1, B2])
    Cs = np.vstack([C1, C2])
    if balance:
        As, Bs, Cs, t = balance_states(A, Bs, Cs)
    else:
        As, t = A, np.ones(A.shape[0])
    B1, B2 = Bs[:, : part.nw], Bs[:, part.nw :]
    C1, C2 = Cs[: part.nz], Cs[part.nz :]
    G = B2 @ _inverse(D12.T @ D12) @ B2.T
    V = C2.T @ _inverse(D21 @ D21.T) @ C2
    q, gn = nrm(C1.T @ C1), nrm(G)
    pn, vn = nrm(B1 @ B1.T), nrm(V)
    cz = _p2((q / gn) ** 0.25) if q and gn else _p2(max(nrm(C1), nrm(D11), nrm(D12), 1e-300))
    cw = _p2((vn / pn) ** 0.25) if pn and vn else _p2(1.0 / max(nrm(B1), nrm(D21), nrm(D11), 1e-300))
    Bs = np.hstack([B1 * cw, B2])
    Cs = np.vstack([C1 / cz, C2])
    Ds = np.block([[D11 * cw / cz, D12 / cz], [D21 * cw, D22]])
    return As, Bs, Cs, Ds, Scaling(t, du, dy, cw, cz)


def rank_check(M: np.ndarray, kind: str, name: str, hint: str, rtol: float = 1e-9) -> None:
    """Raise unless ``M`` has full column (kind='col') or row (kind='row') rank."""
    k = M.shape[1] if kind == "col" else M.shape[0]
    if k == 0:
        return
    if (kind == "col" and M.shape[0] < k) or (kind == "row" and M.shape[1] < k):
        raise SynthesisError(f"{name} {M.shape} cannot have full {'column' if kind == 'col' else 'row'} rank; {hint}")
    s = np.linalg.svd(M, compute_uv=False)
    if s[-1] <= rtol * max(s[0], 1e-300) or s[0] == 0:
        raise SynthesisError(f"{name} does not have full {'column' if kind == 'col' else 'row'} rank; {hint}")
