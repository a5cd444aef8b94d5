"""Periodic (multi-rate) robust track-following synthesis — Conway & Horowitz,
"A μ-synthesis approach to guaranteed cost control in track-following servos".

Periodic state-space type and interconnections (:mod:`.system`), ℓ2 semi-norm by Lemma 1,
Lemma 2, the periodic Lyapunov equation and lifting (:mod:`.norms`), periodic H2 by Riccati
equations (:mod:`.riccati`), uncertain LFT plants (:mod:`.uncertain`), Theorem 5 analysis
and the guaranteed-cost synthesis steps 1–6 (:mod:`.gcsyn`), Monte Carlo analysis
(:mod:`.montecarlo`), the paper's HDD example (:mod:`.conway`) and the project's plant from
``ModalData`` (:mod:`.track_following`).
"""

from .system import (PeriodicSS, apply_output_sampling, periodic_feedback, periodic_lft,
                     periodic_lyapunov, periodic_series, sampling_operator)
from .norms import l2seminorm_lemma1, l2seminorm_lemma2, l2seminorm_lifted, l2seminorm_lyap
from .riccati import periodic_control_riccati, periodic_filter_riccati, periodic_h2_riccati
from .uncertain import ClosedLoopLFT, UncertainPeriodicSS, close_uncertain_loop
from .gcsyn import (GCResult, balance_plant, gc_analysis, gc_synthesis_step, gcsyn_full,
                    reconstruct_controller)
from .continuation import Continuation, gcsyn_continuation, periodic_gcsyn
from .montecarlo import batched_output_rms, monte_carlo
from .api import periodic_h2syn
from .track_following import TrackFollowingDesign, track_following_from_modal, track_following_plant

__all__ = [
    "PeriodicSS", "apply_output_sampling", "periodic_feedback", "periodic_lft",
    "periodic_lyapunov", "periodic_series", "sampling_operator",
    "l2seminorm_lemma1", "l2seminorm_lemma2", "l2seminorm_lifted", "l2seminorm_lyap",
    "periodic_control_riccati", "periodic_filter_riccati", "periodic_h2_riccati",
    "ClosedLoopLFT", "UncertainPeriodicSS", "close_uncertain_loop",
    "GCResult", "balance_plant", "gc_analysis", "gc_synthesis_step", "gcsyn_full",
    "periodic_gcsyn", "reconstruct_controller", "batched_output_rms", "monte_carlo",
    "Continuation", "gcsyn_continuation",
    "periodic_h2syn", "TrackFollowingDesign", "track_following_from_modal", "track_following_plant",
]
