"""``flexgage place`` end to end on a synthetic modal.npz; placement.toml validation."""

import csv
import json

import meshio
import numpy as np
import pytest

from fem.modal_data import save_modal
from flexgage.cli import main
from placement.config import PlacementConfig, load_config, parse_config
from placement.errors import PlacementError
from placement.synthetic import synthetic_modal_data
from placement.table import read_table


@pytest.fixture(scope="module")
def modal_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("modal")
    md = synthetic_modal_data(n_modes=5, nx=20, ny=5, seed=1)
    return save_modal(md, d / "modal.npz"), md


def test_place_cli_end_to_end(modal_file, tmp_path):
    path, md = modal_file
    cfg = tmp_path / "placement.toml"
    cfg.write_text(
        '[placement]\nregions = ["hinge", "loadbeam"]\ntheta_step_deg = 10\n'
        'criteria = ["lqg_exact", "lqg_approx", "obs_min_eig", "h2"]\nn_gages = 2\nb = [1, 1, 1, 0.5, 0.1]\n'
    )
    out = tmp_path / "out"
    assert main(["place", str(path), "--config", str(cfg), "--out", str(out), "--full-csv"]) == 0
    # every candidate: the Parquet table (surface x element x angle order) and, on request, text
    tab = read_table(out / "placement.parquet")
    n_el = int(np.isin(md.element_region, ["hinge", "loadbeam"]).sum())
    assert list(tab) == ["element", "region", "surface", "theta_deg", "lqg_exact", "lqg_approx", "obs_min_eig", "h2", "validity"]
    assert tab["lqg_exact"].shape == (2 * n_el * 18,) and tab["lqg_exact"].dtype == np.float64
    assert list(tab["surface"][:: n_el * 18]) == ["top", "bottom"] and list(tab["theta_deg"][:18]) == list(range(0, 180, 10))
    full = list(csv.DictReader(open(out / "placement_full.csv")))
    assert len(full) == 2 * n_el * 18 and list(full[0]) == list(tab)
    assert [float(r["lqg_exact"]) for r in full] == tab["lqg_exact"].tolist()  # shortest round-trip text
    assert [r["region"] for r in full] == tab["region"].tolist() and [int(r["element"]) for r in full] == tab["element"].tolist()
    J = tab["lqg_exact"]
    # placement.csv: the best candidate of every element, best first, naming the full table
    lines = open(out / "placement.csv").read().splitlines()
    assert lines[0].startswith("#") and "placement.parquet" in lines[0]
    best = list(csv.DictReader(lines[1:]))
    assert len(best) == n_el and [int(r["rank"]) for r in best] == list(range(1, n_el + 1))
    Jb = np.array([float(r["lqg_exact"]) for r in best])
    assert np.all(np.diff(Jb) >= 0)
    per_element = J.reshape(2, n_el, 18).min(axis=(0, 2))
    np.testing.assert_array_equal(np.sort(per_element), Jb)
    info = json.loads((out / "placement.json").read_text())
    assert info["table"] == {"file": "placement.parquet", "rows": 2 * n_el * 18, "best_per_element": "placement.csv",
                             "columns": list(tab)}
    p = info["parameters"]
    assert (p["w"], p["v"], p["k_sense"]) == (1e-7, 1e-15, 60.0)
    assert p["b"] == [[1.0], [1.0], [1.0], [0.5], [0.1]]
    assert p["surfaces"] == ["top", "bottom"] and p["criteria"][0] == "lqg_exact"
    best = info["best"][0]
    assert best["lqg_exact"] == pytest.approx(J.min(), rel=1e-7)
    assert best["region"] == "hinge"  # the strain concentrates in the hinge
    assert len(info["greedy"]) == 2 and info["greedy"][1]["joint_cost"] < info["greedy"][0]["joint_cost"]
    assert info["exact_vs_approx"]["same_element"]
    for f in ("placement_map.png", "placement_theta.png", "sensor_requirement.png"):
        assert (out / f).stat().st_size > 10_000
    m = meshio.read(out / "placement.vtu")
    assert m.points.shape == (md.n_elements, 3)
    v = m.point_data["lqg_exact_best"]
    assert np.nanmin(v) == pytest.approx(J.min(), rel=1e-7)
    assert np.isnan(v[md.element_region == "baseplate"]).all()


def test_place_cli_defaults_and_determinism(modal_file, tmp_path):
    path, _ = modal_file
    cfg = tmp_path / "p.toml"
    cfg.write_text("theta_step_deg = 30\nfigures = false\nvtu = false\n")
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["place", str(path), "--config", str(cfg), "--out", str(a)]) == 0
    assert main(["place", str(path), "--config", str(cfg), "--out", str(b)]) == 0
    for f in ("placement.csv", "placement.parquet"):
        assert (a / f).read_bytes() == (b / f).read_bytes()
    assert not (a / "placement_full.csv").exists()
    assert (a / "placement.json").read_bytes() == (b / "placement.json").read_bytes()
    info = json.loads((a / "placement.json").read_text())
    assert info["parameters"]["b"] == [[1.0]] * 5  # Oldham default: one disturbance, b_i = 1


def test_place_figures_drawn_by_the_worker_are_the_same_files(modal_file, tmp_path, monkeypatch):
    # flexgage place draws its figures in flexgage.drawing's worker process while it writes
    # the tables: the same bytes as drawing in its own process (FLEXGAGE_DRAW_WORKER=0)
    import placement.figures
    import placement.report

    path, _ = modal_file
    cfg = tmp_path / "p.toml"
    cfg.write_text("theta_step_deg = 30\nvtu = false\n")
    here, there = tmp_path / "here", tmp_path / "worker"
    monkeypatch.setenv("FLEXGAGE_DRAW_WORKER", "0")
    assert main(["place", str(path), "--config", str(cfg), "--out", str(here)]) == 0
    monkeypatch.setenv("FLEXGAGE_DRAW_WORKER", "1")

    def not_here(*a, **k):
        raise AssertionError("drawn in the command's process, not in the worker")

    monkeypatch.setattr(placement.report, "figure_pngs", not_here)
    monkeypatch.setattr(placement.figures, "figure_pngs", not_here)  # the job's own module
    # a small map is done before the worker has begun the job, and collect() would draw it
    # here instead of waiting (Drawer.take_back): make it wait, so the worker's bytes are tested
    from flexgage.drawing import Drawer

    monkeypatch.setattr(Drawer, "take_back", lambda self, job_id: False)
    assert main(["place", str(path), "--config", str(cfg), "--out", str(there)]) == 0
    names = sorted(f.name for f in here.iterdir())
    assert names == sorted(f.name for f in there.iterdir()) and "placement_map.png" in names
    for name in names:
        if name != "manifest.json":
            assert (here / name).read_bytes() == (there / name).read_bytes(), name


def test_place_cli_errors(modal_file, tmp_path, capsys):
    path, _ = modal_file
    bad = tmp_path / "bad.toml"
    bad.write_text('regions = ["hing"]\n')
    assert main(["place", str(path), "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "region 'hing'" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
    assert main(["place", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "o")]) == 2
    assert "no such modal data file" in capsys.readouterr().err


@pytest.mark.parametrize(
    "raw, match",
    [
        ({"w": -1.0}, r"placement\.w = -1\.0: must be > 0"),
        ({"v": "big"}, r"placement\.v = \"big\": expected a finite number"),
        ({"surfaces": ["top", "side"]}, r'"side" is not allowed; allowed are "top", "bottom"'),
        ({"criteria": ["lqg"]}, r'"lqg" is not allowed'),
        ({"theta_step_deg": 100}, r"theta_step_deg = 100: must be in \(0, 90\]"),
        ({"theta_deg": [0, 10], "theta_step_deg": 5}, "exclude each other"),
        ({"b": [[1, 2], [1]]}, "same length"),
        ({"b": [1], "disturbances": ["windage"]}, "exclude each other"),
        ({"n_gages": 0}, r"n_gages = 0: must be an integer >= 1"),
        ({"n_gages": 2, "criteria": ["lqg_approx"]}, 'needs "lqg_exact"'),
        ({"modes": [0]}, "mode numbers >= 1"),
        ({"correlation_eps": 1.5}, r"correlation_eps = 1\.5: must be in \(0, 1\)"),
        ({"lqg_discrete": 1}, r"unknown key placement\.lqg_discrete"),
        ({"criteria": ["lqg_discrete"]}, r"needs the sample time placement\.dt"),
        ({"placement": {"w": 1.0}, "v": 2.0}, "outside the"),
        ({"figures": 1}, "true or false"),
    ],
)
def test_place_config_errors_name_the_key(raw, match):
    with pytest.raises(PlacementError, match=match):
        parse_config(raw)


def test_place_config_defaults_and_files(tmp_path):
    c = load_config(None)
    assert (c.w, c.v, c.k_sense, c.b) == (1e-7, 1e-15, 60.0, None)
    assert c.theta_deg == [float(t) for t in range(0, 180, 2)] and c.n_best == 10
    f = tmp_path / "x.toml"
    f.write_text("w = [")
    with pytest.raises(PlacementError, match="invalid TOML"):
        load_config(f)
    with pytest.raises(PlacementError, match="no such placement config"):
        load_config(tmp_path / "nope.toml")
    assert isinstance(parse_config({"b": [1, 0.5]}), PlacementConfig)


def test_place_run_errors(modal_file):
    from placement.run import run_placement

    _, md = modal_file
    with pytest.raises(PlacementError, match="placement.b has 2 entries for 5 modes"):
        run_placement(md, parse_config({"b": [1, 1], "theta_step_deg": 90}))
    with pytest.raises(PlacementError, match="modes \\[9\\] do not exist"):
        run_placement(md, parse_config({"modes": [1, 9]}))
    with pytest.raises(PlacementError, match="disturbance_gain"):
        run_placement(md, parse_config({"disturbances": ["windage"]}))


def test_placement_figures_log_labels_are_plain_text():
    # log axes (colorbars included) are labelled 10⁻¹⁸ / 2×10⁻¹⁸ in plain text, not mathtext
    # (pyparsing was most of the figures' drawing time); the values are matplotlib's own
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from placement.report import plain_log_label, plain_log_ticks

    assert plain_log_label(r"$\mathdefault{10^{-18}}$") == "10⁻¹⁸"
    assert plain_log_label(r"$\mathdefault{2\times10^{-18}}$") == "2×10⁻¹⁸"
    assert plain_log_label(r"$\mathdefault{0.5}$") == "0.5"
    assert plain_log_label("") == ""
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.semilogy([0, 1], [3e-19, 5e-16])
    plain_log_ticks(fig)
    fig.canvas.draw()
    labels = [t.get_text() for t in ax.yaxis.get_ticklabels() if t.get_text()]
    assert labels and not any("$" in t for t in labels)
    assert {"10⁻¹⁸", "10⁻¹⁷", "10⁻¹⁶"} <= set(labels)
