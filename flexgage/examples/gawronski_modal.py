"""Gawronski ch. 2 and 4: the simple 3-mass system — modal model, grammians, Hankel
singular values (exact, closed form (4.46), almost balanced (4.63)), discrete-time HSVs
(Table 4.1, Ex 4.12)."""

from __future__ import annotations

from pathlib import Path

NAME = "gawronski_modal"
SEED = "gawronski"
TITLE = "Gawronski Ex 2.2-4.12: 3-mass modal model, Hankel singular values, almost-balanced gains"


def run(out_dir: Path) -> dict:
    import numpy as np
    import control

    from synthesis.textbook.balance import almost_balanced_second_order, hsv_approx
    from synthesis.textbook.gramians import hsv
    from synthesis.textbook.modal_forms import modal_from_nodal, nodal_ss
    from synthesis.textbook.structures import three_mass

    from . import value, write_results

    vals = []
    M, D, K = three_mass(k=(3, 3, 3, 0), alpha_k=0.01)
    Bo = np.array([0.0, 0.0, 1.0])
    Coq = np.array([[1.0, 0, 0], [0, 0, 0], [0, 0, 0]])
    Cov = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 0, 1.0]])
    sys2, om, ze, Phi = modal_from_nodal(M, D, K, Bo, Coq, Cov, form=2, order="descending")
    vals.append(value("Ex2.2 omega (rad/s)", om, ["3.1210", "2.1598", "0.7708"], "Ex 2.2"))
    vals.append(value("Ex2.2 zeta", ze, ["0.0156", "0.0108", "0.0039"], "Ex 2.2"))
    h_exact = np.sort(hsv(sys2))
    h_check = np.sort(np.asarray(control.hankel_singular_values(control.ss(sys2.A, sys2.B,
                                                                           sys2.C, sys2.D))))
    vals.append(value("Ex4.2 exact HSV", h_exact,
                      ["1.1756", "1.1794", "6.3575", "6.3735", "56.5110", "56.5579"], "Ex 4.2",
                      "flexgage's gramians; python-control's hankel_singular_values gives "
                      + ", ".join(f"{x:.4f}" for x in h_check),
                      recomputed=[1.1756, 1.1794, 6.3575, 6.3735, 56.5110, 56.6059],
                      recomputed_reason="erratum: the largest printed exact HSV (56.5579) repeats "
                      "the approximate Γ_ap of the same example; the exact pair is 56.5110 / "
                      "56.6059 (python-control/slycot, the book's other five digits agree)"))
    vals.append(value("Ex4.2 approximate HSV per mode (4.44)", hsv_approx(sys2)[2],
                      ["1.1818", "6.3625", "56.5579"], "Ex 4.2"))
    w, z, gam = hsv_approx(sys2)
    vals.append(value("Ex4.3 closed-form HSV (4.46)", gam, ["1.1817", "6.3627", "56.5585"], "Ex 4.3"))
    Bm = Phi.T @ Bo
    ab = almost_balanced_second_order(om, ze, Bm[:, None], Coq @ Phi, Cov @ Phi, Phi)
    vals.append(value("Ex4.7 R = diag(r_i) (4.63)", ab["r"], ["0.6836", "0.7671", "0.8989"], "Ex 4.7"))
    vals.append(value("Ex4.7 almost-balanced gains", ab["gain"], ["0.4798", "0.7705", "0.8198"],
                      "Ex 4.7"))
    cn = np.sqrt(np.sum((Coq @ Phi / om) ** 2, 0) + np.sum((Cov @ Phi) ** 2, 0))
    vals.append(value("Ex4.1 output gains ||C_mi||", cn, ["0.6760", "0.9448", "0.8067"], "Ex 4.1",
                      "full gain sqrt(|C_mqi/w_i|^2 + |C_mvi|^2) (4.13)",
                      recomputed=[0.7020, 1.0044, 0.9120],
                      recomputed_reason="erratum (REFERENCES.md): the printed gains omit the "
                      "displacement term"))
    # Table 4.1: single output (velocity of m1)
    sysn = nodal_ss(M, D, K, Bo, None, np.array([[1.0, 0, 0]]))
    pub = {0.0: ["20.342", "20.340", "4.677", "4.671", "0.991", "0.986"],
           0.7: ["20.138", "20.009", "4.324", "4.225", "0.848", "0.785"],
           0.02: ["20.342", "20.340", "4.677", "4.670", "0.991", "0.986"]}
    for dt, p in pub.items():
        g = sysn if dt == 0 else control.c2d(sysn, dt, "zoh")
        extra = {}
        if dt == 0.7:
            extra = {"recomputed": [20.138, 20.094, 4.324, 4.225, 0.848, 0.785],
                     "recomputed_reason": "erratum (REFERENCES.md): the second entry prints "
                     "20.009 but is 20.094"}
        vals.append(value(f"Table 4.1 HSV dt={dt:g}" if dt else "Table 4.1 HSV continuous",
                          hsv(g), p, "Ex 4.8 Table 4.1",
                          "single output of Ex 2.5 (velocity of m1), not three outputs",
                          **extra))
    M, D, K = three_mass(k=(3, 3, 3, 0), alpha_k=0.001)
    sysd = control.c2d(nodal_ss(M, D, K, Bo, None, np.array([[1.0, 0, 0]])), 0.01, "zoh")
    h = hsv(sysd)
    vals.append(value("Ex4.12 HSV (dt = 0.01, D = 0.001K)", h[::2], ["203.40", "46.69", "9.95"],
                      "Ex 4.12"))
    # Ex 2.3 / Appendix C.2: 15-element clamped beam (150 cm, 1 cm², lumped mass + rotary)
    import scipy.linalg as sla

    from synthesis.textbook.structures import clamped_beam

    Mb, Kb = clamped_beam(n_el=15, length=150.0, E=2.1e7, rho=7.85e-6, area=1.0,
                          inertia=1 / 12, lumped=True)
    vals.append(value("App C.2 nodal mass diag (1e-4)", np.diag(Mb)[:3] * 1e4,
                      ["0.7850", "0.7850", "6.5417"], "Appendix C.2",
                      "lumped mass and rotary inertia m·Le²/12 (REFERENCES.md)"))
    lam, V = sla.eigh(Kb, Mb)
    wb = np.sqrt(lam)[np.sum(V[1::3] ** 2, 0) / np.sum(V**2, 0) > 0.5][:4]
    vals.append(value("Ex2.3 frequency ratios w_i/w_1", wb / wb[0], None, "Ex 2.3",
                      "standard frame elements for the missing App. C.2 stiffness",
                      kind="seed", recomputed=np.array([72.6, 198.8, 386.0, 629.7]) / 72.6,
                      recomputed_reason="ratios of the printed ω = 72.6, 198.8, 386.0, 629.7 "
                      "rad/s: App. C.2's stiffness matrix is missing (EI unknown), so only "
                      "ratios are comparable"))
    # Ex 4.9-4.11 system: time- and frequency-limited HSVs approach the full ones
    from synthesis.textbook.reduction import modal_hsv_limited

    M, D, K = three_mass(k=(10, 50, 50, 10), alpha_k=0.005, alpha_m=0.1)
    s9, om9, ze9, _ = modal_from_nodal(M, D, K, Bo, None, np.array([[0.0, 0, 1.0]]), form=1)
    vals.append(value("Ex4.10 natural frequencies (rad/s)", om9, ["2.55", "7.74", "12.38"], "Ex 4.10"))
    full = modal_hsv_limited(s9)
    vals.append(value("Ex4.9 time-limited HSV at t = 25 s / infinite-time HSV",
                      modal_hsv_limited(s9, t=25.0) / full, [1.0, 1.0, 1.0], "Fig. 4.7",
                      "the limited values reach the stationary ones", kind="figure_reading"))
    vals.append(value("Ex4.10 band-limited HSV for [0, 20] rad/s / infinite-time HSV",
                      modal_hsv_limited(s9, band=20.0) / full, [1.0, 1.0, 1.0], "Fig. 4.8",
                      "constant once the band contains the mode (tails beyond 20 rad/s)",
                      kind="figure_reading"))
    return write_results(out_dir, NAME, TITLE, vals)
