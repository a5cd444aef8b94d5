"""The preload of a study's Dask workers: the stage code imported when the worker starts,
not in its first task of each stage.

For the workers of a cluster of your own, which serve many studies::

    dask worker tcp://host:8786 --nthreads 1 --preload flexgage.study.dask_preload

A worker without it imports what a task needs on its first task of each stage, once per
worker process (about 2.5 s of CPU per worker, counted in those tasks' time). Imports only, the modules the process
pool's fork server imports (:data:`flexgage.study.executors._PRELOAD`); a missing optional
module is skipped. This module does not import dask.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["dask_setup", "import_stage_code"]


def import_stage_code() -> list[str]:
    """Import the modules the stage tasks and the study page's figures use; returns those
    that could not be imported (optional ones absent from this installation)."""
    from .executors import _PRELOAD

    missing = []
    for name in _PRELOAD:
        try:
            importlib.import_module(name)
        except ImportError:
            missing.append(name)
    return missing


def dask_setup(worker: Any = None) -> None:
    """Dask's preload hook (called once in each worker process before its first task); the
    modules it could not import are named in the worker's log (they are imported, or fail,
    in the first task that needs them)."""
    missing = import_stage_code()
    if missing:
        import logging

        logging.getLogger("flexgage").info("flexgage.study.dask_preload: not imported: %s", ", ".join(missing))
