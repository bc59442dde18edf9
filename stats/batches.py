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
    sampler: Sampler, seed: Any, batch_size: int, max_tosses: int, *,
    executor: Any = None, checkpoint: Any = None,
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
    executor : stats.executors.Executor, optional
        Where the batches run (in order, bounded look-ahead); None draws
        them here, one by one, as before. Same output either way.
    checkpoint : stats.checkpoint.Checkpoint, optional
        Stored batches (``checkpoint.records``) are replayed first, then each
        new batch is appended as it is yielded.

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
        an array of the wrong shape, or a checkpoint record does not match
        the schedule.
    """
    if seed is None:
        raise ValueError("seed must be given (an int or a sequence of ints), got None")
    if executor is not None or checkpoint is not None:
        yield from _iter_executed(sampler, seed, batch_size, max_tosses, executor, checkpoint)
        return
    root = np.random.SeedSequence(seed)
    for index, n in enumerate(batch_sizes(batch_size, max_tosses)):
        # spawn(1) advances the root's child counter: child i == spawn(k)[i]
        (child,) = root.spawn(1)
        out = np.asarray(sampler(n, np.random.default_rng(child)))
        _check_shape(out, n)
        yield index, out


def _check_shape(out: np.ndarray, n: int) -> None:
    if out.shape[:1] != (n,):
        raise ValueError(f"sampler returned shape {out.shape} for n={n}; expected ({n}, ...)")


def _iter_executed(sampler, seed, batch_size, max_tosses, executor, checkpoint):
    """``iter_batches`` through an executor and/or a checkpoint (same batches, same order)."""
    import contextlib

    from stats.checkpoint import decode_batch, seed_json
    from stats.executors import InProcess, run_batch

    fold = getattr(sampler, "fold", None)
    sizes = batch_sizes(batch_size, max_tosses)
    done = 0
    if checkpoint is not None:
        want_seed = seed_json(seed)
        for rec, n in zip(checkpoint.records, sizes):
            if rec["index"] != done or rec["n"] != n or rec["seed"] != want_seed:
                raise ValueError(f"checkpoint record {rec['index']} (n={rec['n']}, seed={rec['seed']!r}) "
                                 f"does not match batch {done} (n={n}, seed={want_seed!r}) of this run")
            out = decode_batch(rec)
            if fold is not None and rec.get("counts") is not None:
                fold(rec["counts"])
            yield done, out
            done += 1
    tasks = ((sampler, seed, index, n) for index, n in enumerate(sizes, start=done))
    results = (executor or InProcess()).map(run_batch, tasks)
    with contextlib.closing(results):
        for res in results:
            _check_shape(res.out, res.n)
            if fold is not None and res.counts is not None:
                fold(res.counts)
            if checkpoint is not None:
                checkpoint.append(res.index, seed, res.out, res.counts, res.seconds)
            yield res.index, res.out
