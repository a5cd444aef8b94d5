"""Frequency-domain least-squares identification (Chen et al. §2.3.2; Levy's method).

Model (2.32) G(s) = (b0 + b1 s + … + bm s^m)/(1 + a1 s + … + an s^n).  Minimizing the
linearized error (2.37) J = Σ |D(jωi) E(jωi)|² is linear in (b, a): with
X, Y of (2.39)–(2.40) the residuals are

    X = σR − ωτI − α,   Y = ωτR + σI − ωβ,

linear in the coefficients; the normal equations (2.42)–(2.48) are solved here in the
numerically safer form of a (column-scaled, frequency-normalized) linear least-squares
problem, which has the same minimizer.  Optional per-point weights and the
Sanathanan–Koerner iteration (reweighting by 1/|D_prev(jω)|²) reduce the low-frequency
bias of Levy's criterion.

>>> import numpy as np, control
>>> g = control.tf([2.0, 1.0], [0.01, 0.1, 1.0])
>>> w = np.logspace(-1, 2, 200)
>>> H = g(1j * w)
>>> num, den = fit_frf(w, H, m=1, n=2)
>>> np.round(num, 6).tolist(), np.round(den, 6).tolist()
([2.0, 1.0], [0.01, 0.1, 1.0])
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import control

from ..errors import SynthesisError

__all__ = ["fit_frf", "fit_frf_tf", "read_frf_csv"]


def fit_frf(w, H, m: int, n: int, weights=None, sk_iter: int = 0, w_scale: float | None = None):
    """Fit numerator degree ``m`` and denominator degree ``n`` to FRF data.

    Parameters
    ----------
    w : (L,) frequencies, rad/s (> 0); H : (L,) complex response.
    weights : (L,) optional nonnegative weights on |D E|².
    sk_iter : Sanathanan–Koerner refinement iterations (0 = plain (2.37)).
    w_scale : frequency normalization (default: geometric mean of w) for conditioning.

    Returns
    -------
    num, den : coefficient arrays in descending powers of s (numpy/python-control order),
        with the denominator's constant term 1 as in (2.32).
    """
    w = np.asarray(w, float).ravel()
    H = np.asarray(H, complex).ravel()
    if w.size != H.size or w.size == 0:
        raise SynthesisError(f"fit_frf: w ({w.size}) and H ({H.size}) must be equal, nonempty")
    if np.any(w <= 0) or not np.all(np.isfinite(H)):
        raise SynthesisError("fit_frf: frequencies must be > 0 and H finite")
    if m < 0 or n < 1 or m > n:
        raise SynthesisError(f"fit_frf: need 0 <= m <= n, n >= 1 (got m={m}, n={n})")
    if 2 * w.size < m + 1 + n:
        raise SynthesisError("fit_frf: not enough data points for the model order")
    ws = float(np.exp(np.mean(np.log(w)))) if w_scale is None else float(w_scale)
    s = 1j * w / ws
    wt = np.ones_like(w) if weights is None else np.asarray(weights, float).ravel()
    pb = s[:, None] ** np.arange(m + 1)[None, :]          # b0..bm
    pa = s[:, None] ** np.arange(1, n + 1)[None, :]       # a1..an
    extra = np.ones_like(w)
    for _ in range(sk_iter + 1):
        # N(s) - H D(s) = 0  ->  [pb, -H pa] [b; a] = H
        Mx = np.hstack([pb, -H[:, None] * pa])
        rhs = H.copy()
        sw = np.sqrt(wt * extra)
        Mr = np.vstack([(sw[:, None] * Mx).real, (sw[:, None] * Mx).imag])
        rr = np.concatenate([(sw * rhs).real, (sw * rhs).imag])
        col = np.linalg.norm(Mr, axis=0)
        col[col == 0] = 1.0
        sol, *_ = np.linalg.lstsq(Mr / col, rr, rcond=None)
        sol = sol / col
        b, a = sol[:m + 1], sol[m + 1:]
        Dv = 1.0 + pa @ a
        extra = 1.0 / np.maximum(np.abs(Dv) ** 2, 1e-300)
    # undo the frequency normalization: coefficient of s^k scales by ws^-k
    b = b / ws ** np.arange(m + 1)
    a = a / ws ** np.arange(1, n + 1)
    num = b[::-1]
    den = np.concatenate([a[::-1], [1.0]])
    return num, den


def fit_frf_tf(w, H, m: int, n: int, **kw) -> control.TransferFunction:
    """:func:`fit_frf` returned as a ``control.TransferFunction``."""
    num, den = fit_frf(w, H, m, n, **kw)
    return control.tf(num, den)


def read_frf_csv(path, columns: str = "hz,re,im", delimiter: str = ","):
    """Read measured FRF data (e.g. a dynamic signal analyser export).

    ``columns``: "hz,re,im" (frequency in Hz, real, imaginary) or "hz,db,deg" (magnitude
    in dB, phase in degrees); lines starting with '#' and a non-numeric header row are
    skipped.  Returns ``(w, H)``: rad/s and complex response.
    """
    path = Path(path)
    try:
        rows = []
        with open(path) as fh:
            for ln, line in enumerate(fh, 1):
                line = line.strip()
                if not line or line.startswith("#"):
                    continue
                parts = [p for p in line.replace(";", delimiter).split(delimiter) if p.strip()]
                try:
                    rows.append([float(p) for p in parts[:3]])
                except ValueError:
                    if rows:
                        raise SynthesisError(f"{path}: line {ln} is not numeric: {line!r}") from None
                    continue          # header
                if len(rows[-1]) != 3:
                    raise SynthesisError(f"{path}: line {ln} needs 3 columns ({columns})")
    except OSError as exc:
        raise SynthesisError(f"{path}: cannot read FRF file ({exc.strerror})") from exc
    if not rows:
        raise SynthesisError(f"{path}: no FRF data")
    a = np.array(rows)
    w = 2 * np.pi * a[:, 0]
    if columns == "hz,re,im":
        H = a[:, 1] + 1j * a[:, 2]
    elif columns == "hz,db,deg":
        H = 10 ** (a[:, 1] / 20) * np.exp(1j * np.deg2rad(a[:, 2]))
    else:
        raise SynthesisError(f"columns must be 'hz,re,im' or 'hz,db,deg', got {columns!r}")
    return w, H
