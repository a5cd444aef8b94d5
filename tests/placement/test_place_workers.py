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
