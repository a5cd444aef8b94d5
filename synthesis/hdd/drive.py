"""A drive maker's disturbance and noise model for the head-positioning loop of a suspension
(:func:`synthesis.plant.hdd_plant`), at the levels of the IEEJ HDD servo benchmark
(:mod:`.ieej_data`, the published ``Function_simulation.m`` parameters).

The four sources (Chen et al. sec. 10.1, Fig. 10.2: input disturbance, output disturbance,
measurement noise; Abramovitch et al. 1998: windage and position-sensing noise lead the PES
budget of a real drive):

- **rotational vibration** (RV): the benchmark's filter ``RV`` (a torque at the VCM input,
  ``3e-10 (s + 2π 50)/(s + 2π 3) (s² + 2·20·ω₁ s + ω₁²)/(s² + 2·0.1·ω₂ s + ω₂²)``, ω₁ = 2π 2 kHz,
  ω₂ = 2π 250 Hz) driven, as in the benchmark, by white noise of variance 1/12 held at
  ``Ts/20`` — continuous intensity ``Ts/240`` A² s. It is carried over to a VCM of another
  gain by equal *head acceleration*: ``d_V = (KP_VCM / a) d_A`` (``KP_VCM`` = 3.7976e7
  m/(A s²) the benchmark's rigid-body gain, ``a`` the VCM's, Chen (6.4): 64.013 m/(V s²)).
  Its pole at 3 Hz gives the H2 controller integral action up to a few hertz (the internal
  model of the disturbance), its 250 Hz resonance loop gain there;
- **fan / windage**: the benchmark adds 13 airflow-excited arm and suspension resonances
  (2.2-9.2 kHz) to the head position, open-loop σ 2.84 nm (:func:`fan_sigma`). Here the
  airflow excites *this* suspension's modes through its FE disturbance patterns (the lateral
  head force), with the intensity that gives the same open-loop off-track σ of the flexible
  modes (:func:`windage_intensity`) — so that a strain gage can see it, as it would in a drive;
- **repeatable runout** (RRO): ``Data_RRO`` × 0.5e-10 m per servo sector at 7200 rpm
  (:func:`rro`: 209 harmonics of 120 Hz, 0.05 nm each, σ 0.511 nm). Deterministic: it enters
  the loop as the track position (``runout`` input) and its PES is the loop's steady-state
  response at the harmonics (:func:`synthesis.disturbances.harmonic_sigma`); it is not part
  of the H2 cost;
- **PES sensing noise**: white, ``σ_n`` at the PES sample rate. The benchmark has none; the
  default 1 nm (1σ) is Conway & Horowitz's (seed 003, the model of Table 1, "relatively large
  ... measuring the PES via a laser Doppler vibrometer") — conservative for a drive.

Units: SI (m, V, s). Functions are pure; :func:`drive_plant` returns the continuous
generalized plant of :func:`synthesis.plant.hdd_plant` with the RV filter in series with the
VCM input disturbance (input ``d_rv``, unit-intensity white).
"""

from __future__ import annotations

import math
from dataclasses import replace
import control as ct
import numpy as np

from ..errors import SynthesisError
from ..lti_norms import h2norm
from ..disturbances import rro_harmonics
from ..plant import PlantInfo, VCM, hdd_plant
from . import ieej_data as data

__all__ = ["fan_sigma", "rv_intensity", "rv_filter", "rro", "windage_intensity", "drive_plant",
           "SOURCES"]

#: Where each level comes from (for the report).
SOURCES = {
    "rv": "IEEJ HDD benchmark RV filter (Function_simulation.m), white input of variance 1/12 "
          "held at Ts/20, at the VCM input by equal head acceleration",
    "windage": "FE disturbance patterns scaled to the IEEJ benchmark's fan-induced open-loop "
               "head vibration σ (13 resonances, Function_simulation.m)",
    "rro": "IEEJ benchmark Data_RRO.txt × 0.5e-10 m, 420 sectors at 7200 rpm (harmonics of 120 Hz)",
    "pes_noise": "white PES sensing noise; the IEEJ benchmark has none — 1 nm (1σ) is Conway & "
                 "Horowitz's laser-vibrometer PES noise (seed 003, Table 1 model)",
}


def rv_intensity() -> float:
    """Continuous intensity of the benchmark's noise generators (RV and fan), unit² s:
    variance 1/12 held at ``Ts/20`` (same low-frequency spectral density: ``V = σ² Δt``)."""
    return (data.TS / data.MR_P) / 12.0


def rv_filter(vcm_gain: float = data.KP_VCM) -> ct.StateSpace:
    """The benchmark's RV filter driven by **unit-intensity** white noise, output the
    equivalent input of a VCM whose rigid-body head acceleration is ``vcm_gain`` per unit
    input (m/(V s²) → output in V; the default: the benchmark's own VCM, output in A)."""
    from .._lti import balance_states
    from .ieej import rv_filter as _rv

    if not vcm_gain > 0:
        raise SynthesisError(f"rv_filter: the VCM gain must be > 0, got {vcm_gain!r}")
    G = _rv()
    k = math.sqrt(rv_intensity()) * data.KP_VCM / vcm_gain
    # the companion form of the filter spans 7 decades: balance it, so that the generalized
    # plant built with it stays well scaled for the Riccati solvers
    A, B, C, t = balance_states(*(np.asarray(M, float) for M in (G.A, G.B, G.C)))
    g = math.sqrt(float(np.linalg.norm(C)) / float(np.linalg.norm(B)))  # equal B and C norms
    return ct.ss(A, B * g * k, C / g, np.asarray(G.D) * k)


def fan_sigma() -> float:
    """Open-loop σ of the benchmark's fan-induced head vibration, m: the 13 resonances
    ``g / (s² + 2ζω s + ω²)`` (``FAN``) driven by white noise of the benchmark's intensity
    (:func:`rv_intensity`: variance 1/12 held at ``Ts/20``), ``σ² = Σ V g² / (4 ζ ω³)``.
    The benchmark's own ZOH generators at ``Ts/20`` (:func:`.ieej.disturbances`) give the
    same σ to 6e-5 (tested)."""
    V = rv_intensity()
    return float(math.sqrt(sum(V * g * g / (4.0 * z * (2.0 * math.pi * f) ** 3)
                               for g, z, f in data.FAN)))


def rro() -> tuple[np.ndarray, np.ndarray]:
    """``(f_hz, amplitude_m)``: the benchmark's RRO harmonics (Data_RRO × RRO_SCALE,
    ``NUM_SECTOR`` sectors per revolution at ``RPM``)."""
    f, a, _ = rro_harmonics(data.RRO_SCALE * data.RRO, data.RPM / 60.0)
    return f, a


def windage_intensity(modal, target_sigma: float, vcm: VCM | None = None) -> float:
    """Intensity (unit² s, the unit of the FE disturbance patterns) of every windage pattern
    that makes the open-loop off-track σ of the flexible modes equal ``target_sigma`` (m).

    The windage inputs drive only the modal states of :func:`synthesis.plant.hdd_plant`
    (Oldham (9)-(13)), which are stable: σ² is their H2 norm², linear in the intensity.
    """
    if modal is None or modal.disturbance_gain is None:
        raise SynthesisError("windage_intensity: the modal data have no disturbance patterns")
    P, info = hdd_plant(modal, [], vcm or VCM(), windage=1.0)
    names = list(P.state_labels)
    s = [i for i, n in enumerate(names) if n.startswith("q")]
    w_in = [list(P.input_labels).index(n) for n in info.inputs["disturbance"] if n.startswith("f_")]
    A, B, C = (np.asarray(M, float) for M in (P.A, P.B, P.C))
    sub = ct.ss(A[np.ix_(s, s)], B[np.ix_(s, w_in)], C[:1, s], np.zeros((1, len(w_in))))
    sig1 = h2norm(sub)
    if not sig1 > 0:
        raise SynthesisError("windage_intensity: the disturbance patterns do not move the head "
                             "off track (open-loop σ 0)")
    return float((target_sigma / sig1) ** 2)


def drive_plant(modal, gages, vcm: VCM, *, pes_noise: float, windage: float | None = None,
                runout: bool = False, **kw) -> tuple[ct.StateSpace, PlantInfo]:
    """Continuous generalized plant with the drive's disturbance model.

    :func:`synthesis.plant.hdd_plant` with its white VCM input disturbance replaced by the
    RV filter (:func:`rv_filter` at ``vcm.gain``) in series with the VCM input (input
    ``d_rv`` in place of ``d_vcm``, unit intensity; the filter's states ``rv1``... appended) and the windage at ``windage`` (default
    :func:`windage_intensity` for the benchmark's :func:`fan_sigma`).

    Parameters
    ----------
    modal : fem.ModalData
    gages : list of synthesis.plant.Gage
    vcm : synthesis.plant.VCM
        Its ``disturbance`` is not used: the RV takes the place of the white VCM input
        disturbance.
    pes_noise : float
        PES noise intensity, m² s (σ_n² / f_s for σ_n at the PES rate f_s).
    windage : float, optional
        Intensity of each FE disturbance pattern, unit² s.
    runout : bool
        Add the deterministic ``runout`` input (for the RRO response).
    **kw
        Passed to :func:`synthesis.plant.hdd_plant` (microactuator, modes, ...).
    """
    vcm1 = replace(vcm, disturbance=1.0)  # the d_vcm column is then the VCM input's
    if windage is None:
        windage = windage_intensity(modal, fan_sigma(), vcm1)
    P, info = hdd_plant(modal, gages, vcm1, kw.pop("microactuator", None), pes_noise=pes_noise,
                        windage=windage, runout=runout, **kw)
    F = rv_filter(vcm.gain)
    A, B, C, D = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    Af, Bf, Cf, Df = (np.asarray(M, float) for M in (F.A, F.B, F.C, F.D))
    j = list(P.input_labels).index("d_vcm")
    bu = B[:, j:j + 1]  # = the u_vcm column: where the VCM voltage enters
    n, nf = A.shape[0], Af.shape[0]
    A2 = np.block([[A, bu @ Cf], [np.zeros((nf, n)), Af]])
    B2 = np.vstack([B, np.zeros((nf, B.shape[1]))])
    B2[:, j] = np.concatenate([bu[:, 0] * Df[0, 0], Bf[:, 0]])
    C2 = np.hstack([C, np.zeros((C.shape[0], nf))])  # d_vcm has no direct feedthrough
    inputs = ["d_rv" if x == "d_vcm" else x for x in P.input_labels]
    states = list(P.state_labels) + [f"rv{i + 1}" for i in range(nf)]
    P2 = ct.ss(A2, B2, C2, D, 0, inputs=inputs, outputs=list(P.output_labels), states=states,
               name="drive_plant")
    ren = {"d_vcm": "d_rv"}
    units = {ren.get(k, k): v for k, v in info.units.items()}
    units.update({"d_rv": "1 (unit-intensity white)", **{x: "V" for x in states[n:]}})
    desc = {ren.get(k, k): v for k, v in info.descriptions.items()}
    desc["d_rv"] = f"rotational vibration ({SOURCES['rv']})"
    dist = [ren.get(x, x) for x in info.inputs["disturbance"]]
    info2 = PlantInfo(**{**info.__dict__, "inputs": {**info.inputs, "disturbance": dist},
                         "units": units, "descriptions": desc, "states": states})
    return P2, info2
