"""The stage registry of the design run: mesh → modes → placement → synthesis → report.

Every stage is a :class:`~flexgage.stages.base.Stage` in its own module
(:mod:`~flexgage.stages.mesh`, :mod:`~flexgage.stages.modes`,
:mod:`~flexgage.stages.placement`, :mod:`~flexgage.stages.synthesis`,
:mod:`~flexgage.stages.report`); :data:`REGISTRY` maps the names of :data:`NAMES`, in run
order, to them. :func:`~flexgage.stages.tasks.plan` resolves a design into one
:class:`~flexgage.stages.tasks.Task` per stage (status, inputs, cache key) without running
anything; :func:`flexgage.pipeline.run_design` runs the tasks. The registry and its data
contracts are described in ``docs/architecture.md``.

Importing this package is cheap: the stage modules (and with them numpy, the FE and control
libraries) are imported on the first access to :data:`REGISTRY` or :func:`plan`.

>>> NAMES
('mesh', 'modes', 'placement', 'synthesis', 'report')
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["NAMES", "REGISTRY", "plan", "Task", "Stage", "DesignView", "UndeclaredKeyError",
           "stage_key"]

#: Stage names in run order.
NAMES: tuple[str, ...] = ("mesh", "modes", "placement", "synthesis", "report")

_LAZY = {"Stage": "base", "DesignView": "base", "UndeclaredKeyError": "base",
         "stage_key": "base", "plan": "tasks", "Task": "tasks"}


def _registry() -> dict[str, Any]:
    return {name: importlib.import_module(f"{__name__}.{name}").STAGE for name in NAMES}


def __getattr__(name: str) -> Any:
    if name == "REGISTRY":
        value: Any = _registry()
    elif name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value
