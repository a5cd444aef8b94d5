"""Surface strains of elements that a reader split into flat facets (quadratic shells: S8R, S6,
CQUAD8 ...), reported per original element.

The facets of one element share its id (``mesh.cell_ids``). Their centroid strains are merged
into one value per element: each facet's in-plane strain tensor ``S`` (sheet frame ``B = [e1;
e2]``, :func:`fem.shell.sheet_frames`) is lifted to the model frame, ``E = B^T S B``, averaged
with the facets' areas and projected onto the element's sheet frame (the rule of
:func:`fem.shell.sheet_frames` applied to the area-averaged normal), ``S_e = B_e E B_e^T``.
For a flat element that is the exact area average; for a curved one the average over its
facets. The bottom surface uses the frames of its outward normal, (e1, -e2), like
:func:`fem.surface_strain`. Centroids are area-weighted, areas summed, normals averaged.
"""

from __future__ import annotations

import numpy as np

from .shell import NORMAL_TOL
from .strain import ShellGeometry

__all__ = ["merge_facets"]


def _frames(normals: np.ndarray) -> np.ndarray:
    """(E, 2, 3) rows e1, e2 of the sheet frames of unit normals (as sheet_frames)."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    ref = np.zeros_like(n)
    use_y = np.abs(n[:, 0]) > NORMAL_TOL
    ref[~use_y, 0] = 1.0
    ref[use_y, 1] = 1.0
    e1 = ref - np.sum(ref * n, axis=1)[:, None] * n
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return np.stack([e1, np.cross(n, e1)], axis=1)


def _tensor(eps: np.ndarray) -> np.ndarray:
    """(..., 3) engineering strains (ex, ey, gxy) -> (..., 2, 2) tensors."""
    S = np.empty(eps.shape[:-1] + (2, 2))
    S[..., 0, 0], S[..., 1, 1] = eps[..., 0], eps[..., 1]
    S[..., 0, 1] = S[..., 1, 0] = 0.5 * eps[..., 2]
    return S


def merge_facets(top: np.ndarray, bottom: np.ndarray, geo: ShellGeometry,
                 kinds: np.ndarray | None = None):
    """``(top, bottom, geo)`` with one row per element (first-appearance order).

    ``top``/``bottom`` (m, E, 3) centroid strains of the facets, ``geo`` their geometry,
    ``kinds`` (E,) their cell kind (nodes per facet): the facets of a split element share its
    id *and* kind, while a triangle and a quadrilateral may carry the same number (gmsh,
    meshio number every kind from 1). Returns them unchanged when no (kind, id) repeats.
    """
    ids = np.asarray(geo.ids)
    key = ids.astype(np.int64) * 16 + (0 if kinds is None else np.asarray(kinds, np.int64))
    uniq, first, inv = np.unique(key, return_index=True, return_inverse=True)
    if len(uniq) == len(ids):
        return top, bottom, geo
    order = np.argsort(first)  # element order: first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    g = rank[inv]  # group of each facet
    ne = len(uniq)
    w = np.asarray(geo.areas, float)
    area = np.bincount(g, weights=w, minlength=ne)
    cen = np.stack([np.bincount(g, weights=w * geo.centroids[:, k], minlength=ne) for k in range(3)], 1)
    cen /= area[:, None]
    nsum = np.stack([np.bincount(g, weights=w * geo.normals[:, k], minlength=ne) for k in range(3)], 1)
    nrm = nsum / np.linalg.norm(nsum, axis=1, keepdims=True)
    Bf = _frames(np.asarray(geo.normals, float))  # (E, 2, 3)
    Be = _frames(nrm)
    flip = np.array([1.0, -1.0])[None, :, None]

    def merge(eps: np.ndarray, sign) -> np.ndarray:
        Bf_ = Bf * sign
        Be_ = Be * sign
        E3 = np.einsum("eai,meab,ebj->meij", Bf_, _tensor(eps), Bf_) * w[None, :, None, None]
        acc = np.zeros((eps.shape[0], ne, 3, 3))
        np.add.at(acc, (slice(None), g), E3)
        acc /= area[None, :, None, None]
        S = np.einsum("eai,meij,ebj->meab", Be_, acc, Be_)
        return np.stack([S[..., 0, 0], S[..., 1, 1], 2 * S[..., 0, 1]], axis=-1)

    t = merge(np.asarray(top, float), 1.0)
    b = merge(np.asarray(bottom, float), flip)
    regions = np.asarray(geo.regions)[first[order]]
    return t, b, ShellGeometry(cen, area, nrm, regions, ids[first[order]])
