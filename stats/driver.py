"""The one sequential loop behind every estimator: batches in, a pluggable rule decides.

:func:`run` draws seeded batches through :func:`stats.batches.iter_batches`,
hands each to a :class:`Rule` (which keeps its own counters and interval),
reports progress, and stops when the rule says so or at the budget. A rule
is a few lines: ``look(out)`` updates the state and returns a stop reason or
None; ``p_hat``, ``ci``, ``tosses`` and ``edges`` are read for progress, and
``result()`` gives the estimate's fields. The same rules run on simulated
counts in the coverage study (``stats.cs_study``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from stats._checks import as_hits, check_int, check_open_unit
from stats.batches import iter_batches
from stats.result import Estimate

Progress = Callable[[int, int, float, tuple[float, float]], Any]

#: numpydoc text of the parameters every estimator shares; estimators append it to their
#: own Parameters section with :func:`shared_doc` (one copy, not one per estimator).
COMMON_PARAMETERS = """\
seed : int or sequence of int
        Root seed of the batch ``SeedSequence``.
    confidence : float
        Coverage, in (0, 1).
    batch_size : int
        Draws per batch (the rule looks once per batch).
    progress : callable, optional
        ``progress(tosses, edges, p_hat, ci)`` after each batch.
    executor : stats.executors.Executor, optional
        Where the batches run; None (default) draws them in this process.
        The result is the same for every executor.
    checkpoint : stats.checkpoint.Checkpoint, optional
        Replay its stored batches, then append each new one."""


def shared_doc(func: Callable) -> Callable:
    """Fill ``{common}`` in ``func.__doc__`` with :data:`COMMON_PARAMETERS`."""
    func.__doc__ = func.__doc__.replace("{common}", COMMON_PARAMETERS)
    return func


class Rule:
    """Base of the interval / stopping rules fed batch by batch.

    Subclasses set ``method`` and ``exhausted`` (the stop reason when the
    budget runs out) and implement :meth:`look` and :meth:`result`.
    """

    method = "?"
    exhausted = "max_tosses"

    def __init__(self):
        self.tosses = 0
        self.edges = 0
        self.p_hat = 0.0
        self.ci = (0.0, 1.0)

    def look(self, out: np.ndarray) -> str | None:  # pragma: no cover - abstract
        """Take one batch's sampler output; return a stop reason or None."""
        raise NotImplementedError

    def result(self) -> dict:
        """Fields of the :class:`Estimate` (p_edge, ci, tosses, edges, optional ess, ...)."""
        return {"p_edge": self.p_hat, "ci": self.ci, "tosses": self.tosses, "edges": self.edges}

    def extra(self) -> dict:
        """Rule-specific ``Estimate.extra`` entries."""
        return {}


class CountRule(Rule):
    """A rule on the running Bernoulli counts (S hits in t draws); ``step`` sees the totals."""

    def look(self, out: np.ndarray) -> str | None:
        hits = as_hits(out)
        self.edges += int(np.count_nonzero(hits))
        self.tosses += hits.size
        return self.step(self.edges, self.tosses)

    def step(self, s: int, t: int) -> str | None:  # pragma: no cover - abstract
        """Update ``p_hat`` / ``ci`` from the totals; return a stop reason or None."""
        raise NotImplementedError


class PrecisionRule(CountRule):
    """Stop at the first look where ``interval(s, t)`` has relative half-width <= rel_precision.

    Parameters
    ----------
    interval : callable
        ``interval(s, t) -> (lo, hi)``.
    rel_precision : float
        Target ``(hi - lo) / (2 s/t)``; needs at least one hit.
    method : str
        The estimate's method name.
    undecided : (callable, callable), optional
        ``(count, bounds)``: ``count()`` the draws so far whose outcome is unknown (fed to
        the rule as misses) and ``bounds(s, u, t) -> (lo, hi)`` the interval with those u
        draws counted both ways. When u > 0 the stop needs that interval's precision
        ("precision"), or stops with "undecided" once ``interval`` alone has it and the
        undecided fraction alone, u / (2 s), exceeds the target: more draws narrow only
        the sampling part of the interval, never the undecided part.
    """

    def __init__(self, interval: Callable[[int, int], tuple[float, float]], rel_precision: float,
                 method: str, undecided: tuple[Callable, Callable] | None = None):
        super().__init__()
        self.interval = interval
        self.rel_precision = rel_precision
        self.method = method
        self.undecided = undecided

    def step(self, s: int, t: int) -> str | None:
        self.ci = self.interval(s, t)
        self.p_hat = s / t
        if s == 0:
            return None
        precise = (self.ci[1] - self.ci[0]) / (2 * self.p_hat) <= self.rel_precision
        u = self.undecided[0]() if self.undecided is not None else 0
        if u == 0:
            return "precision" if precise else None
        lo, hi = self.undecided[1](s, u, t)
        if (hi - lo) / (2 * self.p_hat) <= self.rel_precision:
            return "precision"
        if precise and u / (2 * s) > self.rel_precision:
            return "undecided"
        return None


def seed_extra(seed: Any) -> dict:
    """``{"seed": entropy}`` of the run's root ``SeedSequence`` (JSON-friendly)."""
    ent = np.random.SeedSequence(seed).entropy
    return {"seed": int(ent) if isinstance(ent, (int, np.integer)) else [int(e) for e in ent]}


def check_common(seed: Any, confidence: float, max_tosses: int, batch_size: int) -> tuple[float, int, int]:
    """Validate the shared arguments; returns ``(confidence, max_tosses, batch_size)``."""
    if seed is None:
        raise ValueError("seed must be given (an int or a sequence of ints), got None")
    return (
        check_open_unit("confidence", confidence),
        check_int("max_tosses", max_tosses, 1),
        check_int("batch_size", batch_size, 1),
    )


def run(sampler: Callable, rule: Rule, *, seed: Any, confidence: float, max_tosses: int,
        batch_size: int, progress: Progress | None = None, executor: Any = None,
        checkpoint: Any = None, extra: dict | None = None) -> Estimate:
    """Feed seeded batches to ``rule`` until it stops or ``max_tosses`` are drawn.

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> array (n, ...)``.
    rule : Rule
        Fresh rule (it holds the run's state).
    max_tosses : int
        Budget of draws.
    extra : dict, optional
        Entries put in ``Estimate.extra`` after the rule's own.
    {common}

    Returns
    -------
    Estimate
        ``method = rule.method``; ``stopped`` is the rule's reason or ``rule.exhausted``.
    """
    start = time.perf_counter()
    nb = 0
    stopped = rule.exhausted
    for index, out in iter_batches(sampler, seed, batch_size, max_tosses,
                                   executor=executor, checkpoint=checkpoint):
        nb = index + 1
        reason = rule.look(out)
        if progress is not None:
            progress(rule.tosses, rule.edges, rule.p_hat, rule.ci)
        if reason is not None:
            stopped = reason
            break
    return Estimate(
        confidence=confidence, method=rule.method, seconds=time.perf_counter() - start,
        batches=nb, stopped=stopped, extra={**rule.extra(), **(extra or {})}, **rule.result(),
    )


shared_doc(run)
