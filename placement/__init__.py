"""Strain-gage placement on flexible structures (Oldham, Kon, Horowitz; Gawronski ch. 7).

Modules (all numpy-batched over candidates):

* :mod:`placement.model` -- modal state space of Oldham eqs. 3-15 (:class:`ModalPlant`)
* :mod:`placement.candidates` -- elements x surface x angle grid, gage rows (eq. 38)
* :mod:`placement.lqg` -- exact cheap-control LQG cost (eqs. 22, 24), single and joint
* :mod:`placement.approx` -- Oldham's approximation (29, 30, 32) and validity (28, 125)
* :mod:`placement.observability` -- gramian criteria (26, 33, 34)
* :mod:`placement.gawronski` -- H2 / H-infinity / Hankel placement indices
* :mod:`placement.greedy` -- several gages, greedy on the joint exact cost
* :mod:`placement.sensor` -- strain per nm of off-track, gage resolution (39-44)
* :mod:`placement.config`, :mod:`placement.run`, :mod:`placement.report`, :mod:`placement.figures` -- the
  ``flexgage place`` workflow
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public names and the submodule that defines them. Imported on first access (PEP 562), so
#: that ``import placement.config`` (the design file's schema) does not load the kernels and
#: with them fem and scipy.
_LAZY = {
    "Candidates": "candidates", "candidate_set": "candidates", "gage_rows": "candidates",
    "PlacementConfig": "config", "load_config": "config", "parse_config": "config",
    "PlacementError": "errors",
    "Eigenbasis": "lqg", "LQGResult": "lqg", "lqg_cost": "lqg", "lqg_cost_multi": "lqg",
    "ModalPlant": "model", "plant_from_modal": "model",
}

__all__ = [
    "Candidates",
    "Eigenbasis",
    "LQGResult",
    "ModalPlant",
    "PlacementConfig",
    "PlacementError",
    "candidate_set",
    "gage_rows",
    "load_config",
    "lqg_cost",
    "lqg_cost_multi",
    "parse_config",
    "plant_from_modal",
]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
