"""Flat-facet shell elements (tri3, quad4) in 3-D: membrane with drilling + DKT/DKQ bending.

Each element is treated as flat in its own *sheet frame* (docs/architecture.md "Units, frames and
conventions"):

- e3 = unit normal by the right-hand rule of the node order (tri: (x2-x1) x (x3-x1); quad:
  the cross product of the diagonals, (x3-x1) x (x4-x2), i.e. the mean plane of a warped
  quad); the *top* surface is the +e3 side;
- e1 = projection of the model x axis onto the facet plane, normalized; if x is (within
  ``NORMAL_TOL``) normal to the facet, the projection of the model y axis is used instead;
- e2 = e3 x e1.

Corner coordinates are projected onto the plane through the corner average normal to e3
(flat-facet approximation; the warping of non-planar quads is not corrected). The stiffness
is that of :func:`fem.membrane.membrane_stiffness` on (u', v', theta_z') plus
:func:`fem.plate.bending_stiffness` on (w', theta_x', theta_y'), rotated to the model frame
with the 3x3 block rotation R = [e1; e2; e3] per node and per DOF triple,
K_global = T^T K_local T. It is evaluated directly on the model-frame DOFs: the local strain
and curvature operators are first mapped to global columns (:func:`_mem_to_global`,
:func:`_bend_to_global`), then K = sum_g B^T D B detJ w (same result, fewer operations).

Mass (consistent): (rho t + nsm) integral N^T N dA for (u', v') with the membrane (Allman)
interpolation, for w' with the corner (bi)linear functions, plus rotary inertia rho t^3/12
integral N^T N dA on all three rotations with the (bi)linear functions (the theta_z' term is a
small, physically sized regularization that keeps M positive definite). Lumped (Nastran's
default COUPMASS): the translational mass (rho t + nsm) integral N_a dA at each corner, no
rotary inertia.

Element DOFs in the model frame per node: ux uy uz rx ry rz (6 per node, 6 nn per element).
"""

from __future__ import annotations

import numpy as np

from . import membrane as _membrane
from .membrane import membrane_field, plane_stress
from .plate import bending_rigidity, curvature_operator
from .shape import linear_shape, rule

__all__ = ["NORMAL_TOL", "sheet_frames", "local_coordinates", "shell_matrices", "MEM", "BEND"]

#: |e3 . x| above which the model x axis is considered normal to the facet (about 0.8 deg).
NORMAL_TOL = 0.9999

#: positions of the membrane (u', v', theta_z') and bending (w', theta_x', theta_y') DOFs
#: inside a node's 6 local DOFs
MEM = (0, 1, 5)
BEND = (2, 3, 4)


def sheet_frames(X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sheet frames of flat facets.

    Parameters
    ----------
    X : (E, nn, 3) corner coordinates, m (nn = 3 or 4).

    Returns
    -------
    R : (E, 3, 3) rotation with rows e1, e2, e3 (local = R @ global).
    area : (E,) facet area, m^2 (of the projected flat facet).
    centroid : (E, 3) corner average, m.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[[0, 0, 0], [1, 0, 0], [0, 0, 1.0]]])  # facet in the x-z plane
    >>> R, a, c = sheet_frames(X)
    >>> (R[0].round(6) + 0.0).tolist(), float(a[0])
    ([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]], 0.5)
    """
    X = np.asarray(X, float)
    nn = X.shape[1]
    if nn == 3:
        n = np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0])
    else:
        n = np.cross(X[:, 2] - X[:, 0], X[:, 3] - X[:, 1])
    nrm = np.linalg.norm(n, axis=1)
    area = 0.5 * nrm
    with np.errstate(invalid="ignore", divide="ignore"):
        e3 = n / nrm[:, None]
    ref = np.zeros_like(e3)
    use_y = np.abs(e3[:, 0]) > NORMAL_TOL
    ref[~use_y, 0] = 1.0
    ref[use_y, 1] = 1.0
    e1 = ref - np.sum(ref * e3, axis=1)[:, None] * e3
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(e3, e1)
    R = np.stack([e1, e2, e3], axis=1)
    return R, area, X.mean(axis=1)


def local_coordinates(X: np.ndarray, R: np.ndarray, centroid: np.ndarray) -> np.ndarray:
    """In-plane local corner coordinates (E, nn, 2), m, relative to the centroid."""
    return np.einsum("eab,enb->ena", R[:, :2, :], X - centroid[:, None, :])


def _mem_to_global(Xl: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Columns from local membrane DOFs (u', v', theta_z') per node to the 6 global DOFs.

    Xl : (E, P, r, 3 nn) operator on local DOFs; R : (E, 3, 3). Returns (E, P, r, 6 nn):
    u' = e1 . u, v' = e2 . u, theta_z' = e3 . theta.
    """
    E, P, r, nd = Xl.shape
    nn = nd // 3
    X5 = Xl.reshape(E, P, r, nn, 3)
    e1, e2, e3 = (R[:, k][:, None, None, None, :] for k in range(3))
    out = np.empty((E, P, r, nn, 6))
    out[..., :3] = X5[..., 0, None] * e1 + X5[..., 1, None] * e2
    out[..., 3:] = X5[..., 2, None] * e3
    return out.reshape(E, P, r, 6 * nn)


def _bend_to_global(Xl: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Columns from local bending DOFs (w', theta_x', theta_y') to the 6 global DOFs:
    w' = e3 . u, theta_x' = e1 . theta, theta_y' = e2 . theta."""
    E, P, r, nd = Xl.shape
    nn = nd // 3
    X5 = Xl.reshape(E, P, r, nn, 3)
    e1, e2, e3 = (R[:, k][:, None, None, None, :] for k in range(3))
    out = np.empty((E, P, r, nn, 6))
    out[..., :3] = X5[..., 0, None] * e3
    out[..., 3:] = X5[..., 1, None] * e1 + X5[..., 2, None] * e2
    return out.reshape(E, P, r, 6 * nn)


def _btdb(B: np.ndarray, D: np.ndarray, wdet: np.ndarray) -> np.ndarray:
    """sum_p B_p^T D B_p wdet_p: B (E, P, s, n), D (E, s, s), wdet (E, P) -> (E, n, n)."""
    E, P, s_, n = B.shape
    DB = np.matmul(D[:, None], B) * wdet[:, :, None, None]
    return np.matmul(B.reshape(E, P * s_, n).transpose(0, 2, 1), DB.reshape(E, P * s_, n))


def shell_matrices(
    X: np.ndarray,
    t: np.ndarray,
    E: np.ndarray,
    nu: np.ndarray,
    rho: np.ndarray,
    want_mass: bool = True,
    *,
    nsm: np.ndarray | None = None,
    bending_ratio: np.ndarray | None = None,
    lumped: bool = False,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """Stiffness and mass of flat shell facets in the model frame.

    The local operators (membrane strain and drilling penalty, DKT/DKQ curvature, in-plane
    and transverse interpolation) are first expressed on the global DOFs (equivalent to
    K = T^T K_local T), then integrated: K = sum_g B^T D B detJ w.

    Parameters
    ----------
    X : (E, nn, 3) corner coordinates, m.
    t, E, nu, rho : (E,) thickness (m), Young's modulus (Pa), Poisson ratio, density (kg/m^3).
    nsm : (E,) non-structural mass per area (kg/m^2), translational only; default 0.
    bending_ratio : (E,) factor on the bending rigidity (Nastran 12I/T^3); default 1.
    lumped : translational mass ``rho t int N_a dA`` (+ nsm) on each corner's three
        translations, no rotary inertia (instead of the consistent mass).

    Returns
    -------
    K : (E, 6 nn, 6 nn) N/m (rows/columns per node: ux uy uz rx ry rz).
    M : (E, 6 nn, 6 nn) kg, or None if ``want_mass`` is False.
    R : (E, 3, 3) the sheet frames.
    """
    X = np.asarray(X, float)
    ne, nn = X.shape[:2]
    R, _, c = sheet_frames(X)
    xy = local_coordinates(X, R, c)
    G = E / (2 * (1 + nu))
    # membrane (Allman) + Hughes-Brezzi drilling penalty
    pts, w = rule(nn, "stiffness")
    _, Bm, _, detJ = membrane_field(xy, pts)
    K = _btdb(_mem_to_global(Bm, R), t[:, None, None] * plane_stress(E, nu), detJ * w[None, :])
    pc, wc = rule(nn, "center")
    _, _, Wc, detc = membrane_field(xy, pc)
    Wg = _mem_to_global(Wc[:, :, None, :], R)[:, 0, 0]  # (E, 6nn)
    coef = _membrane.DRILL_PENALTY * G * t * detc[:, 0] * wc[0]
    K += coef[:, None, None] * Wg[:, :, None] * Wg[:, None, :]
    # DKT / DKQ bending
    Bk, _, detJ = curvature_operator(xy, pts)
    Db = bending_rigidity(E, nu, t)
    if bending_ratio is not None:
        Db = Db * np.asarray(bending_ratio, float)[:, None, None]
    K += _btdb(_bend_to_global(Bk, R), Db, detJ * w[None, :])
    if not want_mass:
        return K, None, R
    mass_a = rho * t + (0.0 if nsm is None else np.asarray(nsm, float))  # kg/m^2, translations
    if lumped:
        pts, w = rule(nn, "mass")
        _, _, _, detJ = membrane_field(xy, pts, need_strain=False)
        N, _ = linear_shape(nn, pts)
        share = np.einsum("pa,ep->ea", N, detJ * w[None, :]) * mass_a[:, None]  # (E, nn) kg
        M = np.zeros((ne, nn, 6, nn, 6))
        for d in range(3):
            M[:, np.arange(nn), d, np.arange(nn), d] = share
        return K, M.reshape(ne, 6 * nn, 6 * nn), R
    pts, w = rule(nn, "mass")
    Nu, _, _, detJ = membrane_field(xy, pts, need_strain=False)
    N, _ = linear_shape(nn, pts)
    wdet = detJ * w[None, :] * mass_a[:, None]
    Nug = _mem_to_global(Nu, R)  # (E, P, 2, 6nn): u', v' on global DOFs
    Nw = np.zeros((ne, len(pts), 1, 3 * nn))
    Nw[:, :, 0, 0::3] = N[None]
    Nwg = _bend_to_global(Nw, R)  # w' on global DOFs
    Ng = np.concatenate([Nug, Nwg], axis=2)
    eye = np.broadcast_to(np.eye(3), (ne, 3, 3))
    M = _btdb(Ng, eye, wdet)
    NN = np.einsum("pa,pb,ep->eab", N, N, detJ * w[None, :])  # (E, nn, nn)
    ri = rho * t**3 / 12.0
    M5 = M.reshape(ne, nn, 6, nn, 6)
    for d in (3, 4, 5):
        M5[:, :, d, :, d] += ri[:, None, None] * NN
    return K, M, R
