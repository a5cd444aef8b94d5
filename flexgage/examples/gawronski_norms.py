"""Gawronski ch. 5–6: modal H2/H∞/Hankel norms of the 3-mass system (Ex 5.1) and of the
2D truss (Ex 5.3/6.2, corrected Appendix C.1 stiffness), modal H∞ truncation."""

from __future__ import annotations

from pathlib import Path

NAME = "gawronski_norms"
SEED = "gawronski"
TITLE = "Gawronski Ex 5.1, 5.3/6.2: modal norms, 2D truss H-inf norm and modal reduction"


def run(out_dir: Path) -> dict:
    import numpy as np

    from synthesis.textbook.modal_forms import modal_from_nodal
    from synthesis.textbook.norms import h2norm, hinfnorm, modal_norms, modal_norms_approx
    from synthesis.textbook.reduction import modal_truncation, reduction_error
    from synthesis.textbook.structures import three_mass, truss_2d, truss_2d_dof

    from . import value, write_results

    vals = []
    M, D, K = three_mass(m=(11, 5, 10), k=(10, 50, 55, 10), alpha_k=0.01)
    sys, om, ze, Phi = modal_from_nodal(M, D, K, np.array([1.0, 2.0, -5.0]),
                                        np.array([[2.0, -2.0, 3.0]]), None, form=2)
    mn = modal_norms(sys)
    vals.append(value("Ex5.1 modal H2 norms", mn["h2"], ["1.9399", "0.3152", "0.4405"], "Ex 5.1",
                      "exact per-mode norms by Lyapunov equations (modes in ascending "
                      "frequency; the closed form (5.21) agrees to 1e-15). The book determines "
                      "them 'from the transfer function', i.e. numerically, as its Ex 5.2 "
                      "H-inf values (coarse frequency grid, REFERENCES.md); its modes 2-3 are "
                      "1.7 % and 0.8 % off the exact values, and its check of (5.25) prints "
                      "2.0141² for 1.9399²"))
    vals.append(value("Ex5.1 system H2 norm", h2norm(sys), "2.0141", "Ex 5.1"))
    vals.append(value("Ex5.2 mode-1 H-inf norm", mn["hinf"][0], "18.9229", "Ex 5.2",
                      "peak of the mode's transfer function (exact)", recomputed=31.4,
                      recomputed_reason="erratum (REFERENCES.md): the printed value comes from "
                      "a coarse frequency grid that misses the resonance peak; ≈31.4"))
    vals.append(value("(5.24 corrected) exact hinf_i*sqrt(zeta_i*omega_i)/h2_i", mn["hinf"] *
                      np.sqrt(mn["zeta"] * mn["omega"]) / mn["h2"], None,
                      "(5.24) errata", "‖Gi‖∞ ≅ ‖Gi‖₂/√(ζiωi) with exact modal norms: ≈ 1 for "
                      "light damping", kind="self_check"))
    ma = modal_norms_approx(sys)
    vals.append(value("Ex5.1 closed-form modal H2 (5.21) / exact", ma["h2"] / mn["h2"], None,
                      "(5.21)", "closed form vs Lyapunov, same system", kind="self_check"))
    # Ex 6.3-6.6: reduction over limited time / frequency intervals (same system as Ex 5.1)
    from synthesis.textbook.reduction import modal_hsv_limited

    s1 = modal_from_nodal(M, D, K, np.array([1.0, 2.0, -5.0]), np.array([[2.0, -2.0, 3.0]]),
                          None, form=1)[0]
    lam = np.linalg.eigvals(np.asarray(s1.A))
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(lam.imag)]
    vals.append(value("Ex6.3 poles (real)", lam.real, ["-0.0038", "-0.0297", "-0.1313"], "Ex 6.3"))
    vals.append(value("Ex6.3 poles (imag)", lam.imag, ["0.8738", "2.4374", "5.1217"], "Ex 6.3"))
    cases = [("Ex6.3 T=[0,8]: modes kept (of 2)", dict(t=(0, 8)), 2, [1, 3]),
             ("Ex6.3 T=[10,18]: modes kept (of 2)", dict(t=(10, 18)), 2, [1, 2]),
             ("Ex6.5 W=[0,3.2]: modes kept (of 2)", dict(band=(0, 3.2)), 2, [1, 2]),
             ("Ex6.5 W=[1.5,3.2]: mode kept (of 1)", dict(band=(1.5, 3.2)), 1, [2]),
             ("Ex6.6 T=[0,8], W=[0,3.2]: modes kept (of 2)", dict(t=(0, 8), band=(0, 3.2)), 2,
              [1, 2])]
    for key, kw, k, pub in cases:
        gl = modal_hsv_limited(s1, **kw)
        vals.append(value(key, sorted(int(i) + 1 for i in np.argsort(-gl)[:k]), pub, "§6.3",
                          "modes by ascending frequency; limited HSVs " +
                          ", ".join(f"{x:.4g}" for x in gl)))
    Mu, Du, Ku = three_mass(m=(11, 5, 10), k=(10, 50, 55, 10), alpha_k=-0.006)
    su = modal_from_nodal(Mu, Du, Ku, np.array([1.0, 2.0, -5.0]), np.array([[2.0, -2.0, 3.0]]),
                          None, form=1)[0]
    lam = np.linalg.eigvals(np.asarray(su.A))
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(lam.imag)]
    vals.append(value("Ex6.4 unstable poles (real)", lam.real, ["0.0023", "0.0178", "0.0787"], "Ex 6.4",
                      "time-limited grammians exist for the unstable plant (Van Loan)"))
    vals.append(value("Ex6.4 T=[0,8] limited HSVs finite", bool(np.all(np.isfinite(
        modal_hsv_limited(su, t=(0, 8))))), True, "Ex 6.4"))
    M, K = truss_2d()
    Bo = np.zeros((16, 2))
    Bo[truss_2d_dof(9, "y"), 0] = 1.0
    Bo[truss_2d_dof(10, "y"), 1] = 1.0
    Cov = np.zeros((2, 16))
    Cov[0, truss_2d_dof(4, "x")] = 1.0
    Cov[1, truss_2d_dof(5, "x")] = 1.0
    sys, om, ze, Phi = modal_from_nodal(M, 1e-5 * K, K, Bo, None, Cov, form=2)
    g = hinfnorm(sys)
    vals.append(value("Ex6.2 truss ||G||inf", g, "1.6185", "Ex 6.2 / 5.3"))
    sr, info = modal_truncation(sys, threshold=0.01, norm="hinf")
    vals.append(value("Ex6.2 modes with ||Gi||inf > 0.01", len(info["kept"]), 3, "Ex 6.2"))
    err = reduction_error(sys, sr)
    gr = hinfnorm(sr)
    ratio = info["err_hinf_est"] / g
    vals.append(value("Ex6.2 reduction error ||G4||inf/||G||inf (largest truncated mode)",
                      ratio, "0.0040", "Ex 6.2 (6.12)",
                      f"exact and approximate modal norms agree to 4 digits; ‖G‖∞ reproduces to 5 "
                      f"digits, so the model is the book's. No reading gives 0.0040: the actual "
                      f"error ‖G−Gr‖∞/‖G‖∞ = {err['hinf'] / g:.5f}, the literal "
                      f"(‖G‖∞−‖Gr‖∞)/‖G‖∞ = {(g - gr) / g:.1e}, the (2,2) channel of Fig. 6.2 "
                      f"gives 0.0049; the book takes the norms 'from this figure' (Fig. 6.1, "
                      f"log scale 1e-4..10)", approx=0.10,
                      tol_reason="the book reads the value off the log-scale Fig. 6.1 (two "
                      "digits): approximate within 10 %"))
    vals.append(value("Ex6.2 actual relative reduction error ||G-Gr||inf/||G||inf",
                      err["hinf"] / g, None, "Ex 6.2", "not printed (the book quotes the "
                      "estimate (6.12))", kind="derived"))
    return write_results(out_dir, NAME, TITLE, vals)
