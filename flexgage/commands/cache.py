"""``flexgage cache info|prune [--cache DIR | --out RESULTS]``: look after the stage cache.

``info`` lists the entries per stage, their size, entries that would not be served (and
why) and leftovers of runs that died. ``prune`` removes leftovers and invalid entries and,
on request, entries unused for a while (``--older-than DAYS``), all but the most recently
used per stage (``--keep N``), the least recently used above a size (``--max-size 2G``) or
everything (``--all``). Runs never prune by themselves; pruning while other runs use the
cache is safe (they recompute what vanished).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

NAME = "cache"
HELP = "show (info) or clean (prune) the stage cache"

def add_arguments(parser: argparse.ArgumentParser) -> None:
    from flexgage.argtypes import integer, memory, real

    parser.add_argument("action", choices=("info", "prune"), help="info: list; prune: remove")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--cache", metavar="DIR", default=None,
                       help="cache root (default: $FLEXGAGE_CACHE, else RESULTS/.flexgage-cache)")
    where.add_argument("--out", metavar="RESULTS", default=None,
                       help="results folder whose cache is meant (when no shared root is set)")
    parser.add_argument("--keep", type=integer(0), default=None, metavar="N",
                        help="prune: keep the N most recently used entries of every stage")
    parser.add_argument("--older-than", type=real(0), default=None, metavar="DAYS",
                        dest="older_than", help="prune: remove entries unused for DAYS days")
    parser.add_argument("--max-size", type=memory, default=None, metavar="SIZE",
                        dest="max_size", help="prune: least recently used first, down to SIZE")
    parser.add_argument("--all", action="store_true", dest="everything",
                        help="prune: remove every entry")
    parser.add_argument("--dry-run", action="store_true", dest="dry_run",
                        help="prune: list what would be removed")
    parser.add_argument("--json", action="store_true", help="info: machine-readable output")


def _human(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover


def run(args: argparse.Namespace) -> int:
    from flexgage.cache import CACHE_ENV, Cache, cache_root
    from flexgage.errors import DesignError

    if args.cache is None and args.out is None and not os.environ.get(CACHE_ENV):
        raise DesignError(f"cache {args.action}: give --cache DIR or --out RESULTS "
                          f"(or set {CACHE_ENV})")
    root = cache_root(args.out or ".", args.cache)
    if root.exists() and not root.is_dir():
        raise DesignError(f"cache {root} is not a folder")
    cache = Cache(root)
    if args.action == "info":
        if any(v is not None for v in (args.keep, args.older_than, args.max_size)) \
                or args.everything or args.dry_run:
            raise DesignError("cache info: --keep, --older-than, --max-size, --all and "
                              "--dry-run belong to `flexgage cache prune`")
        info = cache.info()
        if args.json:
            print(json.dumps(info, indent=2, sort_keys=True))
            return 0
        print(f"cache {info['root']}: {info['entries']} entries, {_human(info['bytes'])}")
        for stage, s in info["stages"].items():
            print(f"  {stage:<10} {s['entries']:4d} entries  {_human(s['bytes']):>10}")
        for bad in info["invalid"]:
            print(f"  invalid: {bad['entry']}: {bad['problem']}")
        if info["leftovers"]:
            print(f"  {len(info['leftovers'])} leftover temporary folder(s) of runs that died")
        return 0
    older = None if args.older_than is None else args.older_than * 86400.0
    removed = cache.prune(keep=args.keep, older_than_s=older, max_bytes=args.max_size,
                          everything=args.everything, dry_run=args.dry_run)
    verb = "would remove" if args.dry_run else "removed"
    if not getattr(args, "quiet", False):
        for p in removed:
            print(f"{verb} {p.name}", file=sys.stdout)
        print(f"cache {root}: {verb} {len(removed)} folder(s)", file=sys.stdout)
        if cache.in_use:
            print(f"cache {root}: kept {len(cache.in_use)} entr{'y' if len(cache.in_use) == 1 else 'ies'}"
                  " in use by a running flexgage", file=sys.stdout)
    return 0
