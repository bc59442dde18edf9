"""Two versions of the physics core timed in one process, alternately, on nickel launches.

``kernel_ab.py`` times one version per process; on a shared machine the rate then drifts
between the processes of a pair. Here the other version's ``coin_env/physics`` (from a
checkout or a ``git archive`` in ``--against``) is copied under another package name and
imported beside this one (the core imports only relatively, so the copy is self-contained),
and the two run the same launches in alternate order, ``--pairs`` times, seconds apart::

    git archive e4b3341 coin_env stats | tar -x -C /tmp/base
    NUMBA_NUM_THREADS=1 python scripts/kernel_pairs.py --against /tmp/base

Prints one JSON line: each version's median and best tosses per CPU second (JIT compilation
excluded: the copy compiles into its own cache the first time), the median and range of
the pair ratios (this / other), and whether the two gave the same outputs byte for byte.
``--lanes 0`` times the per-toss batch (``lanes.toss_batch_serial``) instead of the lanes.
"""

import argparse
import hashlib
import importlib
import json
import os
import shutil
import sys
import tempfile
import time

import numpy as np

PACKAGE = "kernel_pairs_other"


def load_other(source_dir, root=None):
    """The ``coin_env/physics`` of ``source_dir`` as the package PACKAGE, from a copy kept
    under ``root`` (one per source, so its numba cache survives between runs)."""
    physics = os.path.join(source_dir, "coin_env", "physics")
    if not os.path.isfile(os.path.join(physics, "lanes.py")):
        raise SystemExit(f"kernel_pairs: {physics} has no lanes.py "
                         "(not a checkout of the lane kernel)")
    key = hashlib.sha1(os.path.abspath(physics).encode()).hexdigest()[:12]
    root = os.path.join(root or tempfile.gettempdir(), f"coin-edge-pairs-{key}")
    dest = os.path.join(root, PACKAGE)
    # copied over the last copy: the files keep their times, so numba's cache in
    # dest/__pycache__ is reused while the source is unchanged and rebuilt when it is not
    shutil.copytree(physics, dest, ignore=shutil.ignore_patterns("__pycache__"), dirs_exist_ok=True)
    sys.path.insert(0, root)
    for name in [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + ".")]:
        del sys.modules[name]
    return importlib.import_module(PACKAGE + ".lanes"), importlib.import_module(PACKAGE + ".params")


def _runner(lanes, params, theta, z_drop, n_lanes, beta, gamma):
    p = params.pack(params.Coin(beta, gamma), params.Numerics(), with_time=False)
    n = theta.size
    z, zero = np.full(n, float(z_drop)), np.zeros(n)

    def run(k):
        launches = (z[:k], zero[:k], theta[:k], zero[:k], p, 20_000)
        if n_lanes == 0:
            return lanes.toss_batch_serial(*launches, 0, 0, 0, 0)
        return lanes.toss_batch_lanes(*launches, n_lanes, 0, 0, 0, 0)
    return run


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", required=True, metavar="DIR",
                    help="checkout or git archive of the other version")
    ap.add_argument("--tosses", type=int, default=100_000)
    ap.add_argument("--pairs", type=int, default=21)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--beta", type=float, default=0.04)
    ap.add_argument("--gamma", type=float, default=0.4)
    ap.add_argument("--z-drop", type=float, default=1e4)
    ap.add_argument("--lanes", type=int, default=None,
                    help="tosses per thread (default: each version's own lanes.LANES; 0: the "
                         "per-toss batch)")
    args = ap.parse_args(argv)
    from coin_env.physics import lanes, params
    other_lanes, other_params = load_other(args.against)
    n_lanes = lanes.LANES if args.lanes is None else args.lanes
    n_other = other_lanes.LANES if args.lanes is None else args.lanes
    theta = np.random.default_rng(args.seed).uniform(0.0, 2.0 * np.pi, args.tosses)
    this = _runner(lanes, params, theta, args.z_drop, n_lanes, args.beta, args.gamma)
    other = _runner(other_lanes, other_params, theta, args.z_drop, n_other, args.beta, args.gamma)
    compile_s = []
    for run in (this, other):
        t = time.perf_counter()
        run(64)
        compile_s.append(round(time.perf_counter() - t, 2))
    rates = {"this": [], "other": []}
    for i in range(args.pairs):
        order = ("this", "other") if i % 2 == 0 else ("other", "this")
        for name in order:
            run = this if name == "this" else other
            t = time.process_time()
            run(args.tosses)
            rates[name].append(args.tosses / (time.process_time() - t))
    same = all(a.tobytes() == b.tobytes() for a, b in zip(this(args.tosses), other(args.tosses)))
    ratios = np.array(rates["this"]) / np.array(rates["other"])
    print(json.dumps({
        "against": args.against, "lanes": [n_lanes, n_other], "tosses": args.tosses, "pairs": args.pairs,
        "this_median": float(np.median(rates["this"])),
        "other_median": float(np.median(rates["other"])),
        "this_best": max(rates["this"]), "other_best": max(rates["other"]),
        "ratio_median": float(np.median(ratios)),
        "ratio_range": [float(ratios.min()), float(ratios.max())],
        "identical_outputs": bool(same), "compile_seconds": compile_s}))


if __name__ == "__main__":
    main()
