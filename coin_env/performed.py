"""Table I as performed: the nuts dropped from 15 cm by hand, under stated launch spreads.

Sec. III: "a height of 15 cm was used. The method for dropping the objects involved placing
two or three similarly prepared nuts on a horizontal card, and manually sweeping them off
with a slowly moving stick." The model (Sec. II) needs Z_d, V_d, theta_d, omega_d; the
paper simulated Z_d large with theta_d ~ U[0, pi), V_d = omega_d = 0. Here each nut is
dropped as the experiment did, under several assumed spreads (``SPREADS``), and the model's
P_e is set against the counts of Table I, together with the maximum-likelihood gamma of the
four nuts under each spread (``stats.logistic.gamma_likelihood``, as the reproduction's gamma
fit). The preset spread (``scenes.HAND_DROP``) is justified in docs/launches.md:

- height: the card held by hand at "15 cm": the centre at U[140, 160] mm (+-1 cm);
- theta_d ~ U[0, pi): the orientation at which a nut leaves the card's edge, through the
  ensuing flight, is not controlled (as in the paper's model);
- omega_d ~ U[-1, 1] (units sqrt(g / half-diagonal), 1 = 38 rad/s = 6 rev/s for a nut):
  a nut pushed slowly over an edge pivots about it before it leaves, gaining
  omega^2 ~ 2 g d sin(phi) / (k^2 + d^2) for an overhang d and tilt phi, about 0.5-1
  in these units for d of a few mm.

Units: g = 1, half-diagonal = 1; drop heights in mm through each nut's half-diagonal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lowdrop import child_seeds, scene_point
from .scenes import HAND_DROP, Floor, Launch, Scene

NUTS = ("nut-AB", "nut-DE", "nut-GH", "nut-JKL")


def _h(lo, hi, omega=None):
    d = {"drop_height_mm": {"dist": "uniform", "lo": lo, "hi": hi}, "theta": "uniform"}
    if omega:
        d["omega_drop"] = {"dist": "uniform", "lo": -omega, "hi": omega}
    return d


#: launch spreads compared (label -> scene launch table); theta_d ~ U[0, pi) throughout
SPREADS = {
    "Z_d = 1e4 (paper's model)": {"z_drop": 1e4},
    "150 mm exactly": {"drop_height_mm": 150.0},
    "height U[145, 155] mm": _h(145.0, 155.0),
    "height U[140, 160] mm": _h(140.0, 160.0),
    "height U[130, 170] mm": _h(130.0, 170.0),
    "height U[140, 160] mm, ω_d U[-1, 1] (preset)": HAND_DROP,
    "height U[140, 160] mm, ω_d U[-2, 2]": _h(140.0, 160.0, 2.0),
}
GAMMAS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.8)


def nut_scene(name: str, launch: dict, gamma: float) -> Scene:
    s = Scene.load(name)
    return s.replace(floor=Floor(gamma=gamma), launch=Launch(**launch))


@dataclass(frozen=True)
class TablePerformed:
    """Model P_e per (spread, gamma, nut): ``edges`` (n_spread, n_gamma, n_nut) of ``tosses`` each."""

    spreads: tuple
    launches: tuple
    nuts: tuple
    nut_labels: tuple
    gammas: np.ndarray
    gamma: float                 # the gamma of the comparison table (0.4, the paper's)
    tosses: int
    seed: int
    seeds: np.ndarray
    edges: np.ndarray
    ci_lo_all: np.ndarray
    ci_hi_all: np.ndarray
    obs_edges: np.ndarray
    obs_tosses: np.ndarray

    @property
    def _ig(self) -> int:
        return int(np.argmin(np.abs(self.gammas - self.gamma)))

    @property
    def p(self) -> np.ndarray:
        """(n_spread, n_nut) model P_e at ``gamma``."""
        return self.edges[:, self._ig] / self.tosses

    @property
    def ci_lo(self):
        return self.ci_lo_all[:, self._ig]

    @property
    def ci_hi(self):
        return self.ci_hi_all[:, self._ig]

    def z_scores(self) -> np.ndarray:
        """(model - observed) / sqrt(sigma_obs^2 + sigma_model^2), (n_spread, n_nut)."""
        from .measured import z_score
        p = self.p
        return np.array([[z_score(p[s, j], np.sqrt(p[s, j] * (1 - p[s, j]) / self.tosses),
                                  int(self.obs_edges[j]), int(self.obs_tosses[j]))
                          for j in range(len(self.nuts))] for s in range(len(self.spreads))])

    def raw_profile(self, s: int, confidence: float = 0.95) -> dict:
        """The nuts' binomial log-likelihood at each grid gamma from the *unsmoothed* simulated P_e,
        its best grid gamma and the grid gammas within chi2_1(confidence)/2 of the maximum.

        At a 15 cm drop P_e is as structured in gamma as in Z_d (a narrow peak can sit between
        grid points), so the polynomial smoothing of ``gamma_likelihood`` can mislead there;
        this profile shows what the grid itself says. Monte Carlo noise is not included.
        """
        from scipy.stats import chi2
        p = np.clip(self.edges[s] / self.tosses, 1e-12, 1 - 1e-12)
        k, n = self.obs_edges, self.obs_tosses
        ll = (k * np.log(p) + (n - k) * np.log1p(-p)).sum(axis=1)
        keep = 2 * (ll.max() - ll) <= chi2.ppf(confidence, 1)
        return {"loglik": ll.tolist(), "gamma_best": float(self.gammas[int(np.argmax(ll))]),
                "gamma_set": self.gammas[keep].tolist()}

    def verdicts(self) -> list[dict]:
        """Per spread: chi^2 of the four z-scores (4 d.o.f.), its p-value, and the ML gamma."""
        from scipy.stats import chi2

        from stats.logistic import gamma_likelihood
        z = self.z_scores()
        out = []
        for s in range(len(self.spreads)):
            c2 = float(np.sum(z[s] ** 2))
            pm = self.edges[s] / self.tosses
            fit = gamma_likelihood(self.gammas, pm, self.obs_edges, self.obs_tosses,
                                   degree=min(3, self.gammas.size - 1))
            # goodness of fit at the best gamma: G^2 = 2 (l_saturated - max over the grid of the smoothed
            # log-likelihood), 3 d.o.f. (4 nuts, 1 fitted gamma); the model's Monte Carlo error is not in it
            k, n = self.obs_edges, self.obs_tosses
            q = k / n
            l_sat = float(np.sum(k * np.log(np.where(k > 0, q, 1.0)) + (n - k) * np.log(np.where(k < n, 1 - q, 1.0))))
            g2 = max(0.0, 2.0 * (l_sat - float(np.max(fit.loglik))))
            out.append({"spread": self.spreads[s], "chi2": c2, "pvalue": float(chi2.sf(c2, len(self.nuts))),
                        "gamma_hat": float(fit.gamma_hat), "gamma_ci": [float(x) for x in fit.ci],
                        "gamma_ci_open": [bool(x) for x in fit.ci_open], "g2_at_gamma_hat": g2,
                        "g2_pvalue": float(chi2.sf(g2, len(self.nuts) - 1)), "z": z[s].tolist(),
                        "raw": self.raw_profile(s)})
        return out

    def command(self, s: int, g: int, j: int) -> str:
        return f"(performed.nut_scene({self.nuts[j]!r}, SPREADS[{self.spreads[s]!r}], {self.gammas[g]:g}); " \
               f"estimate plain, tosses {self.tosses}, seed {int(self.seeds[s, g, j])})"

    def to_dict(self) -> dict:
        return {"spreads": list(self.spreads), "launches": list(self.launches), "nuts": list(self.nuts),
                "gammas": self.gammas.tolist(), "gamma": self.gamma, "tosses": self.tosses, "seed": self.seed,
                "seeds": self.seeds.tolist(), "edges": self.edges.tolist(), "ci_lo": self.ci_lo_all.tolist(),
                "ci_hi": self.ci_hi_all.tolist(), "p_at_gamma": self.p.tolist(),
                "obs_edges": self.obs_edges.tolist(), "obs_tosses": self.obs_tosses.tolist(),
                "verdicts": self.verdicts()}

    @classmethod
    def from_dict(cls, d: dict) -> "TablePerformed":
        """Inverse of ``to_dict`` (the derived fields are recomputed)."""
        from .measured import TABLE_I
        a = np.asarray
        return cls(tuple(d["spreads"]), tuple(d["launches"]), tuple(d["nuts"]), tuple(n.label for n in TABLE_I),
                   a(d["gammas"], float), float(d["gamma"]), int(d["tosses"]), int(d["seed"]),
                   a(d["seeds"], np.int64), a(d["edges"], np.int64), a(d["ci_lo"], float), a(d["ci_hi"], float),
                   a(d["obs_edges"], np.int64), a(d["obs_tosses"], np.int64))


def table_performed(spreads=None, gammas=GAMMAS, tosses: int = 30_000, seed: int = 0, gamma: float = 0.4,
                    progress=None) -> TablePerformed:
    """Simulate every nut under every spread and gamma; point (s, g, j) uses seed
    ``child_seeds(seed, n)[(s * n_gamma + g) * n_nut + j]``."""
    from .measured import TABLE_I
    spreads = dict(SPREADS if spreads is None else spreads)
    gammas = np.asarray(gammas, float).reshape(-1)
    if not np.any(np.isclose(gammas, gamma)):
        raise ValueError(f"gammas must contain gamma = {gamma:g}")
    n_s, n_g, n_n = len(spreads), gammas.size, len(NUTS)
    seeds = np.array(child_seeds(seed, n_s * n_g * n_n), dtype=np.int64).reshape(n_s, n_g, n_n)
    edges = np.zeros((n_s, n_g, n_n), np.int64)
    lo = np.zeros((n_s, n_g, n_n))
    hi = np.zeros((n_s, n_g, n_n))
    for s, launch in enumerate(spreads.values()):
        for g, gm in enumerate(gammas):
            for j, name in enumerate(NUTS):
                edges[s, g, j], _, _, lo[s, g, j], hi[s, g, j] = scene_point(
                    nut_scene(name, launch, float(gm)), tosses, seeds[s, g, j])
                if progress is not None:
                    progress(tosses)
    return TablePerformed(tuple(spreads), tuple(spreads.values()), NUTS, tuple(n.label for n in TABLE_I),
                          gammas, float(gamma), int(tosses), int(seed), seeds, edges, lo, hi,
                          np.array([n.edges for n in TABLE_I]), np.array([n.tosses for n in TABLE_I]))
