"""Projection of surface strains to a gage angle (Mohr's circle, Oldham et al. eq. 38)."""

from __future__ import annotations

import numpy as np


def gage_strain(strain: np.ndarray, theta: np.ndarray | float) -> np.ndarray:
    """Normal strain along a gage at angle ``theta`` (Oldham eq. 38).

    eps(theta) = eps_x (1 + cos 2theta)/2 + eps_y (1 - cos 2theta)/2 + gamma_xy sin(2theta)/2,
    with engineering shear strain gamma_xy and theta measured in the sheet plane from the
    projection of the model x axis, counter-clockwise about the outward normal of the chosen
    surface (docs/architecture.md, "Units, frames and conventions").

    Parameters
    ----------
    strain : (..., 3) array
        (eps_x, eps_y, gamma_xy), dimensionless.
    theta : float or (T,) array
        Gage angles, rad.

    Returns
    -------
    (..., T) array (or (...) for a scalar theta)
        Gage strain.

    Examples
    --------
    >>> import numpy as np
    >>> abs(float(gage_strain(np.array([1e-6, 0.0, 0.0]), np.pi / 2))) < 1e-20
    True
    >>> float(gage_strain(np.array([0.0, 0.0, 2e-6]), np.pi / 4))
    1e-06
    """
    strain = np.asarray(strain, dtype=float)
    scalar = np.ndim(theta) == 0
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    c2, s2 = np.cos(2.0 * theta), np.sin(2.0 * theta)
    # weights (3, T) so that eps(theta) = strain @ weights
    weights = np.stack([(1.0 + c2) / 2.0, (1.0 - c2) / 2.0, s2 / 2.0])
    out = strain @ weights
    return out[..., 0] if scalar else out
