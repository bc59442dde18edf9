"""The one batch loop shared by every estimator.

A run with ``seed`` draws batch ``i`` with
``np.random.default_rng(np.random.SeedSequence(seed).spawn(...)[i])`` and
batch sizes follow :func:`batch_sizes`, a deterministic schedule. The result
of a run therefore depends only on ``(seed, parameters)``. A parallel
executor can compute batch ``i`` anywhere with :func:`batch_rng` and feed the
outputs back in index order; stopping rules only read the completed prefix.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

Sampler = Callable[[int, np.random.Generator], Any]


def _check_positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be >= 1, got {value!r}")
    return int(value)


def batch_sizes(batch_size: int, max_tosses: int) -> Iterator[int]:
    """Deterministic batch-size schedule: constant ``batch_size``, last one cut.

    Parameters
    ----------
    batch_size : int
        Draws per batch, >= 1.
    max_tosses : int
        Total budget, >= 1; the sizes sum to exactly this.

    Yields
    ------
    int
        Size of batch 0, 1, ...

    Raises
    ------
    ValueError
        If ``batch_size`` or ``max_tosses`` is not a positive integer.
    """
    batch_size = _check_positive_int("batch_size", batch_size)
    max_tosses = _check_positive_int("max_tosses", max_tosses)
    done = 0
    while done < max_tosses:
        n = min(batch_size, max_tosses - done)
        done += n
        yield n


def batch_rng(seed: Any, index: int) -> np.random.Generator:
    """Generator of batch ``index``: ``default_rng(SeedSequence(seed).spawn(k)[index])``.

    Parameters
    ----------
    seed : int or sequence of int
        Entropy of the run's root ``SeedSequence``.
    index : int
        Batch index, >= 0.

    Returns
    -------
    numpy.random.Generator
        The same generator that :func:`iter_batches` uses for that batch.
    """
    root = np.random.SeedSequence(seed)
    child = np.random.SeedSequence(
        root.entropy, spawn_key=root.spawn_key + (int(index),), pool_size=root.pool_size
    )
    return np.random.default_rng(child)


def iter_batches(
    sampler: Sampler, seed: Any, batch_size: int, max_tosses: int
) -> Iterator[tuple[int, np.ndarray]]:
    """Run ``sampler`` batch by batch until ``max_tosses`` draws.

    Parameters
    ----------
    sampler : callable
        ``sampler(n, rng) -> array (n, ...)``; for Bernoulli samplers the
        bool hits (n,) of ``n`` independent draws.
    seed : int or sequence of int
        Entropy of the root ``SeedSequence``; must not be None (runs must be
        reproducible).
    batch_size : int
        Draws per batch (see :func:`batch_sizes`).
    max_tosses : int
        Total budget of draws.

    Yields
    ------
    index : int
        Batch index 0, 1, ...
    out : numpy.ndarray, shape (n, ...)
        The sampler's output for that batch.

    Raises
    ------
    ValueError
        If ``seed`` is None, the sizes are invalid, or the sampler returns
        an array of the wrong shape.
    """
    if seed is None:
        raise ValueError("seed must be given (an int or a sequence of ints), got None")
    root = np.random.SeedSequence(seed)
    for index, n in enumerate(batch_sizes(batch_size, max_tosses)):
        # spawn(1) advances the root's child counter: child i == spawn(k)[i]
        (child,) = root.spawn(1)
        out = np.asarray(sampler(n, np.random.default_rng(child)))
        if out.shape[:1] != (n,):
            raise ValueError(
                f"sampler returned shape {out.shape} for n={n}; expected ({n}, ...)"
            )
        yield index, out
