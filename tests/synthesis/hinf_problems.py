"""COMPleib-style H∞ problems generated for the tests (Leibfritz's library itself is not
redistributable here): each reproduces a structure on which a γ iteration is known to fail.

- :func:`d11_dominant` (like JE3): ``D11 ≠ 0`` comparable to the optimum, so the D11 bound
  and the ``DK`` term of the central controller matter;
- :func:`zero_rows_y` (like HE6): actuator states driven by ``u`` only and unobserved by the
  disturbance path, so the filter Riccati solution ``Y`` has exact zero rows and columns;
- :func:`near_singular_d21`: a measurement with noise ``δ = 1e-6`` relative to its signal;
- :func:`lightly_damped`: modes with ζ = 1e-4 … 1e-3 over three decades of frequency;
- :func:`badly_scaled`: a plant in state coordinates scaled by 10^±6;
- :func:`singular_d12`, :func:`singular_d21`: no control penalty / noise-free measurement
  (most of COMPleib).

Every generator takes a seed and returns ``(P, nmeas, ncon)``.
:func:`global_seed` runs python-control's ``rss``/``drss`` (which draw from NumPy's global
generator) reproducibly without leaking the state to other tests.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import control as ct
import numpy as np


@contextlib.contextmanager
def global_seed(seed: int) -> Iterator[None]:
    """Seed NumPy's global generator inside the block and restore its state afterwards."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def _stable(rng, n, shift=0.3):
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    return A - (max(np.linalg.eigvals(A).real) + shift) * np.eye(n)


def d11_dominant(seed=0, n=8, nw=2, nu=1, nz=2, ny=1, d11=1.0):
    rng = np.random.default_rng(seed)
    A = _stable(rng, n)
    B = rng.standard_normal((n, nw + nu)) / np.sqrt(n)
    C = rng.standard_normal((nz + ny, n)) / np.sqrt(n)
    D = np.zeros((nz + ny, nw + nu))
    D[:nz, :nw] = d11 * rng.standard_normal((nz, nw)) / np.sqrt(nw)
    D[nz - nu:nz, nw:] = np.eye(nu)
    D[nz:, nw - ny:nw] = np.eye(ny)
    return ct.ss(A, B, C, D), ny, nu


def zero_rows_y(seed=0, n1=6, n2=4, nw=2, nu=1, ny=1, nz=2):
    rng = np.random.default_rng(seed)
    n = n1 + n2
    A = np.block([[_stable(rng, n1, -0.2), rng.standard_normal((n1, n2))],
                  [np.zeros((n2, n1)), -np.diag(rng.uniform(5.0, 50.0, n2))]])
    B1 = np.vstack([rng.standard_normal((n1, nw)), np.zeros((n2, nw))])
    B2 = np.vstack([np.zeros((n1, nu)), 10.0 * rng.standard_normal((n2, nu))])
    C1 = np.hstack([rng.standard_normal((nz, n1)), np.zeros((nz, n2))])
    C2 = np.hstack([rng.standard_normal((ny, n1)), np.zeros((ny, n2))])
    # z = [C1 x; u], y = C2 x + v; w = [w_dist; v]
    B = np.hstack([B1, np.zeros((n, ny)), B2])
    C = np.vstack([C1, np.zeros((nu, n)), C2])
    D = np.zeros((nz + nu + ny, nw + ny + nu))
    D[nz:nz + nu, nw + ny:] = np.eye(nu)
    D[nz + nu:, nw:nw + ny] = np.eye(ny)
    return ct.ss(A, B, C, D), ny, nu


def near_singular_d21(seed=0, n=8, delta=1e-6):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n)  # open-loop unstable
    nw, nu, nz, ny = 3, 1, 2, 1
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[nz - 1, nw:] = 1.0
    D[nz:, 0] = delta
    return ct.ss(A, B, C, D), ny, nu


def lightly_damped(seed=0, n_modes=5, zeta=(1e-4, 1e-3), f=(10.0, 1e4)):
    """Collocated force/position modes; z = [position; 1e-3 u], y = position + 1e-3 v."""
    rng = np.random.default_rng(seed)
    A = np.zeros((2 * n_modes, 2 * n_modes))
    for i in range(n_modes):
        w = f[0] * (f[1] / f[0]) ** ((i + rng.random()) / n_modes)
        z = zeta[0] * (zeta[1] / zeta[0]) ** rng.random()
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, 1.0], [-w * w, -2.0 * z * w]]
    n = A.shape[0]
    b = np.zeros((n, 1))
    b[1::2, 0] = rng.uniform(0.5, 2.0, n_modes) * 1e2
    c = np.zeros((1, n))
    c[0, 0::2] = rng.uniform(0.5, 2.0, n_modes)
    B = np.hstack([b, np.zeros((n, 1)), b])
    C = np.vstack([c, np.zeros((1, n)), c])
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1e-3], [0.0, 1e-3, 0.0]])
    return ct.ss(A, B, C, D), 1, 1


def badly_scaled(seed=0, decades=6.0):
    """:func:`d11_dominant` in state coordinates ``x = diag(t) x~``, ``t`` over ±``decades``."""
    P, ny, nu = d11_dominant(seed)
    t = 10.0 ** np.random.default_rng(seed + 100).uniform(-decades, decades, P.nstates)
    A, B, C = np.asarray(P.A), np.asarray(P.B), np.asarray(P.C)
    return ct.ss(A * (1 / t)[:, None] * t[None, :], B / t[:, None], C * t[None, :], P.D), ny, nu


def singular_d12(seed=0, n=6):
    rng = np.random.default_rng(seed)
    A = _stable(rng, n, 0.5)
    nw, nu, nz, ny = 2, 1, 2, 1
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[nz:, 0] = 1.0
    return ct.ss(A, B, C, D), ny, nu


def singular_d21(seed=0, n=6):
    rng = np.random.default_rng(seed)
    A = _stable(rng, n, 0.5)
    nw, nu, nz, ny = 2, 1, 2, 1
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[nz - 1, nw:] = 1.0
    return ct.ss(A, B, C, D), ny, nu
