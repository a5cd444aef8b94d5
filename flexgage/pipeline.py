"""The geometry-in design run: mesh -> modes -> placement -> synthesis -> report.

:func:`run_design` is a loop over the stage registry (:mod:`flexgage.stages`): it plans the
tasks (:func:`flexgage.stages.tasks.plan`), and for each stage either loads the cache entry of
its key or computes the stage and stores it (:func:`obtain`). Entries live in the cache
root (:func:`flexgage.cache.cache_root`: ``--cache``, ``$FLEXGAGE_CACHE`` or
``<out>/.flexgage-cache/``), so a rerun redoes only the stages
whose inputs changed; ``force=True`` ignores the cache. ``stop_after`` ends the run after a
stage (``flexgage mesh``, ``flexgage run --stage``); ``cache_only=True`` renders from cached
results only (``flexgage report``).

The results folder (:mod:`flexgage.outputs`) is written only when every requested stage has
succeeded, atomically; a failure or Ctrl-C leaves the previous results untouched.
"""

from __future__ import annotations

import copy
import logging
import sys
import threading
import time
import tracemalloc
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from .cache import Cache, cache_root
from .design import Design, canonical_json, sha256_text, to_toml
from .drawing import Drawer, drawing
from .errors import DesignError
from .outputs import (JOURNAL, MANIFEST, ResultsFolder, check_output_dir, check_writable,
                      read_manifest, remove_leftovers)
from .limits import check_time_limit
from .progress import Progress
from .stages import NAMES
from .stages.base import DesignView, Stage, environment_fingerprint, source_fingerprint, stage_key

__all__ = ["STAGES", "RESULTS_READS", "StageRecord", "RunResult", "run_design", "obtain", "output_dir",
           "results_key", "prefetch", "release_memory"]

log = logging.getLogger("flexgage")

#: Stage names in execution order.
STAGES: tuple[str, ...] = NAMES

#: Design keys read when the results folder is written, by no stage (they change no key).
RESULTS_READS: tuple[str, ...] = ("output.dir", "output.vtu", "output.figures")


@dataclass
class StageRecord:
    """What happened to one stage: ``status`` is ``ran``, ``cached``, ``disabled`` or
    ``not run``; ``seconds`` wall time; ``peak_mb`` Python-heap peak when measured."""

    name: str
    status: str
    key: str = ""
    seconds: float = 0.0
    peak_mb: float | None = None
    note: str = ""


@dataclass
class RunResult:
    """Outcome of :func:`run_design`."""

    out: Path
    report: Path | None
    records: list[StageRecord]
    summary: dict[str, Any] = field(default_factory=dict)
    values: dict[str, Any] = field(default_factory=dict)

    def record(self, name: str) -> StageRecord:
        return next(r for r in self.records if r.name == name)


def output_dir(design: Design, out: str | Path | None) -> Path:
    """The results folder: ``--out`` if given, else ``output.dir`` of the design."""
    if out is not None:
        return Path(out).expanduser().absolute()
    return design.resolve(design["output"]["dir"]).absolute()


def obtain(stage: Stage, inputs: Mapping[str, Any], upstream: Mapping[str, Any],
           upstream_keys: Mapping[str, str], cache: Cache, *, force: bool = False,
           progress: Progress | None = None, measure_memory: bool = False,
           ) -> tuple[Any, StageRecord]:
    """The value of ``stage``: loaded from ``cache`` under its key, or computed from
    ``inputs`` and the ``upstream`` values, stored, and loaded back (so that a fresh and a
    cached run continue with the same data).

    Parameters
    ----------
    stage : Stage
    inputs : mapping
        ``stage.inputs(view)`` (see :func:`flexgage.stages.tasks.plan`).
    upstream : mapping
        Values of the stages in ``stage.needs`` (required) and ``stage.uses`` (``None`` or
        absent when not run).
    upstream_keys : mapping
        Keys of the upstream stages that have a value.
    cache : Cache
    force : bool
        Recompute even on a hit (the entry is replaced).

    Returns
    -------
    value, StageRecord
        ``record.status`` is ``cached`` or ``ran``.
    """
    prog = progress or Progress(stage.name, quiet=True)
    key = stage_key(stage, inputs, upstream_keys)
    t0 = time.perf_counter()
    value = None if force else cache.fetch(stage.name, key, stage.load)
    log.debug("%s: input hash %s, cache %s", stage.name, key[:16],
              "ignored (--force)" if force else ("miss" if value is None else "hit"))
    if value is not None:
        prog.message(f"cached ({key[:12]})")
        return value, StageRecord(stage.name, "cached", key, time.perf_counter() - t0)
    ups = {n: upstream.get(n) for n in stage.upstream}
    peak = None
    if measure_memory:
        tracemalloc.start()
    try:
        fresh = stage.compute(inputs, ups, prog)
    finally:
        if measure_memory:
            peak = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
    # stored and loaded back; the entry is leased by ``cache``, so no prune removes it now
    value = stage.load(cache.put(stage.name, key, lambda d: stage.save(fresh, d)))
    rec = StageRecord(stage.name, "ran", key, time.perf_counter() - t0, peak)
    prog.done(f"{rec.seconds:.1f} s")
    return value, rec


def run_design(
    design: Design,
    out: str | Path | None = None,
    *,
    force: bool = False,
    stop_after: str = "report",
    cache_only: bool = False,
    quiet: bool = False,
    stream: TextIO | None = None,
    measure_memory: bool = False,
    cache_dir: str | Path | None = None,
    skip_current: bool = False,
) -> RunResult:
    """Run the stages of ``design`` up to ``stop_after`` and write the results folder.

    ``force`` recomputes every stage and lets the run write into a folder flexgage did not
    create (never deleting or overwriting a file flexgage did not write). ``cache_dir`` is
    the cache root (``--cache``; default :func:`flexgage.cache.cache_root`).

    ``skip_current`` (the command line's choice): when the results folder already holds
    exactly the results of this run — its ``run.json`` records the same results key
    (:func:`results_key`: every stage key, the resolved design, the code of flexgage and the
    library versions) and every file of its manifest is there, unchanged — nothing is
    loaded, computed or written; the records say ``cached`` and ``RunResult.values`` is
    empty (the summary comes from ``run.json``).

    Raises
    ------
    DesignError, MeshError, FemError, PlacementError, SynthesisError, OSError
        Every failure names its input; nothing is written to the results folder.
    """
    from placement.errors import PlacementError

    from .stages.tasks import plan

    stream = stream if stream is not None else sys.stderr
    outp = check_output_dir(output_dir(design, out), force)
    try:
        tasks = plan(design, stop_after)  # resolves every stage's inputs: cheap checks first
    except (DesignError, PlacementError) as exc:  # a key's value: name the file and line
        refused = design.refusal(str(exc))
        if refused == str(exc):
            raise
        raise DesignError(refused) from None
    root = check_writable(cache_root(outp, cache_dir), "cache folder", "--cache")  # before work
    with Cache(root) as cache:  # leases its entries until the end
        if skip_current and not force and not cache_only:
            current = _current_results(design, outp, tasks, cache)
            if current is not None:
                remove_leftovers(outp)  # a dead run's .R.tmp-*: removed by an up-to-date rerun too
                if not quiet:
                    for r in current.records:
                        if r.status == "cached":
                            Progress(r.name, stream=stream).message(f"cached ({r.key[:12]})")
                    Progress("output", stream=stream).message(f"up to date: {outp}")
                return current
        report = next((t for t in tasks if t.name == "report" and t.status == "run"), None)
        # the figures are drawn by a second process while the stages run, when the report
        # stage will be computed (not with --tracemalloc: it measures one process)
        draw = report is not None and not measure_memory and (
            force or not cache.has("report", report.key))
        with drawing(draw) as drawer:
            return _run(design, outp, tasks, cache, force=force, cache_only=cache_only,
                        quiet=quiet, stream=stream, measure_memory=measure_memory,
                        drawer=drawer)


def prefetch(modules: list[str]) -> threading.Thread | None:
    """Import ``modules`` on a daemon thread (None when there is nothing to import). The
    design run imports the modules of a stage (:attr:`flexgage.stages.base.Stage.imports`)
    that will be computed while the stage before it computes (the synthesis stage's
    python-control while the placement map's threads run numpy kernels without the GIL).
    An import that fails is left to the stage, which imports again and reports it.

    >>> prefetch([]) is None
    True
    """
    todo = [m for m in dict.fromkeys(modules) if m not in sys.modules]
    if not todo:
        return None

    def run() -> None:
        import importlib

        for m in todo:
            try:
                importlib.import_module(m)
            except Exception as exc:  # the stage's own import raises it again
                log.debug("prefetch of %s failed: %s", m, exc)

    t = threading.Thread(target=run, name="flexgage-prefetch", daemon=True)
    t.start()
    return t


def release_memory() -> None:
    """Return the memory freed by a stage to the operating system: pyarrow's pool (the
    placement table's buffers) and glibc's free heap (``malloc_trim``; numpy's temporaries of
    the FE and placement kernels). Without it the cold default run's peak RSS was 488 MB
    instead of 422 (the freed pages stay resident while the later stages add their own).
    A no-op where neither applies."""
    pa = sys.modules.get("pyarrow")
    if pa is not None:
        try:
            pa.default_memory_pool().release_unused()
        except Exception:  # an allocator without it: nothing to release
            pass
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL("libc.so.6").malloc_trim(0)
        except (OSError, AttributeError):  # not glibc
            pass


def _run(design: Design, outp: Path, tasks: list[Any], cache: Cache, *, force: bool,
         cache_only: bool, quiet: bool, stream: TextIO, measure_memory: bool,
         drawer: Drawer | None = None) -> RunResult:
    """The loop of :func:`run_design` over the planned ``tasks``, then the results folder.
    Each stage value is handed to ``drawer`` (:mod:`flexgage.drawing`) as soon as it exists,
    with the jobs of the report stage's figures that show it."""
    report = next((t for t in tasks if t.name == "report" and t.status == "run"), None)
    records: list[StageRecord] = []
    values: dict[str, Any] = {}
    keys: dict[str, str] = {}
    for task in tasks:
        stage = task.stage
        if task.status != "run":
            records.append(StageRecord(task.name, task.status, note=task.note))
            continue
        missing = [n for n in stage.needs if n not in values]
        if missing:
            records.append(StageRecord(task.name, "not run",
                                       note=f"needs the {missing[0]} stage"))
            continue
        prog = Progress(task.name, stream=stream, quiet=quiet)
        if cache_only and stage.name != "report":
            key = stage_key(stage, task.inputs, keys)
            entry = cache.get(stage.name, key)
            if entry is None:
                if stage.name == "mesh":
                    raise DesignError(f"{design.name} has no cached results in {outp}; run "
                                      "`flexgage run` first")
                prog.message("no cached result")
                records.append(StageRecord(task.name, "not run", key,
                                           note="no cached result; run `flexgage run`"))
                continue
        nxt = next((t for t in tasks[tasks.index(task) + 1:] if t.status == "run"), None)
        if nxt is not None and nxt.stage.imports and not cache_only and (
                force or not cache.has(nxt.name, nxt.key)):
            prefetch(list(nxt.stage.imports))  # imported while this stage computes
        value, rec = obtain(stage, task.inputs, values, keys, cache, force=force, progress=prog,
                            measure_memory=measure_memory)
        if rec.status == "ran":
            release_memory()
        if stage.check is not None:
            try:
                stage.check(DesignView(design, stage.check_reads, stage.name), value)
            except DesignError as exc:  # a key the mesh refuses: name the file and line
                raise DesignError(design.refusal(str(exc))) from None
        values[stage.name], keys[stage.name] = value, rec.key
        records.append(rec)
        if drawer is not None and report is not None and nxt is not None:
            # the figures of this value, drawn by the worker while the later stages run; of
            # the last stage before the report, the first job is drawn by the report stage
            # itself while the worker finishes its queue and draws the others (drawing.collect)
            from .stages.report import jobs

            todo = jobs(stage.name, value, report.inputs)
            for job in todo[1:] if nxt is report else todo:
                drawer.submit(job)

    summary = _summary(design, values)
    prog = Progress("output", stream=stream, quiet=quiet)
    inputs = [p for p in (design.path, design.mesh_file) if p is not None]
    with ResultsFolder(outp, force=force, inputs=inputs) as rf:
        _write_results(design, values, records, summary, rf)
        check_time_limit()  # a lost alarm must not publish a run that overran --timeout
        rf.commit()
    report_path = outp / "report.html" if "report" in values else None
    prog.message(f"wrote {outp}")
    return RunResult(outp, report_path, records, summary, values)


def _planned_stages(tasks) -> list[dict[str, str]]:
    """``run.json``'s stage list of a run of ``tasks`` in which every runnable stage gets its
    value (``done``), as :func:`_write_results` records it."""
    return [{"name": t.name, "status": "done" if t.status == "run" else t.status,
             "key": t.key, "note": t.note} for t in tasks]


def results_key(design: Design, stages: list[dict[str, str]]) -> str:
    """The key of a whole results folder: SHA-256 of the stage list of ``run.json`` (names,
    statuses, stage keys), the resolved design (which holds the ``[output]`` options) and the
    name of its file (``run.json`` and the report show it), the source of the flexgage
    package (writers, report templates) and the library versions."""
    return sha256_text("flexgage-results-2", canonical_json(stages), resolved_design_toml(design),
                       design.name, source_fingerprint("flexgage"), environment_fingerprint())


def _current_results(design: Design, outp: Path, tasks, cache: Cache) -> RunResult | None:
    """The :class:`RunResult` of a results folder that already holds this run's results
    (see :func:`run_design`, ``skip_current``), else None. The files' hashes were checked
    against the manifest by :func:`flexgage.outputs.check_output_dir`; a cache entry of the
    run that is present but damaged makes the folder not current either, so that the run
    recomputes and replaces it (a missing entry does not: the results need none)."""
    import json

    manifest = read_manifest(outp) if outp.is_dir() else None
    if not manifest or (outp / JOURNAL).exists() or not (outp / MANIFEST).is_file():
        return None
    try:
        recorded = json.loads((outp / "run.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    stages = _planned_stages(tasks)
    if (not isinstance(recorded, dict) or recorded.get("stages") != stages
            or recorded.get("results_key") != results_key(design, stages)
            or not all((outp / rel).is_file() for rel in manifest)):
        return None
    for t in tasks:
        entry = cache._dir(t.name, t.key) if t.status == "run" else None
        if entry is not None and entry.is_dir() and cache.check(entry, t.name, t.key):
            return None
    records = [StageRecord(t.name, "cached" if t.status == "run" else t.status, t.key,
                           note=t.note) for t in tasks]
    report = outp / "report.html"
    return RunResult(outp, report if "report.html" in manifest else None, records,
                     recorded.get("summary") or {})


def _summary(design: Design, values: Mapping[str, Any]) -> dict[str, Any]:
    """The headline numbers: mesh size, mode table, best gage, PES σ."""
    s: dict[str, Any] = {"design": design.name}
    mv = values.get("mesh")
    if mv is not None:
        s["mesh"] = {"nodes": mv.summary["nodes"], "shell_elements": mv.summary["shell_elements"]}
    modes = values.get("modes")
    if modes is not None:
        s["modes"] = [{"mode": k + 1, "frequency_hz": f, "label": lab} for k, (f, lab) in
                      enumerate(zip(modes.info["frequencies_hz"], modes.info["mode_labels"]))]
    if values.get("placement") is not None:
        s["best_gage"] = values["placement"].best[0]
    sv = values.get("synthesis")
    if sv is not None:
        s["pes"] = {"sigma_nm": sv.figures["pes_sigma_nm"], "method": sv.method}
    return s


def resolved_design_toml(design: Design) -> str:
    """The design with every default filled in and the mesh file as an absolute path, so
    ``flexgage run RESULTS/design.toml --out OTHER`` repeats the run from anywhere."""
    data = copy.deepcopy(design.data)
    if data["geometry"]["kind"] == "file":
        data["geometry"]["file"] = str(design.mesh_file.resolve())
    return "# The exact inputs of this run (defaults filled in).\n" + to_toml(data)


def _stable_status(status: str) -> str:
    """'ran' and 'cached' are the same result: record it as 'done' (byte-identical reruns)."""
    return "done" if status in ("ran", "cached") else status


def _write_results(design: Design, values: Mapping[str, Any], records: list[StageRecord],
                   summary: dict, rf: ResultsFolder) -> None:
    """The results folder: the resolved design, run.json, every stage's files, the report."""
    from .report import render_report
    from .stages import REGISTRY

    rf.write_text("design.toml", resolved_design_toml(design))
    stages = [{"name": r.name, "status": _stable_status(r.status), "key": r.key,
               "note": r.note} for r in records]
    rf.write_json("run.json", {"design": design.name, "stages": stages,
                               "results_key": results_key(design, stages), "summary": summary})
    options = design["output"]
    for name, stage in REGISTRY.items():
        if name in values and stage.publish is not None:
            stage.publish(values[name], values, rf, options)
    if "report" in values:
        rf.write_text("report.html", render_report(design, values, records, summary))


def summary_table(result: RunResult) -> str:
    """The short end-of-run table: stages, frequencies, best gage, PES σ, report path."""
    s = result.summary
    lines = ["", "stage       status    time"]
    for r in result.records:
        t = f"{r.seconds:6.1f} s" if r.status in ("ran", "cached") else ""
        lines.append(f"{r.name:<11} {r.status:<9} {t}")
    if s.get("modes"):
        lines.append("")
        lines.append(" mode  frequency (Hz)  type")
        for m in s["modes"]:
            lines.append(f" {m['mode']:>4}  {m['frequency_hz']:>14.1f}  {m['label']}")
    if s.get("best_gage"):
        b = s["best_gage"]
        lines.append("")
        lines.append(f"best gage: element {b['element']} ({b['region']}), {b['surface']} surface, "
                     f"theta = {b['theta_deg']:g} deg, {b['criterion']} = {b['cost']:.4g}")
    if s.get("pes"):
        p = s["pes"]
        lines.append(f"PES sigma: {p['sigma_nm']:.4g} nm (3 sigma {3 * p['sigma_nm']:.4g} nm), "
                     f"method {p['method']}")
    if result.report:
        lines.append("")
        lines.append(f"report: {result.report}")
    else:
        lines.append("")
        lines.append(f"results: {result.out}")
    return "\n".join(lines)
