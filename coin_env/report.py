"""``coin-toss reproduce``: regenerate the paper's figures and numbers into a directory.

``reproduce(out_dir)`` runs the experiments of ``coin_env.experiments`` and
``coin_env.measured``, draws them with ``coin_env.figures`` and writes PNGs,
``report.md`` (``coin_env.report_text``: every number with the command line that
regenerates it) and ``results.json``.

Units are the paper's: g = 1, half-diagonal = 1 (Z_d in half-diagonals).

Determinism: every simulation is seeded from ``seed`` through
``experiments.child_seeds``; no choice depends on the wall clock, so the same
seed and budget give the same numbers and the same ``report.md`` but for its
last section, the provenance (version, git commit, kernel fingerprint, dates,
command), which ``results.json`` carries too. Timings are returned in
``ReproductionReport.seconds`` only.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import experiments as ex
from . import measured as ms
from . import figures, launch_report
from .report_text import render_markdown
from .physics import Coin, Launch, Numerics, trajectory

FIG3_COIN = Coin(0.4, 0.8, 0.5)
FIG3_LAUNCH = Launch(4.0, 1.489)


@dataclass(frozen=True)
class Budget:
    """How much to simulate. ``QUICK`` (~3 min on 2 cores) and ``FULL`` are the presets."""

    fig5_betas: tuple = (0.06, 0.1, 0.15, 0.2, 0.3, 0.43, 0.6, math.pi / 4)
    fig5_gammas: tuple = (0.4, 0.6, 0.8)
    fig5_tosses: int = 100_000
    gamma_grid: tuple = (0.2, 0.3, 0.4, 0.5, 0.6, 0.8)
    nut_tosses: int = 150_000
    pound_tosses: int = 1_000_000
    nickel_rel_precision: float = 0.1
    nickel_max_tosses: int = 10_000_000
    nickel_batch: int = 1 << 18
    glm_tosses: int = 100_000
    zdrop_beta: float = 0.23
    zdrop_gammas: tuple = (0.4, 0.6, 0.8)
    zdrop_list: tuple = (2, 5, 10, 22, 50, 100, 300, 1e3, 3e3, 1e4, 3e4)
    zdrop_tosses: int = 50_000
    basin_beta: float = 0.23
    basin_gamma: float = 0.4
    basin_z: tuple = (2, 5, 14, 22, 100, 1e3, 1e4)
    basin_n_theta: int = 3000
    launches: launch_report.LaunchBudget = launch_report.QUICK   # docs/launches.md

    def planned_tosses(self) -> int:
        """Upper bound of the tosses ``reproduce`` runs (for the progress bar)."""
        return (len(self.fig5_betas) * len(self.fig5_gammas) * self.fig5_tosses
                + (len(self.gamma_grid) + 1) * len(ms.TABLE_I) * self.nut_tosses
                + self.pound_tosses + self.nickel_max_tosses + len(ms.THICK_BETAS) * self.glm_tosses
                + len(self.zdrop_gammas) * len(self.zdrop_list) * self.zdrop_tosses
                + len(self.basin_z) * self.basin_n_theta + self.launches.planned_tosses())


QUICK = Budget()
FULL = Budget(fig5_betas=(0.04, 0.06, 0.08, 0.1, 0.12, 0.15, 0.19, 0.23, 0.27, 0.3, 0.35, 0.43, 0.5, 0.6, 0.7,
                          math.pi / 4),
              fig5_tosses=2_000_000, gamma_grid=(0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 0.8),
              nut_tosses=2_000_000, pound_tosses=10_000_000, nickel_rel_precision=0.03,
              nickel_max_tosses=100_000_000, nickel_batch=1 << 20, glm_tosses=2_000_000, zdrop_tosses=1_000_000,
              basin_n_theta=20_000, launches=launch_report.FULL)


@dataclass
class ReproductionReport:
    """Everything ``reproduce`` computed, the files it wrote and the time each part took."""

    out_dir: str
    quick: bool
    seed: int
    z_drop: float
    budget: Budget
    grid: ex.PeGrid
    gamma_fit: ms.GammaFitResult
    table1: ms.Table1
    pound: ex.PointEstimate
    nickel: ex.PointEstimate
    glm: ms.GlmExtrapolation
    zdrop: ex.ZDropSweep
    basins: ex.Basins
    fig3: dict
    files: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)
    launches: launch_report.LaunchResults | None = None
    provenance: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"out_dir": self.out_dir, "quick": self.quick, "seed": self.seed, "z_drop": self.z_drop,
                "budget": asdict(self.budget), "grid": self.grid.to_dict(), "gamma_fit": self.gamma_fit.to_dict(),
                "table1": self.table1.to_dict(), "pound": self.pound.to_dict(), "nickel": self.nickel.to_dict(),
                "glm": self.glm.to_dict(),
                "zdrop": self.zdrop.to_dict(), "basins": self.basins.to_dict(), "fig3": self.fig3,
                "files": self.files, "seconds": self.seconds,
                "launches": None if self.launches is None else self.launches.to_dict(),
                "provenance": self.provenance}


def _bar(progress: bool, total: int):
    if not progress:
        return None, None
    from tqdm import tqdm
    bar = tqdm(total=total, desc="reproduce", unit="toss", unit_scale=True, file=sys.stderr)
    return bar, bar.update


def reproduce(out_dir, *, quick: bool = True, seed: int = 0, progress: bool = False,
              budget: Budget | None = None, z_drop: float = ex.Z_DROP,
              numerics: Numerics = Numerics(), command: str | None = None) -> ReproductionReport:
    """Regenerate Figs. 3 and 5, Table I against the model, the pound and the nickel.

    Parameters
    ----------
    out_dir : directory for ``fig3.png``, ``fig5.png``, ``basins.png``,
        ``pe_vs_zdrop.png``, ``report.md`` and ``results.json`` (created if needed).
    quick : the ``QUICK`` budget (about 3 minutes on 2 cores) or ``FULL``.
    seed : master seed; every simulation's seed is derived from it.
    progress : show a tqdm bar on stderr.
    budget : overrides the preset (used by the tests with tiny sizes).
    z_drop : drop height of all P_e estimates except the Z_d sweep.
    command : the command line recorded in the provenance (default: the ``coin-toss
        reproduce`` line that regenerates this run).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    b = budget if budget is not None else (QUICK if quick else FULL)
    s_fig5, s_gamma, s_table, s_pound, s_nickel, s_zdrop, s_glm = ex.child_seeds(seed, 7)
    bar, update = _bar(progress, b.planned_tosses())
    seconds = {}
    t_all = time.perf_counter()
    started = _dt.datetime.now(_dt.timezone.utc)

    def timed(name, fn, *args, **kwargs):
        t = time.perf_counter()
        value = fn(*args, **kwargs)
        seconds[name] = time.perf_counter() - t
        return value

    try:
        tr = timed("fig3", trajectory, FIG3_COIN, FIG3_LAUNCH, numerics)
        grid = timed("fig5", ex.pe_grid, b.fig5_betas, b.fig5_gammas, z_drop, b.fig5_tosses, s_fig5,
                     progress=update, numerics=numerics)
        gfit = timed("gamma_fit", ms.gamma_fit, b.gamma_grid, z_drop, b.nut_tosses, s_gamma, numerics=numerics,
                     progress=update)
        i04 = int(np.argmin(np.abs(gfit.gamma_grid - ex.GAMMA_PAPER)))
        at_04 = gfit.model_estimates(i04) if abs(gfit.gamma_grid[i04] - ex.GAMMA_PAPER) < 1e-12 else None
        gamma_ml = round(gfit.gamma_ml, 3)
        table = timed("table1", ms.table1_comparison, gamma_ml, z_drop=z_drop, tosses=b.nut_tosses, seed=s_table,
                      models=at_04, numerics=numerics, progress=update)
        pound = timed("pound", ex.pe_point, ms.POUND.beta, ex.GAMMA_PAPER, z_drop, b.pound_tosses, s_pound,
                      numerics=numerics, progress=update)
        nickel = timed("nickel", ex.pe_sequential, ms.NICKEL.beta, ex.GAMMA_PAPER, z_drop, seed=s_nickel,
                       rel_precision=b.nickel_rel_precision, max_tosses=b.nickel_max_tosses,
                       batch_size=b.nickel_batch, numerics=numerics, progress=update)
        glm = timed("glm", ms.glm_extrapolation, ms.THICK_BETAS, ex.GAMMA_PAPER, z_drop, b.glm_tosses, s_glm,
                    targets=(ms.NICKEL.beta, ms.POUND.beta), numerics=numerics, progress=update)
        zdrop = timed("zdrop", ex.pe_vs_zdrop, b.zdrop_beta, b.zdrop_gammas, b.zdrop_list, b.zdrop_tosses,
                      s_zdrop, progress=update, numerics=numerics)
        bas = timed("basins", ex.basins, b.basin_beta, b.basin_gamma, b.basin_z, b.basin_n_theta,
                    numerics=numerics)
        if update is not None:
            update(len(b.basin_z) * b.basin_n_theta)
        # child 7 of the same SeedSequence: the seven seeds above are unchanged
        launches = timed("launches", launch_report.run, b.launches, ex.child_seeds(seed, 8)[7], progress=update)
    finally:
        if bar is not None:
            bar.close()

    t = time.perf_counter()
    files = {}
    marks = {"nut drop 15 cm": 22.0, "nickel drop 15 cm": 14.0}
    for name, fig in (("fig3", figures.plot_fig3(tr)),
                      ("fig5", figures.plot_fig5(grid, ms.TABLE_I, pound, nickel, ms.POUND, ms.NICKEL)),
                      ("basins", figures.plot_basins(bas)),
                      ("pe_vs_zdrop", figures.plot_pe_vs_zdrop(zdrop, z_drop, marks)),
                      ("glm", figures.plot_glm(glm, {"nickel, direct (sequential CS)":
                                                     (nickel.beta, nickel.p, nickel.ci_lo, nickel.ci_hi),
                                                     "pound, direct": (pound.beta, pound.p, pound.ci_lo,
                                                                       pound.ci_hi)}))):
        path = out / f"{name}.png"
        fig.savefig(path, dpi=130)
        files[name] = path.name
    files.update(launch_report.write_figures(launches, out))
    seconds["figures"] = time.perf_counter() - t

    fig3 = tr.summary()
    fig3.update(beta=FIG3_COIN.beta, gamma=FIG3_COIN.gamma, k=FIG3_COIN.k, z_drop=FIG3_LAUNCH.z_drop,
                theta_drop=FIG3_LAUNCH.theta_drop)
    rep = ReproductionReport(str(out), budget is None and quick, int(seed), float(z_drop), b, grid, gfit, table,
                             pound, nickel, glm, zdrop, bas, fig3, files, seconds, launches)
    rep.provenance = _provenance(rep, budget is not None, started, command)
    text = render_markdown(rep, custom_budget=budget is not None)
    (out / "report.md").write_text(text)
    files["report"] = "report.md"
    (out / "results.json").write_text(json.dumps(rep.to_dict(), indent=1, default=_json_default))
    files["results"] = "results.json"
    seconds["total"] = time.perf_counter() - t_all
    return rep


def _provenance(rep: ReproductionReport, custom_budget: bool, started, command: str | None) -> dict:
    """``coin_env.provenance.provenance`` of a reproduction, with the command that reruns it."""
    from .provenance import provenance
    if command is None:
        command = (f"coin-toss reproduce {'--quick' if rep.quick else '--full'} --seed {rep.seed} "
                   f"--out {rep.out_dir}") if not custom_budget else \
            f"coin_env.report.reproduce({rep.out_dir!r}, seed={rep.seed}, budget=...)"
    params = {"quick": rep.quick, "seed": rep.seed, "z_drop": rep.z_drop, "budget": asdict(rep.budget),
              "custom_budget": custom_budget}
    prov = provenance(params, rep.seed, {"kind": "inprocess", "workers": 1}, started,
                      _dt.datetime.now(_dt.timezone.utc))
    return {"command": command, **prov}


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    if hasattr(o, "to_dict"):
        return o.to_dict()
    return str(o)
