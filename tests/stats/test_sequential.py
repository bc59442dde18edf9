import dataclasses
import math

import numpy as np
import pytest
from scipy.special import betaln
from scipy.stats import binom, nbinom

from stats.sequential import (
    DEFAULT_PRIOR,
    beta_binomial_cs,
    confidence_sequence,
    edges_for_precision,
    fixed_n,
    inverse_binomial,
    inverse_binomial_ci,
    naive_sequential,
)


def _bern(p):
    return lambda n, rng: rng.random(n) < p


def _log_m(p, s, t, a, b):
    return betaln(a + s, b + t - s) - betaln(a, b) - s * np.log(p) - (t - s) * np.log1p(-p)


# ---------------------------------------------------------------- beta-binomial CS

@pytest.mark.parametrize("s, t", [(0, 50), (3, 1000), (40, 200000), (25, 25), (1, 1)])
def test_beta_binomial_cs_matches_brute_force_martingale(s, t):
    a, b = DEFAULT_PRIOR
    lo, hi = beta_binomial_cs(s, t, 0.95, DEFAULT_PRIOR)
    grid = np.linspace(max(lo * 0.5, 1e-12), min(1 - 1e-12, hi + (hi - lo) + 1e-9), 20001)
    step = grid[1] - grid[0]
    inside = _log_m(grid, s, t, a, b) < math.log(20)
    assert abs(grid[inside].min() - max(lo, grid[0])) <= step
    assert abs(grid[inside].max() - hi) <= step
    # endpoints are roots of log M_t = log(1/alpha) (or the ends of [0, 1])
    for end, lim in ((lo, 0.0), (hi, 1.0)):
        if end != lim:
            assert _log_m(end, s, t, a, b) == pytest.approx(math.log(20), abs=1e-8)
    # the set is an interval: every grid point between the extremes is inside
    idx = np.flatnonzero(inside)
    assert np.all(inside[idx[0]:idx[-1] + 1])


def test_beta_binomial_cs_contains_p_hat_and_shrinks():
    widths = []
    for t in (10**4, 10**5, 10**6):
        s = t // 1000
        lo, hi = beta_binomial_cs(s, t)
        assert lo < s / t < hi
        widths.append((hi - lo) / (s / t))
    assert widths[0] > widths[1] > widths[2]


def test_beta_binomial_cs_is_wider_than_exact_interval():
    lo, hi = beta_binomial_cs(200, 10**6)
    cp_lo, cp_hi = inverse_binomial_ci(200, 10**6)
    assert lo < cp_lo and hi > cp_hi


# ---------------------------------------------------------------- inverse binomial

@pytest.mark.parametrize("p, r", [(0.05, 2), (0.2, 3), (0.01, 5), (0.3, 10)])
def test_inverse_binomial_exact_coverage_by_summing_pmf(p, r):
    # N = r + F, F ~ nbinom(r, p); coverage = sum_n P(N = n) 1{p in CI(r, n)}
    f = np.arange(0, int(nbinom.ppf(1 - 1e-12, r, p)) + 1)
    pmf = nbinom.pmf(f, r, p)
    cov = 0.0
    for fi, w in zip(f, pmf):
        lo, hi = inverse_binomial_ci(r, r + int(fi), 0.9)
        cov += w * (lo <= p <= hi)
    assert cov >= 0.9 - 1e-9


def test_inverse_binomial_ci_tail_identities():
    r, n, alpha = 7, 300, 0.05
    lo, hi = inverse_binomial_ci(r, n, 1 - alpha)
    assert binom.sf(r - 1, n, lo) == pytest.approx(alpha / 2, rel=1e-6)  # P(N <= n) at lo
    assert binom.cdf(r - 1, n - 1, hi) == pytest.approx(alpha / 2, rel=1e-6)  # P(N >= n) at hi


def test_inverse_binomial_stops_at_rth_hit_inside_batch():
    hits = np.zeros(100, bool)
    hits[[10, 30, 55]] = True
    est = inverse_binomial(lambda n, rng: hits[:n], seed=0, edges=2, batch_size=100)
    assert est.tosses == 31 and est.edges == 2 and est.stopped == "edges"
    assert est.p_edge == pytest.approx(1 / 30)


def test_inverse_binomial_truncates_at_max_tosses():
    est = inverse_binomial(_bern(1e-4), seed=1, edges=50, max_tosses=1000, batch_size=256)
    assert est.stopped == "max_tosses" and est.tosses == 1000


@pytest.mark.parametrize("c", [0.05, 0.2, 0.5])
def test_edges_for_precision_reaches_target(c):
    r = edges_for_precision(c)
    est = inverse_binomial(_bern(1e-3), seed=2, edges=r, batch_size=4096)
    assert est.rel_half_width <= c * 1.01
    assert r == 2 or inverse_binomial(_bern(1e-3), seed=2, edges=r - 1,
                                      batch_size=4096).rel_half_width > c * 0.99


# ---------------------------------------------------------------- estimators

@pytest.mark.parametrize("fn, kw", [
    (confidence_sequence, dict(rel_precision=0.3)),
    (inverse_binomial, dict(edges=30)),
    (naive_sequential, dict(rel_precision=0.3)),
    (fixed_n, dict(tosses=50000)),
])
def test_same_seed_same_estimate(fn, kw):
    a = fn(_bern(1e-3), seed=123, batch_size=4096, **kw)
    b = fn(_bern(1e-3), seed=123, batch_size=4096, **kw)
    assert dataclasses.replace(a, seconds=0.0) == dataclasses.replace(b, seconds=0.0)
    c = fn(_bern(1e-3), seed=124, batch_size=4096, **kw)
    assert c.tosses != a.tosses or c.edges != a.edges


def test_confidence_sequence_stops_on_precision():
    est = confidence_sequence(_bern(1e-3), seed=5, rel_precision=0.2, batch_size=2**14)
    assert est.stopped == "precision" and est.method == "sequential"
    assert est.rel_half_width <= 0.2
    assert est.ci[0] <= est.p_edge <= est.ci[1]


def test_progress_called_after_each_batch():
    calls = []
    est = confidence_sequence(_bern(1e-2), seed=5, rel_precision=0.3, batch_size=500,
                              progress=lambda *a: calls.append(a))
    assert len(calls) == est.batches and calls[-1][0] == est.tosses


def test_fixed_n_matches_statsmodels_wilson():
    from statsmodels.stats.proportion import proportion_confint
    est = fixed_n(_bern(0.01), seed=3, tosses=10000, method="wilson", batch_size=3000)
    lo, hi = proportion_confint(est.edges, 10000, alpha=0.05, method="wilson")
    assert est.ci == pytest.approx((lo, hi)) and est.stopped == "fixed" and est.batches == 4


@pytest.mark.parametrize("fn, kw, name", [
    (confidence_sequence, dict(rel_precision=0.0), "rel_precision"),
    (confidence_sequence, dict(rel_precision=-1.0), "rel_precision"),
    (confidence_sequence, dict(confidence=1.0), "confidence"),
    (confidence_sequence, dict(confidence=0.0), "confidence"),
    (confidence_sequence, dict(prior=(0.0, 1.0)), "prior"),
    (naive_sequential, dict(rel_precision=0.0), "rel_precision"),
    (inverse_binomial, dict(edges=1), "edges"),
    (inverse_binomial, dict(edges=5, confidence=1.5), "confidence"),
    (inverse_binomial, dict(edges=5, max_tosses=0), "max_tosses"),
    (fixed_n, dict(tosses=0), "tosses"),
    (fixed_n, dict(tosses=10, method="wald"), "method"),
])
def test_bad_input_names_parameter(fn, kw, name):
    with pytest.raises(ValueError, match=name):
        fn(_bern(0.1), seed=0, **kw)


def test_edges_for_precision_bad_input():
    with pytest.raises(ValueError, match="rel_precision"):
        edges_for_precision(0.0)
    with pytest.raises(ValueError, match="confidence"):
        edges_for_precision(0.1, confidence=1.0)
