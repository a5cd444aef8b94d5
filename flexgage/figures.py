"""The report's figures, drawn from arrays (matplotlib Agg; see :mod:`flexgage.serialize`).

Every function returns a matplotlib ``Figure`` with labelled axes (units), titles and
colour bars, ready for :func:`flexgage.serialize.png_bytes`.
"""

from __future__ import annotations

import numpy as np

from .serialize import figure

__all__ = [
    "mode_shape_figure",
    "mesh_figure",
    "bode_figure",
    "sensitivity_figure",
    "pes_figure",
    "freq_response",
    "synthesis_figures",
]


def _polys(nodes: np.ndarray, conn: np.ndarray) -> list[np.ndarray]:
    """Polygons (k, d) of shell cells; triangles have -1 in column 4."""
    tri = conn[:, 3] < 0
    out: list[np.ndarray] = [None] * len(conn)  # type: ignore[list-item]
    for mask, k in ((tri, 3), (~tri, 4)):
        idx = np.flatnonzero(mask)
        if idx.size:
            pts = nodes[conn[idx, :k]]
            for j, i in enumerate(idx):
                out[i] = pts[j]
    return out


def mesh_figure(nodes: np.ndarray, conn: np.ndarray, regions: np.ndarray, title: str):
    """Plan view (x-y, mm) of the shell mesh coloured by region."""
    from matplotlib.collections import PolyCollection

    fig = figure(7.0, 2.6)
    ax = fig.add_subplot()
    names = sorted(set(regions.tolist()))
    cmap = _cmap("tab10")
    colors = np.array([cmap(names.index(r) % 10) for r in regions])
    polys = [p[:, :2] * 1e3 for p in _polys(nodes, conn)]
    ax.add_collection(PolyCollection(polys, facecolors=colors, edgecolors="k", linewidths=0.05))
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title)
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=cmap(i % 10), label=n) for i, n in enumerate(names)],
              loc="upper left", fontsize=7, ncol=min(len(names), 6), frameon=False,
              bbox_to_anchor=(0, -0.28))
    ax.grid(False)
    return fig


def _cmap(name: str):
    import matplotlib

    return matplotlib.colormaps[name]


def mode_shape_figure(nodes: np.ndarray, conn: np.ndarray, shape: np.ndarray, title: str):
    """Isometric view of the deformed shells (exaggerated), coloured by |u|.

    ``shape`` is the (N, 6) nodal mode shape; translations are scaled so that the largest
    displacement is 12 % of the structure's length.
    """
    from matplotlib.colors import Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    u = shape[:, :3]
    mag = np.linalg.norm(u, axis=1)
    L = float(np.ptp(nodes[:, 0])) or 1.0
    s = 0.12 * L / (mag.max() or 1.0)
    X = (nodes + s * u) * 1e3
    fig = figure(4.2, 2.7)
    ax = fig.add_subplot(projection="3d")
    cell_mag = np.where(conn >= 0, mag[np.maximum(conn, 0)], 0.0).sum(1) / (conn >= 0).sum(1)
    norm = Normalize(0.0, float(cell_mag.max()) or 1.0)
    cmap = _cmap("viridis")
    pc = Poly3DCollection(_polys(X, conn), facecolors=cmap(norm(cell_mag)), edgecolors="none")
    ax.add_collection3d(pc)
    lo, hi = X.min(0), X.max(0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    span = np.maximum(hi - lo, 1e-9)
    ax.set_box_aspect((span[0], max(span[1], 0.15 * span[0]), max(span[2], 0.15 * span[0])))
    ax.view_init(elev=28, azim=-62)
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax.set_zticks([])  # the out-of-plane scale is exaggerated: no z ticks
    ax.set_xlabel("x (mm)", labelpad=-6)
    ax.set_ylabel("y (mm)", labelpad=-6)
    ax.tick_params(labelsize=6, pad=-2)
    ax.set_title(title, fontsize=9)
    return fig


def freq_response(A, B, C, D, w, dt: float | None = None) -> np.ndarray:
    """Frequency response (len(w), p, m) of a state-space model at ``w`` rad/s.

    Continuous: ``C (jωI − A)⁻¹ B + D``; discrete with sample time ``dt``: ``z = e^{jω dt}``.

    >>> H = freq_response([[-1.0]], [[1.0]], [[1.0]], [[0.0]], np.array([0.0, 1.0]))
    >>> np.round(np.abs(H[:, 0, 0]), 4).tolist()
    [1.0, 0.7071]
    """
    A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in (A, B, C, D))
    w = np.asarray(w, float)
    s = np.exp(1j * w * dt) if dt else 1j * w
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D, (len(w),) + D.shape).astype(complex)
    M = s[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B, (len(w),) + B.shape))
    return C[None] @ X + D[None]


#: Fixed margins (left, right, bottom, top, gap; inches) of the two-row frequency plots:
#: room for 5-character tick labels and an axis label on the left, the x labels below, the
#: title above (:func:`flexgage.serialize.figure`).
_TWO_ROWS = (0.85, 0.15, 0.55, 0.35, 0.12)


def bode_figure(w_hz, curves: dict[str, np.ndarray], title: str):
    """Bode magnitude (dB) and phase (deg) of complex responses ``curves``."""
    fig = figure(6.4, 4.6, margins=_TWO_ROWS, rows=2)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for name, h in curves.items():
        h = np.asarray(h)
        ax1.semilogx(w_hz, 20 * np.log10(np.maximum(np.abs(h), 1e-300)), label=name)
        ax2.semilogx(w_hz, np.degrees(np.unwrap(np.angle(h))), label=name)
    ax1.set_ylabel("magnitude (dB)")
    ax2.set_ylabel("phase (deg)")
    ax2.set_xlabel("frequency (Hz)")
    ax1.set_title(title)
    ax1.legend(fontsize=8)
    return fig


def sensitivity_figure(w_hz, S: np.ndarray, T: np.ndarray, title: str):
    """|S| and |T| in dB with the peak of |S| marked."""
    fig = figure(6.4, 3.2)
    ax = fig.add_subplot()
    sdb = 20 * np.log10(np.maximum(np.abs(S), 1e-300))
    ax.semilogx(w_hz, sdb, label="sensitivity S")
    ax.semilogx(w_hz, 20 * np.log10(np.maximum(np.abs(T), 1e-300)), label="complementary T")
    k = int(np.argmax(sdb))
    ax.plot(w_hz[k], sdb[k], "ko", ms=4)
    ax.annotate(f"max |S| = {sdb[k]:.1f} dB at {w_hz[k]:.0f} Hz", (w_hz[k], sdb[k]),
                textcoords="offset points", xytext=(-120, 8), fontsize=7)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("magnitude (dB)")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="lower right")
    return fig


def pes_figure(w_hz, psd_open: np.ndarray | None, psd_closed: np.ndarray, sigma_nm: float,
               title: str):
    """PES power spectral density (nm²/Hz) and its cumulative σ (nm)."""
    fig = figure(6.4, 4.2, margins=_TWO_ROWS, rows=2)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    if psd_open is not None:
        ax1.loglog(w_hz, psd_open, label="open loop (windage on the head)", color="0.5")
    ax1.loglog(w_hz, psd_closed, label="closed loop")
    ax1.set_ylabel("PES PSD (nm²/Hz)")
    ax1.legend(fontsize=8)
    ax1.set_title(title)
    f = np.asarray(w_hz, float)
    cum = np.sqrt(np.concatenate([[0.0], np.cumsum(0.5 * (psd_closed[1:] + psd_closed[:-1]) * np.diff(f))]))
    ax2.semilogx(f, cum)
    ax2.axhline(sigma_nm, color="k", lw=0.6, ls="--")
    ax2.text(0.02, 0.92, f"H2 value: σ = {sigma_nm:.3g} nm (dashed)", transform=ax2.transAxes,
             va="top", fontsize=7)
    ax2.set_xlabel("frequency (Hz)")
    ax2.set_ylabel("cumulative PES σ (nm)")
    return fig


def synthesis_figures(sv):
    """``(name, figure, caption)`` of the synthesis stage's value
    (:class:`flexgage.stages.synthesis.SynthesisValue`): Bode, sensitivity and PES spectrum,
    or the periodic design's costs."""
    if sv.info.get("periodic"):
        yield from _periodic_figures(sv)
        return
    a = sv.arrays
    f = a["f_hz"]
    yield ("bode",
           bode_figure(f, {"plant u_vcm → PES (m/V)": a["G_pes"],
                             "controller PES → u_vcm (V/m)": a["K_pes"],
                             "loop at the VCM input": a["L_in"]},
                         f"Bode: plant, {sv.method.upper()} controller and loop"),
           "Bode magnitude and phase of the plant (VCM voltage to PES, with the suspension "
           "modes), the controller's PES channel and the loop transfer broken at the VCM input.")
    yield ("sensitivity",
           sensitivity_figure(f, a["S_pes"], a["T_pes"], "Sensitivity at the PES measurement"),
           "Output sensitivity S and complementary sensitivity T = 1 − S at the PES "
           "measurement (all loops closed).")
    s = sv.figures["pes_sigma_nm"]
    yield ("pes",
           pes_figure(f, None, a["pes_psd"] * 1e18, s,
                        f"Closed-loop PES: σ = {s:.3g} nm, 3σ = {3 * s:.3g} nm"),
           "One-sided power spectral density of the closed-loop PES from every noise and "
           "disturbance input, and its cumulative σ (the H2 value is the dashed line).")


def _periodic_figures(sv):
    f = sv.figures
    names = list(f["guaranteed"])
    fig = figure(6.4, 3.2)
    ax = fig.add_subplot()
    x = np.arange(len(names))
    for k, (key, lab) in enumerate((("guaranteed", "guaranteed bound"), ("worst_case", "sampled worst case"),
                                    ("nominal", "nominal"))):
        ax.bar(x + (k - 1) * 0.27, [f[key].get(n, np.nan) for n in names], 0.27, label=lab)
    ax.set_xticks(x, [f"{n} ({f['units'].get(n, '')})" for n in names])
    ax.set_ylabel("RMS")
    ax.set_title("Periodic design: guaranteed ≥ worst case ≥ nominal")
    ax.legend(fontsize=8)
    yield ("periodic_cost", fig, "Guaranteed bound, Monte Carlo worst case and nominal RMS of "
                                 "every performance output of the periodic design.")
    hist = sv.info.get("history") or []
    vals = [h.get("rms") for h in hist if isinstance(h, dict)]
    rows = [v for v in vals if v is not None]
    if rows:
        fig = figure(6.4, 3.0)
        ax = fig.add_subplot()
        arr = np.atleast_2d(np.asarray([np.ravel(r) for r in rows], float))
        for j in range(arr.shape[1]):
            ax.semilogy(np.arange(1, arr.shape[0] + 1), arr[:, j], "o-",
                        label=names[j] if j < len(names) else f"output {j + 1}")
        ax.set_xlabel("step of the alternation")
        ax.set_ylabel("guaranteed RMS")
        ax.set_title("Guaranteed cost per step")
        ax.legend(fontsize=8)
        yield ("periodic_history", fig, "Guaranteed cost of every performance output after each "
                                        "convex step of the D-K-like alternation.")
