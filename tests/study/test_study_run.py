"""Design studies end to end on the small strip design (tests/study/study_fixtures.py):
grid, Latin hypercube, Monte Carlo and optimization studies; shared stages computed once;
a failing variant in the middle; the rows against the design run and against the closed-form
scaling of plate frequencies."""

from __future__ import annotations

import json
import os
import tomllib

import numpy as np
import pytest
from study_fixtures import YOUNG, write_strip

from flexgage.cli import main
from flexgage.design import load_design
from flexgage.study import load_study, run_study
from flexgage.study.table import read_table


@pytest.fixture(scope="module")
def strip(tmp_path_factory):
    return write_strip(tmp_path_factory.mktemp("strip"))


def _study(folder, text: str):
    p = folder / f"study{abs(hash(text)) % 10**8}.toml"
    p.write_text(text)
    return p


EFFORT_GRID = """
[study]
kind = "grid"
[parameters."synthesis.effort_weight"]
values = [5e-7, 1e-6, 2e-6]
"""


def _h2_design(strip):
    """The strip design with the H2 optimum (``margin_design = "none"``), next to it."""
    from study_fixtures import STRIP_DESIGN

    h2 = strip.parent / "h2.toml"
    h2.write_text(STRIP_DESIGN + '[synthesis]\nmargin_design = "none"\n')
    return h2


@pytest.fixture(scope="module")
def effort_grid(strip):
    """The effort-weight grid, serial executor: (result, study). The H2 optimum
    (``margin_design = "none"``): its PES is monotone in the effort weight, while the default
    margin-constrained design starts its own effort-weight search there."""
    d = load_design(_h2_design(strip))
    s = load_study(_study(strip.parent, EFFORT_GRID), d)
    return run_study(d, s, strip.parent / "effort", executor="serial", quiet=True), s


def test_sweep_of_a_synthesis_key_computes_the_shared_stages_once(effort_grid, strip):
    res, _ = effort_grid
    st = res.counts["stages"]
    assert {k: (v["variants"], v["tasks"], v["computed"]) for k, v in st.items()} == {
        "mesh": (3, 1, 1), "modes": (3, 1, 1), "placement": (3, 1, 1), "synthesis": (3, 3, 3)}
    assert [r["status"] for r in res.rows] == ["ok"] * 3
    # the serial executor runs the tasks in the driver: its CPU time is all in this process
    import socket

    cpu = sum(v["cpu_seconds"] for v in st.values())
    assert res.counts["worker_cpu_seconds"] == pytest.approx({f"{socket.gethostname()}:{os.getpid()}": cpu})
    assert 0 < cpu
    # the timeline (benchmarks/sweep.py's idle accounting): every task once, in the driver,
    # one after the other, between the executor's start and the end of the tasks
    marks, tl = res.timeline["marks"], res.timeline["tasks"]
    assert list(marks) == sorted(marks) and len(tl) == res.counts["tasks"] == 6
    assert sorted(t[0] for t in tl) == sorted(["mesh", "modes", "placement"] + ["synthesis"] * 3)
    spans = sorted((t[3], t[3] + t[4]) for t in tl)
    eps = 1e-3  # s: the wall clock (time.time) against the task timer (perf_counter)
    assert len(marks) == 6 and marks[1] <= spans[0][0] + eps and spans[-1][1] <= marks[2] + eps
    assert all(a[1] <= b[0] + eps for a, b in zip(spans, spans[1:]))  # serial: no overlap
    assert all(t[2] <= t[3] for t in tl)  # submitted before started
    # the same modes and gage for all, and a costlier VCM voltage gives a larger PES
    assert len({r["f_T1_hz"] for r in res.rows}) == 1 and len({r["gage_element"] for r in res.rows}) == 1
    pes = [r["pes_sigma_nm"] for r in res.rows]
    assert pes[0] < pes[1] < pes[2]
    # the row of the default weight is the design run's summary
    from flexgage.pipeline import run_design

    run = run_design(load_design(strip.parent / "h2.toml"), strip.parent / "run", quiet=True,
                     stop_after="synthesis")
    syn = json.loads((strip.parent / "run" / "synthesis.json").read_text())
    modes = json.loads((strip.parent / "run" / "modes.json").read_text())
    assert res.rows[1]["pes_sigma_nm"] == syn["pes_sigma_nm"]
    assert [res.rows[1][f"f{k}_hz"] for k in (1, 2, 3, 4)] == modes["frequencies_hz"]
    assert res.rows[1]["gage_element"] == run.summary["best_gage"]["element"]
    # the table files
    assert read_table(res.out / "study.parquet") == [
        {c: r.get(c) for c in res.columns} for r in res.rows]
    assert (res.out / "study.csv").read_text().splitlines()[0].startswith(
        "variant,synthesis.effort_weight,status,failed_stage,reason,")


def test_failing_variant_in_the_middle_is_a_row_with_its_reason(strip, capsys):
    p = _study(strip.parent, """
[study]
kind = "grid"
through = "modes"
keep_results = true
[parameters."modes.count"]
values = [3, 400, 4]
""")
    out = strip.parent / "failing"
    code = main(["sweep", str(strip), str(p), "--out", str(out), "--executor", "process",
                 "--workers", "2"])
    assert code == 0
    rows = read_table(out / "study.parquet")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert rows[1]["failed_stage"] == "modes"
    assert "400 modes requested but the model has 300 DOFs" in rows[1]["reason"]
    assert rows[0]["f3_hz"] == pytest.approx(rows[2]["f3_hz"], rel=1e-9) and rows[1]["f1_hz"] is None
    assert "3 variants (1 failed)" in capsys.readouterr().out
    assert "400 modes requested" in (out / "study.html").read_text()
    # keep_results: the design run's folder of each successful variant
    assert sorted(p.name for p in (out / "variants").iterdir()) == ["0000", "0002"]
    modes = json.loads((out / "variants" / "0002" / "modes.json").read_text())
    assert modes["frequencies_hz"] == [rows[2][f"f{k}_hz"] for k in (1, 2, 3, 4)]
    assert (out / "variants" / "0000" / "report.html").is_file()


def test_latin_hypercube_rows_follow_the_plate_scaling_laws(strip):
    """Flat-plate bending modes: f ~ t sqrt(E / rho) (Kirchhoff plate, DKQ element: bending
    stiffness ~ E t^3, translational mass ~ rho t). The rotary inertia rho t^3 / 12 of the
    consistent mass breaks f ~ t at O((t / L)^2) = 1e-4 (measured 1e-5 for B1), so f_B1 / (t
    sqrt(E)) agrees to 1e-3 across the variants; Spearman's rho of f_B1 with t is high."""
    d = load_design(strip)
    s = load_study(_study(strip.parent, """
[study]
kind = "sample"
method = "lhs"
n = 5
seed = 3
through = "modes"
[parameters."geometry.sections.strip.thickness"]
bounds = [0.08e-3, 0.12e-3]
[parameters."materials.steel.E"]
bounds = [180e9, 200e9]
"""), d)
    res = run_study(d, s, strip.parent / "lhs", executor="process", workers=2, quiet=True)
    assert res.counts["stages"]["mesh"]["tasks"] == 1 and res.counts["stages"]["modes"]["tasks"] == 5
    # task CPU by worker process, summed per stage too: the pool's workers ran the modes
    # tasks; the driver at most the mesh, while the fork server was still importing
    by_worker = res.counts["worker_cpu_seconds"]
    here = f":{os.getpid()}"
    where = {(stage, w.endswith(here)) for stage, w, *_t in res.timeline["tasks"]}
    assert ("modes", True) not in where and ("modes", False) in where
    pool = [w for w in by_worker if not w.endswith(here)]
    assert 1 <= len(pool) <= 2 and len(by_worker) - len(pool) == (("mesh", True) in where)
    assert sum(by_worker.values()) == pytest.approx(
        sum(v["cpu_seconds"] for v in res.counts["stages"].values()))
    t = np.array([r["geometry.sections.strip.thickness"] for r in res.rows])
    e = np.array([r["materials.steel.E"] for r in res.rows])
    f = np.array([r["f_B1_hz"] for r in res.rows])
    ratio = f / (t * np.sqrt(e))
    assert np.ptp(ratio) / ratio.mean() < 1e-3, ratio
    stats = json.loads((res.out / "study.json").read_text())["analysis"]
    assert stats["rank_correlation"]["f_B1_hz"]["geometry.sections.strip.thickness"] > 0.8


def test_tolerance_monte_carlo_percentiles(strip):
    """E ~ N(193 GPa, 1 %): every frequency scales with sqrt(E) exactly (K ~ E, M fixed)."""
    d = load_design(strip)
    s = load_study(_study(strip.parent, """
[study]
kind = "montecarlo"
n = 8
seed = 11
through = "modes"
[parameters."materials.steel.E"]
tolerance = 0.03
"""), d)
    res = run_study(d, s, strip.parent / "mc", executor="serial", quiet=True)
    e = np.array([r["materials.steel.E"] for r in res.rows])
    assert e.std() / YOUNG == pytest.approx(0.01, rel=0.6)  # 8 samples of sigma = 1 %
    f = np.array([[r[f"f{k}_hz"] for k in (1, 2, 3, 4)] for r in res.rows])
    f0 = f / np.sqrt(e / YOUNG)[:, None]
    assert np.all(np.ptp(f0, axis=0) / f0.mean(axis=0) < 1e-9)
    p = {q["output"]: q for q in json.loads((res.out / "study.json").read_text())["analysis"]["percentiles"]}
    assert p["f_B1_hz"]["P50"] == pytest.approx(np.percentile(f[:, 0], 50))
    assert p["f_T1_hz"]["P99"] == pytest.approx(np.percentile(f[:, 1], 99))
    html = (res.out / "study.html").read_text()
    assert 'id="distributions"' in html and "P99" in html


OPT = """
[study]
kind = "optimize"
method = "{method}"
objective = "pes_sigma_nm"
sense = "minimize"
seed = 2
maxiter = 2
popsize = 4
max_evaluations = 8
[parameters."synthesis.effort_weight"]
bounds = [2e-7, 4e-6]
scale = "log"
{constraints}
"""


def test_differential_evolution_with_a_margin_constraint(strip):
    """A smaller VCM effort weight lowers the PES but also the phase margin: the best
    feasible design is the one that meets the 33 degree margin (the white disturbance model,
    whose loops have margins around the bound; the drive model's H2 loops stay near 16°)."""
    from study_fixtures import STRIP_DESIGN

    white = strip.parent / "white.toml"
    # the H2 optimum (margin_design = "none"): the default margin-constrained design would
    # meet its own targets whatever the effort weight
    white.write_text(STRIP_DESIGN + '[synthesis]\ndisturbance_model = "white"\n'
                     'margin_design = "none"\n')
    d = load_design(white)
    s = load_study(_study(strip.parent, OPT.format(method="differential_evolution", constraints="""
[[constraints]]
output = "phase_margin_deg"
min = 33.0
""")), d)
    res = run_study(d, s, strip.parent / "de", executor="process", workers=2, quiet=True)
    rows = res.rows
    assert len(rows) >= 5 and {r["generation"] for r in rows} >= {0, 1}
    # every evaluated design is a row; modes and placement were computed once for all
    st = res.counts["stages"]
    assert st["modes"]["tasks"] == 1 and st["synthesis"]["tasks"] == len(
        {r["synthesis.effort_weight"] for r in rows})
    feas = [r for r in rows if r["feasible"]]
    assert feas and all(r["phase_margin_deg"] >= 33.0 for r in feas)
    best = res.best
    assert best["pes_sigma_nm"] == min(r["pes_sigma_nm"] for r in feas)
    infeasible = [r for r in rows if not r["feasible"]]
    assert all(r["pes_sigma_nm"] < best["pes_sigma_nm"] for r in infeasible if r["status"] == "ok")
    # best_design.toml is a runnable design with the best value
    text = (res.out / "best_design.toml").read_text()
    assert tomllib.loads(text)["synthesis"]["effort_weight"] == best["synthesis.effort_weight"]
    assert load_design(res.out / "best_design.toml")["synthesis"]["effort_weight"] == best[
        "synthesis.effort_weight"]
    assert 'id="optimization"' in (res.out / "study.html").read_text()


def test_nelder_mead_keeps_every_evaluation(strip):
    d = load_design(_h2_design(strip))  # the H2 optimum: PES monotone in the effort weight
    s = load_study(_study(strip.parent, OPT.format(method="nelder-mead", constraints="").replace(
        "popsize = 4\n", "").replace("maxiter = 2\n", "")), d)
    res = run_study(d, s, strip.parent / "nm", executor="serial", quiet=True)
    assert 3 <= len(res.rows) <= 9  # maxfev 8 (+ the start point scipy may re-evaluate)
    pes = [r["pes_sigma_nm"] for r in res.rows]
    assert res.best["pes_sigma_nm"] == min(pes)
    # PES rises with the effort weight: the search moves down to the lower bound
    assert res.best["synthesis.effort_weight"] < 1e-6


def test_study_html_in_chromium(effort_grid, strip, tmp_path):
    """study.html of the grid in a real browser: no console errors, images decode, the
    sections of a grid study, a non-trivial screenshot; and the page of a study with a
    failed variant lists it."""
    from browser import Chrome, check_page, need_chromium

    need_chromium()
    res, _ = effort_grid
    chrome = Chrome(tmp_path / "profile")
    try:
        ids = check_page(chrome, res.out / "study.html", tmp_path / "study.png")
        assert ids == ["definition", "responses", "sensitivity", "gage", "failed", "table",
                       "provenance"]
        text = chrome.js("return document.getElementById('provenance').innerText")
        assert "synthesis\t3\t3\t3\t0\t0" in text and "modes\t3\t1\t1\t0\t0" in text
        failed = strip.parent / "failing" / "study.html"
        if failed.is_file():  # written by test_failing_variant_in_the_middle...
            chrome.get(failed.as_uri())
            rows = chrome.js("return document.querySelectorAll('#failed tr').length")
            assert rows == 2
    finally:
        chrome.close()


def test_process_pool_after_openmp_ran_in_the_driver():
    """A driver that has already computed (a design run or a serial study before the sweep,
    in a script or notebook) holds a started GNU OpenMP pool; workers *forked* from it hang
    for good in their first OpenMP region (CHOLMOD's supernodal factorization of the modes
    stage; measured: > 60 s against 6 s). The pool's workers come from a clean fork server."""
    pytest.importorskip("sksparse.cholmod")
    import subprocess
    import sys
    from pathlib import Path

    here = str(Path(__file__).parent)
    script = f"""
import sys
sys.path.insert(0, {here!r})
from study_fixtures import cholmod_laplacian
from flexgage.study.executors import make_executor
ref = cholmod_laplacian()  # starts the OpenMP pool of the driver
with make_executor("process", 2) as ex:
    futs = [ex.submit(cholmod_laplacian, key=str(i)) for i in range(2)]
    assert [ex.result(f) for f in futs] == [ref, ref]
print("ok")
"""
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=240)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]
