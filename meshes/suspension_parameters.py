"""Parameters of the parametric head suspension (:func:`meshes.suspension.suspension`):
:class:`SuspensionParameters` (every dimension, thickness, material constant and stiffness
with its default, unit and source; ``docs/suspension.md`` tabulates them) and their
validation, :func:`make_parameters` (names, values and the geometric compatibility of a
combination, before anything is meshed).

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

from .errors import SuspensionParameterError

__all__ = ["SuspensionParameters", "make_parameters"]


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
