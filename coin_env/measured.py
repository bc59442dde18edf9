"""The measurements the model is compared with, and the comparisons (Murray & Teare 1993).

The data: Tables I and II's brass nuts (``TABLE_I``), the British pound and the American
nickel of Sec. IV (``POUND``, ``NICKEL``). The comparisons: Table I against the model
(``table1_comparison``), the maximum-likelihood gamma of the nuts (``gamma_fit``) and the
logistic extrapolation of P_e(beta) from thick coins to the nickel
(``glm_extrapolation``). Like ``experiments`` (whose estimates they run), every function
returns data (frozen dataclasses with ``to_dict()``); nothing here plots.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from .experiments import (GAMMA_PAPER, K, Z_DROP, PeGrid, PointEstimate, _arrays_to_lists, _grid,
                          child_seeds, clopper_pearson, estimate_command, pe_grid, pe_point)
from .physics import Numerics

# --- the paper's data ------------------------------------------------------------------

@dataclass(frozen=True)
class Nut:
    """One row of Tables I and II: brass nut dimensions (mm), counts, angles (rad).

    ``beta`` is the value the paper used: the tip-over angle where it was
    measured (G,H; J,K,L), otherwise the aspect angle arctan(s1/s2) (A,B; D,E).
    """

    label: str
    s2: float
    s2_err: float
    s1: float
    s1_err: float
    tosses: int
    edges: int
    p_paper: float
    aspect: float
    aspect_err: float
    tipover: float | None = None
    tipover_err: float | None = None

    @property
    def beta(self) -> float:
        return self.tipover if self.tipover is not None else self.aspect

    @property
    def beta_err(self) -> float:
        return self.tipover_err if self.tipover is not None else self.aspect_err

    @property
    def beta_source(self) -> str:
        return "tip-over" if self.tipover is not None else "aspect"

    @property
    def p_obs(self) -> float:
        return self.edges / self.tosses

    @property
    def sigma_obs(self) -> float:
        """Binomial standard error sqrt(p (1 - p) / n) of the observed frequency."""
        p = self.p_obs
        return math.sqrt(p * (1.0 - p) / self.tosses)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(beta=self.beta, beta_err=self.beta_err, beta_source=self.beta_source,
                 p_obs=self.p_obs, sigma_obs=self.sigma_obs)
        return d


#: Tables I and II (dimensions in mm, angles in rad).
TABLE_I: tuple[Nut, ...] = (
    Nut("A,B", 12.55, 0.02, 5.76, 0.02, 373, 44, 0.118, 0.430, 0.002),
    Nut("D,E", 12.52, 0.01, 4.63, 0.05, 810, 51, 0.063, 0.354, 0.004),
    Nut("G,H", 12.55, 0.02, 3.51, 0.04, 739, 17, 0.023, 0.273, 0.003, 0.23, 0.02),
    Nut("J,K,L", 12.52, 0.02, 2.93, 0.04, 1500, 20, 0.013, 0.230, 0.003, 0.19, 0.02),
)


@dataclass(frozen=True)
class RealCoin:
    """A real coin of Sec. IV: its beta, the paper's observation (if any) and its model claim."""

    name: str
    beta: float
    claimed_p: float
    claim_text: str
    tosses: int | None = None
    edges: int | None = None
    notes: str = ""

    @property
    def p_obs(self) -> float | None:
        return None if not self.tosses else self.edges / self.tosses

    @property
    def sigma_obs(self) -> float | None:
        p = self.p_obs
        return None if p is None else math.sqrt(p * (1.0 - p) / self.tosses)

    def to_dict(self) -> dict:
        d = asdict(self)
        d.update(p_obs=self.p_obs, sigma_obs=self.sigma_obs)
        return d


POUND = RealCoin("British one-pound coin", 0.14, 5.5 / 1000, "5.5 landings on edge in 1000 tosses",
                 tosses=1000, edges=6, notes="beta measured as 0.14; 6 edges observed in 1000 tosses")
NICKEL = RealCoin("American nickel", 0.04, 1.0 / 6000, "1 in 6000 tosses",
                  notes="diameter 21.25 mm, rim thickness 1.96 mm (aspect angle 0.092); tip-over "
                        "0.037 (head up) and 0.051 (head down); beta = 0.04 chosen as representative; "
                        "never tested experimentally")


# --- Table I against the model ------------------------------------------------------------

def z_score(p_model: float, sigma_model: float, edges: int, tosses: int) -> float:
    """(model - observed) / sqrt(sigma_obs^2 + sigma_model^2), sigma_obs = sqrt(p(1-p)/n)."""
    p_obs = edges / tosses
    s2 = p_obs * (1 - p_obs) / tosses + sigma_model ** 2
    return (p_model - p_obs) / math.sqrt(s2) if s2 > 0 else 0.0


@dataclass(frozen=True)
class NutComparison:
    """One nut: the paper's counts against the model at gamma (and at the ML gamma)."""

    nut: Nut
    model: PointEstimate
    z: float
    model_ml: PointEstimate | None = None
    z_ml: float | None = None

    def to_dict(self) -> dict:
        return {"nut": self.nut.to_dict(), "model": self.model.to_dict(), "z": self.z,
                "model_ml": None if self.model_ml is None else self.model_ml.to_dict(), "z_ml": self.z_ml}


@dataclass(frozen=True)
class Table1:
    """Table I side by side with the model; ``chi2`` sums the squared z-scores (4 d.o.f.)."""

    gamma: float
    gamma_ml: float | None
    z_drop: float
    rows: tuple[NutComparison, ...]

    @property
    def chi2(self) -> float:
        return float(sum(r.z ** 2 for r in self.rows))

    @property
    def chi2_ml(self) -> float | None:
        if self.gamma_ml is None:
            return None
        return float(sum(r.z_ml ** 2 for r in self.rows))

    def to_dict(self) -> dict:
        return {"gamma": self.gamma, "gamma_ml": self.gamma_ml, "z_drop": self.z_drop,
                "rows": [r.to_dict() for r in self.rows], "chi2": self.chi2, "chi2_ml": self.chi2_ml}


def table1_comparison(gamma_ml: float | None = None, *, z_drop: float = Z_DROP, tosses: int = 200_000,
                      seed: int = 0, gamma: float = GAMMA_PAPER, nuts: Sequence[Nut] = TABLE_I,
                      models: Sequence[PointEstimate] | None = None,
                      models_ml: Sequence[PointEstimate] | None = None, k: float = K,
                      numerics: Numerics = Numerics(), progress=None) -> Table1:
    """Each nut's k/n against the model P_e at ``gamma`` (and at ``gamma_ml`` if given).

    Model estimates are simulated with ``pe_point`` (nut i at gamma uses
    ``child_seeds(seed, 2 n)[i]``, at gamma_ml ``[n + i]``) unless passed in
    ``models`` / ``models_ml`` (one per nut, e.g. from ``gamma_fit``).
    z = (P_model - P_obs) / sqrt(sigma_obs^2 + sigma_model^2).
    """
    nuts = tuple(nuts)
    seeds = child_seeds(seed, 2 * len(nuts))
    if models is None:
        models = [pe_point(n.beta, gamma, z_drop, tosses, seeds[i], k, numerics, progress=progress)
                  for i, n in enumerate(nuts)]
    if gamma_ml is not None and models_ml is None:
        models_ml = [pe_point(n.beta, gamma_ml, z_drop, tosses, seeds[len(nuts) + i], k, numerics,
                              progress=progress) for i, n in enumerate(nuts)]
    rows = []
    for i, nut in enumerate(nuts):
        m = models[i]
        z = z_score(m.p, m.sigma, nut.edges, nut.tosses)
        mm = zm = None
        if models_ml is not None:
            mm = models_ml[i]
            zm = z_score(mm.p, mm.sigma, nut.edges, nut.tosses)
        rows.append(NutComparison(nut, m, z, mm, zm))
    return Table1(float(gamma), None if gamma_ml is None else float(gamma_ml), float(z_drop), tuple(rows))


# --- maximum-likelihood gamma from the nuts ------------------------------------------------

@dataclass(frozen=True)
class GammaFitResult:
    """Simulated P_e(beta_i; gamma) for the nuts over a gamma grid and the ML gamma.

    ``p_model`` and ``sim_edges`` have shape (n_gamma, n_nuts); ``loglik`` is
    the binomial log-likelihood of the nuts' counts per grid gamma; ``fit`` is
    the ``stats.logistic.gamma_likelihood`` result as a dict (or the fallback's).
    """

    gamma_grid: np.ndarray
    betas: np.ndarray
    edges: np.ndarray
    tosses: np.ndarray
    z_drop: float
    sim_tosses: int
    seed: int
    seeds: np.ndarray
    sim_edges: np.ndarray
    p_model: np.ndarray
    loglik: np.ndarray
    gamma_ml: float
    gamma_lo: float
    gamma_hi: float
    method: str
    fit: dict = field(default_factory=dict)

    def model_estimates(self, i_gamma: int) -> list[PointEstimate]:
        """The grid's simulations at gamma_grid[i_gamma] as PointEstimates, one per nut."""
        out = []
        for j, b in enumerate(self.betas):
            e = int(self.sim_edges[i_gamma, j])
            lo, hi = clopper_pearson(e, self.sim_tosses)
            s = int(self.seeds[i_gamma, j])
            out.append(PointEstimate(float(b), float(self.gamma_grid[i_gamma]), K, self.z_drop, self.sim_tosses,
                                     e, 0, e / self.sim_tosses, lo, hi, seed=s,
                                     command=estimate_command(b, self.gamma_grid[i_gamma], self.z_drop,
                                                              self.sim_tosses, s)))
        return out

    def to_dict(self) -> dict:
        return _arrays_to_lists(self)


def _loglik(p_model, edges, tosses):
    p = np.clip(p_model, 1e-12, 1 - 1e-12)
    return (edges * np.log(p) + (tosses - edges) * np.log1p(-p)).sum(axis=-1)


def gamma_fit(gamma_grid, z_drop: float, tosses: int, seed: int, nuts: Sequence[Nut] = TABLE_I,
              k: float = K, numerics: Numerics = Numerics(), progress=None) -> GammaFitResult:
    """Simulate P_e(beta_i; gamma) for the nuts over ``gamma_grid`` and fit gamma by maximum likelihood.

    The fit is ``stats.gamma_likelihood`` (profile likelihood with the simulated logit
    P_e smoothed by a polynomial in gamma). Grid point (i, j)
    (gamma i, nut j) uses seed ``child_seeds(seed, n)[i*n_nuts + j]``.
    """
    nuts = tuple(nuts)
    betas = np.array([n.beta for n in nuts])
    edges = np.array([n.edges for n in nuts])
    n_obs = np.array([n.tosses for n in nuts])
    grid = np.asarray(gamma_grid, float).reshape(-1)
    _, _, seeds, sim_edges, _, p_model, _, _ = _grid(betas, grid, z_drop, tosses, seed, k, numerics, progress)
    ll = _loglik(p_model, edges, n_obs)
    from stats.logistic import gamma_likelihood
    # logit P_e smoothed by a polynomial in gamma (cubic, or lower on a short grid)
    fit = gamma_likelihood(grid, p_model, edges, n_obs, degree=min(3, grid.size - 1))
    ml, (lo, hi) = float(fit.gamma_hat), (float(x) for x in fit.ci)
    d = {"gamma_hat": ml, "ci": [lo, hi], "ci_open": list(fit.ci_open),
         "loglik_smooth": fit.loglik.tolist(), "confidence": fit.confidence}
    method = "stats.gamma_likelihood (profile likelihood, logit P_e smoothed in gamma)"
    return GammaFitResult(grid, betas, edges, n_obs, float(z_drop), int(tosses), int(seed), seeds, sim_edges,
                          p_model, ll, ml, lo, hi, method, d)


# --- logistic extrapolation of P_e(beta) ------------------------------------------------

#: thick coins whose P_e is cheap to simulate precisely; the fit extrapolates from them
THICK_BETAS = (0.1, 0.14, 0.19, 0.23, 0.3, 0.354, 0.43)


@dataclass(frozen=True)
class GlmExtrapolation:
    """Binomial GLM fits of simulated edge counts against beta (one gamma), and their
    predictions at ``targets`` (the nickel 0.04 and the pound 0.14 by default)."""

    grid: PeGrid
    fits: list            # stats.GlmFit, sorted by AIC
    targets: tuple
    rows: list            # per target: stats.extrapolate rows (model, aic, deviance, converged, p, lo, hi)

    def best(self, target: float) -> dict:
        """The lowest-AIC converged model's prediction at ``target``."""
        rows = self.rows[self.targets.index(target)]
        return next((r for r in rows if r["converged"]), rows[0])

    def to_dict(self) -> dict:
        return {"grid": self.grid.to_dict(), "targets": list(self.targets), "rows": self.rows,
                "fits": [{"model": f.name, "params": f.params.tolist(), "bse": f.bse.tolist(),
                          "aic": f.aic, **f.gof(),
                          "converged": f.converged, "warnings": list(f.warnings)} for f in self.fits]}


def glm_extrapolation(betas=THICK_BETAS, gamma: float = GAMMA_PAPER, z_drop: float = Z_DROP,
                      tosses: int = 200_000, seed: int = 0, targets=(0.04, 0.14), k: float = K,
                      numerics: Numerics = Numerics(), progress=None) -> GlmExtrapolation:
    """Simulate P_e on ``betas`` (``pe_grid``), fit every (covariate, link) binomial GLM
    (``stats.fit_all``: beta or log beta, logit or cloglog) and predict at ``targets``."""
    from stats import logistic
    grid = pe_grid(betas, [gamma], z_drop, tosses, seed, progress=progress, k=k, numerics=numerics)
    n = np.full(grid.betas.shape, grid.tosses)
    fits = logistic.fit_all(grid.betas, grid.edges[0], n)
    targets = tuple(float(t) for t in targets)
    return GlmExtrapolation(grid, fits, targets, [logistic.extrapolate(fits, t) for t in targets])
