"""A small design for the study tests: a clamped steel strip (10 mm x 4 mm x 0.1 mm, 10 x 4
quad shells, as a CalculiX deck) with the head 0.3 mm below its free end, so that its
torsion modes move the head off track (B1 ~ 0.8 kHz, T1 ~ 4.3 kHz). A whole design run of it
takes about a second: the tests can afford tens of variants."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: Thickness (m) and Young's modulus (Pa) of the strip in the deck.
THICKNESS, YOUNG = 0.1e-3, 193e9


def strip_deck(length: float = 10e-3, width: float = 4e-3, t: float = THICKNESS,
               nx: int = 10, ny: int = 4) -> str:
    """The deck text (SI units), clamped along x = 0."""
    xs, ys = np.linspace(0, length, nx + 1), np.linspace(-width / 2, width / 2, ny + 1)

    def nid(i: int, j: int) -> int:
        return i * (ny + 1) + j + 1

    out = ["*HEADING", "steel strip for the study tests (SI units)", "*NODE"]
    out += [f"{nid(i, j)}, {x:.9g}, {y:.9g}, 0.0" for i, x in enumerate(xs) for j, y in enumerate(ys)]
    out.append("*ELEMENT, TYPE=S4, ELSET=strip")
    e = 0
    for i in range(nx):
        for j in range(ny):
            e += 1
            out.append(f"{e}, {nid(i, j)}, {nid(i + 1, j)}, {nid(i + 1, j + 1)}, {nid(i, j + 1)}")
    out += ["*NSET, NSET=clamp", ", ".join(str(nid(0, j)) for j in range(ny + 1)),
            "*MATERIAL, NAME=steel", "*ELASTIC", f"{YOUNG:g}, 0.29", "*DENSITY", "7930.",
            "*SHELL SECTION, ELSET=strip, MATERIAL=steel", f"{t:g}", "*BOUNDARY", "clamp, 1, 6"]
    return "\n".join(out) + "\n"


STRIP_DESIGN = """
[geometry]
kind = "file"
file = "strip.inp"
head_point = [10e-3, 0.0, -0.3e-3]
pivot = [-20e-3, 0.0, 0.0]
[geometry.sections.strip]
material = "steel"
thickness = 0.1e-3
[materials.steel]
E = 193e9
nu = 0.29
rho = 7930.0
[modes]
count = 4
[placement]
theta_step_deg = 30.0
criteria = ["lqg_exact"]
[output]
mode_pictures = 1
dpi = 40
vtu = false
"""


def write_strip(folder: Path) -> Path:
    """``strip.inp`` and ``design.toml`` in ``folder``; returns the design file."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "strip.inp").write_text(strip_deck())
    (folder / "design.toml").write_text(STRIP_DESIGN)
    return folder / "design.toml"


def cholmod_laplacian(n: int = 150) -> float:
    """log det of the 5-point Laplacian on an n x n grid by CHOLMOD's supernodal Cholesky
    (scikit-sparse): a factorization that runs GNU OpenMP parallel regions (starting the
    OpenMP thread pool of the process that calls it)."""
    import scipy.sparse as sp
    from sksparse.cholmod import cholesky

    t = sp.diags([-1.0, 4.0, -1.0], [-1, 0, 1], shape=(n, n))
    s = sp.diags([-1.0, -1.0], [-1, 1], shape=(n, n))
    a = (sp.kron(sp.eye(n), t) + sp.kron(s, sp.eye(n))).tocsc()
    return float(cholesky(a, mode="supernodal").logdet())
