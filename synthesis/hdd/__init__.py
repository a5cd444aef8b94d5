"""Hard-disk-drive servo techniques (Chen, Lee & Venkataramanan, *Hard Disk Drive Servo
Systems*): proximate time-optimal servomechanism (:mod:`.ptos`), mode-switching control
(:mod:`.msc`), composite nonlinear feedback (:mod:`.cnf`), robust and perfect tracking
(:mod:`.rpt`), notch filters (:mod:`.notch`), frequency-response identification
(:mod:`.identification`), the dual-stage VCM + microactuator scheme (:mod:`.dual_stage`) and
the fixed-step seek/settle simulator (:mod:`.servo_sim`).
"""

from .ptos import PTOS, ptos_gains_from_poles
from .msc import MSC
from .cnf import CNFReducedVCM, rho_exp
from .rpt import rpt_vcm
from .notch import notch
from .identification import fit_frf
from .dual_stage import DualStage, dual_stage_plant

__all__ = ["PTOS", "ptos_gains_from_poles", "MSC", "CNFReducedVCM", "rho_exp", "rpt_vcm", "notch",
           "fit_frf", "DualStage", "dual_stage_plant"]
