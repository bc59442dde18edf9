"""Coulomb friction of the 3D disc at impacts: the impulse law, the planar reduction to the 2D
friction kernel, invariants and named hard cases (docs/disc3d.md, friction)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coin_env.physics import Coin, Event, Launch, Numerics, Outcome
from coin_env.physics.disc_flight import disc_energy
from coin_env.physics.disc_friction import disc_friction_impulse, point_velocity, tangential_block
from coin_env.physics.disc_impact import disc_impulse, fixed_3d
from coin_env.physics.disc_params import (D_LX, D_LY, D_LZ, D_NX, D_NZ, D_VX, D_VY, D_VZ, Disc,
                                          Launch3D, pack_3d)
from coin_env.physics.disc_simulate import (new_state_3d, planar_launches, random_planar_drops, run_batch_3d,
                                            trajectory_3d)
from coin_env.physics.simulate import run_batch_fx, trajectory_fx
from coin_env.scenes import Scene, simulate_scene

SLOW = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


# --- the impulse law on single contacts -------------------------------------------------

contact = st.tuples(
    st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v[:2]) > 1e-3),  # axis n
    st.tuples(*[st.floats(-3.0, 3.0)] * 3),          # angular velocity
    st.tuples(*[st.floats(-2.0, 2.0)] * 2),          # horizontal velocity
    st.floats(0.02, 0.78), st.floats(0.0, 1.0),     # beta, gamma
    st.sampled_from([-1.0, 1.0]),                    # rim circle
    st.floats(0.0, 5.0, allow_subnormal=False))      # mu (subnormal mu P_n rounds to ~1e-324 absolute)


def _impact(params, mu_override=None):
    """A disc with its lowest point of circle sg on the floor, struck: (state before, after, r, Pn, Pt)."""
    n, om, vh, beta, gamma, sg, mu = params
    mu = mu if mu_override is None else mu_override
    disc = Disc(beta, gamma)
    n = _unit(n)
    s = math.hypot(n[0], n[1])
    u = np.array([-n[2] * n[0] / s, -n[2] * n[1] / s, s])
    r = sg * disc.half_thickness * n - disc.radius * u
    state, _ = new_state_3d(disc, Launch3D(5.0, n, (vh[0], vh[1], 0.0), om))
    w = point_velocity(state, *r, disc.i1, disc.i3)
    state[D_VZ] -= w[2] + 1.0                        # the contact point approaches at speed 1
    before = state.copy()
    un = point_velocity(state, *r, disc.i1, disc.i3)[2]
    pn = disc_impulse(state, r[0], r[1], un, gamma, disc.i1, disc.i3)
    mid = state.copy()
    pt = disc_friction_impulse(state, r[0], r[1], r[2], pn, mu, disc.i1, disc.i3)
    return disc, before, mid, state, r, pn, np.array(pt), mu


@settings(max_examples=300, **SLOW)
@given(contact)
def test_friction_impulse_never_adds_energy_and_stays_in_the_cone(params):
    disc, before, mid, after, r, pn, pt, mu = _impact(params)
    e0, e1, e2 = (disc_energy(x, disc.i1, disc.i3) for x in (before, mid, after))
    assert pn > 0.0
    assert e1 <= e0 + 1e-12 * (1 + e0) and e2 <= e1 + 1e-12 * (1 + e1)
    assert math.hypot(*pt) <= mu * pn * (1 + 1e-12)
    # the energy change is -(s - s^2/2) w_t^T K_tt^-1 w_t for the scale s of the sticking impulse
    kxx, kxy, kyy, _, _ = tangential_block(mid, *r, disc.i1, disc.i3)
    kt = np.array([[kxx, kxy], [kxy, kyy]])
    wt = np.array(point_velocity(mid, *r, disc.i1, disc.i3)[:2])
    pstar = -np.linalg.solve(kt, wt)
    size = np.linalg.norm(pstar)
    sc = 1.0 if size <= mu * pn else mu * pn / size
    np.testing.assert_allclose(pt, sc * pstar, rtol=1e-9, atol=1e-12)
    q = wt @ np.linalg.solve(kt, wt)
    assert e2 - e1 == pytest.approx(-(sc - 0.5 * sc * sc) * q, rel=1e-7, abs=1e-12 * (1 + e1))
    if sc == 1.0:                                    # stick: the contact point stops sideways
        w = point_velocity(after, *r, disc.i1, disc.i3)
        assert math.hypot(w[0], w[1]) <= 1e-12 * (1 + np.abs(wt).sum())


@settings(max_examples=100, **SLOW)
@given(contact)
def test_k_tt_is_the_horizontal_block_of_the_full_inverse_effective_mass(params):
    disc, _, mid, _, r, _, _, _ = _impact(params, 0.0)
    n = np.array(mid[D_NX:D_NZ + 1])
    iinv = np.eye(3) / disc.i1 + (1 / disc.i3 - 1 / disc.i1) * np.outer(n, n)
    rx = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    k = np.eye(3) + rx.T @ iinv @ rx
    kxx, kxy, kyy, kzx, kzy = tangential_block(mid, *r, disc.i1, disc.i3)
    np.testing.assert_allclose([kxx, kxy, kyy, kzx, kzy], [k[0, 0], k[0, 1], k[1, 1], k[2, 0], k[2, 1]],
                               rtol=1e-12, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(k) >= 1 - 1e-12)


@settings(max_examples=100, **SLOW)
@given(contact)
def test_mu_zero_impulse_changes_nothing(params):
    _, _, mid, after, _, _, pt, _ = _impact(params, 0.0)
    assert np.array_equal(mid, after) and np.all(pt == 0.0)


@settings(max_examples=100, **SLOW)
@given(contact)
def test_huge_mu_always_sticks(params):
    disc, _, _, after, r, _, _, _ = _impact(params, 1e12)
    w = point_velocity(after, *r, disc.i1, disc.i3)
    assert math.hypot(w[0], w[1]) <= 1e-11 * (1 + np.abs(params[1]).sum() + np.abs(params[2]).sum())


# --- the planar reduction to the 2D friction kernel ---------------------------------------

planar = st.tuples(st.floats(1.0, 10.0), st.floats(0.0, math.pi), st.floats(-1.0, 1.0),
                   st.floats(-2.0, 2.0), st.floats(0.02, 0.7), st.floats(0.0, 0.95), st.floats(0.0, 2.0))


def _no_exact_cusp(params):
    # exact ties (a flat or edge-on drop) are broken differently: 2D by corner index, 3D by
    # the symmetric impulse (docs/disc3d.md); they get their own named tests
    theta = params[1]
    return min(abs(theta), abs(theta - 0.5 * math.pi), abs(theta - math.pi)) > 1e-6


@settings(max_examples=150, **SLOW)
@given(planar.filter(_no_exact_cusp))
def test_planar_first_impact_equals_the_2d_friction_impulse(params):
    z, theta, v, om, beta, gamma, mu = params
    disc = Disc(beta, gamma)
    z = max(z, abs(math.sin(theta + beta)), abs(math.sin(theta - beta))) + 1e-6
    num = Numerics(max_events=1)
    t3 = trajectory_3d(disc, Launch3D.planar(z, theta, v, om), num, mu=mu)
    t2, vx2 = trajectory_fx(Coin(beta, gamma, math.sqrt(disc.i1)), Launch(z, theta, v, om), num,
                            friction=1, mu=mu)
    if len(t2.event) < 2 or t2.event[1] != Event.IMPACT:
        return                                       # the first event is not an impact
    assert t3.event[1] == Event.IMPACT
    s3 = t3.state[1]
    # 2D x is -x of the 3D embedding (W = Vx + Z omega there; w_x = v_x - Z omega_y here)
    scale = 1.0 + abs(v) + abs(om) + math.sqrt(2 * z)
    np.testing.assert_allclose([s3[6], s3[11] / disc.i1, -s3[4]], [t2.v[1], t2.omega[1], vx2],
                               rtol=0, atol=1e-9 * scale)
    assert s3[5] == 0.0 and s3[10] == 0.0 and s3[12] == 0.0      # it stays in the plane


@pytest.mark.parametrize("beta,gamma,mu", [(0.04, 0.4, 0.3), (0.23, 0.4, 0.1), (0.3, 0.0, 0.3),
                                           (0.7, 0.6, 1.0)])
def test_planar_tosses_without_floor_phase_match_the_2d_friction_kernel(beta, gamma, mu):
    disc = Disc(beta, gamma)
    coin = Coin(beta, gamma, math.sqrt(disc.i1))
    m = 3000
    theta, z, v, om = random_planar_drops(beta, m, 10.0, 1.0, 2.0, seed=17)
    r2 = run_batch_fx(coin, theta, z, v, om, friction=1, mu=mu)
    r3 = run_batch_3d(disc, *planar_launches(theta, z, v, om), mu=mu)
    qualify = r2.events == r2.impacts                # no slide, stick, slip, glide or cusp in 2D
    assert qualify.sum() > m // 5
    assert np.array_equal(r2.outcomes[qualify], r3.outcomes[qualify])
    assert np.array_equal(r2.impacts[qualify], r3.impacts[qualify])
    assert not r3.truncated.any()


# --- invariants of friction tosses ----------------------------------------------------------

launch3d = st.tuples(
    st.floats(1.2, 12.0),
    st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
    st.tuples(*[st.floats(-2.0, 2.0)] * 3),
    st.tuples(*[st.floats(-0.5, 0.5)] * 2),
    st.floats(0.02, 0.7), st.floats(0.0, 0.95), st.floats(0.0, 2.0))


def _trace(params, mu=None, friction=None, num=Numerics(max_events=3000)):
    z, n, om, vh, beta, gamma, mu0 = params
    disc = Disc(beta, gamma)
    launch = Launch3D(z, _unit(n), (vh[0], vh[1], 0.0), om)
    return disc, trajectory_3d(disc, launch, num, mu=mu0 if mu is None else mu, friction=friction)


@settings(max_examples=60, **SLOW)
@given(launch3d)
def test_energy_never_rises_and_the_disc_stays_above_the_floor_with_friction(params):
    disc, tr = _trace(params)
    e = tr.energy
    assert np.all(np.diff(e) <= 1e-9 * (1.0 + e[:-1]))
    s = tr.state
    np.testing.assert_allclose(np.linalg.norm(s[:, 7:10], axis=1), 1.0, atol=1e-12)
    depth = disc.half_thickness * np.abs(s[:, 9]) + disc.radius * np.hypot(s[:, 7], s[:, 8])
    assert np.all(s[:, 3] - depth >= -1e-9)
    if params[-1] > 0.0 and tr.slides == 0 and tr.event[-1] == Event.FIXED:
        assert e[-1] < 1.0                           # friction live to the end: the plain stop rule


@settings(max_examples=40, **SLOW)
@given(launch3d)
def test_friction_kernel_at_mu_zero_is_the_frictionless_kernel(params):
    _, a = _trace(params, mu=0.0, friction=0)
    _, b = _trace(params, mu=0.0, friction=1)
    assert np.array_equal(a.state, b.state) and np.array_equal(a.event, b.event)
    assert a.outcome == b.outcome


@settings(max_examples=40, **SLOW)
@given(launch3d.filter(lambda p: p[-1] > 0.0))
def test_friction_acts_in_the_bouncing_phase_only(params):
    # from the first slide start on the toss is the frictionless kernel's: v_h, L_z and the
    # axial spin are conserved from there (docs/disc3d.md: the contact phase is not modelled)
    _, tr = _trace(params)
    first = np.flatnonzero(tr.event == Event.SLIDE_START)
    if first.size == 0:
        return
    s = tr.state[first[0]:]
    assert np.abs(s[:, 4:6] - s[0, 4:6]).max() <= 1e-12 * (1 + np.abs(s[0, 4:6]).max())
    assert np.abs(s[:, 12] - s[0, 12]).max() <= 1e-9 * (1 + abs(s[0, 12]))


def _generic(params):
    # away from the exact cusps, and gamma >= 0.2: at small gamma the friction impulse's
    # normal coupling gives zero-time runs of impacts whose normal speed shrinks geometrically
    # through the u_rest threshold, where round-off decides impact or slide start (gamma = 0
    # has its own test)
    nz = abs(_unit(params[1])[2])
    return 0.02 < nz < 0.98 and np.linalg.norm(params[2]) > 1e-3 and params[5] >= 0.2


# velocities at a slide's end come from sqrt(2K/M) with K ~ 0 near a turning point or
# lift-off: round-off in the tilt moves them by ~sqrt(eps)
_V_TOL = 1e-6


@settings(max_examples=40, **SLOW)
@given(launch3d.filter(_generic), st.floats(0.0, 2 * math.pi))
def test_a_rotation_about_the_vertical_changes_nothing_with_friction(params, phi):
    z, n, om, vh, beta, gamma, mu = params
    c, s = math.cos(phi), math.sin(phi)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    disc = Disc(beta, gamma)
    n, v = _unit(n), np.array([vh[0], vh[1], 0.0])
    num = Numerics(max_events=3000)
    a = trajectory_3d(disc, Launch3D(z, n, v, om), num, mu=mu)
    b = trajectory_3d(disc, Launch3D(z, rot @ n, rot @ v, rot @ np.asarray(om)), num, mu=mu)
    k = min(4, len(a.time), len(b.time))
    assert [int(e) for e in a.event[:k]] == [int(e) for e in b.event[:k]]
    np.testing.assert_allclose(a.time[:k], b.time[:k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.energy[:k], b.energy[:k], rtol=1e-11)
    np.testing.assert_allclose(a.n[:k] @ rot.T, b.n[:k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.state[:k, 4:7] @ rot.T, b.state[:k, 4:7], rtol=0, atol=_V_TOL)
    np.testing.assert_allclose(a.state[:k, 10:13] @ rot.T, b.state[:k, 10:13], rtol=0, atol=_V_TOL)


@settings(max_examples=40, **SLOW)
@given(launch3d.filter(_generic))
def test_a_reflection_y_to_minus_y_mirrors_the_toss_with_friction(params):
    z, n, om, vh, beta, gamma, mu = params
    disc = Disc(beta, gamma)
    n, v, om = _unit(n), np.array([vh[0], vh[1], 0.0]), np.asarray(om, dtype=float)
    mirror = np.array([1.0, -1.0, 1.0])              # a polar vector; omega and L are axial: -mirror
    num = Numerics(max_events=3000)
    a = trajectory_3d(disc, Launch3D(z, n, v, om), num, mu=mu)
    b = trajectory_3d(disc, Launch3D(z, n * mirror, v * mirror, -om * mirror), num, mu=mu)
    k = min(6, len(a.time), len(b.time))
    assert [int(e) for e in a.event[:k]] == [int(e) for e in b.event[:k]]
    sa, sb = a.state[:k], b.state[:k]
    for cols, sign, tol in (((1, 2, 3), mirror, 1e-9), ((4, 5, 6), mirror, _V_TOL), ((7, 8, 9), mirror, 1e-9),
                            ((10, 11, 12), -mirror, _V_TOL)):
        np.testing.assert_allclose(sa[:, cols] * sign, sb[:, cols], rtol=0, atol=tol)
    if len(a.time) <= 8:
        assert a.outcome == b.outcome


# --- the stop rule with friction ------------------------------------------------------------

def test_the_edge_basin_boundary_is_at_centre_height_one():
    # g(alpha*) = h |cos alpha*| + R sin alpha* = sin^2 beta + cos^2 beta = 1, the highest the
    # centre of a touching disc can be: the least energy of the boundary configuration is 1 (Z = 1)
    for beta in (0.04, 0.23, 0.7):
        al = np.linspace(0.0, math.pi, 20001)
        g = math.sin(beta) * np.abs(np.cos(al)) + math.cos(beta) * np.sin(al)
        for a_star in (0.5 * math.pi - beta, 0.5 * math.pi + beta):
            assert math.sin(beta) * abs(math.cos(a_star)) + math.cos(beta) * math.sin(a_star) == pytest.approx(1.0)
        assert g.max() <= 1.0 + 1e-15


def test_stop_rule_with_friction_is_the_plain_total_energy():
    disc = Disc(0.2, 0.4)
    p = pack_3d(disc, Numerics(), mu=0.3)
    # spinning flat just below height 1: the frictionless rule locks the spin away, friction cannot
    state, _ = new_state_3d(disc, Launch3D(0.99, (0.0, 0.0, 1.0), omega=(0.0, 0.0, 2.0)))
    assert fixed_3d(state, p) and not fixed_3d(state, p, 1)
    state, _ = new_state_3d(disc, Launch3D(0.99, (0.0, 0.0, 1.0), v=(0.1, 0.0, 0.0)))
    assert disc_energy(state, disc.i1, disc.i3) == pytest.approx(0.99 + 0.005)
    assert fixed_3d(state, p) and fixed_3d(state, p, 1)
    state[D_VX] = 0.2                                     # E = 1.01: not fixed with friction
    assert not fixed_3d(state, p, 1)


# --- named hard cases ------------------------------------------------------------------------

def _finishes(tr):
    assert tr.outcome != Outcome.TRUNCATED, tr.summary()
    assert tr.event[-1] == Event.FIXED
    return tr


def test_flat_drop_with_friction_bounces_straight():
    # the face circle touches (the 3D cusp): all points approach alike, the face centre takes the
    # impulse, its sideways velocity is 0: friction does nothing
    tr = _finishes(trajectory_3d(Disc(0.1, 0.4), Launch3D(10.0), mu=0.5))
    assert tr.outcome == Outcome.HEADS
    assert np.all(tr.state[:, 4:6] == 0.0) and np.all(tr.state[:, 10:13] == 0.0)


def test_flat_drop_sliding_sideways_with_friction_loses_its_sideways_speed():
    disc = Disc(0.1, 0.4)
    tr = _finishes(trajectory_3d(disc, Launch3D(3.0, v=(0.5, 0.0, 0.0)), mu=1e6))
    assert tr.outcome == Outcome.HEADS
    first = tr.state[1]
    # the face centre sticks (mu huge): w_x = v_x - h omega_y... = 0 at the impact point
    w = point_velocity(np.concatenate([first, np.zeros(6)]), 0.0, 0.0, -disc.half_thickness,
                       disc.i1, disc.i3)
    assert abs(w[0]) <= 1e-12
    assert abs(first[4]) < 0.5 and first[D_LY] != 0.0


def test_edge_on_drop_with_friction_lands_on_edge():
    # the axis horizontal: the segment's midpoint takes the impulse; no sideways motion, no friction
    tr = _finishes(trajectory_3d(Disc(0.3, 0.4), Launch3D(5.0, (1.0, 0.0, 0.0)), mu=0.5))
    assert tr.outcome == Outcome.EDGE
    assert np.all(tr.state[:, 4:6] == 0.0)


def test_edge_on_drop_spinning_about_the_vertical_is_not_braked_by_the_point_law():
    # the segment's midpoint, where the symmetric impulse acts, lies on the spin axis and does
    # not slip: the point law gives no friction there (a distributed contact would brake the
    # spin; docs/disc3d.md names this). Off the exact tie (a small tilt) one rim point strikes
    # and friction does act.
    disc = Disc(0.3, 0.4)
    b = _finishes(trajectory_3d(disc, Launch3D(5.0, (1.0, 0.0, 0.0), omega=(0.0, 0.0, 1.0)), mu=0.5))
    assert np.all(b.state[:, D_LZ] == b.state[0, D_LZ]) and np.all(b.state[:, 4:6] == 0.0)
    c = trajectory_3d(disc, Launch3D(5.0, _unit((1.0, 0.0, 0.01)), omega=(0.0, 0.0, 1.0)), mu=0.5)
    assert c.event[1] == Event.IMPACT and c.state[1, D_LZ] != c.state[0, D_LZ]
    assert np.all(np.diff(c.energy) <= 1e-12 * (1 + c.energy[:-1]))


@pytest.mark.parametrize("mu", [0.1, 1.0, 1e6])
def test_gamma_zero_with_friction_ends_fixed_undecided_or_at_the_event_budget(mu):
    # truncated tosses are the frictionless slide rocking for ever across a basin boundary
    # (undecided, flagged) or a spent event budget; never a stalled search; energy only falls
    rng = np.random.default_rng(3)
    n = rng.normal(size=(200, 3))
    num = Numerics(max_events=20000)
    res = run_batch_3d(Disc(0.3, 0.0), 4.0, (0.2, 0.0, 0.0), n, rng.normal(size=(200, 3)), num, mu=mu)
    assert np.array_equal(res.truncated, res.undecided | (res.events >= num.max_events))
    assert res.truncated.mean() < 0.25
    assert np.all(res.final[:, 1] < 4.0)


def test_gamma_one_with_friction_never_gains_energy():
    disc = Disc(0.2, 1.0)
    tr = trajectory_3d(disc, Launch3D(3.0, _unit((0.3, 0.1, 1.0)), (0.2, 0.0, 0.0), (0.5, 1.0, 0.2)),
                       Numerics(max_events=500), mu=0.3)
    assert np.all(np.diff(tr.energy) <= 1e-12 * (1 + tr.energy[:-1]))
    assert tr.energy[-1] < tr.energy[0]                       # friction dissipates even at gamma = 1


def test_batch_and_trace_agree_with_friction():
    disc = Disc(0.2, 0.4)
    rng = np.random.default_rng(4)
    n = rng.normal(size=(30, 3))
    om = rng.normal(size=(30, 3)) * 0.5
    res = run_batch_3d(disc, 8.0, (0.1, 0.0, 0.0), n, om, mu=0.3)
    for i in range(30):
        tr = trajectory_3d(disc, Launch3D(8.0, n[i], (0.1, 0.0, 0.0), om[i]), mu=0.3)
        assert tr.outcome == res.outcomes[i] and tr.impacts == res.impacts[i]


def test_friction_scene_runs_the_friction_kernel():
    s = Scene.load("nickel-3d-mu")
    assert s.floor.mu == 0.3 and s.disc is not None
    a = simulate_scene(s, 400, 5)
    b = simulate_scene(Scene.from_dict({**s.to_dict(), "floor": {"gamma": 0.4, "mu": 0.0}}), 400, 5)
    assert not np.array_equal(a.impacts, b.impacts)
    with pytest.raises(ValueError, match="mu must be"):
        run_batch_3d(Disc(0.2, 0.4), 2.0, (0, 0, 0), [(0.0, 0.0, 1.0)], (0, 0, 0), mu=-1.0)



def test_the_3d_env_takes_a_friction_scene():
    # (tests/envs/test_vector_env_3d.py checks its episodes against the batch kernel)
    from coin_env.envs.coin_toss_3d import CoinToss3DEnv
    env = CoinToss3DEnv(scene="nickel-3d-mu")
    assert env._friction == 1 and env._params[10] == 0.3       # disc_params.Q_MU
