"""Controller synthesis and servo analysis for flexible structures.

The top level is the LTI core (python-control conventions, ``control.StateSpace`` in and out,
continuous and discrete time, no slycot): the HDD generalized plant builder
(:mod:`synthesis.plant`), :func:`h2syn` and :func:`hinfsyn` (Riccati or LMI; both return the
named tuple ``(K, CL, gamma, info)``, :mod:`synthesis.result`), LQR/Kalman/LQG
(:mod:`synthesis.lqg`), checked Riccati solvers (:mod:`synthesis.riccati`), closed-loop
analysis (:mod:`synthesis.analysis`), stability margins (:mod:`synthesis.margins`), bilinear
transforms (:mod:`synthesis.bilinear`) and export (:mod:`synthesis.export`).

Sub-packages (imported on demand):

- :mod:`synthesis.hdd`: hard-disk-drive servo techniques of Chen, Lee & Venkataramanan —
  PTOS, mode-switching control, CNF, RPT, notch filters, frequency-response identification,
  the dual-stage scheme and the seek/settle simulator;
- :mod:`synthesis.textbook`: Gawronski's modal forms, grammians, balancing, norms, reduction
  and balanced LQG/H∞ controllers, his structural models, and Chen's piezo actuator example;
- :mod:`synthesis.periodic`: periodic (multi-rate) H2 and guaranteed-cost synthesis (Conway &
  Horowitz) and the track-following design from modal data.
"""

from .errors import SynthesisError
from .riccati import solve_care, solve_dare, care_residual, dare_residual
from .result import SynthesisInfo, SynthesisResult
from .h2 import h2syn
from .hinf import hinfsyn, hinf_feasible
from .lmi import h2syn_lmi, hinfsyn_lmi
from .lti_norms import h2norm, hinfnorm
from .analysis import (
    pes_sigma,
    output_rms,
    sensitivity,
    simulate,
    step_metrics,
)
from .margins import loop_margins, disk_margin, classical_margins
from .lqg import lqr, dlqr, lqe, dlqe, lqg, lqg_cost, cheap_control_cost
from .plant import Gage, VCM, Microactuator, PlantInfo, hdd_plant, vcm_plant, discretize
from .export import save_mat, load_mat, save_json, load_json
from .bilinear import c2d_bilinear, d2c_bilinear

__all__ = [
    "SynthesisError",
    "solve_care",
    "solve_dare",
    "SynthesisInfo",
    "SynthesisResult",
    "care_residual",
    "dare_residual",
    "h2syn",
    "hinfsyn",
    "hinf_feasible",
    "h2syn_lmi",
    "hinfsyn_lmi",
    "h2norm",
    "hinfnorm",
    "pes_sigma",
    "output_rms",
    "sensitivity",
    "loop_margins",
    "disk_margin",
    "simulate",
    "step_metrics",
    "classical_margins",
    "lqr",
    "dlqr",
    "lqe",
    "dlqe",
    "lqg",
    "lqg_cost",
    "cheap_control_cost",
    "Gage",
    "VCM",
    "Microactuator",
    "PlantInfo",
    "hdd_plant",
    "vcm_plant",
    "discretize",
    "save_mat",
    "load_mat",
    "save_json",
    "load_json",
    "c2d_bilinear",
    "d2c_bilinear",
]
