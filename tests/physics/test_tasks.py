"""Thread tasks claimed from a shared counter (tasks.py): every task runs exactly once,
whatever the threads, and the 2D and 3D batches are the same bit for bit on one thread and on
two (the vector envs' steps: tests/envs, their episodes against single envs)."""

import math

import numba
import numpy as np
import pytest
from numba import njit, prange

from coin_env.physics import Coin, Numerics, kernel, lanes
from coin_env.physics.disc_params import Disc
from coin_env.physics.disc_simulate import run_batch_3d
from coin_env.physics.jitcache import literal_entry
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


def _on_threads(k, fn):
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(k)
        return fn()
    finally:
        numba.set_num_threads(threads)


def _same_bytes(one, two):
    for a, b in zip(one, two):
        a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
        assert a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a.view(np.uint8), b.view(np.uint8))


needs_two_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                       reason="one thread: no tasks to share")


@needs_two_threads
def test_batches_are_the_same_on_one_thread_and_on_two():
    # the lane batch and the per-toss reference batch, on many tasks (lanes._task_size)
    num = Numerics()
    rng = np.random.default_rng(5)
    n = 20000
    theta = rng.uniform(0.0, 2.0 * math.pi, n)
    v = rng.uniform(-2.0, 2.0, n)
    om = rng.uniform(-5.0, 5.0, n)
    z = np.full(n, 1e4)
    params = pack(Coin(0.04, 0.4), num, with_time=False)
    args = (z, v, theta, om, params, num.max_events)
    _same_bytes(_on_threads(1, lambda: kernel.toss_batch(*args)),
                _on_threads(2, lambda: kernel.toss_batch(*args)))
    flags = (0, 0, 0, 0)
    serial = literal_entry(lanes.toss_batch_serial, args, flags)
    _same_bytes(_on_threads(1, lambda: serial(*args, *flags)),
                _on_threads(2, lambda: serial(*args, *flags)))


@needs_two_threads
def test_3d_batch_is_the_same_on_one_thread_and_on_two():
    rng = np.random.default_rng(6)
    m = 3000                   # 12 tasks of 256 tosses
    n = rng.normal(size=(m, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    v, om = rng.uniform(-1.0, 1.0, (m, 3)), rng.uniform(-3.0, 3.0, (m, 3))

    def run():
        r = run_batch_3d(Disc(0.23, 0.4), 6.0, v, n, om)
        return [x for x in vars(r).values() if isinstance(x, np.ndarray)]
    one, two = _on_threads(1, run), _on_threads(2, run)
    assert len(one) >= 3
    _same_bytes(one, two)
