"""The 3D lift window (``disc_flight.lift_window_3d``): proven, so checked here against the
circle's exact lowest height in free flight, sampled densely and independently (numpy)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coin_env.physics.disc_flight import lift_window_3d
from coin_env.physics.disc_params import D_LX, D_LY, D_LZ, D_NX, D_NY, D_NZ, D_VZ, D_Z, N_DSTATE

I1_OF = {0.04: 0.25 * math.cos(0.04) ** 2 + math.sin(0.04) ** 2 / 3.0,
         0.23: 0.25 * math.cos(0.23) ** 2 + math.sin(0.23) ** 2 / 3.0}


def _lowest(z, vz, n0, L, i1, sg, h, r, t):
    """m(t) = z(t) + sg h n_z(t) - R |n_h(t)| with n turning about L-hat at |L|/I1 (closed form)."""
    ll = np.linalg.norm(L)
    k = L / ll
    a = np.outer(np.cos(ll / i1 * t), n0 - k * (k @ n0)) + np.outer(np.sin(ll / i1 * t), np.cross(k, n0))
    n = k * (k @ n0) + a
    return z + vz * t - 0.5 * t * t + sg * h * n[:, 2] - r * np.hypot(n[:, 0], n[:, 1])


def _resting_state(beta, sg, n0, L, i1, jerk_case):
    """A state whose circle sg touches the floor (m = 0) with m' = 0 (v_z solved from m'(0));
    in the jerk case |L| is scaled so that m''(0) = 0 too (a lift-off from a slide). The
    derivatives are m = z + sg h n_z - R |n_h| differentiated with n' = W b, n'' = -W^2 a."""
    h, r = math.sin(beta), math.cos(beta)
    n0 = n0 / np.linalg.norm(n0)
    s = math.hypot(n0[0], n0[1])

    def rates(L):
        ll = np.linalg.norm(L)
        k, w = L / ll, ll / i1
        n1, n2 = w * np.cross(k, n0), -w * w * (n0 - k * (k @ n0))
        d1 = sg * h * n1[2] - r * (n0[:2] @ n1[:2]) / s
        d2 = sg * h * n2[2] - r * ((n1[:2] @ n1[:2] + n0[:2] @ n2[:2]) / s - (n0[:2] @ n1[:2]) ** 2 / s ** 3)
        return d1, d2                                     # without the centre's v_z and -1

    if jerk_case:
        _, d2 = rates(L)
        if not d2 > 1e-4 * (L @ L) / i1 ** 2:
            return None                                   # (nearly) no rotational lift: no jerk case
        L = L / math.sqrt(d2)                             # the rotational part of m'' goes as |L|^2
    d1, _ = rates(L)
    state = np.zeros(N_DSTATE)
    state[D_Z] = r * s - sg * h * n0[2]
    state[D_VZ] = -d1
    state[D_NX], state[D_NY], state[D_NZ] = n0
    state[D_LX], state[D_LY], state[D_LZ] = L
    return state, h, r


def _check(state, sg, h, r, i1, hint):
    T = lift_window_3d(state, sg, h, r, i1, 1e-12, hint)
    if T > 0.0:
        t = np.linspace(0.0, T, 4001)
        m = _lowest(state[D_Z], state[D_VZ], state[[D_NX, D_NY, D_NZ]], state[[D_LX, D_LY, D_LZ]],
                    i1, sg, h, r, t)
        assert m.min() >= -1e-9, (T, m.min())
    return T


vec = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: 0.05 < math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(beta=st.sampled_from([0.04, 0.23]), sg=st.sampled_from([-1.0, 1.0]), n0=vec, L=vec,
       spin=st.floats(0.5, 30.0), jerk_case=st.booleans())
def test_window_never_lets_the_circle_through_the_floor(beta, sg, n0, L, spin, jerk_case):
    i1 = I1_OF[beta]
    n0 = np.array(n0)
    if math.hypot(n0[0], n0[1]) < 1e-3 * np.linalg.norm(n0):
        return
    built = _resting_state(beta, sg, n0, np.array(L) * spin / np.linalg.norm(L), i1, jerk_case)
    if built is None:
        return
    state, h, r = built
    _check(state, sg, h, r, i1, 1.0)


@pytest.mark.parametrize("jerk_case", [False, True])
def test_window_is_positive_for_a_lifting_circle(jerk_case):
    # every lifting circle gets a window (no stall): m'' > 0, or m'' = 0 with m''' > 0
    rng = np.random.default_rng(5)
    got = 0
    for _ in range(400):
        n0 = rng.normal(size=3)
        L = rng.normal(size=3) * rng.uniform(1.0, 20.0)
        sg = rng.choice([-1.0, 1.0])
        built = _resting_state(0.23, sg, n0, L, I1_OF[0.23], jerk_case)
        if built is None:
            continue
        state, h, r = built
        tp = np.array([1e-3, 2e-3]) / (np.linalg.norm(state[[D_LX, D_LY, D_LZ]]) / I1_OF[0.23])
        m = _lowest(state[D_Z], state[D_VZ], state[[D_NX, D_NY, D_NZ]], state[[D_LX, D_LY, D_LZ]],
                    I1_OF[0.23], sg, h, r, tp)
        if not (m > 0).all():
            continue                                        # not lifting
        got += 1
        assert _check(state, sg, h, r, I1_OF[0.23], 1.0) > 0.0
    assert got > 50


def test_window_of_a_circle_that_cannot_lift_is_zero():
    # no angular momentum: the axis is fixed, m'' = -1, the circle falls back at once
    state = np.zeros(N_DSTATE)
    state[D_NZ] = math.cos(0.3)
    state[D_NX] = math.sin(0.3)
    state[D_Z] = math.cos(0.23) * math.sin(0.3) + math.sin(0.23) * math.cos(0.3)
    assert lift_window_3d(state, -1.0, math.sin(0.23), math.cos(0.23), I1_OF[0.23], 1e-12, 1.0) == 0.0


def test_window_of_a_falling_back_circle_is_zero():
    # m' = 0 and m'' < 0 (slow rotation): the circle returns at once, nothing is certified
    built = _resting_state(0.23, -1.0, np.array([0.6, 0.2, 0.7]), np.array([0.1, 0.3, 0.0]), I1_OF[0.23], False)
    state, h, r = built
    assert lift_window_3d(state, -1.0, h, r, I1_OF[0.23], 1e-12, 1.0) == 0.0
