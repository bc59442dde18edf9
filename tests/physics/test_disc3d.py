"""The 3D disc kernel: the planar reduction to the 2D kernel, invariants and named hard cases."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from coin_env.physics import Coin, Event, Launch, Numerics, Outcome, run_batch, trajectory
from coin_env.physics.disc_impact import energy_terms
from coin_env.physics.disc_params import Disc, Launch3D, pack_3d, uniform_cylinder_inertia
from coin_env.physics.disc_simulate import planar_launches, run_batch_3d, trajectory_3d


def _planar_pair(beta, gamma, n, z_max, seed):
    disc = Disc(beta, gamma)
    coin = Coin(beta, gamma, math.sqrt(disc.i1))          # the 2D k^2 = I1
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0.0, math.pi, n)
    z = rng.uniform(1.0, z_max, n)
    z = np.maximum(z, np.maximum(np.abs(np.sin(theta + beta)), np.abs(np.sin(theta - beta))) + 1e-9)
    return run_batch(coin, theta, z), run_batch_3d(disc, *planar_launches(theta, z))


@pytest.mark.parametrize("beta,gamma,z_max", [(0.1, 0.4, 10.0), (0.04, 0.4, 10.0), (0.3, 0.0, 10.0),
                                              (0.4, 0.8, 4.0), (0.7, 0.6, 10.0)])
def test_planar_launch_reproduces_the_2d_kernel_toss_for_toss(beta, gamma, z_max):
    r2, r3 = _planar_pair(beta, gamma, 4000, z_max, seed=11)
    assert np.array_equal(r2.outcomes, r3.outcomes)
    assert np.array_equal(r2.impacts, r3.impacts)
    assert np.array_equal(r2.liftoffs, r3.liftoffs)
    assert not r3.truncated.any()
    assert r3.turns.sum() == 0                            # no centrifugal term in the plane


def test_planar_trace_matches_the_2d_trace_event_by_event():
    disc = Disc(0.4, 0.8, i1=0.25)                       # the paper's k = 0.5: Fig. 3
    t3 = trajectory_3d(disc, Launch3D.planar(4.0, 1.489))
    t2 = trajectory(Coin(0.4, 0.8, 0.5), Launch(4.0, 1.489))
    assert t3.outcome == t2.outcome == Outcome.EDGE
    assert t3.slides >= 1 and t3.cusps >= 1
    assert [int(e) for e in t3.event] == [int(e) for e in t2.event]
    np.testing.assert_allclose(t3.time, t2.time, rtol=0, atol=1e-8)
    np.testing.assert_allclose(t3.z, t2.z, rtol=0, atol=1e-9)
    np.testing.assert_allclose(t3.n[:, 2], np.cos(t2.theta), rtol=0, atol=1e-9)
    np.testing.assert_allclose(t3.energy, t2.energy, rtol=0, atol=1e-9)


def test_uniform_cylinder_inertia_and_the_nickel_k():
    i1, i3 = uniform_cylinder_inertia(0.04)
    assert i3 == pytest.approx(0.5 * math.cos(0.04) ** 2)
    assert math.sqrt(i1) == pytest.approx(0.5, abs=2e-3)          # model3d.md: k1 = 0.500
    assert math.sqrt(uniform_cylinder_inertia(0.43)[0]) == pytest.approx(0.514, abs=1e-3)


# --- invariants ----------------------------------------------------------------------

def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


launch3d = st.tuples(
    st.floats(1.2, 12.0),
    st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
    st.tuples(*[st.floats(-2.0, 2.0)] * 3),
    st.tuples(*[st.floats(-0.5, 0.5)] * 2),
    st.floats(0.02, 0.7), st.floats(0.0, 0.95))


def _trace(params):
    z, n, om, vh, beta, gamma = params
    disc = Disc(beta, gamma)
    launch = Launch3D(z, _unit(n), (vh[0], vh[1], 0.0), om)
    return disc, trajectory_3d(disc, launch, Numerics(max_events=3000))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(launch3d)
def test_energy_never_rises_and_impacts_conserve_momenta(params):
    disc, tr = _trace(params)
    s = tr.state
    e = tr.energy
    assert np.all(np.diff(e) <= 1e-9 * (1.0 + e[:-1]))
    # horizontal momentum, L_z and the axial spin omega3 = L.n / I3 through every event
    assert np.abs(s[:, 4:6] - s[0, 4:6]).max() <= 1e-12
    assert np.abs(s[:, 12] - s[0, 12]).max() <= 1e-9 * (1 + abs(s[0, 12]))
    ln = np.sum(s[:, 10:13] * s[:, 7:10], axis=1)
    face_flat = np.hypot(s[:, 7], s[:, 8]) < 1e-6   # a face-flat contact may act off the n-z plane
    assert np.all(np.abs(ln - ln[0])[~face_flat] <= 1e-8 * (1 + abs(ln[0])))
    np.testing.assert_allclose(np.linalg.norm(s[:, 7:10], axis=1), 1.0, atol=1e-12)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(launch3d)
def test_contacts_stay_above_the_floor_and_impacts_reverse_normal_speed(params):
    disc, tr = _trace(params)
    s = tr.state
    h, r = disc.half_thickness, disc.radius
    depth = h * np.abs(s[:, 9]) + r * np.hypot(s[:, 7], s[:, 8])
    assert np.all(s[:, 3] - depth >= -1e-9)                        # never below the floor
    on_floor = np.isin(tr.event, [Event.IMPACT, Event.SLIDE_START, Event.CUSP, Event.LIFTOFF, Event.TURN])
    assert np.all(np.abs(s[on_floor, 3] - depth[on_floor]) <= 1e-9)


def _generic(params):
    # exact cusps (a face flat, the axis horizontal, ties between contact points) are
    # discontinuities: the rounding of the rotation itself may pick another branch there
    nz = abs(_unit(params[1])[2])
    return 0.02 < nz < 0.98 and abs(nz - 0.5) > 0.0 and np.linalg.norm(params[2]) > 1e-3


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(launch3d.filter(_generic), st.floats(0.0, 2 * math.pi))
# found by a random run: the fourth event's energy differs by 2.3e-12 relative (1.5e-11)
@example(params=(10.0, (0.0, 0.25, -0.880859375), (0.0, -2.0, 0.25), (0.0, 0.0), 0.25, 0.84375),
         phi=0.25)
def test_a_rotation_about_the_vertical_changes_nothing(params, phi):
    z, n, om, vh, beta, gamma = params
    c, s = math.cos(phi), math.sin(phi)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    disc = Disc(beta, gamma)
    n = _unit(n)
    v = np.array([vh[0], vh[1], 0.0])
    num = Numerics(max_events=3000)
    a = trajectory_3d(disc, Launch3D(z, n, v, om), num)
    b = trajectory_3d(disc, Launch3D(z, rot @ n, rot @ v, rot @ np.asarray(om)), num)
    # the first events agree to round-off (later ones may not: the toss is chaotic and
    # amplifies the rounding of the rotation itself)
    k = min(4, len(a.time), len(b.time))
    assert [int(e) for e in a.event[:k]] == [int(e) for e in b.event[:k]]
    np.testing.assert_allclose(a.time[:k], b.time[:k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.n[:k, 2], b.n[:k, 2], rtol=0, atol=1e-9)
    # the energy changes only at contacts, by amounts set by the contact state, so it
    # carries the same amplified rounding as the event times and the axis
    np.testing.assert_allclose(a.energy[:k], b.energy[:k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.n[:k] @ rot.T, b.n[:k], rtol=0, atol=1e-9)
    if len(a.time) <= 6:
        assert a.outcome == b.outcome


def test_stop_rule_is_the_paper_energy_rule_in_the_plane():
    disc = Disc(0.2, 0.4)
    p = pack_3d(disc, Numerics())
    from coin_env.physics.disc_simulate import new_state_3d
    state, _ = new_state_3d(disc, Launch3D.planar(0.99, 1.0, 0.1, 0.3))
    e, locked = energy_terms(state, p)
    assert locked == 0.0
    assert e == pytest.approx(0.99 + 0.5 * 0.1 ** 2 + 0.5 * disc.i1 * 0.3 ** 2, abs=1e-15)
    # out of the plane, spin about the axis is locked away: the rule needs E - locked < 1
    state, _ = new_state_3d(disc, Launch3D(0.99, (0.0, 0.0, 1.0), omega=(0.0, 0.0, 2.0)))
    e, locked = energy_terms(state, p)
    assert locked == pytest.approx(0.5 * disc.i3 * 4.0 + (disc.i3 * 2.0) ** 2
                                   * (1 - math.sin(0.2)) ** 2 / (2 * disc.i1 * math.cos(0.2) ** 2))
    assert e > 1.0 > e - locked


def test_batch_and_trace_agree_launch_by_launch():
    disc = Disc(0.2, 0.4)
    rng = np.random.default_rng(4)
    n = rng.normal(size=(40, 3))
    om = rng.normal(size=(40, 3)) * 0.5
    res = run_batch_3d(disc, 8.0, (0.1, 0.0, 0.0), n, om)
    for i in range(40):
        tr = trajectory_3d(disc, Launch3D(8.0, n[i], (0.1, 0.0, 0.0), om[i]))
        assert tr.outcome == res.outcomes[i]
        assert tr.impacts == res.impacts[i]


# --- named hard cases ------------------------------------------------------------------

def _finishes(tr):
    assert tr.outcome != Outcome.TRUNCATED, tr.summary()
    assert tr.event[-1] == Event.FIXED
    return tr


def test_flat_drop_bounces_straight_and_lands_heads():
    tr = _finishes(trajectory_3d(Disc(0.1, 0.4), Launch3D(10.0)))
    assert tr.outcome == Outcome.HEADS
    assert np.all(tr.n[:, 2] == 1.0)                 # the face centre takes the impulse: no tilt
    assert set(tr.contact[1:-1]) == {0}


def test_flat_drop_tails_up_from_1e6():
    tr = _finishes(trajectory_3d(Disc(0.1, 0.4), Launch3D(1e6, (0.0, 0.0, -1.0))))
    assert tr.outcome == Outcome.TAILS


def test_edge_on_drop_lands_on_edge_through_the_segment_midpoint():
    tr = _finishes(trajectory_3d(Disc(0.1, 0.4), Launch3D(10.0, (1.0, 0.0, 0.0))))
    assert tr.outcome == Outcome.EDGE
    assert tr.contact[1] == 2                        # both rim circles touch alike: the midpoint


def test_slide_to_the_axis_horizontal_cusp_strikes_the_arriving_circle():
    tr = trajectory_3d(Disc(0.4, 0.8, i1=0.25), Launch3D.planar(4.0, 1.489))
    i = int(np.flatnonzero(tr.event == Event.CUSP)[0])
    s = tr.state[i]
    h, r = math.sin(0.4), math.cos(0.4)
    # both circles' lowest points on the floor: the axis is horizontal
    assert abs(s[9]) < 1e-15
    assert s[3] == pytest.approx(r, abs=1e-12)
    assert tr.event[i + 1] == Event.IMPACT and tr.time[i + 1] == tr.time[i]
    assert tr.contact[i + 1] != tr.contact[i]


def test_face_flat_cusp_is_a_run_of_zero_time_impacts():
    # planar, tilted slightly: the two 2D corners of the bottom face alternate (model.md)
    disc = Disc(0.1, 0.4)
    t3 = trajectory_3d(disc, Launch3D.planar(3.6920514277254624, 0.07693973249458672))
    t2 = trajectory(Coin(0.1, 0.4, math.sqrt(disc.i1)), Launch(3.6920514277254624, 0.07693973249458672))
    assert t3.impacts == t2.impacts == 3
    _finishes(t3)


def test_tilted_spinning_face_landing_terminates():
    _finishes(trajectory_3d(Disc(0.1, 0.4), Launch3D(10.0, (1e-9, 0.0, 1.0), omega=(0.0, 0.0, 5.0))))


@pytest.mark.parametrize("spin", [50.0, 500.0])
def test_huge_spin_terminates_in_bounded_work(spin):
    rng = np.random.default_rng(8)
    n = rng.normal(size=(200, 3))
    om = rng.normal(size=(200, 3)) * spin
    res = run_batch_3d(Disc(0.1, 0.4), 20.0, (0.0, 0.0, 0.0), n, om, Numerics(max_events=5000))
    assert res.events.max() <= 5000
    assert res.counts()["heads"] + res.counts()["tails"] + res.counts()["edge"] > 0


def test_gamma_zero_is_plastic_and_slides():
    rng = np.random.default_rng(1)
    res = run_batch_3d(Disc(0.1, 0.0), 10.0, (0.0, 0.0, 0.0), rng.normal(size=(500, 3)),
                       rng.normal(size=(500, 3)) * 0.3)
    assert res.slides.sum() > 0
    # what is not fixed rocks for ever across a basin boundary (no energy left to lose)
    assert (res.truncated == res.undecided).all()
    assert res.undecided.mean() < 0.1


def test_gamma_one_conserves_energy_and_is_truncated():
    tr = trajectory_3d(Disc(0.1, 1.0), Launch3D(10.0, (0.3, 0.1, 1.0), omega=(0.5, -0.2, 1.0)),
                       Numerics(max_events=500))
    assert tr.truncated
    np.testing.assert_allclose(tr.energy, tr.energy[0], rtol=1e-9)


def test_gamma_near_one_finishes_or_is_flagged():
    rng = np.random.default_rng(2)
    res = run_batch_3d(Disc(0.2, 0.95), 5.0, (0.0, 0.0, 0.0), rng.normal(size=(200, 3)),
                       np.zeros((200, 3)), Numerics(max_events=20000))
    assert (res.truncated == (res.events >= 20000) | res.undecided).all()


@pytest.mark.parametrize("beta", [1e-3, math.pi / 4 - 1e-9])
def test_extreme_thickness_finishes(beta):
    rng = np.random.default_rng(3)
    res = run_batch_3d(Disc(beta, 0.4), 50.0, (0.0, 0.0, 0.0), rng.normal(size=(500, 3)),
                       rng.normal(size=(500, 3)) * 0.2)
    # a thin spinning disc rocks across the edge for thousands of events (the edge cusp's
    # impacts are weak, the spin keeps it from lying flat): those end at the budget
    assert (res.truncated == ((res.events >= 20000) | res.undecided)).all()
    assert res.truncated.mean() < 0.15


def test_cube_like_die_is_fair_between_edge_and_faces_in_the_plane():
    # beta = pi/4 (s1 = s2): the planar 3D disc is the 2D square, P_e = 1/2 by symmetry
    rng = np.random.default_rng(5)
    theta = rng.uniform(0, math.pi, 4000)
    res = run_batch_3d(Disc(math.pi / 4, 0.5), *planar_launches(theta, 30.0))
    se = math.sqrt(0.25 / 4000)
    assert abs(res.edge.mean() - 0.5) < 4 * se


def test_huge_drop_height_1e8():
    _finishes(trajectory_3d(Disc(0.1, 0.4), Launch3D(1e8, (0.2, 0.1, 0.9), omega=(0.1, 0.2, 0.3))))


def test_launch_below_floor_is_rejected():
    with pytest.raises(ValueError, match="z_drop"):
        trajectory_3d(Disc(0.1, 0.4), Launch3D(0.5, (1.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="z_drop"):
        run_batch_3d(Disc(0.1, 0.4), 0.5, (0, 0, 0), [[1.0, 0.0, 0.0]], [[0, 0, 0]])


def _flight_heights(disc, row, times):
    """Lowest-point heights along free flight from a trace row (closed form, numpy)."""
    z, vz = row[3], row[6]
    n0, L = row[7:10], row[10:13]
    ll = np.linalg.norm(L)
    out = []
    for t in times:
        if ll > 0:
            k = L / ll
            a = ll / disc.i1 * t
            n = n0 * math.cos(a) + np.cross(k, n0) * math.sin(a) + k * (k @ n0) * (1 - math.cos(a))
        else:
            n = n0
        depth = disc.half_thickness * abs(n[2]) + disc.radius * math.sqrt(max(0.0, 1 - n[2] ** 2))
        out.append(z + vz * t - 0.5 * t * t - depth)
    return np.array(out)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(launch3d)
def test_no_contact_is_skipped_in_free_flight(params):
    # the lower bound (and the lift window after slides) must never step through the floor:
    # sample every flight segment of the trace in closed form, independently of the kernel
    disc, tr = _trace(params)
    flying_after = {Event.LAUNCH, Event.IMPACT, Event.CUSP, Event.LIFTOFF}
    for i in range(len(tr.time) - 1):
        if Event(int(tr.event[i])) not in flying_after or tr.event[i + 1] == Event.FIXED:
            continue
        dt = tr.time[i + 1] - tr.time[i]
        if dt <= 0.0:
            continue
        h = _flight_heights(disc, tr.state[i], np.linspace(0.0, dt, 101)[1:-1])
        assert h.min() >= -1e-9, (i, h.min())
