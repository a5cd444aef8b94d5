"""``flexgage run [DESIGN.toml] [--out DIR] [--force] [--stage STAGE]``: the design run.

mesh -> modes -> placement -> synthesis -> report. Without a design file it runs the
embedded default design (the bundled example suspension). Prints a summary table and the
report path at the end.
"""

from __future__ import annotations

import argparse
import sys

NAME = "run"
HELP = "geometry-in design run: mesh -> modes -> placement -> synthesis -> report"


def add_common(parser: argparse.ArgumentParser, design_optional: bool = True) -> None:
    """Arguments shared by ``run``, ``mesh`` and ``report``."""
    if design_optional:
        parser.add_argument("design", nargs="?", default=None,
                            help="design file (TOML); default: the bundled example suspension")
    else:
        parser.add_argument("design", help="design file (TOML)")
    parser.add_argument("--out", default=None,
                        help="results folder (default: output.dir of the design)")
    parser.add_argument("--cache", default=None, metavar="DIR",
                        help="stage cache root, may be shared by many results folders "
                             "(default: $FLEXGAGE_CACHE, else OUT/.flexgage-cache)")


#: What ``--force`` does for the design-run commands.
FORCE_HELP = ("recompute every stage (ignore the cache) and write into a folder flexgage did "
              "not create or whose results were edited (files flexgage did not write are "
              "never deleted or overwritten)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    parser.add_argument("--force", action="store_true", help=FORCE_HELP)
    from flexgage.stages import NAMES

    parser.add_argument("--stage", choices=NAMES, default="report",
                        help="stop after this stage (default: report, the whole run)")


def execute(args: argparse.Namespace, stop_after: str = "report", cache_only: bool = False) -> int:
    from flexgage.design import load_design
    from flexgage.pipeline import run_design, summary_table

    design = load_design(args.design)
    quiet = bool(getattr(args, "quiet", False))
    result = run_design(design, args.out, force=bool(getattr(args, "force", False)),
                        stop_after=stop_after, cache_only=cache_only, quiet=quiet,
                        cache_dir=getattr(args, "cache", None), skip_current=True)
    if not quiet:
        print(summary_table(result), file=sys.stdout)
    return 0


def run(args: argparse.Namespace) -> int:
    return execute(args, stop_after=args.stage)
