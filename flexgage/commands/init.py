"""``flexgage init [PATH] [--force]``: write a commented example design file.

The example is the embedded default design (the bundled example suspension) with every key
and its default, so ``flexgage run PATH`` reproduces ``flexgage run``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from importlib import resources
from pathlib import Path

NAME = "init"
HELP = "write a commented example design file (default: design.toml)"


def example_text() -> str:
    """The commented example design (``flexgage/templates/design.toml``)."""
    return resources.files("flexgage").joinpath("templates/design.toml").read_text("utf-8")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", nargs="?", default="design.toml", help="file to write")
    parser.add_argument("--force", action="store_true", help="overwrite an existing file")


def run(args: argparse.Namespace) -> int:
    from flexgage.errors import DesignError

    path = Path(args.path)
    if path.is_symlink():  # followed, as a symlinked --out: the link is the user's, kept
        path = path.resolve()
    if path.exists() and not args.force:
        raise DesignError(f"{path} exists; use --force to overwrite it")
    if path.is_dir():
        raise DesignError(f"{path} is a folder; give a file name such as {path / 'design.toml'}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(example_text())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    if not getattr(args, "quiet", False):
        print(f"wrote {path}; run it with: flexgage run {path}")
    return 0
