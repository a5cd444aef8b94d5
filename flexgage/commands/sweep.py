"""``flexgage sweep DESIGN.toml STUDY.toml [--out DIR] [--executor serial|process|dask]
[--scheduler ADDRESS] [--workers N]``: a design study (grid, sample, Monte Carlo or
optimization; see docs/studies.md).

Exit status 0 when the study ran (failed variants are rows of the table with their reason),
2 for bad input (one line naming the file and key), 1 when a task hit an internal error
(a bug; the traceback is in ``DIR/study.json``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

NAME = "sweep"
HELP = "design study: parameter grid, space-filling sample, tolerance Monte Carlo or optimization"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from flexgage.argtypes import integer

    parser.add_argument("design", help="design file (TOML)")
    parser.add_argument("study", help="study file (TOML; see docs/studies.md)")
    parser.add_argument("--out", default=None,
                        help="results folder (default: STUDY-results next to the study file)")
    parser.add_argument("--executor", choices=("serial", "process", "dask"), default="process",
                        help="where the stage tasks run (default: process, a pool on this machine)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="dask scheduler address, e.g. tcp://host:8786 (default: a LocalCluster)")
    parser.add_argument("--workers", type=integer(1), default=None, metavar="N",
                        help="worker processes (default: the CPUs of this machine)")
    parser.add_argument("--cache", default=None, metavar="DIR",
                        help="stage cache root shared with other runs and studies (default: "
                             "$FLEXGAGE_CACHE, else OUT/.flexgage-cache); on a cluster, a "
                             "folder every worker sees")


def run(args: argparse.Namespace) -> int:
    from flexgage.design import load_design
    from flexgage.study import load_study, run_study

    if args.executor == "process":  # the workers' imports overlap the checks of the files
        from flexgage.study.executors import prestart_pool

        prestart_pool()
    design = load_design(args.design)
    study = load_study(args.study, design)
    out = Path(args.out) if args.out else Path(args.study).with_name(Path(args.study).stem + "-results")
    quiet = bool(getattr(args, "quiet", False))
    res = run_study(design, study, out, executor=args.executor, workers=args.workers,
                    scheduler=args.scheduler, cache_dir=args.cache, quiet=quiet)
    if not quiet:
        c = res.counts
        print(f"{len(res.rows)} variants ({len(res.failed)} failed) in {res.seconds:.1f} s on "
              f"{res.executor}", file=sys.stdout)
        print(f"stage tasks: {c['tasks']} distinct, {c['computed']} computed, "
              f"{c['reused']} reused from the cache", file=sys.stdout)
        if res.best is not None:
            print(f"best: variant {res.best['variant']}, {study.options['objective']} = "
                  f"{res.best['objective']:.6g} -> {res.out / 'best_design.toml'}", file=sys.stdout)
        print(f"report: {res.out / 'study.html'}", file=sys.stdout)
    if res.errors:
        print(f"flexgage: error: {len(res.errors)} task(s) hit an internal error (a bug), first: "
              f"{res.errors[0].reason}; tracebacks in {res.out / 'study.json'}", file=sys.stderr)
        return 1
    return 0
