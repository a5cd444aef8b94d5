"""Beam cross-section constants from a shape and its dimensions: the one home shared by the
Nastran (``PBARL``/``PBEAML``) and Abaqus/CalculiX (``*BEAM SECTION``) readers.

Axes: the section lies in the beam's local (y, z) plane (x along the beam). ``I1 = int y^2 dA``
(bending in the x-y plane, Nastran's plane 1), ``I2 = int z^2 dA`` (x-z plane), ``I12 = int y z
dA``, all about the centroid; ``centroid`` is the centroid's (y, z) relative to the section's
origin, the point the beam's nodes lie on. Torsion constants:

- solid circle, annulus: exact, ``J = pi (r_o^4 - r_i^4) / 2``;
- solid rectangle ``a x b`` (a >= b): Roark's series, ``J = a b^3 (1/3 - 0.21 (b/a) (1 - b^4 /
  (12 a^4)))`` (Roark & Young, *Formulas for Stress and Strain*, 6th ed., table 20 case 4;
  within 0.5 % of the exact series);
- closed thin-walled box: Bredt, ``J = 4 A_m^2 / sum(l_i / t_i)`` over the wall midlines
  (refused where the walls' own open-section torsion exceeds :data:`OPEN_BOX` of it: a wall
  so thin that the box twists as an open section); unequal opposite walls move the centroid
  off the box centre (the section origin);
- open thin-walled sections (I, T, CHAN, L): ``J = sum(l_i t_i^3) / 3`` over the wall
  midlines (Saint-Venant thin-strip limit; the same formulas as the NX/MSC Nastran PBARL
  definitions, ignoring the fillet corrections).

Nastran dimension conventions (``PBARL``/``PBEAML`` Figure 1; y up, z horizontal): BAR (D1
along z, D2 along y), ROD (radius), TUBE (outer, inner radius), BOX (D1 width along z, D2
height along y, D3 top/bottom wall, D4 side wall thickness), I (D1 height, D2/D3 bottom/top
flange width, D4 web, D5/D6 bottom/top flange thickness), T (D1 flange width, D2 height, D3
flange, D4 web thickness; flange on top), CHAN (D1 width, D2 height, D3 web, D4 flange
thickness; web at -z), L (D1 width, D2 height, D3 horizontal leg, D4 vertical leg thickness;
corner at -y, -z). Nastran puts the nodes on the centroid (``centroid`` = 0).

Abaqus conventions (*Abaqus Analysis User's Guide* "Beam cross-section library"; local 1 = y,
local 2 = z): RECT (a along 1, b along 2), CIRC (r), PIPE (r outer radius, t wall), BOX (a, b
outer sizes, wall thicknesses t1..t4 from the +1 side counter-clockwise), I (l: origin above the
bottom, h height along 2, b1/b2 bottom/top flange width, t1/t2 flange, t3 web thickness), L (a
leg along 1, b leg along 2, t1/t2 their thicknesses; origin at the outer corner). An origin off
the centroid becomes a beam offset.

>>> c = nastran_section("BAR", [2.0, 1.0])   # 2 wide (z), 1 high (y)
>>> round(c.A, 12), round(c.I1, 12), round(c.I2, 12), round(c.J, 4)
(2.0, 0.166666666667, 0.666666666667, 0.4578)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SectionConstants", "nastran_section", "abaqus_section", "arbitrary_section", "NASTRAN_SHAPES",
           "ABAQUS_SHAPES",
           "principal_axes"]


class SectionError(ValueError):
    """Dimensions that do not make the named shape (the readers add file, line and card)."""


@dataclass(frozen=True)
class SectionConstants:
    """Area (m^2), second moments about the centroid (m^4), torsion constant (m^4) and the
    centroid (y, z) relative to the section origin (m)."""

    A: float
    I1: float
    I2: float
    I12: float
    J: float
    centroid: tuple[float, float] = (0.0, 0.0)


def _rectangles(rects: list[tuple[float, float, float, float]], J: float) -> SectionConstants:
    """Union of non-overlapping rectangles (y centre, z centre, height along y, width along z)."""
    r = np.asarray(rects, dtype=float)
    y, z, h, w = r.T
    a = h * w
    A = float(a.sum())
    yc, zc = float((a * y).sum() / A), float((a * z).sum() / A)
    I1 = float((w * h**3 / 12 + a * (y - yc) ** 2).sum())
    I2 = float((h * w**3 / 12 + a * (z - zc) ** 2).sum())
    I12 = float((a * (y - yc) * (z - zc)).sum())
    return SectionConstants(A, I1, I2, I12, float(J), (yc, zc))


def _positive(name: str, dims, n: int) -> list[float]:
    d = [float(x) for x in dims]
    if len(d) != n:
        raise SectionError(f"{name} needs {n} dimensions, got {len(d)}")
    if not all(np.isfinite(x) and 0 < x < 1e60 for x in d):
        raise SectionError(f"{name} dimensions must be > 0 (and of a physical size), got {d}")
    return d


def _rect_torsion(a: float, b: float) -> float:
    a, b = max(a, b), min(a, b)
    return a * b**3 * (1 / 3 - 0.21 * (b / a) * (1 - b**4 / (12 * a**4)))


def _annulus(ro: float, ri: float) -> SectionConstants:
    I = np.pi * (ro**4 - ri**4) / 4
    return SectionConstants(np.pi * (ro**2 - ri**2), I, I, 0.0, 2 * I)


#: a box whose walls' open-section torsion sum(l t^3)/3 exceeds this share of Bredt's J is not a
#: thin-walled closed section (Bredt's J would be off by that share or more): refused
OPEN_BOX = 0.05


def _box(width: float, height: float, t_right: float, t_top: float, t_left: float,
         t_bottom: float, name: str) -> SectionConstants:
    """Rectangular tube, outer width (z) x height (y), wall thicknesses."""
    if t_left + t_right >= width or t_top + t_bottom >= height:
        raise SectionError(f"{name}: the walls are thicker than the box")
    hi = height - t_top - t_bottom
    rects = [(height / 2 - t_top / 2, 0.0, t_top, width), (-height / 2 + t_bottom / 2, 0.0, t_bottom, width),
             ((t_bottom - t_top) / 2, -width / 2 + t_left / 2, hi, t_left),
             ((t_bottom - t_top) / 2, width / 2 - t_right / 2, hi, t_right)]
    bm = width - (t_left + t_right) / 2  # midline sizes
    hm = height - (t_top + t_bottom) / 2
    J = 4 * (bm * hm) ** 2 / (bm / t_top + bm / t_bottom + hm / t_left + hm / t_right)
    j_open = (bm * (t_top**3 + t_bottom**3) + hm * (t_left**3 + t_right**3)) / 3
    if j_open > OPEN_BOX * J:
        raise SectionError(
            f"{name}: walls {t_right:g}, {t_top:g}, {t_left:g}, {t_bottom:g} make a box that twists as an open "
            f"section: Bredt's closed-section J = {J:.4g} is not {1 / OPEN_BOX:.0f} x the walls' own torsion "
            f"{j_open:.4g} - an open section's torsion needs warping and a shear centre off the centroid, "
            "which flexgage's beams do not have")
    return _rectangles(rects, J)  # centroid relative to the box centre (unequal walls move it)


def _i_shape(h: float, b_bot: float, b_top: float, tw: float, t_bot: float, t_top: float,
             y_bottom: float, name: str) -> SectionConstants:
    """I with its bottom edge at ``y_bottom``, symmetric about y."""
    hw = h - t_bot - t_top
    if hw <= 0 or tw >= min(b_bot, b_top):
        raise SectionError(f"{name}: flanges thicker than the height or web wider than a flange")
    rects = [(y_bottom + t_bot / 2, 0.0, t_bot, b_bot), (y_bottom + h - t_top / 2, 0.0, t_top, b_top),
             (y_bottom + t_bot + hw / 2, 0.0, hw, tw)]
    J = (b_bot * t_bot**3 + b_top * t_top**3 + (h - (t_bot + t_top) / 2) * tw**3) / 3
    return _rectangles(rects, J)


def _l_shape(width: float, height: float, t_h: float, t_v: float, name: str) -> SectionConstants:
    """L with its outer corner at the origin: a horizontal leg (along z, thickness t_h) and a
    vertical leg (along y, thickness t_v)."""
    if t_h >= height or t_v >= width:
        raise SectionError(f"{name}: a leg is thinner than the other leg's thickness")
    rects = [(t_h / 2, width / 2, t_h, width), (t_h + (height - t_h) / 2, t_v / 2, height - t_h, t_v)]
    J = ((width - t_v / 2) * t_h**3 + (height - t_h / 2) * t_v**3) / 3
    return _rectangles(rects, J)


def _centred(c: SectionConstants) -> SectionConstants:
    """The same section with its origin moved to the centroid."""
    return SectionConstants(c.A, c.I1, c.I2, c.I12, c.J)


def nastran_section(shape: str, dims) -> SectionConstants:
    """Section constants of a Nastran ``PBARL``/``PBEAML`` shape (dimensions in the deck's
    length unit; results in powers of it). The nodes lie on the centroid.

    Raises
    ------
    SectionError
        Unknown shape, wrong number of dimensions, dimensions that do not make the shape.
    """
    s = shape.upper()
    if s not in NASTRAN_SHAPES:
        raise SectionError(f"section type {shape!r} is not supported; use {', '.join(NASTRAN_SHAPES)}")
    d = _positive(s, dims, NASTRAN_SHAPES[s])
    if s == "ROD":
        return _annulus(d[0], 0.0)
    if s == "TUBE":
        if d[1] >= d[0]:
            raise SectionError("TUBE: inner radius must be below the outer radius")
        return _annulus(d[0], d[1])
    if s == "BAR":
        return SectionConstants(d[0] * d[1], d[0] * d[1] ** 3 / 12, d[1] * d[0] ** 3 / 12, 0.0,
                                _rect_torsion(d[0], d[1]))
    if s == "BOX":
        return _box(d[0], d[1], d[3], d[2], d[3], d[2], s)
    if s == "I":
        return _centred(_i_shape(d[0], d[1], d[2], d[3], d[4], d[5], 0.0, s))
    if s == "T":
        width, h, tf, tw = d
        if tf >= h or tw >= width:
            raise SectionError("T: flange thicker than the height or web wider than the flange")
        rects = [(h - tf / 2, 0.0, tf, width), ((h - tf) / 2, 0.0, h - tf, tw)]
        return _centred(_rectangles(rects, (width * tf**3 + (h - tf / 2) * tw**3) / 3))
    if s == "CHAN":
        width, h, tw, tf = d
        if 2 * tf >= h or tw >= width:
            raise SectionError("CHAN: flanges thicker than the height or web wider than the flanges")
        rects = [(tf / 2, width / 2, tf, width), (h - tf / 2, width / 2, tf, width),
                 (h / 2, tw / 2, h - 2 * tf, tw)]
        return _centred(_rectangles(rects, (2 * (width - tw / 2) * tf**3 + (h - tf) * tw**3) / 3))
    return _centred(_l_shape(d[0], d[1], d[2], d[3], s))  # L


def abaqus_section(shape: str, dims) -> SectionConstants:
    """Section constants of an Abaqus ``*BEAM SECTION`` shape, y = local 1, z = local 2; the
    centroid relative to the section origin (the beam's node line).

    Raises
    ------
    SectionError
        Unknown shape, wrong number of dimensions, dimensions that do not make the shape.
    """
    s = shape.upper()
    if s not in ABAQUS_SHAPES:
        raise SectionError(f"SECTION={shape} is not supported; use {', '.join(ABAQUS_SHAPES)}")
    d = _positive(s, dims, ABAQUS_SHAPES[s]) if s != "I" else _positive(s, dims[1:], 6)
    if s == "RECT":  # a along 1 (y), b along 2 (z)
        a, b = d
        return SectionConstants(a * b, b * a**3 / 12, a * b**3 / 12, 0.0, _rect_torsion(a, b))
    if s == "CIRC":
        return _annulus(d[0], 0.0)
    if s == "PIPE":
        if d[1] >= d[0]:
            raise SectionError("PIPE: wall thickness must be below the radius")
        return _annulus(d[0], d[0] - d[1])
    if s == "BOX":  # a along 1 (y), b along 2 (z); t1 at +1, then counter-clockwise
        a, b, t1, t2, t3, t4 = d
        return _box(b, a, t2, t1, t4, t3, s)  # width along z, height along y
    if s == "I":  # symmetric about the 2-axis: in our frame the web runs along z (local 2)
        l_off = float(dims[0])
        if not (np.isfinite(l_off) and abs(l_off) < 1e60):
            raise SectionError(f"I: the origin offset l = {l_off} is not a physical size")
        h, b1, b2, t1, t2, t3 = d
        c = _i_shape(h, b1, b2, t3, t1, t2, -l_off, s)  # built with the height along "y"
        return SectionConstants(c.A, c.I2, c.I1, c.I12, c.J, (c.centroid[1], c.centroid[0]))
    a, b, t1, t2 = d  # L: leg of length a along 1 (= y, thickness t1), leg b along 2 (= z, t2)
    return _l_shape(b, a, t2, t1, s)


def arbitrary_section(points, thickness) -> tuple[SectionConstants, bool]:
    """Abaqus' ``SECTION=ARBITRARY``: a thin-walled polyline of ``points`` (k + 1, 2) in (local
    1 = y, local 2 = z) with wall ``thickness`` (k,) per segment; closed when the last point is
    the first (one cell). Returns the constants (centroid relative to the origin) and whether
    the section is closed.

    Thin strips: A = sum l t; second moments of each strip about its centre,
    ``l t (l^2 u u^T + t^2 n n^T) / 12`` (u along, n across the strip), moved to the centroid;
    torsion: closed - Bredt, ``4 A_m^2 / sum(l / t)`` (A_m the area inside the midline; refused
    where the walls' own ``sum(l t^3) / 3`` exceeds :data:`OPEN_BOX` of it, as for BOX); open -
    ``sum(l t^3) / 3``.
    """
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    t = np.asarray(thickness, dtype=float).reshape(-1)
    if len(P) < 2 or len(t) != len(P) - 1:
        raise SectionError("ARBITRARY: needs at least one segment and one thickness per segment")
    if not (np.all(np.isfinite(P)) and np.all(np.abs(P) < 1e60)):
        raise SectionError("ARBITRARY: point coordinates must be finite (and of a physical size)")
    if not np.all((t > 0) & (t < 1e60)):
        raise SectionError(f"ARBITRARY: wall thicknesses must be > 0, got {t.tolist()}")
    d = np.diff(P, axis=0)
    ln = np.linalg.norm(d, axis=1)
    if not np.all(ln > 0):
        raise SectionError("ARBITRARY: a segment of zero length (two equal points in a row)")
    span = float(np.ptp(P, axis=0).max())
    closed = len(P) > 3 and float(np.linalg.norm(P[-1] - P[0])) <= 1e-9 * span
    u = d / ln[:, None]
    a = ln * t
    c = 0.5 * (P[1:] + P[:-1])
    A = float(a.sum())
    yc, zc = (a[:, None] * c).sum(axis=0) / A
    dy, dz = c[:, 0] - yc, c[:, 1] - zc
    own_yy = ln * t * (ln**2 * u[:, 0] ** 2 + t**2 * u[:, 1] ** 2) / 12
    own_zz = ln * t * (ln**2 * u[:, 1] ** 2 + t**2 * u[:, 0] ** 2) / 12
    own_yz = ln * t * (ln**2 - t**2) * u[:, 0] * u[:, 1] / 12
    I1 = float((own_yy + a * dy**2).sum())
    I2 = float((own_zz + a * dz**2).sum())
    I12 = float((own_yz + a * dy * dz).sum())
    j_open = float((ln * t**3).sum() / 3)
    if closed:
        Am = 0.5 * abs(float(np.sum(P[:-1, 0] * P[1:, 1] - P[1:, 0] * P[:-1, 1])))
        J = 4 * Am**2 / float((ln / t).sum())
        if j_open > OPEN_BOX * J:
            raise SectionError(f"ARBITRARY: a closed section that twists as an open one: Bredt's J = {J:.4g} is "
                               f"not {1 / OPEN_BOX:.0f} x the walls' own torsion {j_open:.4g} - its torsion needs "
                               "warping and a shear centre off the centroid, which flexgage's beams do not have")
    else:
        J = j_open
    return SectionConstants(A, I1, I2, I12, J, (float(yc), float(zc))), closed


#: Nastran PBARL/PBEAML shapes -> number of dimensions
NASTRAN_SHAPES = {"ROD": 1, "TUBE": 2, "BAR": 2, "BOX": 4, "I": 6, "T": 4, "CHAN": 4, "L": 4}
#: Abaqus *BEAM SECTION shapes -> number of dimensions
ABAQUS_SHAPES = {"RECT": 2, "CIRC": 1, "PIPE": 2, "BOX": 6, "I": 7, "L": 4}


def principal_axes(I1: float, I2: float, I12: float) -> tuple[float, float, float]:
    """Principal second moments ``(Ia, Ib)`` and the angle ``phi`` (rad) from the y axis to the
    principal axis of ``Ia`` = int (y')^2 dA, about x.

    >>> Ia, Ib, phi = principal_axes(2.0, 2.0, 1.0)
    >>> round(Ia, 12), round(Ib, 12), round(float(np.degrees(phi)), 6)
    (3.0, 1.0, 45.0)
    """
    S = np.array([[I1, I12], [I12, I2]], dtype=float)  # int [y z]^T [y z] dA
    s, Q = np.linalg.eigh(S)
    k = int(np.argmax(s))
    q = Q[:, k]
    phi = float(np.arctan2(q[1], q[0]))
    if phi > np.pi / 2:
        phi -= np.pi
    elif phi <= -np.pi / 2:
        phi += np.pi
    return float(s[k]), float(s[1 - k]), phi
