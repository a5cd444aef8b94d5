"""The two-row frequency plots are laid out with fixed margins (no layout engine, for speed:
flexgage.serialize.figure): nothing of them may fall outside the canvas, whatever the range
of the data (long tick labels: -1000 deg, -300 dB, 10⁻²⁰ in plain text)."""

import numpy as np
import pytest

from flexgage import figures as F
from flexgage.serialize import png_bytes

F_HZ = np.logspace(1, 4.1, 400)


def _inside(fig) -> list[str]:
    png_bytes(fig, dpi=100)  # draws it (plain log labels, as in the report)
    r = fig.canvas.get_renderer()
    box = fig.bbox
    bad = []
    for k, ax in enumerate(fig.axes):
        tb = ax.get_tightbbox(r)
        if tb.x0 < box.x0 - 1 or tb.y0 < box.y0 - 1 or tb.x1 > box.x1 + 1 or tb.y1 > box.y1 + 1:
            bad.append(f"axes {k}: {tb.bounds} outside {box.bounds}")
    return bad


@pytest.mark.parametrize("scale", [1e-15, 1.0, 1e12])
def test_bode_figure_inside_the_canvas(scale):
    s = 2j * np.pi * F_HZ
    curves = {"plant u_vcm → PES (m/V)": scale / (s * s / 1e8 + s / 1e4 + 1) / s,
              "controller PES → u_vcm (V/m)": 1 / scale * (s + 1e3) / (s + 1e5) * np.exp(-s * 3e-4),
              "loop at the VCM input": 1e3 / s * np.exp(-s * 1e-3)}  # phase down to ~-4000 deg
    assert _inside(F.bode_figure(F_HZ, curves, "Bode: plant, H2 controller and loop")) == []


@pytest.mark.parametrize("scale", [1e-20, 1.0, 1e6])
def test_pes_figure_inside_the_canvas(scale):
    psd = scale * (1e-3 / (1 + (F_HZ / 2e3) ** 4) + 1e-6)
    sigma = float(np.sqrt(np.trapezoid(psd, F_HZ)))
    fig = F.pes_figure(F_HZ, 3 * psd, psd, sigma, f"Closed-loop PES: σ = {sigma:.3g} nm, 3σ = {3 * sigma:.3g} nm")
    assert _inside(fig) == []
