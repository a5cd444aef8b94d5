"""The parametric head suspension, meshed with gmsh.

A production-style three-piece suspension of a 3.5-inch disk drive: a base plate clamped at its
swage boss, a thin hinge (the preload spring) with a window, a tapered load beam with side
rails formed out of the sheet plane, and a gimbal flexure welded under the load beam tip whose
tongue carries the slider and bears on the load-beam dimple. The slider is a rigid body
(master node at its centre of mass); the read/write head sits at the slider's trailing edge on
the air-bearing surface, i.e. *below* the sheet, which is what makes torsion modes move the head
off track.

Model frame (docs/architecture.md): x from the swage-boss centre towards the slider, y lateral, z normal
to the sheet pointing away from the disk. The load beam, hinge and base plate lie in z = 0,
the rails rise to +z, the flexure lies in z = -``dimple_height`` (on the disk side) and the
slider hangs below the tongue.

Every dimension, thickness, material constant and stiffness is a named field of
:class:`SuspensionParameters` with its default, unit and source (most are typical published
ranges for 3.5-inch suspensions; where a value is only a reasoned choice the field says
"assumption"). ``docs/suspension.md`` tabulates them.

>>> from meshes.suspension import SuspensionParameters
>>> SuspensionParameters().loadbeam_thickness
7.6e-05
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import MeshError, SuspensionParameterError
from .mesh import Material, Mesh

__all__ = [
    "REGIONS",
    "Dimple",
    "SliderBody",
    "Suspension",
    "SuspensionParameters",
    "suspension",
]

#: Shell regions of the suspension mesh.
REGIONS: tuple[str, ...] = ("baseplate", "hinge", "loadbeam", "rails", "flexure", "tongue")


def _p(default: float, unit: str, doc: str, source: str = "assumption") -> Any:
    return field(default=default, metadata={"unit": unit, "doc": doc, "source": source})


_TYP = "typical 3.5-inch suspension (Hutchinson-type three-piece design), assumption within published ranges"


@dataclass(frozen=True)
class SuspensionParameters:
    """Named parameters of :func:`suspension` (SI units).

    Each field's ``metadata`` holds ``unit``, ``doc`` and ``source``;
    :meth:`table` lists them. x positions are measured from the swage-boss centre.
    """

    # --- base plate --------------------------------------------------------------------------
    baseplate_rear: float = _p(3.0e-3, "m", "base plate extent behind the swage-boss centre", _TYP)
    baseplate_front: float = _p(3.5e-3, "m", "base plate extent in front of the boss centre (hinge starts here)", _TYP)
    baseplate_width: float = _p(6.5e-3, "m", "base plate width", _TYP)
    baseplate_thickness: float = _p(
        0.20e-3, "m", "base plate thickness (base plate 150-250 um; load beam laminate neglected)", _TYP
    )
    boss_radius: float = _p(
        1.6e-3, "m", "radius of the clamped swage-boss land (0.125 in boss OD class)", _TYP
    )
    # --- hinge -------------------------------------------------------------------------------
    hinge_length: float = _p(1.2e-3, "m", "free hinge length between base plate and load beam", _TYP)
    hinge_width: float = _p(3.0e-3, "m", "hinge width", _TYP)
    hinge_thickness: float = _p(
        0.051e-3, "m", "hinge thickness (separate hinge piece, 2 mil)", _TYP
    )
    window_length: float = _p(0.9e-3, "m", "hinge window length (centred in the hinge)", _TYP)
    window_width: float = _p(2.0e-3, "m", "hinge window width (leaves two hinge legs)", _TYP)
    # --- load beam ---------------------------------------------------------------------------
    dimple_x: float = _p(
        14.5e-3, "m", "swage-boss centre to dimple (suspension length; 14.5 mm class)", _TYP
    )
    loadbeam_tip_overhang: float = _p(0.5e-3, "m", "load beam extent beyond the dimple", _TYP)
    loadbeam_root_width: float = _p(3.4e-3, "m", "load beam width at the hinge", _TYP)
    loadbeam_tip_width: float = _p(1.2e-3, "m", "load beam width at its tip", _TYP)
    loadbeam_thickness: float = _p(
        0.076e-3, "m", "load beam (and rail) thickness, 3 mil stainless", _TYP
    )
    rail_height: float = _p(0.30e-3, "m", "height of the formed side rails (towards +z)", _TYP)
    rail_start_offset: float = _p(0.3e-3, "m", "distance from the load beam root to the rail start", _TYP)
    rail_end_gap: float = _p(3.0e-3, "m", "distance from the rail end to the dimple", _TYP)
    rail_clearance: float = _p(
        0.80e-3, "m",
        "space above the load beam to the next arm/disk; a rail may not be taller (physical limit)",
        "assumption (disk pitch of a multi-platter 3.5-inch drive)",
    )
    # --- flexure / gimbal --------------------------------------------------------------------
    dimple_height: float = _p(
        0.05e-3, "m", "dimple height = offset of the flexure plane below the load beam", _TYP
    )
    flexure_thickness: float = _p(0.025e-3, "m", "flexure (and tongue) thickness, 1 mil (18-25 um range)", _TYP)
    flexure_width: float = _p(2.0e-3, "m", "outer width of the gimbal (outrigger to outrigger)", _TYP)
    flexure_body_length: float = _p(1.2e-3, "m", "length of the flexure body welded to the load beam", _TYP)
    outrigger_width: float = _p(0.2e-3, "m", "width of each gimbal outrigger arm", _TYP)
    opening_rear: float = _p(1.2e-3, "m", "dimple to the rear edge of the gimbal opening", _TYP)
    gimbal_front: float = _p(0.8e-3, "m", "dimple to the gimbal cross bar (where the tongue is attached)", _TYP)
    crossbar_width: float = _p(0.25e-3, "m", "width (along x) of the gimbal cross bar", _TYP)
    tongue_length: float = _p(1.2e-3, "m", "tongue length, from the cross bar back towards the base", _TYP)
    tongue_width: float = _p(0.8e-3, "m", "tongue width", _TYP)
    dimple_stiffness: float = _p(
        5.0e7, "N/m",
        "dimple contact stiffness (each translation; rotations free), stiff against the air bearing",
        "assumption (effectively rigid point contact)",
    )
    # --- slider and air bearing --------------------------------------------------------------
    slider_length: float = _p(1.25e-3, "m", "slider length (pico slider 1.25 x 1.0 x 0.3 mm)", "pico slider form factor")
    slider_width: float = _p(1.0e-3, "m", "slider width", "pico slider form factor")
    slider_thickness: float = _p(0.30e-3, "m", "slider thickness", "pico slider form factor")
    slider_density: float = _p(4250.0, "kg/m^3", "slider density (Al2O3-TiC)", "Al2O3-TiC ceramic")
    slider_x_offset: float = _p(0.0, "m", "slider centre relative to the dimple along x", "assumption")
    air_bearing_vertical: float = _p(
        1.0e6, "N/m", "air-bearing vertical stiffness (pico slider: 0.5-2 N/um)", "assumption (published range)"
    )
    air_bearing_pitch: float = _p(
        0.10, "N m/rad", "air-bearing pitch stiffness (about y)", "assumption (~ k_z L^2/12)"
    )
    air_bearing_roll: float = _p(
        0.05, "N m/rad", "air-bearing roll stiffness (about x)", "assumption (~ k_z W^2/12, lower)"
    )
    # --- actuator ----------------------------------------------------------------------------
    pivot_distance: float = _p(
        31.0e-3, "m", "actuator pivot behind the swage-boss centre (pivot-to-head ~ 46 mm)",
        "assumption (3.5-inch drive geometry)",
    )
    # --- material ----------------------------------------------------------------------------
    youngs_modulus: float = _p(193e9, "Pa", "Young's modulus (AISI 304 stainless)", "AISI 304 handbook value")
    poisson_ratio: float = _p(0.29, "-", "Poisson's ratio", "AISI 304 handbook value")
    density: float = _p(8000.0, "kg/m^3", "density", "AISI 304 handbook value")
    # --- mesh --------------------------------------------------------------------------------
    element_size: float = _p(0.25e-3, "m", "target element size away from hinge and gimbal", "assumption")
    hinge_element_size: float = _p(
        0.10e-3, "m", "element size in the hinge (~ gage size, Oldham et al. sec. 4)", "Oldham et al. 2003"
    )
    flexure_element_size: float = _p(0.075e-3, "m", "element size in the flexure and tongue", "assumption")
    mesh_refinement: float = _p(1.0, "-", "divides every element size (2 = twice as fine)", "assumption")

    @classmethod
    def table(cls) -> list[dict[str, Any]]:
        """Rows ``{name, default, unit, doc, source}`` for documentation.

        >>> rows = SuspensionParameters.table()
        >>> rows[0]["name"], rows[0]["unit"]
        ('baseplate_rear', 'm')
        """
        return [
            {"name": f.name, "default": f.default, **f.metadata} for f in dataclasses.fields(cls)
        ]

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


@dataclass
class SliderBody:
    """The slider as a rigid body.

    ``master`` is the node at the centre of mass ``center`` (m); ``nodes`` the tongue nodes
    bonded to it (the rigid-body slaves); ``mass`` kg; ``inertia`` (3, 3) kg m^2 about the
    centre of mass in the model frame (a homogeneous box).
    """

    master: int
    nodes: np.ndarray
    mass: float
    inertia: np.ndarray
    center: np.ndarray


@dataclass
class Dimple:
    """Dimple contact between ``loadbeam_node`` and ``tongue_node`` (translations coupled by
    ``stiffness`` N/m, rotations free)."""

    loadbeam_node: int
    tongue_node: int
    stiffness: float


@dataclass
class Suspension:
    """A parametric suspension: mesh plus everything :func:`fem.suspension_model` needs.

    Attributes
    ----------
    mesh : Mesh
        Regions :data:`REGIONS`; node sets ``clamp``, ``dimple_loadbeam``, ``dimple_tongue``,
        ``slider_master``, ``slider_bond``, ``weld_loadbeam``, ``weld_flexure`` (the weld sets
        are index-aligned pairs).
    thickness : dict[str, float]
        Shell thickness per region, m.
    material : Material
        Sheet material (all regions).
    head_point : (3,) array
        Read/write head (trailing edge of the slider, on the air-bearing surface), m.
    pivot : (3,) array
        Actuator pivot, m.
    slider : SliderBody
    air_bearing : (6,) array
        Stiffness of the slider master to ground per DOF (ux, uy, uz, rx, ry, rz):
        vertical N/m at uz, roll N m/rad at rx, pitch N m/rad at ry, zero elsewhere.
    dimple : Dimple
    welds : (w, 2) int array
        (load-beam node, flexure node) pairs joined rigidly (laser welds).
    parameters : SuspensionParameters
    """

    mesh: Mesh
    thickness: dict[str, float]
    material: Material
    head_point: np.ndarray
    pivot: np.ndarray
    slider: SliderBody
    air_bearing: np.ndarray
    dimple: Dimple
    welds: np.ndarray
    parameters: SuspensionParameters


# ------------------------------------------------------------------------------------------
# parameter checks
# ------------------------------------------------------------------------------------------

def _err(name: str, msg: str) -> SuspensionParameterError:
    return SuspensionParameterError(f"suspension parameter {name!r}: {msg}")


def make_parameters(**params: Any) -> SuspensionParameters:
    """Validated :class:`SuspensionParameters` from keyword arguments (SI units).

    Raises
    ------
    SuspensionParameterError
        Unknown name, non-finite or non-positive value, or a combination that cannot be built;
        the message names the parameter.

    >>> make_parameters(hinge_thickness=-1e-5)
    Traceback (most recent call last):
    ...
    meshes.errors.SuspensionParameterError: suspension parameter 'hinge_thickness': must be positive, got -1e-05 m
    """
    names = {f.name: f for f in dataclasses.fields(SuspensionParameters)}
    for key in params:
        if key not in names:
            close = difflib.get_close_matches(key, names, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise _err(key, f"unknown parameter{hint}")
    values: dict[str, float] = {}
    for key, value in params.items():
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise _err(key, f"must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise _err(key, f"must be finite, got {value}")
        values[key] = value
    p = SuspensionParameters(**values)
    for name, f in names.items():
        v = getattr(p, name)
        if name in ("slider_x_offset",):
            continue
        if name == "poisson_ratio":
            if not -1.0 < v < 0.5:
                raise _err(name, f"must lie in (-1, 0.5), got {v}")
            continue
        if not v > 0:
            raise _err(name, f"must be positive, got {v:g} {f.metadata['unit']}")
    _check_geometry(p)
    return p


def _width_at(p: SuspensionParameters, x: float) -> float:
    x0 = p.baseplate_front + p.hinge_length
    x1 = p.dimple_x + p.loadbeam_tip_overhang
    s = (x - x0) / (x1 - x0)
    return p.loadbeam_root_width + s * (p.loadbeam_tip_width - p.loadbeam_root_width)


def _check_geometry(p: SuspensionParameters) -> None:
    if p.boss_radius >= min(p.baseplate_rear, p.baseplate_front, p.baseplate_width / 2):
        raise _err("boss_radius", f"{p.boss_radius:g} m does not fit inside the base plate")
    if p.hinge_width > p.baseplate_width:
        raise _err("hinge_width", f"{p.hinge_width:g} m is wider than the base plate ({p.baseplate_width:g} m)")
    if p.window_width >= p.hinge_width:
        raise _err("window_width", f"{p.window_width:g} m is not narrower than the hinge ({p.hinge_width:g} m)")
    if p.window_length >= p.hinge_length:
        raise _err("window_length", f"{p.window_length:g} m is not shorter than the hinge ({p.hinge_length:g} m)")
    x0 = p.baseplate_front + p.hinge_length
    x_rs = x0 + p.rail_start_offset
    x_re = p.dimple_x - p.rail_end_gap
    if x_re <= x_rs:
        raise _err("rail_end_gap", f"rails would end (x = {x_re:g} m) before they start (x = {x_rs:g} m)")
    if p.rail_height + p.loadbeam_thickness > p.rail_clearance:
        raise _err(
            "rail_height",
            f"{p.rail_height:g} m is taller than physical: rail plus sheet must fit the "
            f"rail_clearance of {p.rail_clearance:g} m",
        )
    if p.rail_height > 0.5 * p.loadbeam_root_width:
        raise _err("rail_height", f"{p.rail_height:g} m exceeds half the load beam root width; it cannot be formed")
    if p.slider_length / 2 <= abs(p.slider_x_offset):
        raise _err("slider_x_offset", "the dimple must bear on the slider footprint")
    if 2 * p.outrigger_width >= p.flexure_width:
        raise _err("outrigger_width", "two outriggers are wider than the flexure")
    inner = p.flexure_width - 2 * p.outrigger_width
    if p.tongue_width >= inner:
        raise _err("tongue_width", f"{p.tongue_width:g} m does not fit between the outriggers ({inner:g} m)")
    if p.tongue_length <= p.gimbal_front:
        raise _err("tongue_length", "the tongue must reach back past the dimple (tongue_length > gimbal_front)")
    if p.tongue_length >= p.gimbal_front + p.opening_rear:
        raise _err("tongue_length", "the tongue would touch the rear of the gimbal opening")
    x_body0 = p.dimple_x - p.opening_rear - p.flexure_body_length
    if x_body0 <= x0:
        raise _err("flexure_body_length", "the flexure body would reach back past the hinge")
    for x_w, y_w in _weld_points(p):
        if abs(y_w) >= 0.5 * _width_at(p, x_w) - 0.05e-3:
            raise _err("flexure_width", "the weld spots would fall outside the load beam")
    if p.loadbeam_tip_width <= p.tongue_width / 2:
        raise _err("loadbeam_tip_width", "the load beam tip is too narrow to carry the dimple")
    # element count guard (about 1.2 cells per h^2 of area)
    area = (
        (p.baseplate_rear + p.baseplate_front) * p.baseplate_width
        + p.hinge_length * p.hinge_width
        + (p.dimple_x - x0) * (p.loadbeam_root_width + p.loadbeam_tip_width) / 2
    )
    h = min(p.element_size, p.hinge_element_size, p.flexure_element_size) / p.mesh_refinement
    if area / h**2 > 4e6:
        raise _err("element_size", f"element size {h:g} m would give more than 4 million cells")
    if max(p.element_size, p.hinge_element_size) / p.mesh_refinement > p.hinge_length:
        raise _err("hinge_element_size", "elements larger than the hinge cannot resolve it")


def _weld_points(p: SuspensionParameters) -> list[tuple[float, float]]:
    x_body1 = p.dimple_x - p.opening_rear
    L = p.flexure_body_length
    return [
        (x_body1 - L / 3, -p.flexure_width / 4),
        (x_body1 - L / 3, p.flexure_width / 4),
        (x_body1 - 5 * L / 6, 0.0),
    ]


# ------------------------------------------------------------------------------------------
# geometry and mesh
# ------------------------------------------------------------------------------------------

def suspension(**params: Any) -> Suspension:
    """Build and mesh the parametric suspension.

    Parameters
    ----------
    **params
        Any field of :class:`SuspensionParameters` (SI units); the rest keep their defaults.

    Returns
    -------
    Suspension

    Raises
    ------
    SuspensionParameterError
        For an unknown or impossible parameter (the message names it).

    Examples
    --------
    >>> s = suspension(element_size=0.5e-3, hinge_element_size=0.25e-3,
    ...                flexure_element_size=0.15e-3)
    >>> sorted(s.mesh.regions) == sorted(REGIONS)
    True
    >>> s.thickness["hinge"]
    5.1e-05
    """
    p = make_parameters(**params)
    mesh, extra = _build_mesh(p)
    return _assemble(p, mesh, extra)


def _build_mesh(p: SuspensionParameters) -> tuple[Mesh, dict[str, Any]]:
    import gmsh

    mm = 1e3  # geometry is built in millimetres (better conditioned for OCC tolerances)
    own = not gmsh.isInitialized()
    if own:
        from .gmsh_init import initialize

        initialize(gmsh)  # keeps the signal handlers
    gmsh.option.setNumber("General.Terminal", 0)
    name = f"flexgage_suspension_{id(p)}"
    gmsh.model.add(name)
    try:
        return _gmsh_geometry(gmsh, p, mm)
    finally:
        gmsh.model.remove()
        if own:
            gmsh.finalize()


def _gmsh_geometry(gmsh: Any, p: SuspensionParameters, mm: float) -> tuple[Mesh, dict[str, Any]]:
    occ = gmsh.model.occ
    P = {k: v * mm for k, v in p.to_dict().items() if k not in ("youngs_modulus", "poisson_ratio",
                                                                  "density", "slider_density",
                                                                  "dimple_stiffness",
                                                                  "air_bearing_vertical",
                                                                  "air_bearing_pitch",
                                                                  "air_bearing_roll",
                                                                  "mesh_refinement")}
    xd = P["dimple_x"]
    x_bp1 = P["baseplate_front"]
    x0 = x_bp1 + P["hinge_length"]
    x_tip = xd + P["loadbeam_tip_overhang"]
    x_rs = x0 + P["rail_start_offset"]
    x_re = xd - P["rail_end_gap"]
    zf = -P["dimple_height"]

    def w(x: float) -> float:
        return _width_at(p, x / mm) * mm

    # base plate with the clamped boss land
    bp = occ.addRectangle(-P["baseplate_rear"], -P["baseplate_width"] / 2, 0,
                          P["baseplate_rear"] + x_bp1, P["baseplate_width"])
    boss = occ.addDisk(0, 0, 0, P["boss_radius"], P["boss_radius"])
    # hinge with window
    hw = P["hinge_width"]
    hinge = occ.addRectangle(x_bp1, -hw / 2, 0, P["hinge_length"], hw)
    wx0 = x_bp1 + (P["hinge_length"] - P["window_length"]) / 2
    window = occ.addRectangle(wx0, -P["window_width"] / 2, 0, P["window_length"], P["window_width"])
    hinge_cut, _ = occ.cut([(2, hinge)], [(2, window)])
    # tapered load beam, outline split where the rails start and end
    xs = [x0, x_rs, x_re, x_tip]
    lower = [occ.addPoint(x, -w(x) / 2, 0) for x in xs]
    upper = [occ.addPoint(x, w(x) / 2, 0) for x in xs]
    ring = lower + upper[::-1]
    lines = [occ.addLine(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
    loop = occ.addCurveLoop(lines)
    lb = occ.addPlaneSurface([loop])
    rail_base = [lines[1], lines[5]]
    rails = []
    for ln in rail_base:
        out = occ.extrude([(1, ln)], 0, 0, P["rail_height"])
        rails += [t for (d, t) in out if d == 2]
    # flexure (z = -dimple_height): frame with opening, and the tongue
    fw = P["flexure_width"]
    x_open0 = xd - P["opening_rear"]
    x_open1 = xd + P["gimbal_front"]
    x_f0 = x_open0 - P["flexure_body_length"]
    x_f1 = x_open1 + P["crossbar_width"]
    outer = occ.addRectangle(x_f0, -fw / 2, zf, x_f1 - x_f0, fw)
    inner_w = fw - 2 * P["outrigger_width"]
    opening = occ.addRectangle(x_open0, -inner_w / 2, zf, x_open1 - x_open0, inner_w)
    frame, _ = occ.cut([(2, outer)], [(2, opening)])
    tw = P["tongue_width"]
    tongue = occ.addRectangle(x_open1 - P["tongue_length"], -tw / 2, zf, P["tongue_length"], tw)

    sheet_in = [(2, bp), (2, boss)] + hinge_cut + [(2, lb)] + [(2, r) for r in rails]
    flex_in = frame + [(2, tongue)]
    out, out_map = occ.fragment(sheet_in + flex_in, [])
    occ.synchronize()

    def children(dimtags: list[tuple[int, int]]) -> set[int]:
        tags: set[int] = set()
        for dt in dimtags:
            tags |= {t for (d, t) in out_map[(sheet_in + flex_in).index(dt)] if d == 2}
        return tags

    s_boss = children([(2, boss)])
    s_bp = children([(2, bp)]) | s_boss
    s_bp_only = s_bp - s_boss
    s_hinge = children(hinge_cut)
    s_lb = children([(2, lb)])
    s_rails = children([(2, r) for r in rails])
    s_tongue = children([(2, tongue)])
    s_flex = children(frame) - s_tongue
    region_surfs = {
        "baseplate": s_bp_only | s_boss,
        "hinge": s_hinge - s_bp,
        "loadbeam": s_lb - s_hinge - s_bp,
        "rails": s_rails,
        "flexure": s_flex,
        "tongue": s_tongue,
    }

    # points to embed: dimple (load beam and tongue), welds (load beam and flexure)
    def embed(x: float, y: float, z: float, surfs: set[int]) -> int:
        pt = occ.addPoint(x, y, z)
        occ.synchronize()
        host = None
        for s in surfs:
            xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(2, s)
            if xmin - 1e-9 <= x <= xmax + 1e-9 and ymin - 1e-9 <= y <= ymax + 1e-9 and abs(z - zmin) < 1e-6:
                if gmsh.model.isInside(2, s, [x, y, z]):
                    host = s
                    break
        if host is None:
            raise _err("dimple_x", f"internal point ({x:g}, {y:g}, {z:g}) mm lies on no surface")
        gmsh.model.mesh.embed(0, [pt], 2, host)
        return pt

    dimple_lb = embed(xd, 0.0, 0.0, region_surfs["loadbeam"])
    dimple_tg = embed(xd, 0.0, zf, region_surfs["tongue"])
    welds = []
    for xw, yw in _weld_points(p):
        a = embed(xw * mm, yw * mm, 0.0, region_surfs["loadbeam"])
        b = embed(xw * mm, yw * mm, zf, region_surfs["flexure"])
        welds.append((a, b))

    # element sizes per surface boundary point: coarse first, fine regions override
    r = p.mesh_refinement
    h = P["element_size"] / r
    h_hinge = P["hinge_element_size"] / r
    h_flex = P["flexure_element_size"] / r
    gmsh.option.setNumber("Mesh.MeshSizeMax", h)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.2 * min(h_hinge, h_flex))
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 1)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)

    def pts(surfs: set[int]) -> list[tuple[int, int]]:
        return gmsh.model.getBoundary([(2, s) for s in surfs], combined=False, oriented=False,
                                      recursive=True)

    gmsh.model.mesh.setSize(gmsh.model.getEntities(0), h)
    gmsh.model.mesh.setSize(pts(region_surfs["rails"]), min(h, P["rail_height"] / (2 * r)))
    gmsh.model.mesh.setSize(pts(region_surfs["hinge"]), h_hinge)
    flex_pts = pts(region_surfs["flexure"] | region_surfs["tongue"])
    gmsh.model.mesh.setSize(flex_pts, h_flex)
    gmsh.model.mesh.setSize([(0, dimple_tg)] + [(0, b) for _, b in welds], h_flex)
    gmsh.model.mesh.setSize([(0, dimple_lb)] + [(0, a) for a, _ in welds], min(h, 2 * h_flex))
    gmsh.option.setNumber("Mesh.Algorithm", 8)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)
    gmsh.option.setNumber("Mesh.Smoothing", 5)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.mesh.generate(2)

    # ---- extract ----------------------------------------------------------------------------
    tags, coords, _ = gmsh.model.mesh.getNodes()
    coords = coords.reshape(-1, 3) / mm
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags] = np.arange(len(tags))
    cells: dict[str, list[np.ndarray]] = {"tri3": [], "quad4": []}
    region_rows: dict[str, dict[str, list[np.ndarray]]] = {k: {"tri3": [], "quad4": []} for k in REGIONS}
    counts = {"tri3": 0, "quad4": 0}
    for reg in REGIONS:
        for s in sorted(region_surfs[reg]):
            etypes, _, enodes = gmsh.model.mesh.getElements(2, s)
            for et, en in zip(etypes, enodes):
                kind = {2: "tri3", 3: "quad4"}.get(int(et))
                if kind is None:
                    raise _err("element_size", f"gmsh produced unexpected element type {et}")
                conn = index[np.asarray(en, dtype=np.int64).reshape(-1, 3 if kind == "tri3" else 4)]
                cells[kind].append(conn)
                region_rows[reg][kind].append(np.arange(counts[kind], counts[kind] + len(conn)))
                counts[kind] += len(conn)

    def node_of(pt: int) -> int:
        t, _, _ = gmsh.model.mesh.getNodes(0, pt)
        return int(index[int(t[0])])

    clamp = set()
    for s in s_boss:
        t, _, _ = gmsh.model.mesh.getNodes(2, s, includeBoundary=True)
        clamp |= set(index[t.astype(np.int64)].tolist())
    extra = {
        "dimple_loadbeam": node_of(dimple_lb),
        "dimple_tongue": node_of(dimple_tg),
        "welds": [(node_of(a), node_of(b)) for a, b in welds],
        "clamp": np.array(sorted(clamp), dtype=np.int64),
    }
    conn_all = {k: (np.vstack(v) if v else np.zeros((0, 3 if k == "tri3" else 4), np.int64)) for k, v in cells.items()}
    regions = {
        reg: {k: np.concatenate(v) for k, v in rows.items() if v} for reg, rows in region_rows.items()
    }
    return _compact(coords, conn_all, regions, extra)


def _compact(coords, conn_all, regions, extra):
    used = np.zeros(len(coords), bool)
    for c in conn_all.values():
        used[c.ravel()] = True
    new = np.cumsum(used) - 1
    coords = coords[used]
    conn_all = {k: new[c] for k, c in conn_all.items()}
    extra = dict(extra)
    extra["dimple_loadbeam"] = int(new[extra["dimple_loadbeam"]])
    extra["dimple_tongue"] = int(new[extra["dimple_tongue"]])
    extra["welds"] = [(int(new[a]), int(new[b])) for a, b in extra["welds"]]
    extra["clamp"] = new[extra["clamp"]]
    # orient normals: flat cells +z; rails inwards (consistent with the fold: a sheet with
    # normal +z whose edge is folded up to +z has its normal pointing to the centre line)
    for kind, conn in conn_all.items():
        x = coords[conn]
        n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        c = x.mean(axis=1)
        flat = np.abs(n[:, 2]) > 0.5 * np.linalg.norm(n, axis=1)
        want = np.where(flat, np.sign(n[:, 2]), -np.sign(n[:, 1]) * np.sign(c[:, 1]))
        flip = want < 0
        conn[flip] = conn[flip][:, ::-1]
    mesh = Mesh(nodes=coords, cells=conn_all, regions=regions, source="suspension()")
    nt = len(conn_all["tri3"])
    mesh.cell_ids = {"tri3": np.arange(1, nt + 1), "quad4": np.arange(nt + 1, nt + 1 + len(conn_all["quad4"]))}
    return mesh, extra


def _assemble(p: SuspensionParameters, mesh: Mesh, extra: dict[str, Any]) -> Suspension:
    """Add the slider node, node sets and the discrete data to a suspension mesh."""
    zf = -p.dimple_height
    xs = p.dimple_x + p.slider_x_offset
    center = np.array([xs, 0.0, zf - p.slider_thickness / 2])
    if "slider_master" in extra:
        master = int(extra["slider_master"])
    else:
        master = mesh.n_nodes
        mesh.nodes = np.vstack([mesh.nodes, center])
        mesh.node_ids = np.arange(1, mesh.n_nodes + 1)
        mesh.cells["vertex"] = np.array([[master]], dtype=np.int64)
        nv = sum(len(c) for k, c in mesh.cells.items() if k != "vertex")
        mesh.cell_ids["vertex"] = np.array([nv + 1])
    tongue_nodes = np.unique(np.concatenate([mesh.cells[k][i].ravel() for k, i in mesh.regions["tongue"].items()]))
    xt = mesh.nodes[tongue_nodes]
    inside = (np.abs(xt[:, 0] - xs) <= p.slider_length / 2 + 1e-12) & (np.abs(xt[:, 1]) <= p.slider_width / 2 + 1e-12)
    bond = tongue_nodes[inside]
    if len(bond) < 3:
        raise _err("slider_length", "fewer than 3 tongue nodes lie under the slider; refine the flexure mesh")
    welds = np.array(extra["welds"], dtype=np.int64).reshape(-1, 2)
    mesh.node_sets.update({
        "clamp": np.asarray(extra["clamp"], dtype=np.int64),
        "dimple_loadbeam": np.array([extra["dimple_loadbeam"]]),
        "dimple_tongue": np.array([extra["dimple_tongue"]]),
        "slider_master": np.array([master]),
        "slider_bond": bond,
        "weld_loadbeam": welds[:, 0].copy(),
        "weld_flexure": welds[:, 1].copy(),
    })
    mass = p.slider_density * p.slider_length * p.slider_width * p.slider_thickness
    L, W, T = p.slider_length, p.slider_width, p.slider_thickness
    inertia = mass / 12.0 * np.diag([W**2 + T**2, L**2 + T**2, L**2 + W**2])
    head = np.array([xs + L / 2, 0.0, zf - T])
    thickness = {
        "baseplate": p.baseplate_thickness,
        "hinge": p.hinge_thickness,
        "loadbeam": p.loadbeam_thickness,
        "rails": p.loadbeam_thickness,
        "flexure": p.flexure_thickness,
        "tongue": p.flexure_thickness,
    }
    mesh.info.setdefault("generator", "meshes.suspension")
    return Suspension(
        mesh=mesh,
        thickness=thickness,
        material=Material("AISI304", p.youngs_modulus, p.poisson_ratio, p.density),
        head_point=head,
        pivot=np.array([-p.pivot_distance, 0.0, 0.0]),
        slider=SliderBody(master=master, nodes=bond, mass=mass, inertia=inertia, center=center),
        air_bearing=np.array([0.0, 0.0, p.air_bearing_vertical, p.air_bearing_roll, p.air_bearing_pitch, 0.0]),
        dimple=Dimple(int(extra["dimple_loadbeam"]), int(extra["dimple_tongue"]), p.dimple_stiffness),
        welds=welds,
        parameters=p,
    )


def suspension_from_mesh(mesh: Mesh, parameters: SuspensionParameters) -> Suspension:
    """The :class:`Suspension` of a mesh that :func:`suspension` built (e.g. one stored and
    read back), from its node sets and its parameters; ``mesh`` is not modified.

    Parameters
    ----------
    mesh : Mesh
        Carries the node sets of :class:`Suspension` (``clamp``, ``dimple_loadbeam``,
        ``dimple_tongue``, ``slider_master``, the index-aligned ``weld_loadbeam`` /
        ``weld_flexure``) and the slider node.
    parameters : SuspensionParameters
        The parameters it was built with.

    Returns
    -------
    Suspension
        Equal to the original: the slider bond, masses, thicknesses and discrete data are
        recomputed by the same code as :func:`suspension`.

    Examples
    --------
    >>> from meshes import default_suspension
    >>> s = default_suspension()
    >>> t = suspension_from_mesh(s.mesh, s.parameters)
    >>> bool(np.array_equal(t.welds, s.welds)), t.slider.master == s.slider.master
    (True, True)
    """
    ns = mesh.node_sets
    missing = [k for k in ("clamp", "dimple_loadbeam", "dimple_tongue", "slider_master",
                           "weld_loadbeam", "weld_flexure") if k not in ns]
    if missing:
        raise MeshError(f"{mesh.source}: not a suspension mesh (node sets {missing} missing)")
    extra = {
        "clamp": np.asarray(ns["clamp"], dtype=np.int64),
        "dimple_loadbeam": int(ns["dimple_loadbeam"][0]),
        "dimple_tongue": int(ns["dimple_tongue"][0]),
        "welds": np.column_stack([ns["weld_loadbeam"], ns["weld_flexure"]]).astype(np.int64),
        "slider_master": int(ns["slider_master"][0]),
    }
    copy = dataclasses.replace(mesh, node_sets=dict(ns), info=dict(mesh.info))
    return _assemble(parameters, copy, extra)


def _signature() -> Any:
    import inspect

    return inspect.Signature([
        inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default, annotation=float)
        for f in dataclasses.fields(SuspensionParameters)
    ], return_annotation="Suspension")


suspension.__signature__ = _signature()  # type: ignore[attr-defined]
