"""Comparing two optimal gages: axial angle difference and mirror-image elements.

A strain gage measures along an axis, so its orientation is an angle modulo 180 degrees
(a gage at 179 deg and one at 1 deg differ by 2 deg).  A suspension symmetric about its
centre line ``y = 0`` has two equally good hinge legs: the mirror image ``y -> -y`` of a
gage at ``theta`` on one leg is the gage at ``180 - theta`` (i.e. ``-theta``) on the other
leg (theta from the projected model x axis, counter-clockwise about the outward normal,
docs/architecture.md; the reflection reverses the sense of rotation and keeps the x axis).
"""

from __future__ import annotations

import numpy as np

__all__ = ["axial_difference_deg", "mirror_theta_deg", "is_mirror_pair"]


def axial_difference_deg(a, b) -> np.ndarray:
    """Smallest angle between gage axes at ``a`` and ``b`` degrees, in [0, 90].

    >>> float(axial_difference_deg(179.0, 1.0)), float(axial_difference_deg(10.0, 8.0))
    (2.0, 2.0)
    >>> float(axial_difference_deg(0.0, 90.0)), float(axial_difference_deg(-30.0, 150.0))
    (90.0, 0.0)
    """
    d = np.mod(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)), 180.0)
    return np.minimum(d, 180.0 - d)


def mirror_theta_deg(theta) -> np.ndarray:
    """Gage angle of the mirror image across ``y = 0``: ``180 - theta`` in [0, 180).

    >>> float(mirror_theta_deg(10.0)), float(mirror_theta_deg(0.0)), float(mirror_theta_deg(90.0))
    (170.0, 0.0, 90.0)
    """
    return np.mod(180.0 - np.asarray(theta, dtype=float), 180.0)


def is_mirror_pair(data, a: int, b: int, rel_tol: float = 0.25) -> bool:
    """Whether elements ``a`` and ``b`` (ModalData element indices) are mirror images across
    ``y = 0``: centroids ``(x, y, z)`` and ``(x, -y, z)`` within ``rel_tol`` times the
    element size ``sqrt(area)``, similar areas, and (when the data has normals) normals
    ``(nx, ny, nz)`` and ``(nx, -ny, nz)`` within ``rel_tol``.  An element is not its own
    mirror pair.

    >>> from placement.synthetic import synthetic_modal_data
    >>> md = synthetic_modal_data(n_modes=2, nx=4, ny=2, seed=0)
    >>> md.element_centroid[[0, 1]].round(6).tolist()
    [[0.0025, -0.000925, 0.0], [0.0025, 0.000925, 0.0]]
    >>> is_mirror_pair(md, 0, 1), is_mirror_pair(md, 0, 2), is_mirror_pair(md, 0, 0)
    (True, False, False)
    """
    if a == b:
        return False
    ca, cb = data.element_centroid[a], data.element_centroid[b]
    h = float(np.sqrt(data.element_area[a]))
    if not np.all(np.abs(cb - ca * np.array([1.0, -1.0, 1.0])) <= rel_tol * h):
        return False
    if abs(data.element_area[b] - data.element_area[a]) > rel_tol * data.element_area[a]:
        return False
    nrm = getattr(data, "element_normal", None)
    if nrm is not None:
        na, nb = nrm[a], nrm[b]
        if not np.all(np.abs(nb - na * np.array([1.0, -1.0, 1.0])) <= rel_tol):
            return False
    return True
