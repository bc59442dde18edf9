"""Contact with the floor: impacts (eqs. 10-13), sliding along the collision line
(Fig. 3), its end at a cusp or at lift-off.

Units: g = 1, m = 1, half-diagonal = 1.

Sliding on corner (j1, j2) keeps that corner on the floor. Measured from the
corner's peak theta_p = -j1 pi/2 - j2 beta (where its diagonal stands vertical),
phi = theta - theta_p gives the contact geometry the same form for every corner:
Z = cos(phi), lever arm y = sin(phi). With no friction energy is conserved, so
theta_dot^2 = 2 (E - Z) / (y^2 + k^2) and the end point follows without time
integration. The normal force obeys N (1 + y^2/k^2) = 1 - Z theta_dot^2; it
vanishes at Z = Z_lift = E - sqrt(E^2 - 1 - k^2) (a root of
2 Z (E - Z) = y^2 + k^2 with y^2 = 1 - Z^2). The paper states the normal force
never vanishes; that holds only for E < 1 + k^2/2, so lift-off is detected and
followed by free flight.

Scene effects are compile-time specialisations of these same functions (numba
literal flags, see ``params.py``); with every flag at its default the compiled
code is the paper's:

* ``law`` (``restitution``): gamma constant, or gamma(v) = min(1, gamma0 (|U'|/v_ref)^-p)
  evaluated at the pre-impact normal speed |U'| of the striking corner (units sqrt(g x
  half-diagonal)); p = 0 gives gamma0 exactly (x ** -0.0 == 1.0).
* ``friction``: Coulomb friction at impacts and while a corner slides on the floor
  lives in ``friction.py``; ``slide`` here is the frictionless (closed-form) slide.
* ``rock`` (``slide``, used by the "rest" stop rule): with E < 1 a sliding corner can
  turn back where Z = E before reaching its peak, and slides back to the cusp behind it.
* ``cusp``: CUSP_PAPER lets the corner coming into contact strike alone (paper);
  CUSP_SIMULTANEOUS (``two_point_impulse``, applied by the flight search) lets it
  strike together with the corner that rests on the floor; CUSP_PLASTIC (``slide``)
  ends the slide with a perfectly plastic two-point contact (V = omega = 0). The
  paper says only that Feldberg et al. (ref. 7) continue differently; their rule is
  not stated there, and neither alternative is claimed to be theirs.
"""

import math

import numpy as np
from numba import njit

from .codes import CUSP, FLIGHT, LIFTOFF
from .flight import TWO_PI, corner_signs, reduce_angle
from .params import (C_CUSPS, C_LIFTOFFS, CUSP_PLASTIC, LAW_POWER, P_BETA, P_COSB, P_EXPONENT,
                     P_GAMMA, P_K2, P_REST_TOL, P_SINB, P_V_REF, P_WITH_TIME, S_CORNER, S_MODE,
                     S_OMEGA, S_T, S_THETA, S_V, S_Z, STOP_REST)

HALF_PI = 0.5 * math.pi
QUARTER_PI = 0.25 * math.pi

# Gauss-Legendre nodes for the sliding time (reported only; never used by the dynamics).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


@njit(cache=True, inline="always")
def energy(state, k2):
    """Mechanical energy, eq. (2): E = Z + V^2/2 + k^2 omega^2/2."""
    return energy_of(state[S_Z], state[S_V], state[S_OMEGA], k2)


@njit(cache=True, inline="always")
def energy_of(z, v, om, k2):
    """``energy`` of (Z, V, omega)."""
    return z + 0.5 * v * v + 0.5 * k2 * om * om


@njit(cache=True, inline="always")
def apply_impulse(state, y, u, k2, e):
    """Impact at a corner with lever arm y and vertical velocity u < 0, eqs. (10)-(11).

    With restitution e the corner leaves with u'' = -e u; e = 0 is the plastic
    projection that starts sliding. The energy change is eq. (13).
    """
    state[S_V], state[S_OMEGA] = impulsed(state[S_V], state[S_OMEGA], y, u, k2, e)


@njit(cache=True, inline="always")
def impulsed(v, om, y, u, k2, e):
    """``apply_impulse`` on (V, omega): (V, omega) after the impact."""
    f = (1.0 + e) * u / (k2 + y * y)
    return v - k2 * f, om - y * f         # eqs. (10), (11)


@njit(cache=True)
def two_point_impulse(state, yb, ub, ya, ua, k2, e):
    """Simultaneous impact of corner b (striking, ub < 0) and corner a (on the floor, ua ~ 0).

    Newton's law at both contacts (CUSP_SIMULTANEOUS): impulses Pa, Pb >= 0 with
    U'' = -e U' at each, where an impulse P at lever arm y changes a corner at
    lever arm y' by P (1 + y y'/k^2). If that needs Pa < 0 (corner a would lift
    anyway, e.g. at the edge cusp where |y| < k), b strikes alone, as in the paper.
    A rising corner a (ua > 0) is only kept from being pulled (target 0). Returns
    (Pb, Pa). For ua <= 0 the energy change sum P (1 - e) U'/2 is <= 0; a resting
    corner (|ua| <= the accumulation threshold) can add at most Pa ua. With friction
    the kernel adds each corner's tangential impulse afterwards, one after the other.
    """
    ua = min(ua, 0.0)
    maa = 1.0 + ya * ya / k2
    mbb = 1.0 + yb * yb / k2
    mab = 1.0 + ya * yb / k2
    da = -(1.0 + e) * ua
    db = -(1.0 + e) * ub
    det = maa * mbb - mab * mab
    pa = (mbb * da - mab * db) / det
    pb = (maa * db - mab * da) / det
    if not (pa >= 0.0 and pb >= 0.0):
        pa = 0.0
        pb = db / mbb
    state[S_V] += pa + pb
    state[S_OMEGA] += (ya * pa + yb * pb) / k2
    return pb, pa


@njit(cache=True)
def rest_energy(theta, params):
    """Energy of the coin at rest in the basin of theta: cos(beta) on edge, sin(beta) flat."""
    r = theta % math.pi
    if abs(r - HALF_PI) < params[P_BETA]:
        return params[P_COSB]
    return params[P_SINB]


@njit(cache=True, inline="always")
def settled(e, theta, params, stop):
    """The energy stop rules on E (with friction: E + Vx^2/2) at orientation theta.

    STOP_REST: E <= E_rest + rest_tol; otherwise (the paper, Sec. II) E < 1.
    Used by kernel.is_fixed and, between integration steps, by friction.slide_friction.
    """
    if stop == STOP_REST:
        return e <= rest_energy(theta, params) + params[P_REST_TOL]
    return e < 1.0


@njit(cache=True)
def restitution(u, params, law=0):
    """Coefficient of restitution for a corner striking with normal speed u < 0.

    law = LAW_CONSTANT: the paper's constant gamma. law = LAW_POWER:
    gamma(v) = min(1, gamma0 (|u| / v_ref)^-p), with gamma0 in P_GAMMA.
    """
    if law == LAW_POWER:
        g = params[P_GAMMA] * (abs(u) / params[P_V_REF]) ** (-params[P_EXPONENT])
        return min(1.0, g)
    return params[P_GAMMA]


@njit(cache=True)
def _turn_time(e, k2, phi_a, phi_t):
    """Sliding time between phi_a and the turning point phi_t (cos phi_t = E < 1).

    phi = phi_t + (phi_a - phi_t) s^2 removes the inverse-square-root singularity.
    """
    span = phi_a - phi_t
    acc = 0.0
    for i in range(_GL_X.shape[0]):
        s = 0.5 * (_GL_X[i] + 1.0)
        p = phi_t + span * s * s
        sp = math.sin(p)
        gap = e - math.cos(p)
        if gap > 0.0:
            acc += _GL_W[i] * 2.0 * s * math.sqrt((sp * sp + k2) / (2.0 * gap))
    return 0.5 * abs(span) * acc


@njit(cache=True)
def _slide_time(e, k2, phi0, phi1):
    """Elapsed sliding time, int |dphi| sqrt((sin^2 phi + k^2) / (2 (E - cos phi))).

    For E > 1 with w = sin(phi/2), E - cos phi = (E - 1) + 2 w^2, and the substitution
    w = sqrt((E - 1)/2) sinh(s) turns the integrand into sqrt(sin^2 phi + k^2) / cos(phi/2)
    (sin phi = 2 w cos(phi/2)) over ds: bounded and smooth even when E - 1 is tiny and
    the slide passes over the peak phi = 0, where the phi integrand has a peak of width
    sqrt(E - 1) (the turning point's singularity in the limit E -> 1). Gauss-Legendre on
    pieces of length <= 1 in s. For E <= 1 (a slide away from the peak, "rest" rule) the
    phi integrand is smooth: Gauss-Legendre in phi, split at phi = 0.
    """
    lo, hi = min(phi0, phi1), max(phi0, phi1)
    total = 0.0
    if e > 1.0:
        c = math.sqrt(0.5 * (e - 1.0))
        s_lo = math.asinh(math.sin(0.5 * lo) / c)
        s_hi = math.asinh(math.sin(0.5 * hi) / c)
        pieces = max(1, int(math.ceil(s_hi - s_lo)))
        width = (s_hi - s_lo) / pieces
        for j in range(pieces):
            mid = s_lo + (j + 0.5) * width
            acc = 0.0
            for i in range(_GL_X.shape[0]):
                w = c * math.sinh(mid + 0.5 * width * _GL_X[i])
                cw2 = 1.0 - w * w                      # cos^2(phi/2)
                if cw2 > 0.0:
                    acc += _GL_W[i] * math.sqrt((4.0 * w * w * cw2 + k2) / cw2)
            total += 0.5 * width * acc
        return total
    cuts = (lo, 0.0, hi) if lo < 0.0 < hi else (lo, hi, hi)
    for s in range(2):
        a, b = cuts[s], cuts[s + 1]
        if b <= a:
            continue
        half, mid = 0.5 * (b - a), 0.5 * (b + a)
        acc = 0.0
        for i in range(_GL_X.shape[0]):
            p = mid + half * _GL_X[i]
            sp = math.sin(p)
            acc += _GL_W[i] * math.sqrt((sp * sp + k2) / (2.0 * (e - math.cos(p))))
        total += half * acc
    return total


@njit(cache=True)
def slide(state, counters, params, rock=0, cusp=0):
    """Slide on the contact corner to the end of its collision-line segment (Fig. 3).

    Returns LIFTOFF where the normal force vanishes first, otherwise CUSP at
    theta = n pi/2, where the paper lets the corner coming into contact strike
    (the strike is found by the next flight search as a zero-time impact).
    Sets the mode back to FLIGHT either way.

    Flags (compile-time): ``rock`` handles E < 1 (reached only under the "rest"
    stop rule): a corner sliding up towards its peak turns where Z = E and slides
    back to the cusp behind it. ``cusp`` = CUSP_PLASTIC ends a slide at a cusp
    with a plastic two-point contact (V = omega = 0).
    """
    beta, k2 = params[P_BETA], params[P_K2]
    c = int(state[S_CORNER])
    j1, j2 = corner_signs(c)
    e = energy(state, k2)
    theta0 = state[S_THETA]
    sigma = 1.0 if state[S_OMEGA] >= 0.0 else -1.0

    # peak-relative coordinate, wrapped to (-pi, pi], clamped to the corner's segment
    phi0 = theta0 - (-j1 * HALF_PI - j2 * beta)
    phi0 -= TWO_PI * math.floor((phi0 + math.pi) / TWO_PI)
    seg_lo = j2 * (beta - QUARTER_PI) - QUARTER_PI
    seg_hi = seg_lo + HALF_PI
    phi0 = min(max(phi0, seg_lo), seg_hi)

    if rock:
        if e < 1.0 and sigma * phi0 < 0.0:
            # E < 1: rocks up to the turning point Z = E and back to the cusp behind it
            phi_t = -sigma * math.acos(e)
            phi1 = seg_lo if sigma > 0.0 else seg_hi
            if params[P_WITH_TIME] != 0.0:
                state[S_T] += _turn_time(e, k2, phi0, phi_t) + _turn_time(e, k2, phi1, phi_t)
            sigma = -sigma
            z = math.cos(phi1)
            y = math.sin(phi1)
            rate = sigma * math.sqrt(max(2.0 * (e - z), 0.0) / (y * y + k2))
            state[S_THETA] = theta0 + (phi1 - phi0)
            reduce_angle(state)
            state[S_Z] = z
            if cusp == CUSP_PLASTIC:
                state[S_V] = 0.0
                state[S_OMEGA] = 0.0
            else:
                state[S_V] = -y * rate
                state[S_OMEGA] = rate
            state[S_MODE] = FLIGHT
            counters[C_CUSPS] += 1
            return CUSP

    dist = (seg_hi - phi0) if sigma > 0.0 else (phi0 - seg_lo)
    event = CUSP
    k1 = 1.0 + k2
    if e * e > k1 and sigma * phi0 < 0.0:      # approaching the peak: Z rises
        z_lift = k1 / (e + math.sqrt(e * e - k1))
        if z_lift < 1.0:
            d_lift = sigma * (-sigma * math.acos(z_lift) - phi0)
            if d_lift < 0.0:
                d_lift = 0.0                   # already past it: lifts off at once
            if d_lift < dist:
                dist = d_lift
                event = LIFTOFF

    phi1 = phi0 + sigma * dist
    z = math.cos(phi1)
    y = math.sin(phi1)
    rate = sigma * math.sqrt(max(2.0 * (e - z), 0.0) / (y * y + k2))
    if params[P_WITH_TIME] != 0.0 and dist > 0.0:
        state[S_T] += _slide_time(e, k2, phi0, phi1)
    state[S_THETA] = theta0 + sigma * dist
    reduce_angle(state)
    state[S_Z] = z
    state[S_V] = -y * rate                     # the contact corner keeps U = 0
    state[S_OMEGA] = rate
    if cusp == CUSP_PLASTIC:
        if event == CUSP:                      # plastic two-point contact: both corners stick
            state[S_V] = 0.0
            state[S_OMEGA] = 0.0
    state[S_MODE] = FLIGHT
    if event == LIFTOFF:
        counters[C_LIFTOFFS] += 1
    else:
        counters[C_CUSPS] += 1
    return event
