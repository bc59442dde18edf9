"""``coin-toss accuracy``: what accuracy costs in time.

Numerical knobs (contact tolerance, sliding threshold, work cap, Z_d) are run on
the same seeded launches as a tight reference; each setting reports its speed,
the fraction of outcomes that flip and the bias in P_e with its paired standard
error. Statistical knobs (plain, sequential, inverse, importance sampling) report
the CPU seconds needed to reach a relative precision on the nickel.

Units: g = 1, half-diagonal = 1.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from .physics import Coin, Numerics, run_batch

#: the tight reference of the numerical study
REFERENCE = Numerics(contact_tol=1e-14, slide_tol=1e-9, max_events=100_000)
#: drop height of the Z_d knob's reference
Z_REFERENCE = 1e5

KNOBS = {
    "contact_tol": (1e-6, 1e-8, 1e-10, 1e-12, 1e-13),
    "slide_tol": (1e-2, 1e-3, 1e-4, 1e-6, 1e-8),
    "max_events": (10, 20, 50, 200, 20_000),
    "z_drop": (10.0, 100.0, 1e3, 1e4, 3e4),
}


@dataclass(frozen=True)
class KnobRow:
    """One setting of one numerical knob, compared launch by launch with the reference."""

    knob: str
    value: float
    default: bool
    beta: float
    gamma: float
    z_drop: float
    tosses: int
    seconds: float              # median over repeats
    tosses_per_second: float
    flip_fraction: float        # outcomes differing from the reference (any outcome)
    edges: int
    edges_ref: int
    bias: float                 # P_e(setting) - P_e(reference), same launches
    bias_se: float              # paired SE: sqrt(discordant edge pairs) / n
    truncated: int

    def to_dict(self) -> dict:
        return asdict(self)


def _timed(coin, theta, z_drop, numerics, repeats):
    times, res = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        res = run_batch(coin, theta, z_drop, numerics=numerics, check=False)
        times.append(time.perf_counter() - t)
    return res, float(np.median(times))


def _row(knob, value, coin, z_drop, theta, res, seconds, ref):
    n = theta.shape[0]
    e, e_ref = res.edge, ref.edge
    discordant = int(np.count_nonzero(e != e_ref))
    default = value == (getattr(Numerics(), knob) if knob != "z_drop" else 1e4)
    return KnobRow(knob, float(value), bool(default), coin.beta, coin.gamma, float(z_drop), n, seconds,
                   n / seconds, float(np.mean(res.outcomes != ref.outcomes)), int(e.sum()),
                   int(e_ref.sum()), float((int(e.sum()) - int(e_ref.sum())) / n),
                   math.sqrt(discordant) / n, int(res.truncated.sum()))


def numerical_study(betas=(0.04, 0.23), gamma: float = 0.4, z_drop: float = 1e4, tosses: int = 200_000,
                    seed: int = 0, knobs: dict | None = None, repeats: int = 3,
                    progress=None) -> list[KnobRow]:
    """Speed and error of each numerical knob setting against ``REFERENCE``.

    Parameters
    ----------
    betas : coins to study (default the nickel 0.04 and the nut G,H 0.23).
    gamma, z_drop : restitution and drop height of every run except the Z_d knob.
    tosses : launches per coin (theta_d ~ U[0, pi), seeded), shared by all settings.
    knobs : {name: values}; default ``KNOBS``.
    repeats : timing repeats (the median is reported).
    progress : optional callable taking the number of tosses just run.

    Returns
    -------
    list of KnobRow
    """
    knobs = KNOBS if knobs is None else knobs
    rows = []
    for i, beta in enumerate(betas):
        coin = Coin(beta, gamma)
        theta = np.random.default_rng([seed, i]).uniform(0.0, math.pi, tosses)
        refs = {}
        for knob, values in knobs.items():
            z_ref = Z_REFERENCE if knob == "z_drop" else z_drop
            if z_ref not in refs:
                refs[z_ref] = run_batch(coin, theta, z_ref, numerics=REFERENCE, check=False)
            for value in values:
                if knob == "z_drop":
                    num, z = Numerics(), float(value)
                else:
                    num, z = Numerics(**{knob: value}), z_drop
                res, sec = _timed(coin, theta, z, num, repeats)
                rows.append(_row(knob, value, coin, z, theta, res, sec, refs[z_ref]))
                if progress is not None:
                    progress(tosses * repeats)
    return rows
