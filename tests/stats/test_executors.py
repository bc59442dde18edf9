import dataclasses
import time

import numpy as np
import pytest

from stats import importance, sequential
from stats.batches import iter_batches
from stats.executors import DASK_MISSING, InProcess, Processes, make_executor, run_batch

try:
    import dask.distributed  # noqa: F401
    HAVE_DASK = True
except ImportError:
    HAVE_DASK = False


class Bernoulli:
    """Picklable synthetic coin with known p."""

    def __init__(self, p):
        self.p = p

    def __call__(self, n, rng):
        return rng.random(n) < self.p


class SleepyBernoulli(Bernoulli):
    """Batches take 0-60 ms at random, so they finish out of order on several workers."""

    def __call__(self, n, rng):
        time.sleep(0.06 * rng.random())
        return rng.random(n) < self.p


def _sleep_then_stamp(index, delay):
    time.sleep(delay)
    return index, time.monotonic()


def _same(a, b):
    return dataclasses.replace(a, seconds=0.0) == dataclasses.replace(b, seconds=0.0)


def _run_all(executor):
    kw = dict(seed=5, executor=executor)
    return [
        sequential.confidence_sequence(Bernoulli(0.05), rel_precision=0.3, batch_size=300, **kw),
        sequential.inverse_binomial(Bernoulli(0.05), edges=20, batch_size=100, **kw),
        sequential.fixed_n(Bernoulli(0.05), tosses=2500, batch_size=300, **kw),
    ]


@pytest.fixture(scope="module")
def reference():
    return _run_all(None)


@pytest.fixture(scope="module")
def processes():
    with Processes(2) as ex:
        yield ex


@pytest.fixture(scope="module")
def dask_local():
    if not HAVE_DASK:
        pytest.skip("dask[distributed] is not installed (pip install '.[dask]')")
    from stats.executors import DaskExecutor
    with DaskExecutor("local", workers=2) as ex:
        yield ex


def test_inprocess_executor_matches_default_loop(reference):
    got = _run_all(InProcess())
    assert all(_same(a, b) for a, b in zip(got, reference))


def test_processes_match_inprocess_bit_for_bit(reference, processes):
    got = _run_all(processes)
    assert all(_same(a, b) for a, b in zip(got, reference))


def test_dask_local_cluster_matches_inprocess_bit_for_bit(reference, dask_local):
    got = _run_all(dask_local)
    assert all(_same(a, b) for a, b in zip(got, reference))


def test_results_come_in_index_order_whatever_the_completion_order(processes):
    delays = [0.4, 0.0, 0.0, 0.0]
    got = list(processes.map(_sleep_then_stamp, [(i, d) for i, d in enumerate(delays)]))
    assert [i for i, _ in got] == [0, 1, 2, 3]
    assert got[1][1] < got[0][1]          # batch 1 finished first, was still yielded second


def test_sleepy_batches_fold_in_index_order(processes):
    ref = sequential.confidence_sequence(SleepyBernoulli(0.05), seed=9, rel_precision=0.4, batch_size=200)
    got = sequential.confidence_sequence(SleepyBernoulli(0.05), seed=9, rel_precision=0.4, batch_size=200,
                                         executor=processes)
    assert _same(got, ref)
    outs = [out for _, out in iter_batches(SleepyBernoulli(0.5), 3, 50, 400, executor=processes)]
    want = [out for _, out in iter_batches(SleepyBernoulli(0.5), 3, 50, 400)]
    assert all(np.array_equal(a, b) for a, b in zip(outs, want)) and len(outs) == len(want)


def test_in_flight_is_bounded_and_stop_is_early(processes):
    pulled = []

    def tasks():
        for i in range(1000):
            pulled.append(i)
            yield (i, 0.0)

    it = processes.map(_sleep_then_stamp, tasks())
    first = [next(it)[0] for _ in range(3)]
    it.close()
    assert first == [0, 1, 2]
    assert len(pulled) <= 3 + processes.max_in_flight


def test_importance_on_processes_matches_inprocess(processes):
    simulate = _Below(0.2)
    prop = importance.cross_entropy_fit(simulate, lo=0.0, hi=1.0, bins=8, pilot=500, iterations=1,
                                        lam=0.5, seed=1)
    kw = dict(seed=2, rel_precision=0.3, batch_size=500)
    ref = importance.importance_sequential(simulate, prop, **kw)
    got = importance.importance_sequential(simulate, prop, executor=processes, **kw)
    strip = {"cpu_seconds"}
    assert dataclasses.replace(got, seconds=0.0, extra={k: v for k, v in got.extra.items() if k not in strip}) \
        == dataclasses.replace(ref, seconds=0.0, extra={k: v for k, v in ref.extra.items() if k not in strip})


class _Below:
    def __init__(self, c):
        self.c = c

    def __call__(self, x):
        return np.asarray(x) < self.c


def test_run_batch_uses_batch_rng_of_its_index():
    a = run_batch(Bernoulli(0.5), 7, 3, 16).out
    b = [out for i, out in iter_batches(Bernoulli(0.5), 7, 16, 64)][3]
    assert np.array_equal(a, b)


def test_coin_scene_bit_identical_on_processes_and_dask(processes, dask_local):
    from coin_env.physics import Coin
    from coin_env.remote import run_estimate
    from coin_env.sampling import estimate, paper_scene

    scene = paper_scene(Coin(0.3, 0.4), 20.0)
    ref, counter = estimate(scene, "sequential", seed=4, rel_precision=0.15, batch_size=1000)
    for ex in (processes, dask_local):
        got, counter2, prov = run_estimate(scene, "sequential", seed=4, executor=ex, rel_precision=0.15,
                                           batch_size=1000)
        assert _same(got, ref)
        assert counter2.to_dict() == counter.to_dict()
        assert prov["executor"]["kind"] == ex.kind and prov["workers"] == 2


def test_make_executor_rejects_unknown_kind():
    with pytest.raises(ValueError, match="executor must be"):
        make_executor("threads")


def test_dask_missing_message_names_the_extra():
    assert "pip install '.[dask]'" in DASK_MISSING



SCRIPT = """
import coin_env                      # numba imported by the parent's __main__, as by coin-toss
import numpy as np
from stats.executors import Processes, run_batch
from tests.stats.test_executors import _numba_threads

if __name__ == "__main__":
    with Processes(1) as ex:
        (res,) = list(ex.map(run_batch, [(_numba_threads, 1, 0, 4)]))
    print(res.out.tolist())
"""


def _numba_threads(n, rng):
    import numba
    return np.full(n, numba.get_num_threads())


def test_process_workers_run_numba_on_one_thread(tmp_path):
    # workers are the parallelism: each runs the kernel on one thread, even though a spawned
    # worker re-imports the parent's __main__, which has already imported numba
    import os
    import subprocess
    import sys
    from pathlib import Path
    script = tmp_path / "main.py"
    script.write_text(SCRIPT)
    root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env,
                         check=True, timeout=300).stdout
    assert out.strip() == "[1, 1, 1, 1]"
