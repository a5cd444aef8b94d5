"""Timings of the synthesis textbook tools (run: python benchmarks/synthesis_textbook.py).

- closed-form modal norms (5.21)-(5.23) vs exact per-mode norms, 400-mode modal model;
- exact H-inf norm (level-set iteration) vs python-control's slycot linfnorm, 200 states;
- balanced truncation of a 200-state modal model;
- Gawronski Ex 12.13.2 rho_opt (32-state truss, bisection on the Riccati conditions);
- Chen Table 7.2 style seek simulation (steps per second);
- FRF least-squares identification, 4th order on 2000 points.
"""

from __future__ import annotations

import os
import time

# one BLAS thread: on a loaded 2-core machine threaded BLAS is ~100x slower for n ~ 200
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import control  # noqa: E402
import numpy as np  # noqa: E402


def _t(fn, *a, repeat=3, **k):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*a, **k)
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    from flexgage.examples.gawronski_control import truss_hinf_plant
    from synthesis.textbook.gawronski_control import hinf_rho_opt
    from synthesis.hdd.identification import fit_frf
    from synthesis.textbook.modal_forms import modal_ss
    from synthesis.textbook.norms import hinfnorm, modal_norms, modal_norms_approx
    from synthesis.hdd.ptos import PTOS, ptos_gains_from_poles
    from synthesis.textbook.reduction import balanced_truncation
    from synthesis.hdd.servo_sim import simulate, vcm_plant

    rng = np.random.default_rng(0)
    n = 400
    om = np.sort(rng.uniform(1, 1e3, n))
    sys = modal_ss(om, np.full(n, 0.01), rng.standard_normal((n, 1)), None,
                   rng.standard_normal((1, n)), form=2)
    ta, _ = _t(modal_norms_approx, sys)
    te, _ = _t(modal_norms, sys, repeat=1)
    print(f"modal norms, {n} modes: closed form {ta * 1e3:.1f} ms, exact per mode {te:.2f} s")

    m = 100
    s2 = modal_ss(om[:m], np.full(m, 0.01), rng.standard_normal((m, 2)), None,
                  rng.standard_normal((2, m)), form=2)
    th, g1 = _t(hinfnorm, s2)
    tc, g2 = _t(lambda s: control.linfnorm(s)[0], s2)
    print(f"H-inf norm, {2 * m} states: {th * 1e3:.1f} ms (python-control/slycot "
          f"{tc * 1e3:.1f} ms, ratio {th / tc:.2f}); rel. diff {abs(g1 - g2) / g2:.1e}")
    tb, _ = _t(balanced_truncation, s2, 20, repeat=1)
    print(f"balanced truncation {2 * m} -> 20 states: {tb * 1e3:.0f} ms")

    A, B1, B2, C1, C2, D12, D21 = truss_hinf_plant()
    tr, rho = _t(hinf_rho_opt, A, B1, B2, C1, C2, repeat=1)
    print(f"Ex 12.13.2 rho_opt = {rho:.2f} (32 states): {tr:.2f} s")

    g = ptos_gains_from_poles([-959.19 + 469.98j, -959.19 - 469.98j], 6.4013e7, 3.0)
    ts, res = _t(simulate, vcm_plant(), PTOS(g["k1"], g["k2"], 6.4013e7, 3.0, 0.62), 50.0,
                 0.01, 2e-6, 3.0, repeat=1)
    print(f"seek simulation: {res['t'].size} steps in {ts:.2f} s "
          f"({res['t'].size / ts / 1e3:.0f} k steps/s)")

    gm = control.tf([1.0, 2.0, 1e6], [1.0, 50.0, 4e6, 1e7, 1e12])
    w = np.logspace(1, 4, 2000)
    tf_, _ = _t(fit_frf, w, gm(1j * w), 2, 4, sk_iter=3)
    print(f"FRF identification, 2000 points, 4th order, 3 SK iterations: {tf_ * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
