"""Structural model of thin sheet-metal flexures: shells, beams, discrete elements, modal
analysis, surface strain, and the ``ModalData`` contract shared by placement and synthesis."""

from __future__ import annotations

import importlib
from typing import Any

#: Public names and the submodule that defines them, imported on first access (PEP 562):
#: ``import fem.resources`` or ``fem.errors`` (every command's start-up, the design file's
#: memory estimates) does not load the assembly and with it scipy.sparse.
_LAZY = {
    "FemError": "errors", "ModalDataError": "errors",
    "ModalData": "modal_data", "load_modal": "modal_data", "save_modal": "modal_data",
    "BeamSection": "model", "Material": "model", "Model": "model", "PointMass": "model",
    "RigidBody": "model", "ShellSection": "model", "Spring": "model", "Support": "model",
    "gage_strain": "mohr",
    "System": "assembly", "assemble": "assembly",
    "ShellGeometry": "strain", "shell_geometry": "strain", "surface_strain": "strain",
    "suspension_model": "suspension_model",
    "ModeType": "mode_type", "classify_modes": "mode_type",
}

__all__ = [
    "BeamSection",
    "FemError",
    "Material",
    "ModalData",
    "ModalDataError",
    "Model",
    "PointMass",
    "RigidBody",
    "ShellSection",
    "Spring",
    "Support",
    "gage_strain",
    "load_modal",
    "save_modal",
    # fem-elements
    "ShellGeometry",
    "System",
    "assemble",
    "shell_geometry",
    "surface_strain",
    # meshes engineer
    "ModeType",
    "classify_modes",
    "suspension_model",
]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
