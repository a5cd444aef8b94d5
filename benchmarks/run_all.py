"""Every benchmark of the project in one command, each with its peer in the same run, one
markdown table.

    python benchmarks/run_all.py [--quick] [--only NAME[,NAME]] [--out RESULTS.md]

Each benchmark runs as its own process (its peak memory and imports are its own) with the
machine load recorded before and after it - the machine is shared, so absolute times are
noisy, and the ratios against a peer measured in the same run are the meaningful figures:

========================  ===============================================  ======================
benchmark                 flexgage                                         peer (same run)
========================  ===============================================  ======================
modal_folded              ``flexgage modes`` on folded shell decks         CalculiX ``ccx``
modal_scaling             ``solve_modes`` on flat plates                   CalculiX ``ccx``
placement_map             batched exact LQG map                            per-candidate scipy
                                                                           ``solve_continuous_are``
place_suspension          ``flexgage place`` end to end, bundled           (no peer: the issue's
                          suspension, 1 deg, and the map per criterion     3 us/candidate target)
synthesis                 Riccati H-infinity with gamma iteration          slycot ``hinfsyn``
synthesis_textbook        exact H-infinity norm (level sets)               slycot ``linfnorm``
third_party_decks         ``flexgage modes`` on CalculiX / Nastran decks   their published results
assembly_scaling,         assembly, deck readers, mesh I/O, the design     (no peer: absolute)
deck_read, meshes_io,     run cold and cached, periodic design, study
design_run, periodic,     executors
periodic_range, sweep
========================  ===============================================  ======================

``--quick`` runs small sizes of every benchmark (a few minutes on the 2-core machine) and
skips the long periodic-range continuation and the third-party decks (they need CalculiX's
test decks installed); without it the sizes are those the issues'
targets name (several tens of minutes). The markdown starts with the summary table (one row
per figure: flexgage, peer, ratio, load), then every benchmark's own printed output.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

HERE = Path(__file__).resolve().parent

Row = tuple[str, str, str, str, str]  # case, flexgage, peer, peer figure, ratio


@dataclass
class Bench:
    """One benchmark script: its arguments (quick / full) and how to read its figures."""

    name: str
    what: str
    quick: list[str] | None  # None: not run with --quick
    full: list[str]
    rows: Callable[[dict | None, str], list[Row]]
    json: bool = False
    results: dict = field(default_factory=dict)


def _f(x: float, unit: str = "s", digits: int = 2) -> str:
    return f"{x:.{digits}f} {unit}".rstrip()


# ---- readers of each benchmark's figures (its --json, else its printed lines) -------------
def _rows_modal_folded(data, out) -> list[Row]:
    rows = []
    for r in data or []:
        f, c = r["flexgage"], r.get("ccx") or {}
        case = f"{r.get('n_dof', '?')} DOF folded channel, {r['modes']} modes, Sturm on"
        if "wall_s" in c and "error" not in c:
            rows.append((case + " (wall)", _f(f["wall_s"]), "ccx", _f(c["wall_s"]), f"{r['wall_ratio']:.2f}"))
            rows.append((case + " (CPU)", _f(f["cpu_s"]), "ccx", _f(c["cpu_s"]),
                         f"{r['cpu_ratio']:.2f} (max df/f {r['max_rel_df']:.1e})"))
        else:
            rows.append((case, _f(f.get("wall_s", float("nan"))), "ccx", "not run", ""))
    return rows


def _rows_modal_scaling(data, out) -> list[Row]:
    rows = []
    for r in data or []:
        c = r.get("ccx") or {}
        case = f"{r['n_dof']} DOF flat plate, 20 modes (solve only, CPU)"
        if "cpu_s" in c:
            rows.append((case, _f(r["total_cpu_s"]), "ccx (whole run)", _f(c["cpu_s"]),
                         f"{r['total_cpu_s'] / c['cpu_s']:.2f}"))
        else:
            rows.append((case, _f(r["total_cpu_s"]), "ccx", "not run", ""))
    return rows


def _rows_placement(data, out) -> list[Row]:
    if not data:
        return []
    return [(f"{data['candidates']:,} candidates, {data['modes']} modes, per candidate",
             _f(data["batched_us_per_candidate"], "us"), "scipy CARE loop",
             _f(data["scipy_ms_per_candidate"] * 1e3, "us", 0),
             f"1/{data['speedup_per_candidate']:.0f} (max rel err {data['max_rel_err']:.0e}, "
             f"{data['fallbacks']} fallbacks)")]


def _rows_place_suspension(data, out) -> list[Row]:
    if not data:
        return []
    e, m = data["place"], data["map"]
    n = e["candidates"]
    lq = e.get("lqg_solver") or {}
    rows = [(f"flexgage place, bundled suspension, {n:,} candidates, end to end per candidate (wall / CPU)",
             f"{e['us_per_candidate_wall']:.2f} / {e['us_per_candidate_cpu']:.2f} us", "-", "",
             f"target <= 3 us; {e['peak_rss_mb']:.0f} MB peak, wrote {e['written_mb']:.1f} MB"),
            ("  the map alone per candidate (wall / CPU)",
             f"{m['map']['wall_s'] / n * 1e6:.2f} / {m['map']['cpu_s'] / n * 1e6:.2f} us", "-", "",
             f"LQG max sweeps {lq.get('max_sweeps')}, fallbacks {lq.get('fallbacks')} "
             f"(share {lq.get('fallback_share', float('nan')):.1e})")]
    for k, v in m.items():
        if k.endswith("_cpu_s"):
            rows.append((f"  {k[:-6]}, one thread, CPU per candidate", _f(v / n * 1e6, "us"), "-", "", ""))
    return rows


def _rows_synthesis(data, out) -> list[Row]:
    rows = []
    ric = {int(m.group(1)): float(m.group(2))
           for m in re.finditer(r"^\s*(\d+)\s+Hinf riccati\s+([\d.]+)", out, re.M)}
    for m in re.finditer(r"^\s*(\d+)\s+Hinf slycot\s+([\d.]+)", out, re.M):
        n, t = int(m.group(1)), float(m.group(2))
        if n in ric:
            rows.append((f"H-inf synthesis, {n} states (gamma iteration)", _f(ric[n], "s", 3),
                         "slycot hinfsyn", _f(t, "s", 3), f"{ric[n] / t:.2f}"))
    return rows


def _rows_textbook(data, out) -> list[Row]:
    m = re.search(r"H-inf norm, (\d+) states: ([\d.]+) ms \(python-control/slycot\D*([\d.]+) ms", out)
    if not m:
        return []
    a, b = float(m.group(2)), float(m.group(3))
    return [(f"H-inf norm, {m.group(1)} states", _f(a, "ms", 1), "slycot linfnorm", _f(b, "ms", 1), f"{a / b:.2f}")]


def _rows_lines(patterns: list[str]) -> Callable[[dict | None, str], list[Row]]:
    """Rows of a benchmark without a peer: its printed lines that match ``patterns``."""

    def rows(data, out) -> list[Row]:
        found = []
        for pat in patterns:
            for line in out.splitlines():
                if re.search(pat, line):
                    found.append((line.strip()[:160], "", "-", "", ""))
        return found

    return rows


def _rows_periodic(data, out) -> list[Row]:
    if not data:
        return []
    rows = [("periodic design, steps 1-6", _f(data["design_s"], "s", 1), "-", "", ""),
            ("largest convex step", _f(data["max_convex_step_s"], "s", 1), "-", "", "")]
    if "monte_carlo_400_s" in data:
        rows.append(("Monte Carlo, 400 samples", _f(data["monte_carlo_400_s"], "s", 1), "-", "", ""))
    return rows


BENCHES = [
    Bench("modal_folded", "FE: folded thin-shell decks, flexgage modes vs ccx",
          ["--dofs", "20000"], ["--dofs", "50000,100000"], _rows_modal_folded, json=True),
    Bench("modal_scaling", "FE: flat plates, solve_modes vs ccx",
          ["--sizes", "28,58"], ["--sizes", "58,91,128"], _rows_modal_scaling, json=True),
    Bench("placement_map", "placement: batched exact LQG map vs per-candidate scipy",
          ["--elements", "1000", "--subset", "10"], [], _rows_placement, json=True),
    Bench("place_suspension", "placement: flexgage place end to end on the bundled suspension",
          ["--step", "10"], [], _rows_place_suspension, json=True),
    Bench("synthesis", "synthesis: Riccati H-inf vs slycot hinfsyn",
          ["--riccati", "20", "--lmi", "--slycot", "20", "--repeat", "1"], [], _rows_synthesis),
    Bench("synthesis_textbook", "synthesis: textbook tools, H-inf norm vs slycot linfnorm", [], [], _rows_textbook),
    Bench("assembly_scaling", "FE: assembly of shell plates", ["--max-dof", "50000", "--repeat", "1"], [],
          _rows_lines([r"^\s*quad4\s+\d+\s+\d{5,}"])),
    Bench("deck_read", "decks: Nastran / Abaqus readers", ["--nodes", "100000"], [],
          _rows_lines([r"reader"])),
    Bench("meshes_io", "geometry stage: generation, readers, writers", [], [], _rows_lines([r"suspension"])),
    Bench("design_run", "the default design run, cold and cached", [], [],
          _rows_lines([r"total cold run", r"cached rerun", r"results folder"])),
    Bench("periodic", "periodic guaranteed-cost synthesis (Conway & Horowitz)",
          ["--scale", "0.2", "--max-iter", "1"], [], _rows_periodic, json=True),
    Bench("periodic_range", "periodic design: largest certified range (long)", None, [],
          _rows_lines([r"largest certified", r"certified"]), json=True),
    Bench("sweep", "design studies: serial / process / dask executors", ["--quick"], [],
          _rows_lines([r"speedup", r"identical"])),
    Bench("third_party_decks", "third-party decks (CalculiX tests, Nastran) vs their published results",
          None, [], _rows_lines([r"solved", r"wrong"]), json=True),
]


def run_one(b: Bench, quick: bool, tmp: Path, env: dict) -> dict:
    """Run benchmark ``b`` in its own process; its figures, output, time and loads."""
    args = list(b.quick if quick else b.full)
    js = tmp / f"{b.name}.json"
    if b.json:
        args += ["--json", str(js)]
    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    # as a module from the repository root: a script's own folder first on sys.path would let
    # benchmarks/synthesis.py shadow the synthesis package
    proc = subprocess.run([sys.executable, "-m", f"benchmarks.{b.name}", *args], capture_output=True,
                          text=True, env=env, cwd=HERE.parent)
    wall = time.perf_counter() - t
    data = json.loads(js.read_text()) if b.json and js.is_file() else None
    out = proc.stdout
    res = {"args": args, "wall_s": wall, "rc": proc.returncode, "load": (load0, os.getloadavg()[0]),
           "output": out + (f"\n[stderr]\n{proc.stderr[-3000:]}" if proc.returncode else "")}
    try:
        res["rows"] = b.rows(data, out) if proc.returncode == 0 else []
    except (KeyError, TypeError, ValueError) as exc:  # a benchmark changed its output
        res["rows"] = [(f"could not read the figures: {exc!r}", "", "", "", "")]
    return res


def markdown(benches: list[Bench], results: dict[str, dict], quick: bool) -> str:
    lines = [f"# flexgage benchmarks ({'quick' if quick else 'full'} run, "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())})", "",
             f"Machine: {os.cpu_count()} cores, shared; the load average (1 min) is given before/after "
             "each benchmark. Ratios are flexgage / peer measured in the same run (below 1: flexgage "
             "faster).", "",
             "| benchmark | case | flexgage | peer | peer figure | ratio | load |",
             "|---|---|---|---|---|---|---|"]
    for b in benches:
        r = results.get(b.name)
        if r is None:
            lines.append(f"| {b.name} | skipped (--quick) | | | | | |")
            continue
        load = f"{r['load'][0]:.1f}/{r['load'][1]:.1f}"
        if r["rc"] != 0:
            lines.append(f"| {b.name} | FAILED (exit {r['rc']}), see below | | | | | {load} |")
            continue
        rows = r["rows"] or [(f"ran in {r['wall_s']:.0f} s, figures below", "", "", "", "")]
        for case, mine, peer, theirs, ratio in rows:
            lines.append(f"| {b.name} | {case} | {mine} | {peer} | {theirs} | {ratio} | {load} |")
    for b in benches:
        r = results.get(b.name)
        if r is None:
            continue
        lines += ["", f"## {b.name}: {b.what}", "",
                  f"`python benchmarks/{b.name}.py {' '.join(r['args'])}` - {r['wall_s']:.0f} s, "
                  f"load {r['load'][0]:.1f} -> {r['load'][1]:.1f}", "", "```", r["output"].rstrip(), "```"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (a few minutes)")
    ap.add_argument("--only", default=None, help="comma-separated benchmark names")
    ap.add_argument("--out", default=None, help="write the markdown here (default: print it)")
    args = ap.parse_args(argv)
    benches = BENCHES
    if args.only:
        names = [s.strip() for s in args.only.split(",") if s.strip()]
        unknown = sorted(set(names) - {b.name for b in BENCHES})
        if unknown:
            ap.error(f"unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(b.name for b in BENCHES)}")
        benches = [b for b in BENCHES if b.name in names]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(HERE.parent), os.environ.get("PYTHONPATH")) if p)}
    results: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for b in benches:
            if args.quick and b.quick is None:
                continue
            print(f"[run_all] {b.name} ...", file=sys.stderr, flush=True)
            results[b.name] = run_one(b, args.quick, Path(tmp), env)
            print(f"[run_all] {b.name}: {results[b.name]['wall_s']:.0f} s, exit {results[b.name]['rc']}",
                  file=sys.stderr, flush=True)
    md = markdown(benches, results, args.quick)
    if args.out:
        Path(args.out).write_text(md)
        print(f"[run_all] wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(md)
    return 0 if all(r["rc"] == 0 for r in results.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
