"""Throughput of the 3D vector env ``CoinToss3D-v0`` against a loop of single envs (a benchmark,
not a test).

For each ``--envs`` size n it runs, alternately (A, B, A, B, ...; ``--repeats`` pairs):

* A: ``CoinToss3DVectorEnv(n)`` (``gym.make_vec(..., vectorization_mode="vector_entry_point")``),
  one compiled ``disc_vector.step_batch_3d`` call per step, one event for every sub-env;
* B: n single ``CoinToss3DEnv`` stepped in a Python loop, each reset when its episode ends
  (what a user without the vector env would write);
* C: ``gym.make_vec(..., vectorization_mode="sync")`` (``SyncVectorEnv``, SAME_STEP): the
  vector env a user had before this one.

All count sub-env steps (events) for about ``--duration`` seconds of wall time and report
steps per wall second and per CPU second of the process (``time.process_time``: all
threads; steadier than wall time on a shared machine). Reported: medians over the repeats
and the medians of the per-round ratios A/B and A/C. The JIT load/compile is a warm-up before the
runs, timed on its own. ``launch_share`` is the fraction of A's wall time spent drawing
launches ahead in Python (``_LaunchDraws3D.refill``).

    python scripts/bench_env_3d.py [--scene nickel-3d] [--envs 1 4096] [--repeats 3] [--json]

Threads: numba's default (all cores); NUMBA_NUM_THREADS=1 for per-core figures.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import gymnasium as gym
import numba
import numpy as np

import coin_env  # noqa: F401  (registers CoinToss3D-v0)
from coin_env.envs.coin_toss_3d import CoinToss3DEnv


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="nickel-3d")
    p.add_argument("--envs", type=int, nargs="+", default=[1, 4096], help="sub-env counts")
    p.add_argument("--duration", type=float, default=1.0, help="seconds of wall time per run")
    p.add_argument("--repeats", type=int, default=3, help="alternated A/B pairs per size")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    return p.parse_args(argv)


def _timed(step, duration):
    """(steps, wall s, CPU s) of calling step() (which returns its sub-env steps) for ~duration s."""
    steps = 0
    t, c = time.perf_counter(), time.process_time()
    while True:
        steps += step()
        wall = time.perf_counter() - t
        if wall >= duration:
            return steps, wall, time.process_time() - c


def _vector(scene, n, seed):
    vec = gym.make_vec("CoinToss3D-v0", num_envs=n, vectorization_mode="vector_entry_point", scene=scene)
    vec.reset(seed=seed)
    actions = np.zeros(n, dtype=np.int64)
    spent = [0.0]
    refill = vec._draws.refill

    def timed_refill():
        t = time.perf_counter()
        refill()
        spent[0] += time.perf_counter() - t
    vec._draws.refill = timed_refill

    def step():
        vec.step(actions)
        return n
    return step, spent


def _loop(scene, n, seed):
    envs = [CoinToss3DEnv(scene) for _ in range(n)]
    for i, env in enumerate(envs):
        env.reset(seed=seed + i)

    def step():
        for env in envs:
            _, _, terminated, truncated, _ = env.step(0)
            if terminated or truncated:
                env.reset()
        return n
    return step


def _sync(scene, n, seed):
    vec = gym.make_vec("CoinToss3D-v0", num_envs=n, vectorization_mode="sync", scene=scene,
                       vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP})
    vec.reset(seed=seed)
    actions = np.zeros(n, dtype=np.int64)

    def step():
        vec.step(actions)
        return n
    return step


def bench(args) -> dict:
    t0 = time.perf_counter()
    for n in (1, 128):                          # load or compile the serial and threaded steps
        warm, _ = _vector(args.scene, n, args.seed)
        warm()
    _loop(args.scene, 1, args.seed)()
    warmup = time.perf_counter() - t0
    sizes = []
    for n in args.envs:
        vec_step, spent = _vector(args.scene, n, args.seed)
        steppers = {"vector": vec_step, "loop": _loop(args.scene, n, args.seed),
                    "sync": _sync(args.scene, n, args.seed)}
        for _ in range(20):                      # past the first events, which all are drops
            for step in steppers.values():
                step()
        spent[0] = 0.0
        runs = {key: [] for key in steppers}
        for _ in range(args.repeats):            # alternate A, B, C
            for key, step in steppers.items():
                runs[key].append(_timed(step, args.duration))
        vec_wall = sum(r[1] for r in runs["vector"])
        out = {"envs": n}
        for key, rs in runs.items():
            out[f"{key}_steps_per_s"] = statistics.median(s / w for s, w, _ in rs)
            out[f"{key}_steps_per_cpu_s"] = statistics.median(s / c for s, _, c in rs)
        for base in ("loop", "sync"):
            pairs = list(zip(runs["vector"], runs[base]))
            out[f"over_{base}_wall"] = statistics.median((a[0] / a[1]) / (b[0] / b[1]) for a, b in pairs)
            out[f"over_{base}_cpu"] = statistics.median((a[0] / a[2]) / (b[0] / b[2]) for a, b in pairs)
        out["launch_share"] = spent[0] / vec_wall
        sizes.append(out)
    return {"scene": args.scene, "cpus": os.cpu_count(), "threads": numba.get_num_threads(),
            "threading_layer": numba.threading_layer(), "warmup_s": warmup, "repeats": args.repeats,
            "duration_s": args.duration, "seed": args.seed, "sizes": sizes,
            "load_average": os.getloadavg()[0]}


def main(argv=None):
    args = _parse(argv)
    r = bench(args)
    if args.json:
        print(json.dumps(r))
        return r
    print(f"CoinToss3D-v0, scene {r['scene']}: {r['cpus']} CPUs, {r['threads']} numba threads, "
          f"median of {r['repeats']} alternated pairs; warm-up {r['warmup_s']:.2f} s")
    print(f"{'envs':>6} {'vector steps/s':>15} {'loop':>9} {'sync':>9} {'vector /CPU s':>14} {'loop':>9} "
          f"{'sync':>9} {'x loop (CPU)':>13} {'x sync (CPU)':>13} {'launch share':>13}")
    for s in r["sizes"]:
        print(f"{s['envs']:>6} {s['vector_steps_per_s']:>15.3g} {s['loop_steps_per_s']:>9.3g} "
              f"{s['sync_steps_per_s']:>9.3g} {s['vector_steps_per_cpu_s']:>14.3g} {s['loop_steps_per_cpu_s']:>9.3g} "
              f"{s['sync_steps_per_cpu_s']:>9.3g} {s['over_loop_cpu']:>13.2f} {s['over_sync_cpu']:>13.2f} "
              f"{s['launch_share']:>13.2f}")
    return r


if __name__ == "__main__":
    main()
