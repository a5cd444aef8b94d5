"""Reproductions of the textbooks the project implements.

Gawronski, *Advanced Structural Dynamics and Active Control of Structures*: modal forms
(:mod:`.modal_forms`), grammians (:mod:`.gramians`), balanced and almost-balanced
representations (:mod:`.balance`), modal and system norms (:mod:`.norms`), balanced and modal
reduction (:mod:`.reduction`), LQG- and H∞-balanced controllers (:mod:`.gawronski_control`) and
the book's structures (:mod:`.structures`). Chen, Lee & Venkataramanan ch. 8: the piezoelectric
bimorph actuator with hysteresis and its controller (:mod:`.piezo`).
"""

from .modal_forms import modal_parameters, nodal_ss, modal_ss, modal_from_nodal, modal1, modal2
from .gramians import (gram, gram_time_limited, gram_freq_limited, gram_time_freq_limited,
                       gram_finite_discrete, hsv)
from .balance import (balreal, almost_balanced_modal, almost_balanced_second_order, hsv_approx,
                      hsv_approx_discrete)
from .norms import hankelnorm, modal_norms, modal_norms_approx
from .reduction import balanced_truncation, modal_truncation
from .gawronski_control import (lqg_modal, lqg_balance, lqg_reduction_index, hinf_riccati,
                                hinf_rho_opt, hinf_balance, hinf_central, hinf_reduction_index)

__all__ = [
    "modal_parameters", "nodal_ss", "modal_ss", "modal_from_nodal", "modal1", "modal2",
    "gram", "gram_time_limited", "gram_freq_limited", "gram_time_freq_limited",
    "gram_finite_discrete", "hsv", "balreal", "almost_balanced_modal",
    "almost_balanced_second_order", "hsv_approx", "hsv_approx_discrete", "hankelnorm",
    "modal_norms", "modal_norms_approx", "balanced_truncation", "modal_truncation",
    "lqg_modal", "lqg_balance", "lqg_reduction_index", "hinf_riccati", "hinf_rho_opt",
    "hinf_balance", "hinf_central", "hinf_reduction_index",
]
