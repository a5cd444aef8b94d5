"""The geometry-in design run: mesh -> modes -> placement -> synthesis -> report.

:func:`run_design` executes the stages of a validated :class:`~flexgage.design.Design`.
Each stage's result is cached by a content hash of its inputs in
``<out>/.flexgage-cache/`` (see :mod:`flexgage.cache`), so a rerun redoes only the stages
whose inputs changed; ``force=True`` ignores the cache. ``stop_after`` ends the run after a
stage (the stage commands ``flexgage mesh`` and ``flexgage run --stage``);
``cache_only=True`` renders from cached results only (``flexgage report``).

The results folder (:mod:`flexgage.outputs`) is written only when every requested stage has
succeeded, atomically; a failure or Ctrl-C leaves the previous results untouched.

The stage functions themselves live in :mod:`flexgage.stages`; this module orders them,
computes keys, talks to the cache and writes the results.
"""

from __future__ import annotations

import json
import logging
import sys
import time
import tracemalloc
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from . import stages
from .cache import Cache, cache_root, code_fingerprint
from .design import Design, canonical_json, sha256_text
from .errors import DesignError
from .outputs import ResultsFolder, check_output_dir
from .progress import Progress

__all__ = ["STAGES", "StageRecord", "RunResult", "run_design", "output_dir"]

log = logging.getLogger("flexgage")

#: Stage names in execution order.
STAGES: tuple[str, ...] = ("mesh", "modes", "placement", "synthesis", "report")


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

    def record(self, name: str) -> StageRecord:
        return next(r for r in self.records if r.name == name)


def output_dir(design: Design, out: str | Path | None) -> Path:
    """The results folder: ``--out`` if given, else ``output.dir`` of the design."""
    if out is not None:
        return Path(out).expanduser().absolute()
    return design.resolve(design["output"]["dir"]).absolute()


def _src(*modules: str) -> str:
    """SHA-256 of flexgage's own stage modules (their wiring is part of a stage's result)."""
    import hashlib

    h = hashlib.sha256()
    here = Path(__file__).parent
    for m in modules:
        h.update((here / f"{m}.py").read_bytes())
    return h.hexdigest()


def _key(stage: str, *parts: Any) -> str:
    return sha256_text(stage, *[p if isinstance(p, str) else canonical_json(p) for p in parts])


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
) -> RunResult:
    """Run the stages of ``design`` up to ``stop_after`` and write the results folder.

    ``force`` recomputes every stage and lets the run write into a folder flexgage did not
    create (never deleting or overwriting a file flexgage did not write). ``cache_dir`` is
    the cache root (``--cache``; default :func:`flexgage.cache.cache_root`).

    Raises
    ------
    DesignError, MeshError, FemError, PlacementError, SynthesisError, OSError
        Every failure names its input; nothing is written to the results folder.
    """
    if stop_after not in STAGES:
        raise DesignError(f"--stage {stop_after!r}: allowed are {', '.join(STAGES)}")
    stream = stream if stream is not None else sys.stderr
    outp = check_output_dir(output_dir(design, out), force)
    stages.precheck(design)  # cheap checks of the inputs (files, suspension parameters)
    cache = Cache(cache_root(outp, cache_dir))
    last = STAGES.index(stop_after)
    records: list[StageRecord] = []
    ctx: dict[str, Any] = {"design": design}

    def want(name: str) -> bool:
        return STAGES.index(name) <= last

    def run_stage(name: str, key: str, compute, load) -> Any:
        prog = Progress(name, stream=stream, quiet=quiet)
        entry = None if force else cache.get(name, key)
        log.debug("%s: input hash %s, cache %s", name, key[:16],
                  "ignored (--force)" if force else ("hit" if entry else "miss"))
        t0 = time.perf_counter()
        if entry is not None:
            value = load(entry)
            rec = StageRecord(name, "cached", key, time.perf_counter() - t0)
            prog.message(f"cached ({key[:12]})")
        else:
            if cache_only and name == "mesh":
                raise DesignError(
                    f"{design.name} has no cached results in {outp}; run `flexgage run` first"
                )
            if cache_only and name != "report":
                prog.message("no cached result")
                records.append(StageRecord(name, "not run", key,
                                           note="no cached result; run `flexgage run`"))
                return stages.Unavailable("no cached result")
            if measure_memory:
                tracemalloc.start()
            peak = None
            try:
                value = compute(prog)
            except stages.StageUnavailable as exc:
                if name == "mesh":
                    raise DesignError(str(exc)) from None
                prog.message(f"unavailable: {exc}")
                log.warning("%s stage unavailable: %s", name, exc)
                records.append(StageRecord(name, "unavailable", key, note=str(exc)))
                return stages.Unavailable(str(exc))
            finally:
                if measure_memory:
                    peak = tracemalloc.get_traced_memory()[1] / 2**20
                    tracemalloc.stop()
            cache.put(name, key, value.save)
            value = load(cache.get(name, key))  # exactly what later runs will see
            rec = StageRecord(name, "ran", key, time.perf_counter() - t0, peak)
            prog.done(f"{rec.seconds:.1f} s")
        records.append(rec)
        return value

    # -- mesh -------------------------------------------------------------------------------
    geo = design["geometry"]
    mesh_key = _key("mesh", geo, stages.input_file_hash(design), code_fingerprint("meshes"),
                    _src("stages", "meshstore"))
    built: dict[str, Any] = {}

    def compute_mesh(prog: Progress):
        with prog.ticker("building the geometry" if geo["kind"] == "suspension" else
                         f"reading {design.mesh_file}"):
            g = stages.build_geometry(design)
        built["geometry"] = g
        return g

    ctx["mesh"] = run_stage("mesh", mesh_key, compute_mesh, stages.load_mesh_entry)
    stages.check_design_against_mesh(design, ctx["mesh"])

    # -- modes ------------------------------------------------------------------------------
    modes_key = _key("modes", mesh_key, design["materials"], design["supports"],
                     design["modes"], {k: geo[k] for k in ("sections", "head_point",
                                                          "head_node_set", "pivot")},
                     code_fingerprint("meshes", "fem"), _src("stages"))
    if want("modes"):
        def compute_modes(prog: Progress):
            g = built.get("geometry")
            if g is None:  # the mesh came from the cache: rebuild the model's inputs
                g = stages.build_geometry(design)
            return stages.compute_modes(design, g, prog)

        ctx["modes"] = run_stage("modes", modes_key, compute_modes, stages.load_modes_entry)

    # -- placement --------------------------------------------------------------------------
    pl = design["placement"]
    place_key = _key("placement", modes_key, pl, code_fingerprint("fem", "placement"),
                     _src("stage_placement"))
    have_modes = getattr(ctx.get("modes"), "available", True) and "modes" in ctx
    if want("placement"):
        if pl["enabled"] and not have_modes:
            records.append(StageRecord("placement", "not run", note="needs the modes stage"))
        elif pl["enabled"]:
            ctx["placement"] = run_stage(
                "placement", place_key,
                lambda prog: stages.compute_placement(design, ctx["modes"], prog, ctx["mesh"]),
                stages.load_placement_entry)
        else:
            records.append(StageRecord("placement", "disabled"))

    # -- synthesis --------------------------------------------------------------------------
    sy = design["synthesis"]
    synth_key = _key("synthesis", modes_key, place_key if pl["enabled"] else "", sy,
                     code_fingerprint("fem", "synthesis"), _src("stage_synthesis"))
    if want("synthesis"):
        if sy["enabled"] and not have_modes:
            records.append(StageRecord("synthesis", "not run", note="needs the modes stage"))
        elif sy["enabled"]:
            ctx["synthesis"] = run_stage(
                "synthesis", synth_key,
                lambda prog: stages.compute_synthesis(design, ctx["modes"], ctx.get("placement"), prog),
                stages.load_synthesis_entry)
        else:
            records.append(StageRecord("synthesis", "disabled"))

    # -- report (figures are cached too: they only depend on the stage keys) ---------------
    done = [r.name for r in records if r.status in ("ran", "cached")]
    fig_key = _key("report", mesh_key, modes_key if "modes" in done else "",
                   place_key if "placement" in done else "", synth_key if "synthesis" in done else "",
                   design["output"], done, code_fingerprint("flexgage"))
    for name in STAGES[last + 1:-1]:
        records.append(StageRecord(name, "not run", note=f"stopped after {stop_after}"))
    if True:  # the report is always rendered, with whatever stages ran
        ctx["figures"] = run_stage("report", fig_key,
                                   lambda prog: stages.compute_figures(design, ctx, prog),
                                   stages.load_figures_entry)

    # -- write the results folder -----------------------------------------------------------
    summary = stages.summary(design, ctx)
    prog = Progress("output", stream=stream, quiet=quiet)
    report_path = None
    inputs = [p for p in (design.path, design.mesh_file) if p is not None]
    with ResultsFolder(outp, force=force, inputs=inputs) as rf:
        stages.write_results(design, ctx, records, rf)
        if "figures" in ctx:
            from .report import render_report

            html = render_report(design, ctx, records, summary)
            rf.write_text("report.html", html)
        rf.commit()
    if "figures" in ctx:
        report_path = outp / "report.html"
    prog.message(f"wrote {outp}")
    return RunResult(outp, report_path, records, summary)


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


def _dump(obj: Any) -> str:  # pragma: no cover - debugging aid
    return json.dumps(obj, indent=1, default=str)
