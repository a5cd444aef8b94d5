"""The cards of a deck that the solver needs, in a format-neutral form.

The Abaqus/CalculiX and Nastran readers fill a :class:`DeckCards` (``mesh.deck``); node
references are deck ids (resolved to rows by :func:`fem.deck.model_from_deck`), element data
follow the mesh regions. Values are in the deck's consistent unit system until
:meth:`DeckCards.scale` converts them to SI: lengths x L, forces x F (so stresses F/L^2, mass
F s^2/L, densities F/L^4, inertias F L, translational stiffness F/L, rotational F L).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Material", "ShellSectionCard", "BoundaryCard", "BeamSectionCard", "PointMassCard",
           "MassMatrixCard", "DofSpringCard", "RigidCard", "InterpolationCard", "LinearConstraintCard",
           "DeckCards"]


@dataclass
class Material:
    """Linear isotropic material (SI: Pa, -, kg/m^3).

    ``G`` (Pa): the shear modulus when given independently of ``E`` and ``nu`` (Nastran MAT1
    with all three; used for beam torsion as Nastran does); None: ``E / (2 (1 + nu))``.
    """

    name: str
    E: float
    nu: float
    rho: float
    G: float | None = None

    @property
    def shear_modulus(self) -> float:
        """``G`` if given, else ``E / (2 (1 + nu))``, Pa."""
        return float(self.G) if self.G is not None else self.E / (2.0 * (1.0 + self.nu))


@dataclass
class ShellSectionCard:
    """A shell section of an element set: thickness and material.

    ``offset`` is Abaqus' ``OFFSET`` (a fraction of the thickness: the nodes lie ``offset * t``
    above the mid-surface, along the normal). Nastran PSHELL/CQUAD4 data: ``element_thickness``
    and ``element_offset`` (absolute, mid-surface at ``node + offset * normal``) per shell cell
    of the set (in :meth:`Mesh.shell_region_index` order, NaN: none), ``bending_ratio`` (12I/T^3
    times E(MID2)/E(MID1)), ``nsm`` mass per area.
    """

    elset: str
    material: str
    thickness: float
    offset: float = 0.0
    element_thickness: np.ndarray | None = None
    element_offset: np.ndarray | None = None
    bending_ratio: float = 1.0
    nsm: float = 0.0
    where: str = field(default="", compare=False)


@dataclass
class BoundaryCard:
    """A ``*BOUNDARY`` line: DOFs ``first..last`` (1-based, 1-3 translations, 4-6 rotations)
    of a node set (or single node, given as its set name ``"#<id>"``) fixed to ``value``."""

    target: str
    first_dof: int
    last_dof: int
    value: float = 0.0


@dataclass
class BeamSectionCard:
    """A beam (or rod: ``Iy = Iz = 0``) section of an element set, constants as in
    :class:`fem.BeamSection`; ``orientation`` (3,) or (n, 3) model frame, ``offset_a`` /
    ``offset_b`` (n, 3) or None per line2 cell of the set (region row order)."""

    elset: str
    material: str
    A: float
    Iy: float
    Iz: float
    J: float
    orientation: np.ndarray
    Iyz: float = 0.0
    nsm: float = 0.0
    offset_a: np.ndarray | None = None
    offset_b: np.ndarray | None = None
    shear_y: float = 0.0
    shear_z: float = 0.0
    lumped_polar: bool | np.ndarray = False
    where: str = field(default="", compare=False)


@dataclass
class PointMassCard:
    """A point mass on deck node ``node``: ``mass``, its centre at ``node + offset``, inertia
    (3, 3) about the centre, model frame."""

    node: int
    mass: float
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    where: str = field(default="", compare=False)


@dataclass
class MassMatrixCard:
    """A (6, 6) nodal mass matrix (model frame) on deck node ``node``."""

    node: int
    matrix: np.ndarray
    where: str = field(default="", compare=False)


@dataclass
class DofSpringCard:
    """``1/2 k (sum_i c_i . u_i)^2`` on deck nodes ``nodes`` (coefficients (n, 6), model frame).

    ``rotational``: the combination is a rotation (k in F L/rad), else a translation (k in F/L;
    the coefficients' rotational entries are lever arms, lengths).
    """

    stiffness: float
    nodes: list[int]
    coefficients: np.ndarray
    rotational: bool = False
    where: str = field(default="", compare=False)


@dataclass
class RigidCard:
    """Slave deck nodes following ``master`` rigidly in DOFs ``dofs`` (0-based, node frames)."""

    master: int
    slaves: list[int]
    dofs: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
    where: str = field(default="", compare=False)


@dataclass
class InterpolationCard:
    """``reference``'s DOFs ``ref_dofs`` as the weighted rigid fit of the translations
    ``components`` (n, 3) bool of ``nodes`` with ``weights`` (Nastran RBE3)."""

    reference: int
    ref_dofs: tuple[int, ...]
    nodes: list[int]
    weights: np.ndarray
    components: np.ndarray
    where: str = field(default="", compare=False)


@dataclass
class LinearConstraintCard:
    """``u[dependent] = sum c u[term]``: (deck node, DOF 0..5) pairs in node frames."""

    dependent: tuple[int, int]
    terms: list[tuple[int, int, float]]
    where: str = field(default="", compare=False)


@dataclass
class DeckCards:
    """The non-geometric cards of a deck that the solver needs.

    ``frequency`` is the number of modes requested (``*FREQUENCY``, EIGRL ND; None if absent);
    ``frequency_band`` the optional (f_min, f_max) in Hz. ``mass``: ``"consistent"`` or
    ``"lumped"`` element mass (Nastran PARAM,COUPMASS; ``mass_origin`` says why).
    ``node_frames``: deck node id -> (3, 3) rotation, columns = the node's output axes (Nastran
    CD) in the model frame.
    """

    materials: dict[str, Material] = field(default_factory=dict)
    shell_sections: list[ShellSectionCard] = field(default_factory=list)
    boundaries: list[BoundaryCard] = field(default_factory=list)
    frequency: int | None = None
    frequency_band: tuple[float | None, float | None] | None = None
    beam_sections: list[BeamSectionCard] = field(default_factory=list)
    point_masses: list[PointMassCard] = field(default_factory=list)
    mass_matrices: list[MassMatrixCard] = field(default_factory=list)
    dof_springs: list[DofSpringCard] = field(default_factory=list)
    rigid: list[RigidCard] = field(default_factory=list)
    interpolations: list[InterpolationCard] = field(default_factory=list)
    constraints: list[LinearConstraintCard] = field(default_factory=list)
    node_frames: dict[int, np.ndarray] = field(default_factory=dict)
    mass: str = "consistent"
    mass_origin: str = ""

    def scale(self, length: float, force: float = 1.0) -> None:
        """Convert the deck's values to SI in place (``length`` m and ``force`` N per deck unit)."""
        L, F = float(length), float(force)
        for m in self.materials.values():
            m.E *= F / L**2
            m.rho *= F / L**4
            if m.G is not None:
                m.G *= F / L**2
        for s in self.shell_sections:
            s.thickness *= L
            s.nsm *= F / L**3
            if s.element_thickness is not None:
                s.element_thickness = s.element_thickness * L
            if s.element_offset is not None:
                s.element_offset = s.element_offset * L
        for b in self.boundaries:
            if b.first_dof <= 3:
                b.value *= L
        for b in self.beam_sections:
            b.A *= L**2
            b.Iy *= L**4
            b.Iz *= L**4
            b.Iyz *= L**4
            b.J *= L**4
            b.nsm *= F / L**2
            b.offset_a = None if b.offset_a is None else b.offset_a * L
            b.offset_b = None if b.offset_b is None else b.offset_b * L
        for p in self.point_masses:
            p.mass *= F / L
            p.offset = p.offset * L
            p.inertia = p.inertia * F * L
        unit6 = np.array([1.0, 1.0, 1.0, L, L, L])  # mass matrix blocks: F/L, F, F L
        for mm in self.mass_matrices:
            mm.matrix = mm.matrix * np.outer(unit6, unit6) * (F / L)
        for s in self.dof_springs:
            if s.rotational:
                s.stiffness *= F * L
            else:
                s.stiffness *= F / L
                s.coefficients = s.coefficients * np.array([1.0, 1.0, 1.0, L, L, L])
        for c in self.constraints:
            dep_rot = c.dependent[1] >= 3
            c.terms = [(n, d, v * (L if (not dep_rot and d >= 3) else 1 / L if (dep_rot and d < 3) else 1.0))
                       for n, d, v in c.terms]
