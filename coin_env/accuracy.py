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
    seconds: float              # median over repeats, CPU seconds (all threads)
    tosses_per_second: float    # per CPU second
    flip_fraction: float        # outcomes differing from the reference (any outcome)
    edges: int
    edges_ref: int
    bias: float                 # P_e(setting) - P_e(reference), same launches
    bias_se: float              # paired SE: sqrt(discordant edge pairs) / n
    truncated: int

    def to_dict(self) -> dict:
        return asdict(self)


def _timed(coin, theta, z_drop, numerics, repeats):
    """Result and median CPU seconds (all threads of this process) over ``repeats`` runs.

    CPU time, not wall time: on a shared machine other processes' load stretches the
    wall clock by a varying factor but leaves the CPU time of the work nearly alone."""
    times, res = [], None
    for _ in range(repeats):
        t = time.process_time()
        res = run_batch(coin, theta, z_drop, numerics=numerics, check=False)
        times.append(time.process_time() - t)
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


# --- statistical knobs ----------------------------------------------------------------

PRECISIONS = (0.2, 0.1, 0.05, 0.02)
#: the sequential rule looks after every batch: 2^16 nickel tosses (~13 edges) keep the
#: overshoot past a loose target small
STUDY_BATCH = {"sequential": 1 << 16}


@dataclass(frozen=True)
class MethodRow:
    """One estimator run to a target relative precision on one scene."""

    method: str
    target: float               # requested relative half-width
    achieved: float             # (hi - lo) / (2 p) of the reported interval
    p_edge: float
    ci: tuple
    tosses: int                 # tosses the estimate uses
    simulated: int              # tosses simulated (pilot and discarded batch tails included)
    cpu_seconds: float          # process CPU time (all threads)
    wall_seconds: float
    measured: bool              # False: plain's oracle n, priced at the measured cost per toss

    def to_dict(self) -> dict:
        d = asdict(self)
        d["ci"] = list(self.ci)
        return d


def statistical_study(scene, precisions=PRECISIONS, methods=("plain", "sequential", "inverse", "importance"),
                      seed: int = 0, max_cpu_seconds: float = 600.0, progress=None) -> list[MethodRow]:
    """CPU seconds each estimator needs to reach each relative precision on ``scene``.

    ``sequential``, ``inverse`` and ``importance`` run to the target with their own
    (valid) stopping rules. ``plain`` cannot stop at a precision without knowing p: its
    row is the fixed n = z^2 (1 - p)/(p c^2) an oracle would choose, with p from the
    longest valid run, priced at the CPU cost per toss measured on plain runs (marked
    ``measured=False``); one plain run of that n is measured at the loosest target.
    Targets whose predicted cost exceeds ``max_cpu_seconds`` are skipped.
    """
    from scipy.stats import norm

    from .sampling import estimate
    rows: list[MethodRow] = []
    cost = {}                                   # method -> CPU seconds per unit 1/c^2
    for method in methods:
        if method == "plain":
            continue
        for c in sorted(precisions, reverse=True):
            if method in cost and cost[method] / c ** 2 > max_cpu_seconds:
                continue
            cpu, wall = time.process_time(), time.perf_counter()
            est, counter = estimate(scene, method, seed=seed, rel_precision=c,
                                    batch_size=STUDY_BATCH.get(method))
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
            cost[method] = cpu * c ** 2
            rows.append(MethodRow(method, c, est.rel_half_width, est.p_edge, tuple(est.ci), est.tosses,
                                  counter.tosses, cpu, wall, True))
            if progress is not None:
                progress(counter.tosses)
    if "plain" in methods:
        ref = max((r for r in rows if r.method != "importance"), key=lambda r: r.tosses, default=None)
        p = ref.p_edge if ref is not None else None
        if p:
            z = float(norm.ppf(0.975))
            n0 = int(math.ceil(z * z * (1 - p) / (p * max(precisions) ** 2)))
            cpu, wall = time.process_time(), time.perf_counter()
            est, counter = estimate(scene, "plain", seed=seed, tosses=n0)
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
            per_toss = cpu / n0
            for c in sorted(precisions, reverse=True):
                n = int(math.ceil(z * z * (1 - p) / (p * c * c)))
                if c == max(precisions):
                    rows.append(MethodRow("plain", c, est.rel_half_width, est.p_edge, tuple(est.ci), n0, n0,
                                          cpu, wall, True))
                else:
                    rows.append(MethodRow("plain", c, c, p, (math.nan, math.nan), n, n, per_toss * n,
                                          math.nan, False))
    return rows


# --- the study, its table and its plot ------------------------------------------------

@dataclass(frozen=True)
class AccuracyStudy:
    """``numerical`` at the paper's Z_d (bias) and at a physical Z_d (flips), and ``statistical``."""

    numerical: list
    numerical_low_z: list
    statistical: list
    z_drop: float
    z_low: float
    tosses: int
    seed: int

    def to_dict(self) -> dict:
        return {"z_drop": self.z_drop, "z_low": self.z_low, "tosses": self.tosses, "seed": self.seed,
                "numerical": [r.to_dict() for r in self.numerical],
                "numerical_low_z": [r.to_dict() for r in self.numerical_low_z],
                "statistical": [r.to_dict() for r in self.statistical]}


def accuracy_study(quick: bool = True, seed: int = 0, progress=None) -> AccuracyStudy:
    """The whole ``coin-toss accuracy`` study (``quick``: a few minutes on 2 cores)."""
    from .experiments import paper_scene
    from .measured import NICKEL
    tosses = 200_000 if quick else 1_000_000
    z_low = 20.0
    num = numerical_study(tosses=tosses, seed=seed, progress=progress)
    low_knobs = {k: v for k, v in KNOBS.items() if k != "z_drop"}
    low = numerical_study(z_drop=z_low, tosses=tosses, seed=seed, knobs=low_knobs, progress=progress)
    scene = paper_scene(Coin(NICKEL.beta, 0.4), 1e4)
    stat = statistical_study(scene, precisions=PRECISIONS, seed=seed,
                             max_cpu_seconds=120.0 if quick else 3600.0, progress=progress)
    return AccuracyStudy(num, low, stat, 1e4, z_low, tosses, seed)


def render_markdown(study: AccuracyStudy, command: str) -> str:
    """The study's tables as Markdown (with the command that regenerates them)."""
    out = [f"Regenerate: `{command}`. Numerical knobs: the same seeded launches as a tight reference "
           f"(contact_tol 1e-14, slide_tol 1e-9, max_events 1e5; Z_d knob: Z_d = {Z_REFERENCE:g}); "
           f"{study.tosses:,} launches per coin; speeds are tosses per CPU second (the CPU time of all threads, which other load on a shared machine leaves nearly alone), medians of 3 runs.", ""]
    for title, rows in ((f"Z_d = {study.z_drop:g}: bias in P_e (the chaotic regime: a flip here is a "
                         "decorrelated outcome, not an error)", study.numerical),
                        (f"Z_d = {study.z_low:g} (a physical drop): flips measure numerical error",
                         study.numerical_low_z)):
        out += [f"**{title}**", "",
                "| knob | value | β | tosses per CPU s | flipped | P_e − P_e,ref (± paired SE) | truncated |",
                "|---|---|---|---|---|---|---|"]
        for r in rows:
            mark = " (default)" if r.default else ""
            out.append(f"| {r.knob} | {r.value:g}{mark} | {r.beta:g} | {r.tosses_per_second:,.0f} | "
                       f"{r.flip_fraction:.2%} | {r.bias:+.2e} ± {r.bias_se:.1e} | {r.truncated} |")
        out.append("")
    out += ["**Statistical knobs** (nickel, β = 0.04, γ = 0.4, Z_d = 10⁴): CPU seconds (all threads) to a "
            "relative half-width of the 95 % interval.", "",
            "| method | target | achieved | P_e | tosses used | tosses simulated | CPU s |", "|---|---|---|---|---|---|---|"]
    for r in study.statistical:
        note = "" if r.measured else " (oracle n, priced)"
        out.append(f"| {r.method}{note} | {r.target:.0%} | {r.achieved:.1%} | {r.p_edge:.3g} | {r.tosses:,} | "
                   f"{r.simulated:,} | {r.cpu_seconds:.1f} |")
    return "\n".join(out) + "\n"
