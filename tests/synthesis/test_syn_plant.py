"""Generalized HDD plant: Chen (6.4)/(9.2) numbers (REFERENCES.md), Oldham's structure,
names/units/shapes, ZOH discretization and noise normalization, errors."""

import math

import control as ct
import numpy as np
import pytest

from synthesis import (
    VCM,
    Gage,
    Microactuator,
    SynthesisError,
    discretize,
    h2syn,
    hdd_plant,
    pes_sigma,
    vcm_plant,
)
from synthesis.plant import chen_microactuator_tf
from synthesis.synthetic import synthetic_modal


def test_chen_vcm_64_frequency_response():
    """u_vcm -> pes_meas equals 6.4013e7/s^2 * 2.467e8/(s^2 + 2513 s + 2.467e8) um/V."""
    P, info = vcm_plant()
    G = P[info.outputs["measurement"].index("pes_meas") + 2, 2]
    for f in (10.0, 300.0, 2500.0, 8000.0):
        s = 2j * math.pi * f
        ref = 6.4013e7 / s**2 * 2.467e8 / (s**2 + 2.513e3 * s + 2.467e8) * 1e-6  # m/V
        assert G(s)[()] == pytest.approx(ref, rel=1e-10)
    poles = np.sort_complex(np.linalg.eigvals(np.asarray(P.A)))
    res = poles[np.abs(poles) > 1]
    wn = np.abs(res[0])
    assert wn / (2 * math.pi) == pytest.approx(2499.8, abs=0.1)  # 2.5 kHz
    assert -res[0].real / wn == pytest.approx(0.0800, abs=1e-4)  # zeta = 0.08
    assert info.u_max["u_vcm"] == 3.0


def test_chen_microactuator_92_poles():
    f = np.sort(np.abs(ct.poles(chen_microactuator_tf())) / (2 * math.pi))
    assert f[0] == pytest.approx(5.05e3, rel=2e-3) and f[-1] == pytest.approx(7.95e3, rel=2e-3)
    assert ct.dcgain(chen_microactuator_tf()) == pytest.approx(0.722e-6, rel=1e-12)
    P, info = hdd_plant(None, microactuator=Microactuator())
    G = P[list(P.output_labels).index("rpes"), list(P.input_labels).index("u_ma")]
    # (the plant's rigid-body states make A singular: evaluate at 1 Hz, far below 5 kHz)
    assert abs(G(2j * math.pi)[()]) == pytest.approx(0.722e-6, rel=1e-6)


def test_plant_structure_names_units():
    md = synthetic_modal(n_modes=3, n_elements=10)
    g = Gage(4, "bottom", 30.0)
    P, info = hdd_plant(md, [g], microactuator=Microactuator(model="second_order"), runout=True)
    assert info.inputs["control"] == ["u_vcm", "u_ma"]
    assert info.outputs["measurement"] == ["pes_meas", "rpes", g.label]
    assert list(P.input_labels[-2:]) == ["u_vcm", "u_ma"]
    assert list(P.output_labels[-3:]) == info.outputs["measurement"]
    assert P.nstates == 2 + 2 + 2 * 3 + 2
    for name in list(P.input_labels) + list(P.output_labels):
        assert name in info.units
    assert info.units[g.label] == "V" and info.units["pes"] == "m" and info.units["u_vcm"] == "V"
    # gage row: K_sense * Mohr strain on the modal displacement states (Oldham (2), (14), (38))
    row = np.asarray(P.C)[list(P.output_labels).index(g.label)]
    c = md.gage_strain("bottom", math.radians(30.0))[:, 3]
    assert np.allclose(row[4:10:2], 60.0 * c) and np.allclose(row[5:10:2], 0.0)
    # head row: rigid body + offtrack per mode + microactuator (Oldham (1), (15))
    head = np.asarray(P.C)[list(P.output_labels).index("pes_meas")]
    assert head[0] == 1.0 and np.allclose(head[4:10:2], md.offtrack)
    # runout enters pes with -1 and is dropped for synthesis
    D = np.asarray(P.D)
    assert D[0, list(P.input_labels).index("runout")] == -1.0
    Ps = info.synthesis_plant(P)
    assert "runout" not in Ps.input_labels and Ps.ninputs == P.ninputs - 1
    K, CL, g2, _ = h2syn(Ps, info.nmeas, info.ncon)
    assert np.isfinite(g2)


def test_modal_vcm_coupling():
    """Oldham (3) with base excitation: the DC gain from the arm acceleration state to each
    modal coordinate is vcm_gain * a / (L w^2)."""
    md = synthetic_modal(n_modes=2, n_elements=6)
    P, info = hdd_plant(md, [], VCM(resonance_wn2=None))
    A, B = np.asarray(P.A), np.asarray(P.B)
    iu = list(P.input_labels).index("u_vcm")
    L = 0.05
    # steady modal displacement under constant base acceleration a*u: q = g a u / (L w^2)
    sub = slice(2, 6)
    q = -np.linalg.solve(A[sub, sub], B[sub, iu])
    assert np.allclose(q[::2], md.vcm_gain * VCM().gain / (L * md.omega**2), rtol=1e-12)


def test_discretize_noise_normalization():
    P, info = vcm_plant()
    Pd, infod = discretize(P, info, 10e3)
    assert Pd.dt == pytest.approx(1e-4) and infod.dt == pytest.approx(1e-4)
    j = list(P.input_labels).index("n_pes")
    # sensor noise: intensity V sampled at fs has variance V fs -> D column sqrt(V / T)
    assert np.asarray(Pd.D)[2, j] == pytest.approx(np.asarray(P.D)[2, j] / math.sqrt(1e-4))
    # controls: exact ZOH
    Gd = ct.c2d(P[2, 2], 1e-4, "zoh")
    z = np.exp(2j * math.pi * 500 * 1e-4)
    assert Pd[2, 2](z)[()] == pytest.approx(Gd(z)[()], rel=1e-9)
    K, CL, g, _ = h2syn(Pd, infod.nmeas, infod.ncon)
    s, s3 = pes_sigma(CL)
    assert 0 < s < 1e-6


def test_errors():
    md = synthetic_modal(n_modes=2, n_elements=6)
    with pytest.raises(SynthesisError, match="element 999"):
        hdd_plant(md, [Gage(999, "top", 0.0)])
    with pytest.raises(SynthesisError, match="surface"):
        Gage(1, "side", 0.0)
    with pytest.raises(SynthesisError, match="ELEMENT:SURFACE:THETA"):
        Gage.parse("12:top")
    assert Gage.parse("12:top:11.5").theta_deg == 11.5
    md.meta.pop("pivot")
    with pytest.raises(SynthesisError, match="arm_length"):
        hdd_plant(md, [])
    with pytest.raises(SynthesisError, match="sample rate"):
        discretize(*vcm_plant(), -1.0)
