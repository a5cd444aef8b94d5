"""Figures of ``flexgage example oldham``: the analogues of Oldham et al. Fig. 5–7 and of the
section 5 requirement, for each regime.  Every function returns the file name it wrote."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["maps_figure", "response_figure", "theta_figure", "requirement_figure"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path, name: str) -> str:
    fig.tight_layout()
    fig.savefig(out / name, dpi=110, metadata={"Software": None})
    _plt().close(fig)
    return name


def maps_figure(out: Path, tag: str, res, modal) -> str:
    """Fig. 5 analogue: best-over-angle exact and approximate cost per candidate element, top
    and bottom surface (log colour scale), ★ the best element of each map, ☆ its next 19."""
    from matplotlib.colors import LogNorm

    plt = _plt()
    c = res.candidates
    xy = modal.element_centroid[c.element, :2] * 1e3
    S = len(c.surfaces)
    span = np.ptp(xy, axis=0) + 1e-9
    panel_h = float(np.clip(5.0 * span[1] / span[0], 1.6, 4.5))   # 5-inch-wide panels
    fig, axes = plt.subplots(S, 2, figsize=(11, panel_h * S + 0.8), squeeze=False)
    for j, crit in enumerate(("lqg_exact", "lqg_approx")):
        m = res.maps[crit].min(axis=2)  # (S, E)
        pos = m[np.isfinite(m) & (m > 0)]
        norm = LogNorm(vmin=pos.min(), vmax=pos.max())
        order = np.argsort(m.ravel())[:20]
        for s in range(S):
            ax = axes[s, j]
            sc = ax.scatter(xy[:, 0], xy[:, 1], c=m[s], s=6, marker="s", cmap="viridis_r",
                            norm=norm, linewidths=0)
            for k, f in enumerate(order):
                if f // m.shape[1] == s:
                    ax.plot(*xy[f % m.shape[1]], marker="*", ms=12 if k == 0 else 6,
                            mfc="red" if k == 0 else "orange", mec="k", mew=0.4)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(f"{'exact (22)' if j == 0 else 'approximate (30)'}, {c.surfaces[s]}",
                         fontsize=9)
            ax.set_xlabel("x (mm)", fontsize=8)
            ax.set_ylabel("y (mm)", fontsize=8)
            fig.colorbar(sc, ax=ax, fraction=0.04, pad=0.01, label="J (m²)")
    return _save(fig, out, f"fig5_maps_{tag}.png")


def response_figure(out: Path, tag: str, plant, row: np.ndarray, k_sense: float) -> str:
    """Fig. 6 analogue: frequency response from the (first) disturbance to the head off-track
    (nm per unit disturbance) and to the gage strain at the best gage."""
    plt = _plt()
    A, Bw, D, C = plant.A(), plant.Bw(), plant.D(), plant.C(np.atleast_2d(row)) / k_sense
    f = np.logspace(np.log10(0.3 * plant.omega.min() / (2 * np.pi)),
                    np.log10(1.5 * plant.omega.max() / (2 * np.pi)), 800)
    eye = np.eye(A.shape[0])
    X = np.linalg.solve(1j * 2 * np.pi * f[:, None, None] * eye - A, Bw[None, :, :1])
    z = np.abs((D @ X)[:, 0, 0]) * 1e9
    y = np.abs((C @ X)[:, 0, 0]) * 1e9
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.loglog(f / 1e3, z, label="head off-track (nm per unit w)")
    ax.loglog(f / 1e3, y, label="gage strain (nε per unit w)")
    for fi in plant.omega / (2 * np.pi):
        ax.axvline(fi / 1e3, color="0.85", lw=0.8, zorder=0)
    ax.set_xlabel("frequency (kHz)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"disturbance → off-track and → gage ({tag} regime)", fontsize=9)
    return _save(fig, out, f"fig6_response_{tag}.png")


def theta_figure(out: Path, studies: dict) -> str:
    """Fig. 7 analogue: cost versus gage angle at each regime's best element, exact and
    approximate, normalized by the exact minimum."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for k, (tag, st) in enumerate(studies.items()):
        f7 = st["fig7"]
        th, J, Ja = np.asarray(f7["theta_deg"]), np.asarray(f7["J_exact"]), np.asarray(f7["J_approx"])
        col = f"C{k}"
        b = st["best"]
        ax.semilogy(th, J / J.min(), "-", color=col,
                    label=f"{tag}: exact, element {b['element']} {b['surface']}")
        ax.semilogy(th, Ja / J.min(), "--", color=col, label=f"{tag}: approximate")
    ax.set_xlabel("gage angle θ (deg)")
    ax.set_ylabel("J / min J (exact)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, out, "fig7_theta.png")


def requirement_figure(out: Path, studies: dict) -> str:
    """Section 5 analogue: strain per nm of off-track per mode at each regime's best gage."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    width = 0.8 / max(len(studies), 1)
    for k, (tag, st) in enumerate(studies.items()):
        spn = np.asarray(st["requirement"]["strain_per_nm"]) * 1e9
        x = np.asarray(st["mode_numbers"]) - 1 + k * width
        ax.bar(x, spn, width, label=tag)
    ax.axhline(56, color="k", ls=":", lw=1, label="paper: 56 nε/nm (mode 5)")
    n = max(max(st["mode_numbers"]) for st in studies.values())
    ax.set_xticks(np.arange(n) + 0.4, [str(i + 1) for i in range(n)])
    ax.set_yscale("log")
    ax.set_xlabel("mode")
    ax.set_ylabel("gage strain per nm off-track (nε/nm)")
    ax.legend(fontsize=7)
    return _save(fig, out, "requirement.png")
