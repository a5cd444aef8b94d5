"""Gawronski ch. 11–12: LQG-balanced controller of the simple system (Ex 11.13.1, k4 = 0
as in code B.10), H∞ controllers of the simple system (Ex 12.13.1) and of the 2D truss
(Ex 12.13.2, corrected stiffness), reduction indices and reduced-order controllers."""

from __future__ import annotations

from pathlib import Path

NAME = "gawronski_control"
SEED = "gawronski"
TITLE = "Gawronski Ex 11.13.1, 12.13.1, 12.13.2: LQG/H-inf balanced and reduced controllers"


#: The book's in-block order of Ex 11.13.1's modal states relative to :func:`simple_lqg_plant`
#: (mode 1's two states swapped).  Code B.10 sorts the *states* by their HSV with MATLAB's
#: ``sort(-gam)``; the two states of a mode have the same HSV up to round-off, so the order
#: within each 2×2 block is decided by round-off (the printed S_c, S_e correspond to this
#: one).  The order is a labelling only: the pairs (s_c,ii, s_e,ii) of a block are invariant.
BOOK_STATE_ORDER = (1, 0, 2, 3, 4, 5)


def simple_lqg_plant():
    """Ex 11.13.1 plant in modal form 2, modes sorted by decreasing HSV (code B.10).

    The sort is by mode (one HSV per 2×2 block, in-block order as :func:`modal2` builds it),
    not by state as code B.10 does: the two HSVs of a block agree to round-off, so a per-state
    sort makes the in-block order depend on the LAPACK build (see :data:`BOOK_STATE_ORDER`).

    Returns ``(A, B, C, poles)``: (6, 6), (6, 1), (1, 6) and the 6 open-loop poles (rad/s).
    """
    import numpy as np
    import scipy.linalg as sla

    from synthesis.textbook.modal_forms import modal2, mode_blocks, nodal_ss
    from synthesis.textbook.structures import three_mass

    M, D, K = three_mass(k=(10, 3, 4, 0), alpha_k=0.004, alpha_m=0.001)
    g = nodal_ss(M, D, K, np.array([0.0, 0.0, 1.0]), np.array([[0.0, 0.0, 1.0]]), None)
    R, Am, Bm, Cm = modal2(g.A, g.B, g.C)
    Wc = sla.solve_continuous_lyapunov(Am, -Bm @ Bm.T)
    Wo = sla.solve_continuous_lyapunov(Am.T, -Cm.T @ Cm)
    gam = np.sqrt(np.diag(Wc) * np.diag(Wo))
    blocks = mode_blocks(Am)
    per_mode = np.array([gam[b].max() for b in blocks])
    ig = np.concatenate([blocks[i] for i in np.argsort(-per_mode, kind="stable")])
    return Am[np.ix_(ig, ig)], Bm[ig], Cm[:, ig], np.linalg.eigvals(g.A)


def simple_hinf_plant():
    """Ex 12.13.1 nodal matrices exactly as printed (the prose contradicts them)."""
    import numpy as np

    from synthesis.textbook.structures import three_mass

    M, D, K = three_mass(m=(3, 1, 2), k=(30, 6, 6, 6), alpha_k=0.004, alpha_m=0.001)
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ D]])
    B1 = np.zeros((6, 3))
    B1[4] = [1, 3, 0]
    B1[5] = [0, -1.5, 0]
    B2 = np.zeros((6, 1))
    B2[4, 0], B2[5, 0] = 1.0, -0.5
    C1 = np.zeros((3, 6))
    C1[0, 2], C1[1, 4] = 1.0, 3.0
    C2 = np.zeros((1, 6))
    C2[0, 4] = 1.0
    return A, B1, B2, C1, C2


def truss_hinf_plant():
    """Ex 12.13.2 (code B.11) in modal form 2 (the nodal form is badly scaled)."""
    import numpy as np

    from synthesis.textbook.modal_forms import modal2
    from synthesis.textbook.structures import truss_2d, truss_2d_dof

    M, K = truss_2d()
    D = 1.0 * M + 0.3e-6 * K
    Mi = np.linalg.inv(M)
    n = 16
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ D]])
    i4y, i10x, i9y = truss_2d_dof(4, "y"), truss_2d_dof(10, "x"), truss_2d_dof(9, "y")
    b2 = Mi[:, i4y]
    B2 = np.concatenate([0 * b2, b2])[:, None]
    b1 = Mi[:, i10x]
    B1 = np.column_stack([np.concatenate([0 * b1, b1]), 90 * B2[:, 0], np.zeros(2 * n)])
    C2 = np.zeros((1, 2 * n))
    C2[0, n + i4y] = 1.0
    C1 = np.zeros((3, 2 * n))
    C1[0, i9y] = 1.0
    C1[1] = 90 * C2[0]
    R, Am, B2m, C2m = modal2(A, B2, C2)
    Ri = np.linalg.inv(R)
    D12 = np.array([[0.0], [0.0], [1.0]])
    D21 = np.array([[0.0, 0.0, 1.0]])
    return Am, Ri @ B1, B2m, C1 @ R, C2m, D12, D21


def run(out_dir: Path) -> dict:
    import numpy as np

    from synthesis.textbook.gawronski_control import (hinf_reduced_closed_loop, hinf_reduction_index,
                                             hinf_rho_opt, lqg_balance, lqg_modal,
                                             lqg_reduced_closed_loop, lqg_reduction_index)
    from synthesis.textbook.norms import hinfnorm

    from . import value, write_results

    vals = []
    A, B, C, poles = simple_lqg_plant()
    pp = poles[poles.imag > 0]
    pp = pp[np.argsort(pp.imag)]
    vals.append(value("Ex11.13.1 open-loop poles (imag)", pp.imag, ["0.9851", "2.9197", "3.8084"],
                      "Ex 11.13.1", "k4 = 0 as in code B.10 (the text says k4 = 3)"))
    vals.append(value("Ex11.13.1 open-loop poles (real)", pp.real, ["-0.0024", "-0.0175", "-0.0295"],
                      "Ex 11.13.1"))
    Q = np.diag([0.5, 0.5, 1, 1, 2.5, 2.5])
    ri = lqg_reduction_index(A, B, C, Q, Q)
    vals.append(value("Ex11.13.1 HSV per mode", ri["gamma"][::2], ["64.60", "1.71", "0.063"],
                      "Ex 11.13.1"))
    d = lqg_modal(A, B, C, Q, Q)
    book = list(BOOK_STATE_ORDER)
    why = ("states in the book's in-block order (mode 1's two states swapped: code B.10 sorts "
           "states by HSVs that are equal within a mode up to round-off)")
    vals.append(value("Ex11.13.1 diag Sc", np.diag(d.Sc)[book],
                      ["1.83", "1.91", "4.45", "4.35", "20.01", "19.81"], "Ex 11.13.1", why))
    vals.append(value("Ex11.13.1 diag Se", np.diag(d.Se)[book],
                      ["1.12", "0.94", "3.75", "3.95", "20.56", "20.87"], "Ex 11.13.1", why))
    bal = lqg_balance(A, B, C, Q, Q)
    vals.append(value("Ex11.13.1 exact LQG singular values", np.sort(bal["mu"]),
                      ["1.09", "1.60", "3.93", "4.17", "20.17", "20.37"], "Ex 11.13.1"))
    vals.append(value("Ex11.13.1 reduction index sigma (approx, sorted)",
                      np.sort(ri["sigma"])[::-1], ["92.38", "86.56", "7.10", "6.99", "1.28", "1.28"],
                      "Ex 11.13.1", "Σ = MΓ from (11.66)-(11.67); the mode with the largest "
                      "LQG singular value has the smallest index and is truncated; the book "
                      "multiplies the rounded μ (92.38 = 64.60 × 1.43), flexgage the unrounded "
                      "(64.603 × 1.4333 = 92.60)"))
    keep = np.sort(np.argsort(-ri["sigma"], kind="stable")[:4])
    clr = lqg_reduced_closed_loop(d, keep)
    clf = d.closed_loop
    stab = bool(np.all(np.linalg.eigvals(clr.A).real < 0))
    rel = abs(hinfnorm(clr) - hinfnorm(clf)) / hinfnorm(clf)
    vals.append(value("Ex11.13.1 reduced (2-mode) closed loop stable", stab, True, "Fig. 11.9"))
    vals.append(value("Ex11.13.1 |dH-inf| full vs reduced closed loop (relative)", rel, None,
                      "Fig. 11.9", "the book shows coincident closed-loop magnitudes"))

    A, B1, B2, C1, C2 = simple_hinf_plant()
    rho1 = hinf_rho_opt(A, B1, B2, C1, C2)
    vals.append(value("Ex12.13.1 rho_opt", rho1, "7.55", "Ex 12.13.1",
                      "printed matrices used (the prose describing the outputs contradicts them)"))
    A, B1, B2, C1, C2, D12, D21 = truss_hinf_plant()
    rho2 = hinf_rho_opt(A, B1, B2, C1, C2)
    vals.append(value("Ex12.13.2 rho_opt", rho2, "125.1", "Ex 12.13.2",
                      "corrected Appendix C.1 stiffness"))
    rho = 125.1 if rho2 < 125.1 else rho2 * (1 + 1e-6)
    hri = hinf_reduction_index(A, B1, B2, C1, C2, rho)
    K, CL, keep = hinf_reduced_closed_loop(A, B1, B2, C1, C2, rho, 10, D12, D21)
    stab = bool(np.all(np.linalg.eigvals(CL.A).real < 0))
    vals.append(value("Ex12.13.2 reduced 5-mode (10-state) H-inf closed loop stable", stab, True,
                      "Ex 12.13.2"))
    mu = hri["mu"]
    vals.append(value("Ex12.13.2 max H-inf singular value < rho (12.22)", bool(mu[0] < rho),
                      None, "(12.22)", "a property of the balanced central controller, not a "
                      "printed result", kind="self_check"))
    return write_results(out_dir, NAME, TITLE, vals,
                         {"hinf_singular_values": mu, "hinf_reduction_index": hri["sigma"]})
