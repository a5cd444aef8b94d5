"""Modal state-space forms of flexible structures (Gawronski ch. 2, Appendix A.1–A.6).

Second-order modal model (2.19): q̈m + 2ZΩ q̇m + Ω² qm = Bm u, y = Cmq qm + Cmv q̇m, with
mass-normalized modes Φ (2.14)–(2.25).  State-space modal forms, mode by mode
(2.52)–(2.54):

- form 1: xi = (ωi qmi, q̇mi), Ai = [[0, ωi], [−ωi, −2ζiωi]], Ci = [cqi/ωi, cvi];
- form 2: xi = (ωi qmi, ζiωi qmi + q̇mi), Ai = [[−ζiωi, ωi], [−ωi + ζi²ωi, −ζiωi]],
  Ci = [cqi/ωi − ζi cvi, cvi] — the exact (2.41) with the errata sign of block (2,1):
  −Ω + Z²Ω (printed −Ω − Z²Ω); ``exact=False`` drops the ζ² term as in (2.42)/(2.53);
- form 3: xi = (qmi, q̇mi), Ai = [[0, 1], [−ωi², −2ζiωi]], Ci = [cqi, cvi].

:func:`modal1` and :func:`modal2` transform an arbitrary realization (A, B, C) into forms 1
and 2 (Appendix A.1/A.2) — unlike the printed code they work with real poles (kept as 1×1
blocks) and they apply the correction step that zeroes the first entry of each B block.

>>> import numpy as np
>>> from synthesis.textbook.structures import three_mass
>>> M, D, K = three_mass(alpha_k=0.01)
>>> om, ze, Phi = modal_parameters(M, K, D)
>>> np.round(om, 4).tolist(), np.round(ze, 4).tolist()
([0.7708, 2.1598, 3.121], [0.0039, 0.0108, 0.0156])
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import control

from ..errors import SynthesisError

__all__ = [
    "modal_parameters",
    "nodal_ss",
    "modal_ss",
    "modal_from_nodal",
    "modal1",
    "modal2",
    "mode_blocks",
]


def _arr2(x, name, shape0=None):
    a = np.atleast_2d(np.asarray(x, float))
    if not np.all(np.isfinite(a)):
        raise SynthesisError(f"{name} contains NaN or inf")
    if shape0 is not None and a.shape[0] != shape0:
        raise SynthesisError(f"{name} has {a.shape[0]} rows, expected {shape0}")
    return a


def modal_parameters(M, K, D=None, order: str = "ascending"):
    """Natural frequencies, modal damping and mass-normalized modes (2.9)–(2.22).

    Parameters
    ----------
    M, K : (nd, nd) mass (positive definite) and stiffness (positive semidefinite).
    D : (nd, nd), optional damping; ζ = ½ diag(Φᵀ D Φ)/ω (2.22) — the off-diagonal part of
        Φᵀ D Φ (non-proportional damping) is ignored.
    order : "ascending" (default) or "descending" frequency (the book's Ex 2.2 order).

    Returns
    -------
    omega (n,) rad/s, zeta (n,), Phi (nd, n) with Φᵀ M Φ = I.
    """
    M = _arr2(M, "M")
    K = _arr2(K, "K", M.shape[0])
    if M.shape != K.shape or M.shape[0] != M.shape[1]:
        raise SynthesisError(f"M {M.shape} and K {K.shape} must be square and equal")
    try:
        lam, Phi = sla.eigh(K, M)
    except np.linalg.LinAlgError as exc:
        raise SynthesisError(f"M is not positive definite: {exc}") from exc
    if lam.min() < -1e-9 * max(1.0, abs(lam).max()):
        raise SynthesisError(f"K is indefinite (eigenvalue {lam.min():.4g} of K phi = w^2 M phi)")
    omega = np.sqrt(np.clip(lam, 0.0, None))
    # sign convention (as in the book's Ex 2.2): first non-negligible entry of a mode > 0
    big = np.abs(Phi) > 1e-8 * np.abs(Phi).max(axis=0)
    idx = np.argmax(big, axis=0)
    Phi = Phi * np.sign(Phi[idx, np.arange(Phi.shape[1])])
    if D is not None:
        D = _arr2(D, "D", M.shape[0])
        dm = np.einsum("ji,jk,ki->i", Phi, D, Phi)
        with np.errstate(divide="ignore", invalid="ignore"):
            zeta = np.where(omega > 0, 0.5 * dm / np.where(omega > 0, omega, 1.0), 0.0)
    else:
        zeta = np.zeros_like(omega)
    if order == "descending":
        omega, zeta, Phi = omega[::-1], zeta[::-1], Phi[:, ::-1]
    elif order != "ascending":
        raise SynthesisError(f"order must be 'ascending' or 'descending', got {order!r}")
    return omega, zeta, Phi


def nodal_ss(M, D, K, Bo, Coq=None, Cov=None) -> control.StateSpace:
    """Nodal state-space model (2.35), state x = (q, q̇).

    Bo (nd, s) input, Coq / Cov (r, nd) displacement / velocity output matrices.
    """
    M = _arr2(M, "M")
    nd = M.shape[0]
    K = _arr2(K, "K", nd)
    D = np.zeros((nd, nd)) if D is None else _arr2(D, "D", nd)
    Bo = np.asarray(Bo, float).reshape(nd, -1)
    if Coq is None and Cov is None:
        raise SynthesisError("nodal_ss needs Coq or Cov")
    r = (Coq if Coq is not None else Cov)
    r = np.atleast_2d(np.asarray(r, float)).shape[0]
    Coq = np.zeros((r, nd)) if Coq is None else _arr2(Coq, "Coq").reshape(r, nd)
    Cov = np.zeros((r, nd)) if Cov is None else _arr2(Cov, "Cov").reshape(r, nd)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((nd, nd)), np.eye(nd)], [-Mi @ K, -Mi @ D]])
    B = np.vstack([np.zeros_like(Bo), Mi @ Bo])
    C = np.hstack([Coq, Cov])
    return control.ss(A, B, C, np.zeros((r, B.shape[1])))


def modal_ss(omega, zeta, Bm, Cmq=None, Cmv=None, form: int = 2, exact: bool = True
             ) -> control.StateSpace:
    """Block-diagonal modal state-space representation (2.52)–(2.54), states per mode.

    Parameters
    ----------
    omega, zeta : (n,) natural frequencies (rad/s, > 0) and damping ratios.
    Bm : (n, s) modal input matrix (2.23).
    Cmq, Cmv : (r, n) modal displacement / rate output matrices (2.24)–(2.25).
    form : 1, 2 or 3.
    exact : for form 2, keep the ζ² term of (2.41) (errata sign, −Ω + Z²Ω); otherwise (2.53).
    """
    omega = np.asarray(omega, float).ravel()
    zeta = np.asarray(zeta, float).ravel()
    n = omega.size
    if zeta.size != n:
        raise SynthesisError(f"omega ({n}) and zeta ({zeta.size}) differ in length")
    if np.any(omega <= 0):
        raise SynthesisError("modal_ss: rigid-body (zero-frequency) modes are not supported "
                             "in forms 1/2; use form=3 or separate them (Gawronski 4.3)")
    Bm = np.asarray(Bm, float).reshape(n, -1)
    if Cmq is None and Cmv is None:
        raise SynthesisError("modal_ss needs Cmq or Cmv")
    ref = Cmq if Cmq is not None else Cmv
    r = np.atleast_2d(np.asarray(ref, float)).shape[0]
    Cmq = np.zeros((r, n)) if Cmq is None else np.asarray(Cmq, float).reshape(r, n)
    Cmv = np.zeros((r, n)) if Cmv is None else np.asarray(Cmv, float).reshape(r, n)
    A = np.zeros((2 * n, 2 * n))
    B = np.zeros((2 * n, Bm.shape[1]))
    C = np.zeros((r, 2 * n))
    for i, (w, z) in enumerate(zip(omega, zeta)):
        s = slice(2 * i, 2 * i + 2)
        if form == 1:
            A[s, s] = [[0.0, w], [-w, -2 * z * w]]
            C[:, 2 * i] = Cmq[:, i] / w
        elif form == 2:
            A[s, s] = [[-z * w, w], [-w + (z * z * w if exact else 0.0), -z * w]]
            C[:, 2 * i] = Cmq[:, i] / w - z * Cmv[:, i]
        elif form == 3:
            A[s, s] = [[0.0, 1.0], [-w * w, -2 * z * w]]
            C[:, 2 * i] = Cmq[:, i]
        else:
            raise SynthesisError(f"modal form must be 1, 2 or 3, got {form!r}")
        C[:, 2 * i + 1] = Cmv[:, i]
        B[2 * i + 1] = Bm[i]
    return control.ss(A, B, C, np.zeros((r, B.shape[1])))


def modal_from_nodal(M, D, K, Bo, Coq=None, Cov=None, form: int = 2, exact: bool = True,
                     order: str = "ascending"):
    """Modal model from nodal data (Appendix A.5/A.6, ``modal1n``/``modal2n``).

    Returns
    -------
    sys : control.StateSpace in modal form ``form``;
    omega, zeta, Phi : modal parameters (see :func:`modal_parameters`).
    """
    omega, zeta, Phi = modal_parameters(M, K, D, order=order)
    nd = Phi.shape[0]
    Bo = np.asarray(Bo, float).reshape(nd, -1)
    Bm = Phi.T @ Bo  # (2.23) with Mm = I
    Cmq = None if Coq is None else np.atleast_2d(np.asarray(Coq, float)) @ Phi
    Cmv = None if Cov is None else np.atleast_2d(np.asarray(Cov, float)) @ Phi
    return modal_ss(omega, zeta, Bm, Cmq, Cmv, form=form, exact=exact), omega, zeta, Phi


def mode_blocks(A, tol: float = 1e-9):
    """Split a block-diagonal modal A into its 1×1 / 2×2 blocks: list of index arrays."""
    A = np.asarray(A, float)
    n = A.shape[0]
    thr = tol * (1 + (np.abs(A).max() if n else 0.0))
    coupled = (np.abs(np.diag(A, -1)) > thr) | (np.abs(np.diag(A, 1)) > thr)
    out, i = [], 0
    while i < n:
        if i + 1 < n and coupled[i]:
            out.append(np.array([i, i + 1]))
            i += 2
        else:
            out.append(np.array([i]))
            i += 1
    return out


def _sorted_eig(A):
    lam, V = np.linalg.eig(A)
    # one representative (Im > 0) per complex pair, real poles separately; sort by |λ|
    tol = 1e-10 * (1 + np.abs(lam).max())
    groups = []
    used = np.zeros(lam.size, bool)
    for i in np.argsort(np.abs(lam), kind="stable"):
        if used[i]:
            continue
        if abs(lam[i].imag) <= tol:
            groups.append(("r", i, None))
            used[i] = True
        else:
            cand = [j for j in range(lam.size) if not used[j] and j != i
                    and abs(lam[j] - np.conj(lam[i])) <= 1e-6 * (1 + abs(lam[i]))]
            if not cand:
                raise SynthesisError("modal form: complex eigenvalue without its conjugate")
            j = cand[0]
            p, q = (i, j) if lam[i].imag > 0 else (j, i)
            groups.append(("c", p, q))
            used[i] = used[j] = True
    return lam, V, groups


def _modal(a, b, c, form):
    A = np.asarray(a, float)
    B = np.atleast_2d(np.asarray(b, float))
    if B.shape[0] != A.shape[0]:
        B = B.T
    C = np.atleast_2d(np.asarray(c, float))
    n = A.shape[0]
    lam, V, groups = _sorted_eig(A)
    if np.linalg.cond(V) > 1e12:
        raise SynthesisError("modal form: A is defective (repeated poles without a full "
                             "set of eigenvectors)")
    cols = []
    for kind, p, q in groups:
        if kind == "r":
            v = V[:, p].real
            cols.append(v[:, None] / np.linalg.norm(v))
        else:
            lp = lam[p]
            w = abs(lp)
            z = -lp.real / w
            vp, vq = V[:, p], np.conj(V[:, p])  # exact conjugate pair
            if form == 1:
                # (A.2) for the eigenvalue order (λ, λ̄) with Im λ > 0 (rows of the printed
                # t_i swapped: the printed one assumes MATLAB's order of the pair)
                t = np.array([[z + 1j * np.sqrt(1 - z * z), 1.0], [z - 1j * np.sqrt(1 - z * z), 1.0]])
            else:
                t = np.array([[1j, 1.0], [-1j, 1.0]])
            blk = np.column_stack([vp, vq]) @ t
            cols.append(blk.real)
    R = np.hstack(cols)
    if R.shape != (n, n):
        raise SynthesisError("modal form: could not build a real modal basis")
    Ri = np.linalg.inv(R)
    Am, Bm = Ri @ A @ R, Ri @ B
    # correction step (A.3)-(A.4): zero the first entry of each 2x2 block of B (first input)
    S = np.eye(n)
    pos = 0
    for kind, p, q in groups:
        if kind == "c":
            s = slice(pos, pos + 2)
            b1, b2 = Bm[pos, 0], Bm[pos + 1, 0]
            if np.hypot(b1, b2) > 0:
                if form == 1:
                    z = -lam[p].real / abs(lam[p])
                    # commutant of [[0, w], [-w, -2 z w]]: [[al + 2 z be, be], [-be, al]]
                    # S^-1 b has zero first entry iff S e2 ∝ b: (be, al) ∝ (b1, b2)
                    be, al = b1, b2
                    blk = np.array([[al + 2 * z * be, be], [-be, al]])
                    blk /= np.sqrt(abs(np.linalg.det(blk)))
                else:
                    # commutant of -zw I + w J: rotation-scalings; use the pure rotation
                    h = np.hypot(b1, b2)
                    blk = np.array([[b2, b1], [-b1, b2]]) / h
                S[s, s] = blk
            pos += 2
        else:
            pos += 1
    R = R @ S
    Ri = np.linalg.inv(R)
    Am, Bm, Cm = Ri @ A @ R, Ri @ B, C @ R
    # make the second entry of each B block positive (sign of the mode is free)
    pos = 0
    for kind, p, q in groups:
        k = 2 if kind == "c" else 1
        idx = pos + k - 1
        if Bm[idx, 0] < 0:
            F = np.eye(n)
            F[pos:pos + k, pos:pos + k] *= -1
            R = R @ F
            Am, Bm, Cm = F @ Am @ F, F @ Bm, Cm @ F
        pos += k
    # clean the numerically zero off-block entries
    mask = np.zeros((n, n), bool)
    pos = 0
    for kind, *_ in groups:
        k = 2 if kind == "c" else 1
        mask[pos:pos + k, pos:pos + k] = True
        pos += k
    Am = np.where(mask, Am, 0.0)
    return R, Am, Bm, Cm


def modal1(a, b, c):
    """Modal form 1 of an arbitrary realization (Appendix A.1, ``modal1``).

    Returns ``(R, Am, Bm, Cm)`` with Am = R⁻¹AR, Bm = R⁻¹B, Cm = CR; 2×2 blocks
    [[0, ω], [−ω, −2ζω]] ordered by increasing |λ|, real poles as 1×1 blocks (the printed
    code fails for them), and the correction step (A.3)–(A.4) applied so that the first
    entry of every B block is zero (first input column).
    """
    return _modal(a, b, c, 1)


def modal2(a, b, c):
    """Modal form 2 of an arbitrary realization (Appendix A.2, ``modal2``).

    Blocks [[Re λ, Im λ], [−Im λ, Re λ]] = [[−ζω, ω√(1−ζ²)], [−ω√(1−ζ²), −ζω]] (the
    complex-diagonal route (A.5); (2.53) to first order in ζ), ordered by increasing |λ|,
    real poles as 1×1 blocks.  The correction step the text describes (omitted in the
    printed code) is applied as a pure rotation within each block, so weights of the form
    qI per block (Q, V of ch. 11) are unaffected by it.  Returns ``(R, Am, Bm, Cm)``.
    """
    return _modal(a, b, c, 2)
