"""The candidate map does not depend on its threads: one chunk is two tasks (the LQG
criteria, and the others with the validity), run in any order on any number of workers."""

from __future__ import annotations

import numpy as np

import placement.run as run_mod
from placement.config import parse_config
from placement.run import run_placement
from placement.synthetic import synthetic_modal_data


def test_place_map_identical_on_1_2_3_workers(monkeypatch):
    monkeypatch.setattr(run_mod, "ELEMENT_CHUNK", 7)  # many chunks of a small model
    md = synthetic_modal_data(n_modes=4, nx=10, ny=4, seed=3)
    cfg = parse_config({"criteria": ["lqg_exact", "lqg_approx", "obs_min_eig", "h2"],
                        "theta_step_deg": 15.0, "figures": False, "vtu": False}, source="test")
    results, calls = [], []
    for w in (1, 2, 3):
        seen: list[tuple[int, int]] = []
        results.append(run_placement(md, cfg, progress=lambda d, t: seen.append((d, t)), workers=w))
        calls.append(seen)
    ref = results[0]
    S, E, T = ref.candidates.shape
    assert E > 4 * 7  # several chunks per surface
    for res, seen in zip(results[1:], calls[1:]):
        for c in cfg.criteria:
            assert np.array_equal(res.maps[c], ref.maps[c]), c
        assert np.array_equal(res.validity, ref.validity)
        assert res.summary == ref.summary
    for seen in calls:
        done = [d for d, _ in seen]
        assert done == sorted(done) and seen[-1] == (S * E, S * E)


def test_ranked_is_called_with_the_figure_criteria_before_the_others(monkeypatch):
    """``run_placement(ranked=)``: the ranking and figure criteria's maps complete first (their
    tasks queued first), the callback sees exactly those maps and a ranking (figure summary)
    equal to the final one; the other criteria are not in it; same maps as without it."""
    from placement.report import figure_data, figure_summary

    monkeypatch.setattr(run_mod, "ELEMENT_CHUNK", 7)
    md = synthetic_modal_data(n_modes=4, nx=10, ny=4, seed=3)
    cfg = parse_config({"criteria": ["lqg_exact", "obs_min_eig", "lqg_approx", "h2"],
                        "theta_step_deg": 15.0, "figures": False, "vtu": False}, source="test")
    ref = run_placement(md, cfg, workers=2)
    for w in (1, 2):
        seen = []
        order: list[str] = []
        evaluate = run_mod.obs_min_eig

        def obs(*a, **k):  # records when the other criteria run
            order.append("obs")
            return evaluate(*a, **k)

        monkeypatch.setattr(run_mod, "obs_min_eig", obs)

        def ranked(r):  # what the figures are drawn from, copied at the call (the maps are live)
            order.append("ranked")
            seen.append((r, {c: m.copy() for c, m in r.maps.items()}, figure_data(r, md)))

        res = run_placement(md, cfg, workers=w, ranked=ranked)
        monkeypatch.setattr(run_mod, "obs_min_eig", evaluate)
        assert len(seen) == 1 and order.count("ranked") == 1
        part, maps_at_call, fa = seen[0]
        assert sorted(maps_at_call) == ["lqg_approx", "lqg_exact"]
        for c in maps_at_call:
            assert np.array_equal(maps_at_call[c], ref.maps[c])
        assert np.isnan(part.validity).all()
        assert figure_summary(part.summary) == figure_summary(ref.summary)
        fb = figure_data(ref, md)
        assert all(np.array_equal(fa[k], fb[k]) for k in fb)
        if w == 1:  # one thread: every LQG task before the first other one
            assert order.index("ranked") < order.index("obs")
        for c in cfg.criteria:
            assert np.array_equal(res.maps[c], ref.maps[c]), c
        assert res.summary == ref.summary


def test_ranked_by_a_gawronski_index_gets_the_full_result():
    md = synthetic_modal_data(n_modes=4, nx=10, ny=4, seed=3)
    cfg = parse_config({"criteria": ["h2", "lqg_exact"], "theta_step_deg": 30.0, "figures": False,
                        "vtu": False}, source="test")
    seen = []
    res = run_placement(md, cfg, workers=2, ranked=seen.append)
    assert seen == [res]
