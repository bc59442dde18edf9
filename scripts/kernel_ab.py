"""Throughput of the paper kernel on nickel launches, for before/after comparisons.

Run it once per package version, alternating, e.g. (baseline exported with git archive)::

    git archive a37381a coin_env stats | tar -x -C /tmp/base
    for i in 1 2 3; do
      NUMBA_NUM_THREADS=1 PYTHONPATH=/tmp/base python scripts/kernel_ab.py --label base
      NUMBA_NUM_THREADS=1 python scripts/kernel_ab.py --label new
    done

``--lanes K`` runs ``lanes.toss_batch_lanes`` with K interleaved tosses per thread
(1 to ``columns.LANES`` = 16) instead of ``run_batch`` (which uses 16), and ``--lanes 0``
the per-toss batch ``lanes.toss_batch_serial`` (one ``kernel.toss`` per launch): the
table of K in docs/speed.md. These need a checkout with ``coin_env/physics/lanes.py``.

Prints one JSON line: tosses/s (median of --repeats runs on the same seeded launches,
JIT compile / cache load excluded and reported separately; also per CPU second of the
process, steadier than wall time on a shared machine), events and iterations per toss.
"""

import argparse
import json
import time

import numba
import numpy as np


def _lane_batch(coin, z_drop, n_lanes):
    """A run_batch-like callable through lanes.toss_batch_lanes (or the per-toss batch)."""
    from coin_env.physics import Numerics, lanes
    from coin_env.physics.params import pack
    from coin_env.physics.simulate import _batch_result, _fx_entry
    num = Numerics()
    params = pack(coin, num, with_time=False)

    def run(theta):
        n = theta.size
        z, zero = np.full(n, float(z_drop)), np.zeros(n)
        if n_lanes == 0:
            args = (z, zero, theta, zero, params, num.max_events)
            fn = _fx_entry(lanes.toss_batch_serial, args, (0, 0, 0, 0))
        else:
            args = (z, zero, theta, zero, params, num.max_events, n_lanes)
            fn = _fx_entry(lanes.toss_batch_lanes, args, (0, 0, 0, 0))
        return _batch_result(*fn(*args, 0, 0, 0, 0))
    return run


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tosses", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--beta", type=float, default=0.04)
    ap.add_argument("--gamma", type=float, default=0.4)
    ap.add_argument("--z-drop", type=float, default=1e4)
    ap.add_argument("--label", default="")
    ap.add_argument("--lanes", type=int, default=None,
                    help="tosses interleaved per thread (0: the per-toss batch); default: run_batch")
    args = ap.parse_args(argv)
    import coin_env
    from coin_env.physics import Coin, run_batch
    coin = Coin(args.beta, args.gamma)
    theta = np.random.default_rng(args.seed).uniform(0.0, 2.0 * np.pi, args.tosses)
    batch = _lane_batch(coin, args.z_drop, args.lanes) if args.lanes is not None else (
        lambda th: run_batch(coin, th, args.z_drop, check=False))
    t0 = time.perf_counter()
    batch(theta[:64])
    compile_s = time.perf_counter() - t0
    times, cpu = [], []
    for _ in range(args.repeats):
        t, c = time.perf_counter(), time.process_time()
        res = batch(theta)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    print(json.dumps({"label": args.label, "package": coin_env.__file__, "lanes": args.lanes,
                      "threads": numba.get_num_threads(),
                      "tosses_per_second": args.tosses / float(np.median(times)),
                      "tosses_per_cpu_second": args.tosses / float(np.median(cpu)),
                      "seconds": [round(x, 4) for x in times], "compile_seconds": round(compile_s, 3),
                      "events_per_toss": float(res.events.mean()), "p_edge": float(res.edge.mean())}))


if __name__ == "__main__":
    main()
