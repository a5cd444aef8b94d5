"""Modal analysis of folded thin-shell decks, flexgage against CalculiX (ccx) in the same run.

Run:  python benchmarks/modal_folded.py [--dofs 50000,100000] [--modes 20] [--threads 1]
                                        [--no-sturm] [--backend auto] [--json OUT]

Model: a U channel (flange - web - flange, 2 + 6 + 2 mm, 20 mm long) of 60 um stainless
steel (E 193 GPa, nu 0.29, 7900 kg/m^3), quad4 (S4), clamped at x = 0 - folded like a
suspension's load beam rails, so membrane and bending couple at the folds (unlike a flat
plate).  Each size is written once as an Abaqus deck (:func:`meshes.abaqus.write_abaqus`,
``*FREQUENCY`` step); both codes then solve that deck end to end, each in its own process:

- ``flexgage modes DECK --n N --json`` (deck reading, assembly, block Lanczos, Sturm check,
  JSON writing; interpreter start-up included);
- ``ccx -i DECK`` (SPOOLES + ARPACK; S4 expanded to C3D8I).

Printed per size: DOFs, flexgage's wall / CPU seconds and its phases (read, assembly,
factor, Lanczos, Sturm), ccx's wall / CPU seconds, the ratios flexgage / ccx of wall and of
CPU time, and the largest relative frequency difference over the requested modes.  Both
codes get the same BLAS/OpenMP thread count (default 1: the machine is shared).  The load
average is printed: on a loaded machine the CPU-time ratio is the meaningful figure.

Target (issue 13): flexgage <= 0.3 x ccx's time on folded decks of 50k-100k DOF (first
10-20 modes), and 100k DOF / 20 modes <= 5 s, Sturm check on.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

#: wrapper measuring one child process: wall time and the child's CPU time and peak RSS
_WRAPPER = ("import resource, subprocess, sys, time, json; t = time.perf_counter(); "
            "p = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
            "w = time.perf_counter() - t; r = resource.getrusage(resource.RUSAGE_CHILDREN); "
            "print(json.dumps([p.returncode, w, r.ru_utime + r.ru_stime, r.ru_maxrss, "
            "p.stdout[-3000:] + p.stderr[-2000:]]))")


def channel(nx: int, ns: int, length: float = 0.02, web: float = 0.006, flange: float = 0.002,
            t: float = 60e-6):
    """U channel of quad4 shells, ``nx`` elements along, ``ns`` around the section.

    Returns a :class:`fem.Model` clamped at ``x = 0`` (lengths m, section thickness ``t`` m).
    """
    from fem import Model, ShellSection, Support
    from meshes import Material, Mesh

    nf = max(2, int(round(ns * flange / (2 * flange + web))))
    nw = ns - 2 * nf
    s1 = np.linspace(0.0, 1.0, nf + 1)
    sw = np.linspace(0.0, 1.0, nw + 1)[1:]
    s2 = np.linspace(0.0, 1.0, nf + 1)[1:]
    yz = np.vstack([np.column_stack([np.zeros(nf + 1), flange * (1 - s1)]),
                    np.column_stack([web * sw, np.zeros(nw)]),
                    np.column_stack([np.full(nf, web), flange * s2])])  # (ns + 1, 2)
    x = np.linspace(0.0, length, nx + 1)
    yzg = np.tile(yz, (nx + 1, 1))
    nodes = np.column_stack([np.repeat(x, len(yz)), yzg[:, 0] - web / 2, yzg[:, 1]])
    nid = np.arange(len(nodes)).reshape(nx + 1, len(yz))
    conn = np.column_stack([nid[:-1, :-1].ravel(), nid[1:, :-1].ravel(),
                            nid[1:, 1:].ravel(), nid[:-1, 1:].ravel()])
    mesh = Mesh(nodes, {"quad4": conn}, regions={"channel": {"quad4": np.arange(len(conn))}},
                source=f"channel{nx}x{ns}")
    steel = Material("steel", 193e9, 0.29, 7900.0)
    return Model(mesh, {"channel": ShellSection(t, steel)}, supports=[Support(nid[0, :])])


def size_for(dofs: int) -> tuple[int, int]:
    """(nx, ns) of a channel with about ``dofs`` free DOFs (6 per node, aspect ~ 1.5)."""
    nodes = dofs / 6.0
    ns = max(8, int(round(np.sqrt(nodes / 1.5))))
    nx = max(4, int(round(nodes / (ns + 1))) - 1)
    return nx, ns


def _measured(cmd: list[str], cwd: Path, env: dict) -> dict:
    proc = subprocess.run([sys.executable, "-c", _WRAPPER, *cmd], cwd=cwd, capture_output=True,
                          text=True, env=env)
    try:
        rc, wall, cpu, rss_kb, out = json.loads(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {"error": proc.stderr[-500:]}
    res = {"wall_s": wall, "cpu_s": cpu, "peak_rss_mb": rss_kb / 1024.0, "rc": rc}
    if rc != 0:
        res["error"] = out[-800:]
    return res


def ccx_frequencies(dat: Path) -> list[float]:
    """Frequencies (Hz) from ccx's ``.dat`` eigenvalue table."""
    block = dat.read_text().split("E I G E N V A L U E   O U T P U T")[1].split("P A R T I C I P")[0]
    rows = [ln.split() for ln in block.splitlines() if re.match(r"\s+\d+\s+[-+\d.]+E[-+]\d+", ln)]
    return [float(r[3]) for r in rows]


def run_size(dofs: int, modes: int, workdir: Path, env: dict, sturm: bool = True,
             ccx: bool = True, backend: str | None = None) -> dict:
    """Write the deck of one size and solve it with flexgage and ccx; all figures as a dict."""
    from meshes.abaqus import write_abaqus

    nx, ns = size_for(dofs)
    deck = write_abaqus(channel(nx, ns), workdir / f"channel{nx}x{ns}.inp", n_modes=modes)
    out = workdir / f"{deck.stem}.flexgage.json"
    cmd = [sys.executable, "-m", "flexgage", "modes", str(deck), "--n", str(modes), "--json", str(out)]
    if not sturm:
        cmd.append("--no-sturm")
    fenv = dict(env)
    if backend:
        fenv["FLEXGAGE_SPARSE_BACKEND"] = backend
    r = {"nx": nx, "ns": ns, "modes": modes, "flexgage": _measured(cmd, workdir, fenv)}
    if "error" not in r["flexgage"]:
        data = json.loads(out.read_text())
        r["n_dof"] = int(data["n_dof"])
        r["flexgage"]["timings_s"] = data["timings_s"]
        r["flexgage"]["frequencies_hz"] = data["frequencies_hz"]
        r["flexgage"]["sturm_check"] = data.get("sturm_check")
    exe = shutil.which("ccx")
    if ccx and exe is not None:
        c = _measured([exe, "-i", deck.stem], workdir, env)
        dat = workdir / f"{deck.stem}.dat"
        if "error" not in c and dat.is_file():
            c["frequencies_hz"] = ccx_frequencies(dat)
        r["ccx"] = c
        f = r["flexgage"]
        if "frequencies_hz" in f and "frequencies_hz" in c:
            f1, f2 = np.array(f["frequencies_hz"]), np.array(c["frequencies_hz"])
            k = min(f1.size, f2.size)
            r["max_rel_df"] = float(np.max(np.abs(f2[:k] / f1[:k] - 1))) if k else float("nan")
            r["wall_ratio"] = f["wall_s"] / c["wall_s"]
            r["cpu_ratio"] = f["cpu_s"] / c["cpu_s"]
    r["load"] = os.getloadavg()[0]
    return r


def thread_env(threads: int) -> dict:
    t = str(threads)
    return {**os.environ, "OPENBLAS_NUM_THREADS": t, "OMP_NUM_THREADS": t, "MKL_NUM_THREADS": t}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dofs", default="50000,100000", help="approximate free DOFs, comma separated")
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1, help="BLAS/OpenMP threads for both codes")
    ap.add_argument("--no-sturm", action="store_true", help="flexgage without the Sturm check")
    ap.add_argument("--no-ccx", action="store_true", help="flexgage only")
    ap.add_argument("--backend", default=None,
                    help="sparse factorization for flexgage (FLEXGAGE_SPARSE_BACKEND: auto, superlu, cholmod)")
    ap.add_argument("--json", default=None, help="write all figures to this file")
    args = ap.parse_args(argv)
    env = thread_env(args.threads)
    print(f"load {os.getloadavg()[0]:.1f} (2 cores); BLAS/OpenMP threads for both codes: {args.threads}")
    hdr = (f"{'DOF':>7} | {'fg wall':>7} {'fg cpu':>7} {'read':>5} {'asm':>5} {'factor':>6} "
           f"{'eigen':>6} {'sturm':>6} | {'ccx wall':>8} {'ccx cpu':>7} | {'wall x':>6} {'cpu x':>6} "
           f"{'max df/f':>9}")
    print(hdr)
    print("-" * len(hdr))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for dofs in [int(s) for s in args.dofs.split(",") if s]:
            r = run_size(dofs, args.modes, Path(tmp), env, sturm=not args.no_sturm,
                         ccx=not args.no_ccx, backend=args.backend)
            rows.append(r)
            f = r["flexgage"]
            if "error" in f:
                print(f"{dofs}: flexgage failed: {f['error']}")
                return 1
            t = f["timings_s"]
            line = (f"{r['n_dof']:7d} | {f['wall_s']:7.2f} {f['cpu_s']:7.2f} {t.get('read', 0):5.2f} "
                    f"{t.get('assembly', 0):5.2f} {t.get('eigen_factor', 0):6.2f} "
                    f"{t.get('eigen_eigen', 0):6.2f} {t.get('eigen_sturm', 0):6.2f} |")
            c = r.get("ccx")
            if c and "error" not in c:
                line += (f" {c['wall_s']:8.2f} {c['cpu_s']:7.2f} | {r['wall_ratio']:6.2f} "
                         f"{r['cpu_ratio']:6.2f} {r['max_rel_df']:9.1e}")
            elif c:
                line += " ccx failed: " + c["error"].replace("\n", " ")[:60]
            print(line + f"   (load {r['load']:.1f})", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
