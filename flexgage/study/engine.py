"""The driver of a study: variants -> stage tasks keyed by their content hash -> rows.

Each variant's design is resolved by :func:`flexgage.stages.plan.plan` into one task per
stage with its inputs and cache key (the key of the stage registry: the SHA-256 of what the
stage's library calls receive, its upstream keys and its code). Tasks with the same key are
one task: a sweep of ``synthesis.effort_weight`` has one mesh, one modes and one placement
task and a synthesis task per value. A task is submitted to the executor when the tasks it
depends on have succeeded; the worker (:func:`flexgage.study.tasks.run_stage`) reuses the
cache entry when there is one -- a study killed halfway and started again recomputes only
what is missing -- and returns the stage's columns.

A task that fails (a :data:`~flexgage.errors.USER_ERRORS` error: infeasible geometry, no
certificate, a mesh error) fails the variants that use it, which become rows with that one
line; a bug in a task is reported as such (:attr:`Engine.errors`), never as a green study.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..design import Design
from .executors import Executor
from .tasks import TaskResult, run_stage

__all__ = ["Variant", "Engine", "StageCounts"]


@dataclass
class Variant:
    """One design of a study: ``values`` its inputs by dotted key, ``tags`` the study's own
    columns (Saltelli block, optimizer generation); ``design`` None when ``failed`` is
    already known (geometry that cannot be built)."""

    index: int
    values: dict[str, Any]
    tags: dict[str, Any] = field(default_factory=dict)
    design: Design | None = None
    failed: tuple[str, str] | None = None  # (stage, one-line reason)
    chain: list[str] = field(default_factory=list)  # task keys, in stage order


@dataclass
class _Node:
    stage: str
    key: str
    inputs: dict[str, Any]
    upstream: dict[str, str]
    variants: set[int] = field(default_factory=set)
    state: str = "pending"  # pending, submitted, done
    result: TaskResult | None = None
    submitted: float = 0.0  # time.time() of the submission (its inputs exist from then on)


@dataclass
class StageCounts:
    """Per stage: ``variants`` using it, unique ``tasks``, how many were ``computed``,
    ``reused`` from the cache, ``failed``, the summed worker ``seconds`` (wall) and
    ``cpu_seconds`` (user + system of the worker processes over their tasks)."""

    variants: int = 0
    tasks: int = 0
    computed: int = 0
    reused: int = 0
    failed: int = 0
    seconds: float = 0.0
    cpu_seconds: float = 0.0


class Engine:
    """Runs batches of variants on an executor against one cache folder.

    Task results are remembered across batches (an optimizer revisiting a design, or a new
    generation sharing the modes of the last one, costs nothing).
    """

    def __init__(self, executor: Executor, cache_root: Path, through: str = "synthesis",
                 progress: Any = None) -> None:
        self.executor = executor
        self.cache_root = Path(cache_root)
        self.through = through
        self.progress = progress
        self.nodes: dict[str, _Node] = {}
        self.errors: list[TaskResult] = []
        self.warnings: set[str] = set()
        self.counts: dict[str, StageCounts] = {}
        self.worker_cpu: dict[str, float] = {}  # task CPU seconds by worker process
        self.driver_seconds = 0.0
        #: per computed or reused task: (stage, worker, submitted, started, seconds, cpu
        #: seconds), times in s since the epoch -- where the workers were busy or waiting
        self.timeline: list[tuple[str, str, float, float, float, float]] = []
        self.label = ""  # shown before the task counts (an optimizer's generation)

    # -- planning ---------------------------------------------------------------------------
    def _plan(self, v: Variant) -> None:
        from ..errors import USER_ERRORS
        from ..stages import plan

        try:
            tasks = plan(v.design, stop_after=self.through)
        except USER_ERRORS as exc:
            v.failed = ("plan", (str(exc).splitlines() or [type(exc).__name__])[0])
            return
        keys: dict[str, str] = {}
        for t in tasks:
            if t.status != "run" or t.name == "report":
                continue
            keys[t.name] = t.key
            up = {n: keys.get(n, "") for n in t.stage.upstream}
            node = self.nodes.get(t.key)
            if node is None:
                node = self.nodes[t.key] = _Node(t.name, t.key, t.inputs, up)
            node.variants.add(v.index)
            v.chain.append(t.key)

    # -- running ----------------------------------------------------------------------------
    def run(self, variants: list[Variant]) -> list[Variant]:
        """Run every task of ``variants``; afterwards each variant has its tasks' results
        (:meth:`row`) or its ``failed`` reason."""
        t0 = time.perf_counter()
        by_index = {v.index: v for v in variants}
        for v in variants:
            if v.failed is None:
                self._plan(v)
        for v in variants:  # tasks done in an earlier batch: their failure or checks apply
            for k in list(v.chain):
                n = self.nodes[k]
                if n.state == "done" and v.failed is None:
                    self._after(n, by_index, only=[v.index])
        pending = {k for k, n in self.nodes.items() if n.state == "pending" and n.variants}
        inflight: dict[Any, _Node] = {}
        total, done = len(pending), 0
        self._tick(done, total, by_index)
        while pending or inflight:
            for key in sorted(pending, key=self._order):
                node = self.nodes[key]
                if not node.variants:
                    pending.discard(key)
                    total -= 1
                    continue
                deps = [k for k in node.upstream.values() if k]
                if all(self.nodes[d].state == "done" for d in deps):
                    pending.discard(key)
                    node.state = "submitted"
                    node.submitted = time.time()
                    fut = self.executor.submit(run_stage, node.stage, node.key, node.inputs,
                                               node.upstream, str(self.cache_root),
                                               key=f"{node.stage}-{node.key}")
                    inflight[fut] = node
            if not inflight:
                break
            here = self._in_driver(inflight) if self.executor.warming() else None
            if here is not None:
                results = [here]
            else:
                finished, _ = self.executor.wait_first(list(inflight))
                results = [(f, self.executor.result(f)) for f in finished]
            for fut, result in results:
                node = inflight.pop(fut)
                node.result = result
                node.state = "done"
                done += 1
                self._account(node)
                self._after(node, by_index)
            self._tick(done, total, by_index)
        self.driver_seconds += time.perf_counter() - t0
        return variants

    def _in_driver(self, inflight: dict[Any, _Node]) -> tuple[Any, TaskResult] | None:
        """While the executor's workers are still starting (a process pool's fork server
        importing the stage code: 2-4 s in which the driver's core idles), run one of the
        queued first-stage tasks (no upstream: the meshes) here -- the newest the executor
        gives back; the workers take the oldest first. The same :func:`run_stage`, so the
        same bits as on a worker (and no solver's thread pool in the driver); None when no
        such task could be taken back."""
        for fut in reversed(list(inflight)):
            if any(inflight[fut].upstream.values()):
                continue
            if self.executor.take_back(fut):
                n = inflight[fut]
                return fut, run_stage(n.stage, n.key, n.inputs, n.upstream, str(self.cache_root))
        return None

    @staticmethod
    def _order(key: str) -> str:
        return key  # deterministic submission order (the results do not depend on it)

    def _tick(self, done: int, total: int, by_index: dict[int, Variant]) -> None:
        if self.progress is not None:
            what = f"{done}/{total} tasks of {len(by_index)} variants"
            self.progress.update(done, max(total, 1), f"{self.label} {what}".strip())

    def _account(self, node: _Node) -> None:
        r = node.result
        c = self.counts.setdefault(node.stage, StageCounts())
        c.tasks += 1
        c.variants += len(node.variants)
        c.seconds += r.seconds
        c.cpu_seconds += r.cpu_seconds
        self.worker_cpu[r.worker] = self.worker_cpu.get(r.worker, 0.0) + r.cpu_seconds
        self.timeline.append((node.stage, r.worker, node.submitted, r.started, r.seconds,
                              r.cpu_seconds))
        if r.status != "ok":
            c.failed += 1
        elif r.reused:
            c.reused += 1
        else:
            c.computed += 1
        self.warnings.update(r.warnings)
        if r.status == "error":
            self.errors.append(r)

    def _after(self, node: _Node, by_index: dict[int, Variant], only: list[int] | None = None
               ) -> None:
        """Fail the variants of a failed task; run the stage's design checks (region names
        against the mesh) for each variant of a succeeded one (or for those in ``only``)."""
        r = node.result
        members = sorted(node.variants if only is None else only)
        if r.status != "ok":
            for i in members:
                self._fail(by_index[i], node.stage, r.reason)
            return
        from ..errors import DesignError
        from ..stages import REGISTRY

        from ..stages.base import DesignView

        stage = REGISTRY[node.stage]
        check = stage.check
        if check is None:
            return
        value = None
        for i in members:
            v = by_index[i]
            if value is None:
                from ..cache import Cache

                value = Cache(self.cache_root).fetch(node.stage, node.key, REGISTRY[node.stage].load)
                if value is None:
                    raise FileNotFoundError(f"the {node.stage} entry {node.key[:12]} vanished "
                                            f"from the cache {self.cache_root} during the study")
            try:
                check(DesignView(v.design, stage.check_reads, stage.name), value)
            except DesignError as exc:
                self._fail(v, node.stage, str(exc).splitlines()[0])

    def _fail(self, v: Variant, stage: str, reason: str) -> None:
        if v.failed is None:
            v.failed = (stage, reason)
        for k in v.chain:  # its later tasks are no longer needed for it
            n = self.nodes[k]
            if n.state == "pending":
                n.variants.discard(v.index)

    # -- results ----------------------------------------------------------------------------
    def row(self, v: Variant) -> dict[str, Any]:
        """The table row of a run variant: index, tags, inputs, status and the columns of
        every stage it completed."""
        row: dict[str, Any] = {"variant": v.index, **v.tags, **v.values}
        row.update(status="ok", failed_stage=None, reason=None)
        for k in v.chain:
            r = self.nodes[k].result
            if r is None or r.status != "ok":
                break
            row.update(r.columns)
        if v.failed is not None:
            row.update(status="failed", failed_stage=v.failed[0], reason=v.failed[1])
        return row

    def summary(self) -> dict[str, Any]:
        """Task counts per stage and in total (the dedup and resume figures), and the task
        CPU seconds by worker process (``worker_cpu_seconds``: the load balance)."""
        per = {s: vars(c).copy() for s, c in self.counts.items()}
        return {"stages": per,
                "tasks": sum(c.tasks for c in self.counts.values()),
                "computed": sum(c.computed for c in self.counts.values()),
                "reused": sum(c.reused for c in self.counts.values()),
                "failed": sum(c.failed for c in self.counts.values()),
                "errors": len(self.errors),
                "worker_cpu_seconds": dict(sorted(self.worker_cpu.items()))}
