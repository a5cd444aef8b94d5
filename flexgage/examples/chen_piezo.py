"""Chen et al. ch. 8: piezoelectric bimorph actuator — closed-loop poles of the
reduced-order almost-disturbance-decoupling controller at ε = 1/3000 and the 30 Hz cosine
tracking simulation on the nonlinear hysteretic plant (8.1)–(8.3)."""

from __future__ import annotations

from pathlib import Path

NAME = "chen_piezo"
SEED = "chen"
TITLE = "Chen ch. 8: piezo actuator ADDPMS controller poles, 30 Hz tracking on the hysteretic plant"


def run(out_dir: Path, dt: float = 2e-6) -> dict:
    import numpy as np

    from synthesis.textbook.piezo import closed_loop_poles, controller, simulate_hysteretic

    from . import value, write_results

    eps = 1 / 3000
    p = closed_loop_poles(eps)
    pub = np.array([-1.6867, -0.9597, -1 / eps, (-1 + 1j) / eps, (-1 + 1j) / eps,
                    (-1 - 1j) / eps, (-1 - 1j) / eps])
    # match each published pole to the nearest computed one
    rem = list(p)
    dist = []
    for q in pub:
        j = int(np.argmin([abs(q - x) for x in rem]))
        dist.append(abs(q - rem.pop(j)) / abs(q))
    vals = [value("closed-loop poles -1.6867, -0.9597", np.sort(p.real[np.abs(p) < 10]),
                  ["-1.6867", "-0.9597"], "§8.3"),
            value("max relative pole distance to -1.6867, -0.9597, -1/eps, 2x(-1±j)/eps",
                  max(dist), None, "§8.3",
                  "the double pairs split by ~0.1 % because the printed gains are rounded",
                  kind="derived")]
    Ac, Bc, Cc, Dc = controller(eps)
    vals.append(value("(8.54) A_oc(1,1) = A_cmp(1,1)", float(Ac[0, 0]), "-14926.71", "(8.54)"))
    vals.append(value("(8.55) D_oc", float(Dc[0, 0]), "-8.3e8", "(8.55)"))
    vals.append(value("(8.56) C_oc(1)", float(Cc[0, 0]), "-92879.9", "(8.56)"))
    res = simulate_hysteretic(eps, lambda t: 1e-6 * np.cos(2 * np.pi * 30 * t), 0.1, dt=dt)
    e = res["x1"] - res["r"]
    t = res["t"]
    ss = float(np.abs(e[t > 0.05]).max() / 1e-6)
    bad = np.flatnonzero(np.abs(e) > 0.01e-6)
    ts = float(t[bad[-1]]) if bad.size else 0.0
    vals += [value("30 Hz cosine steady-state tracking error (fraction of 1 um)", ss, "0.008",
                   "§8.4", "'about 0.8 %'"),
             value("peak |u| (V), < 90 V", float(np.abs(res["u"]).max()), 90.0, "§8.4",
                   "the book states 'less than 90 V'", bound="upper"),
             value("1 % settling (s), < 3 ms", ts, 0.003, "§8.4",
                   "the book states 'less than 0.003 s'", bound="upper")]
    return write_results(out_dir, NAME, TITLE, vals)
