"""Notch filters for resonance compensation (Chen et al. §10.3).

Analog notch (10.8):  Gn(s) = (s² + (2πf0)²) / (s² + (2πf0/Q) s + (2πf0)²);
digital notch: the bilinear transform prewarped at f0 (3.63), so the discrete notch has
its zero exactly at f0.

>>> import numpy as np
>>> g = notch(1000.0, 5.0)
>>> bool(abs(g(2j * np.pi * 1000.0)) < 1e-9)
True
>>> gd = notch(1000.0, 5.0, dt=1e-4)
>>> bool(abs(gd(np.exp(2j * np.pi * 1000.0 * 1e-4))) < 1e-9)
True
"""

from __future__ import annotations

import numpy as np
import control

from ..bilinear import c2d_bilinear
from ..errors import SynthesisError

__all__ = ["notch", "notch_cascade"]


def notch(f0: float, Q: float, dt: float | None = None, depth: float = 0.0):
    """Notch filter (10.8) centred at ``f0`` (Hz) with quality factor ``Q``.

    ``depth`` > 0 gives a finite-depth notch (numerator damping depth/Q, i.e. a gain of
    ``depth`` at f0); ``dt`` returns the prewarped-Tustin discrete filter.
    Returns a ``control.StateSpace``.
    """
    if f0 <= 0 or Q <= 0 or depth < 0:
        raise SynthesisError(f"notch: need f0 > 0, Q > 0, depth >= 0 (got {f0}, {Q}, {depth})")
    w0 = 2 * np.pi * f0
    g = control.ss(control.tf([1.0, depth * w0 / Q, w0 * w0], [1.0, w0 / Q, w0 * w0]))
    if dt is None:
        return g
    if not w0 * dt < np.pi:
        raise SynthesisError(f"notch: f0 = {f0} Hz is above the Nyquist frequency")
    return c2d_bilinear(g, dt, prewarp=w0)


def notch_cascade(specs, dt: float | None = None):
    """Series connection of notches, ``specs`` = [(f0, Q), ...] or [(f0, Q, depth), ...]."""
    out = None
    for sp in specs:
        g = notch(*sp, dt=dt)
        out = g if out is None else control.series(out, g)
    if out is None:
        raise SynthesisError("notch_cascade: no notch given")
    return out
