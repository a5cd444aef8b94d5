"""``flexgage place MODAL.npz [--config placement.toml] --out DIR``: strain-gage placement maps.

Reads modal data (``modal.npz`` + JSON sidecar, docs/architecture.md "Modal data"), evaluates the
placement criteria on every candidate (elements of the chosen regions x surface x angle)
and writes ``placement.parquet`` (every candidate), ``placement.csv`` (the best candidate of
every element), ``placement.json``, figures and ``placement.vtu`` into DIR; ``--full-csv``
also writes every candidate as text (``placement_full.csv``).
"""

from __future__ import annotations

import argparse
import logging
import pickle
import time
from pathlib import Path

NAME = "place"
HELP = "strain-gage placement maps from modal data (Oldham LQG, approximation, gramian, Gawronski)"

log = logging.getLogger("flexgage.place")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("modal", metavar="MODAL.npz", help="modal data file (fem.save_modal format)")
    parser.add_argument("--config", metavar="placement.toml", default=None, help="placement parameters (default: Oldham Table 1)")
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="output folder: new, empty or flexgage's (see --overwrite)")
    parser.add_argument("--overwrite", action="store_true",
                        help="also write into a folder flexgage did not create, or replace "
                             "edited results (files flexgage did not write are never touched)")
    parser.add_argument("--full-csv", action="store_true",
                        help="also write every candidate as text (placement_full.csv; the full table is always in placement.parquet)")


#: What the drawing worker of ``flexgage place`` imports before its first job (not the design
#: run's 3-D mode pictures).
WARM = ("matplotlib.backends.backend_agg", "placement.figures")


def run(args: argparse.Namespace) -> int:
    from flexgage.drawing import Job, collect, drawing
    from placement.config import load_config

    inputs = [args.modal, Path(args.modal).with_suffix(".json")] + ([args.config] if args.config else [])
    t0 = time.perf_counter()
    # The figures are drawn by a second process (flexgage.drawing), started first (before the
    # configuration is read, which imports numpy; stopped at once if it turns figures off):
    # it starts its interpreter, imports matplotlib and sets up its fonts on the second core
    # while this process imports, reads and loads the compiled kernels (one core); it draws
    # as soon as the map's ranking criterion and the figures' curves are complete
    # (run_placement's ``ranked``), while the map's other criteria are computed and this
    # process writes the table, CSV, JSON and VTU. The same function draws them here when
    # there is no worker (FLEXGAGE_DRAW_WORKER=0, not POSIX).
    with drawing(warm=WARM) as drawer:
        cfg = load_config(args.config)
        if drawer is not None and not cfg.figures:
            drawer.close(terminate=True)  # not waiting for its imports
            drawer = None
        if drawer is not None:
            drawer.submit(Job("warm", "placement.figures:warm_figures", ()))
        from flexgage.outputs import ResultsFolder, check_output_dir

        check_output_dir(args.out, args.overwrite, "--overwrite")  # refused before any work is done
        from fem.modal_data import load_modal
        from flexgage.progress import Progress
        from placement.report import figure_data, figure_summary, write_all
        from placement.run import run_placement

        data = load_modal(args.modal)
        prog = Progress("placement", quiet=bool(getattr(args, "quiet", False)))
        drawn: list[Job] = []  # the figures' job, submitted as soon as the ranking is known

        def ranked(r) -> None:  # the ranking and figure criteria are done, the others not yet
            drawn.append(Job("placement", "placement.figures:figure_job", (figure_data(r, data), figure_summary(r.summary))))
            drawer.submit(drawn[0])

        res = run_placement(data, cfg, lambda done, total: prog.update(done, total, "elements"),
                            ranked=ranked if drawer is not None and cfg.figures else None)
        pngs = None
        if cfg.figures:
            job = Job("placement", "placement.figures:figure_job", (figure_data(res, data), figure_summary(res.summary)))
            if drawn and pickle.dumps(drawn[0].args) != pickle.dumps(job.args):  # never expected
                log.debug("placement: the figures drawn from the ranking differ from the result's; drawn again")
                drawer.result(drawn[0].id)
                job = Job("placement-final", job.func, job.args)
            if drawer is not None:
                drawer.submit(job)  # ignored when submitted already

            def pngs() -> dict[str, bytes]:
                return {name: png for name, png, _ in collect([job])}

        with ResultsFolder(args.out, force=args.overwrite, inputs=inputs, option="--overwrite") as rf:
            written = write_all(res, data, rf.tmp, full_csv=args.full_csv, pngs=pngs)
            out = rf.commit()
    b = res.summary["best"][0]
    log.info(
        "placement: %d candidates in %.1f s; best %s = %.4g at element %d (%s, %s surface, theta = %g deg)",
        res.candidates.size, time.perf_counter() - t0, res.rank_by, b[res.rank_by], b["element"], b["region"], b["surface"], b["theta_deg"],
    )
    for f in written:
        log.debug("wrote %s", out / f.relative_to(rf.tmp))
    return 0
