"""Invariants of every toss, fuzzed with hypothesis: the restitution law, eq. (13),
energy never rising, no corner below the floor, determinism."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coin_env.physics import Coin, Event, Launch, Numerics, Outcome, run_batch, trajectory

from .helpers import corner, impacts_with_pre_state, lowest_corner_height

NUM = Numerics(max_events=3000)

tosses = st.builds(
    lambda beta, gamma, theta, logz, v, om: (Coin(beta, gamma), Launch(1.0 + 10 ** logz, theta, v, om)),
    beta=st.floats(0.01, 0.78), gamma=st.floats(0.0, 0.95), theta=st.floats(0.0, math.pi),
    logz=st.floats(-2.0, 4.0), v=st.floats(-3.0, 3.0), om=st.floats(-3.0, 3.0))

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@given(tosses)
@FUZZ
def test_restitution_law_and_eq13_at_every_impact(toss):
    coin, launch = toss
    tr = trajectory(coin, launch, NUM)
    k2 = coin.k ** 2
    for pre, post, c in impacts_with_pre_state(tr):
        _, y = corner(pre["theta"], coin.beta, c)
        u_pre = pre["v"] + y * pre["omega"]
        u_post = post["v"] + y * post["omega"]
        scale = 1e-9 * (1.0 + abs(u_pre))
        assert u_pre < 0.0
        assert abs(u_post + coin.gamma * u_pre) <= scale            # U'' = -gamma U'
        d_e = -0.5 * (1 - coin.gamma ** 2) * u_pre ** 2 / (1 + y * y / k2)   # eq. (13)
        assert abs((post["energy"] - pre["energy"]) - d_e) <= 1e-9 * (1.0 + pre["energy"])


@given(tosses)
@FUZZ
def test_energy_never_rises(toss):
    coin, launch = toss
    tr = trajectory(coin, launch, NUM)
    e = tr.energy
    assert np.all(np.diff(e) <= 1e-11 * (1.0 + e[:-1]))


@given(tosses)
@FUZZ
def test_no_corner_below_the_floor_at_any_event(toss):
    coin, launch = toss
    tr = trajectory(coin, launch, NUM)
    # contact_tol plus the absolute round-off of Z after long flights (~1e-16 * |V t|)
    tol = NUM.contact_tol
    for z, th in zip(tr.z, tr.theta):
        assert lowest_corner_height(z, th % (2 * math.pi), coin.beta) >= -1e3 * tol


@given(tosses)
@FUZZ
def test_outcomes_are_deterministic_and_paths_agree(toss):
    coin, launch = toss
    a = trajectory(coin, launch, NUM)
    b = trajectory(coin, launch, NUM)
    np.testing.assert_array_equal(a.theta, b.theta)
    np.testing.assert_array_equal(a.event, b.event)
    batch = run_batch(coin, [launch.theta_drop], launch.z_drop, launch.v_drop, launch.omega_drop, NUM)
    assert int(batch.outcomes[0]) == int(a.outcome)
    assert int(batch.impacts[0]) == a.impacts
    assert int(batch.slides[0]) == a.slides


@given(tosses)
@FUZZ
def test_fixed_outcome_matches_final_angle(toss):
    coin, launch = toss
    tr = trajectory(coin, launch, NUM)
    if tr.outcome == Outcome.TRUNCATED:
        return
    assert tr.event[-1] == Event.FIXED and tr.energy[-1] < 1.0
    r = tr.theta[-1] % math.pi
    on_edge = abs(r - math.pi / 2) < coin.beta
    assert (tr.outcome == Outcome.EDGE) == on_edge
