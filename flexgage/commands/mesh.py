"""``flexgage mesh [DESIGN.toml] [--out DIR] [--force]``: only the mesh stage.

Builds (or reads) the geometry of the design, checks its regions and node sets against the
design, and writes ``mesh.json``, ``mesh.vtu`` and a report with the model summary.
"""

from __future__ import annotations

import argparse

from .run import add_common, execute

NAME = "mesh"
HELP = "build or read the design's mesh, check it against the design, write mesh.vtu"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser)
    from .run import FORCE_HELP

    parser.add_argument("--force", action="store_true", help=FORCE_HELP)


def run(args: argparse.Namespace) -> int:
    return execute(args, stop_after="mesh")
