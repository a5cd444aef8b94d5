"""The drive maker's disturbance model (synthesis.hdd.drive) against the IEEJ benchmark's
published parameters (ieej_data, transcribed from Function_simulation.m / Plant.m), each
level recomputed here by an independent formula."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synthesis.hdd import drive
from synthesis.hdd import ieej_data as data
from synthesis.plant import VCM
from synthesis.synthetic import synthetic_modal


def test_drive_levels_are_the_benchmarks():
    # sampling: 420 sectors at 7200 rpm; the noise generators run at Ts/20 with variance 1/12
    ts = 1.0 / (7200 / 60 * 420)
    assert drive.rv_intensity() == pytest.approx(ts / 20 / 12, rel=1e-15)
    # fan: 13 resonances gain/(s^2 + 2 zeta w s + w^2) as the benchmark simulates them: ZOH
    # generators at Ts/20 driven by variance-1/12 noise (ieej.disturbances), by their
    # discrete H2 norms; the continuous formula of fan_sigma agrees to 1e-4 (the generators
    # run at 1 MHz, >= 100x the highest resonance)
    from synthesis.hdd.ieej import disturbances
    from synthesis.lti_norms import h2norm

    zoh = math.sqrt(sum(h2norm(G) ** 2 for _, G in disturbances()[1]))
    assert drive.fan_sigma() == pytest.approx(zoh, rel=1e-4)
    assert drive.fan_sigma() == pytest.approx(2.8415e-9, rel=1e-3)  # recomputed, docs/synthesis.md
    # RRO: harmonics of the 120 Hz spindle frequency below the sector Nyquist; Parseval
    f, a = drive.rro()
    assert f.size == 209 and np.allclose(np.diff(f), 120.0) and f[0] == pytest.approx(120.0)
    r = data.RRO_SCALE * data.RRO
    assert math.sqrt(np.sum(a**2) / 2) == pytest.approx(np.std(r), rel=1e-9)
    assert np.std(r) == pytest.approx(0.5111e-9, rel=1e-3)


def test_rv_filter_is_the_benchmarks_at_equal_head_acceleration():
    """DC gain 3e-10 (50/3)(2000/250)^2 A per unit input of the benchmark's filter, times
    sqrt(V) for unit intensity, times KP_VCM / a for a VCM of acceleration gain a."""
    a = 64.013
    F = drive.rv_filter(a)
    k = math.sqrt(drive.rv_intensity()) * data.KP_VCM / a
    dc = 3e-10 * (50.0 / 3.0) * (2000.0 / 250.0) ** 2 * k
    assert complex(np.squeeze(F(0.0))).real == pytest.approx(dc, rel=1e-9)
    s = 1j * 2 * np.pi * np.array([1.0, 30.0, 250.0, 2000.0, 2e4])
    num = np.polyval([1.0, 2 * 20 * 2 * np.pi * 2000, (2 * np.pi * 2000) ** 2], s) * (s + 2 * np.pi * 50)
    den = np.polyval([1.0, 2 * 0.1 * 2 * np.pi * 250, (2 * np.pi * 250) ** 2], s) * (s + 2 * np.pi * 3)
    H = np.array([complex(np.squeeze(F(x))) for x in s])
    assert np.allclose(H, 3e-10 * k * num / den, rtol=1e-9)
    with pytest.raises(Exception, match="gain must be > 0"):
        drive.rv_filter(0.0)


def test_windage_intensity_gives_the_target_open_loop_sigma():
    """The calibrated windage: the head off-track sigma of the flexible modes, by a
    frequency-domain integral of sum_i offtrack_i d_i sqrt(W) / (w_i^2 - w^2 + 2j zeta_i w_i w)
    (Oldham (9)-(13) written as transfer functions), equals the target."""
    md = synthetic_modal(n_modes=4, n_elements=10)
    target = 2.84e-9
    W = drive.windage_intensity(md, target, VCM())
    w = np.concatenate([np.linspace(0, 2 * md.omega.max(), 400001)[1:], ])
    H = sum(md.offtrack[i] * md.disturbance_gain[i, 0] * math.sqrt(W)
            / (md.omega[i] ** 2 - w**2 + 2j * md.zeta[i] * md.omega[i] * w) for i in range(4))
    # two-sided unit intensity: sigma^2 = (1/pi) int_0^inf |H|^2 dw (tail beyond 2 w_max ~ w^-4)
    s2 = np.trapezoid(np.abs(H) ** 2, w) / np.pi
    assert math.sqrt(s2) == pytest.approx(target, rel=2e-3)


def test_drive_plant_puts_the_rv_at_the_vcm_input():
    """d_rv -> pes equals (u_vcm -> pes) x rv_filter at every frequency; the white VCM input
    disturbance is gone; the runout enters the PES with sign -1."""
    md = synthetic_modal(n_modes=3, n_elements=6)
    vcm = VCM(arm_length=0.05)
    P, info = drive.drive_plant(md, [], vcm, pes_noise=1e-18 / 25e3, runout=True)
    assert "d_rv" in info.inputs["disturbance"] and "d_vcm" not in list(P.input_labels)
    ins, outs = list(P.input_labels), list(P.output_labels)
    F = drive.rv_filter(vcm.gain)
    for f in (50.0, 700.0, 4000.0):
        s = 2j * np.pi * f
        R = np.asarray(P(s))
        rv = R[outs.index("pes"), ins.index("d_rv")]
        u = R[outs.index("pes"), ins.index("u_vcm")]
        assert rv == pytest.approx(u * complex(np.squeeze(F(s))), rel=1e-9)
        assert R[outs.index("pes"), ins.index("runout")] == pytest.approx(-1.0)
