import dataclasses
import time
import sys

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
    # batch 0 sleeps long enough that batch 1 finishes first even on a loaded 2-core CI
    # machine (0.4 s once lost to a worker's scheduling delay there: batch 1 stamped later)
    delays = [1.5, 0.0, 0.0, 0.0]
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


# --- failures: bad addresses fail fast, lost batches are retried, no orphans --------------

@pytest.mark.parametrize("address, match", [
    ("foo", "address must be 'local' or tcp://host:port"),
    ("tcp://head", "address must be"),
    ("tcp://head:99999", "address must be"),
    ("tcp://127.0.0.1:1", r"cannot reach the Dask scheduler at tcp://127.0.0.1:1: "),
])
def test_a_bad_dask_address_fails_at_once_in_one_line(address, match):
    if not HAVE_DASK:
        pytest.skip("dask[distributed] is not installed (pip install '.[dask]')")
    start = time.monotonic()
    with pytest.raises(ValueError, match=match) as err:
        make_executor("dask", address=address)
    assert time.monotonic() - start < 10          # was a 60 s hang, then a TimeoutError traceback
    assert "\n" not in str(err.value) and address in str(err.value)


class DiesOnce(Bernoulli):
    """Kills its worker process (SIGKILL) the first time any batch is drawn."""

    def __init__(self, p, marker):
        super().__init__(p)
        self.marker = str(marker)

    def __call__(self, n, rng):
        import os
        import signal
        try:
            os.close(os.open(self.marker, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            return super().__call__(n, rng)
        os.kill(os.getpid(), signal.SIGKILL)


class AlwaysDies(Bernoulli):
    def __call__(self, n, rng):
        import os
        os._exit(9)


def test_a_killed_process_worker_is_replaced_and_its_batch_rerun(tmp_path):
    want = [out for _, out in iter_batches(Bernoulli(0.3), 4, 50, 600)]
    with Processes(2) as ex:
        got = [out for _, out in iter_batches(DiesOnce(0.3, tmp_path / "m"), 4, 50, 600, executor=ex)]
        assert ex.restarts == 1 and ex.describe()["restarts"] == 1
    assert (tmp_path / "m").exists()
    assert len(got) == len(want) and all(np.array_equal(a, b) for a, b in zip(got, want))


def test_workers_that_keep_dying_give_one_clear_error():
    from stats.executors import ExecutorError
    with Processes(1, max_restarts=1) as ex:
        with pytest.raises(ExecutorError, match=r"worker processes died 2 times .* after 1 restarts"):
            list(iter_batches(AlwaysDies(0.3), 1, 10, 40, executor=ex))


ORPHAN_SCRIPT = """
import os, sys, time
from stats.executors import Processes, run_batch
from tests.stats.test_executors import _sleep_then_stamp

if __name__ == "__main__":
    ex = Processes(2)
    it = ex.map(_sleep_then_stamp, [(i, 0.5 if i == 0 else 60.0) for i in range(4)])
    next(it)                                  # the workers are up and busy
    print("ready", flush=True)
    time.sleep(120)
"""


def _children(pid):
    import os
    kids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":       # ppid, state (a zombie is gone)
            kids.append(int(entry))
    return kids


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_process_workers_die_with_a_killed_parent(tmp_path):
    import os
    import signal
    import subprocess
    from pathlib import Path
    script = tmp_path / "main.py"
    script.write_text(ORPHAN_SCRIPT)
    root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "ready"
        workers = _children(proc.pid)
        assert len(workers) >= 2
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 20
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [w for w in workers if _alive(w)]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
    for w in left:                                   # do not leave them behind on failure
        os.kill(w, signal.SIGKILL)
    assert not left, f"workers {left} outlived their SIGKILLed parent"
