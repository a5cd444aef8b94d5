"""Speed of the LTI synthesis core: Riccati vs LMI for H2/H-infinity, and Riccati H-infinity
(with gamma iteration) against python-control's slycot ``hinfsyn`` on the same plant.

Plants: lightly damped modal plants like a head-positioning servo (rigid body + n/2 - 1
modes, zeta = 0.02, one control, PES and one gage measured, windage + noise inputs).

Run::

    python benchmarks/synthesis.py                   # Riccati 10..80, LMI 10..40, slycot at 60
    python benchmarks/synthesis.py --lmi 10 20 40 80 --slycot 20 60

Target (issue 5): Riccati H-infinity of a 60-state plant < 2 s and no slower than slycot.
BLAS threads are limited to one (set before numpy is imported) because the machine is
shared; override with OPENBLAS_NUM_THREADS.

``--threads 40 110 220`` (issue 14) instead times the same ``hinfsyn`` with one and with two
BLAS threads, interleaved (OpenBLAS is started with two threads and the synthesis' own
:func:`synthesis.threads.dense_threads` limit is overridden by ``FLEXGAGE_BLAS_THREADS``), and
the default (the limit the library chooses), and prints the machine load.
"""

from __future__ import annotations

import argparse
import os
import sys

# this file is named like the package: keep its folder off the import path
_here = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _here]

if "--threads" in sys.argv:  # the thread study needs a two-thread BLAS
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = "2"
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402

import control as ct  # noqa: E402
import numpy as np  # noqa: E402

from synthesis import h2syn, hinfnorm, hinfsyn  # noqa: E402


def modal_plant(n: int, seed: int = 0) -> ct.StateSpace:
    """Generalized plant with ``n`` states: inputs [windage, n_pes, n_gage, d_input, u],
    outputs [pes, zu, pes_meas, gage]."""
    rng = np.random.default_rng(seed)
    nm = (n - 2) // 2
    w = np.sort(rng.uniform(1, 30, nm))
    z = 0.02
    A = np.zeros((n, n))
    A[0, 1] = 1
    for i in range(nm):
        j = 2 + 2 * i
        A[j, j + 1] = w[i]
        A[j + 1, j] = -w[i]
        A[j + 1, j + 1] = -2 * z * w[i]
    bu = np.zeros(n)
    bu[1] = 1
    bu[3::2] = w * rng.uniform(0.2, 1, nm)
    bw = np.zeros(n)
    bw[1] = 1
    bw[3::2] = w * rng.uniform(0.2, 1, nm)
    c = np.zeros(n)
    c[0] = 1
    c[2::2] = rng.uniform(-0.3, 0.3, nm)
    cg = np.zeros(n)
    cg[2::2] = rng.uniform(-1, 1, nm)
    B = np.column_stack([bw, np.zeros(n), np.zeros(n), 0.1 * rng.standard_normal(n), bu])
    C = np.vstack([c, np.zeros(n), c, cg])
    D = np.zeros((4, 5))
    D[1, 4] = 0.1
    D[2, 1] = 0.01
    D[3, 2] = 0.01
    return ct.ss(A, B, C, D)


def timed(f, *a, repeat=1, **kw):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = f(*a, **kw)
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--riccati", type=int, nargs="*", default=[10, 20, 40, 60, 80])
    ap.add_argument("--lmi", type=int, nargs="*", default=[10, 20, 40])
    ap.add_argument("--slycot", type=int, nargs="*", default=[60])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="*", default=None,
                    help="plant sizes for the one- vs two-BLAS-thread study")
    args = ap.parse_args()
    if args.threads is not None:
        return threads_study(args.threads or [40, 110], args.repeat)
    print(f"BLAS threads: OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    print(f"{'n':>4} {'method':>14} {'time [s]':>10} {'norm':>12} {'CL check':>12}")
    for n in sorted(set(args.riccati) | set(args.lmi) | set(args.slycot)):
        P = modal_plant(n)
        res = {}
        if n in args.riccati:
            t, (K, CL, g, _) = timed(h2syn, P, 2, 1, repeat=args.repeat)
            print(f"{n:>4} {'H2 riccati':>14} {t:>10.3f} {g:>12.6g}")
            t, (K, CL, g, _) = timed(hinfsyn, P, 2, 1, repeat=args.repeat)
            res["riccati"] = (t, g)
            print(f"{n:>4} {'Hinf riccati':>14} {t:>10.3f} {g:>12.6g} {hinfnorm(CL)[0]:>12.6g}")
        if n in args.lmi:
            t, (K, CL, g, _) = timed(h2syn, P, 2, 1, method="lmi")
            print(f"{n:>4} {'H2 lmi':>14} {t:>10.3f} {g:>12.6g}")
            t, (K, CL, g, _) = timed(hinfsyn, P, 2, 1, method="lmi")
            print(f"{n:>4} {'Hinf lmi':>14} {t:>10.3f} {g:>12.6g} {hinfnorm(CL)[0]:>12.6g}")
        if n in args.slycot:
            try:
                t, (K, CL, g, _) = timed(ct.hinfsyn, P, 2, 1)
            except Exception as exc:  # slycot missing or failing
                print(f"{n:>4} {'Hinf slycot':>14} failed: {exc}")
                continue
            gcl = hinfnorm(P.lft(K))[0]
            print(f"{n:>4} {'Hinf slycot':>14} {t:>10.3f} {g:>12.6g} {gcl:>12.6g}"
                  + ("   (slycot's controller does not achieve its gamma)" if gcl > g * 1.001 else ""))
            if "riccati" in res:
                tr, gr = res["riccati"]
                print(f"     Riccati/slycot time ratio at n={n}: {tr / t:.4f}  (target <= 1; Riccati {tr:.3f} s, "
                      f"target < 2 s)")


def threads_study(sizes, repeat: int) -> None:
    """hinfsyn with 1 and 2 BLAS threads, interleaved, and with the library's own choice."""
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    print(f"{'n':>4} {'1 thread [s]':>13} {'2 threads [s]':>14} {'default [s]':>12} {'ratio 2/1':>10}")
    for n in sizes:
        P = modal_plant(n)
        t = {"1": [], "2": [], "": []}
        for _ in range(repeat):
            for k in ("1", "2", ""):
                os.environ["FLEXGAGE_BLAS_THREADS"] = k
                t0 = time.perf_counter()
                hinfsyn(P, 2, 1)
                t[k].append(time.perf_counter() - t0)
        os.environ.pop("FLEXGAGE_BLAS_THREADS", None)
        med = {k: float(np.median(v)) for k, v in t.items()}
        print(f"{n:>4} {med['1']:>13.3f} {med['2']:>14.3f} {med['']:>12.3f} {med['2'] / med['1']:>10.2f}")


if __name__ == "__main__":
    main()
