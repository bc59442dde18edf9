"""Tests of coin_env.experiments, coin_env.figures and coin_env.report (small sizes)."""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from coin_env import experiments as ex
from coin_env import measured as ms
from coin_env import figures
from coin_env.physics import Coin, Launch, Outcome, trajectory


# --- the paper's constants ---------------------------------------------------------

def test_table_i_counts_reproduce_the_printed_p_e():
    assert [n.label for n in ms.TABLE_I] == ["A,B", "D,E", "G,H", "J,K,L"]
    assert [n.tosses for n in ms.TABLE_I] == [373, 810, 739, 1500]
    assert [n.edges for n in ms.TABLE_I] == [44, 51, 17, 20]
    for nut in ms.TABLE_I:
        assert round(nut.p_obs, 3) == nut.p_paper


def test_beta_used_is_aspect_for_thick_nuts_and_tip_over_for_thin():
    assert [(n.beta, n.beta_err) for n in ms.TABLE_I] == [(0.430, 0.002), (0.354, 0.004), (0.23, 0.02),
                                                          (0.19, 0.02)]
    assert [n.beta_source for n in ms.TABLE_I] == ["aspect", "aspect", "tip-over", "tip-over"]


def test_real_coins():
    assert (ms.POUND.beta, ms.POUND.edges, ms.POUND.tosses) == (0.14, 6, 1000)
    assert ms.POUND.claimed_p == pytest.approx(0.0055)
    assert (ms.NICKEL.beta, ms.NICKEL.claimed_p) == (0.04, pytest.approx(1 / 6000))
    assert ms.NICKEL.p_obs is None


# --- estimates ----------------------------------------------------------------------

def test_pe_point_ci_contains_p_and_counts_are_consistent():
    e = ex.pe_point(0.3, 0.4, 1e3, 4000, seed=1)
    assert e.tosses == 4000 and 0 < e.edges < 4000 and e.truncated == 0
    assert e.p == e.edges / e.tosses
    assert e.ci_lo < e.p < e.ci_hi
    assert e.command == "coin-toss estimate --beta 0.3 --gamma 0.4 --z-drop 1000 --tosses 4000 --seed 1"
    d = e.to_dict()
    assert d["sigma"] == pytest.approx(math.sqrt(e.p * (1 - e.p) / e.tosses))


def test_pe_point_is_deterministic_for_a_seed():
    a = ex.pe_point(0.3, 0.4, 1e3, 3000, seed=7)
    b = ex.pe_point(0.3, 0.4, 1e3, 3000, seed=7)
    c = ex.pe_point(0.3, 0.4, 1e3, 3000, seed=8)
    assert a == b
    assert a.edges != c.edges or a.seed != c.seed


def test_pe_point_draws_the_same_tosses_as_the_cli(capsys):
    import json

    from coin_env.cli import main
    e = ex.pe_point(0.25, 0.4, 500.0, 3000, seed=3)
    assert main(e.command.split()[1:] + ["--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["edges"], out["tosses"], out["ci95"]) == (e.edges, e.tosses, [e.ci_lo, e.ci_hi])


def test_clopper_pearson_edge_cases():
    lo, hi = ex.clopper_pearson(0, 100)
    assert lo == 0.0 and 0.0 < hi < 0.05
    lo, hi = ex.clopper_pearson(100, 100)
    assert hi == 1.0 and lo > 0.95


def test_edge_sampler_returns_bools_and_counts():
    counter = ex.TossCounter()
    sampler = ex.edge_sampler(Coin(0.4, 0.4), 200.0, counter=counter)
    hits = sampler(2000, np.random.default_rng(0))
    assert hits.shape == (2000,) and hits.dtype == bool
    assert counter.tosses == 2000 and counter.edges == int(hits.sum()) and counter.truncated == 0
    d = {}
    ex.edge_sampler(Coin(0.4, 0.4), 200.0, counter=d)(10, np.random.default_rng(0))
    assert d["tosses"] == 10
    with pytest.raises(ValueError, match="z_drop"):
        ex.edge_sampler(Coin(0.4, 0.4), 1.0)


def test_child_seeds_are_deterministic_and_distinct():
    s = ex.child_seeds(0, 50)
    assert s == ex.child_seeds(0, 50) and len(set(s)) == 50
    assert s[:10] == ex.child_seeds(0, 10)


def test_pe_grid_shapes_and_determinism():
    g = ex.pe_grid([0.3, 0.5, math.pi / 4], [0.4, 0.8], 100.0, 500, seed=2)
    for name in ("seeds", "edges", "truncated", "p", "ci_lo", "ci_hi"):
        assert getattr(g, name).shape == (2, 3)
    assert np.all(g.ci_lo <= g.p) and np.all(g.p <= g.ci_hi)
    assert len({int(s) for s in g.seeds.ravel()}) == 6
    g2 = ex.pe_grid([0.3, 0.5, math.pi / 4], [0.4, 0.8], 100.0, 500, seed=2)
    assert np.array_equal(g.edges, g2.edges)
    pt = g.point(1, 2)
    assert pt.edges == g.edges[1, 2] and f"--seed {int(g.seeds[1, 2])}" in pt.command
    assert ex.pe_point(pt.beta, pt.gamma, 100.0, 500, pt.seed).edges == pt.edges
    assert len(g.to_dict()["p"]) == 2


def test_pe_vs_zdrop_shapes_and_drift():
    s = ex.pe_vs_zdrop(0.4, [0.4], [3.0, 50.0, 1e3], 400, seed=0)
    assert s.p.shape == (1, 3) and s.z_drops.tolist() == [3.0, 50.0, 1e3]
    d = s.drift(1e3)
    assert d.shape == (1, 3) and d[0, 2] == 0.0


def test_basins_grid_and_outcomes():
    b = ex.basins(0.3, 0.4, z_drops=(2.0, 1e3), n_theta=300)
    assert b.outcomes.shape == (2, 300) and b.theta.shape == (300,)
    assert 0 < b.theta[0] and b.theta[-1] < math.pi / 2
    assert set(np.unique(b.outcomes)) <= {Outcome.HEADS, Outcome.TAILS, Outcome.EDGE, Outcome.TRUNCATED}
    assert b.mean_run[0] > b.mean_run[1]             # basins resolved at Z_d = 2, washed out at 1e3
    assert np.array_equal(b.outcomes, ex.basins(0.3, 0.4, z_drops=(2.0, 1e3), n_theta=300).outcomes)


# --- Table I comparison -------------------------------------------------------------

def test_z_score_hand_example():
    # A,B: 44/373 observed; model p = 0.1 with sigma 0.01:
    # p_obs = 0.117962, sigma_obs^2 = p_obs (1 - p_obs) / 373 = 2.78946e-4
    # z = (0.1 - 0.117962) / sqrt(2.78946e-4 + 1e-4) = -0.92274
    assert ms.z_score(0.1, 0.01, 44, 373) == pytest.approx(-0.92274, abs=1e-4)


def _fake(beta, gamma, p, n=10_000):
    lo, hi = ex.clopper_pearson(round(p * n), n)
    return ex.PointEstimate(beta, gamma, 0.5, 1e4, n, round(p * n), 0, round(p * n) / n, lo, hi)


def test_table1_comparison_with_given_models():
    models = [_fake(n.beta, 0.4, p) for n, p in zip(ms.TABLE_I, (0.1, 0.06, 0.02, 0.014))]
    ml = [_fake(n.beta, 0.3, p) for n, p in zip(ms.TABLE_I, (0.12, 0.07, 0.025, 0.016))]
    t = ms.table1_comparison(0.3, models=models, models_ml=ml)
    r = t.rows[0]
    sm = math.sqrt(0.1 * 0.9 / 10_000)
    expect = (0.1 - 44 / 373) / math.sqrt((44 / 373) * (1 - 44 / 373) / 373 + sm ** 2)
    assert r.z == pytest.approx(expect)
    assert t.chi2 == pytest.approx(sum(x.z ** 2 for x in t.rows))
    assert t.gamma_ml == 0.3 and t.rows[3].model_ml is ml[3]
    assert t.to_dict()["rows"][0]["nut"]["label"] == "A,B"


def test_table1_comparison_simulates_when_no_models():
    t = ms.table1_comparison(tosses=2000, seed=1, z_drop=100.0)
    assert len(t.rows) == 4 and t.gamma_ml is None and t.chi2_ml is None
    assert all(r.model.gamma == 0.4 and r.model.tosses == 2000 for r in t.rows)


def test_gamma_fit_shapes():
    g = ms.gamma_fit([0.3, 0.5], 100.0, 1000, seed=0)
    assert g.p_model.shape == (2, 4) and g.loglik.shape == (2,)
    assert g.method.startswith("stats.gamma_likelihood")
    assert np.isfinite(g.gamma_ml)
    ests = g.model_estimates(0)
    assert [e.beta for e in ests] == [n.beta for n in ms.TABLE_I]
    assert ex.pe_point(ests[0].beta, 0.3, 100.0, 1000, ests[0].seed).edges == ests[0].edges


# --- Fig. 3 and figures -------------------------------------------------------------

@pytest.fixture(scope="module")
def fig3_toss():
    return trajectory(Coin(0.4, 0.8, 0.5), Launch(4.0, 1.489))


def test_fig3_toss_ends_on_edge(fig3_toss):
    assert fig3_toss.outcome == Outcome.EDGE
    assert fig3_toss.slides >= 1 and fig3_toss.energy[-1] < 1.0


def test_trajectory_path_starts_at_launch_and_stays_above_floor(fig3_toss):
    th, z = figures.trajectory_path(fig3_toss)
    assert th[0] == pytest.approx(1.489) and z[0] == pytest.approx(4.0)
    # the centre never goes below the collision line (no corner through the floor)
    assert np.all(z >= figures.collision_line(th, 0.4) - 1e-9)


def test_figures_return_figures(fig3_toss):
    g = ex.pe_grid([0.3, math.pi / 4], [0.4, 0.8], 50.0, 200, seed=0)
    pt = ex.pe_point(0.14, 0.4, 50.0, 500, 1)
    s = ex.pe_vs_zdrop(0.4, [0.4, 0.8], [3.0, 30.0], 200, seed=0)
    b = ex.basins(0.3, 0.4, (2.0, 20.0), 100)
    figs = [figures.plot_fig3(fig3_toss), figures.plot_fig5(g, ms.TABLE_I, pt, pt, ms.POUND, ms.NICKEL),
            figures.plot_basins(b), figures.plot_pe_vs_zdrop(s, 30.0, {"nut": 22.0})]
    assert all(isinstance(f, Figure) for f in figs)
    assert len(figs[0].axes[0].lines) >= 2


def test_pe_sequential_is_the_cli_sequential_estimate(capsys):
    import json

    from coin_env.cli import main
    e = ex.pe_sequential(0.4, 0.4, 100.0, seed=1, rel_precision=0.2, max_tosses=200_000,
                         batch_size=4096)
    assert e.ci_lo <= e.p <= e.ci_hi and e.method.startswith("sequential")
    assert main(e.command.split()[1:] + ["--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["edges"], out["tosses"], out["ci"]) == (e.edges, e.tosses, [e.ci_lo, e.ci_hi])
