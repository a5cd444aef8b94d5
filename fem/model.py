"""The structural model: a mesh plus sections, materials, discrete elements and supports.

All quantities in SI units (m, kg, s, Pa, rad). Node references are 0-based indices into
``mesh.nodes``. DOF numbering per node: 0-2 translations ux, uy, uz; 3-5 rotations rx, ry, rz.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from meshes import Material, Mesh

__all__ = [
    "BeamSection",
    "DofSpring",
    "Interpolation",
    "LinearConstraint",
    "MassMatrix",
    "Material",
    "Model",
    "PointMass",
    "RigidBody",
    "ShellSection",
    "Spring",
    "Support",
]


@dataclass
class ShellSection:
    """Homogeneous shell section of one material.

    ``thickness`` m, ``offset`` m (the mid-surface lies at ``node + offset * normal``; Nastran
    ZOFFS, Abaqus ``-OFFSET * t``), ``bending_ratio`` (factor on the bending rigidity ``D``:
    Nastran's 12I/T^3 times E(MID2)/E(MID1)), ``nsm`` kg/m^2 non-structural mass (translational).
    ``thickness``, ``offset`` and ``bending_ratio`` may be (n,) arrays over the region's shell
    cells in :meth:`Mesh.shell_region_index` order (per-element values: corner thicknesses,
    element offsets).
    """

    thickness: float | np.ndarray
    material: Material
    offset: float | np.ndarray = 0.0
    bending_ratio: float | np.ndarray = 1.0
    nsm: float = 0.0


@dataclass
class BeamSection:
    """3-D beam section.

    ``A`` m^2, ``Iy = int z'^2 dA``/``Iz = int y'^2 dA`` m^4 about the local y/z axes (``Iz``
    bends in the x'-y' plane), ``Iyz = int y' z' dA`` (bending about the principal axes),
    ``J`` m^4 torsion constant, ``orientation`` a vector (model frame) in the local x-y plane
    fixing the local y axis, ``nsm`` kg/m non-structural mass. ``offset_a``/``offset_b`` (m,
    model frame): the beam's ends lie at ``node + offset``, tied to the nodes by rigid arms.
    ``orientation`` and the offsets may be (n, 3) arrays over the region's line2 cells (in
    the region's row order). ``Iy = Iz = 0`` makes a rod (axial and torsion only).
    ``shear_y``/``shear_z`` m^2: shear areas ``k A`` for shear along local y (bending with
    ``Iz``) and z (with ``Iy``) - a shear-flexible (Timoshenko) beam; 0 = rigid in shear
    (Euler-Bernoulli); not with ``Iyz``. ``lumped_polar`` (bool or (n,) bool): the lumped
    mass also carries the polar inertia ``rho (Iy + Iz) L / 2`` at each end (Nastran CBEAM).
    """

    material: Material
    A: float
    Iy: float
    Iz: float
    J: float
    orientation: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 1.0)
    Iyz: float = 0.0
    nsm: float = 0.0
    offset_a: np.ndarray | None = None
    offset_b: np.ndarray | None = None
    shear_y: float = 0.0
    shear_z: float = 0.0
    lumped_polar: bool | np.ndarray = False


@dataclass
class PointMass:
    """Point mass ``mass`` (kg) rigidly attached to ``node``, its centre at ``node + offset``
    (m), with rotary inertia ``inertia`` (3, 3) kg m^2 about its centre, model frame (without
    an offset: about the node)."""

    node: int
    mass: float
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class MassMatrix:
    """A symmetric (6, 6) mass matrix (kg, kg m, kg m^2) on the six DOFs of ``node``, model
    frame (Nastran CONM1)."""

    node: int
    matrix: np.ndarray


@dataclass
class Spring:
    """Linear spring between ``node_a`` and ``node_b`` (None: to ground).

    ``stiffness`` (6,) per DOF in the model frame: N/m for translations, N m/rad for rotations.
    """

    node_a: int
    node_b: int | None
    stiffness: np.ndarray


@dataclass
class DofSpring:
    """A spring on a linear combination of nodal DOFs: energy ``1/2 k (sum_i c_i . u_i)^2``.

    ``stiffness`` k (N/m, or N m/rad when the combination is a rotation), ``nodes`` (n,),
    ``coefficients`` (n, 6) on each node's ux uy uz rx ry rz in the model frame (Nastran CELAS in
    a node's output frame, CBUSH axes with their rigid arms).
    """

    stiffness: float
    nodes: np.ndarray
    coefficients: np.ndarray


@dataclass
class RigidBody:
    """Rigid body by master-slave elimination: the slave nodes follow ``master`` rigidly
    (small rotations) in the DOFs ``dofs`` of their node frames (all 6 by default; Nastran
    RBE2 CM). Bodies may chain (a master that is another body's slave)."""

    master: int
    slaves: np.ndarray
    dofs: tuple[int, ...] = (0, 1, 2, 3, 4, 5)


@dataclass
class Interpolation:
    """The motion of ``reference`` as the weighted least-squares rigid-body fit of the
    translations of ``nodes`` (Nastran RBE3, Abaqus distributing coupling).

    ``ref_dofs`` (subset of 0..5, reference node frame) become dependent; ``weights`` (n,);
    ``components`` (n, 3) bool: which translations (node frames) of each node enter the fit.
    """

    reference: int
    ref_dofs: tuple[int, ...]
    nodes: np.ndarray
    weights: np.ndarray
    components: np.ndarray
    where: str = ""


@dataclass
class LinearConstraint:
    """``u[dependent] = sum_k c_k u[term_k]``: DOFs as (node, dof 0..5) in the node frames
    (Nastran MPC, Abaqus *EQUATION)."""

    dependent: tuple[int, int]
    terms: list[tuple[int, int, float]]
    where: str = ""


@dataclass
class Support:
    """Fixed (zero) DOFs ``dofs`` (subset of 0..5, node frames) on ``nodes``."""

    nodes: np.ndarray
    dofs: tuple[int, ...] = (0, 1, 2, 3, 4, 5)


@dataclass
class Model:
    """A complete structural model.

    Attributes
    ----------
    mesh : Mesh
        Geometry (SI units).
    shell_sections : dict[str, ShellSection]
        Region name -> section for the region's tri3/quad4 cells. Every shell cell must be
        covered exactly once.
    beam_sections : dict[str, BeamSection]
        Region name -> section for the region's line2 cells.
    point_masses, mass_matrices, springs, dof_springs, rigid_bodies, interpolations,
    constraints, supports : lists of the discrete items above.
    mass : ``"consistent"`` or ``"lumped"``
        Element mass matrices of shells and beams: consistent, or lumped (translational mass
        only, by row sums over the element's nodes; Nastran's default COUPMASS).
    node_frames : (N, 3, 3) array or None
        Per node, the rotation whose columns are the node's output axes in the model frame
        (Nastran CD, Abaqus *TRANSFORM); supports and constraints refer to DOFs in these
        frames. None: the model frame everywhere.
    head_point : (3,) array or None
        Read/write head location (m), rigidly attached to ``head_node`` (e.g. the slider's
        master node); gives ``ModalData.offtrack``.
    head_node : int or None
    pivot : (3,) array or None
        Actuator pivot (m); the VCM input is a base rotation about the z axis through it,
        applied to the supported ``base_nodes`` (default: all supported nodes).
    base_nodes : int array or None
    """

    mesh: Mesh
    shell_sections: dict[str, ShellSection] = field(default_factory=dict)
    beam_sections: dict[str, BeamSection] = field(default_factory=dict)
    point_masses: list[PointMass] = field(default_factory=list)
    springs: list[Spring] = field(default_factory=list)
    rigid_bodies: list[RigidBody] = field(default_factory=list)
    supports: list[Support] = field(default_factory=list)
    head_point: np.ndarray | None = None
    head_node: int | None = None
    pivot: np.ndarray | None = None
    base_nodes: np.ndarray | None = None
    mass_matrices: list[MassMatrix] = field(default_factory=list)
    dof_springs: list[DofSpring] = field(default_factory=list)
    interpolations: list[Interpolation] = field(default_factory=list)
    constraints: list[LinearConstraint] = field(default_factory=list)
    mass: str = "consistent"
    node_frames: np.ndarray | None = None
