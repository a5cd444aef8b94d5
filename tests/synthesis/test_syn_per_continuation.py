"""Range continuation of the guaranteed-cost synthesis (synthesis.periodic.continuation) and
per-uncertainty initial scalings, on the small uncertain multi-rate plant of
test_syn_per_robust: exact range scaling, a range the plain alternation cannot certify,
every step's guaranteed cost, independent certificates (Theorem 5 analysis, Monte Carlo),
non-strict search for the largest certified range, and the error messages."""

import numpy as np
import pytest
from test_syn_per_robust import small_plant

from synthesis.errors import SynthesisError
from synthesis.periodic import (Continuation, close_uncertain_loop, gc_analysis,
                                gcsyn_continuation, gcsyn_full, monte_carlo, periodic_gcsyn)


@pytest.mark.parametrize("kw", [{}, {"d31": 0.2, "d21": 0.3, "repeated": True}])
def test_scaled_uncertainty_is_exact(kw):
    P = small_plant(**kw)
    a = np.array([0.7, -0.4])
    for s in (0.0, 0.3, 2.5, [0.5, 2.0]):
        Ps = P.scaled_uncertainty(s)
        sa = a * np.broadcast_to(np.asarray(s, float), a.shape)
        for M, N in zip(("A", "B", "C", "D"), ("A", "B", "C", "D")):
            for x, y in zip(getattr(Ps.sample(a), M), getattr(P.sample(sa), N)):
                assert np.allclose(x, y, atol=1e-14)
    with pytest.raises(SynthesisError, match="scaled_uncertainty"):
        P.scaled_uncertainty([1.0, 2.0, 3.0])


def test_continuation_certifies_a_range_the_alternation_cannot():
    """×8 the small plant's ranges: gcsyn_full from the H2 controller has no feasible first
    step; the continuation certifies 85 % of it, and the last step's certificate is checked
    by an independent Theorem 5 analysis and 400 Monte Carlo samples."""
    Pf = small_plant().scaled_uncertainty(8.0)
    with pytest.raises(SynthesisError, match="no robustly stabilizing"):
        gcsyn_full(Pf, max_iter=1)
    res = gcsyn_continuation(Pf, Continuation(fractions=(0.4, 0.7, 0.85), max_iter=1))
    assert res.fraction == 0.85
    steps = res.continuation
    assert [s["fraction"] for s in steps] == [0.4, 0.7, 0.85] and all(s["certified"] for s in steps)
    assert steps[0]["initial"] in ("analysis", "line search")
    # every step reports its guaranteed cost; the last one is the result's
    assert np.allclose(steps[-1]["rms"], res.cost) and steps[-1]["total"] == res.total
    assert all(len(s["rms"]) == 2 and s["total"] > 0 for s in steps)
    an = gc_analysis(res.CL)
    assert an["total"] <= res.total * (1 + 1e-3)
    mc = monte_carlo(res.CL, 400, seed=3)
    assert mc["all_stable"] and np.all(res.cost >= mc["worst"] * (1 - 1e-6))
    # the closed loop refers to the range reached: its uncertainty channel is 0.85 × 8
    ref = close_uncertain_loop(small_plant().scaled_uncertainty(6.8), res.K)
    assert np.allclose(res.CL.E13[0], ref.E13[0])


def test_continuation_non_strict_returns_the_largest_certified_range():
    Pf = small_plant().scaled_uncertainty(40.0)
    c = Continuation(fractions=(0.1, 1.0), max_iter=1, max_splits=1, strict=False)
    res = gcsyn_continuation(Pf, c)
    assert res.fraction == 0.1
    assert [s["certified"] for s in res.continuation] == [True, False, False]
    assert res.continuation[2]["fraction"] == pytest.approx(0.55)
    with pytest.raises(SynthesisError, match="certified up to 0.1 "):
        gcsyn_continuation(Pf, Continuation(fractions=(0.1, 1.0), max_iter=1, max_splits=0))
    with pytest.raises(SynthesisError, match="first fraction"):
        gcsyn_continuation(Pf, Continuation(fractions=(1.0,), max_iter=1))


def test_continuation_options_and_tuple_api():
    for bad in ((0.5, 0.4), (0.0, 1.0), (0.5, 1.2), ()):
        with pytest.raises(SynthesisError, match="fractions"):
            Continuation(fractions=bad)
    with pytest.raises(SynthesisError, match="max_iter"):
        Continuation(fractions=(0.5, 1.0), max_iter=(1, 2, 3))
    P = small_plant()
    with pytest.raises(SynthesisError, match="initial_scaling"):
        gcsyn_full(P, max_iter=1, initial_analysis=False, initial_scaling=[1.0, 2.0, 3.0])
    # per-uncertainty initial scalings reach the line search (recorded in the history)
    res = gcsyn_full(P, max_iter=1, initial_analysis=False, initial_scaling=[2.0, 0.5])
    s3 = next(h for h in res.history if h["step"] == 3)
    assert s3["initial_scaling"] == pytest.approx([2.0, 0.5])
    K, CL, cost, hist = periodic_gcsyn(P, 2, 1, max_iter=1, continuation=(0.5, 1.0))
    assert cost.shape == (2,) and {h["continuation_step"] for h in hist} == {0, 1}
