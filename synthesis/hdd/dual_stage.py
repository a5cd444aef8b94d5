"""Dual-stage (VCM + microactuator) servo scheme of Chen et al. ch. 9 (Fig. 9.4).

Only the head position y = y_v + y_m is measured.  The microactuator is nearly a static
gain at low frequency (9.4), y_m ≈ K_s u_m with K_s = 0.722, so

- the microactuator displacement is estimated from its input, ŷ_m = K_s u_m, and the VCM
  controller (MSC or CNF of ch. 7) works on ŷ_v = y − ŷ_m;
- the microactuator path u_m = K_m H_f(s)(r − ŷ_v) — the VCM's estimated tracking error,
  the signal whose size the switch tests — is switched on only near the target,
  |r − ŷ_v| < 1.2 µm (the switch gates the filter input, so u_m is smooth), through the
  low-pass filter (9.5)
  H_f(s) = (3000π)² / (s² + 4500π s + (3000π)²), and saturated to ±2 V; the micro
  displacement is limited to ±1 µm by its range (modelled as the clipped estimate).

Fig. 9.4 is lost; the wiring is reconstructed from the text.  Driving the micro path with
the VCM's error (``micro_input="vcm_error"``, the default) makes it a feed-forward of the
VCM loop's error — the decoupled dual-stage structure, in which y_m → 0 as the VCM error
does — and reproduces the printed dual-stage improvements of Tables 9.1/9.2 at SL = 1 µm
(MSC 7.5 % vs 8.7 %, CNF 13.8 % vs 13.5 %); driving it with the head error r − y
(``"head_error"``, a micro loop around the VCM loop) gives about half of them.

The plant is the VCM (9.1) in parallel with the microactuator (9.2); the servo law here
has the VCM law's states, the filter's two states and the microactuator model's states,
so it plugs into :func:`synthesis.hdd.servo_sim.simulate` with the combined plant of
:func:`dual_stage_plant` (input (u_v, u_m), output y = y_v + y_m).

>>> A, B, C = dual_stage_plant()
>>> A.shape, B.shape, C.shape
((8, 8), (8, 2), (1, 8))
"""

from __future__ import annotations

import numpy as np
import control

from ..errors import SynthesisError
from .servo_sim import vcm_plant

__all__ = ["microactuator_tf", "dual_stage_plant", "DualStage", "lowpass_95"]


def microactuator_tf() -> control.TransferFunction:
    """Microactuator model (9.2), V → µm."""
    return control.tf(0.722 * np.array([1.593e9, 1.708e12, 2.512e18]),
                      [1.0, 4256.0, 3.506e9, 7.496e12, 2.512e18])


def lowpass_95() -> control.StateSpace:
    """Second-order low-pass (9.5), cut-off 1.5 kHz."""
    w = 3000 * np.pi
    return control.ss(control.tf([w * w], [1.0, 4500 * np.pi, w * w]))


def dual_stage_plant():
    """(A, B, C) of the VCM (9.1) (4 states) and the microactuator (9.2) (4 states) in
    parallel: inputs (u_v, u_m) in V, output y = y_v + y_m in µm."""
    Av, Bv, Cv = vcm_plant()
    gm = control.ss(microactuator_tf())
    Am, Bm, Cm, Dm = (np.asarray(x, float) for x in (gm.A, gm.B, gm.C, gm.D))
    if np.any(Dm):
        raise SynthesisError("microactuator model must be strictly proper")
    A = np.block([[Av, np.zeros((4, Am.shape[0]))], [np.zeros((Am.shape[0], 4)), Am]])
    B = np.block([[Bv, np.zeros((4, 1))], [np.zeros((Am.shape[0], 1)), Bm]])
    C = np.hstack([Cv, Cm])
    return A, B, C


class DualStage:
    """Dual-stage servo law: a single-stage VCM law (an object like :class:`synthesis.hdd.msc.MSC`
    or :class:`synthesis.hdd.cnf.CNFReducedVCM`, one state: the velocity estimator) working on
    ŷ_v = y − K_s u_m, plus the switched, filtered proportional microactuator path driven by
    ``micro_input``: ``"vcm_error"`` r − ŷ_v (default) or ``"head_error"`` r − y.

    Controller state: (VCM law states, filter states (2)).  Inputs returned: (u_v, u_m).
    """

    def __init__(self, vcm_law, Km: float, Ks: float = 0.722, e_on: float = 1.2,
                 um_max: float = 2.0, ym_max: float = 1.0, micro_input: str = "vcm_error"):
        if micro_input not in ("vcm_error", "head_error"):
            raise SynthesisError(f"DualStage: micro_input must be 'vcm_error' or 'head_error', "
                                 f"got {micro_input!r}")
        self.vcm, self.Km, self.Ks, self.e_on = vcm_law, Km, Ks, e_on
        self.micro_input = micro_input
        self.um_max, self.ym_max = um_max, ym_max
        f = lowpass_95()
        self.fA, self.fB, self.fC = (np.asarray(x, float) for x in (f.A, f.B, f.C))
        self.nv = vcm_law.n
        self.n = self.nv + 2
        self.on = False

    @property
    def mode(self):
        return (getattr(self.vcm, "mode", 0), self.on)

    def _um(self, xc):
        um = float((self.fC @ xc[self.nv:])[0]) * self.Km
        um = float(np.clip(um, -self.um_max, self.um_max))
        # range limit of the microactuator: |ŷ_m| ≤ ym_max
        return float(np.clip(um, -self.ym_max / self.Ks, self.ym_max / self.Ks))

    def init(self, y0, r):
        self.on = False
        return np.concatenate([self.vcm.init(y0, r), np.zeros(2)])

    def control(self, xc, y, r):
        um = self._um(xc)
        yv = y - self.Ks * um
        return np.array([float(self.vcm.control(xc[:self.nv], yv, r)), um])

    def dynamics(self):
        # VCM law dynamics see ŷ_v = y − K_s u_m and u_v; the filter sees r − ŷ_v
        # (= r − y + K_s u_m) or, with micro_input="head_error", r − y
        Ac, Ly, Lu, Lr = (np.atleast_2d(np.asarray(m, float)) for m in self.vcm.dynamics())
        nv = self.nv
        A = np.zeros((self.n, self.n))
        A[:nv, :nv] = Ac
        A[nv:, nv:] = self.fA
        g = 1.0 if self.on else 0.0          # the switch gates the filter's input
        Ly_all = np.vstack([Ly.reshape(nv, 1), -g * self.fB.reshape(2, 1)])
        Lu_all = np.zeros((self.n, 2))
        Lu_all[:nv, 0:1] = Lu.reshape(nv, 1)
        Lu_all[:nv, 1:2] = -self.Ks * Ly.reshape(nv, 1)   # ŷ_v correction through u_m
        if self.micro_input == "vcm_error":
            Lu_all[nv:, 1:2] = g * self.Ks * self.fB.reshape(2, 1)
        Lr_all = np.vstack([Lr.reshape(nv, 1), g * self.fB.reshape(2, 1)])
        return A, Ly_all, Lu_all, Lr_all

    def update(self, t, xc, y, r):
        um = self._um(xc)
        yv = y - self.Ks * um
        if hasattr(self.vcm, "update"):
            xc[:self.nv] = self.vcm.update(t, xc[:self.nv], yv, r)
        self.on = abs(r - yv) < self.e_on
        return xc
