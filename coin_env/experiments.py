"""The simulations behind the paper's figures (Murray & Teare 1993): P_e estimates, the
(gamma, beta) grid of Fig. 5, P_e against Z_d, the theta_d basins.

Every function here returns data (frozen dataclasses of arrays, each with
``to_dict()`` for JSON); nothing here plots. The paper's measurements and the
comparisons with them (Table I, the gamma fit, the extrapolation to the nickel) are in
``coin_env.measured``. ``coin_env.figures`` draws the data, ``coin_env.report`` runs
the reproduction and ``coin_env.report_text`` writes it up.

Units are the paper's (Sec. II): g = 1, m = 1, half-diagonal of the cross
section = 1, so Z_d is a drop height in half-diagonals.

Seeding. A plain estimate ``pe_point(..., tosses, seed)`` draws theta_d ~ U[0, pi)
in batches of ``BATCH`` tosses, batch i from ``default_rng(SeedSequence(seed).spawn(...)[i])``:
the scheme of ``coin-toss estimate --tosses N --seed S``, so the command line
printed next to a number regenerates it. Experiments with many points give each
point an integer child seed, ``child_seeds(seed, n)`` (from
``SeedSequence(seed).spawn(n)``), so every point is again one ``estimate`` call.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, is_dataclass

import numpy as np

from .physics import Coin, Numerics, Outcome, run_batch
from .sampling import (BATCH, BATCH_SIZES, TossCounter, edge_sampler,  # noqa: F401 (re-exported)
                       estimate, paper_scene, scene_sampler)

#: drop height used for the reproduction (half-diagonals); see ``pe_vs_zdrop`` and the report.
Z_DROP = 1e4
#: radius of gyration used throughout the paper (Sec. IV).
K = 0.5
#: tosses per ``run_batch`` call; equals the batch size of ``coin-toss estimate``.
#: coefficient of restitution that fits the nuts (Sec. IV, Fig. 5) and the rebound measurement.
GAMMA_PAPER = 0.4
GAMMA_REBOUND = 0.76


# --- estimates ------------------------------------------------------------------------

def clopper_pearson(edges: int, tosses: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) binomial confidence interval for edges/tosses."""
    from scipy.stats import binomtest
    if tosses <= 0:
        return 0.0, 1.0
    ci = binomtest(int(edges), int(tosses)).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)


def child_seeds(seed: int, n: int) -> list[int]:
    """``n`` independent integer seeds spawned from ``SeedSequence(seed)`` (deterministic)."""
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(n)]


def _fmt(x: float) -> str:
    """Shortest decimal text that round-trips (used in command lines)."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def estimate_command(beta: float, gamma: float, z_drop: float, tosses: int, seed: int,
                     k: float = K) -> str:
    """The ``coin-toss estimate`` command line that regenerates ``pe_point(...)``."""
    cmd = (f"coin-toss estimate --beta {_fmt(beta)} --gamma {_fmt(gamma)} --z-drop {_fmt(z_drop)} "
           f"--tosses {int(tosses)} --seed {int(seed)}")
    if k != K:
        cmd += f" --k {_fmt(k)}"
    return cmd


def _delta_progress(update):
    """Adapt a ``progress(n_new)`` callable to the ``stats`` convention (tosses so far, ...)."""
    if update is None:
        return None
    done = [0]

    def progress(tosses, *_):
        update(int(tosses) - done[0])
        done[0] = int(tosses)
    return progress


@dataclass(frozen=True)
class PointEstimate:
    """P_e at one (beta, gamma, k, Z_d): counts, estimate and confidence interval."""

    beta: float
    gamma: float
    k: float
    z_drop: float
    tosses: int
    edges: int
    truncated: int
    p: float
    ci_lo: float
    ci_hi: float
    confidence: float = 0.95
    seed: int | None = None
    method: str = "fixed-n, Clopper-Pearson"
    command: str = ""

    @property
    def sigma(self) -> float:
        """Binomial standard error sqrt(p (1 - p) / n)."""
        return math.sqrt(self.p * (1.0 - self.p) / self.tosses)

    def one_in(self) -> float:
        return math.inf if self.p == 0 else 1.0 / self.p

    def to_dict(self) -> dict:
        d = asdict(self)
        d["sigma"] = self.sigma
        return d


def _point(est, counter, coin, z_drop, seed, command, method=None) -> "PointEstimate":
    lo, hi = (float(x) for x in est.ci)
    return PointEstimate(coin.beta, coin.gamma, coin.k, float(z_drop), int(est.tosses), int(est.edges),
                         counter.truncated, float(est.p_edge), lo, hi, float(est.confidence), int(seed),
                         method=method or "fixed-n, Clopper-Pearson", command=command)


def pe_point(beta: float, gamma: float, z_drop: float, tosses: int, seed: int, k: float = K,
             numerics: Numerics = Numerics(), confidence: float = 0.95, progress=None) -> PointEstimate:
    """Plain Monte Carlo P_e with theta_d ~ U[0, pi) and a Clopper-Pearson interval.

    Same draws as ``coin-toss estimate --beta B --gamma G --z-drop Z --tosses N --seed S``
    (``sampling.estimate`` with method "plain"). ``progress`` takes the number of tosses
    just done. Truncated tosses count as non-edge and are reported in ``truncated``.
    """
    coin = Coin(beta, gamma, k)
    if not float(z_drop) > 1.0:
        raise ValueError(f"z_drop must be > 1 for uniformly random theta_d, got {z_drop!r}")
    est, counter = estimate(paper_scene(coin, float(z_drop), numerics), "plain", seed=seed,
                            tosses=int(tosses), confidence=confidence, progress=_delta_progress(progress))
    return _point(est, counter, coin, z_drop, seed,
                  estimate_command(coin.beta, coin.gamma, z_drop, tosses, seed, coin.k))


def pe_sequential(beta: float, gamma: float, z_drop: float, *, seed: int, rel_precision: float = 0.1,
                  confidence: float = 0.95, max_tosses: int = 4_000_000, batch_size: int = BATCH,
                  k: float = K, numerics: Numerics = Numerics(), progress=None) -> PointEstimate:
    """P_e by the anytime-valid confidence sequence (``stats.confidence_sequence``), stopped at
    ``rel_precision`` or ``max_tosses``; the same run as ``coin-toss estimate --method sequential``."""
    coin = Coin(beta, gamma, k)
    est, counter = estimate(paper_scene(coin, float(z_drop), numerics), "sequential", seed=seed,
                            rel_precision=rel_precision, confidence=confidence, max_tosses=max_tosses,
                            batch_size=batch_size, progress=_delta_progress(progress))
    command = (f"coin-toss estimate --method sequential --beta {_fmt(coin.beta)} --gamma {_fmt(coin.gamma)} "
               f"--z-drop {_fmt(z_drop)} --rel-precision {_fmt(rel_precision)} "
               f"--confidence {_fmt(confidence)} --max-tosses {int(max_tosses)} --seed {int(seed)}"
               + (f" --k {_fmt(coin.k)}" if coin.k != K else "")
               + (f" --batch-size {int(batch_size)}" if batch_size != BATCH_SIZES["sequential"] else ""))
    return _point(est, counter, coin, z_drop, seed, command,
                  f"sequential: the {est.extra.get('cs', 'linear')} confidence sequence (docs/statistics.md), "
                  f"stopped on {est.stopped}")


# --- Fig. 5 -------------------------------------------------------------------------------

@dataclass(frozen=True)
class PeGrid:
    """P_e over a (gamma, beta) grid (Fig. 5): arrays of shape (n_gamma, n_beta)."""

    betas: np.ndarray
    gammas: np.ndarray
    z_drop: float
    tosses: int
    seed: int
    k: float
    seeds: np.ndarray
    edges: np.ndarray
    truncated: np.ndarray
    p: np.ndarray
    ci_lo: np.ndarray
    ci_hi: np.ndarray

    def point(self, i_gamma: int, i_beta: int) -> PointEstimate:
        return PointEstimate(float(self.betas[i_beta]), float(self.gammas[i_gamma]), self.k, self.z_drop,
                             self.tosses, int(self.edges[i_gamma, i_beta]),
                             int(self.truncated[i_gamma, i_beta]), float(self.p[i_gamma, i_beta]),
                             float(self.ci_lo[i_gamma, i_beta]), float(self.ci_hi[i_gamma, i_beta]),
                             seed=int(self.seeds[i_gamma, i_beta]),
                             command=estimate_command(self.betas[i_beta], self.gammas[i_gamma], self.z_drop,
                                                      self.tosses, int(self.seeds[i_gamma, i_beta]), self.k))

    def points(self) -> list[PointEstimate]:
        return [self.point(i, j) for i in range(len(self.gammas)) for j in range(len(self.betas))]

    def to_dict(self) -> dict:
        return _arrays_to_lists(self)


def _arrays_to_lists(obj) -> dict:
    out = {}
    for name in obj.__dataclass_fields__:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif is_dataclass(value) and hasattr(value, "to_dict"):
            value = value.to_dict()
        elif isinstance(value, (list, tuple)) and value and hasattr(value[0], "to_dict"):
            value = [v.to_dict() for v in value]
        out[name] = value
    return out


def _sweep(rows, cols, point, tosses, seed, k, numerics, progress):
    """``pe_point`` over a rows x cols grid; ``point(row, col) -> (beta, gamma, z_drop)``.
    Point (i, j) uses seed ``child_seeds(seed, n)[i*n_cols + j]``. Returns
    (seeds, edges, truncated, p, ci_lo, ci_hi), each of shape (n_rows, n_cols)."""
    shape = (len(rows), len(cols))
    seeds = np.array(child_seeds(seed, shape[0] * shape[1]), dtype=np.int64).reshape(shape)
    edges = np.zeros(shape, np.int64)
    trunc = np.zeros(shape, np.int64)
    lo = np.zeros(shape)
    hi = np.zeros(shape)
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            beta, gamma, z = point(r, c)
            est = pe_point(beta, gamma, z, tosses, int(seeds[i, j]), k, numerics, progress=progress)
            edges[i, j], trunc[i, j], lo[i, j], hi[i, j] = est.edges, est.truncated, est.ci_lo, est.ci_hi
    return seeds, edges, trunc, edges / int(tosses), lo, hi


def _grid(betas, gammas, z_drop, tosses, seed, k, numerics, progress):
    betas = np.asarray(betas, dtype=float).reshape(-1)
    gammas = np.asarray(gammas, dtype=float).reshape(-1)
    return (betas, gammas) + _sweep(gammas, betas, lambda g, b: (b, g, z_drop), tosses, seed, k, numerics,
                                    progress)


def pe_grid(betas, gammas, z_drop: float, tosses: int, seed: int, progress=None, k: float = K,
            numerics: Numerics = Numerics()) -> PeGrid:
    """P_e(beta; gamma) on a grid (Fig. 5); point (i, j) uses seed ``child_seeds(seed, n)[i*n_beta + j]``.

    Parameters
    ----------
    betas : (n_beta,) tip-over angles.
    gammas : (n_gamma,) coefficients of restitution.
    z_drop, tosses, seed : as in ``pe_point`` (tosses per grid point).
    progress : optional callable taking the number of tosses just done.
    """
    b, g, seeds, edges, trunc, p, lo, hi = _grid(betas, gammas, z_drop, tosses, seed, k, numerics, progress)
    return PeGrid(b, g, float(z_drop), int(tosses), int(seed), float(k), seeds, edges, trunc, p, lo, hi)


# --- P_e against the drop height -------------------------------------------------------

@dataclass(frozen=True)
class ZDropSweep:
    """P_e against Z_d for several gammas at one beta: arrays of shape (n_gamma, n_z)."""

    beta: float
    gammas: np.ndarray
    z_drops: np.ndarray
    tosses: int
    seed: int
    k: float
    seeds: np.ndarray
    edges: np.ndarray
    truncated: np.ndarray
    p: np.ndarray
    ci_lo: np.ndarray
    ci_hi: np.ndarray

    def command(self, i_gamma: int, i_z: int) -> str:
        return estimate_command(self.beta, self.gammas[i_gamma], self.z_drops[i_z], self.tosses,
                                int(self.seeds[i_gamma, i_z]), self.k)

    def drift(self, z_ref: float) -> np.ndarray:
        """z-scores (P_e(Z_d) - P_e(z_ref)) / sqrt(s1^2 + s2^2), shape (n_gamma, n_z)."""
        j = int(np.argmin(np.abs(np.log(self.z_drops / z_ref))))
        var = self.p * (1 - self.p) / self.tosses
        den = np.sqrt(var + var[:, j:j + 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            z = (self.p - self.p[:, j:j + 1]) / den
        z[:, j] = 0.0
        return np.where(np.isfinite(z), z, 0.0)

    def to_dict(self) -> dict:
        return _arrays_to_lists(self)


def pe_vs_zdrop(beta: float, gammas, z_drops, tosses: int, seed: int, progress=None, k: float = K,
                numerics: Numerics = Numerics()) -> ZDropSweep:
    """P_e at one beta for each gamma and drop height Z_d (all Z_d > 1).

    Point (i, j) uses seed ``child_seeds(seed, n)[i*n_z + j]``.
    """
    z_drops = np.asarray(z_drops, dtype=float).reshape(-1)
    gammas = np.asarray(gammas, dtype=float).reshape(-1)
    seeds, edges, trunc, p, lo, hi = _sweep(gammas, z_drops, lambda g, z: (beta, g, z), tosses, seed, k,
                                            numerics, progress)
    return ZDropSweep(float(beta), gammas, z_drops, int(tosses), int(seed), float(k), seeds, edges, trunc,
                      p, lo, hi)


# --- basins of attraction in theta_d -----------------------------------------------------

@dataclass(frozen=True)
class Basins:
    """Outcome codes (``Outcome``) on a theta_d grid over [0, pi/2] for several Z_d: (n_z, n_theta)."""

    beta: float
    gamma: float
    k: float
    z_drops: np.ndarray
    theta: np.ndarray
    outcomes: np.ndarray

    @property
    def edge_fraction(self) -> np.ndarray:
        """(n_z,) fraction of the grid landing on edge."""
        return (self.outcomes == Outcome.EDGE).mean(axis=1)

    @property
    def mean_run(self) -> np.ndarray:
        """(n_z,) mean length, in grid cells, of runs of equal outcome along theta_d.

        Large values mean resolved basins; for outcomes that are independent from
        cell to cell (basins washed out) it approaches 1 / (1 - sum_o p_o^2), about 2.
        """
        runs = []
        for row in self.outcomes:
            changes = np.count_nonzero(np.diff(row) != 0)
            runs.append(row.size / (changes + 1))
        return np.array(runs)

    def to_dict(self) -> dict:
        d = _arrays_to_lists(self)
        d.update(edge_fraction=self.edge_fraction.tolist(), mean_run=self.mean_run.tolist())
        return d


def basins(beta: float, gamma: float, z_drops=(2, 5, 20, 100, 1e3, 1e4), n_theta: int = 2000,
           k: float = K, numerics: Numerics = Numerics()) -> Basins:
    """Outcomes on the cell-centred grid theta_d = (i + 1/2) (pi/2) / n_theta for each Z_d.

    No randomness: the grid is fixed. Z_d must exceed 1 (the deepest corner).
    """
    coin = Coin(beta, gamma, k)
    z_drops = np.asarray(z_drops, dtype=float).reshape(-1)
    n_theta = int(n_theta)
    theta = (np.arange(n_theta) + 0.5) * (0.5 * math.pi / n_theta)
    out = np.empty((z_drops.size, n_theta), np.int8)
    for i, z in enumerate(z_drops):
        out[i] = run_batch(coin, theta, z, numerics=numerics).outcomes
    return Basins(coin.beta, coin.gamma, coin.k, z_drops, theta, out)
