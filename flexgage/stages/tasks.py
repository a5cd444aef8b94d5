"""Resolve a design into stage tasks without running anything.

>>> from flexgage.design import default_design
>>> [(t.name, t.status) for t in plan(default_design(), stop_after="modes")]
[('mesh', 'run'), ('modes', 'run'), ('placement', 'not run'), ('synthesis', 'not run'), ('report', 'run')]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..design import Design
from ..errors import DesignError
from . import NAMES, REGISTRY
from .base import DesignView, Stage, stage_key

__all__ = ["Task", "plan"]


@dataclass
class Task:
    """One stage of a planned run.

    ``status`` is ``run``, ``disabled`` (switched off in the design) or ``not run``
    (``note`` says why: stopped earlier, or a needed stage is not run); ``inputs`` and
    ``key`` are set for ``run`` tasks; ``accessed`` lists the design keys the stage read.
    """

    stage: Stage
    status: str
    inputs: dict[str, Any] | None = None
    key: str = ""
    note: str = ""
    accessed: frozenset[str] = field(default_factory=frozenset)

    @property
    def name(self) -> str:
        return self.stage.name


def plan(design: Design, stop_after: str = "report") -> list[Task]:
    """One :class:`Task` per stage of :data:`~flexgage.stages.REGISTRY`, in run order.

    The report stage is always planned; the others up to ``stop_after``. The keys assume
    that every ``run`` task produces its value (they are what a full run computes).

    Raises
    ------
    DesignError, PlacementError
        An input a stage cannot honour (missing mesh file, bad suspension parameter, an
        invalid placement configuration), before anything runs.
    """
    if stop_after not in NAMES:
        raise DesignError(f"--stage {stop_after!r}: allowed are {', '.join(NAMES)}")
    last = NAMES.index(stop_after)
    keys: dict[str, str] = {}
    tasks: list[Task] = []
    for i, stage in enumerate(REGISTRY.values()):
        view = DesignView(design, stage.reads, stage.name)
        if stage.name != "report" and i > last:
            tasks.append(Task(stage, "not run", note=f"stopped after {stop_after}"))
            continue
        if stage.enabled is not None and not stage.enabled(view):
            tasks.append(Task(stage, "disabled", accessed=frozenset(view.accessed)))
            continue
        missing = [n for n in stage.needs if n not in keys]
        if missing:
            tasks.append(Task(stage, "not run", note=f"needs the {missing[0]} stage"))
            continue
        inputs = stage.inputs(view)
        keys[stage.name] = stage_key(stage, inputs, keys)
        tasks.append(Task(stage, "run", inputs, keys[stage.name],
                          accessed=frozenset(view.accessed)))
    return tasks
