"""Is the shell model solvable in double precision? A check before the eigen solve.

A shell region's stiffness scales with its membrane rigidity ``E t`` and its bending
rigidity over the element size squared, ``D / h^2 = E t^3 / (12 (1 - nu^2) h^2)`` (the
diagonal entries of the element matrices, :mod:`fem.plate`, :mod:`fem.membrane`). The ratio
of the largest to the smallest of these over the model bounds the condition number of the
stiffness matrix from below. When it exceeds :data:`MAX_SPREAD` (about 1e-4 / eps of
float64), the soft part's modes drown in round-off: a 1 nm hinge on a 0.25 mm mesh next to a
0.2 mm base plate (spread ~1e17) gives rigid-body-like modes, or a solver that iterates for
minutes without an answer. Such a model is refused with the reason before any work.

>>> import numpy as np
>>> bending_spread(np.array([30e-6, 200e-6]), np.array([193e9] * 2), np.array([0.3] * 2),
...                np.array([0.15e-3, 0.5e-3])) < 1e6
True
"""

from __future__ import annotations

import numpy as np

from .errors import FemError

__all__ = ["DENSITY_RANGE", "MAX_SPREAD", "MAX_THICKNESS_RATIO", "MODULUS_RANGE", "SPEED2_RANGE",
           "bending_spread", "check_conditioning", "check_materials", "check_thickness",
           "material_problem"]

#: Physically possible Young's moduli, Pa: soft elastomers (~1e5) to diamond (1.2e12), with
#: a decade of margin. Outside it a value is in other units (a mm-tonne-s deck read as SI).
MODULUS_RANGE = (1e3, 1e13)
#: Physically possible densities of solids, kg/m^3: aerogels (~1) to osmium (22,600), with
#: margin. A mm-tonne-s density (7.9e-9 t/mm^3) read as SI falls far below it.
DENSITY_RANGE = (1e-1, 1e5)
#: Squared bar-wave speeds E / rho of solids in any consistent unit system from micrometres to
#: metres (SI: rubber ~1e3 m^2/s^2 to diamond ~3e8; x 1e12 in um-based units), with margin.
SPEED2_RANGE = (1e-3, 1e24)
#: Largest shell thickness over the region's extent accepted (a shell is thin: real sheet-metal
#: parts have 1e-3 - 0.03; a thickness in mm read as m gives 1 - 30).
MAX_THICKNESS_RATIO = 0.5

#: Largest stiffness spread a modal analysis is attempted with (float64 eps = 2.2e-16, and
#: shift-invert Lanczos needs about four digits of the soft part's stiffness left).
MAX_SPREAD = 1e12


def bending_spread(t: np.ndarray, E: np.ndarray, nu: np.ndarray, h: np.ndarray) -> float:
    """max(E t, D/h^2) / min(E t, D/h^2) over regions (arrays of one value per region, SI)."""
    membrane = E * t
    bending = E * t**3 / (12.0 * (1.0 - nu**2) * h**2)
    scales = np.concatenate([membrane, bending])
    return float(scales.max() / scales.min())


def material_problem(model, si: bool = False) -> str | None:
    """What no solid could be in a model's materials, or None.

    Always (any consistent unit system: the frequencies do not depend on it): E finite and > 0,
    rho finite and >= 0 (0: massless, a deck's masses elsewhere), nu in (-1, 0.5), and the
    squared bar-wave speed ``E / rho`` within :data:`SPEED2_RANGE` -- a density of 1e-300 next to E = 2e11 overflows it (a singular shifted
    stiffness after warnings otherwise). With ``si``: E within :data:`MODULUS_RANGE` Pa and rho
    within :data:`DENSITY_RANGE` kg/m^3 (a mm-tonne-s deck read as SI gives E ~ 2e5 "Pa").

    Parameters
    ----------
    model : fem.Model
        Its shell and beam sections' materials are checked.
    si : bool
        The model claims SI units (a flexgage design run, modal data written for placement).

    Returns
    -------
    str or None
        One line naming the material, the region, the value, the range and the likely cause.
    """
    sections = [("shell region", r, s) for r, s in model.shell_sections.items()]
    sections += [("beam set", r, s) for r, s in getattr(model, "beam_sections", {}).items()]
    for what, region, sec in sections:
        m = sec.material
        where = f"material {m.name!r} ({what} {region!r})"
        if not (np.isfinite(m.E) and m.E > 0):
            return f"{where}: Young's modulus E = {m.E:.4g} must be finite and > 0"
        if not (np.isfinite(m.rho) and m.rho >= 0):
            return f"{where}: density rho = {m.rho:.4g} must be finite and >= 0"
        if not (np.isfinite(m.nu) and -1.0 < m.nu < 0.5):
            return f"{where}: Poisson's ratio nu = {m.nu:.4g} is outside (-1, 0.5)"
        with np.errstate(over="ignore", under="ignore", divide="ignore"):
            c2 = float(np.float64(m.E) / np.float64(m.rho)) if m.rho > 0 else None
        # rho = 0: massless (a deck's beams carrying concentrated masses), no wave speed
        if c2 is not None and not (np.isfinite(c2) and SPEED2_RANGE[0] <= c2 <= SPEED2_RANGE[1]):
            # the culprit: a density or modulus no consistent unit system from um-g-s to
            # SI gives (SI 8000 kg/m^3 is 7.8e-9 in mm-tonne-s, 7e-4 in in-lbf-s)
            culprit = ("the density" if not 1e-15 <= m.rho <= 1e6 else
                       "the modulus" if not 1e-3 <= m.E <= 1e14 else "the density and the modulus")
            return (f"{where}: E / rho = {c2:.4g} (Young's modulus E = {m.E:.4g}, density rho = "
                    f"{m.rho:.4g}) is no solid's in any unit system [{SPEED2_RANGE[0]:.0e}, "
                    f"{SPEED2_RANGE[1]:.0e}]; check {culprit}")
        if si:
            for key, value, (lo, hi), unit in (("Young's modulus E", m.E, MODULUS_RANGE, "Pa"),
                                               ("density rho", m.rho, DENSITY_RANGE, "kg/m^3")):
                if not lo <= value <= hi and not (value == 0 and key.startswith("density")):
                    return (f"{where}: {key} = {value:.4g} {unit} is outside what solids have "
                            f"[{lo:.0e}, {hi:.0e}] {unit}; check the value and the units of the "
                            "file (a mm-tonne-s deck needs --units / geometry.units)")
    return None


def check_materials(model, si: bool = False) -> None:
    """Raise :class:`FemError` with :func:`material_problem`'s line, if any."""
    problem = material_problem(model, si)
    if problem is not None:
        raise FemError(problem)


def check_thickness(model) -> None:
    """Refuse a shell region thicker than :data:`MAX_THICKNESS_RATIO` times its own extent
    (the diagonal of its nodes' bounding box): not a thin shell in any unit system, and the
    signature of a thickness given in mm to a model in m (sheet metal has t / L ~ 1e-3 - 0.03).

    Parameters
    ----------
    model : fem.Model
        Its shell regions with sections.

    Raises
    ------
    FemError
        Names the region, its thickness, its extent and the ratio.
    """
    mesh = model.mesh
    conn = mesh.shell_cells()[0]
    if len(conn) == 0:
        return
    for region, sec in model.shell_sections.items():
        idx = mesh.shell_region_index(region)
        t = np.asarray(sec.thickness, dtype=float).reshape(-1)
        if idx.size == 0 or not np.all(np.isfinite(t)):
            continue  # invalid sections are the model checks' business
        nodes = np.unique(conn[idx])
        nodes = nodes[nodes >= 0]
        x = mesh.nodes[nodes]
        extent = float(np.linalg.norm(x.max(axis=0) - x.min(axis=0)))
        if extent > 0 and t.max() > MAX_THICKNESS_RATIO * extent:
            raise FemError(
                f"shell region {region!r}: thickness {t.max():.4g} is {t.max() / extent:.3g} "
                f"times the region's extent ({extent:.4g}, its bounding-box diagonal): not a thin "
                "shell; check the thickness and the length units (a thickness in mm given in m?)")


def check_conditioning(model) -> None:
    """Refuse a shell model whose stiffness spread exceeds :data:`MAX_SPREAD`.

    Parameters
    ----------
    model : fem.Model
        Shell regions with sections; other elements (beams, springs, rigid bodies) are not
        part of the estimate.

    Raises
    ------
    FemError
        Names the softest region (thickness, element size), the stiffest one, the spread and
        the limit.
    """
    mesh = model.mesh
    conn, kind, _ = mesh.shell_cells()
    if len(conn) == 0 or not model.shell_sections:
        return
    x = mesh.nodes
    a, b, c = (x[conn[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    quad = kind == 4
    if quad.any():
        d = x[conn[quad, 3]]
        area[quad] += 0.5 * np.linalg.norm(np.cross(c[quad] - a[quad], d - a[quad]), axis=1)
    rows = []
    for region, sec in model.shell_sections.items():
        idx = mesh.shell_region_index(region)
        if idx.size == 0:
            continue
        t = np.asarray(sec.thickness, dtype=float).reshape(-1)
        ratio = np.asarray(sec.bending_ratio, dtype=float).reshape(-1)
        h = float(np.sqrt(np.median(area[idx]) * (2.0 if not quad[idx].any() else 1.0)))
        m = sec.material
        if not (np.all(t > 0) and np.all(np.isfinite(t)) and m.E > 0 and h > 0):
            continue  # invalid sections are the model checks' business
        rows.append((region, float(t.min()), float(t.max()), h, m.E, m.nu, float(ratio.min())))
    if len(rows) == 0:
        return
    names = [r[0] for r in rows]
    t_min, t_max, h, E, nu, ratio = (np.array([r[k] for r in rows]) for k in range(1, 7))
    membrane = E * t_max
    bending = ratio * E * t_min**3 / (12.0 * (1.0 - nu**2) * h**2)
    stiff = int(np.argmax(np.maximum(membrane, bending)))
    soft = int(np.argmin(np.minimum(membrane, bending)))
    hi = max(membrane[stiff], bending[stiff])
    lo = min(membrane[soft], bending[soft])
    spread = hi / lo
    if spread > MAX_SPREAD:
        raise FemError(
            f"region {names[soft]!r} (thickness {t_min[soft]:.3g} m on {h[soft]:.3g} m elements) "
            f"is {spread:.2g} times softer than region {names[stiff]!r}: beyond what a "
            f"double-precision eigen solver resolves (limit {MAX_SPREAD:.0e}); check the "
            f"thickness of {names[soft]!r}")
