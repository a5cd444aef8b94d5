"""``flexgage synth MODAL.npz --gage ELEMENT:SURFACE:THETA ... [--method h2] --out DIR``.

A front end of the design run's synthesis stage (:func:`flexgage.stages.synthesis.synthesize`):
the options are the keys of the design file's ``[synthesis]`` table (and the gage sensitivity
and noise of ``[placement]``) with the same defaults and the same validation; the modal data
and the gages stand in for the modes and placement stages. It writes to ``--out DIR`` the
files the design run writes for its synthesis stage — ``controller.mat``
(:func:`synthesis.export.mat_variables` layout), ``controller.json``, ``synthesis.json`` —
and the figures ``bode.png``, ``sensitivity.png``, ``pes.png`` (periodic:
``periodic_cost.png``, ``periodic_history.png``), byte-identical to ``flexgage run`` on the
same modal data and gages.
"""

from __future__ import annotations

import argparse
import logging

NAME = "synth"
HELP = "synthesize a track-following controller (LQG, H2, H-infinity, periodic) from modal data and gages"

#: Design keys -> option names (the first is shown in --help). Defaults are the schema's.
OPTIONS: dict[str, tuple[str, ...]] = {
    "synthesis.method": ("--method",),
    "synthesis.sample_rate_hz": ("--rate", "--sample-rate-hz"),
    "synthesis.fast_rate_hz": ("--fast-rate-hz",),
    "synthesis.microactuator": ("--microactuator",),
    "synthesis.disturbance_model": ("--disturbance-model",),
    "synthesis.margin_design": ("--margin-design",),
    "synthesis.min_phase_margin_deg": ("--min-phase-margin",),
    "synthesis.min_gain_margin_db": ("--min-gain-margin",),
    "synthesis.max_sensitivity_db": ("--max-sensitivity",),
    "synthesis.min_disk_margin": ("--min-disk-margin",),
    "synthesis.pes_noise_nm": ("--pes-noise-nm",),
    "synthesis.windage": ("--windage",),
    "synthesis.resonance_scales": ("--resonance-scales",),
    "synthesis.vcm_disturbance": ("--vcm-disturbance",),
    "synthesis.effort_weight": ("--vcm-weight", "--effort-weight"),
    "synthesis.max_control_v": ("--max-control-v",),
    "synthesis.arm_length_m": ("--arm-length",),
    "synthesis.uncertain_modes": ("--uncertain-modes",),
    "synthesis.freq_uncertainty": ("--freq-uncertainty",),
    "synthesis.max_iterations": ("--iterations",),
    "synthesis.monte_carlo_samples": ("--samples",),
    "placement.k_sense": ("--k-sense",),
    "placement.v": ("--gage-noise",),
    "output.dpi": ("--dpi",),
}

log = logging.getLogger("flexgage.synth")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from flexgage.argtypes import integer
    from flexgage.schema import SCHEMA

    parser.add_argument("modal", help="modal data file (modal.npz with its JSON sidecar)")
    parser.add_argument("--gage", action="append", default=[], metavar="ELEMENT:SURFACE:THETA",
                        help="strain gage fed back: element id, top|bottom, angle in degrees "
                             "(repeatable; none: PES only)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output folder: new, empty or flexgage's (see --overwrite)")
    parser.add_argument("--overwrite", action="store_true",
                        help="also write into a folder flexgage did not create, or replace "
                             "edited results (files flexgage did not write are never touched)")
    parser.add_argument("--modes", type=integer(1), default=None, metavar="N",
                        help="keep the first N modes of the modal data")
    types = {"float": float, "optfloat": float, "floats": float, "int": int, "str": str}
    for dotted, flags in OPTIONS.items():
        table, key = dotted.split(".")
        k = SCHEMA[table][key]
        allowed = f"; one of {', '.join(map(str, k.choices))}" if k.choices else ""
        if k.default is None:
            default = "from the modal data"
        else:
            default = f"{k.default:g}" if isinstance(k.default, float) else str(k.default)
        text = f"{k.doc}{allowed} (default {default}; design key {dotted})"
        parser.add_argument(*flags, dest=dotted, type=types[k.kind], default=None,
                            nargs="*" if k.kind == "floats" else None,
                            metavar=k.kind.replace("opt", "").rstrip("s").upper(),
                            help=text.replace("%", "%%"))


def _design(args: argparse.Namespace, use_gages: bool):
    """The design whose [synthesis] and [placement] tables hold the options."""
    from flexgage.design import design_from_mapping
    from flexgage.errors import DesignError

    raw: dict = {"synthesis": {"use_gages": use_gages}, "placement": {"enabled": use_gages},
                 "output": {}}
    for dotted in OPTIONS:
        value = getattr(args, dotted)
        if value is not None:
            table, key = dotted.split(".")
            raw[table][key] = value
    try:
        return design_from_mapping(raw, "flexgage synth")
    except DesignError as exc:
        msg = str(exc)
        for dotted, flags in OPTIONS.items():
            msg = msg.replace(dotted, flags[0])
        raise DesignError(msg) from None


def run(args: argparse.Namespace) -> int:
    import tempfile
    from pathlib import Path

    import numpy as np

    from fem import load_modal
    from flexgage.errors import DesignError
    from flexgage.outputs import ResultsFolder, check_output_dir
    from flexgage.serialize import png_bytes
    from flexgage.progress import Progress
    from flexgage.stages.base import DesignView
    from flexgage.figures import synthesis_figures
    from flexgage.stages.synthesis import STAGE, synthesize
    from synthesis.plant import Gage

    check_output_dir(args.out, args.overwrite, "--overwrite")  # refused before any work
    inputs = [Path(args.modal), Path(args.modal).with_suffix(".json")]  # never replaced
    gages = [Gage.parse(g) for g in args.gage]
    design = _design(args, use_gages=bool(gages))
    spec = STAGE.inputs(DesignView(design, STAGE.reads, STAGE.name))
    if spec["method"] == "periodic" and len(gages) > 1:
        raise DesignError("--method periodic takes at most one --gage")
    modal = load_modal(args.modal)
    if args.modes is not None:
        modal = modal.select_modes(np.arange(min(args.modes, modal.n_modes)))
    prog = Progress("synthesis", quiet=bool(getattr(args, "quiet", False)))
    value = synthesize(spec, modal, [{"element": g.element, "surface": g.surface,
                                      "theta_deg": g.theta_deg} for g in gages], prog)
    with tempfile.TemporaryDirectory() as tmp:  # the cached form, as the design run sees it
        STAGE.save(value, Path(tmp))
        value = STAGE.load(Path(tmp))
        with ResultsFolder(args.out, force=args.overwrite, inputs=inputs,
                           option="--overwrite") as rf:
            value.write_results(rf)
            for name, fig, _ in synthesis_figures(value):
                rf.write_bytes(f"{name}.png", png_bytes(fig, dpi=design["output"]["dpi"]))
            rf.commit()
    f = value.figures
    log.info("%s: PES sigma = %.4g nm (3 sigma %.4g nm), %d controller states; written to %s",
             value.method, f["pes_sigma_nm"], f["pes_3sigma_nm"], f["controller_states"], args.out)
    return 0
