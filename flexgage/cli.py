"""The ``flexgage`` command line: discovers sub-commands in :mod:`flexgage.commands`.

Project errors (:func:`flexgage.errors.user_errors`) end with one line on stderr and exit
status 2; Ctrl-C with status 130; ``--debug`` shows the traceback instead. ``-q``, ``-v``
and ``--debug`` may stand before or after the sub-command.

Start-up is cheap (``flexgage --version`` and ``--help`` import no library): the command
modules import only the standard library at the top, and only the chosen command's
arguments are built.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

from . import __version__, commands

__all__ = ["main", "build_parser"]


def _command_modules() -> dict[str, ModuleType]:
    mods = {}
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            mod = importlib.import_module(f"{commands.__name__}.{info.name}")
            mods[mod.NAME] = mod
    return mods


def _global_options(parser: argparse.ArgumentParser, suppress: bool) -> None:
    """``--debug``, ``-q``, ``-v``; after the sub-command their defaults are suppressed so that
    they do not reset what was given before it."""
    default = argparse.SUPPRESS if suppress else False
    parser.add_argument("--debug", action="store_true", default=default,
                        help="show tracebacks on errors")
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-q", "--quiet", action="store_true", default=default,
                           help="only errors")
    verbosity.add_argument("-v", "--verbose", action="store_true", default=default,
                           help="more logging")


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The parser; of the sub-commands only the one named in ``argv`` gets its arguments."""
    parser = argparse.ArgumentParser(
        prog="flexgage",
        description="Thin flexure FE model -> modes -> strain-gage placement -> controller.",
    )
    parser.add_argument("--version", action="version", version=f"flexgage {__version__}")
    _global_options(parser, suppress=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    mods = _command_modules()
    chosen = next((a for a in argv if a in mods), None)
    for name, mod in mods.items():
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        if name == chosen:
            _global_options(p, suppress=True)
            mod.add_arguments(p)
            p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    level = logging.ERROR if args.quiet else logging.DEBUG if args.verbose else logging.INFO
    logging.basicConfig(level=level, format="%(message)s", stream=sys.stderr)
    if args.quiet and args.verbose:
        parser.error("-q/--quiet and -v/--verbose exclude each other")
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("flexgage: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        from .errors import user_errors

        if args.debug or not isinstance(exc, user_errors()):
            raise
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"flexgage: error: {msg}", file=sys.stderr)
        return 2
