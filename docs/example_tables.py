"""Render the "Computed vs published" section of docs/synthesis-textbook.md from the output of
``flexgage example --all --out DIR``:

    python docs/example_tables.py DIR > section.md

One table per example (published | recomputed | flexgage | rel. error | status | note), then
the per-seed counts of ``DIR/summary.json`` and the per-seed agreement with the values as
printed (``flexgage.examples.agreement``, recomputed from the results files).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _f(x) -> str:
    if x is None:
        return "–"
    if isinstance(x, list):
        return ", ".join(_f(v) for v in x[:8]) + (" …" if len(x) > 8 else "")
    if isinstance(x, float):
        return f"{x:.5g}"
    return str(x)


def _err(v) -> str:
    e = v.get("rel_error")
    if e is None:
        return "–"
    e = max(abs(x) for x in e) if isinstance(e, list) else abs(e)
    return f"{e:.1e}"


def main(folder: str) -> None:
    from flexgage.examples import agreement

    root = Path(folder)
    summary = json.loads((root / "summary.json").read_text())
    by_seed: dict[str, list] = {}
    for name in sorted(summary["examples"]):
        res = json.loads((root / name / "results.json").read_text())
        by_seed.setdefault(res["seed"], []).extend(res["values"])
        print(f"### `{name}` — {res['title']}\n")
        print("| quantity | kind | published | recomputed | flexgage | rel. error | status | note |")
        print("|---|---|---|---|---|---|---|---|")
        for v in res["values"]:
            note = "; ".join(x for x in (v.get("recomputed_reason", ""), v.get("note", "")) if x)
            note = note.replace("|", "/")
            print(f"| {v['key'].replace('|', '/')} | {v.get('kind', 'seed')} | {_f(v['published'])} "
                  f"| {_f(v.get('recomputed'))} | {_f(v['computed'])} | {_err(v)} "
                  f"| {v.get('status', '')} | {v['source']}{'; ' + note if note else ''} |")
        print()
    print("### Counts per seed\n")
    print("| seed | reproduced | approximate | missed | analogues agree | differ | not counted |")
    print("|---|---|---|---|---|---|---|")
    for seed, c in summary["per_seed"].items():
        print(f"| {seed} | {c.get('reproduced', 0)} | {c.get('approximate', 0)} | "
              f"{c.get('missed', 0)} | {c.get('agrees', 0)} | {c.get('differs', 0)} | "
              f"{c.get('not counted', 0)} |")
    print("\n### Against the values as printed\n")
    print("Seed values only, whatever their stated tolerance: a printed number is judged by its "
          "largest relative error to the printed value (not to the recomputed one); stated "
          "limits and statements apart; errata = records with a recomputed column.\n")
    print("| seed | printed numbers | within 1 % | within 5 % | beyond 5 % | limits met "
          "| statements equal | errata |")
    print("|---|---|---|---|---|---|---|---|")
    tot: dict[str, int] = {}
    for seed, vals in sorted(by_seed.items()):
        a = agreement(vals)
        row = [a["numbers"], a["within_1pct"], a["within_5pct"], a["beyond_5pct"]]
        for k, x in zip(("numbers", "within_1pct", "within_5pct", "beyond_5pct", "bounds",
                         "bounds_met", "statements", "statements_equal", "errata"),
                        row + [a["bounds"], a["bounds_met"], a["statements"],
                               a["statements_equal"], len(a["errata"])]):
            tot[k] = tot.get(k, 0) + x
        print(f"| {seed} | {' | '.join(map(str, row))} | {a['bounds_met']}/{a['bounds']} "
              f"| {a['statements_equal']}/{a['statements']} | {len(a['errata'])} |")
    print(f"| all | {tot['numbers']} | {tot['within_1pct']} | {tot['within_5pct']} "
          f"| {tot['beyond_5pct']} | {tot['bounds_met']}/{tot['bounds']} "
          f"| {tot['statements_equal']}/{tot['statements']} | {tot['errata']} |")


if __name__ == "__main__":
    main(sys.argv[1])
