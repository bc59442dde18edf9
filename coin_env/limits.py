"""Upper bounds on the work and the values a user can ask for, in one place.

Each bound keeps a typo (``--tosses 1e20``, ``--workers 1000000``) from starting a run
that would never end or would exhaust memory; each is far above what any sensible run
needs. They are enforced where the value enters: the CLI's option types
(``coin_env.cliargs``) and the scene validation (``coin_env.scene_parts``), and documented
in ``docs/cli.md``. Changing one here changes it everywhere.

MAX_TOSSES
    Tosses of one estimate: ``estimate --tosses`` and ``--max-tosses``, ``fit --tosses``
    (per beta), ``nickel --max-tosses`` and ``--tosses-per-beta``. 1e11 tosses are about
    two days on two cores at the kernel's measured 5e5 tosses/s (``coin-toss bench``,
    nickel at Z_d = 1e4); larger runs belong on a cluster, as separate seeded runs.
MAX_BENCH_TOSSES
    ``bench --tosses``: bench holds every launch and the outcomes of two kernels in
    memory at once (about 200 bytes per toss), so 1e7 tosses need about 2 GB.
MAX_BATCH
    Tosses per seeded batch (``--batch-size``) and per cross-entropy pilot iteration
    (``--pilot``): each is one array in memory.
MAX_BINS
    Bins of the importance sampler's proposal (``--bins``).
MAX_REPEATS
    ``bench --repeats``.
MAX_WORKERS
    Worker processes (``--workers``) on this machine or a local Dask cluster.
MAX_EVENTS
    Work budget per toss in events (``--max-events``, ``rules.max_events``); the
    default is 20 000 and a toss rarely needs more than a few hundred.
MAX_SEED
    Seeds are integers in [0, MAX_SEED] (numpy's ``SeedSequence`` takes no negative
    seeds; 2**63 - 1 keeps them exact in JSON and int64).
MAX_ABS_THETA
    The drop angle theta_d (fixed value, range ends, von Mises mean) lies in
    [-2 pi, 2 pi]: one turn either side of 0 reaches every orientation.
"""

from __future__ import annotations

import math

MAX_TOSSES = 10**11
MAX_BENCH_TOSSES = 10**7
MAX_BATCH = 10**7
MAX_BINS = 4096
MAX_REPEATS = 100
MAX_WORKERS = 64
MAX_EVENTS = 10**9
MAX_SEED = 2**63 - 1
MAX_ABS_THETA = 2 * math.pi

__all__ = ["MAX_TOSSES", "MAX_BENCH_TOSSES", "MAX_BATCH", "MAX_BINS", "MAX_REPEATS", "MAX_WORKERS",
           "MAX_EVENTS", "MAX_SEED", "MAX_ABS_THETA"]
