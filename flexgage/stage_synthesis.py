"""The synthesis stage, wired to :mod:`synthesis`.

Plant: :func:`synthesis.plant.hdd_plant` from the modal data, the chosen gage(s) of the
placement stage (``synthesis.use_gages``), the VCM of Chen et al. (6.4) and optionally the
microactuator (9.2); ZOH-discretized at ``synthesis.sample_rate_hz`` by
:func:`synthesis.plant.discretize` (0: continuous-time design).

Controllers: ``h2`` (:func:`synthesis.h2syn`), ``hinf`` (:func:`synthesis.hinfsyn`, γ
iteration), ``lqg`` (:func:`synthesis.lqg.lqg` with the weights and noise intensities of the
generalized plant: Q = C1ᵀC1, R = D12ᵀD12, N = C1ᵀD12, QN = B1B1ᵀ, RN = D21D21ᵀ,
NN = B1D21ᵀ — the LQG reading of the same H2 problem, solved independently) and
``periodic`` (the multi-rate design of the synthesis library, when it provides one).

Analysis: PES σ and 3σ (:func:`synthesis.pes_sigma`), RMS control effort, loop margins
(:func:`synthesis.loop_margins`), output sensitivity (:func:`synthesis.sensitivity`);
frequency responses for the Bode, sensitivity and PES-spectrum figures.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .outputs import json_text
from .stages import StageUnavailable, _lib

__all__ = ["SynthesisValue", "compute_synthesis", "load_entry", "synthesis_figures", "mat_bytes"]

_MAT_HEADER = b"MATLAB 5.0 MAT-file, written by flexgage (deterministic header)"


def mat_bytes(variables: dict[str, Any]) -> bytes:
    """A MATLAB v5 ``.mat`` file whose header text carries no creation date (so reruns are
    byte-identical); ``scipy.io.loadmat`` and MATLAB read it as usual.

    >>> import scipy.io
    >>> b = mat_bytes({"A": np.eye(2)})
    >>> b[:20], scipy.io.loadmat(io.BytesIO(b))["A"].tolist()
    (b'MATLAB 5.0 MAT-file,', [[1.0, 0.0], [0.0, 1.0]])
    """
    import scipy.io

    buf = io.BytesIO()
    scipy.io.savemat(buf, variables, do_compression=False, oned_as="column")
    data = bytearray(buf.getvalue())
    data[:116] = _MAT_HEADER.ljust(116, b" ")
    return bytes(data)


def _ss_arrays(prefix: str, sys) -> dict[str, np.ndarray]:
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
    available: bool = True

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

    def write_results(self, rf, design) -> None:
        if self.info.get("periodic"):  # MATLAB: A(:, :, k) for k = 1..N
            a = self.arrays
            mats = {k: np.moveaxis(a[f"K_{k}"], 0, -1) for k in "ABCD"}
        else:
            K = self.system("K")
            mats = {"A": np.asarray(K.A), "B": np.asarray(K.B), "C": np.asarray(K.C),
                    "D": np.asarray(K.D)}
        rf.write_bytes("controller.mat", mat_bytes({
            **mats, "Ts": float(self.info["dt"]),
            "InputName": np.array(self.info["controller_inputs"], dtype=object),
            "OutputName": np.array(self.info["controller_outputs"], dtype=object),
            "method": self.method,
        }))
        rf.write_json("controller.json", self.controller_json())
        rf.write_json("synthesis.json", {"method": self.method, **self.figures,
                                         "plant": self.info["plant"]})

    # -- report --------------------------------------------------------------------------
    def report_html(self, design, figs, img, table) -> str:
        if self.info.get("periodic"):
            return self._periodic_html(design, figs, img, table)
        f, p = self.figures, self.info["plant"]
        sy = design["synthesis"]
        rate = (f"discrete time, PES sampled at {sy['sample_rate_hz'] / 1e3:g} kHz (ZOH)"
                if self.info["dt"] else "continuous time")
        gages = ", ".join(p["gages"]) or "none (PES only)"
        out = [f"<p>{self.method.upper()} controller, {rate}. Plant: VCM of Chen et al. (6.4) "
               f"(|u| ≤ {sy['max_control_v']:g} V), {p['n_modes']} suspension modes, "
               f"microactuator: {sy['microactuator']}; measurements {', '.join(p['measurements'])}; "
               f"gages fed back: {gages}. Noise: PES {sy['pes_noise_nm']:g} nm RMS, gage noise "
               f"intensity {p['gage_noise']:g} V² s, windage intensity {sy['windage']:g} N² s, "
               f"VCM input disturbance {p['vcm_disturbance']:g} V² s.</p>"]
        rows = [
            ["PES σ (nm)", f["pes_sigma_nm"]],
            ["PES 3σ (nm)", f["pes_3sigma_nm"]],
            ["PES σ from the integrated spectrum (nm)", f.get("pes_sigma_psd_nm")],
            ["VCM control effort σ (V)", f.get("u_vcm_sigma_v")],
            ["γ (closed-loop norm of the method)", f["gamma"]],
            ["controller states", f["controller_states"]],
            ["plant states", f["plant_states"]],
            ["closed loop stable", f["closed_loop_stable"]],
            ["max |S| (dB)", f.get("max_sensitivity_db")],
        ]
        for m in f.get("margins", []):
            rows.append([f"loop {m['loop']}: gain / phase margin",
                         f"{_num(m['gain_margin_db'])} dB / {_num(m['phase_margin_deg'])}°"])
            rows.append([f"loop {m['loop']}: disk margin", f"{_num(m['disk_gain_margin_db'])} dB / "
                                                           f"{_num(m['disk_phase_margin_deg'])}°"])
            rows.append([f"loop {m['loop']}: gain crossover (Hz)", m["gain_crossover_hz"]])
        if f.get("pes_sigma_without_gages_nm") is not None:
            rows.append(["PES σ with the same method but no gage feedback (nm)",
                         f["pes_sigma_without_gages_nm"]])
        out.append(table(["quantity", "value"], rows, left=1, cls="kv"))
        out.append(img(figs, "bode"))
        out.append(img(figs, "sensitivity"))
        out.append(img(figs, "pes"))
        return "\n".join(out)


    def _periodic_html(self, design, figs, img, table) -> str:
        f, sy = self.figures, design["synthesis"]
        N = f["period"]
        out = [f"<p>Multi-rate robust track-following controller (Conway &amp; Horowitz): "
               f"periodic guaranteed-cost design, period N = {N} — PES sampled at "
               f"{sy['sample_rate_hz'] / 1e3:g} kHz, gage/RPES and actuation at "
               f"{sy['fast_rate_hz'] / 1e3:g} kHz; modes {', '.join(str(m) for m in f['uncertain_modes'])} "
               f"with ±{100 * sy['freq_uncertainty']:g} % frequency uncertainty; Monte Carlo over "
               f"{f['monte_carlo_samples']} samples. An LPTV loop has no single Bode plot: the "
               "figures are the guaranteed, nominal and worst-case RMS of every performance "
               "output and the guaranteed cost per iteration.</p>"]
        rows = [[k, f["units"].get(k, ""), f["guaranteed"][k], f["nominal"].get(k),
                 f["worst_case"].get(k)] for k in f["guaranteed"]]
        out.append(table(["output", "unit", "guaranteed bound", "nominal", "sampled worst case"],
                         rows, left=2))
        out.append(table(["quantity", "value"], [
            ["controller states", f["controller_states"]], ["period N", N],
            ["every sampled plant stable", f["closed_loop_stable"]]], left=1, cls="kv"))
        out.append(img(figs, "periodic_cost"))
        out.append(img(figs, "periodic_history"))
        return "\n".join(out)


def _num(x) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "∞"
    return f"{x:.3g}"


def _plant(design, modal, gages):
    from synthesis.plant import VCM, Gage, Microactuator, discretize, hdd_plant

    sy, pl = design["synthesis"], design["placement"]
    rate = sy["sample_rate_hz"]
    g_objs = [Gage(int(g["element"]), g["surface"], float(g["theta_deg"]), k_sense=pl["k_sense"],
                   noise=pl["v"]) for g in gages]
    vcm = VCM(u_max=sy["max_control_v"], weight=sy["effort_weight"],
              disturbance=sy["vcm_disturbance"])
    ma = Microactuator(model="chen") if sy["microactuator"] == "chen9.2" else None
    pes_rate = rate if rate > 0 else 5e4
    P, info = hdd_plant(modal, g_objs, vcm, ma, pes_noise=(sy["pes_noise_nm"] * 1e-9) ** 2 / pes_rate,
                        windage=sy["windage"])
    if rate > 0 and sy["method"] != "periodic":
        P, info = discretize(P, info, rate)
    return P, info, g_objs


def _lqg(P, info):
    """LQG of the generalized plant (weights and noise from its C1, D12, B1, D21)."""
    import control as ct

    lqg = _lib("synthesis.lqg", "lqg")
    nw = P.ninputs - info.ncon
    nz = P.noutputs - info.nmeas
    A, B, C, D = (np.asarray(x, float) for x in (P.A, P.B, P.C, P.D))
    B1, B2 = B[:, :nw], B[:, nw:]
    C1, C2 = C[:nz], C[nz:]
    D12, D21, D22 = D[:nz, nw:], D[nz:, :nw], D[nz:, nw:]
    sysu = ct.ss(A, B2, C2, D22, P.dt, inputs=list(P.input_labels[nw:]),
                 outputs=list(P.output_labels[nz:]))
    # process noise B1 w, measurement noise D21 w (w white, unit intensity/variance):
    # QN = I, RN = D21 D21', cross term E[w (D21 w)'] = D21'
    cross = B1 @ D21.T  # correlation of process and measurement noise
    K, _ = lqg(sysu, C1.T @ C1, D12.T @ D12, np.eye(nw), D21 @ D21.T, G=B1,
               N=C1.T @ D12, NN=D21.T if np.any(cross) else None)
    return K


def compute_synthesis(design, modes, placement, prog) -> "SynthesisValue":
    import control as ct

    sy = design["synthesis"]
    method = sy["method"]
    gages = list(placement.chosen) if (placement is not None and sy["use_gages"]
                                       and getattr(placement, "available", True)) else []
    if method == "periodic":
        return _compute_periodic(design, modes, gages, prog)
    with prog.ticker("building the generalized plant"):
        P, info, g_objs = _plant(design, modes.modal, gages)
    nmeas, ncon = info.nmeas, info.ncon
    with prog.ticker(f"{method} synthesis ({P.nstates} plant states)"):
        if method == "h2":
            K, CL, gamma, _ = _lib("synthesis", "h2syn")(P, nmeas, ncon)
        elif method == "hinf":
            K, CL, gamma, _ = _lib("synthesis", "hinfsyn")(P, nmeas, ncon)
        elif method == "lqg":
            K = _lqg(P, info)
            from synthesis.h2 import closed_loop

            CL = closed_loop(P, K, nmeas, ncon)
            gamma = _lib("synthesis", "h2norm")(CL)
        else:  # pragma: no cover - routed above
            raise StageUnavailable(method)
    pes_sigma = _lib("synthesis", "pes_sigma")
    output_rms = _lib("synthesis", "output_rms")
    s1, s3 = pes_sigma(CL, "pes")
    nw = P.ninputs - ncon
    nz = P.noutputs - nmeas
    G = P[list(range(nz, P.noutputs)), list(range(nw, P.ninputs))]  # P22: u -> y
    Tw = CL  # w -> z
    rms = output_rms(CL)
    dt = float(P.dt or 0.0)
    eig = np.linalg.eigvals(np.asarray(CL.A)) if CL.nstates else np.zeros(0)
    stable = bool(np.all(np.abs(eig) < 1) if dt else np.all(eig.real < 0))
    if not stable or not math.isfinite(s1):
        from synthesis.errors import SynthesisError

        rho = float(np.max(np.abs(eig))) if dt else float(np.max(eig.real))
        raise SynthesisError(
            f"synthesis.method = {method!r}: the controller does not stabilize the plant "
            f"(closed-loop {'spectral radius' if dt else 'largest real part of the poles'} "
            f"{rho:.6g}); try another method or sample rate")
    figures: dict[str, Any] = {
        "pes_sigma_nm": s1 * 1e9, "pes_3sigma_nm": s3 * 1e9, "gamma": float(gamma),
        "controller_states": int(K.nstates), "plant_states": int(P.nstates),
        "closed_loop_stable": stable,
    }
    if "zu_vcm" in rms:
        figures["u_vcm_sigma_v"] = rms["zu_vcm"] / sy["effort_weight"]
    with prog.ticker("loop margins"):
        try:
            margins = _lib("synthesis", "loop_margins")(G, K)
            figures["margins"] = [{k: getattr(m, k) for k in (
                "loop", "gain_margin_db", "phase_margin_deg", "gain_crossover_hz",
                "phase_crossover_hz", "disk_alpha", "disk_gain_margin_db", "disk_phase_margin_deg")}
                for m in margins]
        except Exception as exc:  # noqa: BLE001 - margins are a report item, not the result
            figures["margins_error"] = str(exc).splitlines()[0]
    if gages and method in ("h2", "hinf", "lqg"):
        with prog.ticker("reference design without gage feedback"):
            P0, info0, _ = _plant(design, modes.modal, [])
            if method == "hinf":
                _, CL0, _, _ = _lib("synthesis", "hinfsyn")(P0, info0.nmeas, info0.ncon)
            else:
                _, CL0, _, _ = _lib("synthesis", "h2syn")(P0, info0.nmeas, info0.ncon)
            figures["pes_sigma_without_gages_nm"] = pes_sigma(CL0, "pes")[0] * 1e9
    # frequency data for the figures (computed here so the figure stage needs no control)
    f_max = 0.5 / dt if dt else 1e5
    f_hz = np.logspace(1, np.log10(f_max * 0.999), 600)
    from .figures import freq_response

    w = 2 * np.pi * f_hz
    Gf = freq_response(G.A, G.B, G.C, G.D, w, dt or None)  # (F, ny, nu)
    Kf = freq_response(K.A, K.B, K.C, K.D, w, dt or None)  # (F, nu, ny)
    ny = Gf.shape[1]
    I = np.eye(ny)[None]
    So = np.linalg.inv(I - Gf @ Kf)  # output sensitivity of u = K y
    iy = info.outputs["measurement"].index("pes_meas") if "pes_meas" in info.outputs["measurement"] else 0
    iu = 0  # u_vcm
    S_pes = So[:, iy, iy]
    L_in = -(Kf @ Gf)  # loop at the plant input (negative-feedback form)
    Tf = freq_response(Tw.A, Tw.B, Tw.C, Tw.D, w, dt or None)
    ipes = list(CL.output_labels).index("pes")
    scale = 2 * dt if dt else 2.0  # one-sided PSD of unit-intensity / unit-variance inputs
    psd = scale * np.sum(np.abs(Tf[:, ipes, :]) ** 2, axis=1)  # m^2/Hz
    figures["max_sensitivity_db"] = float(20 * np.log10(np.max(np.abs(S_pes))))
    figures["pes_sigma_psd_nm"] = float(np.sqrt(np.trapezoid(psd, f_hz)) * 1e9)
    arrays = {**_ss_arrays("K", K), **_ss_arrays("G", G), **_ss_arrays("CL", CL),
              "f_hz": f_hz, "G_pes": Gf[:, iy, iu], "K_pes": Kf[:, iu, iy],
              "L_in": L_in[:, iu, iu], "S_pes": S_pes, "T_pes": 1.0 - S_pes, "pes_psd": psd}
    plant_info = {
        "inputs": list(P.input_labels), "outputs": list(P.output_labels),
        "measurements": list(info.outputs["measurement"]), "controls": list(info.inputs["control"]),
        "gages": [g.label for g in g_objs], "n_modes": int(modes.modal.n_modes),
        "gage_noise": design["placement"]["v"], "vcm_disturbance": design["synthesis"]["vcm_disturbance"],
        "units": dict(info.units),
    }
    info_out = {"method": method, "dt": dt, "figures": figures, "plant": plant_info,
                "controller_inputs": list(K.input_labels), "controller_outputs": list(K.output_labels)}
    _ = ct  # python-control objects are only built here
    return SynthesisValue(arrays, json.loads(json_text(info_out)))


def _compute_periodic(design, modes, gages, prog) -> "SynthesisValue":
    """Conway & Horowitz multi-rate guaranteed-cost design of the suspension
    (:func:`synthesis.periodic.track_following.track_following_from_modal`)."""
    fn = _lib("synthesis.periodic.track_following", "track_following_from_modal")
    sy, pl = design["synthesis"], design["placement"]
    N = int(round(sy["fast_rate_hz"] / sy["sample_rate_hz"]))
    gage = (int(gages[0]["element"]), gages[0]["surface"], float(gages[0]["theta_deg"])) \
        if gages else None
    from synthesis.plant import VCM

    with prog.ticker(f"periodic guaranteed-cost synthesis (N = {N}, up to "
                     f"{sy['max_iterations']} iterations)"):
        d = fn(modes.modal, gage, rate_hz=sy["fast_rate_hz"], pes_divisor=N,
               n_modes=sy["uncertain_modes"], freq_uncertainty=sy["freq_uncertainty"],
               microactuator=sy["microactuator"] != "none", max_iter=sy["max_iterations"],
               n_samples=sy["monte_carlo_samples"],
               vcm=VCM(u_max=sy["max_control_v"], weight=sy["effort_weight"],
                       disturbance=sy["vcm_disturbance"]))
    K = d.K
    arrays = {"K_A": np.stack(K.A), "K_B": np.stack(K.B), "K_C": np.stack(K.C),
              "K_D": np.stack(K.D)}
    pes = next((k for k in d.guaranteed if k.startswith("pes")), None)
    unit = d.units.get(pes, "nm") if pes else "nm"
    to_nm = {"nm": 1.0, "m": 1e9}.get(unit, 1.0)
    figures = {
        "pes_sigma_nm": d.nominal[pes] * to_nm if pes else None,
        "pes_3sigma_nm": 3 * d.nominal[pes] * to_nm if pes else None,
        "pes_guaranteed_nm": d.guaranteed[pes] * to_nm if pes else None,
        "pes_worst_case_nm": d.worst_case[pes] * to_nm if pes else None,
        "gamma": float(d.guaranteed[pes]) if pes else None,
        "controller_states": int(K.nstates), "period": int(K.N),
        "closed_loop_stable": bool(d.all_stable),
        "guaranteed": d.guaranteed, "nominal": d.nominal, "worst_case": d.worst_case,
        "units": d.units, "uncertain_modes": d.uncertain_modes,
        "monte_carlo_samples": sy["monte_carlo_samples"],
    }
    info_out = {"method": "periodic", "dt": float(K.dt) if K.dt is not True else 1.0 / sy["fast_rate_hz"],
                "periodic": True, "figures": figures,
                # wall-clock times are dropped: the results must be identical across reruns
                "history": [{k: v for k, v in h.items() if k != "time_s"} for h in d.history],
                "plant": {"inputs": [], "outputs": [], "measurements": list(d.measurement_names),
                          "controls": list(d.control_names),
                          "gages": [f"gage_{g[0]}_{g[1]}_{g[2]:g}" for g in [gage] if g],
                          "n_modes": int(modes.modal.n_modes), "gage_noise": pl["v"],
                          "vcm_disturbance": sy["vcm_disturbance"], "units": d.units},
                "controller_inputs": list(d.measurement_names),
                "controller_outputs": list(d.control_names)}
    return SynthesisValue(arrays, json.loads(json_text(info_out)))


def load_entry(d: Path) -> SynthesisValue:
    with np.load(d / "synthesis.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return SynthesisValue(arrays, json.loads((d / "synthesis.json").read_text()), d)


def synthesis_figures(design, modes, sv: SynthesisValue):
    from . import figures as F

    if sv.info.get("periodic"):
        yield from _periodic_figures(sv)
        return
    a = sv.arrays
    f = a["f_hz"]
    yield ("bode",
           F.bode_figure(f, {"plant u_vcm → PES (m/V)": a["G_pes"],
                             "controller PES → u_vcm (V/m)": a["K_pes"],
                             "loop at the VCM input": a["L_in"]},
                         f"Bode: plant, {sv.method.upper()} controller and loop"),
           "Bode magnitude and phase of the plant (VCM voltage to PES, with the suspension "
           "modes), the controller's PES channel and the loop transfer broken at the VCM input.")
    yield ("sensitivity",
           F.sensitivity_figure(f, a["S_pes"], a["T_pes"], "Sensitivity at the PES measurement"),
           "Output sensitivity S and complementary sensitivity T = 1 − S at the PES "
           "measurement (all loops closed).")
    s = sv.figures["pes_sigma_nm"]
    yield ("pes",
           F.pes_figure(f, None, a["pes_psd"] * 1e18, s,
                        f"Closed-loop PES: σ = {s:.3g} nm, 3σ = {3 * s:.3g} nm"),
           "One-sided power spectral density of the closed-loop PES from every noise and "
           "disturbance input, and its cumulative σ (the H2 value is the dashed line).")


def _periodic_figures(sv: SynthesisValue):
    from .outputs import figure

    f = sv.figures
    names = list(f["guaranteed"])
    fig = figure(6.4, 3.2)
    ax = fig.add_subplot()
    x = np.arange(len(names))
    for k, (key, lab) in enumerate((("guaranteed", "guaranteed bound"), ("worst_case", "sampled worst case"),
                                    ("nominal", "nominal"))):
        ax.bar(x + (k - 1) * 0.27, [f[key].get(n, np.nan) for n in names], 0.27, label=lab)
    ax.set_xticks(x, [f"{n} ({f['units'].get(n, '')})" for n in names])
    ax.set_ylabel("RMS")
    ax.set_title("Periodic design: guaranteed ≥ worst case ≥ nominal")
    ax.legend(fontsize=8)
    yield ("periodic_cost", fig, "Guaranteed bound, Monte Carlo worst case and nominal RMS of "
                                 "every performance output of the periodic design.")
    hist = sv.info.get("history") or []
    vals = [h.get("rms") for h in hist if isinstance(h, dict)]
    rows = [v for v in vals if v is not None]
    if rows:
        fig = figure(6.4, 3.0)
        ax = fig.add_subplot()
        arr = np.atleast_2d(np.asarray([np.ravel(r) for r in rows], float))
        for j in range(arr.shape[1]):
            ax.semilogy(np.arange(1, arr.shape[0] + 1), arr[:, j], "o-",
                        label=names[j] if j < len(names) else f"output {j + 1}")
        ax.set_xlabel("step of the alternation")
        ax.set_ylabel("guaranteed RMS")
        ax.set_title("Guaranteed cost per step")
        ax.legend(fontsize=8)
        yield ("periodic_history", fig, "Guaranteed cost of every performance output after each "
                                        "convex step of the D-K-like alternation.")
