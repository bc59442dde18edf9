"""The 3D slide's certified root search (disc_tilt.first_root): no sampled scan, no missed root.

The reference K, N, F = N M^2 and their derivatives are evaluated here independently in
numpy from the formulas of docs/disc3d.md ("Bounce accumulation and the slide").
"""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from coin_env.physics.codes import BUDGET, CUSP, LIFTOFF, SLIDING, TURN
from coin_env.physics.disc_params import (D_CONTACT, D_LX, D_LZ, D_MODE, D_NX, D_NZ, D_TURN_A, D_VZ, D_Z,
                                          N_DCOUNTERS, N_DSTATE, Q_MAX_ITER, Disc, pack_3d)
from coin_env.physics.disc_slide import slide_3d
from coin_env.physics.disc_tilt import TOL_ROOT, bisect_root, enclose, first_root, tilt_end, tilt_terms
from coin_env.physics.params import Numerics

HALF_PI = 0.5 * math.pi


def ref_terms(al, cs, beta, lz, b, ered):
    """Independent numpy K, N, F, K', F' on an array of tilts."""
    disc = Disc(beta, 0.4)
    h, r, i1 = math.sin(beta), math.cos(beta), disc.i1
    c, s = np.cos(al), np.sin(al)
    g, g1 = cs * h * c + r * s, -cs * h * s + r * c
    q, q1 = (lz - b * c) / s, (b - lz * c) / s**2
    q2 = (lz * (1 + c * c) - 2 * b * c) / s**3
    v, v1, v2 = g + q * q / (2 * i1), g1 + q * q1 / i1, -g + (q1 * q1 + q * q2) / i1
    k, m = ered - v, i1 + g1 * g1
    n = 1 + (-2 * i1 * g * np.maximum(k, 0) / m - g1 * v1) / m
    f = m * m - 2 * i1 * g * k - g1 * v1 * m
    fp = (-4 * m * g * g1 - 2 * i1 * g1 * k + 2 * i1 * g * v1 + g * v1 * m - g1 * v2 * m
          + 2 * g * g1 * g1 * v1)
    return k, n, f, -v1, fp


def slide_state(beta, a0, ered, lz, b, rising=True):
    """A disc sliding on its lower rim circle (c_s = +1) at tilt a0 with E_red = ered."""
    disc = Disc(beta, 0.4)
    params = pack_3d(disc, Numerics(), with_time=False)
    h, r, i1, i3 = math.sin(beta), math.cos(beta), disc.i1, disc.i3
    ca, sa = math.cos(a0), math.sin(a0)
    g, g1 = h * ca + r * sa, -h * sa + r * ca
    q = (lz - b * ca) / sa
    k0 = ered - (g + q * q / (2 * i1))
    assert k0 > 0.0
    rate = math.sqrt(2 * k0 / (i1 + g1 * g1)) * (1.0 if rising else -1.0)
    n = np.array([sa, 0.0, ca])
    n_dot = np.array([rate * ca, q / i1, -rate * sa])     # alpha_dot (cos a, 0, -sin a) + (q/I1) y
    state = np.zeros(N_DSTATE)
    state[D_NX:D_NZ + 1] = n
    state[D_LX:D_LZ + 1] = i1 * np.cross(n, n_dot) + b * n
    state[D_LZ] = lz
    state[D_Z], state[D_VZ] = g, g1 * rate
    state[D_MODE], state[D_CONTACT], state[D_TURN_A] = SLIDING, 0.0, -1.0
    return state, params, disc


def tilt(state):
    return math.atan2(math.hypot(state[D_NX], state[D_NX + 1]), state[D_NZ])


def scan_points(a0, a_end):
    """The 64-point scan of a4ffff1's slide_3d."""
    return a0 + (a_end - a0) * np.arange(1, 65) / 64


# two configurations found by a numpy search: a local minimum of the E_red at which N = 0
# (a lift-off and landing within ~1e-4), and a local maximum of V (a grazing turn)
LIFT = dict(beta=0.18059689834631507, lz=0.2136429974986111, b=0.21732193102256359, e_min=1.143200007324819)
GRAZE = dict(beta=0.512557067696372, lz=0.21057181237528058, b=0.28403814525037085,
             v_max=1.0156589084558392, a_max=1.149406990762012)


def test_a_lift_off_and_landing_closer_than_a_scan_step_are_found():
    beta, lz, b = LIFT["beta"], LIFT["lz"], LIFT["b"]
    ered = LIFT["e_min"] + 1e-9
    a0 = 0.3
    al = np.linspace(0.9, 0.97, 700_001)
    k, n, _, _, _ = ref_terms(al, 1.0, beta, lz, b, ered)
    neg = np.flatnonzero(n < 0)
    assert neg.size and np.all(k > 0)
    width = al[neg[-1]] - al[neg[0]]
    assert 0 < width < (HALF_PI - a0) / 64                 # the pair lies inside one scan step
    ks, ns, _, _, _ = ref_terms(scan_points(a0, HALF_PI), 1.0, beta, lz, b, ered)
    assert np.all(ns > 0) and np.all(ks > 0)               # so a4ffff1's scan saw nothing: a cusp
    state, params, _ = slide_state(beta, a0, ered, lz, b)
    event = slide_3d(state, np.zeros(N_DCOUNTERS, np.int64), params)
    assert event == LIFTOFF
    assert abs(tilt(state) - al[neg[0]]) < 2e-7            # the first root, to the reference grid


def test_a_grazing_turn_two_close_roots_of_k_is_found():
    beta, lz, b = GRAZE["beta"], GRAZE["lz"], GRAZE["b"]
    ered = GRAZE["v_max"] - 1e-10
    a0 = 0.4
    al = np.linspace(1.1492, 1.1496, 400_001)
    k, n, _, _, _ = ref_terms(al, 1.0, beta, lz, b, ered)
    neg = np.flatnonzero(k < 0)
    assert neg.size and 0 < al[neg[-1]] - al[neg[0]] < (HALF_PI - a0) / 64
    ks, ns, _, _, _ = ref_terms(scan_points(a0, HALF_PI), 1.0, beta, lz, b, ered)
    assert np.all(ks > 0) and np.all(ns > 0)
    state, params, _ = slide_state(beta, a0, ered, lz, b)
    event = slide_3d(state, np.zeros(N_DCOUNTERS, np.int64), params)
    assert event == TURN
    assert abs(tilt(state) - al[neg[0]]) < 2e-8
    assert tilt(state) < GRAZE["a_max"]


def test_above_the_grazing_energy_the_slide_passes_to_the_cusp():
    beta, lz, b = GRAZE["beta"], GRAZE["lz"], GRAZE["b"]
    state, params, _ = slide_state(beta, 0.4, GRAZE["v_max"] + 1e-9, lz, b)
    assert slide_3d(state, np.zeros(N_DCOUNTERS, np.int64), params) == CUSP
    assert tilt(state) == HALF_PI


def test_an_exact_tangency_of_k_ends_within_the_tolerance_in_bounded_work():
    # E_red at V's maximum to round-off: a double root, where no enclosure can certify
    beta, lz, b = GRAZE["beta"], GRAZE["lz"], GRAZE["b"]
    disc = Disc(beta, 0.4)
    h, r, i1 = math.sin(beta), math.cos(beta), disc.i1
    a_max = GRAZE["a_max"]
    ered = tilt_terms(a_max, 1.0, h, r, i1, lz, b, 0.0)[0] * -1.0   # V(a_max)
    status, x, y, _, _ = first_root(0.4, HALF_PI, 1.0, 1.0, h, r, i1, lz, b, ered, 2000)
    assert status in (0, 1)
    if status == 1:
        assert abs(x - a_max) < 1e-6 and abs(y - x) <= TOL_ROOT * x * 1.0001 + 1e-15


def test_a_slide_starting_at_a_turning_point_leaves_it():
    # K(a0) = 0 with V' > 0: the tilt accelerates downwards; the start itself is not a root
    beta, lz, b = GRAZE["beta"], GRAZE["lz"], GRAZE["b"]
    disc = Disc(beta, 0.4)
    h, r, i1 = math.sin(beta), math.cos(beta), disc.i1
    a0 = 0.8
    ered = -tilt_terms(a0, 1.0, h, r, i1, lz, b, 0.0)[0]
    assert tilt_terms(a0, 1.0, h, r, i1, lz, b, ered)[6] > 0.0         # V'(a0) > 0
    status, x, y, ky, _ = first_root(a0, 0.01, -1.0, 1.0, h, r, i1, lz, b, ered, 2000)
    al = np.linspace(a0 - 1e-6, 0.01, 1_000_001)
    k, n, _, _, _ = ref_terms(al, 1.0, beta, lz, b, ered)
    bad = np.flatnonzero((k < 0) | (n < 0))
    assert bad.size and status == 1 and ky < 0.0                        # the turn on the far side
    assert y <= al[bad[0]] <= x                                         # it brackets the first root
    root, _ = bisect_root(x, y, 0, 1.0, h, r, i1, lz, b, ered)
    assert abs(root - al[bad[0]]) < 1e-6


def test_the_search_budget_truncates_and_leaves_the_state_unchanged():
    beta, lz, b = LIFT["beta"], LIFT["lz"], LIFT["b"]
    state, params, _ = slide_state(beta, 0.3, LIFT["e_min"] + 1e-9, lz, b)
    params[Q_MAX_ITER] = 3
    before = state.copy()
    assert slide_3d(state, np.zeros(N_DCOUNTERS, np.int64), params) == BUDGET
    assert np.array_equal(state, before)


segments = st.sampled_from([1.0, -1.0])
slides = st.tuples(st.floats(0.02, 0.7), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), segments,
                   st.floats(0.02, 0.98), st.floats(0.0, 1.0))


def _segment(cs):
    return (0.01, HALF_PI) if cs > 0 else (HALF_PI, math.pi - 0.01)


@settings(max_examples=300, deadline=None)
@given(slides, st.floats(0.0, 1.0), st.floats(1e-12, 1.0))
def test_enclosures_contain_k_f_and_their_derivatives(slide, e_kin, rel_width):
    beta, lz, b, cs, u0, _ = slide
    s_lo, s_hi = _segment(cs)
    lo = s_lo + u0 * (s_hi - s_lo)
    hi = min(s_hi, lo + rel_width * (s_hi - lo))
    disc = Disc(beta, 0.4)
    h, r, i1 = math.sin(beta), math.cos(beta), disc.i1
    ered = -tilt_terms(lo, cs, h, r, i1, lz, b, 0.0)[0] + e_kin
    al = np.linspace(lo, hi, 201)
    k, _, f, kp, fp = ref_terms(al, cs, beta, lz, b, ered)
    hyp = math.hypot(h, r)
    ends = tilt_end(lo, cs, h, r, lz, b), tilt_end(hi, cs, h, r, lz, b)
    klo, khi, kplo, kphi, flo, fhi, fplo, fphi, _ = enclose(*ends, cs * h / hyp, hyp * (1 + 2**-50), cs, h, r,
                                                            i1, lz, b, ered, 2)
    for val, a, z in ((k, klo, khi), (kp, kplo, kphi), (f, flo, fhi), (fp, fplo, fphi)):
        slack = 1e-12 * (1.0 + np.abs(val).max())          # the numpy reference's own rounding
        assert np.all(val >= a - slack) and np.all(val <= z + slack)


@settings(max_examples=50, deadline=None)
@given(slides)
def test_derivative_formulas_match_finite_differences(slide):
    beta, lz, b, cs, u0, e_kin = slide
    s_lo, s_hi = _segment(cs)
    a = s_lo + u0 * (s_hi - s_lo)
    disc = Disc(beta, 0.4)
    ered = -tilt_terms(a, cs, math.sin(beta), math.cos(beta), disc.i1, lz, b, 0.0)[0] + e_kin
    eps = 1e-6 * min(a, math.pi - a)
    k, _, f, kp, fp = ref_terms(np.array([a - eps, a + eps, a]), cs, beta, lz, b, ered)
    np.testing.assert_allclose((k[1] - k[0]) / (2 * eps), kp[2], rtol=1e-5, atol=1e-6 * (1 + abs(k).max() / eps * 1e-6))
    np.testing.assert_allclose((f[1] - f[0]) / (2 * eps), fp[2], rtol=1e-5, atol=1e-6 * (1 + abs(f).max() / eps * 1e-6))


@settings(max_examples=200, deadline=None)
@given(slides, st.sampled_from([1.0, -1.0]))
def test_the_certified_sweep_has_k_and_n_nonnegative_up_to_a_sign_change(slide, sigma):
    beta, lz, b, cs, u0, e_kin = slide
    s_lo, s_hi = _segment(cs)
    a0 = s_lo + u0 * (s_hi - s_lo)
    a_end = s_hi if sigma > 0 else s_lo
    disc = Disc(beta, 0.4)
    h, r, i1 = math.sin(beta), math.cos(beta), disc.i1
    ered = -tilt_terms(a0, cs, h, r, i1, lz, b, 0.0)[0] + e_kin
    n0 = tilt_terms(a0, cs, h, r, i1, lz, b, ered)[1]
    if n0 < 1e-9:
        return                                              # an immediate lift-off: no sweep
    status, x, y, ky, ny = first_root(a0, a_end, sigma, cs, h, r, i1, lz, b, ered, 10_000)
    assert status in (0, 1)
    al = np.linspace(a0, x, 20_001)
    k, n, _, _, _ = ref_terms(al, cs, beta, lz, b, ered)
    scale = 1.0 + np.abs(ref_terms(al, cs, beta, lz, b, 0.0)[0]).max()  # |V|: the rounding scale
    assert np.all(k >= -1e-12 * scale) and np.all(n >= -1e-9 * scale)
    if status == 0:
        assert x == a_end
        return
    assert ky < 0.0 or ny < 0.0
    which = 0 if ky < 0.0 else 1
    lo, hi = bisect_root(x, y, which, cs, h, r, i1, lz, b, ered)
    f_lo = tilt_terms(lo, cs, h, r, i1, lz, b, ered)[which]
    f_hi = tilt_terms(hi, cs, h, r, i1, lz, b, ered)[which]
    assert f_lo >= 0.0 > f_hi and abs(hi - lo) <= 4 * np.spacing(abs(lo))
