"""``flexgage modes FILE [--units mm] [--n N] [--f-max HZ] [--json OUT] [--modal OUT.npz]``.

Solves the natural modes of a deck (Abaqus/CalculiX ``.inp``, Nastran ``.bdf/.dat/.nas/.blk``:
its sections, supports and mode request) or of a mesh (``.msh``, ``.vtu``, ``.stl``, ...) with
``--thickness``, ``--material`` (preset or ``E,nu,rho``) and ``--clamp NODESET``
(:func:`fem.file_model.model_from_file`), and prints the reader's notes and a frequency table
in the layout of CalculiX's ``.dat``. ``--json`` writes ``{"frequencies_hz": [...], "n_rigid", "n_dof",
"timings_s", "sturm_check", ...}``; ``--modal`` writes the :class:`fem.ModalData` (flexible
modes, surface strains) as ``.npz`` + ``.json`` sidecar.

With a design file (``.toml``) or no argument it runs the design pipeline up to the modes
stage instead (like ``flexgage run --stage modes``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

NAME = "modes"
HELP = "natural modes of a deck or mesh file (or of a design, up to the modes stage)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from flexgage.argtypes import integer, real

    parser.add_argument("input", nargs="?", default=None,
                        help="deck (.inp, .bdf, .dat, .nas, .blk) or mesh to solve, or a design file "
                             "(TOML); default: the bundled design")
    parser.add_argument("--units", default="m",
                        help="length unit of the file (decks: their consistent system, e.g. mm-tonne-s-MPa)")
    parser.add_argument("--thickness", type=real(0, open_low=True), default=None, help="shell thickness of a mesh, m")
    parser.add_argument("--material", default=None,
                        help="material of a mesh: stainless, steel, aluminium, titanium, copper, polyimide "
                             "or E,nu,rho (SI)")
    parser.add_argument("--clamp", action="append", default=None, metavar="NODESET",
                        help="fix the six DOFs of a node set (repeatable)")
    parser.add_argument("--mass", choices=("consistent", "lumped"), default=None,
                        help="element mass (default: the deck's - Nastran lumped unless PARAM,COUPMASS - "
                             "else consistent)")
    parser.add_argument("--n", type=integer(1), default=None,
                        help="number of modes (default: the count of *FREQUENCY)")
    parser.add_argument("--f-max", type=real(0, open_low=True), default=None, dest="f_max",
                        help="all modes below this frequency, Hz (default: the deck's upper band limit)")
    parser.add_argument("--zeta", type=real(0, 1, open_high=True), default=0.0, help="constant modal damping ratio for --modal")
    parser.add_argument("--json", default=None, help="write frequencies and run data to this JSON file")
    parser.add_argument("--modal", default=None, help="write ModalData (.npz + .json sidecar)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace --json/--modal files that flexgage did not write")
    parser.add_argument("--no-sturm", action="store_true", help="skip the Sturm-sequence check")
    parser.add_argument("--out", default=None, help="results folder (design mode only)")
    parser.add_argument("--force", action="store_true", help="ignore the stage cache (design mode only)")
    parser.add_argument("--cache", default=None, metavar="DIR",
                        help="stage cache root (design mode only; default: $FLEXGAGE_CACHE, "
                             "else OUT/.flexgage-cache)")


#: Options of the deck mode with their defaults, and those of the design mode.
_DECK_ONLY = {"units": "m", "thickness": None, "material": None, "clamp": None, "mass": None,
              "n": None, "f_max": None, "zeta": 0.0, "json": None, "modal": None,
              "overwrite": False, "no_sturm": False}
_DESIGN_ONLY = {"out": None, "force": False, "cache": None}


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def run(args: argparse.Namespace) -> int:
    from flexgage.errors import DesignError

    design_mode = args.input is None or str(args.input).lower().endswith(".toml")
    unused = _DECK_ONLY if design_mode else _DESIGN_ONLY
    given = [_flag(k) for k, default in unused.items() if getattr(args, k) != default]
    if given:  # an option the chosen mode does not read is an error, not silence
        what = "a design file (.toml)" if design_mode else f"a deck or mesh ({args.input})"
        raise DesignError(f"flexgage modes on {what} does not use {', '.join(given)} "
                          f"(options of the {'deck' if design_mode else 'design'} mode)")
    if design_mode:
        from .run import execute

        args.design = args.input
        return execute(args, stop_after="modes")
    return solve_deck(args)


def solve_deck(args: argparse.Namespace) -> int:
    import numpy as np

    from fem.damping import modal_damping
    from fem.files import atomic_write_text
    from fem.file_model import frequency_table, model_from_file
    from fem.modal_analysis import modal_analysis
    from fem.modal_data import file_sha256, save_modal
    from flexgage.errors import DesignError
    from flexgage.stages.modes import modal_data

    path = Path(args.input)
    modal_out = json_out = None
    if args.modal or args.json:  # refused before any work, not after the solve
        from flexgage.outputs import check_output_file

        inputs = [path]
        if args.modal:
            npz = Path(args.modal) if Path(args.modal).suffix == ".npz" else Path(args.modal).with_suffix(".npz")
            modal_out = check_output_file(npz, args.overwrite, "--modal", inputs)
            check_output_file(npz.with_suffix(".json"), args.overwrite, "--modal", inputs)
        if args.json:
            json_out = check_output_file(args.json, args.overwrite, "--json", inputs)
    from flexgage.progress import Progress

    # a long read or solve is not a silent hang: elapsed time on a terminal (as git, only
    # there: piped stderr keeps one line per error)
    prog = Progress("modes", quiet=bool(getattr(args, "quiet", False)) or not sys.stderr.isatty())
    t0 = time.perf_counter()
    with prog.ticker(f"reading {path.name}"):
        model, n_deck, band, notes = model_from_file(path, args.units, thickness=args.thickness,
                                                     material=args.material, clamp=args.clamp,
                                                     mass=args.mass)
    t_read = time.perf_counter() - t0
    from fem.conditioning import material_problem

    unlike_si = material_problem(model, si=True)
    if unlike_si is not None and modal_out is not None:  # modal data is SI: strains, centroids
        raise DesignError(f"{unlike_si}; --modal data is in SI units")
    if unlike_si is not None:  # frequencies do not depend on a consistent unit system
        notes.append(f"{unlike_si} (the frequencies hold in any consistent unit system)")
    n = args.n if args.n is not None else n_deck
    f_max = args.f_max if args.f_max is not None else (band[1] if band else None)
    f_min = band[0] if band and band[0] is not None and args.f_max is None else None
    if n is None and f_max is None:
        raise DesignError(f"{path}: the file has no mode request (*FREQUENCY, EIGRL); give --n or --f-max")
    if args.zeta < 0:
        raise DesignError(f"--zeta must be >= 0, got {args.zeta}")
    modal_damping([1.0], args.zeta)
    asked = f"{n} modes" if n is not None else f"the modes below {f_max:g} Hz"
    with prog.ticker(f"solving for {asked} ({model.mesh.n_nodes:,} nodes)"):
        ma = modal_analysis(model, n=n, f_max=f_max, damping=args.zeta, check=not args.no_sturm)
    f = ma.frequencies_hz
    shown = np.arange(f.size) if f_min is None else np.flatnonzero(f >= f_min)
    quiet = bool(getattr(args, "quiet", False))
    if not quiet:
        mesh = model.mesh
        print(f"{path.name}: {mesh.n_nodes} nodes, {len(mesh.shell_cells()[0])} shells, "
              f"{len(mesh.cells.get('line2', ()))} beams, {ma.system.n_free} DOFs, {model.mass} mass; "
              f"{ma.n_rigid} rigid-body mode(s)")
        for note in notes:
            print(f"note: {note}")
        print(frequency_table(f[shown], first_mode=int(shown[0]) + 1 if shown.size else 1))
    timings = {"read": t_read, **{k: float(v) for k, v in ma.timings.items()}}
    if args.modal:
        t = time.perf_counter()
        data = modal_data(ma, source=str(path.absolute()), units=args.units)  # as the design run's modes stage
        data.meta["written_by"] = "flexgage"  # flexgage.outputs.WRITTEN_BY: reruns may replace it
        save_modal(data, modal_out)
        timings["modal_data"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    if args.json:
        out = {
            "written_by": "flexgage",  # flexgage.outputs.WRITTEN_BY
            "deck": str(path),
            "deck_sha256": file_sha256(path),
            "units": args.units,
            "frequencies_hz": [float(f[i]) for i in shown],
            "n_modes": int(len(shown)),
            "n_rigid": int(ma.n_rigid),
            "n_dof": int(ma.system.n_free),
            "n_nodes": int(model.mesh.n_nodes),
            "n_elements": int(len(model.mesh.shell_cells()[0])),
            "n_beams": int(len(model.mesh.cells.get("line2", ()))),
            "mass": model.mass,
            "notes": notes,
            "request": {"n": n, "f_max": f_max, "f_min": f_min},
            "solver": ma.modes.method,
            "sparse_backend": ma.modes.backend,
            "residual": float(ma.modes.residual),
            "sturm_check": ma.modes.sturm.as_dict() if ma.modes.sturm else None,
            "timings_s": {k: round(v, 6) for k, v in timings.items()},
        }
        atomic_write_text(json_out, json.dumps(out, indent=2, sort_keys=True) + "\n")
    sys.stdout.flush()
    return 0

