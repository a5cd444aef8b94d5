"""``flexgage example NAME --out DIR`` / ``flexgage example --list``: reproduce a worked
example of the seed textbooks (Gawronski ch. 2–6, 11–12; Chen et al. ch. 5–9) and write
``results.json`` with every computed value next to the published one."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from ..errors import DesignError

NAME = "example"
HELP = "reproduce a textbook worked example (computed vs published values)"

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", nargs="?", help="example name (see --list)")
    parser.add_argument("--out", type=Path, default=None,
                        help="results folder (default: ./example-NAME): new, empty or "
                             "flexgage's (see --overwrite)")
    parser.add_argument("--overwrite", action="store_true",
                        help="also write into a folder flexgage did not create, or replace "
                             "edited results (files flexgage did not write are never touched)")
    parser.add_argument("--list", action="store_true", help="list the available examples")
    parser.add_argument("--quick", action="store_true",
                        help="examples with a long full run (conway) re-certify their stored "
                             "result instead")
    parser.add_argument("--all", action="store_true",
                        help="run every example into OUT/NAME/ and write OUT/summary.json")


def _fmt(x):
    if x is None:
        return "-"
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, float):
        return f"{x:.6g}"
    return str(x)


def _counts_text(c: dict) -> str:
    """``"12 reproduced, 1 approximate, 0 missed; analogues 3 agree, 1 differ; 5 not counted"``."""
    txt = f"{c.get('reproduced', 0)} reproduced, {c.get('approximate', 0)} approximate, " \
          f"{c.get('missed', 0)} missed"
    if c.get("agrees", 0) or c.get("differs", 0):
        txt += f"; analogues {c.get('agrees', 0)} agree, {c.get('differs', 0)} differ"
    return txt + f"; {c.get('not counted', 0)} not counted"


def _per_seed(summary: dict) -> dict:
    out: dict[str, dict] = {}
    for s in summary.values():
        tot = out.setdefault(s["seed"], {})
        for k, n in s["counts"].items():
            tot[k] = tot.get(k, 0) + n
    return dict(sorted(out.items()))


def _agreement_text(a: dict) -> str:
    """``"of 40 printed numbers 31 within 1 %, 36 within 5 %; 3/3 limits met; 2/2 statements
    equal; 4 errata"``."""
    return (f"of {a['numbers']} printed numbers {a['within_1pct']} within 1 %, "
            f"{a['within_5pct']} within 5 %; {a['bounds_met']}/{a['bounds']} limits met; "
            f"{a['statements_equal']}/{a['statements']} statements equal; "
            f"{len(a['errata'])} errata")


def _per_seed_agreement(results: dict[str, dict]) -> dict:
    from .. import examples

    out: dict[str, list] = {}
    for res in results.values():
        out.setdefault(res.get("seed", res["name"].split("_")[0]), []).extend(res["values"])
    return {seed: examples.agreement(vals) for seed, vals in sorted(out.items())}


def run(args: argparse.Namespace) -> int:
    from .. import examples
    from ..outputs import ResultsFolder

    names = examples.example_names()
    if args.list:
        for n in names:
            mod = examples.load_example(n)
            print(f"{n:24s} {getattr(mod, 'TITLE', '')}")
        return 0
    if args.all:
        out = args.out if args.out is not None else Path("examples")
        # built aside and moved into place: nothing partial, files flexgage did not write kept
        with ResultsFolder(out, force=args.overwrite, option="--overwrite") as rf:
            _all(args, names, rf)
            rf.commit()
        print(f"wrote {Path(out) / 'summary.json'}")
        return 0
    if not args.name:
        raise DesignError("example: give an example NAME, --all or --list "
                          f"(available: {', '.join(names)})")
    if args.name not in names:
        raise DesignError(f"example: unknown example {args.name!r}; "
                          f"available: {', '.join(names)}")
    out = args.out if args.out is not None else Path(f"example-{args.name}")
    with ResultsFolder(out, force=args.overwrite, option="--overwrite") as rf:
        res = examples.run_example(args.name, rf.tmp, quick=args.quick)
        rf.commit()
    print(res.get("title", args.name))
    for v in res["values"]:
        rel = v.get("rel_error")
        rels = "" if rel is None else f"  rel.err {_fmt(rel)}"
        rec = "" if v.get("recomputed") is None else f"  recomputed {_fmt(v['recomputed'])}"
        print(f"  {v['key']}: published {_fmt(v['published'])}{rec}  flexgage "
              f"{_fmt(v['computed'])}{rels}  [{v.get('kind', 'seed')}: {v.get('status', '-')}]")
    print(_counts_text(res.get("counts") or examples.count(res["values"])))
    print(f"wrote {Path(out) / 'results.json'}")
    return 0


def _all(args: argparse.Namespace, names: list[str], rf) -> None:
    """``--all``: every example into ``rf``'s NAME/, then ``summary.json``."""
    from .. import examples

    summary, results = {}, {}
    for n in names:
        res = examples.run_example(n, rf.tmp / n, quick=args.quick)
        results[n] = res
        errs = [v["rel_error"] for v in res["values"]
                if v.get("rel_error") is not None and v.get("kind", "seed") == "seed"]
        flat = [e for x in errs for e in (x if isinstance(x, list) else [x])]
        counts = res.get("counts") or examples.count(res["values"])
        summary[n] = {"title": res.get("title", n), "seed": res.get("seed", n.split("_")[0]),
                      "values": len(res["values"]), "counts": counts,
                      "max_rel_error": max(flat) if flat else None,
                      "quick": res.get("quick")}
        print(f"{n:24s} {len(res['values']):3d} values  {_counts_text(counts)}")
    per_seed = _per_seed(summary)
    print("per seed (values the seed prints; analogues and non-seed values apart):")
    for seed, c in per_seed.items():
        print(f"  {seed:10s} {_counts_text(c)}")
    agree = _per_seed_agreement(results)
    print("against the values as printed (seed values; relative error to the printed "
          "number, whatever the stated tolerance):")
    for seed, a in agree.items():
        print(f"  {seed:10s} {_agreement_text(a)}")
    rf.write_text("summary.json", json.dumps(
        {"examples": summary, "per_seed": per_seed, "printed_agreement": agree}, indent=2) + "\n")
