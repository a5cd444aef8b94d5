"""The synthesis stage's value (:class:`SynthesisValue`): the controller, the plant block and
the closed loop as state-space arrays, the figures of merit, and the files it becomes —
the cache entry (``synthesis.npz``, ``synthesis.json``) and the results
(``controller.mat`` in :func:`synthesis.export.mat_variables`' layout, ``controller.json``,
``synthesis.json``), written alike by ``flexgage run`` and ``flexgage synth``.

Part of the synthesis stage's code (:data:`flexgage.stages.synthesis.STAGE`'s fingerprint).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..serialize import json_text

__all__ = ["SynthesisValue", "ss_arrays", "CASES", "SUMMARY_KEYS", "summary_keys"]

#: The three loops of the comparison, in the order of the report.
CASES = ("no_gage", "best_gage", "poor_gage")
#: Summary keys of the gage comparison (``{case}`` one of :data:`CASES`) -> meaning; in
#: ``synthesis.json`` and the study table (docs/architecture.md). Keep the names stable.
SUMMARY_KEYS = {
    "pes_3sigma_{case}_nm": "PES 3σ (RRO + stochastic), nm",
    "bandwidth_{case}_hz": "open-loop gain crossover at the VCM input, Hz",
    "gain_margin_{case}_db": "gain margin at the VCM input, dB",
    "phase_margin_{case}_deg": "phase margin at the VCM input, degrees",
    "disk_margin_{case}_db": "disk gain margin at the VCM input, dB",
    "max_sensitivity_{case}_db": "peak of the PES sensitivity |S|, dB",
}


def summary_keys() -> dict[str, str]:
    """Every summary key of the gage comparison -> meaning (``no gage: ...``)."""
    return {k.format(case=c): f"{c.replace('_', ' ')}: {v}" for c in CASES
            for k, v in SUMMARY_KEYS.items()}


def ss_arrays(prefix: str, sys) -> dict[str, np.ndarray]:
    """``{prefix}_A`` ... ``{prefix}_D``: the state-space matrices of ``sys`` as float arrays."""
    return {f"{prefix}_A": np.asarray(sys.A, float), f"{prefix}_B": np.asarray(sys.B, float),
            f"{prefix}_C": np.asarray(sys.C, float), f"{prefix}_D": np.asarray(sys.D, float)}


def _ss_from(z, prefix: str, dt: float):
    import control as ct

    return ct.ss(z[f"{prefix}_A"], z[f"{prefix}_B"], z[f"{prefix}_C"], z[f"{prefix}_D"], dt)


@dataclass
class SynthesisValue:
    """Synthesis result: controller K (y -> u), the plant block G = P22 (u -> y) and the
    closed loop CL (w -> z) as arrays, signal names, figures of merit."""

    arrays: dict[str, np.ndarray]
    info: dict
    dir: Path | None = None

    @property
    def method(self) -> str:
        return self.info["method"]

    @property
    def figures(self) -> dict:
        return self.info["figures"]

    def system(self, name: str):
        return _ss_from(self.arrays, name, self.info["dt"])

    def save(self, d: Path) -> None:
        with open(d / "synthesis.npz", "wb") as f:
            np.savez(f, **self.arrays)
        (d / "synthesis.json").write_text(json_text(self.info))

    def controller_json(self) -> dict:
        if self.info.get("periodic"):
            a = self.arrays
            return {"method": self.method, "dt": self.info["dt"], "period": int(a["K_A"].shape[0]),
                    "inputs": self.info["controller_inputs"],
                    "outputs": self.info["controller_outputs"],
                    "A": a["K_A"].tolist(), "B": a["K_B"].tolist(), "C": a["K_C"].tolist(),
                    "D": a["K_D"].tolist(),
                    "convention": "periodic: x[k+1] = A[k mod N] x[k] + B[k mod N] y[k], "
                                  "u[k] = C[k mod N] x[k] + D[k mod N] y[k]",
                    "figures": self.figures, "history": self.info.get("history", [])}
        K = self.system("K")
        return {
            "method": self.method, "dt": self.info["dt"],
            "inputs": self.info["controller_inputs"], "outputs": self.info["controller_outputs"],
            "A": np.asarray(K.A).tolist(), "B": np.asarray(K.B).tolist(),
            "C": np.asarray(K.C).tolist(), "D": np.asarray(K.D).tolist(),
            "convention": "u = K y (positive feedback, python-control/MATLAB lft convention)",
            "figures": self.figures, "plant": self.info["plant"],
        }

    def controller(self):
        """The controller: a ``control.StateSpace`` (``u = K y``) or, for the periodic
        design, a :class:`synthesis.periodic.PeriodicSS`."""
        if self.info.get("periodic"):
            a = self.arrays
            from synthesis.periodic import PeriodicSS

            return PeriodicSS(*(list(a[f"K_{k}"]) for k in "ABCD"), dt=self.info["dt"])
        return self.system("K")

    def write_results(self, rf) -> None:
        """``controller.mat`` (:func:`synthesis.export.mat_variables` layout),
        ``controller.json`` and ``synthesis.json``."""
        from synthesis.export import mat_bytes, mat_variables

        rf.write_bytes("controller.mat", mat_bytes(mat_variables(
            self.controller(), self.info["plant"]["units"],
            inputs=self.info["controller_inputs"], outputs=self.info["controller_outputs"],
            method=self.method)))
        rf.write_json("controller.json", self.controller_json())
        rf.write_json("synthesis.json", {"method": self.method, **self.figures,
                                         "plant": self.info["plant"]})
