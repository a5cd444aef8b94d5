"""Structural models of Gawronski's *Advanced Structural Dynamics and Active Control of
Structures* (seed ``002``): the simple 3-mass system of Fig. 1.1, the 2D truss of Fig. 1.2 /
Appendix C.1 (with the corrected stiffness matrix of the errata), a clamped beam of frame
elements (Appendix C.2, whose stiffness matrix is missing from the text) and the Deep Space
Network antenna azimuth model of Appendix C.3 (with the sign fix of the errata).

All functions return plain numpy arrays; SI or the book's own consistent units.

>>> M, D, K = three_mass(k=(3, 3, 3, 0), alpha_k=0.01)
>>> K.tolist()
[[6.0, -3.0, 0.0], [-3.0, 6.0, -3.0], [0.0, -3.0, 3.0]]
"""

from __future__ import annotations

import numpy as np

from ..errors import SynthesisError

__all__ = [
    "three_mass",
    "truss_2d",
    "truss_2d_printed",
    "truss_2d_dof",
    "clamped_beam",
    "dsn_antenna",
]


def three_mass(
    m=(1.0, 1.0, 1.0),
    k=(3.0, 3.0, 3.0, 0.0),
    alpha_k: float = 0.0,
    alpha_m: float = 0.0,
):
    """Mass, damping and stiffness of the 3-mass chain of Fig. 1.1 (Ex 2.1).

    Mass 1 is tied to ground by ``k1``, masses i and i+1 by ``k(i+1)``, mass 3 to ground by
    ``k4``.  Damping is proportional, ``D = alpha_k K + alpha_m M`` (2.17).

    Returns
    -------
    M, D, K : ndarray (3, 3)
    """
    m = np.asarray(m, float)
    k = np.asarray(k, float)
    if m.shape != (3,) or k.shape != (4,):
        raise SynthesisError(f"three_mass needs 3 masses and 4 springs, got {m.shape}, {k.shape}")
    if np.any(m <= 0) or np.any(k < 0):
        raise SynthesisError("three_mass: masses must be > 0 and springs >= 0")
    k1, k2, k3, k4 = k
    K = np.array([[k1 + k2, -k2, 0.0], [-k2, k2 + k3, -k3], [0.0, -k3, k3 + k4]])
    M = np.diag(m)
    D = alpha_k * K + alpha_m * M
    return M, D, K


def truss_2d_dof(node: int, direction: str) -> int:
    """0-based index in the 16-DOF vector of the 2D truss (order 2x 2y 3x 3y 4x 4y 5x 5y 7x
    7y 8x 8y 9x 9y 10x 10y; nodes 1 and 6 are clamped).

    >>> truss_2d_dof(4, "y"), truss_2d_dof(10, "x")
    (5, 14)
    """
    free = [2, 3, 4, 5, 7, 8, 9, 10]
    if node not in free or direction not in ("x", "y"):
        raise SynthesisError(f"truss_2d_dof: node {node} / direction {direction!r} is not free")
    return 2 * free.index(node) + (direction == "y")


def truss_2d(ea: float = 2.0e7, bay: float = 20.0, height: float = 15.0):
    """Mass and stiffness of the 2D truss (Fig. 1.2) by direct bar assembly.

    A 4-bay X-braced cantilever: nodes 1–5 at y = 0, 6–10 at y = ``height``, bays of
    ``bay`` (cm), nodes 1 and 6 clamped.  With the defaults this equals the Appendix C.1
    matrices after the errata corrections (REFERENCES.md): horizontal and vertical bars have
    EA/L = 1e6 and 1.333e6, diagonals 0.8e6 (cos 0.8, sin 0.6).  The mass is Appendix C.1's
    lumped mass (0.41277 at interior nodes, 0.23587 at the tip nodes 5 and 10).

    Returns
    -------
    M, K : ndarray (16, 16)
    """
    xy = {i + 1: (bay * i, 0.0) for i in range(5)}
    xy.update({i + 6: (bay * i, height) for i in range(5)})
    bars = []
    for i in range(1, 5):
        bars += [(i, i + 1), (i + 5, i + 6), (i, i + 6), (i + 1, i + 5)]
    for i in range(2, 6):
        bars.append((i, i + 5))
    full = np.zeros((20, 20))
    for a, b in bars:
        (xa, ya), (xb, yb) = xy[a], xy[b]
        L = np.hypot(xb - xa, yb - ya)
        c, s = (xb - xa) / L, (yb - ya) / L
        t = np.array([-c, -s, c, s])
        idx = [2 * (a - 1), 2 * (a - 1) + 1, 2 * (b - 1), 2 * (b - 1) + 1]
        full[np.ix_(idx, idx)] += ea / L * np.outer(t, t)
    keep = [2 * (n - 1) + d for n in (2, 3, 4, 5, 7, 8, 9, 10) for d in (0, 1)]
    K = full[np.ix_(keep, keep)]
    m1 = np.array([0.41277] * 6 + [0.23587] * 2)
    M = np.diag(np.concatenate([m1, m1]))
    return M, K


def truss_2d_printed(corrected: bool = True):
    """The Appendix C.1 matrices as printed, optionally with the errata corrections.

    As printed, K is not symmetric and is indefinite; the corrections are: first K1,
    (1,2) -> 0 and (1,3) -> -1; second K1, (7,8) = (8,7) -> +0.384.
    """
    K1 = np.array(
        [
            [3.024, -1, 0, 0, 0, 0, 0, 0],
            [0, 1.909, 0, 0, 0, 0, 0, 0],
            [-1, 0, 3.024, 0, -1, 0, 0, 0],
            [0, 0, 0, 1.909, 0, 0, 0, 0],
            [0, 0, -1, 0, 3.024, 0, -1, 0],
            [0, 0, 0, 0, 0, 1.909, 0, 0],
            [0, 0, 0, 0, -1, 0, 1.512, -0.384],
            [0, 0, 0, 0, 0, 0, -0.384, 1.621],
        ]
    )
    K2 = np.array(
        [
            [0, 0, -0.512, -0.384, 0, 0, 0, 0],
            [0, -1.333, -0.384, -0.288, 0, 0, 0, 0],
            [-0.512, 0.384, 0, 0, -0.512, -0.384, 0, 0],
            [0.384, -0.288, 0, -1.333, -0.384, -0.288, 0, 0],
            [0, 0, -0.512, 0.384, 0, 0, -0.512, -0.384],
            [0, 0, 0.384, -0.288, 0, -1.333, -0.384, -0.288],
            [0, 0, 0, 0, -0.512, 0.384, 0, 0],
            [0, 0, 0, 0, 0.384, -0.288, 0, -1.333],
        ]
    )
    K1a, K1b = K1.copy(), K1.copy()
    if corrected:
        K1a[0, 1], K1a[0, 2] = 0.0, -1.0
        K1b[0, 1], K1b[0, 2] = 0.0, -1.0
        K1b[6, 7] = K1b[7, 6] = 0.384
    K = 1e6 * np.block([[K1a, K2], [K2.T, K1b]])
    m1 = np.array([0.41277] * 6 + [0.23587] * 2)
    M = np.diag(np.concatenate([m1, m1]))
    return M, K


def clamped_beam(n_el: int = 15, length: float = 1.0, E: float = 2.1e11, rho: float = 7850.0,
                 area: float = 1e-4, inertia: float = 1e-9, lumped: bool = True):
    """Clamped–clamped plane frame beam (Fig. 1.4 / Appendix C.2) of ``n_el`` elements.

    Appendix C.2's stiffness matrix is missing from the text; this is the standard
    Euler–Bernoulli frame element (axial + bending, 3 DOF per node: u, v, θ) with a lumped
    mass including rotary inertia m·Le²/12 (as REFERENCES.md notes fits Ex 2.3's frequency
    ratios), or the consistent mass if ``lumped=False``.  Both end nodes are clamped.

    Returns
    -------
    M, K : ndarray (3 (n_el-1), 3 (n_el-1))
        DOF order per interior node: axial u, transverse v, rotation θ.
    """
    if n_el < 2:
        raise SynthesisError(f"clamped_beam needs n_el >= 2, got {n_el}")
    Le = length / n_el
    ea, ei = E * area, E * inertia
    k = np.zeros((6, 6))
    k[np.ix_([0, 3], [0, 3])] = ea / Le * np.array([[1, -1], [-1, 1]])
    kb = ei / Le**3 * np.array(
        [[12, 6 * Le, -12, 6 * Le], [6 * Le, 4 * Le**2, -6 * Le, 2 * Le**2],
         [-12, -6 * Le, 12, -6 * Le], [6 * Le, 2 * Le**2, -6 * Le, 4 * Le**2]]
    )
    k[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = kb
    me = rho * area * Le
    if lumped:
        m = np.diag([me / 2, me / 2, me * Le**2 / 24, me / 2, me / 2, me * Le**2 / 24])
    else:
        m = np.zeros((6, 6))
        m[np.ix_([0, 3], [0, 3])] = me / 6 * np.array([[2, 1], [1, 2]])
        m[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = me / 420 * np.array(
            [[156, 22 * Le, 54, -13 * Le], [22 * Le, 4 * Le**2, 13 * Le, -3 * Le**2],
             [54, 13 * Le, 156, -22 * Le], [-13 * Le, -3 * Le**2, -22 * Le, 4 * Le**2]]
        )
    nn = n_el + 1
    K = np.zeros((3 * nn, 3 * nn))
    M = np.zeros((3 * nn, 3 * nn))
    for e in range(n_el):
        idx = np.arange(3 * e, 3 * e + 6)
        K[np.ix_(idx, idx)] += k
        M[np.ix_(idx, idx)] += m
    keep = np.arange(3, 3 * nn - 3)
    return M[np.ix_(keep, keep)], K[np.ix_(keep, keep)]


def dsn_antenna(fixed: bool = True):
    """Deep Space Network antenna azimuth model, 18 states (Appendix C.3).

    As printed, blocks A2 and A6 have a positive (2,1) entry and the model is unstable; with
    ``fixed=True`` (default) A2(2,1) and A6(2,1) are negated (REFERENCES.md errata).

    Returns
    -------
    A (18, 18), B (18, 1), C (1, 18)
    """
    blocks = [
        ((0.0, 0.0), (0.0, -1.104067)),
        ((-0.348280, 10.099752), (10.099752, -0.348280)),
        ((-0.645922, 12.561336), (-12.561336, -0.645922)),
        ((-0.459336, 13.660350), (-13.660350, -0.459336)),
        ((-0.934874, 18.937362), (-18.937362, -0.934874)),
        ((-0.580288, 31.331331), (31.331331, -0.580288)),
        ((-0.842839, 36.140547), (-36.140547, -0.842839)),
        ((-0.073544, 45.862202), (-45.862202, -0.073544)),
        ((-3.569534, 48.508185), (-48.508185, -3.569534)),
    ]
    A = np.zeros((18, 18))
    for i, blk in enumerate(blocks):
        b = np.array(blk, float)
        if fixed and i in (1, 5):
            b[1, 0] = -b[1, 0]
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = b
    B = np.array([1.004771, -0.206772, -0.093144, 0.048098, 0.051888, 1.292428, -0.024689,
                  0.245969, -0.234201, 0.056769, 0.540327, -0.298787, -0.329058, -0.012976,
                  -0.038636, -0.031413, -0.115836, 0.421496])[:, None]
    C = np.array([1.004771, -0.204351, 0.029024, -0.042791, -0.322601, -0.545963,
                  -0.098547, -0.070542, 0.113774, 0.030378, 0.058073, 0.294883,
                  0.110847, -0.109961, -0.022496, -0.009963, 0.059871, -0.198378])[None, :]
    return A, B, C
