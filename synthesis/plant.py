"""Generalized plant of a head-positioning servo built from ``ModalData`` and chosen gages.

Structure (continuous time, SI units)::

    VCM (Chen (6.4)):   y_rb'' = a r,   r'' + 2 zeta_r w_r r' + w_r^2 r = w_r^2 (u_vcm + d_vcm)
    suspension modes:   q_i'' + 2 zeta_i w_i q_i' + w_i^2 q_i
                          = vcm_gain_i * (a r / L_arm) + sum_k disturbance_gain_ik f_k
    microactuator:      x_ma = G_ma(s) u_ma   (Chen (9.2), or Oldham (4) second order)
    head off-track:     y_head = y_rb + sum_i offtrack_i q_i + x_ma        (Oldham (1))
    gage k:             e_k = K_sense,k * sum_i c_ki q_i,  c_ki by Mohr (Oldham (2), (38))

with the modal states ``(q_i, q_i'/w_i)`` of Oldham (9)-(13). ``a r`` is the rigid-body
head acceleration (``a = 6.4013e7 um/(V s^2) = 64.013 m/(V s^2)``), the base angular
acceleration is ``a r / L_arm`` (``L_arm``: pivot -> head distance).

Signals (every one named; units in :attr:`PlantInfo.units`):

- exogenous ``w`` (white, **unit intensity** in continuous time / unit variance in discrete
  time; the physical intensities are in the input matrices): ``d_vcm`` (VCM input
  disturbance), ``f_<pattern>`` (windage), ``n_pes``, ``n_rpes``, ``n_<gage>`` (sensor noise);
  optionally ``runout`` (track runout / reference, m, deterministic, not for synthesis);
- controls ``u``: ``u_vcm`` [V], ``u_ma`` [V] (with a microactuator);
- performance ``z``: ``pes`` [m] = ``y_head - runout``, ``zu_vcm`` and ``zu_ma`` [m]
  (control effort times its weight);
- measurements ``y``: ``pes_meas`` [m], ``rpes`` [m] (= ``c_es x_ma`` + noise), gage
  signals [V].

Examples
--------
>>> P, info = vcm_plant()          # Chen (6.4) alone
>>> P.input_labels, P.output_labels
(['d_vcm', 'n_pes', 'u_vcm'], ['pes', 'zu_vcm', 'pes_meas'])
>>> info.nmeas, info.ncon
(1, 1)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control as ct
import numpy as np

from .errors import SynthesisError

__all__ = [
    "Gage",
    "VCM",
    "Microactuator",
    "PlantInfo",
    "hdd_plant",
    "vcm_plant",
    "discretize",
    "chen_vcm_tf",
    "chen_microactuator_tf",
]

# Chen et al. (6.4)/(9.1): kv ky = 6.4013e7 um/(V s^2); resonance s^2 + 2513 s + 2.467e8
CHEN_VCM_GAIN = 6.4013e7 * 1e-6  # m/(V s^2)
CHEN_VCM_WN2 = 2.467e8  # rad^2/s^2
CHEN_VCM_2ZW = 2.513e3  # rad/s
# Chen (9.2): 0.722 (1.593e9 s^2 + 1.708e12 s + 2.512e18)/(s^4 + 4256 s^3 + 3.506e9 s^2
# + 7.496e12 s + 2.512e18), um/V
CHEN_MA_NUM = [0.722 * 1.593e9 * 1e-6, 0.722 * 1.708e12 * 1e-6, 0.722 * 2.512e18 * 1e-6]
CHEN_MA_DEN = [1.0, 4256.0, 3.506e9, 7.496e12, 2.512e18]


def chen_vcm_tf() -> ct.TransferFunction:
    """Chen (6.4) VCM model ``u [V] -> head position [m]``."""
    return ct.tf([CHEN_VCM_GAIN * CHEN_VCM_WN2], [1.0, CHEN_VCM_2ZW, CHEN_VCM_WN2, 0.0, 0.0])


def chen_microactuator_tf() -> ct.TransferFunction:
    """Chen (9.2) microactuator model ``u_ma [V] -> relative displacement [m]``."""
    return ct.tf(CHEN_MA_NUM, CHEN_MA_DEN)


@dataclass
class Gage:
    """A strain gage on one element surface at angle ``theta_deg`` (docs/architecture.md, "Units, frames and conventions").

    ``k_sense`` [V/strain] (Oldham Table 1: 60), ``noise`` intensity [V^2 s] (Oldham
    Table 1: v = 1e-15 V^2), ``element`` is the source element id (``ModalData.element_id``).
    """

    element: int
    surface: str
    theta_deg: float
    k_sense: float = 60.0
    noise: float = 1e-15 / 5e4
    name: str | None = None

    def __post_init__(self) -> None:
        if self.surface not in ("top", "bottom"):
            raise SynthesisError(f"gage surface must be 'top' or 'bottom', got {self.surface!r}")
        if not np.isfinite(self.theta_deg):  # not a NaN plant matrix C later
            raise SynthesisError(f"gage {self.element}:{self.surface}: the angle THETA must be a "
                                 f"finite number of degrees, got {self.theta_deg!r}")
        if not (self.noise > 0):
            raise SynthesisError(f"gage {self.label}: noise intensity must be > 0, got {self.noise!r}")

    @property
    def label(self) -> str:
        return self.name or f"gage_{self.element}_{self.surface}_{self.theta_deg:g}"

    @classmethod
    def parse(cls, text: str, **kw) -> "Gage":
        """``"ELEMENT:SURFACE:THETA"`` (theta in degrees), e.g. ``"1346:top:11"``."""
        parts = text.split(":")
        if len(parts) != 3:
            raise SynthesisError(f"gage {text!r}: expected ELEMENT:SURFACE:THETA, e.g. 1346:top:11")
        try:
            elem, theta = int(parts[0]), float(parts[2])
        except ValueError:
            raise SynthesisError(f"gage {text!r}: ELEMENT must be an integer and THETA a number (degrees)") from None
        return cls(elem, parts[1].strip().lower(), theta, **kw)


@dataclass
class VCM:
    """Voice-coil actuator; defaults are Chen (6.4), ``|u| <= 3 V`` (Chen sec. 6.3).

    ``gain``: rigid-body head acceleration per volt [m/(V s^2)]; ``resonance_wn2`` [rad^2/s^2]
    and ``resonance_2zw`` [rad/s]: the arm resonance ``wn^2/(s^2 + 2 zeta wn s + wn^2)`` (None:
    pure double integrator); ``arm_length`` [m] (None: from the ModalData ``head_point`` and
    ``pivot``); ``weight`` [m/V] of the control effort in ``z``; ``disturbance`` intensity
    [V^2 s] of the input disturbance ``d_vcm`` (torque noise, bias), needed so the rigid body is
    excited by ``w``.
    """

    gain: float = CHEN_VCM_GAIN
    resonance_wn2: float | None = CHEN_VCM_WN2
    resonance_2zw: float = CHEN_VCM_2ZW
    arm_length: float | None = None
    u_max: float = 3.0
    weight: float = 1e-8
    disturbance: float = 1e-8


@dataclass
class Microactuator:
    """Microactuator with relative-position output (RPES).

    ``model="chen"``: Chen (9.2) (DC gain 0.722 um/V); ``model="second_order"``: Oldham (4)
    ``x'' + 2 zeta w x' + w^2 x = K u`` with DC gain ``gain`` [m/V]. ``rpes_gain`` c_es [m/m],
    ``rpes_noise`` intensity [m^2 s], ``u_max`` [V] (Chen sec. 9.2: 2 V), ``weight`` [m/V].
    """

    model: str = "chen"
    gain: float = 0.722e-6
    freq_hz: float = 5000.0
    zeta: float = 0.05
    rpes_gain: float = 1.0
    rpes_noise: float = (0.3e-9) ** 2 / 5e4
    u_max: float = 2.0
    weight: float = 1e-8

    def realization(self):
        if self.model == "chen":
            sys = ct.tf2ss(chen_microactuator_tf())
        elif self.model == "second_order":
            w = 2 * math.pi * self.freq_hz
            sys = ct.ss([[0.0, w], [-w, -2 * self.zeta * w]], [[0.0], [self.gain * w]], [[1.0, 0.0]], [[0.0]])
        else:
            raise SynthesisError(f"microactuator model must be 'chen' or 'second_order', got {self.model!r}")
        A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
        if np.any(D):
            raise SynthesisError("microactuator model must be strictly proper")
        # diagonal balancing for conditioning
        import scipy.linalg as sla

        _, (s, _) = sla.matrix_balance(A, permute=False, separate=True)
        return A * (1 / s)[:, None] * s[None, :], B / s[:, None], C * s[None, :]


@dataclass
class PlantInfo:
    """Partition, signal units and descriptions of a generalized plant.

    ``nmeas``/``ncon`` are the python-control partition sizes (measurements and controls
    last); ``inputs``/``outputs`` map group names (``disturbance``, ``noise``, ``runout``,
    ``control``; ``performance``, ``measurement``) to signal names in order.
    """

    nmeas: int
    ncon: int
    inputs: dict[str, list[str]]
    outputs: dict[str, list[str]]
    units: dict[str, str]
    descriptions: dict[str, str]
    dt: float = 0.0
    u_max: dict[str, float] = field(default_factory=dict)
    states: list[str] = field(default_factory=list)
    gages: list[Gage] = field(default_factory=list)

    def index(self, P, names) -> list[int]:
        """Input indices of ``names`` in ``P``."""
        return [list(P.input_labels).index(n) for n in names]

    def synthesis_plant(self, P):
        """``P`` without the deterministic ``runout`` input (what ``h2syn``/``hinfsyn`` take)."""
        drop = set(self.inputs.get("runout", []))
        if not drop:
            return P
        keep = [i for i, n in enumerate(P.input_labels) if n not in drop]
        return ct.ss(P.A, P.B[:, keep], P.C, P.D[:, keep], P.dt, inputs=[P.input_labels[i] for i in keep],
                     outputs=list(P.output_labels), states=list(P.state_labels), name=P.name)

    def loop_plant(self, P):
        """The ``u -> y`` block ``P22`` (for margins and sensitivity)."""
        u = self.inputs["control"]
        y = self.outputs["measurement"]
        ii = self.index(P, u)
        oo = [list(P.output_labels).index(n) for n in y]
        return ct.ss(P.A, P.B[:, ii], P.C[oo], P.D[np.ix_(oo, ii)], P.dt, inputs=u, outputs=y)


def _arm_length(modal, vcm: VCM) -> float:
    if vcm.arm_length is not None:
        if not vcm.arm_length > 0:
            raise SynthesisError(f"VCM arm_length must be > 0 m, got {vcm.arm_length!r}")
        return float(vcm.arm_length)
    meta = getattr(modal, "meta", {}) or {}
    head, piv = meta.get("head_point"), meta.get("pivot")
    if head is None or piv is None:
        raise SynthesisError(
            "VCM arm_length is needed: give VCM(arm_length=...) or ModalData meta 'head_point' and 'pivot'"
        )
    d = np.asarray(head, dtype=float)[:2] - np.asarray(piv, dtype=float)[:2]
    L = float(np.hypot(*d))
    if not L > 0:
        raise SynthesisError("ModalData meta: head_point and pivot coincide (arm length 0)")
    return L


def hdd_plant(
    modal=None,
    gages: list[Gage] | None = None,
    vcm: VCM | None = None,
    microactuator: Microactuator | None = None,
    *,
    pes_noise: float = (1e-9) ** 2 / 5e4,
    windage: float | list[float] = 1e-13,
    modes=None,
    runout: bool = False,
    measure_pes: bool = True,
    measure_rpes: bool = True,
    pes_weight: float = 1.0,
):
    """Continuous-time generalized plant ``(P, info)`` (see the module docstring).

    Parameters
    ----------
    modal : ModalData or None
        Suspension modes (``offtrack`` required; ``vcm_gain``/``disturbance_gain`` optional).
        None: rigid VCM only (Chen's setting).
    gages : list of Gage
        Strain gages to measure (element ids of ``modal.element_id``).
    vcm : VCM
        Actuator (default Chen (6.4)).
    microactuator : Microactuator or None
        Second actuator with RPES output (None: single stage).
    pes_noise : float
        PES measurement-noise intensity [m^2 s] (default: 1 nm RMS at 50 kHz).
    windage : float or list
        Intensity of every ``disturbance_gain`` pattern [unit^2 s] (unit of the pattern, e.g.
        N for a force).
    modes : index array or slice, optional
        Subset of modes to keep.
    runout : bool
        Add the deterministic ``runout`` input (m): the track position, entering ``pes`` and
        ``pes_meas`` with sign -1 (a step is a track step).
    measure_pes, measure_rpes : bool
        Which position signals are measured.
    pes_weight : float
        Weight of the PES in ``z`` (dimensionless).

    Returns
    -------
    P : control.StateSpace
        Named inputs ``[w; u]`` and outputs ``[z; y]``.
    info : PlantInfo
    """
    vcm = VCM() if vcm is None else vcm
    gages = list(gages or [])
    if gages and modal is None:
        raise SynthesisError("gages need modal data (strains)")
    if modal is not None and modes is not None:
        modal = modal.select_modes(modes)
    nm = 0 if modal is None else modal.n_modes
    if modal is not None and modal.offtrack is None:
        raise SynthesisError("ModalData has no 'offtrack' (head off-track displacement per mode)")
    for name, val in (("pes_noise", pes_noise),):
        if not val > 0:
            raise SynthesisError(f"{name} intensity must be > 0, got {val!r}")
    units: dict[str, str] = {}
    desc: dict[str, str] = {}
    states: list[str] = []

    # ---- state layout --------------------------------------------------------------
    blocks = []  # (A_block)
    s_rb = len(states)
    states += ["y_rb", "v_rb"]
    has_res = vcm.resonance_wn2 is not None
    if has_res:
        s_res = len(states)
        states += ["r_vcm", "r_vcm_dot_n"]
    s_mod = len(states)
    for i in range(nm):
        states += [f"q{i + 1}", f"q{i + 1}_dot_n"]
    ma = microactuator
    if ma is not None:
        Ama, Bma, Cma = ma.realization()
        s_ma = len(states)
        states += [f"x_ma{i + 1}" for i in range(Ama.shape[0])]
    n = len(states)
    del blocks

    # ---- inputs ---------------------------------------------------------------------
    w_dist = ["d_vcm"]
    pats = []
    if modal is not None and modal.disturbance_gain is not None:
        l = modal.disturbance_gain.shape[1]
        pats = list(modal.disturbance_names) if modal.disturbance_names else [f"windage{k + 1}" for k in range(l)]
        w_dist += [f"f_{p}" for p in pats]
        win = np.broadcast_to(np.asarray(windage, dtype=float), (l,))
        if np.any(win < 0):
            raise SynthesisError("windage intensities must be >= 0")
    y_names = (["pes_meas"] if measure_pes else []) + (["rpes"] if (ma is not None and measure_rpes) else [])
    y_names += [g.label for g in gages]
    if not y_names:
        raise SynthesisError("no measured output: enable measure_pes, add a microactuator with RPES or gages")
    if len(set(g.label for g in gages)) != len(gages):
        raise SynthesisError("two gages have the same name; give distinct Gage.name values")
    w_noise = [f"n_{y}" if y != "pes_meas" else "n_pes" for y in y_names]
    w_run = ["runout"] if runout else []
    u_names = ["u_vcm"] + (["u_ma"] if ma is not None else [])
    inputs = w_dist + w_noise + w_run + u_names
    z_names = ["pes", "zu_vcm"] + (["zu_ma"] if ma is not None else [])
    outputs = z_names + y_names
    iu = {name: k for k, name in enumerate(inputs)}
    io = {name: k for k, name in enumerate(outputs)}
    A = np.zeros((n, n))
    B = np.zeros((n, len(inputs)))
    C = np.zeros((len(outputs), n))
    D = np.zeros((len(outputs), len(inputs)))

    # ---- VCM ------------------------------------------------------------------------
    a = float(vcm.gain)
    if not a > 0:
        raise SynthesisError(f"VCM gain must be > 0, got {vcm.gain!r}")
    if not vcm.disturbance > 0:
        raise SynthesisError("VCM disturbance intensity must be > 0 (the rigid body must be excited by w)")
    sd = math.sqrt(vcm.disturbance)
    A[s_rb, s_rb + 1] = 1.0
    if has_res:
        wr = math.sqrt(vcm.resonance_wn2)
        zr2 = vcm.resonance_2zw
        A[s_res, s_res + 1] = wr
        A[s_res + 1, s_res] = -wr
        A[s_res + 1, s_res + 1] = -zr2
        B[s_res + 1, iu["u_vcm"]] = wr
        B[s_res + 1, iu["d_vcm"]] = wr * sd
        A[s_rb + 1, s_res] = a  # head acceleration a r
        base_row = np.zeros(n)
        base_row[s_res] = a  # rigid acceleration as a function of the state
        base_u = 0.0
    else:
        B[s_rb + 1, iu["u_vcm"]] = a
        B[s_rb + 1, iu["d_vcm"]] = a * sd
        base_row = np.zeros(n)
        base_u = a
    units.update(u_vcm="V", d_vcm="1 (unit-intensity white)")
    desc.update(u_vcm="VCM voltage", d_vcm=f"VCM input disturbance, intensity {vcm.disturbance:g} V^2 s")

    # ---- suspension modes (Oldham (9)-(13)) -----------------------------------------
    head_row = np.zeros(n)
    head_row[s_rb] = 1.0
    if nm:
        L = _arm_length(modal, vcm)
        w, z = modal.omega, modal.zeta
        g = np.zeros(nm) if modal.vcm_gain is None else np.asarray(modal.vcm_gain, dtype=float)
        idx = s_mod + 2 * np.arange(nm)
        A[idx, idx + 1] = w
        A[idx + 1, idx] = -w
        A[idx + 1, idx + 1] = -2 * z * w
        # base angular acceleration (a r / L or a u / L) drives the modes
        A[idx + 1, :] += np.outer(g / (L * w), base_row)
        if base_u:
            B[idx + 1, iu["u_vcm"]] += g * base_u / (L * w)
            B[idx + 1, iu["d_vcm"]] += g * base_u * sd / (L * w)
        for k, p in enumerate(pats):
            B[idx + 1, iu[f"f_{p}"]] = modal.disturbance_gain[:, k] * math.sqrt(win[k]) / w
            units[f"f_{p}"] = "1 (unit-intensity white)"
            desc[f"f_{p}"] = f"windage pattern {p!r}, intensity {win[k]:g} unit^2 s"
        head_row[idx] = modal.offtrack
    if ma is not None:
        m = Ama.shape[0]
        A[s_ma : s_ma + m, s_ma : s_ma + m] = Ama
        B[s_ma : s_ma + m, iu["u_ma"]] = Bma[:, 0]
        head_row[s_ma : s_ma + m] += Cma[0]
        units["u_ma"] = "V"
        desc["u_ma"] = f"microactuator voltage ({ma.model} model)"

    # ---- outputs --------------------------------------------------------------------
    C[io["pes"]] = pes_weight * head_row
    if runout:
        D[io["pes"], iu["runout"]] = -pes_weight
        units["runout"] = "m"
        desc["runout"] = "track position (runout or step reference), enters the PES with sign -1"
    units["pes"] = "m"
    desc["pes"] = "true position error y_head - runout (times pes_weight)"
    D[io["zu_vcm"], iu["u_vcm"]] = vcm.weight
    units["zu_vcm"] = "m"
    desc["zu_vcm"] = f"VCM effort weighted by {vcm.weight:g} m/V"
    if ma is not None:
        D[io["zu_ma"], iu["u_ma"]] = ma.weight
        units["zu_ma"] = "m"
        desc["zu_ma"] = f"microactuator effort weighted by {ma.weight:g} m/V"
    if measure_pes:
        C[io["pes_meas"]] = head_row
        D[io["pes_meas"], iu["n_pes"]] = math.sqrt(pes_noise)
        if runout:
            D[io["pes_meas"], iu["runout"]] = -1.0
        units.update(pes_meas="m", n_pes="1 (unit-intensity white)")
        desc.update(pes_meas="measured PES", n_pes=f"PES noise, intensity {pes_noise:g} m^2 s")
    if ma is not None and measure_rpes:
        if not ma.rpes_noise > 0:
            raise SynthesisError("microactuator rpes_noise intensity must be > 0")
        C[io["rpes"], s_ma : s_ma + Ama.shape[0]] = ma.rpes_gain * Cma[0]
        D[io["rpes"], iu["n_rpes"]] = math.sqrt(ma.rpes_noise)
        units.update(rpes="m", n_rpes="1 (unit-intensity white)")
        desc.update(rpes="relative position of the microactuator (RPES)", n_rpes=f"RPES noise, intensity {ma.rpes_noise:g} m^2 s")
    if gages:
        ids = {int(e): k for k, e in enumerate(modal.element_id)}
        for gg in gages:
            if gg.element not in ids:
                raise SynthesisError(f"gage {gg.label}: element {gg.element} is not in the modal data")
            c = modal.gage_strain(gg.surface, math.radians(gg.theta_deg))[:, ids[gg.element]]
            C[io[gg.label], s_mod + 2 * np.arange(nm)] = gg.k_sense * c
            D[io[gg.label], iu[f"n_{gg.label}"]] = math.sqrt(gg.noise)
            units[gg.label] = "V"
            units[f"n_{gg.label}"] = "1 (unit-intensity white)"
            desc[gg.label] = f"strain gage on element {gg.element} ({gg.surface}, {gg.theta_deg:g} deg), {gg.k_sense:g} V/strain"
            desc[f"n_{gg.label}"] = f"gage noise, intensity {gg.noise:g} V^2 s"
    for s in states:
        units.setdefault(s, "")
    P = ct.ss(A, B, C, D, 0, inputs=inputs, outputs=outputs, states=states, name="hdd_plant")
    info = PlantInfo(
        nmeas=len(y_names),
        ncon=len(u_names),
        inputs={"disturbance": w_dist, "noise": w_noise, "runout": w_run, "control": u_names},
        outputs={"performance": z_names, "measurement": y_names},
        units=units,
        descriptions=desc,
        dt=0.0,
        u_max={"u_vcm": vcm.u_max, **({"u_ma": ma.u_max} if ma is not None else {})},
        states=states,
        gages=gages,
    )
    return P, info


def vcm_plant(**kw):
    """Chen's single-stage plant: VCM (6.4) with PES measurement only (``hdd_plant()``)."""
    return hdd_plant(None, None, **kw)


def discretize(P, info: PlantInfo, rate_hz: float):
    """ZOH-discrete plant at ``rate_hz`` with the noise inputs renormalized to unit variance.

    Controls and the ``runout`` input are held (ZOH). A continuous unit-intensity white input
    is represented by a held sequence of variance ``1/T`` (same low-frequency spectral
    density; for sensor noise: ideal anti-aliasing to the Nyquist frequency), so its column
    is scaled by ``1/sqrt(T)`` and the discrete input has unit variance. Outputs are sampled.
    """
    if not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise SynthesisError(f"sample rate must be a positive number of Hz, got {rate_hz!r}")
    if P.dt:
        raise SynthesisError("discretize: the plant is already discrete")
    T = 1.0 / rate_hz
    Pd = ct.c2d(ct.ss(P.A, P.B, P.C, P.D), T, method="zoh")
    B, D = np.array(Pd.B), np.array(Pd.D)
    white = set(info.inputs["disturbance"]) | set(info.inputs["noise"])
    for k, name in enumerate(P.input_labels):
        if name in white:
            B[:, k] /= math.sqrt(T)
            D[:, k] /= math.sqrt(T)
    Pd = ct.ss(Pd.A, B, Pd.C, D, T, inputs=list(P.input_labels), outputs=list(P.output_labels),
               states=list(P.state_labels), name=f"{P.name}_d")
    units = dict(info.units)
    for name in white:
        units[name] = "1 (unit-variance white sequence)"
    info_d = PlantInfo(**{**info.__dict__, "units": units, "dt": T})
    return Pd, info_d
