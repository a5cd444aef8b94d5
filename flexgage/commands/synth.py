"""``flexgage synth MODAL.npz --gage ELEMENT:SURFACE:THETA ... --method lqg|h2|hinf|periodic``.

Builds the generalized servo plant from the modal data and the gages
(:func:`synthesis.plant.hdd_plant`; Chen (6.4) VCM, optional microactuator), synthesizes a
controller, and writes to ``--out DIR``:

- ``controller.mat`` (A, B, C, D, Ts, signal names; ``ss(A,B,C,D,Ts)`` in MATLAB) and
  ``controller.json``;
- ``synthesis.json``: PES sigma and 3 sigma, control RMS, closed-loop H2 and H-infinity
  norms (gamma), margins per loop, step response figures;
- ``bode.png``, ``sensitivity.png``, ``step.png``.

Methods are looked up in :data:`METHODS` (name -> function(P, info, args) -> (K, CL,
gamma)); a new method is one entry.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from fem.files import atomic_write_text

NAME = "synth"
HELP = "synthesize a track-following controller (LQG, H2, H-infinity) from modal data and gages"


def _lqg(P, info, args):
    """LQG on the generalized plant: weights from z, intensities from w (unit-intensity
    inputs), i.e. Q = C1'C1, R = D12'D12, QN = I, RN = D21 D21', G = B1 (disturbance part)."""
    import control as ct
    import numpy as np

    from synthesis._lti import closed_loop, partition, scale_plant
    from synthesis.lqg import lqg

    part = partition(P, info.nmeas, info.ncon)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    # signal/state scaling for conditioning (the LQG controller is invariant to it)
    A, B, C, D, sc = scale_plant(A, B, C, D, part)
    B1, B2, C1, C2, D11, D12, D21, D22 = part.split(B, C, D)
    sys = ct.ss(A, B2, C2, D22, P.dt)
    Ks, _ = lqg(sys, C1.T @ C1, D12.T @ D12, np.eye(part.nw), D21 @ D21.T, G=B1, N=C1.T @ D12)
    Ak, Bk, Ck, Dk = sc.controller(*(np.asarray(M, dtype=float) for M in (Ks.A, Ks.B, Ks.C, Ks.D)))
    K = ct.ss(Ak, Bk, Ck, Dk, P.dt, inputs=info.outputs["measurement"], outputs=info.inputs["control"], name="K_lqg")
    CL = closed_loop(P, K, info.nmeas, info.ncon)
    from synthesis import h2norm

    return K, CL, h2norm(CL)


def _h2(P, info, args):
    from synthesis import h2syn

    return h2syn(P, info.nmeas, info.ncon)


def _hinf(P, info, args):
    from synthesis import hinfsyn

    return hinfsyn(P, info.nmeas, info.ncon, tol=args.tol)


#: Default VCM effort weight of the LTI methods, m/V (see ``--vcm-weight``).
LTI_VCM_WEIGHT = 1e-6

#: synthesis methods: name -> function(P, info, args) -> (K, CL, gamma)
METHODS = {
    "lqg": _lqg,
    "h2": _h2,
    "hinf": _hinf,
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("modal", help="modal data file (modal.npz with its JSON sidecar)")
    parser.add_argument("--gage", action="append", default=[], metavar="ELEMENT:SURFACE:THETA",
                        help="strain gage: element id, top|bottom, angle in degrees (repeatable)")
    parser.add_argument("--method", default="h2",
                        help=f"synthesis method: {', '.join(METHODS)}, periodic (default h2)")
    parser.add_argument("--rate", type=float, default=None, metavar="HZ",
                        help="sample rate for a discrete (ZOH) design; continuous if omitted")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--microactuator", choices=["none", "chen", "second_order"], default="none",
                        help="second actuator with RPES output (Chen (9.2) or second order)")
    parser.add_argument("--modes", type=int, default=None, metavar="N", help="keep the first N modes")
    parser.add_argument("--arm-length", type=float, default=None, metavar="M",
                        help="pivot-to-head distance in m (default: from the modal data sidecar)")
    parser.add_argument("--vcm-weight", type=float, default=None, metavar="M_PER_V",
                        help="VCM control-effort weight in z, m/V (default 1e-6 for lqg/h2/hinf: "
                             "~1.2 kHz crossover with 5 dB / 35 deg margins on the bundled "
                             "suspension; periodic: the library's 1e-8, the range it was "
                             "verified on)")
    parser.add_argument("--pes-noise", type=float, default=(1e-9) ** 2 / 5e4, metavar="M2S",
                        help="PES noise intensity, m^2 s (default: 1 nm RMS at 50 kHz)")
    parser.add_argument("--k-sense", type=float, default=60.0, help="gage sensitivity, V/strain (default 60)")
    parser.add_argument("--gage-noise", type=float, default=1e-15 / 5e4, help="gage noise intensity, V^2 s")
    parser.add_argument("--step", type=float, default=50e-9, metavar="M", help="track step for the step test, m")
    parser.add_argument("--tol", type=float, default=1e-4, help="relative gamma tolerance (hinf)")
    per = parser.add_argument_group("periodic (multi-rate guaranteed-cost, Conway & Horowitz)")
    per.add_argument("--pes-divisor", type=int, default=2, metavar="N",
                     help="PES sampled every N fast samples (--rate, default 50 kHz), default 2")
    per.add_argument("--uncertain-modes", type=int, default=2, metavar="N",
                     help="suspension modes with uncertain frequency (largest off-track response)")
    per.add_argument("--freq-uncertainty", type=float, default=0.02, metavar="EPS",
                     help="relative natural-frequency uncertainty of those modes (default 0.02)")
    per.add_argument("--iterations", type=int, default=1, help="alternation cycles (default 1)")
    per.add_argument("--samples", type=int, default=400, help="Monte Carlo samples (default 400)")


def _finite(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    return x


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        try:
            obj = obj.item()
        except (ValueError, AttributeError):
            pass
    return _finite(obj) if isinstance(obj, float) else obj


def run(args: argparse.Namespace) -> int:
    import dataclasses
    import logging

    import numpy as np

    from fem import load_modal
    from flexgage.errors import DesignError
    from synthesis import analysis, export, plant

    log = logging.getLogger("flexgage.synth")
    if args.method == "periodic":
        return _run_periodic(args)
    if args.method not in METHODS:
        raise DesignError(f"--method {args.method!r} is not one of {sorted([*METHODS, 'periodic'])}")
    if args.rate is not None and not (args.rate > 0):
        raise DesignError(f"--rate must be > 0 Hz, got {args.rate}")
    modal = load_modal(args.modal)
    gages = [plant.Gage.parse(g, k_sense=args.k_sense, noise=args.gage_noise) for g in args.gage]
    ma = None if args.microactuator == "none" else plant.Microactuator(model=args.microactuator)
    vcm = plant.VCM(arm_length=args.arm_length,
                    weight=LTI_VCM_WEIGHT if args.vcm_weight is None else args.vcm_weight)
    modes = None if args.modes is None else slice(0, args.modes)
    Pfull, info = plant.hdd_plant(modal, gages, vcm, ma, pes_noise=args.pes_noise, modes=modes, runout=True)
    if args.rate:
        Pfull, info = plant.discretize(Pfull, info, args.rate)
    P = info.synthesis_plant(Pfull)
    log.info("plant: %d states, %d measurements (%s), %d controls", P.nstates, info.nmeas,
             ", ".join(info.outputs["measurement"]), info.ncon)
    K, CL, gamma = METHODS[args.method](P, info, args)[:3]

    # ---- closed-loop figures ----------------------------------------------------------
    sig, sig3 = analysis.pes_sigma(CL, "pes")
    rms = analysis.output_rms(CL)
    u_rms = {}
    for u, z in (("u_vcm", "zu_vcm"), ("u_ma", "zu_ma")):
        if z in rms:
            w = vcm.weight if u == "u_vcm" else ma.weight
            u_rms[u] = rms[z] / w
    h2 = analysis.h2norm(CL)
    hinf, wpk = analysis.hinfnorm(CL)
    G = info.loop_plant(Pfull)
    margins = analysis.loop_margins(G, K)
    stable = bool(np.isfinite(h2) or np.isfinite(hinf))
    # step (track step through the runout input), with saturation
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ir = list(Pfull.input_labels).index("runout")
    ii = [ir] + info.index(Pfull, info.inputs["control"])
    io = [list(Pfull.output_labels).index(n) for n in ["pes"] + info.outputs["measurement"]]
    import control as ct

    Gs = ct.ss(Pfull.A, Pfull.B[:, ii], Pfull.C[io], Pfull.D[np.ix_(io, ii)], Pfull.dt)
    dt_sim = Pfull.dt if Pfull.dt else 1e-5
    t_end = 0.005
    lim = [info.u_max[u] for u in info.inputs["control"]]
    step_res = {}
    try:
        t, Y, U = analysis.simulate(Gs, K, t_end, dt_sim, r=lambda _t: [args.step], u_limit=lim)
        head = Y[:, 0] + args.step  # pes = head - runout  ->  head position
        met = analysis.step_metrics(t, head, args.step, band=0.05, u=U, u_names=info.inputs["control"])
        step_res = dataclasses.asdict(met)
        _plot_step(out / "step.png", t, head, U, args.step, info.inputs["control"])
    except Exception as exc:  # a simulation failure must not hide the synthesis result
        log.warning("step simulation failed: %s", exc)
        step_res = {"error": str(exc)}
    # nominal vs perturbed resonances (Chen Fig. 6.4: 75 % and 150 % of nominal)
    perturbed = {}
    for beta in (0.75, 1.5):
        try:
            md2 = dataclasses.replace(modal, omega=modal.omega * beta) if modal is not None else None
            v2 = dataclasses.replace(vcm, resonance_wn2=None if vcm.resonance_wn2 is None else vcm.resonance_wn2 * beta**2,
                                     resonance_2zw=vcm.resonance_2zw * beta)
            P2, info2 = plant.hdd_plant(md2, gages, v2, ma, pes_noise=args.pes_noise, modes=modes)
            if args.rate:
                P2, info2 = plant.discretize(P2, info2, args.rate)
            from synthesis._lti import closed_loop

            CL2 = closed_loop(P2, K, info2.nmeas, info2.ncon)
            s2, s23 = analysis.pes_sigma(CL2, "pes")
            perturbed[f"{beta:g}"] = {"stable": bool(math.isfinite(s2)), "pes_3sigma_nm": s23 * 1e9}
        except Exception as exc:  # report item only
            perturbed[f"{beta:g}"] = {"error": str(exc).splitlines()[0]}
    # plots: plant u_vcm -> pes_meas, controller pes_meas -> u_vcm, loop broken at u_vcm
    # (other loops closed), and the PES sensitivity (output disturbance at pes_meas -> PES)
    from synthesis.analysis import _loop_at_input

    Gpes = G[[0], [0]]
    Kpes = K[[0], [0]]
    L = _loop_at_input(G, K, 0)
    analysis.plot_bode({"plant u_vcm->pes_meas [m/V]": Gpes, "controller pes_meas->u_vcm [V/m]": Kpes,
                        "loop at u_vcm (others closed)": L}, out / "bode.png", title=f"{args.method} design")
    S, T = analysis.sensitivity(G, K)
    S0, T0 = S[[0], [0]], T[[0], [0]]
    analysis.plot_sensitivity(S0, T0, out / "sensitivity.png",
                              title=f"{args.method}: PES sensitivity (runout -> PES) and T")
    S = S0
    # repeatable runout at the spindle harmonics (Chen sec. 6.4.2: ~55 Hz) seen in the PES
    harm = [55.0, 110.0, 165.0, 550.0]
    rej = analysis.runout_rejection(S, harm)
    runout_db = {f"{f:g}": float(20 * np.log10(max(r, 1e-300))) for f, r in zip(harm, rej)}
    # files
    export.save_mat(out / "controller.mat", K, units=info.units)
    export.save_json(out / "controller.json", K, units=info.units, method=args.method)
    report = {
        "method": args.method,
        "modal_file": str(args.modal),
        "sample_rate_hz": args.rate,
        "plant": {
            "states": P.nstates,
            "inputs": {n: info.units.get(n, "") for n in P.input_labels},
            "outputs": {n: info.units.get(n, "") for n in P.output_labels},
            "nmeas": info.nmeas,
            "ncon": info.ncon,
            "gages": [g.label for g in gages],
            "modes": 0 if modal is None else (modal.n_modes if modes is None else min(args.modes, modal.n_modes)),
        },
        "controller": {"states": K.nstates, "inputs": list(K.input_labels), "outputs": list(K.output_labels)},
        "closed_loop_stable": stable,
        "gamma": gamma,
        "h2_norm": h2,
        "hinf_norm": hinf,
        "hinf_peak_hz": wpk / (2 * math.pi) if math.isfinite(wpk) else None,
        "pes_sigma_m": sig,
        "pes_3sigma_m": sig3,
        "pes_sigma_nm": sig * 1e9,
        "pes_3sigma_nm": sig3 * 1e9,
        "control_rms_v": u_rms,
        "margins": [dataclasses.asdict(m) for m in margins],
        "step": step_res,
        "runout_rejection_db": runout_db,
        "perturbed_resonances": perturbed,
        "files": ["controller.mat", "controller.json", "bode.png", "sensitivity.png", "step.png"],
    }
    atomic_write_text(out / "synthesis.json", json.dumps(_clean(report), indent=2, sort_keys=True) + "\n")
    log.info("%s: PES 3 sigma = %.3f nm, gamma = %.4g, written to %s", args.method, sig3 * 1e9, gamma, out)
    return 0


def _run_periodic(args: argparse.Namespace) -> int:
    """Multi-rate periodic guaranteed-cost design (Conway & Horowitz; PES at ``rate /
    pes_divisor``, gage/RPES/actuation at ``rate``) with uncertain modal frequencies:
    writes ``controller.mat`` (A(:,:,k) for k = 1..N), ``controller.json`` and
    ``synthesis.json`` (guaranteed, nominal and Monte Carlo worst-case RMS per output)."""
    import logging

    import numpy as np
    from scipy.io import savemat

    from fem import load_modal
    from fem.files import atomic_write
    from flexgage.errors import DesignError
    from synthesis import plant
    from synthesis.periodic import track_following_from_modal

    rate = 50e3 if args.rate is None else args.rate
    if not rate > 0:
        raise DesignError(f"--rate must be > 0 Hz, got {args.rate}")
    if args.pes_divisor < 1:
        raise DesignError(f"--pes-divisor must be >= 1, got {args.pes_divisor}")
    if not 0 <= args.freq_uncertainty < 0.5:
        raise DesignError(f"--freq-uncertainty must be in [0, 0.5), got {args.freq_uncertainty}")
    if len(args.gage) > 1:
        raise DesignError("--method periodic takes at most one --gage")
    modal = load_modal(args.modal)
    gage = None
    if args.gage:
        g = plant.Gage.parse(args.gage[0], k_sense=args.k_sense, noise=args.gage_noise)
        gage = (g.element, g.surface, g.theta_deg)
    d = track_following_from_modal(
        modal, gage, rate_hz=rate, pes_divisor=args.pes_divisor, n_modes=args.uncertain_modes,
        freq_uncertainty=args.freq_uncertainty, microactuator=args.microactuator != "none",
        max_iter=args.iterations, n_samples=args.samples,
        vcm=plant.VCM(arm_length=args.arm_length,
                      **({} if args.vcm_weight is None else {"weight": args.vcm_weight})))
    K = d.K
    out = Path(args.out)
    mats = {k: np.moveaxis(np.stack(getattr(K, k)), 0, -1) for k in "ABCD"}
    mat = {**mats, "Ts": 1.0 / rate, "N": K.N, "method": "periodic",
           "InputName": np.array(d.measurement_names, dtype=object),
           "OutputName": np.array(d.control_names, dtype=object)}
    atomic_write(out / "controller.mat", lambda tmp: savemat(tmp, mat, do_compression=False, oned_as="column"))
    summary = d.to_dict()
    controller = {"method": "periodic", "dt": 1.0 / rate, "period": K.N,
                  "inputs": d.measurement_names, "outputs": d.control_names,
                  **{k: np.stack(getattr(K, k)).tolist() for k in "ABCD"},
                  "convention": "x[k+1] = A[k mod N] x[k] + B[k mod N] y[k], "
                                "u[k] = C[k mod N] x[k] + D[k mod N] y[k]"}
    atomic_write_text(out / "controller.json", json.dumps(_clean(controller), indent=1) + "\n")
    pes = summary["nominal"].get("pes")
    report = {"method": "periodic", "modal_file": str(args.modal), "fast_rate_hz": rate,
              "pes_rate_hz": rate / args.pes_divisor, "period": K.N,
              "gage": list(gage) if gage else None, "controller_states": K.nstates,
              "pes_sigma_nm": pes, "pes_3sigma_nm": None if pes is None else 3 * pes,
              **summary, "files": ["controller.mat", "controller.json"]}
    report.pop("time_s", None)
    atomic_write_text(out / "synthesis.json", json.dumps(_clean(report), indent=2, sort_keys=True) + "\n")
    logging.getLogger("flexgage.synth").info(
        "periodic: PES sigma nominal %.3f nm, Monte Carlo worst %.3f nm, guaranteed %.3f nm; "
        "written to %s", pes, summary["worst_case"]["pes"], summary["guaranteed"]["pes"], out)
    return 0


def _plot_step(path, t, head, U, step, names):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    a1.plot(t * 1e3, head * 1e9, label="head position")
    a1.axhline(step * 1e9, color="k", lw=0.6)
    for b in (0.95, 1.05):
        a1.axhline(b * step * 1e9, color="gray", lw=0.6, ls="--")
    a1.set_ylabel("position [nm]")
    a1.legend(fontsize=8)
    for j, n in enumerate(names):
        a2.plot(t * 1e3, U[:, j], label=n)
    a2.set_ylabel("control [V]")
    a2.set_xlabel("time [ms]")
    a2.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
