"""Gawronski ch. 7: sensor placement indices — the clamped–clamped beam of Ex 7.2 (100
elements, actuator at node 40, displacement sensors at nodes 1–99, each mode's index
normalized to its own maximum) and the accelerometer selection on the 2D truss (Ex 7.1)."""

from __future__ import annotations

from pathlib import Path

NAME = "gawronski_placement"
SEED = "gawronski"
TITLE = "Gawronski Ex 7.1/7.2: H2 and H-inf placement indices (beam lobes, truss accelerometers)"


def _peaks(s, nodes, k=None, rel=0.98):
    """Local maxima of s (interior), largest first; all within rel of the max, or the k
    largest."""
    import numpy as np

    i = np.flatnonzero((s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])) + 1
    i = i[np.argsort(-s[i])]
    i = i[:k] if k else i[s[i] >= rel * s.max()]
    return sorted(int(nodes[j]) for j in i)


def run(out_dir: Path) -> dict:
    import numpy as np

    from synthesis.textbook.modal_forms import modal_parameters
    from synthesis.textbook.norms import modal_norm_matrix
    from synthesis.textbook.structures import clamped_beam, truss_2d, truss_2d_dof

    from . import value, write_results

    vals = []
    M, K = clamped_beam(n_el=100, length=1.5)
    om, ze, Phi = modal_parameters(M, K, 1e-4 * K)
    ydof = np.arange(1, M.shape[0], 3)       # vertical DOF of nodes 1..99
    nodes = np.arange(1, 100)
    P = Phi[ydof, :4]
    om4, ze4 = om[:4], ze[:4]
    b = np.abs(P[39])                         # actuator: vertical force at node 40
    for norm in ("hinf", "h2"):
        g = modal_norm_matrix(om4, ze4, b, (np.abs(P) / om4).T, norm)   # (4, 99)
        sig = g / g.max(axis=1, keepdims=True)   # each mode normalized to its maximum (B.6)
        if norm == "hinf":
            pub = {1: [50], 2: [29, 71], 3: [21, 50, 79], 4: [16, 39, 61, 84]}
            for k, p in pub.items():
                vals.append(value(f"Ex7.2 H-inf lobes, mode {k}", _peaks(sig[k - 1], nodes, rel=0.8), p,
                                  "Ex 7.2 / REFERENCES", "100-element beam; mode 1 prints 'node 1' "
                                  "(typo, 50); mode 4 inner lobes 39/40 and 60/61"))
            for kk, p in ((2, [29, 50, 71]), (3, [21, 29, 50, 71, 79]),
                          (4, [16, 21, 29, 50, 71, 79, 84])):
                vals.append(value(f"Ex7.2 H-inf index max over modes 1-{kk}",
                                  _peaks(sig[:kk].max(0), nodes), p, "Ex 7.2 (7.19)"))
        else:
            for kk, p in ((2, [33, 67]), (3, [25, 75]), (4, [20, 80])):
                vals.append(value(f"Ex7.2 H2 rms index modes 1-{kk}",
                                  _peaks(np.sqrt((sig[:kk] ** 2).sum(0)), nodes, k=2), p,
                                  "Ex 7.2 (7.18)", "the two largest maxima"))
    # Ex 7.1: y actuator at node 4, accelerometers at the 16 truss DOFs, H2 indices
    M, K = truss_2d()
    om, ze, Phi = modal_parameters(M, K, 1e-5 * K)
    b = np.abs(Phi[truss_2d_dof(4, "y")])
    g = modal_norm_matrix(om, ze, b, (np.abs(Phi) * om).T, "h2")   # (16 modes, 16 sensors)
    sig = np.sqrt(((g / np.sqrt((g**2).sum())) ** 2).sum(0))
    names = [f"{n}{d}" for n in (2, 3, 4, 5, 7, 8, 9, 10) for d in "xy"]
    best = sorted(names[i] for i in np.argsort(-sig)[:4])
    vals.append(value("Ex7.1 best four accelerometers", best, sorted(["4y", "5y", "9y", "10y"]),
                      "Ex 7.1", "unit weights, H2 indices; D = 1e-5 K assumed"))
    return write_results(out_dir, NAME, TITLE, vals)
