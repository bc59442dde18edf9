"""Thread tasks claimed from a shared counter (tasks.py): every task runs exactly once,
whatever the threads, and a batch is the same bit for bit on one thread and on several."""

import math

import numba
import numpy as np
import pytest
from numba import njit, prange

from coin_env.physics import Coin, Numerics, kernel
from coin_env.physics.params import pack
from coin_env.physics.tasks import WORKERS, n_workers, new_counter, next_task


@njit(parallel=True)
def _claim_all(n_tasks, claims, busy):
    """Each worker claims tasks until none is left; claims[i] counts task i's runs, and
    ``busy`` iterations of work per task keep the threads racing for the counter."""
    counter = new_counter()
    for _worker in prange(n_workers(n_tasks)):
        ic = next_task(counter)
        while ic < n_tasks:
            x = 0.0
            for k in range(busy):
                x += math.sqrt(k + ic)
            claims[ic] += 1 if x >= 0.0 else 2
            ic = next_task(counter)


@pytest.mark.parametrize("n_tasks", [0, 1, 2, 7, 1000, 20000])
def test_every_task_is_claimed_exactly_once(n_tasks):
    for busy in (0, 50):
        claims = np.zeros(n_tasks, np.int64)
        _claim_all(n_tasks, claims, busy)
        assert np.all(claims == 1)


def test_workers_are_bounded_by_the_tasks_and_by_workers():
    assert n_workers(0) == 1 and n_workers(1) == 1 and n_workers(5) == 5
    assert n_workers(10**6) == WORKERS


def test_counter_hands_out_consecutive_indices():
    counter = new_counter()
    assert [next_task(counter) for _ in range(4)] == [0, 1, 2, 3]
    assert counter[0] == 4


def test_batch_is_the_same_on_one_thread_and_on_two():
    num = Numerics()
    rng = np.random.default_rng(5)
    n = 20000                  # several tasks (lanes._task_size) for the threads to share
    theta = rng.uniform(0.0, 2.0 * math.pi, n)
    z = np.full(n, 1e4)
    zeros = np.zeros(n)
    params = pack(Coin(0.04, 0.4), num, with_time=False)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = kernel.toss_batch(z, zeros, theta, zeros, params, num.max_events)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = kernel.toss_batch(z, zeros, theta, zeros, params, num.max_events)
    finally:
        numba.set_num_threads(threads)
    for a, b in zip(one, two):
        assert np.array_equal(a.view(np.uint8), b.view(np.uint8))
