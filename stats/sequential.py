"""Sequential and fixed-n estimators of a rare Bernoulli probability.

Every estimator draws through :func:`stats.batches.iter_batches`, so a run
is a function of ``(seed, parameters)`` only. Valid designs:

- :func:`confidence_sequence`: anytime-valid beta-binomial mixture CS
  (Howard, Ramdas, McAuliffe & Sekhon 2021, Ann. Stat. 49(2), Sec. 3.2
  and Prop. 6 / eq. (3.13)); any data-dependent stopping rule keeps its
  coverage.
- :func:`inverse_binomial`: stop at the r-th hit, exact negative-binomial
  interval.
- :func:`fixed_n`: plain Monte Carlo with a fixed number of draws.

:func:`naive_sequential` is the invalid design (optional stopping with a
fixed-n interval), kept only for the coverage study.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import brentq
from scipy.special import betaincinv, betaln, gammaincinv, log_expit
from statsmodels.stats.proportion import proportion_confint

from stats._checks import as_hits, check_int, check_open_unit, check_positive
from stats.batches import iter_batches
from stats.result import Estimate

#: Default prior of the beta-binomial mixture: Beta(0.1, 1). Near 0 its
#: density is ~ a p**(a-1), i.e. almost log-uniform, putting mass ~a p**a per
#: unit of log p; a = 1/ln(1/p) maximises that, and a = 0.1 is within a few
#: percent of the optimum over 1e-6 <= p <= 1e-2 (optimum 0.12 at p = 2e-4),
#: so the CS is close to the tightest a beta mixture gives for rare p without
#: betting on a particular p. Validity holds for any prior.
DEFAULT_PRIOR = (0.1, 1.0)

Progress = Callable[[int, int, float, tuple[float, float]], Any]


# --------------------------------------------------------------------------
# Intervals (pure functions of counts)
# --------------------------------------------------------------------------


def _clopper_pearson(edges: int, tosses: int, alpha: float) -> tuple[float, float]:
    lo = 0.0 if edges == 0 else float(betaincinv(edges, tosses - edges + 1, alpha / 2))
    hi = 1.0 if edges == tosses else float(betaincinv(edges + 1, tosses - edges, 1 - alpha / 2))
    return lo, hi


def _check_prior(prior: Any) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in prior)
    except (TypeError, ValueError):
        raise ValueError(f"prior must be a pair (a, b) of positive numbers, got {prior!r}") from None
    if not (a > 0 and b > 0 and math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"prior must have a > 0 and b > 0, got {prior!r}")
    return a, b


def beta_binomial_cs(
    edges: int, tosses: int, confidence: float = 0.95, prior: tuple[float, float] = DEFAULT_PRIOR
) -> tuple[float, float]:
    """Beta-binomial mixture confidence sequence at one time (Howard et al. 2021).

    With S = ``edges`` hits in t = ``tosses`` draws the mixture martingale is
    ``M_t(p) = B(a+S, b+t-S) / (B(a, b) p**S (1-p)**(t-S))`` and the
    confidence set is ``{p : M_t(p) < 1/alpha}``, alpha = 1 - confidence.
    ``log M_t`` is convex in log-odds with its minimum (<= 0) at S/t, so the
    set is an interval containing S/t; its endpoints are found by Brent's
    method on ``log M_t`` in log-odds.

    Parameters
    ----------
    edges : int
        Hits S, 0 <= S <= t.
    tosses : int
        Draws t, >= 0 (t = 0 gives (0, 1)).
    confidence : float
        1 - alpha, in (0, 1).
    prior : (float, float)
        Beta prior (a, b) of the mixture, both > 0.

    Returns
    -------
    (lo, hi) : tuple of float
        Endpoints of the CS; lo = 0 when S = 0 and hi = 1 when S = t.

    Raises
    ------
    ValueError
        On counts out of range, ``confidence`` outside (0, 1) or a bad prior.
    """
    confidence = check_open_unit("confidence", confidence)
    a, b = _check_prior(prior)
    t = check_int("tosses", tosses, 0)
    s = check_int("edges", edges, 0)
    if s > t:
        raise ValueError(f"edges must be <= tosses, got edges={s}, tosses={t}")
    if t == 0:
        return 0.0, 1.0
    log_inv_alpha = -math.log1p(-confidence)
    const = float(betaln(a + s, b + t - s) - betaln(a, b))

    def f(eta: float) -> float:
        # log M_t(p) - log(1/alpha), p = expit(eta)
        return const - s * log_expit(eta) - (t - s) * log_expit(-eta) - log_inv_alpha

    if 0 < s < t:
        eta_hat = math.log(s / (t - s))
    elif s == 0:
        eta_hat = math.log(1e-3 / t)  # t*p = 1e-3: f ~ const - log(1/alpha) < 0
    else:
        eta_hat = math.log(t / 1e-3)
    lo = 0.0 if s == 0 else _expit(_root(f, eta_hat, -1.0))
    hi = 1.0 if s == t else _expit(_root(f, eta_hat, +1.0))
    return lo, hi


def _expit(eta: float) -> float:
    return float(math.exp(log_expit(eta)))


def _root(f: Callable[[float], float], start: float, direction: float) -> float:
    """Root of f on the side ``direction`` of ``start`` (f(start) < 0, f -> +inf)."""
    step = 1.0
    far = start + direction * step
    while f(far) <= 0:
        step *= 2.0
        far = start + direction * step
    a, b = sorted((start, far))
    return brentq(f, a, b, xtol=1e-12, rtol=1e-14)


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
# Estimators (draw through iter_batches)
# --------------------------------------------------------------------------


def _common(seed: Any, confidence: float, max_tosses: int, batch_size: int) -> tuple[float, int, int]:
    if seed is None:
        raise ValueError("seed must be given (an int or a sequence of ints), got None")
    return (
        check_open_unit("confidence", confidence),
        check_int("max_tosses", max_tosses, 1),
        check_int("batch_size", batch_size, 1),
    )


def _seed_extra(seed: Any) -> dict:
    ent = np.random.SeedSequence(seed).entropy
    return {"seed": int(ent) if isinstance(ent, (int, np.integer)) else [int(e) for e in ent]}


def confidence_sequence(
    sampler: Callable[[int, np.random.Generator], np.ndarray],
    *,
    seed: Any,
    rel_precision: float = 0.05,
    confidence: float = 0.95,
    max_tosses: int = 10**9,
    batch_size: int = 2**16,
    prior: tuple[float, float] = DEFAULT_PRIOR,
    progress: Progress | None = None,
    executor: Any = None,
    checkpoint: Any = None,
) -> Estimate:
    """Sample until the anytime-valid beta-binomial CS is relatively narrow.

    After each batch the CS of :func:`beta_binomial_cs` is evaluated; sampling
    stops when ``(hi - lo) / (2 p_hat) <= rel_precision`` with at least one
    hit, or at ``max_tosses``. Because the CS holds uniformly over time with
    probability >= confidence, the reported interval keeps its coverage under
    this (or any other) data-dependent stopping rule.

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> bool array (n,)``.
    seed : int or sequence of int
        Root seed of the batch ``SeedSequence``.
    rel_precision : float
        Target relative half-width, > 0.
    confidence : float
        Coverage of the CS, in (0, 1).
    max_tosses : int
        Budget of draws.
    batch_size : int
        Draws per batch (the CS is checked after each batch).
    prior : (float, float)
        Beta mixing prior (a, b); default :data:`DEFAULT_PRIOR` = (0.1, 1).
    progress : callable, optional
        ``progress(tosses, edges, p_hat, ci)`` after each batch.
    executor : stats.executors.Executor, optional
        Where the batches run; None (default) draws them in this process.
        The result is the same for every executor.
    checkpoint : stats.checkpoint.Checkpoint, optional
        Replay its stored batches, then append each new one.

    Returns
    -------
    Estimate
        method ``"sequential"``, p_edge = S/t, ci = the CS at the stop,
        stopped ``"precision"`` or ``"max_tosses"``.

    Raises
    ------
    ValueError
        On invalid parameters.
    """
    rel_precision = check_positive("rel_precision", rel_precision)
    confidence, max_tosses, batch_size = _common(seed, confidence, max_tosses, batch_size)
    prior = _check_prior(prior)
    start = time.perf_counter()
    s = t = nb = 0
    ci = (0.0, 1.0)
    stopped = "max_tosses"
    for index, out in iter_batches(sampler, seed, batch_size, max_tosses,
                                     executor=executor, checkpoint=checkpoint):
        hits = as_hits(out)
        s += int(np.count_nonzero(hits))
        t += hits.size
        nb = index + 1
        ci = beta_binomial_cs(s, t, confidence, prior)
        p_hat = s / t
        if progress is not None:
            progress(t, s, p_hat, ci)
        if s > 0 and (ci[1] - ci[0]) / (2 * p_hat) <= rel_precision:
            stopped = "precision"
            break
    return Estimate(
        p_edge=s / t, ci=ci, confidence=confidence, tosses=t, edges=s,
        method="sequential", seconds=time.perf_counter() - start, batches=nb,
        stopped=stopped,
        extra={"prior": list(prior), "rel_precision": rel_precision,
               "batch_size": batch_size, **_seed_extra(seed)},
    )


def inverse_binomial(
    sampler: Callable[[int, np.random.Generator], np.ndarray],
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

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> bool array (n,)``.
    seed : int or sequence of int
        Root seed of the batch ``SeedSequence``.
    edges : int
        r, hits to wait for, >= 2 (see :func:`edges_for_precision`).
    confidence : float
        In (0, 1).
    max_tosses : int
        Budget of draws.
    batch_size : int
        Draws per batch.
    progress : callable, optional
        ``progress(tosses, edges, p_hat, ci)`` after each batch, ci being the
        Clopper-Pearson interval so far.
    executor : stats.executors.Executor, optional
        Where the batches run; None (default) draws them in this process.
        The result is the same for every executor.
    checkpoint : stats.checkpoint.Checkpoint, optional
        Replay its stored batches, then append each new one.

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
    confidence, max_tosses, batch_size = _common(seed, confidence, max_tosses, batch_size)
    alpha = 1.0 - confidence
    start = time.perf_counter()
    s = t = nb = 0
    stopped = "max_tosses"
    for index, out in iter_batches(sampler, seed, batch_size, max_tosses,
                                     executor=executor, checkpoint=checkpoint):
        hits = as_hits(out)
        nb = index + 1
        k = int(np.count_nonzero(hits))
        if s + k >= r:
            pos = int(np.flatnonzero(hits)[r - s - 1])
            t += pos + 1
            s = r
            stopped = "edges"
        else:
            s += k
            t += hits.size
        if stopped == "edges":
            p_hat = (r - 1) / (t - 1)
            ci = inverse_binomial_ci(r, t, confidence)
        else:
            p_hat = s / t
            ci = _clopper_pearson(s, t, alpha)
        if progress is not None:
            progress(t, s, p_hat, ci)
        if stopped == "edges":
            break
    return Estimate(
        p_edge=p_hat, ci=ci, confidence=confidence, tosses=t, edges=s,
        method="inverse", seconds=time.perf_counter() - start, batches=nb,
        stopped=stopped,
        extra={"target_edges": r, "batch_size": batch_size, **_seed_extra(seed)},
    )


def fixed_n(
    sampler: Callable[[int, np.random.Generator], np.ndarray],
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
    seed : int or sequence of int
        Root seed of the batch ``SeedSequence``.
    tosses : int
        Number of draws, fixed in advance.
    confidence : float
        In (0, 1).
    method : {"beta", "wilson"}
        Interval of ``statsmodels.stats.proportion.proportion_confint``:
        Clopper-Pearson (``"beta"``) or Wilson score.
    batch_size : int
        Draws per batch.
    progress : callable, optional
        ``progress(tosses, edges, p_hat, ci)`` after each batch.
    executor : stats.executors.Executor, optional
        Where the batches run; None (default) draws them in this process.
        The result is the same for every executor.
    checkpoint : stats.checkpoint.Checkpoint, optional
        Replay its stored batches, then append each new one.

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
    confidence, tosses, batch_size = _common(seed, confidence, tosses, batch_size)
    alpha = 1.0 - confidence
    start = time.perf_counter()
    s = t = nb = 0
    ci = (0.0, 1.0)
    for index, out in iter_batches(sampler, seed, batch_size, tosses,
                                     executor=executor, checkpoint=checkpoint):
        hits = as_hits(out)
        s += int(np.count_nonzero(hits))
        t += hits.size
        nb = index + 1
        if progress is not None:
            progress(t, s, s / t, _clopper_pearson(s, t, alpha))
    lo, hi = proportion_confint(s, t, alpha=alpha, method=method)
    ci = (float(max(lo, 0.0)), float(min(hi, 1.0)))
    return Estimate(
        p_edge=s / t, ci=ci, confidence=confidence, tosses=t, edges=s,
        method="plain", seconds=time.perf_counter() - start, batches=nb,
        stopped="fixed",
        extra={"interval": method, "batch_size": batch_size, **_seed_extra(seed)},
    )


def naive_sequential(
    sampler: Callable[[int, np.random.Generator], np.ndarray],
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
    seed : int or sequence of int
        Root seed of the batch ``SeedSequence``.
    rel_precision : float
        Target relative half-width, > 0.
    confidence : float
        In (0, 1).
    max_tosses : int
        Budget of draws.
    batch_size : int
        Draws per batch (one look per batch).
    progress : callable, optional
        ``progress(tosses, edges, p_hat, ci)`` after each batch.
    executor : stats.executors.Executor, optional
        Where the batches run; None (default) draws them in this process.
        The result is the same for every executor.
    checkpoint : stats.checkpoint.Checkpoint, optional
        Replay its stored batches, then append each new one.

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
    confidence, max_tosses, batch_size = _common(seed, confidence, max_tosses, batch_size)
    alpha = 1.0 - confidence
    start = time.perf_counter()
    s = t = nb = 0
    ci = (0.0, 1.0)
    stopped = "max_tosses"
    for index, out in iter_batches(sampler, seed, batch_size, max_tosses,
                                     executor=executor, checkpoint=checkpoint):
        hits = as_hits(out)
        s += int(np.count_nonzero(hits))
        t += hits.size
        nb = index + 1
        ci = _clopper_pearson(s, t, alpha)
        p_hat = s / t
        if progress is not None:
            progress(t, s, p_hat, ci)
        if s > 0 and (ci[1] - ci[0]) / (2 * p_hat) <= rel_precision:
            stopped = "precision"
            break
    return Estimate(
        p_edge=s / t, ci=ci, confidence=confidence, tosses=t, edges=s,
        method="naive", seconds=time.perf_counter() - start, batches=nb,
        stopped=stopped,
        extra={"rel_precision": rel_precision, "batch_size": batch_size, **_seed_extra(seed)},
    )
