"""Several gages: greedy selection on the exact joint Riccati cost."""

import itertools

import numpy as np

from placement.greedy import greedy_select
from placement.lqg import lqg_cost_multi, riccati_reference
from placement.model import ModalPlant


def test_place_greedy_matches_brute_force_pairs_and_scipy():
    rng = np.random.default_rng(11)
    om = np.array([1.0, 2.2, 3.9])
    p = ModalPlant(om, [0.02, 0.03, 0.02], [1.0, -0.5, 0.8], om[:, None] ** 2 * [[1.0], [0.7], [1.2]], w=1.0, v=0.3)
    rows = rng.normal(size=(15, 3))
    idx, costs = greedy_select(p, rows, 3)
    assert len(set(idx)) == 3 and costs[0] > costs[1] > costs[2] > 0
    # the second pick is the best partner of the first (exhaustive over the pool)
    pairs = np.array([[rows[idx[0]], rows[k]] for k in range(15) if k != idx[0]])
    J2 = lqg_cost_multi(p, pairs).J
    # costs of one set agree to the solver's accuracy, not bit for bit: the sum over a set's
    # gages depends on their order and the batch (round-off ~1e-13 relative)
    assert np.isclose(costs[1], min(J2), rtol=1e-10, atol=0)
    # joint cost against scipy
    assert np.isclose(costs[2], riccati_reference(p, rows[idx])[0], rtol=1e-8)
    # exhaustive optimum over all 455 triples (batched): greedy is within 1.5x of it
    triples = np.array(list(itertools.combinations(range(15), 3)))
    J3 = lqg_cost_multi(p, rows[triples]).J
    k = int(np.argmin(J3))
    assert np.isclose(J3[k], riccati_reference(p, rows[triples[k]])[0], rtol=1e-8)
    assert J3[k] * (1 - 1e-10) <= costs[2] <= 1.5 * J3[k]
