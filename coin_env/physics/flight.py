"""Free flight and the search for the next contact, eqs. (3)-(9).

Units: g = 1, m = 1, half-diagonal = 1. Corner (j1, j2), j1, j2 in {-1, +1}, has
height a = Z + j1 sin(theta + j2 beta) (eq. 6) and lever arm y = j1 cos(theta + j2 beta)
(eq. 12); its vertical velocity is U = V + y omega. Corner index c = 2*(j1 > 0) + (j2 > 0).
"""

import math

import numpy as np
from numba import njit

from .params import S_OMEGA, S_T, S_THETA, S_TURNS, S_V, S_Z

TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / TWO_PI


@njit(cache=True, inline="always")
def corner_signs(c):
    """(j1, j2) of corner index c."""
    return (1.0 if c >= 2 else -1.0), (1.0 if c % 2 == 1 else -1.0)


@njit(cache=True, inline="always")
def corner_geometry(z, st, ct, sinb, cosb, j1, j2):
    """Height a and lever arm y of corner (j1, j2) from one shared sin/cos pair (eqs. 6, 12)."""
    s = st * cosb + j2 * ct * sinb      # sin(theta + j2 beta)
    co = ct * cosb - j2 * st * sinb     # cos(theta + j2 beta)
    return z + j1 * s, j1 * co


@njit(cache=True, inline="always")
def next_root(a, b, c):
    """Smallest positive root of a + b t - c t**2 with c > 0 (eqs. 7, 9).

    Cancellation-free: for b < 0 (corner approaching) the textbook form would
    subtract nearly equal numbers. A resting corner (a <= 0, b <= 0) gives 0.
    """
    if a < 0.0:
        a = 0.0
    d = math.sqrt(b * b + 4.0 * a * c)
    if b < 0.0:
        return 2.0 * a / (d - b)
    return (b + d) / (2.0 * c)


@njit(cache=True, inline="always")
def next_root_select(a, b, c, c4):
    """``next_root`` without branches: the same operations, its clamp of a < 0 and its
    choice on the sign of b as selects (the vectorised flight probe, kernel.probe_values).

    ``c4`` is 4 c, computed once for the four corners: a c4 is next_root's 4 a c bit for
    bit (4 a and 4 c are exact, so both products round the same number)."""
    a = 0.0 if a < 0.0 else a
    d = math.sqrt(b * b + a * c4)
    neg = b < 0.0
    return (2.0 * a if neg else b + d) / (d - b if neg else 2.0 * c)


# fdlibm's minimax polynomials for sin and cos on [-pi/4, pi/4] (__kernel_sin, __kernel_cos)
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_PIO2_HI = 1.57079632673412561417e+00      # first 33 bits of pi/2: q * _PIO2_HI is exact
_PIO2_LO = 6.07710050650619224932e-11      # pi/2 - _PIO2_HI
_TWO_OVER_PI = 0.6366197723675814


@njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) of a reduced angle 0 <= x < 2 pi (the domain: -pi/4 <= x < 9 pi/4)
    from one argument reduction.

    Cody-Waite reduction by the nearest multiple q of pi/2 (two-part constant, exact
    product for q <= 4) and fdlibm's polynomials, evaluated by Estrin's scheme (short
    dependency chains); agrees with libm's sin and cos to 2.2e-16 absolute.
    """
    q = np.floor(x * _TWO_OVER_PI + 0.5)   # a float (math.floor gives an int in numba)
    r = (x - q * _PIO2_HI) - q * _PIO2_LO
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    ps = (_S1 + r2 * _S2) + r4 * (_S3 + r2 * _S4) + r8 * (_S5 + r2 * _S6)
    pc = (_C1 + r2 * _C2) + r4 * (_C3 + r2 * _C4) + r8 * (_C5 + r2 * _C6)
    s = r + r * r2 * ps
    c = 1.0 - 0.5 * r2 + r4 * pc
    # quadrant q (0..4 on the domain; 4 is 0), selected without branches and without
    # converting q to an integer (AVX2 has no vector double -> int64): q = 0: (s, c),
    # 1: (c, -s), 2: (-s, -c), 3: (-c, s); the signs by selects of -x (the same number as
    # the factor -1 of earlier versions). Outside the domain (-pi/4 <= x < 9 pi/4) the
    # signs would be wrong; the kernel's angles are reduced (``reduced``, exact for the launch range's
    # |theta| <= params.THETA_DROP_MAX; tests/physics/test_core_defects.py). q mod 4 as a
    # float would lift the restriction but measured 6-9 % slower (docs/speed.md)
    odd = (q == 1.0) | (q == 3.0)
    sin_x = c if odd else s
    cos_x = s if odd else c
    sin_x = -sin_x if (q >= 2.0) & (q <= 3.0) else sin_x
    cos_x = -cos_x if (q >= 1.0) & (q <= 2.0) else cos_x
    return sin_x, cos_x


@njit(cache=True, inline="always")
def corner_lifts(d2, jerk, eps2):
    """A corner touching the floor leaves it: its free acceleration d2 = -1 + Z_c omega^2
    exceeds eps2, or d2 is within eps2 of 0 and its jerk is positive. The one rule of
    the flight search (kernel._corner_rules), of sliding with friction (friction._lifting)
    and of the disc's contact search. Without branches (the probe evaluates it for 16
    lanes at once)."""
    return (d2 > eps2) | ((d2 >= -eps2) & (jerk > 0.0))


@njit(cache=True)
def lift_window(b, d2, d3, w4):
    """A time T > 0 before which a corner touching the floor cannot return to it.

    The corner height obeys h(s) >= a + b s + d2 s^2/2 + d3 s^3/6 - w4 s^4/24
    (Taylor's theorem; |h''''| <= omega^4 = w4, a >= 0). Each positive term
    dominates the negative ones up to a time; the largest such time, halved, is
    returned. Terms within round-off of zero count as zero. Used only for
    corners that rest on the floor while lifting (after sliding, cusps and
    lift-off), where the paper's bound (eq. 7) gives a zero step and would stall.
    Returns 0.0 if no term is positive.
    """
    if w4 <= 0.0:
        return 0.0
    bp = b if b > 0.0 else 0.0
    d2p = d2 if d2 > 0.0 else 0.0
    t = 0.0
    if d3 >= 0.0:
        # all lower-order terms non-negative: term_i >= w4 s^4/24 up to T_i
        if d2p > 0.0:
            t = max(t, math.sqrt(12.0 * d2p / w4))
        if d3 > 0.0:
            t = max(t, 4.0 * d3 / w4)
        if bp > 0.0:
            y = 24.0 * bp / w4
            if not y < _CUBE_BELOW * (t * t * t):       # else its cube root is below t
                t = max(t, y ** (1.0 / 3.0))
    else:
        n3 = -d3
        # each of the two negative terms takes at most half of the positive one
        t2 = 0.0
        if d2p > 0.0:
            t2 = min(1.5 * d2p / n3, math.sqrt(6.0 * d2p / w4))
        if bp > 0.0:
            t1 = math.sqrt(3.0 * bp / n3)
            if t1 > t2:
                # min(t1, cube root) can exceed t2 only if t1 does; otherwise the maximum
                # is t2 whatever the cube root: the same number without the pow call (half
                # the nickel's lift windows; x1.012 per toss, docs/speed.md)
                y = 12.0 * bp / w4
                if y > _CUBE_ABOVE * (t1 * t1 * t1):    # the cube root is above t1
                    t = t1
                elif not y < _CUBE_BELOW * (t2 * t2 * t2):  # else the maximum is t2
                    t = min(t1, y ** (1.0 / 3.0))
        t = max(t, t2)
    return 0.5 * t


# lift_window's cube roots, y ** (1/3), decide nothing where y is this far from c^3 for
# the number c they are compared with: the cube root is then below (above) c. pow with the
# rounded exponent 1/3 is within 1.5e-14 of the true cube root for any double y (1.9e-17
# |ln y| + an ulp), c^3 within 3 ulp of its value: 1e-12 leaves a margin of 20 in the root
_CUBE_BELOW = 1.0 - 1e-12
_CUBE_ABOVE = 1.0 + 1e-12


@njit(cache=True, inline="always")
def reduced(th, turns):
    """(theta, turns) with theta reduced to [0, 2 pi) and its whole turns added to turns.

    Without branches (the lanes' vectorised flight runs it for every lane): the reduction
    is computed always and kept, by selects, only for an angle outside the range, so an
    angle inside it is returned as it was, bit for bit (and turns + 0.0: turns are whole
    numbers from 0.0, never -0.0).
    """
    n = np.floor(th * _INV_TWO_PI)      # off by one at most next to a multiple: fixed below
    r = th - n * TWO_PI
    hi = r >= TWO_PI
    r = r - TWO_PI if hi else r
    n = n + 1.0 if hi else n
    lo = r < 0.0
    r = r + TWO_PI if lo else r
    n = n - 1.0 if lo else n
    out = (th >= TWO_PI) | (th < 0.0)
    return (r if out else th), turns + (n if out else 0.0)


@njit(cache=True, inline="always")
def reduce_angle(state):
    """Reduce theta to [0, 2 pi), counting whole turns separately (``reduced``)."""
    state[S_THETA], state[S_TURNS] = reduced(state[S_THETA], state[S_TURNS])


@njit(cache=True, inline="always")
def flown(t_now, z, v, th, om, turns, t):
    """(t, Z, V, theta, turns) after free flight over time t, eqs. (3)-(5) (``advance``)."""
    th, turns = reduced(th + om * t, turns)
    return t_now + t, z + t * (v - 0.5 * t), v - t, th, turns


@njit(cache=True, inline="always")
def advance(state, t):
    """Free flight over time t, eqs. (3)-(5) (``flown``)."""
    (state[S_T], state[S_Z], state[S_V], state[S_THETA],
     state[S_TURNS]) = flown(state[S_T], state[S_Z], state[S_V], state[S_THETA],
                              state[S_OMEGA], state[S_TURNS], t)


@njit(cache=True, inline="always")
def unit_speed(z, v):
    """The speed at which free flight from (Z, V) crosses Z = 1: sqrt(V^2 + 2(Z - 1)) (eq. 9)."""
    return math.sqrt(v * v + 2.0 * (z - 1.0))


@njit(cache=True, inline="always")
def unit_crossing(z, v):
    """(t, r): the time of free flight from (Z, V) to its falling crossing of Z = 1, and the
    speed there (``unit_speed``); cancellation-free: t = V + r rising, 2(Z - 1)/(r - V)
    falling (the 2D and 3D Case 1; the lanes' excursion uses the rising form)."""
    r = unit_speed(z, v)
    t = v + r if v >= 0.0 else 2.0 * (z - 1.0) / (r - v)
    return t, r


@njit(cache=True, inline="always")
def drop_to_unit_height(state):
    """Case 1 (eq. 9): fly until Z = 1 falling, the highest a corner can be when touching.

    From Z > 1 (any V), or from Z <= 1 rising with an apex above 1 (then the later
    crossing t = V + sqrt(V^2 + 2(Z - 1)): the flight search calls it once no corner
    can touch before the centre passes Z = 1 on its way up). Uses the cancellation-free
    root and sets Z = 1 and V = -sqrt(V^2 + 2(Z - 1)) exactly, so huge drops lose no
    precision.
    """
    t, r = unit_crossing(state[S_Z], state[S_V])
    state[S_THETA] += state[S_OMEGA] * t
    state[S_T] += t
    state[S_Z] = 1.0
    state[S_V] = -r
    reduce_angle(state)
