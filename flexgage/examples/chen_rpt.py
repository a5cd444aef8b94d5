"""Chen et al. ch. 6: the first-order RPT track-following controller of the VCM (6.12) from
the reduced-order construction (4.199)–(4.201), and its Tustin discretization at 10 kHz
(6.13)."""

from __future__ import annotations

from pathlib import Path

NAME = "chen_rpt"
SEED = "chen"
TITLE = "Chen (6.12)/(6.13), (7.12): RPT controller construction and Tustin discretization"


def run(out_dir: Path) -> dict:
    import numpy as np
    import control

    from synthesis.bilinear import c2d_bilinear
    from synthesis.hdd.rpt import rpt_vcm, rpt_vcm_parameters

    from . import value, write_results

    b = 6.4013e7
    vals = []
    p = rpt_vcm_parameters(-7345.8, -5.2267e-5, 0.0777, b)
    note = ("design parameters (wn, zeta, observer pole) recovered from A_RC, C_RC and "
            "D_RC(r); B_RC and D_RC(y) are predictions of the construction")
    vals.append(value("(6.12) observer pole", p["observer_pole"], "-4000",
                      "§7.5.1 estimator pole at -4000", note))
    k = rpt_vcm(b, p["wn"], p["zeta"], p["observer_pole"])
    vals.append(value("(6.12) B_RC", np.asarray(k.B).ravel(), ["4.975e6", "-3.4358e7"], "(6.12)",
                      note))
    vals.append(value("(6.12) D_RC(y)", float(k.D[0, 1]), "-0.2868", "(6.12)", note))
    eps = 0.5
    ke = rpt_vcm(b, p["wn"], p["zeta"], p["observer_pole"], eps=eps)
    vals.append(value("(6.12) epsilon scaling A/eps, B/eps^2, C/eps, D/eps^2 at eps=0.5",
                      [float(ke.A[0, 0] * eps), float(ke.B[0, 1] * eps**2),
                       float(ke.C[0, 0] * eps), float(ke.D[0, 1] * eps**2)],
                      [float(k.A[0, 0]), float(k.B[0, 1]), float(k.C[0, 0]), float(k.D[0, 1])],
                      "(6.12)", "the ε-dependence of (6.12) against flexgage's ε = 1 design",
                      kind="self_check"))
    k612 = control.ss([[-7345.8]], [[4.975e6, -3.4358e7]], [[-5.2267e-5]], [[0.0777, -0.2868]])
    kd = c2d_bilinear(k612, 1e-4, form="input")
    tus = "(6.12) at ε = 1, Tustin at 10 kHz (REFERENCES.md: 0.462747, 363.858, ...)"
    vals.append(value("(6.13) A", float(kd.A[0, 0]), "0.46275", "(6.13)", tus))
    vals.append(value("(6.13) B", np.asarray(kd.B).ravel(), ["363.88", "-2512.9"], "(6.13)", tus))
    vals.append(value("(6.13) C", float(kd.C[0, 0]), "-3.8227e-5", "(6.13)", tus))
    vals.append(value("(6.13) D", np.asarray(kd.D).ravel(), ["0.0682", "-0.2211"], "(6.13)", tus))
    ks = c2d_bilinear(k612, 1e-4)
    z = np.exp(1j * 2 * np.pi * 500 * 1e-4)
    vals.append(value("(3.66) vs (6.13) realization: |dK| at 500 Hz", float(np.abs(
        ks(z) - kd(z)).max()), None, "(3.66)", "same transfer function, different state scaling",
        kind="self_check"))
    p7 = rpt_vcm_parameters(-8410.8, -6.8905e-5, 0.1249, b)
    k7 = rpt_vcm(b, p7["wn"], p7["zeta"], p7["observer_pole"])
    vals.append(value("(7.12) B_RC", np.asarray(k7.B).ravel(), ["7.9952e6", "-4.1367e7"], "(7.12)",
                      "construction of (6.12) with the parameters recovered from (7.12)",
                      recomputed=[7.9952e6, -4.1637e7],
                      recomputed_reason="erratum (REFERENCES.md): B_RC(y) prints -4.1367e7 "
                      "(also at L5339) but is -4.1637e7"))
    vals.append(value("(7.12) D_RC(y)", float(k7.D[0, 1]), "-0.4005", "(7.12)"))
    return write_results(out_dir, NAME, TITLE, vals, {"design_parameters_6_12": p,
                                                      "design_parameters_7_12": p7})
