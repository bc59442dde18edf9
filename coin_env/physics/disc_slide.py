"""Frictionless sliding of the disc on one rim point: a one-degree-of-freedom motion in the tilt.

Units: m = g = 1, half-diagonal 1. See docs/disc3d.md.

The normal force is vertical and acts at the lowest point, which lies in the plane of n
and z: the horizontal velocity, L_z, omega3 = L.n/I3 (b = I3 omega3 = L.n) and the energy
are conserved. With alpha the tilt (cos alpha = n_z) and phi the azimuth of n, the
centre height is g(alpha) = c_s h cos(alpha) + R sin(alpha) (c_s = +1 on the segment
alpha in [0, pi/2], -1 on [pi/2, pi]), L_z = I1 phi_dot sin^2(alpha) + b cos(alpha), and

    (I1 + g'^2) alpha_dot^2 / 2 + V(alpha) = E_red,
    V = g + q^2 / (2 I1),  q = (L_z - b cos alpha) / sin alpha,
    E_red = E - v_h^2/2 - b^2/(2 I3).

Differentiating gives alpha_ddot, and the normal force is N = 1 + z_ddot =
1 + (g'' alpha_dot^2 I1 - g' V') / (I1 + g'^2). With L_z = b = 0 (the planar case) this is
the 2D slide: theta_dot^2 = 2(E - Z)/(y^2 + k^2) and N (1 + y^2/k^2) = 1 - Z theta_dot^2.

The slide ends at the first of: a cusp (a face flat: the whole lower circle within half
the contact tolerance of the floor, alpha = asin(contact_tol / 4R) from 0 or pi; alpha = pi/2:
the axis horizontal), lift-off (N = 0), or a turning point (alpha_dot = 0, possible in 3D
through the centrifugal term q^2/(2 I1); the slide then reverses). The first root of K or
N along the sweep is found by ``disc_tilt.first_root`` (certified interval enclosures, no
sampled scan) and refined by bisection to round-off. Time and the azimuth
turned are quadratures in alpha, computed only for traces (with_time): by the
symmetry about the vertical the azimuth changes no outcome.
"""

import math

import numpy as np
from numba import njit

from .codes import BUDGET, CUSP, FLIGHT, LIFTOFF, TURN
from .disc_flight import disc_energy, renormalise
from .disc_impact import outcome_3d
from .disc_tilt import bisect_root, first_root, tilt_terms
from .disc_params import (C_CUSPS, C_LIFTOFFS, C_TURNS, D_AMAX, D_AMIN, D_CONTACT, D_LX, D_LY, D_LZ,
                          D_MODE, D_NX, D_NY, D_NZ, D_T, D_TRAPPED, D_TURN_A, D_VX, D_VY, D_VZ, D_X,
                          D_Y, D_Z, Q_BETA, Q_CONTACT_TOL, Q_H, Q_I1, Q_I3, Q_MAX_ITER, Q_R,
                          Q_WITH_TIME)

HALF_PI = 0.5 * math.pi
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


@njit(cache=True)
def _quadrature(a0, a1, cs, h, r, i1, lz, b, ered):
    """(time, azimuth) turned while the tilt goes from a0 to a1: int da / |a_dot|, int phi_dot da / |a_dot|.

    a = a0 + (a1 - a0) w(s), w = s^2 (3 - 2 s), removes the inverse-square-root ends at turning points.
    """
    dt = 0.0
    dphi = 0.0
    span = a1 - a0
    if span == 0.0:
        return 0.0, 0.0
    for i in range(_GL_X.shape[0]):
        s = 0.5 * (_GL_X[i] + 1.0)
        a = a0 + span * s * s * (3.0 - 2.0 * s)
        jac = abs(span) * 6.0 * s * (1.0 - s)
        k, _, _, _, m, q, _ = tilt_terms(a, cs, h, r, i1, lz, b, ered)
        if k <= 0.0:
            continue
        inv_rate = math.sqrt(m / (2.0 * k))
        sa = math.sin(a)
        dt += 0.5 * _GL_W[i] * jac * inv_rate
        if sa > 0.0:
            dphi += 0.5 * _GL_W[i] * jac * inv_rate * q / (i1 * sa)
    return dt, dphi


@njit(cache=True)
def _periodic(state, a_turn, beta):
    """Detect a periodic tilt: the same turning point again with no impact or lift-off between.

    Between impacts and lift-offs the motion conserves energy, L_z and omega3 (the only
    losses are the residual normal speeds <= the accumulation threshold removed when a
    slide starts), and a turning point (alpha, alpha_dot = 0, on the floor) fixes the state
    up to a rotation about the vertical: returning to it repeats the motion for ever.
    Sets D_TRAPPED to 1 if the tilts visited lie in one basin, 2 if they span two.
    """
    if state[D_TURN_A] < 0.0:
        state[D_TURN_A] = a_turn
        state[D_AMIN] = a_turn
        state[D_AMAX] = a_turn
    elif abs(a_turn - state[D_TURN_A]) <= 1e-9:
        # the basins are intervals of the tilt: one basin iff both ends lie in it
        same = (outcome_3d(math.cos(state[D_AMIN]), beta)
                == outcome_3d(math.cos(state[D_AMAX]), beta))
        state[D_TRAPPED] = 1.0 if same else 2.0


@njit(cache=True)
def slide_3d(state, counters, params):
    """Slide on the lowest rim point to the next cusp, lift-off or turning point.

    Returns CUSP, LIFTOFF (mode back to FLIGHT; the flight search then finds the strike of
    the point coming into contact, or free flight) or TURN (mode stays SLIDING).
    """
    h, r, i1, i3 = params[Q_H], params[Q_R], params[Q_I1], params[Q_I3]
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    # the lower circle slides: -h n on alpha in [0, pi/2] (c_s = +1), +h n on [pi/2, pi]
    if nz != 0.0:
        cs = 1.0 if nz > 0.0 else -1.0
    else:
        cs = 1.0 if state[D_CONTACT] == 0.0 else -1.0
    # the face-flat end of the segment: where the whole lower circle comes within half the
    # contact tolerance of the floor, the flight search's face-flat contact (a turning point
    # closer to flat than that, from a rounding-level L_z - b, would skip the flat cusp)
    a_flat = math.asin(min(1.0, 0.25 * params[Q_CONTACT_TOL] / r))
    if cs > 0.0:
        seg_lo, seg_hi = a_flat, HALF_PI
    else:
        seg_lo, seg_hi = HALF_PI, math.pi - a_flat
    s = math.sqrt(nx * nx + ny * ny)
    # tilt rate from n_dot = L x n / I1 (n_z = cos alpha)
    n1x, n1y, n1z = (ly * nz - lz * ny) / i1, (lz * nx - lx * nz) / i1, (lx * ny - ly * nx) / i1
    if s > 0.0:
        hx, hy = nx / s, ny / s
        adot = -n1z / s
    else:                                               # face exactly flat: the tilt leaves along n_dot
        nh = math.sqrt(n1x * n1x + n1y * n1y)
        hx, hy = (n1x / nh, n1y / nh) if nh > 0.0 else (1.0, 0.0)
        adot = nh if nz > 0.0 else -nh
    a0 = min(max(math.atan2(s, nz), seg_lo), seg_hi)
    b = lx * nx + ly * ny + lz * nz                     # I3 omega3
    vx, vy = state[D_VX], state[D_VY]
    ered = disc_energy(state, i1, i3) - 0.5 * (vx * vx + vy * vy) - 0.5 * b * b / i3
    k0, n0, _, _, m0, _, v10 = tilt_terms(a0, cs, h, r, i1, lz, b, ered)
    at_turn = not abs(adot) > 1e-12 * (1.0 + math.sqrt(n1x * n1x + n1y * n1y + n1z * n1z))
    if not at_turn:
        sigma = 1.0 if adot > 0.0 else -1.0
    else:                                               # at a turning point: alpha_ddot = -V'/M
        sigma = -1.0 if v10 > 0.0 else 1.0
    dist = (seg_hi - a0) if sigma > 0.0 else (a0 - seg_lo)

    event = CUSP
    a1 = seg_hi if sigma > 0.0 else seg_lo              # the segment's end: the exact cusp
    if n0 < -1e-12:
        a1 = a0                                         # already past lift-off: leaves at once
        event = LIFTOFF
    elif dist > 0.0:
        status, prev, aj, kj, nj = first_root(a0, a1, sigma, cs, h, r, i1, lz, b, ered,
                                              int(params[Q_MAX_ITER]))
        if status < 0:
            return BUDGET                               # state unchanged: the toss is truncated
        if status > 0:
            # [prev, aj] brackets the first root (disc_tilt.first_root): refine to round-off
            a_turn = aj
            a_lift = aj
            if kj < 0.0:
                lo, _ = bisect_root(prev, aj, 0, cs, h, r, i1, lz, b, ered)
                a_turn = lo
            if nj < 0.0:
                _, hi = bisect_root(prev, aj, 1, cs, h, r, i1, lz, b, ered)
                a_lift = hi
            # the first along the slide: both lie in [prev, aj], so compare distances from a0
            if kj < 0.0 and (nj >= 0.0 or sigma * (a_turn - a_lift) <= 0.0):
                a1, event = a_turn, TURN
            else:
                a1, event = a_lift, LIFTOFF

    k1, _, g, g1, m1, q1, _ = tilt_terms(a1, cs, h, r, i1, lz, b, ered)
    rate = 0.0 if event == TURN else sigma * math.sqrt(2.0 * max(k1, 0.0) / m1)
    if params[Q_WITH_TIME] != 0.0:
        dt, dphi = _quadrature(a0, a1, cs, h, r, i1, lz, b, ered)
        state[D_T] += dt
        state[D_X] += vx * dt
        state[D_Y] += vy * dt
        c, sn = math.cos(dphi), math.sin(dphi)
        hx, hy = c * hx - sn * hy, sn * hx + c * hy
    ca, sa = math.cos(a1), math.sin(a1)
    if a1 == HALF_PI:
        ca = 0.0                                        # the exact cusp of the axis-horizontal segment
    kx, ky = -hy, hx                                    # k = z x h
    nx, ny, nz = sa * hx, sa * hy, ca
    # n_dot = alpha_dot (cos a h - sin a z) + sin a phi_dot k, with sin a phi_dot = q / I1
    w = q1 / i1 if sa > 0.0 else 0.0
    d1x, d1y, d1z = rate * ca * hx + w * kx, rate * ca * hy + w * ky, -rate * sa
    state[D_NX], state[D_NY], state[D_NZ] = nx, ny, nz
    renormalise(state)
    # L = I1 (n x n_dot) + b n
    state[D_LX] = i1 * (ny * d1z - nz * d1y) + b * nx
    state[D_LY] = i1 * (nz * d1x - nx * d1z) + b * ny
    state[D_LZ] = lz                                    # conserved exactly (= I1 (n x n_dot)_z + b n_z)
    state[D_Z] = g
    state[D_VZ] = g1 * rate                             # the contact point keeps zero normal speed
    if state[D_TURN_A] >= 0.0:
        state[D_AMIN] = min(state[D_AMIN], a0, a1)
        state[D_AMAX] = max(state[D_AMAX], a0, a1)
    if event == TURN:
        counters[C_TURNS] += 1
        _periodic(state, a1, params[Q_BETA])
        return TURN
    state[D_MODE] = FLIGHT
    if event == LIFTOFF:
        state[D_TURN_A] = -1.0
        counters[C_LIFTOFFS] += 1
    else:
        counters[C_CUSPS] += 1
    return event
