"""Surface strains of shell elements and their geometry (for maps, placement and ModalData).

Strains are returned in each element's *sheet frame* (:func:`fem.shell.sheet_frames`,
docs/architecture.md "Units, frames and conventions"): x' = projection of the model x axis onto the facet
(of y if x is normal to the facet), top = +normal side. At a point of the mid-surface

    eps_top    = eps_m + (t/2) kappa,
    eps_bottom = eps_m - (t/2) kappa,

with eps_m = (eps_x, eps_y, gamma_xy) the membrane strain (Allman field of
:mod:`fem.membrane`) and kappa the curvature of the DKT/DKQ field (:mod:`fem.plate`). With a
section offset the mid-surface lies at ``node + offset e3``: its DOFs are the node's carried
over the rigid arm (:func:`fem.beam.offset_transform`), as in the stiffness.

Bottom-surface frame: docs/architecture.md measures a gage angle counter-clockwise about the *outward*
normal of the chosen surface. For the bottom surface that normal is -e3, so its right-handed
in-plane frame is (x', -y'): by default (``bottom_frame="outward"``) the bottom shear strain
is reported in that frame, i.e. with the sign of gamma_xy flipped, so that
``fem.gage_strain(bottom, theta)`` is the strain of a gage at angle theta as seen from below.
``bottom_frame="top"`` gives all six components in the (x', y') frame of the top surface.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .assembly import shell_properties
from .beam import offset_transform
from .errors import FemError
from .membrane import membrane_field
from .model import Model
from .plate import curvature_operator
from .shape import centroid_point, linear_shape, rule
from .shell import _bend_to_global, _mem_to_global, local_coordinates, sheet_frames

#: modes per batch in :func:`surface_strain`
_CHUNK = 32

__all__ = ["ShellGeometry", "shell_geometry", "surface_strain", "strain_points"]


class ShellGeometry(NamedTuple):
    """Per-shell-element geometry in :meth:`Mesh.shell_cells` order."""

    centroids: np.ndarray  # (E, 3) corner average, m
    areas: np.ndarray  # (E,) m^2
    normals: np.ndarray  # (E, 3) unit top normal
    regions: np.ndarray  # (E,) str, region of the element's shell section
    ids: np.ndarray  # (E,) source element numbers


def _blocks(model: Model):
    tab = shell_properties(model)
    X = model.mesh.nodes
    for nn in (3, 4):
        sel = np.flatnonzero(tab.kind == nn)
        if sel.size:
            yield nn, sel, tab.conn[sel, :nn], X[tab.conn[sel, :nn]], tab
    return


def shell_geometry(model: Model) -> ShellGeometry:
    """Centroids, areas, top normals, regions and ids of the model's shell elements.

    Examples
    --------
    >>> import numpy as np
    >>> from meshes import Material, Mesh
    >>> from fem import Model, ShellSection
    >>> mesh = Mesh(np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0.]]), {"tri3": [[0, 1, 2]]},
    ...             regions={"web": {"tri3": np.array([0])}})
    >>> g = shell_geometry(Model(mesh, {"web": ShellSection(1e-3, Material("s", 2e11, .3, 8e3))}))
    >>> float(g.areas[0]), g.normals[0].tolist(), g.regions.tolist()
    (1.0, [0.0, 0.0, 1.0], ['web'])
    """
    tab = shell_properties(model)
    E = len(tab.conn)
    cen, area, nrm = np.zeros((E, 3)), np.zeros(E), np.zeros((E, 3))
    for nn, sel, conn, X, _ in _blocks(model):
        R, a, c = sheet_frames(X)
        cen[sel], area[sel], nrm[sel] = c, a, R[:, 2]
    return ShellGeometry(cen, area, nrm, tab.region, tab.ids)


def _points(nn: int, at: str) -> np.ndarray:
    if at == "centroid":
        return centroid_point(nn)
    if at == "gauss":
        return rule(nn, "stiffness")[0]
    raise FemError(f"surface_strain: at must be 'centroid' or 'gauss', got {at!r}")


def strain_points(model: Model, at: str = "centroid") -> np.ndarray:
    """Model-frame coordinates of the strain points: (E, 3) for ``"centroid"``, (E, G, 3)
    for ``"gauss"`` (G = 4; triangles use 3 points and their 4th row is NaN)."""
    tab = shell_properties(model)
    E = len(tab.conn)
    if at == "centroid":
        return shell_geometry(model).centroids
    out = np.full((E, 4, 3), np.nan)
    for nn, sel, conn, X, _ in _blocks(model):
        N, _ = linear_shape(nn, _points(nn, at))
        out[sel, : N.shape[0]] = np.einsum("pn,enc->epc", N, X)
    return out


def surface_strain(
    model: Model, U: np.ndarray, at: str = "centroid", bottom_frame: str = "outward"
) -> tuple[np.ndarray, np.ndarray]:
    """Top and bottom surface strains of every shell element.

    Parameters
    ----------
    model : Model
    U : (N, 6) or (N, 6, m) nodal displacements/rotations in the model frame (m, rad), e.g.
        ``System.expand(q)`` of m mode shapes.
    at : ``"centroid"`` (one point per element) or ``"gauss"`` (the stiffness points: 3 on
        triangles, 2x2 on quadrilaterals; with G = 4, triangles' 4th point is NaN).
    bottom_frame : ``"outward"`` (default; bottom gamma_xy in the (x', -y') frame of the
        outward bottom normal, see module docstring) or ``"top"``.

    Returns
    -------
    top, bottom : (m, E, 3) [(m, E, G, 3) for ``"gauss"``] arrays of (eps_x, eps_y,
        gamma_xy), dimensionless; (E, 3) [(E, G, 3)] when U is (N, 6).

    Examples
    --------
    A uniform stretch eps_x = 1e-3 of a triangle:

    >>> import numpy as np
    >>> from meshes import Material, Mesh
    >>> from fem import Model, ShellSection
    >>> nodes = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0.]])
    >>> mesh = Mesh(nodes, {"tri3": [[0, 1, 2]]}, regions={"web": {"tri3": np.array([0])}})
    >>> model = Model(mesh, {"web": ShellSection(1e-3, Material("s", 2e11, .3, 8e3))})
    >>> U = np.zeros((3, 6)); U[:, 0] = 1e-3 * nodes[:, 0]
    >>> top, bot = surface_strain(model, U)
    >>> np.round(top[0] * 1e3, 12).tolist(), bool(np.allclose(top, bot))
    ([1.0, 0.0, 0.0], True)
    """
    if bottom_frame not in ("outward", "top"):
        raise FemError(f"surface_strain: bottom_frame must be 'outward' or 'top', got {bottom_frame!r}")
    U = np.asarray(U, dtype=float)
    N = model.mesh.n_nodes
    single = U.ndim == 2
    if single:
        U = U[:, :, None]
    if U.ndim != 3 or U.shape[:2] != (N, 6):
        raise FemError(f"surface_strain: U must be ({N}, 6) or ({N}, 6, m), got {np.shape(U)}")
    m = U.shape[2]
    tab = shell_properties(model)
    E = len(tab.conn)
    G = 1 if at == "centroid" else 4
    _points(3, at)  # validates ``at``
    top = np.full((m, E, G, 3), np.nan)
    bot = np.full((m, E, G, 3), np.nan)
    for nn, sel, conn, X, _ in _blocks(model):
        R, _, c = sheet_frames(X)
        xy = local_coordinates(X, R, c)
        pts = _points(nn, at)
        _, Bm, _, _ = membrane_field(xy, pts)
        Bk, _, _ = curvature_operator(xy, pts)
        Bm = _mem_to_global(Bm, R)  # (e, P, 3, 6nn) on model-frame DOFs
        Bk = _bend_to_global(Bk, R)
        half = 0.5 * tab.t[sel][:, None, None, None]
        P = len(pts)
        ne = len(sel)
        Ct = (Bm + half * Bk).reshape(ne, P * 3, 6 * nn)
        Cb = (Bm - half * Bk).reshape(ne, P * 3, 6 * nn)
        zo = tab.offset[sel]
        if np.any(zo != 0):  # offset mid-surface: strains of the node-plane DOFs carried over
            T = offset_transform(np.broadcast_to((zo[:, None] * R[:, 2])[:, None, :], (ne, nn, 3)))
            Ct, Cb = Ct @ T, Cb @ T
        for m0 in range(0, m, _CHUNK):  # bounded memory for many modes
            m1 = min(m, m0 + _CHUNK)
            Ue = U[conn, :, m0:m1].reshape(ne, 6 * nn, m1 - m0)  # (e, 6nn, mc)
            top[m0:m1, sel, :P] = np.moveaxis((Ct @ Ue).reshape(ne, P, 3, m1 - m0), 3, 0)
            bot[m0:m1, sel, :P] = np.moveaxis((Cb @ Ue).reshape(ne, P, 3, m1 - m0), 3, 0)
    if bottom_frame == "outward":
        bot[..., 2] *= -1.0
    if at == "centroid":
        top, bot = top[:, :, 0], bot[:, :, 0]
    if single:
        top, bot = top[0], bot[0]
    return top, bot
