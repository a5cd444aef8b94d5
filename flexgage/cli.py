"""The ``flexgage`` command line: discovers sub-commands in :mod:`flexgage.commands`.

Project errors (:func:`flexgage.errors.user_errors`), invalid options, ``--timeout`` and a
refused memory estimate (``--max-memory``) end with one line on stderr and exit status 2;
Ctrl-C with status 130, SIGTERM with 143 (after the atomic writers cleaned up, see
:mod:`flexgage.limits`); ``--debug`` shows the traceback instead. ``-q``, ``-v``, ``--debug``,
``--timeout`` and ``--max-memory`` may stand before or after the sub-command.

Start-up is cheap (``flexgage --version`` and ``--help`` import no library): the command
modules import only the standard library at the top, and only the chosen command's
arguments are built.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import re
import sys
from collections.abc import Sequence
from types import ModuleType

from . import __version__, commands

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """Invalid options end with one line (``flexgage synth: error: argument --modes: ...``)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # ``--thickness -1e-4`` is a (negative) value, as argparse already takes ``-0.5``: its
        # own pattern misses exponents and said "expected one argument" (no option is numeric)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _command_modules() -> dict[str, ModuleType]:
    mods = {}
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            mod = importlib.import_module(f"{commands.__name__}.{info.name}")
            mods[mod.NAME] = mod
    return mods


def _global_options(parser: argparse.ArgumentParser, suppress: bool) -> None:
    """``--debug``, ``-q``, ``-v``, ``--timeout``, ``--max-memory``; after the sub-command
    their defaults are suppressed so that they do not reset what was given before it."""
    from .argtypes import memory, seconds

    flag = argparse.SUPPRESS if suppress else False
    value = argparse.SUPPRESS if suppress else None
    parser.add_argument("--debug", action="store_true", default=flag,
                        help="show tracebacks on errors")
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-q", "--quiet", action="store_true", default=flag,
                           help="only errors")
    verbosity.add_argument("-v", "--verbose", action="store_true", default=flag,
                           help="more logging")
    parser.add_argument("--timeout", type=seconds, default=value, metavar="SECONDS",
                        help="stop with an error after this wall time (nothing partial is left)")
    parser.add_argument("--max-memory", type=memory, default=value, metavar="SIZE",
                        dest="max_memory",
                        help="refuse computations estimated above SIZE (e.g. 8G; default "
                             "half of the machine's memory, or $FLEXGAGE_MAX_MEMORY)")


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The parser; of the sub-commands only the one named in ``argv`` gets its arguments."""
    parser = _Parser(
        prog="flexgage",
        description="Thin flexure FE model -> modes -> strain-gage placement -> controller.",
    )
    parser.add_argument("--version", action="version", version=f"flexgage {__version__}")
    _global_options(parser, suppress=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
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
    """Run the command of ``argv`` (default ``sys.argv[1:]``); returns the exit status.

    Called as the program (``argv`` None: the ``flexgage`` script, ``python -m flexgage``),
    the objects alive when the command ends are frozen (``gc.freeze``): the interpreter's
    shutdown then does not scan them again (numba's compiler objects alone: 0.15-0.2 s;
    ``flexgage place`` 1 deg, interleaved A/B, load 5.7: 4.28 -> 3.81 s wall, 6.50 -> 5.80 s
    CPU, 2026-12-25); the atexit handlers run as usual.
    """
    if argv is None:
        try:
            return _main(sys.argv[1:])
        finally:
            import gc

            gc.freeze()
    return _main(list(argv))


def _main(argv: list[str]) -> int:
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if args.quiet and args.verbose:
        parser.error("-q/--quiet and -v/--verbose exclude each other")
    level = logging.ERROR if args.quiet else logging.DEBUG if args.verbose else logging.INFO
    logging.basicConfig(level=level, format="%(message)s", stream=sys.stderr)
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    import contextlib
    import os

    from .limits import Terminated, TimeLimitExceeded, guarded

    memory = contextlib.nullcontext()
    env_name = "FLEXGAGE_MAX_MEMORY"  # fem.resources.MEMORY_ENV (imported only when needed)
    saved_env = os.environ.get(env_name)
    if args.max_memory is not None:
        from fem.resources import max_memory

        os.environ[env_name] = str(args.max_memory)  # also for worker processes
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
        from fem.resources import format_bytes, memory_limit

        limit, source = memory_limit()
        print(f"flexgage: error: out of memory (the limit is {format_bytes(limit)}, {source}); "
              "nothing was written; use a smaller model or a larger --max-memory",
              file=sys.stderr)
        return 2
    except Exception as exc:
        from .errors import user_errors

        if args.debug or not isinstance(exc, user_errors(loaded_only=True)):  # raised: its module is loaded
            raise
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"flexgage: error: {msg}", file=sys.stderr)
        return 2
    finally:
        if args.max_memory is not None:  # main() may run again in this process (tests)
            if saved_env is None:
                os.environ.pop(env_name, None)
            else:
                os.environ[env_name] = saved_env
