"""The worker side of a study: compute one stage of the design run from its inputs and the
cached values of its upstream stages, store it in the shared cache, return its columns.

:func:`run_stage` is what every executor runs (a module-level function, so that process
pools and Dask ship it by reference). What travels to the worker is small: the stage name,
its key, its JSON-able inputs and the keys of its upstream stages. The values themselves
(meshes, modal data, placement maps) stay in the cache folder, where the worker that needs
them loads them; only the stage's columns (a few numbers, :mod:`flexgage.study.columns`)
travel back.
"""

from __future__ import annotations

import logging
import os
import socket
import time
import traceback
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import columns
from .executors import one_thread
from .heap import array_heap

__all__ = ["TaskResult", "run_stage", "fragment", "StageCodeMismatch", "write_variant_results"]


class StageCodeMismatch(RuntimeError):
    """The worker's flexgage computes a different key for a task than the driver did: the
    two run different code or library versions (a cluster with a stale installation)."""


@dataclass
class TaskResult:
    """What a worker returns for one stage task.

    ``status`` is ``ok``, ``failed`` (a user-level error of this variant: infeasible
    geometry, no certificate, a mesh error; ``reason`` is its one line) or ``error`` (a bug:
    ``reason`` holds the exception and ``detail`` the traceback). ``reused`` is True when
    the value came from the cache (resumed studies, stages shared across studies).
    ``seconds`` is the task's wall time (s) and ``cpu_seconds`` the CPU time (user + system,
    s) of the process that ran it, over the task; ``worker`` names that process
    (``host:pid``) and ``started`` is the task's start (``time.time()``, s since the epoch:
    the study's timeline of busy workers). None of these enters the study's table.
    """

    stage: str
    key: str
    status: str
    columns: dict[str, Any] = field(default_factory=dict)
    reason: str = ""
    detail: str = ""
    reused: bool = False
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    worker: str = ""
    started: float = 0.0
    warnings: list[str] = field(default_factory=list)


def _user_errors() -> tuple[type[BaseException], ...]:
    from ..errors import USER_ERRORS

    return USER_ERRORS


def _centroid(nodes: np.ndarray, conn: np.ndarray, index: int) -> tuple[float, float, float] | None:
    """Centroid (m) of shell element ``index`` from node coordinates (N, 3) and the padded
    shell connectivity (E, k) (-1 for unused corners)."""
    if not 0 <= index < len(conn):
        return None
    c = conn[index]
    c = c[c >= 0]
    return tuple(float(x) for x in nodes[c].mean(axis=0))


#: Upstream values the columns of a stage need (the gage centroid: the modes' mesh arrays).
_COLUMNS_NEED = {"placement": ("modes",)}


def fragment(stage: str, value: Any, upstream: dict[str, Any]) -> dict[str, Any]:
    """The study columns of one stage value (:mod:`flexgage.study.columns`)."""
    if stage == "mesh":
        return columns.mesh_fragment(value.summary)
    if stage == "modes":
        return columns.modes_fragment(value.info)
    if stage == "placement":
        best = value.best
        modes = upstream.get("modes")
        cen = None
        if modes is not None and best:
            cen = _centroid(modes.nodes, modes.conn, int(best[0]["element_index"]))
        info = {"best": best, "rank_by": value.summary.get("rank_by"),
                "requirement": value.summary.get("requirement")}
        return columns.placement_fragment(info, cen)
    if stage == "synthesis":
        return columns.synthesis_fragment({"method": value.method, **value.figures})
    return {}


class _Upstream(Mapping):
    """The upstream values of a task, each loaded from the cache on first access (a task
    whose own value is cached never loads them)."""

    def __init__(self, cache: Any, keys: dict[str, str]) -> None:
        self.cache, self.keys = cache, {n: k for n, k in keys.items() if k}
        self.values: dict[str, Any] = {}

    def __getitem__(self, name: str) -> Any:
        if name not in self.values:
            from ..stages import REGISTRY

            key = self.keys[name]  # KeyError: an absent optional stage
            value = self.cache.fetch(name, key, REGISTRY[name].load)
            if value is None:
                raise FileNotFoundError(
                    f"the {name} stage's cache entry {key[:12]} is missing or invalid "
                    f"({self.cache.root}): was it pruned during the study?")
            self.values[name] = value
        return self.values[name]

    def __iter__(self):
        return iter(self.keys)

    def __len__(self) -> int:
        return len(self.keys)


def run_stage(stage: str, key: str, inputs: dict[str, Any], upstream: dict[str, str],
              cache_root: str) -> TaskResult:
    """Compute (or reuse) stage ``stage`` under ``key`` in the cache at ``cache_root``.

    Parameters
    ----------
    stage : str
        A name of :data:`flexgage.stages.NAMES`.
    key : str
        The driver's key of the task; checked against the worker's own.
    inputs : dict
        The stage's inputs (:attr:`flexgage.stages.plan.Task.inputs`).
    upstream : dict
        Keys of the upstream stages by name (``""``: absent).
    cache_root : str
        The shared cache folder.

    Never raises for a failing stage: errors come back in :class:`TaskResult`.
    """
    started = time.time()
    t0, c0 = time.perf_counter(), time.process_time()
    res = TaskResult(stage, key, "ok", worker=f"{socket.gethostname()}:{os.getpid()}",
                     started=started)
    log = logging.getLogger("flexgage")
    level = log.level
    log.setLevel(logging.ERROR)  # quiet workers: the driver reports
    try:
        with warnings.catch_warnings(record=True) as caught, one_thread(), array_heap():
            warnings.simplefilter("always")
            res.columns, res.reused = _run(stage, key, inputs, upstream, cache_root)
        res.warnings = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    except _user_errors() as exc:
        res.status = "failed"
        res.reason = (str(exc).splitlines() or [type(exc).__name__])[0]
    except Exception as exc:  # noqa: BLE001 - a bug: reported, never a green study
        res.status = "error"
        res.reason = f"internal error: {type(exc).__name__}: {exc}".splitlines()[0]
        res.detail = traceback.format_exc()
    finally:
        log.setLevel(level)
    res.seconds, res.cpu_seconds = time.perf_counter() - t0, time.process_time() - c0
    return res


def _run(stage: str, key: str, inputs: dict[str, Any], upstream: dict[str, str],
         cache_root: str) -> tuple[dict[str, Any], bool]:
    from ..cache import Cache
    from ..pipeline import obtain
    from ..stages import REGISTRY, stage_key

    st = REGISTRY[stage]
    if stage_key(st, inputs, upstream) != key:
        raise StageCodeMismatch(f"the {stage} task's key differs on this worker: it runs other "
                                "flexgage code or library versions than the driver")
    cache = Cache(Path(cache_root))
    up = _Upstream(cache, upstream)
    value, rec = obtain(st, inputs, up, up.keys, cache)  # the design run's one path
    need = {n: up[n] for n in _COLUMNS_NEED.get(stage, ()) if n in up.keys}
    return fragment(stage, value, need), rec.status == "cached"


def write_variant_results(design: Any, out: str, cache_root: str, through: str) -> str:
    """Write one variant's full results folder with the design run
    (:func:`flexgage.pipeline.run_design` on the shared cache: the study's stages are hits,
    the report is drawn). Returns "" or the one-line reason it could not be written."""
    from ..pipeline import run_design

    log = logging.getLogger("flexgage")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings(), one_thread():
            warnings.simplefilter("ignore")
            run_design(design, out, quiet=True, cache_dir=cache_root,
                       stop_after="report" if through == "synthesis" else through)
        return ""
    except _user_errors() as exc:
        return (str(exc).splitlines() or [type(exc).__name__])[0]
    finally:
        log.setLevel(level)
