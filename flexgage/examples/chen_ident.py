"""Chen et al. ch. 2, 6, 9: frequency-domain least-squares identification (2.32)–(2.48)
recovers the VCM model (6.4) and the microactuator model (9.2) from FRF data (synthetic,
with 1 % complex noise, written to and read back from a CSV file as measured data)."""

from __future__ import annotations

from pathlib import Path

NAME = "chen_ident"
SEED = "chen"
TITLE = "Chen ch. 2: LS identification recovers the VCM (6.4) and microactuator (9.2) models"


def run(out_dir: Path) -> dict:
    import numpy as np
    import control

    from synthesis.hdd.identification import fit_frf, read_frf_csv

    from . import value, write_results

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(2)
    vals = []
    # VCM (6.4): identify the resonance part s²G(s)/k (the double integrator is known)
    f = np.logspace(1, np.log10(5000.0), 300)
    w = 2 * np.pi * f
    g = control.tf([6.4013e7 * 2.467e8], [1.0, 2513.0, 2.467e8, 0.0, 0.0])
    H = g(1j * w) * (1 + 0.01 * (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)))
    csv = out_dir / "vcm_frf.csv"
    np.savetxt(csv, np.column_stack([f, H.real, H.imag]), delimiter=",",
               header="f_hz,re,im (synthetic, 1 % noise)")
    w2, H2 = read_frf_csv(csv)
    num, den = fit_frf(w2, H2 * (1j * w2) ** 2, 0, 2, sk_iter=5)
    den_m = den / den[0]
    rt = ("round trip: synthetic FRF of the printed model (6.4) with 1 % noise, identified "
          "back by (2.32)-(2.48); the book identifies (6.4) from measured data")
    vals.append(value("(6.4) gain k_v k_y", num[0] / den[-1], 6.4013e7, "(6.4)", rt,
                      kind="round_trip"))
    vals.append(value("(6.4) resonance 2 zeta wn", den_m[1], 2513.0, "(6.4)", rt,
                      kind="round_trip"))
    vals.append(value("(6.4) resonance wn^2", den_m[2], 2.467e8, "(6.4)", rt, kind="round_trip"))
    gm = control.tf(0.722 * np.array([1.593e9, 1.708e12, 2.512e18]),
                    [1.0, 4256.0, 3.506e9, 7.496e12, 2.512e18])
    wm = 2 * np.pi * np.logspace(2, 4.3, 400)
    Hm = gm(1j * wm) * (1 + 0.01 * (rng.standard_normal(wm.size)
                                     + 1j * rng.standard_normal(wm.size)))
    num, den = fit_frf(wm, Hm, 2, 4, sk_iter=5)
    p = np.sort(np.abs(np.roots(den))) / (2 * np.pi)
    rt9 = ("round trip: synthetic FRF of the printed model (9.2) with 1 % noise, identified "
           "back; pole frequencies of (9.2) per REFERENCES.md ≈ 5.05 and 7.95 kHz")
    vals.append(value("(9.2) pole frequencies (Hz)", p[::2], [5050.0, 7950.0], "(9.2)", rt9,
                      kind="round_trip"))
    vals.append(value("(9.2) DC gain", num[-1] / den[-1], 0.722, "(9.2)", rt9,
                      kind="round_trip"))
    return write_results(out_dir, NAME, TITLE, vals)
