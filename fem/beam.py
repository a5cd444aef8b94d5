"""3-D Euler-Bernoulli or shear-flexible (Timoshenko) beam (frame) element, vectorized.

Local frame: x' along the element from node a to node b; y' = the component of the
section's ``orientation`` vector normal to x' (normalized); z' = x' x y'. ``Iz`` bends in
the x'-y' plane (displacement v', rotation theta_z'), ``Iy`` in the x'-z' plane (w',
theta_y'); ``J`` is the torsion constant (G J / L torsional stiffness).

Stiffness: the standard 12x12 frame stiffness (Przemieniecki, *Theory of Matrix Structural
Analysis*, 1968, ch. 5); consistent mass: rho A L / 420
cubic-Hermite bending terms, rho A L / 6 (2, 1) axial and rho Ip L / 6 (2, 1) torsion with the
polar moment Ip = Iy + Iz (Przemieniecki ch. 11). Rotary inertia of the cross-section in
bending is neglected (Euler-Bernoulli).

Transverse shear (optional, per element and plane): with the shear area ``As`` (``k A``) the
bending stiffness of a plane becomes the shear-flexible one of Przemieniecki eq. (5.115),
``EI / ((1 + Phi) L^3) [[12, 6L, -12, 6L], [6L, (4 + Phi) L^2, -6L, (2 - Phi) L^2], ...]``
with ``Phi = 12 E I / (G As L^2)`` (exact for a uniform Timoshenko beam in statics), and the
consistent translational mass the matching shear-deformable one (Przemieniecki eq. (11.41),
rotary inertia neglected): ``rho A L / (1 + Phi)^2`` times ``13/35 + 7 Phi/10 + Phi^2/3``,
``(11/210 + 11 Phi/120 + Phi^2/24) L``, ``9/70 + 3 Phi/10 + Phi^2/6``, ``-(13/420 + 3 Phi/40 +
Phi^2/24) L``, ``(1/105 + Phi/60 + Phi^2/120) L^2``, ``-(1/140 + Phi/60 + Phi^2/120) L^2``
(``Phi = 0``: the Hermite matrix above). ``As = 0`` (or inf) keeps the plane Euler-Bernoulli.

Options (all per element): ``nsm`` non-structural mass per length (kg/m, translational
only); ``lumped``: half the translational mass of the element at each end, no rotary inertia
(the consistent mass otherwise) - with ``lumped_polar`` also half the polar inertia
``rho (Iy + Iz) L`` about the axis at each end (Nastran's CBEAM; its CBAR has none); ``offset_a``/``offset_b``: the beam's ends lie at
``X + offset`` and are tied to their nodes by rigid arms, ``u_end = u_node + theta x offset``
(K and M become ``T^T K T`` with ``T = [[I, -[w x]], [0, I]]`` per end, Przemieniecki ch. 5.7).
An element with ``Iy = Iz = 0`` is a rod (axial and torsion only); its transverse consistent
mass uses linear shape functions, ``rho A L / 6 [[2, 1], [1, 2]]``.

DOF order per element: node a (ux uy uz rx ry rz), node b (same), in the model frame.
"""

from __future__ import annotations

import numpy as np

__all__ = ["beam_frames", "beam_matrices", "principal_orientation", "offset_transform"]


def beam_frames(Xa: np.ndarray, Xb: np.ndarray, orient: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation matrices (E, 3, 3) with rows x', y', z' and lengths (E,).

    Raises ValueError for elements whose orientation vector is parallel to the axis (the
    caller turns this into a FemError naming the element).
    """
    d = Xb - Xa
    L = np.linalg.norm(d, axis=1)
    ex = d / L[:, None]
    v = np.broadcast_to(np.asarray(orient, float), ex.shape)
    ey = v - np.sum(v * ex, axis=1)[:, None] * ex
    ny = np.linalg.norm(ey, axis=1)
    vn = np.linalg.norm(v, axis=1)
    bad = ny <= 1e-8 * np.maximum(vn, 1e-300)
    if np.any(bad):
        raise ValueError(np.flatnonzero(bad))
    ey = ey / ny[:, None]
    ez = np.cross(ex, ey)
    return np.stack([ex, ey, ez], axis=1), L


def principal_orientation(Xa: np.ndarray, Xb: np.ndarray, orient: np.ndarray, Iy: np.ndarray,
                          Iz: np.ndarray, Iyz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orientation vectors along the principal axes of sections with a product of inertia.

    ``Iz = int y'^2 dA``, ``Iy = int z'^2 dA``, ``Iyz = int y' z' dA`` in the frame of
    ``orient``; returns (E, 3) vectors y* and the principal (Iy*, Iz*), so that the element
    bends uncoupled in its principal planes (E,) arrays.
    """
    from meshes.sections import principal_axes

    R, _ = beam_frames(Xa, Xb, orient)
    out = np.array(R[:, 1])
    Iy2, Iz2 = np.array(Iy, float), np.array(Iz, float)
    for e in np.flatnonzero(np.asarray(Iyz) != 0):
        Ia, Ib, phi = principal_axes(float(Iz[e]), float(Iy[e]), float(Iyz[e]))
        out[e] = np.cos(phi) * R[e, 1] + np.sin(phi) * R[e, 2]
        Iz2[e], Iy2[e] = Ia, Ib
    return out, Iy2, Iz2


def offset_transform(offsets: np.ndarray) -> np.ndarray:
    """Rigid-arm transformations (E, 6 nn, 6 nn) from node DOFs to the DOFs of points at
    ``node + offset``; ``offsets`` (E, nn, 3), m: ``u_p = u + theta x w``, ``theta_p = theta``."""
    w = np.asarray(offsets, float)
    ne, nn = w.shape[:2]
    T = np.zeros((ne, nn, 6, nn, 6))
    for a in range(nn):
        T[:, a, np.arange(6), a, np.arange(6)] = 1.0
        wx, wy, wz = w[:, a, 0], w[:, a, 1], w[:, a, 2]
        # theta x w = -[w x] theta:  [[0, wz, -wy], [-wz, 0, wx], [wy, -wx, 0]]
        T[:, a, 0, a, 4], T[:, a, 0, a, 5] = wz, -wy
        T[:, a, 1, a, 3], T[:, a, 1, a, 5] = -wz, wx
        T[:, a, 2, a, 3], T[:, a, 2, a, 4] = wy, -wx
    return T.reshape(ne, 6 * nn, 6 * nn)


def beam_matrices(
    Xa: np.ndarray,
    Xb: np.ndarray,
    orient: np.ndarray,
    E: np.ndarray,
    G: np.ndarray,
    rho: np.ndarray,
    A: np.ndarray,
    Iy: np.ndarray,
    Iz: np.ndarray,
    J: np.ndarray,
    *,
    nsm: np.ndarray | None = None,
    lumped: bool = False,
    offset_a: np.ndarray | None = None,
    offset_b: np.ndarray | None = None,
    shear_y: np.ndarray | None = None,
    shear_z: np.ndarray | None = None,
    lumped_polar: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and mass (E, 12, 12) of 3-D beam elements in the model frame.

    All section/material arguments are (E,) arrays in SI units; ``orient`` (3,) or (E, 3);
    ``offset_a``/``offset_b`` (E, 3) m; ``shear_y``/``shear_z`` (E,) m^2 shear areas ``k A``
    for shear along local y (bending with ``Iz``) and z (with ``Iy``), 0 or inf = rigid in
    shear; ``lumped_polar`` (E,) bool (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> one = np.ones(1)
    >>> K, M = beam_matrices(np.zeros((1, 3)), np.array([[2.0, 0, 0]]), (0, 0, 1.0),
    ...                      one, one, one, one, one, one, one)
    >>> float(K[0, 0, 0]), float(K[0, 1, 1]), round(float(M[0, 0, 0]), 6)
    (0.5, 1.5, 0.666667)
    """
    off = offset_a is not None or offset_b is not None
    if off:
        wa = np.zeros_like(Xa) if offset_a is None else np.broadcast_to(offset_a, Xa.shape)
        wb = np.zeros_like(Xb) if offset_b is None else np.broadcast_to(offset_b, Xb.shape)
        Xa, Xb = Xa + wa, Xb + wb
    R, L = beam_frames(Xa, Xb, orient)
    ne = len(L)
    k = np.zeros((ne, 12, 12))
    m = np.zeros((ne, 12, 12))
    mass_l = rho * A + (0.0 if nsm is None else nsm)  # translational mass per length
    rod = (np.asarray(Iy) == 0) & (np.asarray(Iz) == 0)

    def put(arr, idx, block):
        idx = np.asarray(idx)
        arr[:, idx[:, None], idx[None, :]] += block

    # axial and torsion
    ea, gj = E * A / L, G * J / L
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    put(k, [0, 6], ea[:, None, None] * bar)
    put(k, [3, 9], gj[:, None, None] * bar)
    cons = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    if lumped:
        half = 0.5 * mass_l * L
        for d in (0, 1, 2, 6, 7, 8):
            m[:, d, d] = half
        if lumped_polar is not None:
            polar = np.where(np.asarray(lumped_polar, bool), 0.5 * rho * (Iy + Iz) * L, 0.0)
            m[:, 3, 3] = m[:, 9, 9] = polar
    else:
        put(m, [0, 6], (mass_l * L)[:, None, None] * cons)
        put(m, [3, 9], (rho * (Iy + Iz) * L)[:, None, None] * cons)

    # bending: Hermite matrices for (w1, th1, w2, th2) with th = dw/dx
    sc = np.array([1, 0, 1, 0])  # length powers: th entries carry L
    pw = (1 - sc)[:, None] + (1 - sc)[None, :]

    def phi(EI, As):
        if As is None:
            return np.zeros(ne)
        As = np.broadcast_to(np.asarray(As, float), (ne,))
        ok = np.isfinite(As) & (As > 0)
        return np.where(ok, 12.0 * EI / (G * np.where(ok, As, 1.0) * L**2), 0.0)

    def herm_k(EI, ph):
        out = np.empty((ne, 4, 4))
        out[:] = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], float)
        out[:, 1, 1] = out[:, 3, 3] = 4 + ph
        out[:, 1, 3] = out[:, 3, 1] = 2 - ph
        return (EI / ((1 + ph) * L**3))[:, None, None] * out * L[:, None, None] ** pw

    def herm_m(mass, ph):  # Przemieniecki eq. (11.41), translational inertia
        a = 13 / 35 + 7 * ph / 10 + ph**2 / 3
        b = 11 / 210 + 11 * ph / 120 + ph**2 / 24
        c = 9 / 70 + 3 * ph / 10 + ph**2 / 6
        d = 13 / 420 + 3 * ph / 40 + ph**2 / 24
        e = 1 / 105 + ph / 60 + ph**2 / 120
        f = 1 / 140 + ph / 60 + ph**2 / 120
        out = np.stack([np.stack(r, axis=-1) for r in (
            (a, b, c, -d), (b, e, d, -f), (c, d, a, -b), (-d, -f, -b, e))], axis=-2)
        return (mass / (1 + ph) ** 2)[:, None, None] * out * L[:, None, None] ** pw

    # x'-y' plane: v' with theta_z' = +dv/dx; x'-z' plane: w' with theta_y' = -dw/dx
    S = np.diag([1.0, -1.0, 1.0, -1.0])
    ph_y, ph_z = phi(E * Iz, shear_y), phi(E * Iy, shear_z)
    put(k, [1, 5, 7, 11], herm_k(E * Iz, ph_y))
    put(k, [2, 4, 8, 10], S @ herm_k(E * Iy, ph_z) @ S)
    if not lumped:
        for ph, idx, flip in ((ph_y, [1, 5, 7, 11], False), (ph_z, [2, 4, 8, 10], True)):
            mh = herm_m(mass_l * L, ph)
            if rod.any():  # rods: linear transverse interpolation, no rotations
                mh[rod] = 0.0
                lin = (mass_l * L)[rod][:, None, None] * cons
                mh[np.ix_(np.flatnonzero(rod), [0, 2], [0, 2])] = lin
            put(m, idx, S @ mh @ S if flip else mh)

    # rotate: T = blockdiag(R, R, R, R)
    k5 = k.reshape(ne, 4, 3, 4, 3)
    m5 = m.reshape(ne, 4, 3, 4, 3)
    K = np.einsum("eki,eakbl,elj->eaibj", R, k5, R, optimize=True).reshape(ne, 12, 12)
    M = np.einsum("eki,eakbl,elj->eaibj", R, m5, R, optimize=True).reshape(ne, 12, 12)
    if off:
        T = offset_transform(np.stack([wa, wb], axis=1))
        K = np.einsum("eji,ejk,ekl->eil", T, K, T, optimize=True)
        M = np.einsum("eji,ejk,ekl->eil", T, M, T, optimize=True)
    return K, M
