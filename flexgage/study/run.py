"""Run a validated study and write its results folder.

``DIR/study.parquet`` and ``DIR/study.csv`` (one row per variant, identical whatever the
executor), ``DIR/study.json`` (the definition, task counts, timings, warnings and any
internal errors), ``DIR/study.html`` (the page an engineer reads) and, for optimizations,
``DIR/best_design.toml`` (a runnable design file). The folder is written atomically
(:class:`flexgage.outputs.ResultsFolder`); the stage cache lives beside the tables
(``DIR/.flexgage-cache``, or the shared cache root), which is what makes a killed study
resumable.
"""

from __future__ import annotations

import shutil
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from ..cache import cache_root as flexgage_cache_root
from ..design import Design
from ..outputs import ResultsFolder, check_output_dir
from ..progress import Progress
from . import columns
from .engine import Engine, Variant
from .executors import make_executor
from .spec import Study

__all__ = ["StudyResult", "run_study"]


@dataclass
class StudyResult:
    """Outcome of :func:`run_study`: the folder, the rows (in variant order), the task
    counts of the engine and, for optimizations, the best row."""

    out: Path
    rows: list[dict[str, Any]]
    columns: list[str]
    counts: dict[str, Any]
    executor: str
    seconds: float
    engine_seconds: float = 0.0
    startup_seconds: float = 0.0
    errors: list[Any] = field(default_factory=list)
    best: dict[str, Any] | None = None
    optimizer: dict[str, Any] | None = None
    best_toml: str | None = None
    #: ``tasks``: :attr:`Engine.timeline`; ``marks``: time.time() of the run's start, the
    #: executor ready, the tasks done, the figures' start, the executor closed (figures
    #: drawn), the folder written (s since the epoch)
    timeline: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r["status"] != "ok"]


def _extra_columns(study: Study) -> list[str]:
    if study.kind == "optimize":
        return ["generation", "objective", "feasible"]
    if study.kind == "sample" and study.options["sobol_indices"]:
        return ["block", "base"]
    return []


def run_study(design: Design, study: Study, out: str | Path, *, executor: str = "process",
              workers: int | None = None, scheduler: str | None = None,
              cache_dir: str | Path | None = None, quiet: bool = False,
              stream: TextIO | None = None) -> StudyResult:
    """Run ``study`` on ``design`` and write the results folder ``out``.

    The stage cache is ``cache_dir``, else ``$FLEXGAGE_CACHE``, else ``out/.flexgage-cache``
    (:func:`flexgage.cache.cache_root`); on a cluster it must be a folder every worker sees.

    Raises
    ------
    DesignError, OSError
        Bad executor options, an unreachable scheduler, an output folder that is not a
        flexgage results folder; failing variants do not raise (they are rows).
    """
    t0, epoch0 = time.perf_counter(), time.time()
    outp = Path(out).expanduser().absolute()
    check_output_dir(outp)
    cache_root = flexgage_cache_root(outp, cache_dir)
    cache_root.mkdir(parents=True, exist_ok=True)
    stream = stream if stream is not None else sys.stderr
    prog = Progress("sweep", stream=stream, quiet=quiet)
    t_start = time.perf_counter()
    with make_executor(executor, workers, scheduler) as ex:
        startup = time.perf_counter() - t_start
        epoch_ready = time.time()
        prog.message(f"{_describe(study)} on {ex.describe()}")
        engine = Engine(ex, cache_root, through=study.options["through"], progress=prog)
        variants: list[Variant] = []

        def batch(values: list[dict[str, Any]], tags: dict[str, Any]) -> list[dict[str, Any]]:
            engine.label = f"generation {tags['generation']}:" if "generation" in tags else ""
            vs = []
            for vals in values:
                v = Variant(len(variants), vals, dict(tags))
                try:
                    v.design = study.design_of(vals)
                except Exception as exc:  # noqa: BLE001 - a DesignError of this combination
                    v.failed = ("design", str(exc).splitlines()[0])
                vs.append(v)
                variants.append(v)
            engine.run(vs)
            return [engine.row(v) for v in vs]

        optimizer = None
        if study.kind == "optimize":
            from .optimize import run_optimization

            optimizer = run_optimization(study, batch)
        else:
            vs = []
            for i, (vals, tags) in enumerate(zip(study.points, study.tags)):
                v = Variant(i, vals, dict(tags))
                if i in study.infeasible:
                    v.failed = ("plan", study.infeasible[i])
                else:
                    v.design = study.design_of(vals)
                vs.append(v)
            variants = vs
            engine.run(vs)
        epoch_engine = time.time()
        executor_text = ex.describe()
        kept = _keep_results(study, ex, variants, outp, cache_root, prog) \
            if study.options["keep_results"] else {}
        rows = [engine.row(v) for v in variants]
        best = None
        if study.kind == "optimize":
            from .optimize import best_row, feasible

            for r in rows:
                r["objective"] = columns.evaluate(study.options["objective"], r)
                r["feasible"] = feasible(study, r)
            best = best_row(study, rows)
        cols = columns.order_columns(study.names, _extra_columns(study), rows)
        seconds = time.perf_counter() - t0
        result = StudyResult(outp, rows, cols, engine.summary(), executor_text, seconds,
                             engine.driver_seconds, startup, engine.errors, best, optimizer)
        from .report import study_analysis

        stats = study_analysis(study, rows)
        epoch_figures = time.time()
        images = _draw_figures(ex, study, rows, stats, _mesh_arrays(engine, variants), prog)
    epoch_closed = time.time()
    _write(result, study, engine, variants, kept, stats, images)
    result.timeline = {"tasks": engine.timeline,
                       "marks": (epoch0, epoch_ready, epoch_engine, epoch_figures,
                                 epoch_closed, time.time())}
    prog.done(f"{len(rows)} variants, {len(result.failed)} failed, "
              f"{result.counts['computed']} tasks computed, {result.counts['reused']} reused, "
              f"{seconds:.1f} s")
    return result


def _describe(study: Study) -> str:
    n = len(study.points) if study.kind != "optimize" else None
    what = {"grid": "grid", "sample": f"{study.method} sample", "montecarlo": "Monte Carlo",
            "optimize": f"{study.method} optimization"}[study.kind]
    return f"{what} of {', '.join(study.names)}" + (f": {n} variants" if n is not None else "")


def _keep_results(study: Study, ex: Any, variants: list[Variant], out: Path, cache_root: Path,
                  prog: Progress) -> dict[int, str]:
    """Each successful variant's results folder, written on the executor into a staging
    folder next to the study's (moved in by :func:`_write`). Returns the variants whose
    folder failed, with the reason."""
    from .tasks import write_variant_results

    stage = out.parent / f".{out.name}.variants-staging"
    shutil.rmtree(stage, ignore_errors=True)  # of an interrupted earlier run
    ok = [v for v in variants if v.failed is None]
    futs = {ex.submit(write_variant_results, v.design, str(stage / f"{v.index:04d}"),
                      str(cache_root), study.options["through"], key=f"results-{v.index}"): v
            for v in ok}
    failed: dict[int, str] = {}
    pending, done = list(futs), 0
    while pending:
        finished, pending = ex.wait_first(pending)
        for f in finished:
            done += 1
            reason = ex.result(f)
            if reason:
                failed[futs[f].index] = reason
        prog.update(done, len(ok), f"results folders {done}/{len(ok)}")
    return failed


def _draw_figures(ex: Any, study: Study, rows: list[dict[str, Any]], stats: dict[str, Any],
                  mesh: tuple | None, prog: Progress) -> dict[tuple[str, int], str]:
    """The figures of ``study.html`` drawn on the study's executor, as many at a time as it
    has workers (matplotlib is single-threaded: on a process pool the page's figures take
    about 1/workers of the time). Same PNG bytes whatever the executor. By slot
    (:func:`flexgage.study.report.figure_jobs`)."""
    from .report import draw_figure, figure_jobs

    jobs = figure_jobs(study, rows, stats, mesh)
    run = uuid.uuid4().hex[:12]  # a shared Dask scheduler deduplicates by key
    futs = {ex.submit(draw_figure, name, args, key=f"figure-{slot[0]}-{slot[1]}-{run}"): slot
            for slot, name, args in jobs}
    images: dict[tuple[str, int], str] = {}
    pending = list(futs)
    while pending:
        finished, pending = ex.wait_first(pending)
        for f in finished:
            images[futs[f]] = ex.result(f)
        prog.update(len(images), len(jobs), f"figures {len(images)}/{len(jobs)}")
    return images


def _mesh_arrays(engine: Engine, variants: list[Variant]) -> tuple | None:
    """(nodes, conn) of the first successful variant's modes value, for the gage map."""
    from ..cache import Cache
    from ..stages import REGISTRY

    cache = Cache(engine.cache_root)
    for v in variants:
        if v.failed is None:
            for k in v.chain:
                node = engine.nodes[k]
                if node.stage == "modes":
                    m = cache.fetch("modes", k, REGISTRY["modes"].load)
                    if m is not None:
                        return m.nodes, m.conn
    return None


def _write(result: StudyResult, study: Study, engine: Engine, variants: list[Variant],
           kept: dict[int, str], stats: dict[str, Any],
           images: dict[tuple[str, int], str]) -> None:
    from ..serialize import json_text
    from .report import render_study_html
    from .table import csv_text, write_parquet

    rows, cols = result.rows, result.columns
    if result.best is not None:
        result.best_toml = best_design_toml(study, variants[result.best["variant"]])
    with ResultsFolder(result.out) as rf:
        write_parquet(rows, cols, rf.path("study.parquet"))
        rf.write_text("study.csv", csv_text(rows, cols))
        if result.best_toml is not None:
            rf.write_text("best_design.toml", result.best_toml)
        rf.write_text("study.toml", study.text)
        rf.write_text("study.json", json_text({
            "design": study.design.name,
            "study": {"kind": study.kind, "method": study.method, "options": study.options,
                      "parameters": {p.name: p.describe() for p in study.parameters}},
            "variants": len(rows), "failed": len(result.failed),
            "executor": result.executor, "seconds": round(result.seconds, 3),
            "engine_seconds": round(engine.driver_seconds, 3),
            "executor_startup_seconds": round(result.startup_seconds, 3),
            "tasks": result.counts, "optimizer": result.optimizer, "analysis": stats,
            "warnings": sorted(engine.warnings),
            "errors": [{"stage": e.stage, "key": e.key, "reason": e.reason, "traceback": e.detail}
                       for e in engine.errors],
        }))
        rf.write_text("study.html", render_study_html(study, result, stats, images))
        staging = result.out.parent / f".{result.out.name}.variants-staging"
        if study.options["keep_results"] and staging.is_dir():
            for d in sorted(staging.iterdir()):
                for f in sorted(p for p in d.rglob("*") if p.is_file()):
                    rf.copy(f, f"variants/{d.name}/{f.relative_to(d).as_posix()}")
            if kept:
                rf.write_json("variants/failed.json", {f"{i:04d}": r for i, r in kept.items()})
        rf.commit()
        shutil.rmtree(staging, ignore_errors=True)


def best_design_toml(study: Study, v: Variant) -> str:
    """The best design as a runnable design file (defaults filled in)."""
    from ..schema import _show

    head = [f"# The best design of the optimization in {study.path.name if study.path else 'the study'}",
            f"# ({study.options['sense']} {study.options['objective']}; variant {v.index}):"]
    head += [f"#   {k} = {_show(val)}" for k, val in v.values.items()]
    data = v.design.data
    if data["geometry"]["kind"] == "file":
        data = {**data, "geometry": {**data["geometry"], "file": str(v.design.mesh_file.resolve())}}
    from ..design import to_toml

    return "\n".join(head) + "\n" + to_toml(data)
