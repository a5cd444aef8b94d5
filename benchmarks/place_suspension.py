"""``flexgage place`` end to end on the bundled suspension's modal data (issue 13).

    python -m benchmarks.place_suspension [--modal MODAL.npz] [--step 1.0] [--repeat 3] [--json OUT]

Without ``--modal`` the modal data come from ``flexgage run --stage modes`` of the bundled
default design (not timed).  Then, each in its own process:

- ``flexgage -q place MODAL.npz --config (theta_step_deg = STEP) --out DIR``, ``--repeat``
  times (a shared machine's wall times scatter; the median is quoted, every run printed):
  wall, CPU (user + sys) and peak RSS of the whole command - interpreter start-up, reading,
  the map, the Parquet table, CSV, JSON, VTU and figures - per candidate, the size of what it
  wrote, and the exact LQG map's iteration counts from ``placement.json`` (``lqg_solver``:
  max sweeps, fallbacks and their share);
- the map alone (:func:`placement.run.run_placement` with the default criteria and threads),
  wall and CPU per candidate, and the CPU of each criterion on one thread.

Target (issue 13): <= 3 us per candidate end to end at 1 deg on both surfaces (3.67 s for
the 1,224,720 candidates), the map at or below ``benchmarks/placement_map.py``'s rate.  The
machine is shared: the load is printed; CPU seconds are the steadier figure.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

#: one child process measured: wall, CPU (user + sys) and peak RSS of the child
_WRAPPER = ("import resource, subprocess, sys, time, json; t = time.perf_counter(); "
            "p = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
            "w = time.perf_counter() - t; r = resource.getrusage(resource.RUSAGE_CHILDREN); "
            "print(json.dumps([p.returncode, w, r.ru_utime + r.ru_stime, r.ru_maxrss, p.stderr[-2000:]]))")

_CRITERION_SCRIPT = """
import json, sys, time
from fem.modal_data import load_modal
from placement.config import parse_config
from placement.run import run_placement
data = load_modal(sys.argv[1]); step = float(sys.argv[2])
out = {}
cfg = parse_config({"theta_step_deg": step})
c, t = time.process_time(), time.perf_counter()
res = run_placement(data, cfg)
out["map"] = {"wall_s": time.perf_counter() - t, "cpu_s": time.process_time() - c,
              "candidates": int(res.candidates.shape[0] * res.candidates.shape[1] * res.candidates.shape[2]),
              "threads": __import__("placement.run", fromlist=["x"]).default_workers()}
for crit in cfg.criteria:
    c = time.process_time()
    run_placement(data, parse_config({"theta_step_deg": step, "criteria": [crit]}), workers=1)
    out[crit + "_cpu_s"] = time.process_time() - c
print(json.dumps(out))
"""


def measured(cmd: list[str], cwd: str | None = None) -> dict:
    p = subprocess.run([sys.executable, "-c", _WRAPPER, *cmd], capture_output=True, text=True, cwd=cwd)
    rc, wall, cpu, rss, err = json.loads(p.stdout.strip().splitlines()[-1])
    if rc:
        raise SystemExit(f"{' '.join(cmd)} failed: {err}")
    return {"wall_s": wall, "cpu_s": cpu, "peak_rss_mb": rss / 1024.0}


def folder_mb(d: Path) -> float:
    return sum(f.stat().st_size for f in d.rglob("*") if f.is_file() and ".flexgage-cache" not in f.parts) / 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modal", default=None, help="modal data (default: the bundled design's modes stage)")
    ap.add_argument("--step", type=float, default=1.0, help="gage-angle step, degrees")
    ap.add_argument("--repeat", type=int, default=3, help="end-to-end runs (the median is quoted)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    root = str(Path(_HERE).parent)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        modal = args.modal
        if modal is None:
            subprocess.run([sys.executable, "-m", "flexgage", "-q", "run", "--out", str(tmp / "run"),
                            "--stage", "modes"], check=True, cwd=root)
            modal = str(tmp / "run" / "modal.npz")
        (tmp / "p.toml").write_text(f"theta_step_deg = {args.step}\n")
        load0 = os.getloadavg()[0]
        runs = []
        for _ in range(max(1, args.repeat)):
            shutil.rmtree(tmp / "place", ignore_errors=True)
            runs.append(measured([sys.executable, "-m", "flexgage", "-q", "place", modal, "--config",
                                  str(tmp / "p.toml"), "--out", str(tmp / "place")], cwd=root))
        e2e = dict(sorted(runs, key=lambda r: r["wall_s"])[len(runs) // 2])  # the median run
        e2e["runs_wall_s"] = [r["wall_s"] for r in runs]
        e2e["runs_cpu_s"] = [r["cpu_s"] for r in runs]
        summary = json.loads((tmp / "place" / "placement.json").read_text())
        n = int(summary["parameters"]["n_candidates"])
        e2e.update(candidates=n, us_per_candidate_wall=e2e["wall_s"] / n * 1e6,
                   us_per_candidate_cpu=e2e["cpu_s"] / n * 1e6, written_mb=folder_mb(tmp / "place"),
                   lqg_solver=summary.get("lqg_solver"), load=load0)
        p = subprocess.run([sys.executable, "-c", _CRITERION_SCRIPT, modal, str(args.step)],
                           capture_output=True, text=True, check=True, cwd=root)
        inner = json.loads(p.stdout.strip().splitlines()[-1])
        load1 = os.getloadavg()[0]
    m = inner["map"]
    print(f"load {load0:.1f} -> {load1:.1f} (2 cores); {n:,} candidates ({args.step:g} deg, both surfaces)")
    print(f"flexgage place end to end (median of {len(e2e['runs_wall_s'])}): {e2e['wall_s']:.2f} s wall, "
          f"{e2e['cpu_s']:.2f} s CPU, {e2e['peak_rss_mb']:.0f} MB peak; {e2e['us_per_candidate_wall']:.2f} "
          f"us/candidate wall, {e2e['us_per_candidate_cpu']:.2f} us/candidate CPU; wrote {e2e['written_mb']:.1f} MB")
    print("  every run: " + ", ".join(f"{w:.2f} s wall / {c:.2f} s CPU"
                                       for w, c in zip(e2e["runs_wall_s"], e2e["runs_cpu_s"])))
    print(f"the map ({m['threads']} threads): {m['wall_s']:.2f} s wall, {m['cpu_s']:.2f} s CPU, "
          f"{m['wall_s'] / n * 1e6:.2f} us/candidate wall, {m['cpu_s'] / n * 1e6:.2f} us/candidate CPU")
    for k, v in inner.items():
        if k.endswith("_cpu_s"):
            print(f"  {k[:-6]:12s} one thread: {v:.2f} s CPU, {v / n * 1e6:.2f} us/candidate")
    print(f"exact LQG map: {e2e['lqg_solver']}")
    if args.json:
        Path(args.json).write_text(json.dumps({"place": e2e, "map": inner, "load_after": load1}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
