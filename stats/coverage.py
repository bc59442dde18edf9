"""Coverage of the sequential designs by simulation with a known p.

Each replicate runs an estimator on the synthetic sampler
``lambda n, rng: rng.random(n) < p`` and records whether its interval covers
p. Replicate seeds are ``[seed, method_index, p_index, replicate]``, so a
study is a function of its arguments.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from stats._checks import check_int, check_open_unit, check_positive
from stats.sequential import (
    confidence_sequence,
    edges_for_precision,
    inverse_binomial,
    naive_sequential,
)

METHODS = ("sequential", "inverse", "naive")


@dataclass(frozen=True)
class CoverageRow:
    """Coverage of one (method, p) cell.

    Attributes
    ----------
    method : str
        ``"sequential"``, ``"inverse"`` or ``"naive"``.
    p : float
        True probability.
    replicates : int
        Number of independent runs R.
    coverage : float
        Fraction of runs whose interval contains p.
    se : float
        Binomial standard error of ``coverage``, sqrt(c (1 - c) / R).
    nominal : float
        Nominal confidence.
    mean_tosses : float
        Mean number of draws per run.
    mean_rel_half_width : float
        Mean relative half-width at the stop.
    batch_size : int
        Draws per batch (one look per batch).
    """

    method: str
    p: float
    replicates: int
    coverage: float
    se: float
    nominal: float
    mean_tosses: float
    mean_rel_half_width: float
    batch_size: int

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the fields."""
        return asdict(self)


def _bernoulli(p: float):
    def sampler(n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.random(n) < p

    return sampler


def default_batch_size(method: str, p: float) -> int:
    """Batch size used by :func:`coverage_study` when none is given.

    The naive rule gets many looks (about 0.05 expected hits per batch,
    ``ceil(0.05/p)``), which is the regime where optional stopping bites;
    the valid designs get about one expected hit per batch (``ceil(1/p)``),
    which keeps the per-batch overhead small and does not affect validity.

    Parameters
    ----------
    method : str
        One of ``"sequential"``, ``"inverse"``, ``"naive"``.
    p : float
        True probability, in (0, 1).

    Returns
    -------
    int
    """
    return max(1, math.ceil((0.05 if method == "naive" else 1.0) / p))


def coverage_study(
    p_values: Sequence[float] = (1e-2, 1e-3, 1e-4),
    replicates: int = 300,
    rel_precision: float = 0.4,
    confidence: float = 0.95,
    seed: int = 0,
    *,
    methods: Sequence[str] = METHODS,
    batch_size: int | None = None,
    max_tosses: int = 10**9,
) -> list[CoverageRow]:
    """Simulated coverage of the sequential designs at known p.

    Parameters
    ----------
    p_values : sequence of float
        True probabilities, each in (0, 1).
    replicates : int
        Runs per (method, p), >= 1.
    rel_precision : float
        Target relative half-width of every method (inverse sampling uses
        ``edges_for_precision(rel_precision, confidence)`` hits).
    confidence : float
        Nominal coverage, in (0, 1).
    seed : int
        Root of the replicate seeds.
    methods : sequence of str
        Subset of ``("sequential", "inverse", "naive")``.
    batch_size : int, optional
        Draws per batch for every method; default :func:`default_batch_size`.
    max_tosses : int
        Budget per run.

    Returns
    -------
    list of CoverageRow
        One row per (method, p), methods outer.

    Raises
    ------
    ValueError
        On invalid parameters or an unknown method.
    """
    replicates = check_int("replicates", replicates, 1)
    rel_precision = check_positive("rel_precision", rel_precision)
    confidence = check_open_unit("confidence", confidence)
    p_values = [check_open_unit("p_values", p) for p in p_values]
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"methods must be drawn from {METHODS}, got {m!r}")
    r = edges_for_precision(rel_precision, confidence)
    rows = []
    for m in methods:
        mi = METHODS.index(m)
        for pi, p in enumerate(p_values):
            bs = batch_size if batch_size is not None else default_batch_size(m, p)
            sampler = _bernoulli(p)
            covered = 0
            tosses = []
            widths = []
            for rep in range(replicates):
                kw = dict(seed=[seed, mi, pi, rep], confidence=confidence,
                          max_tosses=max_tosses, batch_size=bs)
                if m == "sequential":
                    est = confidence_sequence(sampler, rel_precision=rel_precision, **kw)
                elif m == "inverse":
                    est = inverse_binomial(sampler, edges=r, **kw)
                else:
                    est = naive_sequential(sampler, rel_precision=rel_precision, **kw)
                covered += est.ci[0] <= p <= est.ci[1]
                tosses.append(est.tosses)
                widths.append(est.rel_half_width)
            cov = covered / replicates
            rows.append(CoverageRow(
                method=m, p=p, replicates=replicates, coverage=cov,
                se=math.sqrt(cov * (1 - cov) / replicates), nominal=confidence,
                mean_tosses=float(np.mean(tosses)),
                mean_rel_half_width=float(np.mean(widths)), batch_size=bs,
            ))
    return rows
