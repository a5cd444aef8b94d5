"""Mode-switching control (Chen et al. §5.4, §7.3): PTOS in track seeking, the reduced-
order RPT controller in track following, switched once (5.38)/(7.13) when

    |y(t1) − r| ≤ e_sw  and  |v̂(t1)| ≤ v_sw                                 (7.14)

(ch. 7: e_sw = 2 µm, v_sw = 2703 µm/s).  The RPT controller state continues from the PTOS
velocity estimator, x_v = v̂ − p y (both realizations share it: the RPT controller of
(6.11)/(7.11) is built on the same first-order observer with pole −p).

>>> from synthesis.hdd.msc import rpt_ch7
>>> k = rpt_ch7()
>>> round(float(k.B[0, 1]), -3)   # B_RC(y) = −4.1637e7 (errata of (7.12))
-41637000.0
"""

from __future__ import annotations

import numpy as np
import control

from .ptos import PTOS

__all__ = ["MSC", "rpt_ch7"]


def rpt_ch7() -> control.StateSpace:
    """The track-following RPT controller (7.11)–(7.12) with the errata B_RC(y) = −4.1637e7;
    inputs (r, y) in µm, output u in V."""
    return control.ss([[-8410.8]], [[7.9952e6, -4.1637e7]], [[-6.8905e-5]], [[0.1249, -0.4005]])


class MSC:
    """PTOS → RPT mode-switching servo law for :func:`synthesis.hdd.servo_sim.simulate`."""

    n = 1

    def __init__(self, ptos: PTOS, rpt: control.StateSpace | None = None, e_sw: float = 2.0,
                 v_sw: float = 2703.0):
        self.ptos = ptos
        self.rpt = rpt_ch7() if rpt is None else rpt
        if self.rpt.nstates != 1 or self.rpt.ninputs != 2:
            raise ValueError("MSC needs a first-order RPT controller with inputs (r, y)")
        self.e_sw, self.v_sw = e_sw, v_sw
        self.mode = 0
        self.t_switch = None

    def init(self, y0, r):
        self.mode, self.t_switch = 0, None
        return self.ptos.init(y0, r)

    def control(self, xc, y, r):
        if self.mode == 0:
            return self.ptos.control(xc, y, r)
        C, D = np.asarray(self.rpt.C), np.asarray(self.rpt.D)
        return float(C[0, 0] * xc[0] + D[0, 0] * r + D[0, 1] * y)

    def dynamics(self):
        if self.mode == 0:
            return self.ptos.dynamics()
        A, B = np.asarray(self.rpt.A), np.asarray(self.rpt.B)
        return A, B[:, 1:2], np.zeros((1, 1)), B[:, 0:1]

    def update(self, t, xc, y, r):
        if self.mode == 0:
            v = self.ptos.est.v_hat(xc[0], y)
            if abs(y - r) <= self.e_sw and abs(v) <= self.v_sw:
                self.mode, self.t_switch = 1, t
        return xc
