"""The coin as a sampler for ``stats``, and the estimate behind ``coin-toss estimate``.

``stats`` knows nothing about coins: it takes a Bernoulli sampler
``sampler(n, rng) -> (n,) bool`` or an indicator ``simulate(theta) -> bool``.
This module builds those from a ``Scene`` (the paper's toss is ``paper_scene``)
and runs the estimators. Every draw goes through the kernel specialised on the
scene's effects (``run_batch_fx``; for the paper's scene that is ``run_batch``).

Units: g = 1, half-diagonal = 1.
"""

from __future__ import annotations

import math
import time
from collections.abc import MutableMapping

import numpy as np

from .physics import Coin, Numerics
from .physics.simulate import run_batch_fx

#: tosses per kernel call and per seeded batch (batch i draws from SeedSequence(seed).spawn(...)[i])
BATCH = 1 << 18
METHODS = ("plain", "sequential", "inverse", "importance")
#: default draws per seeded batch: large where only the count matters, smaller where the
#: rule looks more often (inverse sampling stops inside a batch and discards the rest)
BATCH_SIZES = {"plain": BATCH, "sequential": BATCH, "inverse": 1 << 14, "importance": 1 << 16}


class TossCounter:
    """Running totals of tosses, edges and truncated tosses seen by a sampler."""

    def __init__(self):
        self.tosses = 0
        self.edges = 0
        self.truncated = 0

    def add(self, tosses: int, edges: int, truncated: int) -> None:
        self.tosses += int(tosses)
        self.edges += int(edges)
        self.truncated += int(truncated)

    def to_dict(self) -> dict:
        return {"tosses": self.tosses, "edges": self.edges, "truncated": self.truncated}

    def __repr__(self):
        return f"TossCounter({self.to_dict()})"


def _count(counter, tosses, edges, truncated):
    if counter is None:
        return
    if isinstance(counter, TossCounter):
        counter.add(tosses, edges, truncated)
    elif isinstance(counter, MutableMapping):
        for key, value in (("tosses", tosses), ("edges", edges), ("truncated", truncated)):
            counter[key] = counter.get(key, 0) + int(value)
    else:
        raise TypeError(f"counter must be a TossCounter or a mutable mapping, got {type(counter)!r}")


def paper_scene(coin: Coin, z_drop: float, numerics: Numerics = Numerics()):
    """The paper's toss as a ``Scene``: theta_d ~ U[0, pi), V_d = omega_d = 0, no extra effects."""
    from .scenes import Body, Floor, Rules, Scene
    from .scenes import Launch as SceneLaunch
    return Scene(Body(beta=coin.beta, k=coin.k), Floor(gamma=coin.gamma), SceneLaunch(z_drop=z_drop),
                 Rules(contact_tol=numerics.contact_tol, slide_tol=numerics.slide_tol,
                       max_events=numerics.max_events, max_iter=numerics.max_iter))


def _edges(scene, launch, counter, rng=None):
    """Edge landings (bool, like launch["theta"]) of the scene's tosses from the launches
    ``launch`` ({theta, z_drop, v_drop, omega_drop}: arrays or scalars, ``Scene.draw_launch``).

    A 3D scene (``scene.disc``) draws its launches with ``rng`` (theta first, as in 2D);
    without ``rng`` a planar one is dropped at theta in its vertical plane
    (``scene3d.planar_edges``) and any other takes theta as its axis variable with the
    rest of the launch from ``hash_uniforms`` (``_hashed_launches``).
    """
    theta = launch["theta"]
    if scene.disc is not None:
        from . import scene3d
        if rng is None and scene.disc.planar:
            res = scene3d.planar_edges(scene, theta)
        elif rng is None:
            res = scene3d.run_launches(scene, *_hashed_launches(scene, theta))
        else:
            res = scene3d.simulate(scene, theta.shape[0], rng)
        _count(counter, res.outcomes.shape[0], np.count_nonzero(res.edge), np.count_nonzero(res.truncated))
        return res.edge
    res = run_batch_fx(scene.coin(), theta, launch["z_drop"], launch["v_drop"], launch["omega_drop"],
                       scene.numerics(), check=False, **scene.flags())
    _count(counter, theta.shape[0], np.count_nonzero(res.edge), np.count_nonzero(res.truncated))
    return res.edge


def _fixed_launch(scene, theta):
    """Launches at the drop angles ``theta`` with the scene's fixed Z_d, V_d, omega_d."""
    la = scene.launch
    return {"theta": theta, "z_drop": scene.z_drop, "v_drop": la.v_drop, "omega_drop": la.omega_drop}


class SceneSampler:
    """A sampler ``sampler(n, rng) -> (n,) bool`` of a scene's edge landings, for ``stats``.

    The launches (theta_d, and Z_d, V_d, omega_d where the scene gives them a
    distribution) come from the scene's laws, drawn with ``rng`` in chunks of ``BATCH``
    (``Scene.draw_launch``): part of the seeded batch stream, whatever the executor. A
    truncated toss (no outcome within ``max_events``) is a ``False`` in the Bernoulli
    stream and is counted in ``counter`` (a ``TossCounter`` or a dict), with the tosses
    and edges; ``estimate`` then bounds P_e with the truncated tosses counted both ways
    (``truncation_bounds``). Picklable: an executor can
    run ``draw`` on a worker and ``fold`` the counts back in the calling process.
    """

    def __init__(self, scene, counter=None):
        self.scene = scene
        self.counter = counter

    def draw(self, n: int, rng: np.random.Generator):
        """``(out, counts)``: the edge landings of n tosses and their counts (no side effect)."""
        n = int(n)
        counts: dict = {}
        out = np.empty(n, dtype=bool)
        for start in range(0, n, BATCH):
            m = min(BATCH, n - start)
            if self.scene.disc is not None:
                out[start:start + m] = _edges(self.scene, {"theta": np.empty(m)}, counts, rng)
            else:
                out[start:start + m] = _edges(self.scene, self.scene.draw_launch(m, rng), counts)
        return out, counts

    def fold(self, counts: dict) -> None:
        """Add a batch's counts to ``counter``."""
        _count(self.counter, counts.get("tosses", 0), counts.get("edges", 0), counts.get("truncated", 0))

    def __call__(self, n: int, rng: np.random.Generator) -> np.ndarray:
        out, counts = self.draw(n, rng)
        self.fold(counts)
        return out


_GOLDEN = 0x9E3779B97F4A7C15
_MASK64 = (1 << 64) - 1


def hash_uniforms(x, k: int) -> np.ndarray:
    """(len(x), k) numbers in (0, 1), a fixed function of the float64 bits of x (SplitMix64).

    Column j is SplitMix64's output for the state bits(x) + (j + 1) * golden gamma, its top
    53 bits plus one half ulp: a full-period 64-bit mix, so distinct x give unrelated
    values and the columns are unrelated to each other. The importance sampler of a 3D
    scene draws only its axis variable x; the launch's other random numbers (the tilt,
    the azimuth, the angular-velocity spread) are these, so that ``simulate(x)`` stays
    deterministic in x, as ``stats.proposals`` requires, whatever executor runs it.
    """
    bits = np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)
    out = np.empty((bits.shape[0], k))
    for j in range(k):
        z = bits + np.uint64(((j + 1) * _GOLDEN) & _MASK64)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
        out[:, j] = ((z >> np.uint64(11)).astype(np.float64) + 0.5) * 2.0 ** -53
    return out


def importance_range(scene) -> tuple[float, float, bool]:
    """(lo, hi, folded): the importance sampler's variable x ~ U(lo, hi) for a scene.

    2D and planar 3D scenes: theta_d folded onto [0, pi/2] by the mirror theta -> pi - theta
    (it swaps heads and tails and keeps edges). Other 3D scenes: theta_d on [0, pi) (axis
    in the tilted vertical plane; no fold, since spin and the spread break the mirror) or,
    for orientation "sphere", the axis' z component n_z on [-1, 1] (uniform on the sphere).
    """
    if scene.disc is None or scene.disc.planar:
        return 0.0, 0.5 * math.pi, True
    if scene.disc.orientation == "sphere":
        return -1.0, 1.0, False
    return 0.0, math.pi, False


def _hashed_launches(scene, x):
    """(z, v, n, omega) of a non-planar 3D scene's launches with axis variable x
    (``importance_range``), the other random numbers from ``hash_uniforms(x)``: the
    launches of ``scene3d.draw_launches`` with those numbers in place of its generator's
    (columns 0-3 the azimuth or tilt and the spread, 4-6 the Z_d, V_d, omega_d laws by their
    inverse CDFs, ``Dist.quantile``)."""
    from scipy.special import ndtri

    from . import scene3d
    spec = scene.disc
    u = hash_uniforms(x, 7)
    axis = (x, 2.0 * math.pi * u[:, 0]) if spec.orientation == "sphere" else (x,)
    psi = spec.tilt * ndtri(u[:, 0]) if spec.orientation == "tilt" and spec.tilt > 0.0 else None
    spread = spec.omega_sd * ndtri(u[:, 1:4]) if spec.omega_sd > 0.0 else None
    dists = scene.launch_dists()
    laws = tuple(dists[k].quantile(u[:, 4 + j]) for j, k in enumerate(("z_drop", "v_drop", "omega_drop")))
    return scene3d._assemble(spec, x.shape[0], axis, laws, psi, spread)


class SceneIndicator:
    """``simulate(x) -> bool``: edge landings of the scene's tosses at the values x of the
    importance sampler's variable (``importance_range``).

    2D and planar 3D scenes: dropped at the angles theta = x; the target x ~ U[0, pi/2]
    has the P_e of U[0, pi) by the mirror symmetry — which needs a uniform scene with
    omega_d = 0 (checked by ``estimate``). Other 3D scenes: x is the axis variable and the
    launch's other random numbers are a fixed function of x (``hash_uniforms``), so the
    indicator is deterministic and its mean over x ~ U(lo, hi) is the scene's P_e (up to
    the hash's departure from independence, far below any sampling error: the mean over
    x runs over ~10^16 float64 values, each with its own draw). ``evaluate`` / ``fold``
    carry the counts back from a worker, as for ``SceneSampler``.
    """

    def __init__(self, scene, counter=None):
        self.scene = scene
        self.counter = counter

    def evaluate(self, theta):
        theta = np.ascontiguousarray(theta, dtype=np.float64)
        counts: dict = {}
        out = np.empty(theta.shape[0], dtype=bool)
        hashed = self.scene.disc is not None and not self.scene.disc.planar
        for start in range(0, theta.shape[0], BATCH):
            x = theta[start:start + BATCH]
            # a non-planar 3D scene derives the rest of each launch from x (``_edges``)
            out[start:start + BATCH] = _edges(self.scene, {"theta": x} if hashed else _fixed_launch(self.scene, x),
                                              counts)
        return out, counts

    fold = SceneSampler.fold

    def __call__(self, theta):
        out, counts = self.evaluate(theta)
        self.fold(counts)
        return out


scene_sampler = SceneSampler
scene_indicator = SceneIndicator


def edge_sampler(coin: Coin, z_drop: float, numerics: Numerics = Numerics(), counter=None):
    """``scene_sampler`` of the paper's toss (``paper_scene``).

    Raises
    ------
    ValueError
        If ``z_drop <= 1`` (a corner could start at or below the floor).
    """
    z_drop = float(z_drop)
    if not z_drop > 1.0:
        raise ValueError(f"z_drop must be > 1 for uniformly random theta_d, got {z_drop!r}")
    return scene_sampler(paper_scene(coin, z_drop, numerics), counter)


#: above this fraction of truncated tosses no P_e is reported (``Estimate.extra["mostly_truncated"]``)
MOSTLY_TRUNCATED = 0.5


def truncation_bounds(est, counter, cs: str = "linear"):
    """``est`` with its interval bounding P_e whatever the truncated tosses' outcomes.

    A truncated toss has no outcome; the estimators saw it as non-edge, so their interval
    is for P(edge and classified) = P_e - P(truncated edge). With u = truncated tosses,
    ``P(edge and classified) <= P_e <= P(edge and classified) + P(truncated)``, so the
    interval is [the lower end with the u tosses counted non-edge, the upper end with them
    counted edge], each end wrong with probability <= alpha/2 (the union of the two errors is
    <= alpha): the ends of the level 1 - alpha Clopper-Pearson interval (alpha/2 per side)
    for ``plain`` and ``inverse`` (for ``inverse``, whose stop
    depends on the draws, the upper end uses every truncated toss of the drawn batches,
    which only widens it), the ends of the anytime-valid CS ``cs`` at level 1 - alpha/2 for
    ``sequential`` (one martingale bounds both of its sides together). Importance
    sampling cannot attribute its weights to the truncated draws: its interval stays the
    one for P(edge and classified), flagged in ``extra["truncation"]``.

    With no truncated toss ``est`` is returned unchanged. When more than
    ``MOSTLY_TRUNCATED`` of the tosses are truncated, ``extra["mostly_truncated"]`` is True
    and the CLI prints that instead of a P_e.
    """
    import dataclasses

    from stats.cs import make_cs
    from stats.sequential import _clopper_pearson
    u = counter.truncated
    if u == 0:
        return est
    extra = dict(est.extra, truncated=u, mostly_truncated=u > MOSTLY_TRUNCATED * counter.tosses,
                 ci_truncated_as_non_edge=[float(x) for x in est.ci])
    if est.method == "importance":
        extra["truncation"] = "interval is for P(edge and not truncated) only"
        return dataclasses.replace(est, extra=extra)
    s, t = est.edges, est.tosses
    half = 1 - (1 - est.confidence) / 2
    if est.method == "sequential":
        seq = make_cs(est.extra.get("cs", cs), half, est.extra["rel_precision"])
        lo, hi = seq.interval(s, t)[0], seq.interval(min(s + u, t), t)[1]
    else:
        alpha = 1 - est.confidence        # each end is one-sided at alpha/2
        lo = _clopper_pearson(s, t, alpha)[0]
        hi = _clopper_pearson(min(s + u, t), t, alpha)[1]
    extra["truncation"] = "interval bounds P_e with the truncated tosses counted both ways"
    return dataclasses.replace(est, ci=(lo, hi), extra=extra)


def estimate(scene, method: str = "plain", *, seed: int, tosses: int | None = None,
             rel_precision: float = 0.05, confidence: float = 0.95, max_tosses: int = 10**9,
             batch_size: int | None = None, progress=None, lam: float = 0.5, bins: int = 64,
             pilot: int = 1 << 15, pilot_iterations: int = 3, executor=None, checkpoint=None,
             cs: str = "linear"):
    """P_e of a scene by one of ``METHODS``; returns ``(stats.Estimate, TossCounter)``.

    plain
        ``tosses`` draws, Clopper-Pearson interval (``stats.fixed_n``); the same draws
        as ``coin-toss estimate --tosses N --seed S``.
    sequential
        the anytime-valid confidence sequence ``cs`` (``stats.cs.CS_NAMES``; default
        ``"linear"``, tuned to ``rel_precision``), stopped at ``rel_precision``
        (``stats.confidence_sequence``).
    inverse
        inverse binomial sampling to the r edges that give ``rel_precision``
        (``stats.edges_for_precision``, ``stats.inverse_binomial``).
    importance
        a cross-entropy proposal over theta_d in [0, pi/2] fitted on a pilot
        (seed ``[seed, 1]``), as a defensive mixture with weight ``lam`` on the
        uniform, then sequential IS with the empirical-Bernstein CS (seed
        ``[seed, 2]``). ``extra`` reports the pilot's cost, and
        ``variance_reduction_per_second`` compares with plain sampling per
        CPU-second, the pilot included (plain cost measured on ``pilot`` uniform
        tosses, seed ``[seed, 3]``).

    ``executor`` (``stats.executors``) runs the seeded batches elsewhere and ``checkpoint``
    (``stats.checkpoint.Checkpoint``) records and replays them; neither changes the answer.
    ``batch_size`` defaults to ``BATCH_SIZES[method]``. ``progress(tosses, edges, p_hat, ci)``
    is called after each batch. Truncated tosses are non-edge in the Bernoulli stream; the
    counter reports them and the interval bounds P_e with them counted both ways
    (``truncation_bounds``).
    """
    from stats import sequential
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if batch_size is None:
        batch_size = BATCH_SIZES[method]
    counter = TossCounter()
    kw = {k: v for k, v in (("executor", executor), ("checkpoint", checkpoint)) if v is not None}
    if method == "plain":
        if tosses is None:
            raise ValueError("tosses is required for method 'plain'")
        est = sequential.fixed_n(scene_sampler(scene, counter), seed=seed, tosses=tosses,
                            confidence=confidence, method="beta", batch_size=batch_size,
                            progress=progress, **kw)
    elif method == "sequential":
        est = sequential.confidence_sequence(scene_sampler(scene, counter), seed=seed,
                                        rel_precision=rel_precision, confidence=confidence,
                                        max_tosses=max_tosses, batch_size=batch_size, progress=progress,
                                        cs=cs, undecided=lambda: counter.truncated, **kw)
    elif method == "inverse":
        r = sequential.edges_for_precision(rel_precision, confidence)
        est = sequential.inverse_binomial(scene_sampler(scene, counter), seed=seed, edges=r,
                                     confidence=confidence, max_tosses=max_tosses,
                                     batch_size=batch_size, progress=progress, **kw)
    else:
        est = _importance(scene, counter, seed=seed, rel_precision=rel_precision,
                          confidence=confidence, max_tosses=max_tosses, batch_size=batch_size,
                          progress=progress, lam=lam, bins=bins, pilot=pilot,
                          pilot_iterations=pilot_iterations, **kw)
    return truncation_bounds(est, counter, cs), counter


def _importance(scene, counter, *, seed, rel_precision, confidence, max_tosses, batch_size, progress,
                lam, bins, pilot, pilot_iterations, **kw):
    import dataclasses

    from stats import importance
    from .scene_parts import _PAPER_THETA
    lo, hi, folded = importance_range(scene)
    if folded and (scene.launch.theta != _PAPER_THETA or not scene.fixed_launch
                   or scene.launch.omega_drop != 0.0):
        raise ValueError("method 'importance' folds theta_d onto [0, pi/2] by the mirror symmetry; "
                         "it needs theta_d uniform on [0, pi), fixed z_drop and v_drop, and omega_drop = 0")
    if not folded and scene.disc.orientation != "sphere" and scene.launch.theta != _PAPER_THETA:
        raise ValueError("method 'importance' on a 3D scene draws the axis variable theta_d uniform "
                         "on [0, pi) (or n_z for orientation 'sphere'); it needs the paper's uniform "
                         "theta_d")
    simulate = SceneIndicator(scene, counter)
    cpu0 = time.process_time()
    proposal = importance.cross_entropy_fit(simulate, lo=lo, hi=hi, bins=bins, pilot=pilot,
                                       iterations=pilot_iterations, lam=lam, seed=[seed, 1])
    pilot_cpu = time.process_time() - cpu0
    pilot_tosses = counter.tosses
    cpu0 = time.process_time()
    plain_rng = np.random.default_rng([seed, 3])
    SceneIndicator(scene)(plain_rng.uniform(lo, hi, pilot))
    plain_cpu_per_toss = (time.process_time() - cpu0) / pilot
    est = importance.importance_sequential(simulate, proposal, seed=[seed, 2], rel_precision=rel_precision,
                                      confidence=confidence, max_tosses=max_tosses,
                                      batch_size=batch_size, progress=progress, **kw)
    # with remote workers this process's CPU time misses the workers' (extra["cpu_seconds"])
    cpu_is = est.extra["cpu_seconds"] + pilot_cpu
    per_second = None
    if est.variance_reduction is not None:
        # (variance x CPU-seconds per toss)_plain / (variance x CPU-seconds per toss)_IS, pilot included
        per_second = est.variance_reduction * plain_cpu_per_toss * est.tosses / cpu_is
    extra = dict(est.extra, pilot_tosses=pilot_tosses, pilot_cpu_seconds=pilot_cpu,
                 plain_cpu_seconds_per_toss=plain_cpu_per_toss,
                 variance_reduction_per_second=per_second, lam=lam, bins=bins)
    return dataclasses.replace(est, extra=extra)
