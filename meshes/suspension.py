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
"assumption", :mod:`meshes.suspension_parameters`). ``docs/suspension.md`` tabulates them. The
gmsh geometry is :mod:`meshes.suspension_gmsh`.

>>> from meshes.suspension import SuspensionParameters
>>> SuspensionParameters().loadbeam_thickness
7.6e-05
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import MeshError
from .mesh import Material, Mesh
from .suspension_gmsh import REGIONS, build_mesh
from .suspension_parameters import SuspensionParameters, _err, make_parameters

__all__ = [
    "REGIONS",
    "Dimple",
    "SliderBody",
    "Suspension",
    "SuspensionParameters",
    "make_parameters",
    "suspension",
    "suspension_from_mesh",
]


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
    mesh, extra = build_mesh(p)
    return _assemble(p, mesh, extra)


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
