"""Read time of large decks: a square plate of ``--nodes`` grid points (default 1 M) as a
Nastran small-field deck (GRID, CQUAD4) and as an Abaqus deck (*NODE, *ELEMENT S4).

    python benchmarks/deck_read.py [--nodes 1000000] [--keep DIR]

Prints the machine load (the machine is shared: absolute times are noisy) and, per format, the
time to write the deck (not timed as reading), the reader alone (``read_nastran`` /
``read_abaqus``) and ``meshes.read`` (reader + validation), wall-clock and this process's CPU
time (what the read takes on an idle machine: the readers are single-threaded). Issue 10's
target: each read <= 10 s on the project's 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def _grid(n_nodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    m = int(round(np.sqrt(n_nodes)))
    x, y = np.meshgrid(np.arange(m) * 1e-3, np.arange(m) * 1e-3, indexing="ij")
    xyz = np.column_stack([x.ravel(), y.ravel(), np.zeros(m * m)])
    i, j = np.meshgrid(np.arange(m - 1), np.arange(m - 1), indexing="ij")
    n0 = (i * m + j).ravel()
    quads = np.column_stack([n0, n0 + m, n0 + m + 1, n0 + 1]) + 1
    return np.arange(1, m * m + 1), xyz, quads


def write_nastran(path: Path, ids, xyz, quads) -> None:
    with open(path, "w") as f:
        f.write("SOL 103\nCEND\nSPC = 1\nMETHOD = 1\nBEGIN BULK\nEIGRL,1,,,6\nPSHELL,1,1,.5,1\n"
                "MAT1,1,2.1+5,,.3,7.85-9\n")
        fmt = "GRID    %-8d        %-8.4f%-8.4f%-8.1f\n"
        f.writelines(fmt % (i, x * 1e3, y * 1e3, z) for i, (x, y, z) in zip(ids.tolist(), xyz.tolist()))
        f.writelines("CQUAD4  %-8d1       %-8d%-8d%-8d%-8d\n" % (e + 1, *q)
                     for e, q in enumerate(quads.tolist()))
        f.write("SPC1,1,123456,1\nENDDATA\n")


def write_abaqus(path: Path, ids, xyz, quads) -> None:
    with open(path, "w") as f:
        f.write("*HEADING\nbenchmark plate\n*NODE, NSET=ALLN\n")
        f.writelines("%d, %.6g, %.6g, %.6g\n" % (i, x, y, z) for i, (x, y, z) in zip(ids.tolist(), xyz.tolist()))
        f.write("*ELEMENT, TYPE=S4, ELSET=PLATE\n")
        f.writelines("%d, %d, %d, %d, %d\n" % (e + 1, *q) for e, q in enumerate(quads.tolist()))
        f.write("*MATERIAL, NAME=S\n*ELASTIC\n2.1e11, .3\n*DENSITY\n7850\n"
                "*SHELL SECTION, ELSET=PLATE, MATERIAL=S\n5e-4\n*BOUNDARY\n1, 1, 6\n"
                "*STEP\n*FREQUENCY\n6\n*END STEP\n")


def _timed(fn):
    """(wall s, cpu s of this process, result): on a loaded machine the CPU time is what the
    read costs on an idle one (the readers are single-threaded)."""
    t, c = time.perf_counter(), time.process_time()
    r = fn()
    return (time.perf_counter() - t, time.process_time() - c), r


def main() -> None:
    import meshes
    from meshes.abaqus import read_abaqus
    from meshes.nastran import read_nastran

    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=1_000_000)
    ap.add_argument("--keep", default=None, help="folder for the decks (default: a temporary one)")
    args = ap.parse_args()
    d = Path(args.keep or tempfile.mkdtemp())
    d.mkdir(parents=True, exist_ok=True)
    ids, xyz, quads = _grid(args.nodes)
    print(f"load average: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} (2 cores); "
          f"{len(ids)} nodes, {len(quads)} quads")
    for name, write, reader, suffix, kw in (
            ("Nastran", write_nastran, read_nastran, ".bdf", {"units": "mm"}),
            ("Abaqus", write_abaqus, read_abaqus, ".inp", {})):
        p = d / f"plate{suffix}"
        (tw, _), _ = _timed(lambda: write(p, ids, xyz, quads))
        (tr, cr), m = _timed(lambda: reader(p))
        assert m.n_nodes == len(ids) and len(m.cells["quad4"]) == len(quads)
        del m
        (tm, cm), _ = _timed(lambda: meshes.read(p, **kw))
        print(f"{name:8s} {p.stat().st_size / 1e6:6.0f} MB (written in {tw:5.1f} s): reader {tr:6.2f} s "
              f"(cpu {cr:5.2f} s), meshes.read + validation {tm:6.2f} s (cpu {cm:5.2f} s)")


if __name__ == "__main__":
    main()
