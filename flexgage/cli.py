"""The ``flexgage`` command line: discovers sub-commands in :mod:`flexgage.commands`.

Project errors (:data:`flexgage.errors.USER_ERRORS`), invalid options, ``--timeout`` and a
refused memory estimate (``--max-memory``) end with one line on stderr and exit status 2;
Ctrl-C with status 130, SIGTERM with 143 (after the atomic writers cleaned up, see
:mod:`flexgage.limits`); ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from collections.abc import Sequence

from . import __version__, commands
from .errors import USER_ERRORS


class _Parser(argparse.ArgumentParser):
    """Invalid options end with one line (``flexgage synth: error: argument --modes: ...``)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _limits(parser: argparse.ArgumentParser, default) -> None:
    """``--timeout`` and ``--max-memory``, accepted before and after the sub-command."""
    from .argtypes import memory, seconds

    parser.add_argument("--timeout", type=seconds, default=default, metavar="SECONDS",
                        help="stop with an error after this wall time (nothing partial is left)")
    parser.add_argument("--max-memory", type=memory, default=default, metavar="SIZE",
                        dest="max_memory",
                        help="refuse computations estimated above SIZE (e.g. 8G; default "
                             "half of the machine's memory, or $FLEXGAGE_MAX_MEMORY)")


def _command_modules() -> list:
    mods = []
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        mods.append(importlib.import_module(f"{commands.__name__}.{info.name}"))
    return mods


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="flexgage",
        description="Thin flexure FE model -> modes -> strain-gage placement -> controller.",
    )
    parser.add_argument("--version", action="version", version=f"flexgage {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-q", "--quiet", action="store_true", help="only errors")
    verbosity.add_argument("-v", "--verbose", action="store_true", help="more logging")
    _limits(parser, None)
    after = _Parser(add_help=False)
    _limits(after, argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _command_modules():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP, parents=[after])
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.ERROR if args.quiet else logging.DEBUG if args.verbose else logging.INFO
    logging.basicConfig(level=level, format="%(message)s", stream=sys.stderr)
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    import contextlib
    import os

    from fem.resources import MEMORY_ENV, format_bytes, max_memory
    from .limits import Terminated, TimeLimitExceeded, guarded

    memory = contextlib.nullcontext()
    saved_env = os.environ.get(MEMORY_ENV)
    if args.max_memory is not None:
        os.environ[MEMORY_ENV] = str(args.max_memory)  # also for worker processes
        memory = max_memory(args.max_memory)
    try:
        with guarded(args.timeout), memory:
            return int(args._run(args) or 0)
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("flexgage: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        if args.debug:
            raise
        print(f"flexgage: {exc}", file=sys.stderr)
        return 128 + exc.signum
    except TimeLimitExceeded as exc:
        if args.debug:
            raise
        print(f"flexgage: error: {exc}; nothing was written", file=sys.stderr)
        return 2
    except MemoryError:
        if args.debug:
            raise
        from fem.resources import memory_limit

        limit, source = memory_limit()
        print(f"flexgage: error: out of memory (the limit is {format_bytes(limit)}, {source}); "
              "nothing was written; use a smaller model or a larger --max-memory",
              file=sys.stderr)
        return 2
    except USER_ERRORS as exc:
        if args.debug:
            raise
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"flexgage: error: {msg}", file=sys.stderr)
        return 2
    finally:
        if args.max_memory is not None:  # main() may run again in this process (tests)
            if saved_env is None:
                os.environ.pop(MEMORY_ENV, None)
            else:
                os.environ[MEMORY_ENV] = saved_env
