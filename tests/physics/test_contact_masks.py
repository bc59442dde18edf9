"""The near-floor contact rules as branch-free masks (``kernel.probe_values``) equal the
branchy loop over the four corners they replaced (a4ffff1's ``flight_resolve``), bit for
bit: the corners in contact, the lifting corners, and the step of the others.

The reference below is that loop, in plain Python on the same IEEE doubles (the
functions' ``py_func``), so a difference in an operation, a comparison or a boundary
(a = tol, |U| = u_rest, f'' = +-eps2, a < 0) would show.
"""

import math

import numpy as np
import pytest

from coin_env.physics import columns, kernel
from coin_env.physics.flight import (corner_geometry, corner_lifts, corner_signs, next_root,
                                     sincos)

_geom, _lifts, _signs, _root, _sincos = (corner_geometry.py_func, corner_lifts.py_func,
                                         corner_signs.py_func, next_root.py_func,
                                         sincos.py_func)
SINB, COSB = math.sin(0.23), math.cos(0.23)
TOL = 1e-12


def _reference(z, v, om, theta, vrest, tol=TOL, sinb=SINB, cosb=COSB):
    """(contact mask, lift mask, step): the a4ffff1 loop over corners; the lift mask holds
    the lifting corners whose eq.-(7) root is below the step (the others' windows cannot
    lower it: ``kernel.lift_steps`` skips them)."""
    st, ct = _sincos(theta)
    om2 = om * om
    eps2 = 1e-12 * (1.0 + om2)
    curv = 0.5 * (1.0 + om * om)
    contact = lift = 0
    step = math.inf
    lift_roots = {}
    for c in range(4):
        j1, j2 = _signs(c)
        a, y = _geom(z, st, ct, sinb, cosb, j1, j2)
        u = v + y * om
        if a <= kernel._NEAR:
            d2 = -1.0 + (z - a) * om2
            lifting = _lifts(d2, -y * om * om2, eps2)
            if a <= tol and (u < -vrest or (u <= vrest and not lifting)):
                contact |= 1 << c
                continue
            if lifting and u >= -vrest:
                lift_roots[c] = _root(a, u, curv)
                continue
        step = min(step, _root(a, u, curv))
    for c, t in lift_roots.items():
        if t < step:        # a lift window that can lower the step (kernel.lift_steps)
            lift |= 1 << c
    return contact, lift, step


def _near_floor_states(seed, n):
    """States with one corner at a chosen small height (at, below, around the contact
    tolerance and 1e-6) and its vertical speed at, inside or outside +-u_rest."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0.0, 2.0 * math.pi, n)
    om = rng.choice([0.0, 1e-7, 0.5, 1.0, 2.0, -3.0, 20.0], n) * rng.uniform(0.5, 1.5, n)
    vrest = 1e-9 * rng.uniform(0.5, 2.0, n)
    heights = np.array([-1e-9, -0.0, 0.0, 1e-13, TOL, np.nextafter(TOL, 1.0), 1e-9,
                        np.nextafter(kernel._NEAR, 0.0), kernel._NEAR, 2e-6, 1e-3, 0.5])
    a = rng.choice(heights, n)
    c = rng.integers(0, 4, n)
    z = np.empty(n)
    v = np.empty(n)
    for i in range(n):
        j1, j2 = _signs(int(c[i]))
        st, ct = _sincos(theta[i])
        s = st * COSB + j2 * ct * SINB
        z[i] = a[i] - j1 * s                                    # corner c at height ~a
        _, y = _geom(z[i], st, ct, SINB, COSB, j1, j2)
        u = rng.choice([-1.0, -1.0 + 1e-12, 0.0, 1.0, 1.0 - 1e-12, 5.0, -5.0]) * vrest[i]
        v[i] = u - y * om[i] + (rng.normal() if rng.random() < 0.2 else 0.0)
    return z, v, om, theta, vrest


def _vector_probe(z, v, om, theta, vrest, tol=TOL):
    # the probe rows of the lanes' vectorised search pass, LANES states at a time
    out = np.empty((kernel.N_PROBE, z.size))
    n_lanes = columns.LANES
    for lo in range(0, z.size, n_lanes):
        k = min(n_lanes, z.size - lo)
        col = columns.new_columns()
        rows = col.reshape(columns.N_ROWS, n_lanes)           # a view of the flat columns
        for row, values in ((columns.F_Z, z), (columns.F_V, v), (columns.F_OMEGA, om),
                            (columns.F_THETA, theta), (columns.F_VREST, vrest)):
            rows[row, :k] = values[lo:lo + k]
        columns._pass(col, SINB, COSB, tol, 1000.0)
        out[:, lo:lo + k] = rows[columns.F_PROBE:columns.F_PROBE + kernel.N_PROBE, :k]
    return out


@pytest.mark.parametrize("seed, tol", [(0, TOL), (1, TOL), (2, 1e-4)])
def test_masked_rules_equal_the_corner_loop(seed, tol):
    # tol 1e-4 > 1e-6: then 1e-6 (kernel._NEAR) bounds the contacts, not the tolerance
    z, v, om, theta, vrest = _near_floor_states(seed, 4000)
    got = _vector_probe(z, v, om, theta, vrest, tol)         # the vectorised loop (AVX2)
    n_contact = n_lift = 0
    for i in range(z.size):
        contact, lift, step = _reference(z[i], v[i], om[i], theta[i], vrest[i], tol)
        assert int(got[kernel.Q_CONTACT, i]) == contact, i
        assert int(got[kernel.Q_LIFT, i]) == lift, i
        assert np.float64(got[kernel.Q_STEP, i]).tobytes() == np.float64(step).tobytes(), i
        n_contact += contact != 0
        n_lift += lift != 0
    # the boundaries were reached: contacts, lifting corners and free steps all occur
    assert n_contact > 200 and n_lift > 200 and n_contact + n_lift < z.size - 200


def test_masked_rules_scalar_path_equals_vector_path():
    # kernel.flight_probe (the one-toss path) and the lanes' vectorised loop agree
    from numba import njit

    @njit
    def scalar(z, v, om, theta, vrest, out):
        for i in range(z.size):
            q = kernel.probe_values(z[i], v[i], om[i], theta[i], SINB, COSB, vrest[i], TOL)
            for j in range(kernel.N_PROBE):
                out[j, i] = q[j]

    z, v, om, theta, vrest = _near_floor_states(3, 2000)
    out = np.empty((kernel.N_PROBE, z.size))
    scalar(z, v, om, theta, vrest, out)
    assert out.tobytes() == _vector_probe(z, v, om, theta, vrest).tobytes()


def test_far_from_floor_no_masks_and_step_is_min_root():
    # every corner above 1e-6: no contact, no lift, the step is the smallest eq.-7 root
    z, v, om, theta = np.array([0.9]), np.array([-0.3]), np.array([1.7]), np.array([0.4])
    got = _vector_probe(z, v, om, theta, np.array([1e-9]))
    assert got[kernel.Q_CONTACT, 0] == 0.0 and got[kernel.Q_LIFT, 0] == 0.0
    assert got[kernel.Q_STEP, 0] == _reference(0.9, -0.3, 1.7, 0.4, 1e-9)[2] > 0.0
