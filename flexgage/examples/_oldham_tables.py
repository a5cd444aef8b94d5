"""Oldham Tables 3–4 (gage resolution, eqs. 39–44): printed | recomputed | flexgage records.

The printed tables are not self-consistent (REFERENCES.md): Table 3's S column implies a
bridge voltage of 12 V (not stated), its R = ρ(L/W)/t holds only for p-poly and n-poly, and its
noise totals need ≈ 7.6 nV/√Hz electronics noise instead of the stated 5 nV/√Hz; Table 4
prints PZT and ZnO at 1.385× and 1.19× the eq. 44 sensitivity and ZnO's resolution (0.5 nε)
is 10× what its own printed S gives.  Where a printed value contradicts the table's own
stated inputs, the ``recomputed`` column holds the value of the stated method (by hand,
eqs. 39–44) with the reason: for every noise total and resolution of Table 3 (one erratum,
the electronics noise), and for the rows whose R or S is off the stated formula by more than
1 % beyond the printed digits.  ``computed`` is :mod:`placement.sensor`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TABLE3_PRINTED", "TABLE4_PRINTED", "table_records"]

#: Table 3 as printed: gage factor, S (V/ε), thickness (µm), resistivity (Ω·cm), R (kΩ),
#: total noise (µV), resolution (nε).
TABLE3_PRINTED = {
    "Constantan": ("2.1", "12.6", "0.5", "4.9e-5", "0.49", "1.1", "91"),
    "SCS": ("150", "900", "2.0", "0.05", "2.5", "1.4", "1.6"),
    "p-poly": ("30", "180", "2.0", "1.0", "25", "3.1", "17"),
    "n-poly": ("10", "60", "1.0", "0.006", "0.3", "1.1", "19"),
    "a-Si:H": ("20", "120", "1.0", "1.0", "25", "3.1", "26"),
}
#: Table 4 as printed: d31 (1e-12 C/N), E (GPa), relative permittivity, S (V/ε), noise (µV),
#: resolution (nε).
TABLE4_PRINTED = {
    "PZT": ("-123", "53", "1700", "1200", "1.3", "1.1"),
    "ZnO": ("5.2", "210", "12", "24500", "1.3", "0.5"),
    "PVDF": ("23", "3", "12", "1300", "1.3", "1.0"),
}
K_B, EPS0 = 1.380649e-23, 8.8541878128e-12
T, BW, LW = 300.0, 20e3, 5.0          # K, Hz, length/width (section 4.1)
E_AMP_PR, E_AMP_PE = 5e-9, 9e-9       # stated electronics noise, V/√Hz (sections 4.1, 5.1)
T_PE = 2e-6                           # piezoelectric film thickness, m (section 5.1)


def _close(a: float, printed: str, scale: float = 1.0) -> bool:
    """``a`` equals the printed value (times ``scale``) within 1 % or its printed digits."""
    from ._records import half_unit

    p = float(printed)
    return abs(a / scale - p) <= max(0.01 * abs(p), half_unit(printed))


def table_records(value) -> tuple[list[dict], dict]:
    """(records, the tables with printed/recomputed/flexgage columns for the report)."""
    from placement.sensor import piezoelectric, piezoresistive

    vals, rows3, rows4 = [], [], []
    vi = []
    for name, (gf, S, t_um, rho_cm, R_k, n_uv, res_ne) in TABLE3_PRINTED.items():
        K, t, rho = float(gf), float(t_um) * 1e-6, float(rho_cm) * 1e-2
        vi.append(2 * float(S) / K)
        # flexgage: the stated method (R from rho, t, L/W; stated electronics noise)
        R_formula = piezoresistive(K, rho, t, squares=LW, v_bridge=12.0).resistance
        g = piezoresistive(K, resistance=float(R_k) * 1e3, v_bridge=12.0,
                           amp_noise_rms=E_AMP_PR * np.sqrt(BW))
        # by hand, eqs. 39–41, the table's own R
        vn = np.sqrt(4 * K_B * T * float(R_k) * 1e3 * BW + E_AMP_PR**2 * BW)
        rec_R = rho * LW / t
        src = "Table 3"
        vals.append(value(f"Table 3 {name} gage resistance (kOhm)", R_formula / 1e3, R_k, src,
                          "R = ρ (L/W)/t with L/W = 5 and the table's ρ, t",
                          **({} if _close(rec_R, R_k, 1e3) else
                             {"recomputed": rec_R / 1e3, "recomputed_reason":
                              "the printed R does not follow the stated R = ρ(L/W)/t from the "
                              "table's own ρ and t (Constantan prints 100×; SCS and α-Si:H fit "
                              "with their thicknesses swapped; REFERENCES.md)"})))
        amp = ("the printed noise totals and resolutions need ≈ 7.6 nV/√Hz electronics noise, "
               "not the stated 5 nV/√Hz (REFERENCES.md); recomputed by hand from eqs. 39–41 "
               "with the stated inputs and the printed R")
        vals.append(value(f"Table 3 {name} total noise (uV)", g.noise * 1e6, n_uv, src,
                          "eq. 40 with the printed R plus the stated 5 nV/√Hz over 20 kHz",
                          recomputed=vn * 1e6, recomputed_reason=amp))
        res_hand = vn / (K * 12.0 / 2)
        vals.append(value(f"Table 3 {name} resolution (nanostrain)", g.resolution * 1e9, res_ne,
                          src, "V_n / S (eq. 41 prints the inverse, S / V_n), stated noise",
                          recomputed=res_hand * 1e9, recomputed_reason=amp))
        fit = piezoresistive(K, resistance=float(R_k) * 1e3)  # the library's fitted 1.074 µV
        vals.append(value(f"Table 3 {name} resolution with 7.6 nV/rtHz (nanostrain)",
                          fit.resolution * 1e9, res_ne, src,
                          "electronics noise 1.074 µV rms fitted to the printed totals "
                          "(placement.sensor default)", kind="alternative"))
        rows3.append([name, gf, S, f"{K * 6:.4g}", R_k, f"{rec_R / 1e3:.4g}", n_uv,
                      f"{g.noise * 1e6:.3g} / {fit.noise * 1e6:.3g}", res_ne,
                      f"{g.resolution * 1e9:.3g} / {fit.resolution * 1e9:.3g}"])
    vals.append(value("Table 3 bridge voltage implied by the S column (V), eq. 39", vi, None,
                      "Table 3", "S = K V_i / 2: every row implies V_i = 12 V, which the text does "
                      "not state; flexgage uses it", kind="derived"))
    for name, (d31, E, er, S, n_uv, res_ne) in TABLE4_PRINTED.items():
        d, Em, e = float(d31) * 1e-12, float(E) * 1e9, float(er)
        g = piezoelectric(d, Em, e, T_PE, amp_noise_density=E_AMP_PE, bandwidth=BW)
        S_hand = abs(d) * Em * T_PE / (e * EPS0)
        vn = E_AMP_PE * np.sqrt(BW)
        src = "Table 4"
        vals.append(value(f"Table 4 {name} sensitivity (V/strain)", g.sensitivity, S, src,
                          "eq. 44, 2 µm film",
                          **({} if _close(S_hand, S) else
                             {"recomputed": S_hand, "recomputed_reason":
                              f"the printed S is {float(S) / S_hand:.3g}× eq. 44 of the table's "
                              f"own d31, E, ε_r (REFERENCES.md)"})))
        vals.append(value(f"Table 4 {name} noise (uV)", g.noise * 1e6, n_uv, src,
                          "9 nV/√Hz over 20 kHz"))
        res_hand = vn / S_hand
        reason = ("follows the sensitivity: V_n / S with eq. 44's S" if name == "PZT" else
                  "0.5 nε is 10× what the printed S itself gives (0.053 nε); eq. 44's S gives "
                  "0.062 nε")
        vals.append(value(f"Table 4 {name} resolution (nanostrain)", g.resolution * 1e9, res_ne,
                          src, "V_n / S",
                          **({} if _close(res_hand, res_ne, 1e-9) else
                             {"recomputed": res_hand * 1e9, "recomputed_reason": reason})))
        rows4.append([name, d31, E, er, S, f"{S_hand:.4g}", n_uv, f"{g.noise * 1e6:.3g}", res_ne,
                      f"{g.resolution * 1e9:.3g}"])
    tables = {
        "table3": {"header": ["material", "K", "S printed", "S (12 V)", "R printed (kΩ)",
                              "R = ρ(L/W)/t", "noise printed (µV)", "noise 5 / 7.6 nV/√Hz",
                              "resolution printed (nε)", "resolution 5 / 7.6 nV/√Hz"],
                   "rows": rows3},
        "table4": {"header": ["material", "d31 (pC/N)", "E (GPa)", "ε_r", "S printed",
                              "S eq. 44", "noise printed (µV)", "noise", "resolution printed (nε)",
                              "resolution"],
                   "rows": rows4},
    }
    return vals, tables
