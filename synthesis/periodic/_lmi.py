"""Small cvxpy helpers for the periodic LMIs (symmetric block matrices, sizes, solving) and the
structural-zero algebra that keeps the products of the change of variables (11) affine."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING
import warnings

import numpy as np

from ..errors import SynthesisError

if TYPE_CHECKING:  # cvxpy is imported lazily (import synthesis stays cheap)
    import cvxpy as cp


def symblock(upper: list[list], sizes: list[int]) -> cp.Expression:
    """Symmetric block matrix from its upper triangle (``None`` = zero block).

    ``upper[i][j]`` for j >= i is the (i, j) block; the lower triangle is its transpose.
    The result is symmetrized explicitly so that cvxpy accepts it in ``>>``.
    """
    import cvxpy as cp

    nb = len(sizes)
    rows = []
    for i in range(nb):
        row = []
        for j in range(nb):
            if j >= i:
                blk = upper[i][j - i] if (j - i) < len(upper[i]) else None
            else:
                blk = upper[j][i - j] if (i - j) < len(upper[j]) else None
                blk = None if blk is None else (blk.T if not np.isscalar(blk) else blk)
            if blk is None:
                blk = np.zeros((sizes[i], sizes[j]))
            row.append(blk)
        rows.append(row)
    M = cp.bmat(rows)
    return 0.5 * (M + M.T)


def posdef(M: cp.Expression, eps: float) -> cp.Constraint:
    n = M.shape[0]
    return M >> eps * np.eye(n)


def blockdiag_var(blocks: list[int], name: str) -> tuple[cp.Expression, list[cp.Variable]]:
    """Block-diagonal symmetric scaling F ∈ S (full symmetric blocks of sizes ``blocks``)."""
    import cvxpy as cp

    vs = [cp.Variable((b, b), symmetric=True, name=f"{name}{i}") for i, b in enumerate(blocks)]
    if not vs:
        return np.zeros((0, 0)), []
    if len(vs) == 1:
        return vs[0], vs
    rows = []
    for i, bi in enumerate(blocks):
        rows.append([vs[i] if i == j else np.zeros((bi, bj)) for j, bj in enumerate(blocks)])
    return cp.bmat(rows), vs


def solve(prob: cp.Problem, what: str, verbose: bool = False) -> float:
    """Solve with Clarabel; raise SynthesisError unless optimal. Returns wall time, s."""
    import cvxpy as cp

    from fem.resources import require_lmi_memory

    require_lmi_memory(prob, what)  # refuse with the estimate rather than a MemoryError
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=cp.CLARABEL, verbose=verbose, chordal_decomposition_enable=False,
                       max_iter=400, tol_gap_rel=1e-7, tol_gap_abs=1e-7, tol_feas=1e-7)
    except cp.error.SolverError as exc:
        raise SynthesisError(f"{what}: Clarabel failed ({exc})") from None
    dt = time.perf_counter() - t0
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise SynthesisError(f"{what}: LMI problem is {prob.status}")
    return dt


def sizes(prob: cp.Problem) -> dict:
    """LMI sizes of a problem: scalar variables and the dimension of every PSD constraint."""
    import cvxpy as cp

    psd = [c.args[0].shape[0] for c in prob.constraints if isinstance(c, cp.constraints.PSD)]
    return {"n_variables": int(sum(v.size for v in prob.variables())),
            "lmi_dims": psd, "n_lmis": len(psd)}


# tiny algebra where ``None`` is a structural zero (keeps cvxpy products affine)
def iszero(a) -> bool:
    return a is None or (isinstance(a, np.ndarray) and not np.any(a))


def mm(*fs):
    if any(iszero(f) for f in fs):
        return None
    out = fs[0]
    for f in fs[1:]:
        out = out @ f
    return out


def ad(shape, *terms):
    terms = [t for t in terms if not iszero(t)]
    if not terms:
        return np.zeros(shape)
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out

def stack2(top, bottom, n, cols):
    """[top; bottom] with structural zeros; None if both are zero."""
    import cvxpy as cp

    if iszero(top) and iszero(bottom):
        return None
    t = np.zeros((n, cols)) if iszero(top) else top
    b = np.zeros((n, cols)) if iszero(bottom) else bottom
    return cp.vstack([t, b]) if not (isinstance(t, np.ndarray) and isinstance(b, np.ndarray)) else np.vstack([t, b])
