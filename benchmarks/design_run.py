"""Benchmark of record of the geometry-in design run (``flexgage run``): what the user waits
for, cold and cached, for the embedded default design (or a design file).

    python -m benchmarks.design_run [DESIGN.toml] [--serial] [--no-prefetch] [--tracemalloc]
                                    [--reruns N]

Cold: ``run_design`` in this fresh process (imports included, as ``flexgage run`` pays them)
into a new folder with its own cache: wall time, CPU time (user + sys) of this process and of
its children (the drawing worker, :mod:`flexgage.drawing`), wall time per stage, the peak
resident set size of this process and of the worker (``ru_maxrss``; their sum bounds the
run's memory). ``--serial`` draws the figures in this process (``FLEXGAGE_DRAW_WORKER=0``).
Cached: ``python -m flexgage -q run --out FOLDER`` on the folder just written (what a user's
rerun costs: start-up, the up-to-date check), the median of ``--reruns`` runs, and once more
without ``.pyc`` files (``PYTHONDONTWRITEBYTECODE`` with a fresh ``PYTHONPYCACHEPREFIX``).
Results folder: its size without the cache, decimal MB and MiB, the largest files.

Targets (issue 13): cold <= 8 s wall and <= 600 MB on a quiet 2-core machine, cached
rerun <= 0.5 s, results folder <= 20 MB (decimal). Quote the load (printed) with every figure.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# this folder holds scripts named like the packages (benchmarks/synthesis.py): keep it off
# sys.path so that ``import synthesis`` finds the package
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

from flexgage.design import load_design  # noqa: E402
from flexgage.pipeline import run_design  # noqa: E402


def _cpu(who: int) -> float:
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime


def _rss_mb(who: int = resource.RUSAGE_SELF) -> float:
    return resource.getrusage(who).ru_maxrss / 1024.0


def _rerun(design: str | None, out: Path, env: dict) -> float:
    cmd = [sys.executable, "-m", "flexgage", "-q", "run", *([design] if design else []),
           "--out", str(out)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"rerun failed ({p.returncode}): {p.stderr[-2000:]}")
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", default=None)
    ap.add_argument("--serial", action="store_true", help="draw the figures in this process")
    ap.add_argument("--no-prefetch", action="store_true",
                    help="import each stage's modules on its own turn (no pipeline.prefetch)")
    ap.add_argument("--tracemalloc", action="store_true", help="per-stage Python-heap peaks")
    ap.add_argument("--reruns", type=int, default=5, help="cached reruns timed (median)")
    args = ap.parse_args(argv)
    if args.serial:
        os.environ["FLEXGAGE_DRAW_WORKER"] = "0"
    if args.no_prefetch:
        import flexgage.pipeline

        flexgage.pipeline.prefetch = lambda modules: None
    load0 = os.getloadavg()
    design = load_design(args.design)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "results"
        c0, k0 = _cpu(resource.RUSAGE_SELF), _cpu(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        cold = run_design(design, out, force=True, quiet=True, measure_memory=args.tracemalloc)
        t_cold = time.perf_counter() - t0
        cpu_self = _cpu(resource.RUSAGE_SELF) - c0
        cpu_kids = _cpu(resource.RUSAGE_CHILDREN) - k0
        rss, rss_kids = _rss_mb(), _rss_mb(resource.RUSAGE_CHILDREN)
        load1 = os.getloadavg()
        # with .pyc (written to a private prefix by a first, untimed rerun), as an installed
        # flexgage runs; and without (PYTHONDONTWRITEBYTECODE, an empty prefix)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pyc")
        _rerun(args.design, out, env)
        reruns = [_rerun(args.design, out, env) for _ in range(max(1, args.reruns))]
        nopyc = dict(env, PYTHONDONTWRITEBYTECODE="1", PYTHONPYCACHEPREFIX=str(Path(tmp) / "nopyc"))
        t_nopyc = _rerun(args.design, out, nopyc)
        files = [(p.stat().st_size, p.relative_to(out).as_posix()) for p in out.rglob("*")
                 if p.is_file() and ".flexgage-cache" not in p.parts]
    size = sum(s for s, _ in files)
    print(f"design: {design.name}; figures drawn {'in this process' if args.serial else 'by the worker'}"
          f"{'; no prefetch' if args.no_prefetch else ''}; nice {os.nice(0)}")
    print(f"load (1/5/15 min): {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} before, "
          f"{load1[0]:.2f} after the cold run")
    head = f"{'stage':<11} {'status':<12} {'wall (s)':>9}"
    if args.tracemalloc:
        head += f" {'heap peak (MB)':>15}"
    print(head)
    for r in cold.records:
        line = f"{r.name:<11} {r.status:<12} {r.seconds:9.2f}"
        if args.tracemalloc:
            line += f" {r.peak_mb:15.1f}" if r.peak_mb is not None else f" {'':>15}"
        print(line)
    print(f"total cold run: {t_cold:.2f} s wall, CPU {cpu_self:.2f} s run + {cpu_kids:.2f} s "
          f"drawing worker (target <= 8 s wall); peak RSS {rss:.0f} MB run, {rss_kids:.0f} MB "
          f"worker, sum {rss + rss_kids:.0f} MB (an upper bound; target <= 600 MB)")
    print(f"cached rerun: {statistics.median(reruns):.2f} s wall (median of {len(reruns)}: "
          + ", ".join(f"{t:.2f}" for t in reruns) + f"); without .pyc {t_nopyc:.2f} s (target <= 0.5 s)")
    print(f"results folder: {size / 1e6:.2f} MB ({size / 2**20:.2f} MiB, {len(files)} files; "
          "target <= 20 MB)")
    for s, name in sorted(files, reverse=True)[:6]:
        print(f"  {s / 1e6:8.3f} MB  {name}")
    s = cold.summary
    if s.get("mesh"):
        print(f"mesh: {s['mesh']['nodes']} nodes, {s['mesh']['shell_elements']} shell elements")
    return 0


if __name__ == "__main__":
    sys.exit(main())
