"""Geometry in: mesh readers/writers, validation and the parametric suspension.

Importing the package is cheap: gmsh, meshio, trimesh and matplotlib are imported only when a
reader, writer or the suspension generator is called.
"""

from .errors import MeshError, SuspensionParameterError
from .mesh import CELL_KINDS, SHELL_KINDS, BoundaryCard, DeckCards, Material, Mesh, ShellSectionCard
from .read import UNITS, read
from .suspension import (REGIONS, Dimple, SliderBody, Suspension, SuspensionParameters, suspension,
                         suspension_from_mesh)
from .validate import validate
from .write import write_msh, write_vtu
from .default import default_suspension

__all__ = [
    "CELL_KINDS",
    "REGIONS",
    "SHELL_KINDS",
    "UNITS",
    "BoundaryCard",
    "DeckCards",
    "Dimple",
    "Material",
    "Mesh",
    "MeshError",
    "ShellSectionCard",
    "SliderBody",
    "Suspension",
    "SuspensionParameterError",
    "SuspensionParameters",
    "default_suspension",
    "read",
    "suspension",
    "suspension_from_mesh",
    "validate",
    "write_msh",
    "write_vtu",
]
