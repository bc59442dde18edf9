"""Sequential and fixed-n estimators of a rare Bernoulli probability.

Every estimator is a :class:`stats.driver.Rule` run by :func:`stats.driver.run`
(draws through :func:`stats.batches.iter_batches`), so a run is a function of
``(seed, parameters)`` only. Valid designs:

- :func:`confidence_sequence`: an anytime-valid confidence sequence of
  :mod:`stats.cs` (default ``"linear"``, tuned to ``rel_precision``); any
  data-dependent stopping rule keeps its coverage.
- :func:`inverse_binomial`: stop at the r-th hit, exact negative-binomial
  interval.
- :func:`fixed_n`: plain Monte Carlo with a fixed number of draws.

:func:`naive_sequential` is the invalid design (optional stopping with a
fixed-n interval), kept only for the coverage study.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.special import betaincinv, gammaincinv
from statsmodels.stats.proportion import proportion_confint

from stats._checks import as_hits, check_int, check_open_unit, check_positive
from stats.cs import DEFAULT_CS, DEFAULT_PRIOR, beta_binomial_cs, make_cs
from stats.driver import CountRule, PrecisionRule, Progress, check_common, run, seed_extra, shared_doc
from stats.result import Estimate

__all__ = ["DEFAULT_PRIOR", "beta_binomial_cs", "confidence_sequence", "edges_for_precision",
           "fixed_n", "inverse_binomial", "inverse_binomial_ci", "naive_sequential"]

Sampler = Callable[[int, np.random.Generator], np.ndarray]


# --------------------------------------------------------------------------
# Intervals (pure functions of counts)
# --------------------------------------------------------------------------


def _clopper_pearson(edges: int, tosses: int, alpha: float) -> tuple[float, float]:
    lo = 0.0 if edges == 0 else float(betaincinv(edges, tosses - edges + 1, alpha / 2))
    hi = 1.0 if edges == tosses else float(betaincinv(edges + 1, tosses - edges, 1 - alpha / 2))
    return lo, hi


def inverse_binomial_ci(edges: int, tosses: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact interval for inverse binomial sampling (the N-th draw is the r-th hit).

    Ordering outcomes by N (small N means large p) and using
    ``P_p(N <= n) = P(Binomial(n, p) >= r) = I_p(r, n - r + 1)`` and
    ``P_p(N >= n) = P(Binomial(n - 1, p) <= r - 1) = 1 - I_p(r, n - r)``
    gives the equal-tailed limits

    ``lo = BetaInv(alpha/2; r, n - r + 1)``, ``hi = BetaInv(1 - alpha/2; r, n - r)``

    (``hi = 1`` when n = r). The lower limit is Clopper-Pearson's; the upper
    one is Clopper-Pearson's for r - 1 hits in n - 1 draws, so the interval
    is shorter than the fixed-n one for the same counts.

    Parameters
    ----------
    edges : int
        r, the number of hits sampling stopped at, >= 1.
    tosses : int
        n, the index of the r-th hit, >= r.
    confidence : float
        1 - alpha, in (0, 1).

    Returns
    -------
    (lo, hi) : tuple of float

    Raises
    ------
    ValueError
        On counts out of range or ``confidence`` outside (0, 1).
    """
    confidence = check_open_unit("confidence", confidence)
    r = check_int("edges", edges, 1)
    n = check_int("tosses", tosses, r)
    alpha = 1.0 - confidence
    lo = float(betaincinv(r, n - r + 1, alpha / 2))
    hi = 1.0 if n == r else float(betaincinv(r, n - r, 1 - alpha / 2))
    return lo, hi


def _inverse_rel_half_width(r: int, alpha: float) -> float:
    # p -> 0 limit: N p ~ Gamma(r), both limits and (r-1)/(N-1) scale as 1/N
    lo = gammaincinv(r, alpha / 2)
    hi = gammaincinv(r, 1 - alpha / 2)
    return float((hi - lo) / (2 * (r - 1)))


def edges_for_precision(rel_precision: float, confidence: float = 0.95) -> int:
    """Smallest r whose inverse-binomial interval has relative half-width <= rel_precision.

    In the rare-event limit p -> 0, N p ~ Gamma(r, 1) and both interval
    limits and the estimate (r - 1)/(N - 1) scale as 1/N, so the relative
    half-width ``(G^-1(1 - alpha/2; r) - G^-1(alpha/2; r)) / (2 (r - 1))``
    does not depend on N: the precision is known before sampling. For
    larger p the interval is narrower (by about sqrt(1 - p)), so r is
    conservative. Roughly r ~ (z / rel_precision)**2.

    Parameters
    ----------
    rel_precision : float
        Target relative half-width, > 0.
    confidence : float
        1 - alpha, in (0, 1).

    Returns
    -------
    int
        r >= 2.

    Raises
    ------
    ValueError
        If ``rel_precision`` <= 0 or ``confidence`` is outside (0, 1).
    """
    c = check_positive("rel_precision", rel_precision)
    alpha = 1.0 - check_open_unit("confidence", confidence)
    if _inverse_rel_half_width(2, alpha) <= c:
        return 2
    lo, hi = 2, 4
    while _inverse_rel_half_width(hi, alpha) > c:
        lo, hi = hi, hi * 2
    while hi - lo > 1:  # invariant: h(lo) > c >= h(hi)
        mid = (lo + hi) // 2
        if _inverse_rel_half_width(mid, alpha) > c:
            lo = mid
        else:
            hi = mid
    return hi


# --------------------------------------------------------------------------
# Estimators: rules for stats.driver.run
# --------------------------------------------------------------------------


class _Inverse(CountRule):
    """Stop at the r-th hit, counting its position inside its batch."""

    method = "inverse"

    def __init__(self, r: int, confidence: float):
        super().__init__()
        self.r, self.confidence = r, confidence

    def look(self, out: np.ndarray) -> str | None:
        hits = as_hits(out)
        k = int(np.count_nonzero(hits))
        r, s = self.r, self.edges
        if s + k >= r:
            self.tosses += int(np.flatnonzero(hits)[r - s - 1]) + 1
            self.edges = r
            self.p_hat = (r - 1) / (self.tosses - 1)
            self.ci = inverse_binomial_ci(r, self.tosses, self.confidence)
            return "edges"
        self.edges += k
        self.tosses += hits.size
        self.p_hat = self.edges / self.tosses
        self.ci = _clopper_pearson(self.edges, self.tosses, 1.0 - self.confidence)
        return None


class _Fixed(CountRule):
    """Never stop early; Clopper-Pearson for progress, ``proportion_confint`` at the end."""

    method = "plain"
    exhausted = "fixed"

    def __init__(self, confidence: float, interval: str):
        super().__init__()
        self.alpha, self.interval = 1.0 - confidence, interval

    def step(self, s: int, t: int) -> None:
        self.p_hat = s / t
        self.ci = _clopper_pearson(s, t, self.alpha)

    def result(self) -> dict:
        lo, hi = proportion_confint(self.edges, self.tosses, alpha=self.alpha, method=self.interval)
        return dict(super().result(), ci=(float(max(lo, 0.0)), float(min(hi, 1.0))))


@shared_doc
def confidence_sequence(
    sampler: Sampler,
    *,
    seed: Any,
    rel_precision: float = 0.05,
    confidence: float = 0.95,
    max_tosses: int = 10**9,
    batch_size: int = 2**16,
    cs: str = DEFAULT_CS,
    prior: tuple[float, float] = DEFAULT_PRIOR,
    progress: Progress | None = None,
    executor: Any = None,
    checkpoint: Any = None,
    undecided: Callable[[], int] | None = None,
) -> Estimate:
    """Sample until an anytime-valid confidence sequence is relatively narrow.

    After each batch the CS ``cs`` of :mod:`stats.cs` is evaluated; sampling
    stops when ``(hi - lo) / (2 p_hat) <= rel_precision`` with at least one
    hit, or at ``max_tosses``. Because the CS holds uniformly over time with
    probability >= confidence, the reported interval keeps its coverage under
    this (or any other) data-dependent stopping rule.

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> bool array (n,)``.
    rel_precision : float
        Target relative half-width, > 0 (the ``"linear"`` and ``"gamma"`` CSs
        are tuned to it before sampling).
    max_tosses : int
        Budget of draws.
    cs : str
        One of :data:`stats.cs.CS_NAMES`; default ``"linear"``.
    undecided : callable, optional
        ``undecided()``: how many draws so far have no outcome (the sampler returned them
        as misses). While there are some, the stop needs the interval that counts them
        both ways — [lower end as misses, upper end as hits] of the CS at level
        1 - alpha/2 — to reach the precision, or stops ``"undecided"`` when the undecided
        fraction alone exceeds it (``driver.PrecisionRule``).
    prior : (float, float)
        Beta prior (a, b) of the ``"beta"`` mixture (and of ``"linear"``'s
        broad part); default :data:`DEFAULT_PRIOR` = (0.1, 1).
    {common}

    Returns
    -------
    Estimate
        method ``"sequential"``, p_edge = S/t, ci = the CS at the stop,
        stopped ``"precision"``, ``"undecided"`` or ``"max_tosses"``; ``extra["cs"]`` names it.

    Raises
    ------
    ValueError
        On invalid parameters.
    """
    rel_precision = check_positive("rel_precision", rel_precision)
    confidence, max_tosses, batch_size = check_common(seed, confidence, max_tosses, batch_size)
    seq = make_cs(cs, confidence, rel_precision, prior)
    extra = {"cs": seq.name, **seq.params, "rel_precision": rel_precision, "batch_size": batch_size,
             **seed_extra(seed)}
    both = None
    if undecided is not None:
        half = make_cs(cs, 1 - (1 - confidence) / 2, rel_precision, prior)

        def bounds(s, u, t):
            return half.interval(s, t)[0], half.interval(min(s + u, t), t)[1]
        both = (undecided, bounds)
    return run(sampler, PrecisionRule(seq.interval, rel_precision, "sequential", both), seed=seed,
               confidence=confidence, max_tosses=max_tosses, batch_size=batch_size, progress=progress,
               executor=executor, checkpoint=checkpoint, extra=extra)


@shared_doc
def inverse_binomial(
    sampler: Sampler,
    *,
    seed: Any,
    edges: int,
    confidence: float = 0.95,
    max_tosses: int = 10**9,
    batch_size: int = 2**16,
    progress: Progress | None = None,
    executor: Any = None,
    checkpoint: Any = None,
) -> Estimate:
    """Inverse binomial sampling: stop at exactly the r-th hit.

    The draw index N of the r-th hit counts its position inside its batch;
    draws after it in that batch are discarded. The estimate is the unbiased
    ``(r - 1)/(N - 1)`` with the exact interval of
    :func:`inverse_binomial_ci`. If ``max_tosses`` is reached first, the
    result is S/T with the Clopper-Pearson interval at T, which is exact for
    the truncated design (ordering truncated outcomes below all stopped ones
    gives tail probabilities ``P(Binomial(T, p) >= S)`` and ``<= S``).
    Progress reports the Clopper-Pearson interval so far.

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> bool array (n,)``.
    edges : int
        r, hits to wait for, >= 2 (see :func:`edges_for_precision`).
    max_tosses : int
        Budget of draws.
    {common}

    Returns
    -------
    Estimate
        method ``"inverse"``, stopped ``"edges"`` or ``"max_tosses"``.

    Raises
    ------
    ValueError
        On invalid parameters.
    """
    r = check_int("edges", edges, 2)
    confidence, max_tosses, batch_size = check_common(seed, confidence, max_tosses, batch_size)
    return run(sampler, _Inverse(r, confidence), seed=seed, confidence=confidence,
               max_tosses=max_tosses, batch_size=batch_size, progress=progress, executor=executor,
               checkpoint=checkpoint,
               extra={"target_edges": r, "batch_size": batch_size, **seed_extra(seed)})


@shared_doc
def fixed_n(
    sampler: Sampler,
    *,
    seed: Any,
    tosses: int,
    confidence: float = 0.95,
    method: str = "beta",
    batch_size: int = 2**16,
    progress: Progress | None = None,
    executor: Any = None,
    checkpoint: Any = None,
) -> Estimate:
    """Plain Monte Carlo with a fixed number of draws.

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> bool array (n,)``.
    tosses : int
        Number of draws, fixed in advance.
    method : {"beta", "wilson"}
        Interval of ``statsmodels.stats.proportion.proportion_confint``:
        Clopper-Pearson (``"beta"``) or Wilson score.
    {common}

    Returns
    -------
    Estimate
        method ``"plain"``, stopped ``"fixed"``, ``extra["interval"]``.

    Raises
    ------
    ValueError
        On invalid parameters.
    """
    if method not in ("beta", "wilson"):
        raise ValueError(f"method must be 'beta' or 'wilson', got {method!r}")
    tosses = check_int("tosses", tosses, 1)
    confidence, tosses, batch_size = check_common(seed, confidence, tosses, batch_size)
    return run(sampler, _Fixed(confidence, method), seed=seed, confidence=confidence,
               max_tosses=tosses, batch_size=batch_size, progress=progress, executor=executor,
               checkpoint=checkpoint,
               extra={"interval": method, "batch_size": batch_size, **seed_extra(seed)})


@shared_doc
def naive_sequential(
    sampler: Sampler,
    *,
    seed: Any,
    rel_precision: float = 0.05,
    confidence: float = 0.95,
    max_tosses: int = 10**9,
    batch_size: int = 2**16,
    progress: Progress | None = None,
    executor: Any = None,
    checkpoint: Any = None,
) -> Estimate:
    """INVALID design, for the coverage study only: optional stopping with a fixed-n interval.

    After each batch the fixed-n Clopper-Pearson interval is recomputed and
    sampling stops when its relative half-width is <= rel_precision. The
    interval ignores the data-dependent stopping, so its coverage is not
    guaranteed. (For rare p the relative width depends almost only on the
    hit count, the rule is close to inverse sampling and the shortfall is
    small; it is large for moderate p, where stopping favours high p_hat,
    e.g. p = 0.6, rel_precision = 0.2, batch_size = 1 covers ~0.93 at 95%.)

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> bool array (n,)``.
    rel_precision : float
        Target relative half-width, > 0.
    max_tosses : int
        Budget of draws.
    {common}

    Returns
    -------
    Estimate
        method ``"naive"``, stopped ``"precision"`` or ``"max_tosses"``.

    Raises
    ------
    ValueError
        On invalid parameters.
    """
    rel_precision = check_positive("rel_precision", rel_precision)
    confidence, max_tosses, batch_size = check_common(seed, confidence, max_tosses, batch_size)
    alpha = 1.0 - confidence
    rule = PrecisionRule(lambda s, t: _clopper_pearson(s, t, alpha), rel_precision, "naive")
    return run(sampler, rule, seed=seed, confidence=confidence, max_tosses=max_tosses,
               batch_size=batch_size, progress=progress, executor=executor, checkpoint=checkpoint,
               extra={"rel_precision": rel_precision, "batch_size": batch_size, **seed_extra(seed)})
