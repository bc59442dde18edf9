"""Truncated tosses (no outcome within max_events) are never counted as non-edge silently.

Issue 11, defect 1: ``estimate --beta 0.23 --gamma 0.999999 --z-drop 1e4 --tosses 2000 --seed 1``
printed p_edge 0 with ci [0, 0.00184] although all 2000 tosses were truncated. The same
situation is made cheap here with a small ``max_events`` (every toss of the paper's nickel at
Z_d 1e4 needs far more than 3 events).
"""

import json

import numpy as np
import pytest

from coin_env.cli import main
from coin_env.physics import Coin, Numerics
from coin_env.sampling import estimate, paper_scene, truncation_bounds, TossCounter
from stats.result import Estimate

SCENE = paper_scene(Coin(beta=0.23, gamma=0.4, k=0.5), 1e4, Numerics(max_events=3))


@pytest.mark.parametrize("method, kw", [("plain", {"tosses": 200}),
                                        ("sequential", {"max_tosses": 400, "rel_precision": 0.3}),
                                        ("inverse", {"max_tosses": 400, "rel_precision": 0.3})])
def test_all_truncated_gives_no_pe_and_the_whole_range(method, kw):
    est, counter = estimate(SCENE, method, seed=1, batch_size=100, **kw)
    assert counter.truncated == counter.tosses > 0
    assert est.extra["mostly_truncated"] is True
    lo, hi = est.ci
    assert lo == 0.0 and hi > 0.95  # the truncated tosses counted as edges allow P_e ~ 1
    assert est.extra["ci_truncated_as_non_edge"][1] < 0.2  # what used to be printed


def test_bounds_count_truncated_tosses_both_ways():
    est = Estimate(p_edge=0.01, ci=(0.005, 0.018), confidence=0.95, tosses=1000, edges=10,
                   method="plain", seconds=0.0, batches=1, stopped="fixed")
    c = TossCounter()
    c.add(1000, 10, 20)
    got = truncation_bounds(est, c)
    assert got.ci[0] < 0.005 and got.ci[1] > 0.03  # 30 of 1000 could be edges
    # each end one-sided at alpha/2: the ends of the level-0.95 Clopper-Pearson intervals
    from statsmodels.stats.proportion import proportion_confint
    assert got.ci[0] == pytest.approx(proportion_confint(10, 1000, 0.05, "beta")[0], rel=1e-9)
    assert got.ci[1] == pytest.approx(proportion_confint(30, 1000, 0.05, "beta")[1], rel=1e-9)
    assert got.extra["mostly_truncated"] is False
    assert truncation_bounds(est, TossCounter()) is est  # nothing truncated: unchanged


def test_cli_prints_no_pe_when_most_tosses_are_truncated(capsys):
    main(["estimate", "--beta", "0.23", "--gamma", "0.4", "--z-drop", "1e4", "--max-events", "3",
          "--tosses", "300", "--seed", "1", "--json", "--quiet"])
    out = json.loads(capsys.readouterr().out)
    assert out["p_edge"] is None and out["truncated"] == 300
    assert out["ci"][1] > 0.95 and "both ways" in out["truncation"]
    main(["estimate", "--beta", "0.23", "--gamma", "0.4", "--z-drop", "1e4", "--max-events", "3",
          "--tosses", "300", "--seed", "1", "--quiet"])
    assert "most tosses truncated (300 of 300): no P_e" in capsys.readouterr().out


def _undecided_sampler(p, q):
    """Bernoulli(p) edges; a fraction q of the draws is undecided (returned as a miss, counted)."""
    count = {"u": 0}

    def sampler(n, rng):
        x = rng.uniform(size=n)
        count["u"] += int(np.count_nonzero(x >= 1.0 - q))
        return x < p
    return sampler, lambda: count["u"]


def test_sequential_stop_counts_undecided_draws_both_ways():
    # a sizeable undecided fraction (u / 2s = 0.2 > 0.1) can never be narrowed by more draws:
    # the stop says so ("undecided") instead of "precision"
    from stats.sequential import confidence_sequence
    sampler, count = _undecided_sampler(0.05, 0.02)
    plain = confidence_sequence(sampler, seed=1, rel_precision=0.1, batch_size=4096)
    assert plain.stopped == "precision"
    sampler, count = _undecided_sampler(0.05, 0.02)
    est = confidence_sequence(sampler, seed=1, rel_precision=0.1, batch_size=4096, undecided=count)
    assert est.stopped == "undecided" and est.tosses == plain.tosses


def test_sequential_stop_waits_for_the_both_ways_precision_when_it_is_reachable():
    # a small undecided fraction (u / 2s = 0.01): sampling goes on until the interval with the
    # undecided draws counted both ways has the precision, and truncation_bounds reports it
    from stats.sequential import confidence_sequence
    sampler, count = _undecided_sampler(0.05, 0.001)
    plain = confidence_sequence(sampler, seed=1, rel_precision=0.1, batch_size=4096)
    sampler, count = _undecided_sampler(0.05, 0.001)
    est = confidence_sequence(sampler, seed=1, rel_precision=0.1, batch_size=4096, undecided=count)
    assert est.stopped == "precision" and est.tosses > plain.tosses
    c = TossCounter()
    c.add(est.tosses, est.edges, count())
    lo, hi = truncation_bounds(est, c).ci
    assert (hi - lo) / (2 * est.p_edge) <= 0.1


def test_estimate_stops_undecided_on_a_scene_with_many_truncated_tosses():
    # issue 11's follow-up: this scene used to stop "precision" with the truncation-bounded
    # interval [0.0076, 0.0395] (2.9 % of its tosses truncated, P_e 0.8 %)
    from coin_env.scenes import Scene
    s = Scene.from_dict({"body": {"beta": 0.23}, "floor": {"gamma": 0.6}, "launch": {"z_drop": 6.0},
                         "rules": {"max_events": 8}})
    est, counter = estimate(s, "sequential", seed=0, rel_precision=0.1)
    assert counter.truncated > 0.02 * counter.tosses
    assert est.stopped == "undecided"
    assert est.ci[1] - est.ci[0] >= counter.truncated / counter.tosses   # bounded both ways
