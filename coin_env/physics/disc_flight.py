"""Free flight of the disc in closed form and the lower bound of its rim heights.

Units: m = g = 1, half-diagonal 1 (R = cos beta, h = sin beta). See docs/disc3d.md.

Flight (the 3D eqs. 3-5): the centre flies the parabola z(t) = z0 + v t - t^2/2; the
torque-free symmetric top keeps L constant, its axis n turns about L-hat at the rate
Omega_p = |L|/I1, and omega = L/I1 + (1/I3 - 1/I1)(L.n) n = Omega_p L-hat + Omega_s n
with the constant Omega_s = omega3 (1 - I3/I1), omega3 = L.n/I3.

Bound (eqs. 7-8 lifted to 3D): a body point r (|r| <= 1) moves as Q(t) r with
Q(t) = Rot_L(Omega_p t) Rot_n0(Omega_s t) Q0, so every k-th derivative of its height
relative to the centre is at most (Omega_p + |Omega_s|)^k; the second one is also at
most |omega|^2 + |omega_dot|. With K the smaller of the two, each rim point obeys
height(t) >= a + b t - c t^2, c = (1 + K)/2. The rim circle s (centre s h n, s = +-1)
has points s h n + R (cos phi u + sin phi e2), u = the up-slope unit vector of the disc
plane and e2 = n x u (horizontal); the minimum over phi of their bounds is

    F_s(t) = A0 + B0 t - c t^2 - R |w0 + t w1|,  w0 = (S, 0), w1 = (p, q),

S = sin(alpha) = |n_h|, p = (omega x u)_z, q = (omega x e2)_z. F_s is concave, F_s(0) is the
circle's lowest height, and its first positive root bounds that circle's next contact
from below. In a planar launch q = 0, |w0 + t w1| = |S + p t| and F_s is exactly the
smaller of the two 2D corner quadratics of that circle (corner (j1, j2) of eq. 6 is the
rim point +-u of circle s), so the iteration is the 2D kernel's.
"""

import math

from numba import njit

from .disc_params import D_LX, D_LY, D_LZ, D_NX, D_NY, D_NZ, D_T, D_VX, D_VY, D_VZ, D_X, D_Y, D_Z
from .flight import next_root, unit_crossing

_NEWTON = 60


@njit(cache=True, inline="always")
def spin_rates(state, i1, i3):
    """(omega_x, omega_y, omega_z, omega3, Omega_p, Omega_s) of the torque-free symmetric top."""
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    ln = lx * nx + ly * ny + lz * nz
    f = ln * (1.0 / i3 - 1.0 / i1)
    om3 = ln / i3
    return (lx / i1 + f * nx, ly / i1 + f * ny, lz / i1 + f * nz, om3,
            math.sqrt(lx * lx + ly * ly + lz * lz) / i1, om3 * (1.0 - i3 / i1))


@njit(cache=True, inline="always")
def disc_energy(state, i1, i3):
    """E = z + |v|^2/2 + L.omega/2 (eq. 2 in 3D)."""
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    ln = lx * state[D_NX] + ly * state[D_NY] + lz * state[D_NZ]
    vx, vy, vz = state[D_VX], state[D_VY], state[D_VZ]
    rot = (lx * lx + ly * ly + lz * lz) / i1 + (1.0 / i3 - 1.0 / i1) * ln * ln
    return state[D_Z] + 0.5 * (vx * vx + vy * vy + vz * vz) + 0.5 * rot


@njit(cache=True, inline="always")
def renormalise(state):
    """Keep |n| = 1 against round-off (the 3D counterpart of the 2D angle reduction)."""
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    inv = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
    state[D_NX] = nx * inv
    state[D_NY] = ny * inv
    state[D_NZ] = nz * inv


@njit(cache=True, inline="always")
def _turn_axis(state, angle):
    """Rotate n about L-hat by ``angle`` (Rodrigues' formula)."""
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    ll = math.sqrt(lx * lx + ly * ly + lz * lz)
    if ll == 0.0 or angle == 0.0:
        return
    kx, ky, kz = lx / ll, ly / ll, lz / ll
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    c, s = math.cos(angle), math.sin(angle)
    kn = (kx * nx + ky * ny + kz * nz) * (1.0 - c)
    state[D_NX] = nx * c + (ky * nz - kz * ny) * s + kx * kn
    state[D_NY] = ny * c + (kz * nx - kx * nz) * s + ky * kn
    state[D_NZ] = nz * c + (kx * ny - ky * nx) * s + kz * kn
    renormalise(state)


@njit(cache=True, inline="always")
def advance_3d(state, t, i1):
    """Free flight over time t: parabola for the centre, precession of n about L (L constant)."""
    v = state[D_VZ]
    state[D_Z] += t * (v - 0.5 * t)
    state[D_VZ] = v - t
    state[D_X] += state[D_VX] * t
    state[D_Y] += state[D_VY] * t
    state[D_T] += t
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    _turn_axis(state, math.sqrt(lx * lx + ly * ly + lz * lz) / i1 * t)


@njit(cache=True, inline="always")
def drop_to_unit_height_3d(state, i1):
    """Case 1 (eq. 9): fly until z = 1, the highest the centre can be while the disc touches.

    Cancellation-free root; z = 1 and v_z = -sqrt(v_z^2 + 2(z - 1)) exactly, as in 2D.
    """
    t, r = unit_crossing(state[D_Z], state[D_VZ])
    state[D_X] += state[D_VX] * t
    state[D_Y] += state[D_VY] * t
    state[D_T] += t
    state[D_Z] = 1.0
    state[D_VZ] = -r
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    _turn_axis(state, math.sqrt(lx * lx + ly * ly + lz * lz) / i1 * t)


@njit(cache=True, inline="always")
def disc_frame(nx, ny, nz):
    """(S, u, e2): S = sin(alpha) = |n_h|, u the up-slope unit vector of the disc plane
    (u_z = S), e2 = n x u (horizontal). With the face exactly flat (S = 0) u is any unit
    vector of the disc plane."""
    s = math.sqrt(nx * nx + ny * ny)
    if s > 0.0:
        ux, uy, uz = -nz * nx / s, -nz * ny / s, s
    else:
        ux, uy, uz = 1.0, 0.0, 0.0
    return s, ux, uy, uz, ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux


@njit(cache=True, inline="always")
def cross_z(ax, ay, bx, by):
    """(a x b)_z."""
    return ax * by - ay * bx


@njit(cache=True)
def circle_root(a0, b0, c, r, s, p, q):
    """First positive root of F(t) = a0 + b0 t - c t^2 - r |(s + p t, q t)| (concave), a lower
    bound on the next contact of a rim circle.

    F <= each rim point's quadratic, so the smaller root of the two points +-u (the 2D
    corners) is >= the root of F; that is the answer when q = 0 (the planar case).
    Otherwise Newton's method descends from there: on a concave function Newton
    iterates from the right stay >= the root and converge to it monotonically, and
    quadratically unless the root is double (a grazing touch). It stops once F is
    within round-off of 0 or the step is below round-off; after 60 steps (reached only
    near a double root, where the disc touches without approaching) the last iterate
    is returned.
    A circle at or below the floor (a0 - r s <= 0) is treated as at height 0, as in 2D.
    """
    lo_a = a0 - r * s
    shift = -lo_a if lo_a < 0.0 else 0.0          # next_root's clamp of a < 0, for all points
    t_lo = next_root(lo_a + shift, b0 - r * p, c)
    t_up = next_root(a0 + r * s + shift, b0 + r * p, c)
    t = min(t_lo, t_up)
    if q == 0.0 or t == 0.0:
        return t
    scale = 1e-15 * (abs(a0) + r + abs(b0) * t + c * t * t + 1e-300)
    for _ in range(_NEWTON):
        wx = s + p * t
        wy = q * t
        w = math.sqrt(wx * wx + wy * wy)
        f = a0 + shift + t * (b0 - c * t) - r * w
        if f >= -scale:
            return t
        df = b0 - 2.0 * c * t
        if w > 0.0:
            df -= r * (wx * p + wy * q) / w
        if not df < 0.0:
            break
        dt = f / df
        t -= dt
        if not dt > 1e-15 * t:                      # converged to round-off
            break
    return max(t, 0.0)


@njit(cache=True, inline="always")
def curvature_3d(wx, wy, wz, op, os_, i1, i3, nx, ny, nz, lx, ly, lz):
    """(c, w4): c = (1 + K)/2 of the bound and w4 >= |4th derivative| of a body point's height.

    K = min(|omega|^2 + |omega_dot|, (Omega_p + |Omega_s|)^2), with
    omega_dot = Omega_s (omega x n) = Omega_s Omega_p (L-hat x n).
    """
    ll = math.sqrt(lx * lx + ly * ly + lz * lz)
    cx = ly * nz - lz * ny
    cy = lz * nx - lx * nz
    cz = lx * ny - ly * nx
    wdot = abs(os_) * math.sqrt(cx * cx + cy * cy + cz * cz) / i1 if ll > 0.0 else 0.0
    rate = op + abs(os_)
    k = min(wx * wx + wy * wy + wz * wz + wdot, rate * rate)
    r2 = rate * rate
    return 0.5 * (1.0 + k), r2 * r2


@njit(cache=True, inline="always")
def _window_ok(c1, a2, c3, w24, t):
    """c1 + a2 s + c3 s^2 - w24 s^3 >= 0 on [0, t]: its Bernstein coefficients on [0, t] are >= 0."""
    b1 = a2 * t
    b2 = c3 * t * t
    b3 = -w24 * t * t * t
    return (c1 >= 0.0 and c1 + b1 / 3.0 >= 0.0 and c1 + (2.0 * b1 + b2) / 3.0 >= 0.0
            and c1 + b1 + b2 + b3 >= 0.0)


@njit(cache=True)
def lift_window_3d(state, sg, h, r, i1, eps2, t_hint):
    """A time T >= 0 before which no point of rim circle ``sg`` can reach the floor, for a
    circle whose lowest point rests on it while lifting (the 3D ``flight.lift_window``).

    Proven, for every point of the circle at once. The circle's lowest height is exactly
    m(t) = z(t) + sg h n_z(t) - R |n_h(t)|, with n(t) = k (k.n) + a cos(W t) + b sin(W t),
    k = L-hat, a = n - k (k.n), b = k x n, W = Omega_p (the spin about the axis moves no
    point of the circle's lowest height). With P the cubic Taylor polynomial of n at 0,
    |n^(4)| <= W^4 rho (rho = |a|) bounds |n_h - P_h| and |n_z - P_z| by W^4 rho t^4/24.
    |P_h(t)| <= X + Y^2/(2 X) (X, Y its components along n_h and across it, X > 0), or
    <= |n_h| + |P_h'| t + |P_h''/2| t^2 + |P_h'''/6| t^3 (the triangle inequality, any
    tilt, the face-flat one included). So m(t) >= m(0) + t (c1 + a2 t + c3 t^2 - w t^3/24),
    w = (R + h) rho W^4, on [0, T]; T is halved from ``t_hint`` until that cubic has
    non-negative Bernstein coefficients on [0, T]. As in the 2D window, m(0) >= 0, a
    resting normal speed m'(0) in [-u_rest, 0) counts as zero, and so does an envelope
    acceleration m''/2 within eps2/2 below zero (the tolerance of ``corner_lifts``).
    Returns 0.0 if no T down to 2^-40 of the hint is certified.
    """
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    ll = math.sqrt(lx * lx + ly * ly + lz * lz)
    if ll == 0.0 or not t_hint > 0.0:
        return 0.0                                  # n is fixed: m'' = -1, nothing lifts
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    kx, ky, kz = lx / ll, ly / ll, lz / ll
    kn = kx * nx + ky * ny + kz * nz
    ax, ay, az = nx - kn * kx, ny - kn * ky, nz - kn * kz
    bx, by, bz = ky * nz - kz * ny, kz * nx - kx * nz, kx * ny - ky * nx
    om = ll / i1
    o2 = om * om
    o3 = o2 * om
    # rho = |a| = |b| (their computed norms, not sqrt(1 - kn^2), which cancels near L || n)
    rho = max(math.sqrt(ax * ax + ay * ay + az * az), math.sqrt(bx * bx + by * by + bz * bz))
    w24 = (r + h) * rho * o2 * o2 / 24.0
    # z(t) + sg h P_z(t) = z + z1 t + z2 t^2 + z3 t^3
    z1 = state[D_VZ] + sg * h * om * bz
    z2 = -0.5 - 0.5 * sg * h * o2 * az
    z3 = -sg * h * o3 * bz / 6.0
    # P_h' = W b_h, P_h''/2 = -W^2 a_h/2, P_h'''/6 = -W^3 b_h/6
    p1x, p1y = om * bx, om * by
    p2x, p2y = -0.5 * o2 * ax, -0.5 * o2 * ay
    p3x, p3y = -o3 * bx / 6.0, -o3 * by / 6.0
    best = 0.0
    s = math.sqrt(nx * nx + ny * ny)
    ex, ey = (nx / s, ny / s) if s > 0.0 else (1.0, 0.0)
    x1 = p1x * ex + p1y * ey
    tri1 = z1 - r * math.sqrt(p1x * p1x + p1y * p1y)
    # m'(0), the lowest point's normal speed (on a flat face the fastest point's): a resting
    # speed below zero counts as zero, in both forms
    lift = -min(z1 - r * x1 if s > 0.0 else tri1, 0.0)
    # the triangle-inequality form (any tilt)
    c1 = tri1 + lift
    a2 = z2 - r * math.sqrt(p2x * p2x + p2y * p2y)
    c3 = z3 - r * math.sqrt(p3x * p3x + p3y * p3y)
    t = t_hint
    for _ in range(40):
        if _window_ok(c1, a2, c3, w24, t):
            best = t
            break
        t *= 0.5
    if s > 0.0:
        # the form along n_h, exact to third order (c1 = m', m2 = m''/2, c3 = m'''/6):
        # Y^2/(2X) <= Y^2 (1 - xi + 2 xi^2)/(2S), X = S (1 + xi), |xi| <= 1/2
        x2, x3 = p2x * ex + p2y * ey, p3x * ex + p3y * ey
        y1, y2, y3 = p1y * ex - p1x * ey, p2y * ex - p2x * ey, p3y * ex - p3x * ey
        c1 = z1 - r * x1 + lift
        m2 = z2 - r * x2 - 0.5 * r * y1 * y1 / s
        if -0.5 * eps2 <= m2 < 0.0:
            m2 = 0.0
        c3 = z3 - r * x3 - 0.5 * r * (2.0 * y1 * y2 - y1 * y1 * x1 / s) / s
        t = t_hint
        for _ in range(40):
            if t <= best:
                break
            chi = abs(x2) + abs(x3) * t                 # |xi| <= t xi1 on [0, t]
            xi1 = (abs(x1) + chi * t) / s
            if xi1 * t <= 0.5:
                eta = abs(y2) + abs(y3) * t
                al = 2.0 * abs(y1 * y3) + eta * eta
                be = chi / s + 2.0 * xi1 * xi1
                g = (y1 * y1 * be + 2.0 * abs(y1 * y2 * x1) / s + al
                     + t * (2.0 * abs(y1 * y2) * be + al * abs(x1) / s) + t * t * al * be)
                if _window_ok(c1, m2, c3, w24 + 0.5 * r * g / s, t):
                    best = t
                    break
            t *= 0.5
    return best
