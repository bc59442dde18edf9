"""Named hard cases, symmetries and oracles of the event-driven kernel."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from coin_env.physics import Coin, Event, Launch, Numerics, Outcome, run_batch, trajectory

from .helpers import corner, lowest_corner_height

ITER_CAP = Numerics().max_iter


def _finishes(tr, max_iter_per_event=200):
    assert tr.outcome != Outcome.TRUNCATED, tr.summary()
    assert tr.event[-1] == Event.FIXED
    assert tr.iterations <= max_iter_per_event * len(tr.time)
    return tr


def test_fig3_toss_ends_on_edge():
    tr = _finishes(trajectory(Coin(0.4, 0.8, 0.5), Launch(4.0, 1.489)))
    assert tr.outcome == Outcome.EDGE
    assert tr.slides >= 1                     # the accumulation of Fig. 3
    assert Event.CUSP in tr.event            # sliding ends at the cusp theta = n pi/2


@pytest.mark.parametrize("z_drop", [1e3, 1e6])
def test_flat_drop_tails_up_terminates(z_drop):
    tr = _finishes(trajectory(Coin(0.1, 0.4), Launch(z_drop, math.pi)))
    assert tr.impacts >= 2


def test_flat_drop_is_a_sequence_of_zero_time_impacts_on_alternating_corners():
    # both bottom corners touch at once: the flat cusp; the first impact drives the
    # other corner into the floor, since y^2 > k^2 (notes: model.md)
    tr = trajectory(Coin(0.1, 0.4), Launch(10.0, 0.0))
    first = np.flatnonzero(tr.event == Event.IMPACT)[:3]
    assert tr.time[first[1]] == tr.time[first[0]]
    assert tr.corner[first[0]] != tr.corner[first[1]]
    _finishes(tr)


def test_drop_exactly_on_edge():
    _finishes(trajectory(Coin(0.1, 0.4), Launch(10.0, math.pi / 2)))


def test_exact_cusp_after_sliding_has_both_corners_on_the_floor():
    tr = trajectory(Coin(0.4, 0.8, 0.5), Launch(4.0, 1.489))
    i = int(np.flatnonzero(tr.event == Event.CUSP)[0])
    th = tr.theta[i] % (2 * math.pi)
    assert th / (math.pi / 2) == pytest.approx(round(th / (math.pi / 2)), abs=1e-12)
    heights = sorted(tr.z[i] + corner(th, 0.4, c)[0] for c in range(4))
    assert abs(heights[0]) < 1e-12 and abs(heights[1]) < 1e-12
    assert tr.event[i + 1] == Event.IMPACT and tr.time[i + 1] == tr.time[i]


def _grazing_launch(coin, gap):
    """A rotating, rising coin whose lowest corner dips to ``gap`` above the floor and rises again."""
    theta0, v0, om0 = 0.3, 1.0, 4.0

    def rel_height(t):  # lowest corner height minus Z_d
        th = theta0 + om0 * t
        return min(v0 * t - 0.5 * t * t + corner(th, coin.beta, c)[0] for c in range(4))

    res = minimize_scalar(rel_height, bounds=(0.3, 1.2), method="bounded",
                          options={"xatol": 1e-12})
    z_d = gap - res.fun
    assert z_d + rel_height(0.0) > 0.0
    return Launch(z_d, theta0, v0, om0), res.x


@pytest.mark.parametrize("gap", [1e-7, 1e-11, 0.0])
def test_grazing_approach_terminates_in_bounded_work(gap):
    coin = Coin(0.2, 0.4)
    launch, _ = _grazing_launch(coin, gap)
    tr = _finishes(trajectory(coin, launch))
    assert tr.iterations < 100 * len(tr.time)


def test_liftoff_where_the_normal_force_vanishes():
    coin = Coin(0.3, 0.0)
    tr = _finishes(trajectory(coin, Launch(30.0, 1.32219658)))
    assert tr.liftoffs == 1
    i = int(np.flatnonzero(tr.event == Event.LIFTOFF)[0])
    # N (1 + y^2/k^2) = 1 - Z theta_dot^2 = 0 at lift-off, with E > 1 + k^2/2
    assert tr.z[i] * tr.omega[i] ** 2 == pytest.approx(1.0, abs=1e-12)
    assert tr.energy[i] > 1 + 0.5 * coin.k ** 2
    assert tr.event[i - 1] == Event.SLIDE_START
    assert tr.time[i + 1] > tr.time[i]       # free flight follows, no stall


def test_liftoff_happens_in_batches_and_never_stalls():
    theta = np.random.default_rng(3).uniform(0, math.pi, 20000)
    res = run_batch(Coin(0.3, 0.0), theta, 30.0)
    assert res.liftoffs.sum() > 0
    assert not res.truncated.any()


def test_gamma_zero_is_plastic_and_slides():
    theta = np.random.default_rng(1).uniform(0, math.pi, 5000)
    res = run_batch(Coin(0.1, 0.0), theta, 100.0)
    assert not res.truncated.any()
    assert res.slides.sum() > 0


def test_gamma_one_conserves_energy_and_is_truncated_and_flagged():
    num = Numerics(max_events=2000)
    tr = trajectory(Coin(0.1, 1.0), Launch(10.0, 1.0), num)
    assert tr.outcome == Outcome.TRUNCATED and tr.truncated
    assert tr.summary()["truncated"] is True
    assert np.allclose(tr.energy, 10.0, rtol=1e-9)
    res = run_batch(Coin(0.1, 1.0), [0.5, 1.0, 2.0], 10.0, numerics=num)
    assert res.truncated.all()


@pytest.mark.parametrize("beta", [1e-3, math.pi / 4 - 1e-9])
def test_extreme_thickness_finishes(beta):
    theta = np.random.default_rng(2).uniform(0, math.pi, 2000)
    res = run_batch(Coin(beta, 0.4), theta, 1e4)
    assert not res.truncated.any()
    _finishes(trajectory(Coin(beta, 0.4), Launch(1e4, 1.0)))


def test_huge_drop_height_1e8():
    _finishes(trajectory(Coin(0.1, 0.4), Launch(1e8, 1.0)))
    res = run_batch(Coin(0.04, 0.4), np.linspace(0.01, 3.1, 200), 1e8)
    assert not res.truncated.any()


def test_theta_is_reduced_and_unwrapped_consistently():
    tr = trajectory(Coin(0.1, 0.4), Launch(1e6, math.pi))
    assert np.abs(tr.theta).max() > 2 * math.pi      # long flights turn many times
    res = run_batch(Coin(0.1, 0.4), [math.pi], 1e6)
    assert res.final[0, 3] == tr.theta[-1]


def test_launch_below_floor_is_rejected_by_trajectory_and_batch():
    coin = Coin(0.3, 0.4)
    with pytest.raises(ValueError, match="z_drop"):
        trajectory(coin, Launch(0.5, 1.0))
    with pytest.raises(ValueError, match="z_drop"):
        run_batch(coin, [1.0, 1.0], [5.0, 0.5])


def test_die_gives_one_half_within_binomial_error():
    # P_e(beta = pi/4) = 1/2 by symmetry (Sec. IV), for any gamma
    n = 20000
    theta = np.random.default_rng(11).uniform(0, math.pi, n)
    res = run_batch(Coin(math.pi / 4, 0.4), theta, 100.0)
    p = res.edge.mean()
    assert abs(p - 0.5) < 4 * math.sqrt(0.25 / n)


def _swap_faces(outcomes):
    return np.where(outcomes == Outcome.HEADS, Outcome.TAILS,
                    np.where(outcomes == Outcome.TAILS, Outcome.HEADS, outcomes))


def test_mirror_swaps_heads_and_tails():
    # theta_d -> pi - theta_d reflects the whole motion (notes: model.md); at a low drop
    # the round-off in pi - theta_d is not amplified enough to flip any outcome
    theta = np.random.default_rng(5).uniform(0.01, math.pi / 2 - 0.01, 2000)
    coin = Coin(0.2, 0.4)
    a = run_batch(coin, theta, 5.0).outcomes
    b = run_batch(coin, math.pi - theta, 5.0).outcomes
    np.testing.assert_array_equal(a, _swap_faces(b))


def test_mirror_symmetry_holds_statistically_at_chaotic_heights():
    # at Z_d = 1e4 chaos amplifies round-off and single outcomes decorrelate, but
    # heads and tails stay equally likely: |H - T| within 4 binomial SE
    theta = np.random.default_rng(6).uniform(0, math.pi, 40000)
    res = run_batch(Coin(0.2, 0.4), theta, 1e4)
    h = np.count_nonzero(res.outcomes == Outcome.HEADS)
    t = np.count_nonzero(res.outcomes == Outcome.TAILS)
    assert abs(h - t) < 4 * math.sqrt(h + t)


def test_keller_first_impact_limit_for_no_spin_drop():
    # with V_d = omega_d = 0, theta is unchanged until the first impact: at Z_d just above
    # the floor a dead drop lands where it started unless it tips
    coin = Coin(0.2, 0.0)
    tr = trajectory(coin, Launch(coin.lowest_corner_depth(math.pi / 2) + 1e-9, math.pi / 2))
    assert tr.outcome == Outcome.EDGE


def test_batch_and_trace_agree_launch_by_launch():
    rng = np.random.default_rng(9)
    coin = Coin(0.25, 0.6)
    theta = rng.uniform(0, math.pi, 300)
    res = run_batch(coin, theta, 50.0)
    for i, th in enumerate(theta):
        tr = trajectory(coin, Launch(50.0, th))
        assert int(res.outcomes[i]) == int(tr.outcome)
        assert int(res.events[i]) == len(tr.time) - 2 + (tr.outcome == Outcome.TRUNCATED)
        assert res.final[i, 3] == tr.theta[-1]


def test_sliding_trace_lies_on_the_collision_line():
    tr = trajectory(Coin(0.4, 0.8, 0.5), Launch(4.0, 1.489))
    for i in np.flatnonzero((tr.event == Event.CUSP) | (tr.event == Event.LIFTOFF)):
        assert lowest_corner_height(tr.z[i], tr.theta[i], 0.4) == pytest.approx(0.0, abs=1e-12)
