"""Impacts of the disc (eqs. 10-13 in 3D), the stop rule and the outcome.

Units: m = g = 1, half-diagonal 1. See docs/disc3d.md for the derivations.

An impulse P z-hat at the contact point r (relative to the centre) changes v_z by P and
L by P (r x z-hat). Newton's law on the contact point's normal speed u,
u'' = -gamma u', gives P = -(1 + gamma) u / (1 + (r x z)^T I^-1 (r x z)) with the full
inertia tensor, I^-1 x = x/I1 + (1/I3 - 1/I1)(x.n) n. Since (r x z)_z = 0, L_z is
conserved; the horizontal momentum is (the impulse is vertical); and for the lowest
point, which lies in the plane of n and z, (r x z).n = 0, so omega3 = L.n/I3 is too.
In the planar case this is eqs. (10)-(11) with k^2 = I1 and y = the lever arm.
"""

import math

from numba import njit

from .codes import EDGE, HEADS, TAILS
from .disc_flight import disc_energy
from .disc_params import (D_LX, D_LY, D_LZ, D_NX, D_NY, D_NZ, D_TRAPPED, D_VX, D_VY, D_VZ, Q_EXPONENT,
                          Q_GAMMA, Q_H, Q_I1, Q_I3, Q_R, Q_V_REF)


@njit(cache=True, inline="always")
def normal_speed(state, wx, wy, rx, ry, rz):
    """Vertical velocity of the body point at r: v_z + (omega x r)_z."""
    return state[D_VZ] + wx * ry - wy * rx


@njit(cache=True)
def disc_impulse(state, rx, ry, u, e, i1, i3):
    """Apply the normal impulse at r = (rx, ry, .) for a contact point approaching with u.

    e is the restitution (e = 0: the plastic projection that starts sliding). Returns P.
    """
    cx, cy = ry, -rx                                  # r x z-hat
    cn = cx * state[D_NX] + cy * state[D_NY]
    m = (cx * cx + cy * cy) / i1 + (1.0 / i3 - 1.0 / i1) * cn * cn
    p = -(1.0 + e) * u / (1.0 + m)
    state[D_VZ] += p
    state[D_LX] += p * cx
    state[D_LY] += p * cy
    return p


@njit(cache=True, inline="always")
def locked_energy(state, params):
    """The least energy the disc keeps at the edge-basin boundary, alpha* = pi/2 -+ beta.

    Kinetic energy the conserved quantities lock away there: v_h^2/2 + I3 omega3^2/2 +
    min over alpha* of (L_z - I3 omega3 cos alpha*)^2 / (2 I1 sin^2 alpha*), with
    cos alpha* = +-sin(beta), sin alpha* = cos(beta) (docs/disc3d.md, stop rule).
    """
    i1, i3 = params[Q_I1], params[Q_I3]
    lz = state[D_LZ]
    ln = state[D_LX] * state[D_NX] + state[D_LY] * state[D_NY] + lz * state[D_NZ]   # = I3 omega3
    vx, vy = state[D_VX], state[D_VY]
    sb, cb = params[Q_H], params[Q_R]
    lo = min((lz - ln * sb) ** 2, (lz + ln * sb) ** 2) / (2.0 * i1 * cb * cb)
    return 0.5 * (vx * vx + vy * vy) + 0.5 * ln * ln / i3 + lo


@njit(cache=True, inline="always")
def fixed_3d(state, params, friction=0):
    """The stop rule: E - locked_energy < 1, so neither alpha* = pi/2 -+ beta can be reached
    (the centre would need height 1 there). Reduces to the paper's E < 1 in the planar case.
    Also fixed: a slide trapped between two turning points (``disc_slide``: periodic for ever).

    With ``friction`` (impacts no longer conserve v_h, L_z, omega3, so nothing stays locked)
    the plain rule: the total energy (every kinetic term) E < 1, the least energy of the
    edge-basin boundary configuration (centre at g(alpha*) = 1, at rest; docs/disc3d.md).
    """
    if state[D_TRAPPED] != 0.0:
        return True
    if friction:
        return disc_energy(state, params[Q_I1], params[Q_I3]) < 1.0
    return disc_energy(state, params[Q_I1], params[Q_I3]) - locked_energy(state, params) < 1.0


@njit(cache=True, inline="always")
def restitution_3d(u, params):
    """gamma for a point striking with normal speed u < 0: the constant gamma, or with
    exponent > 0 the 2D power law min(1, gamma0 (|u|/v_ref)^-exponent) (``impact.restitution``)."""
    if params[Q_EXPONENT] != 0.0:
        return min(1.0, params[Q_GAMMA] * (abs(u) / params[Q_V_REF]) ** (-params[Q_EXPONENT]))
    return params[Q_GAMMA]


@njit(cache=True, inline="always")
def outcome_3d(nz, beta):
    """Edge if the axis is within beta of horizontal (|n_z| < sin beta), else heads (n_z > 0) or tails."""
    if abs(nz) < math.sin(beta):
        return EDGE
    return HEADS if nz > 0.0 else TAILS


@njit(cache=True)
def lowest_derivatives(state, params, sgn, wx, wy, wz, os_):
    """(m'', m''') of the lowest point of rim circle ``sgn`` in free flight.

    m(t) = z(t) + G(n_z(t)), G(x) = sgn h x - R sqrt(1 - x^2) (exact: the lowest point of a
    circle is its point in the plane of n and z). m'' = (the lowest body point's
    acceleration) - R q^2/S (envelope), m''' from G and the derivatives of n_z, with
    n_dot = L x n / I1 (L constant). In the planar case these are the 2D corner's
    f'' = -1 + Z_c omega^2 and jerk -y omega^3. Used for S > 0 only.
    """
    h, r, i1 = params[Q_H], params[Q_R], params[Q_I1]
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    s = math.sqrt(nx * nx + ny * ny)
    ux, uy, uz = -nz * nx / s, -nz * ny / s, s
    e2x, e2y = ny * uz - nz * uy, nz * ux - nx * uz
    q = wx * e2y - wy * e2x
    # body point r = sgn h n - R u: acceleration (omega_dot x r + omega x (omega x r))_z
    rx, ry, rz = sgn * h * nx - r * ux, sgn * h * ny - r * uy, sgn * h * nz - r * uz
    # omega_dot = Omega_s (omega x n)
    dx, dy = os_ * (wy * nz - wz * ny), os_ * (wz * nx - wx * nz)
    wr = wx * rx + wy * ry + wz * rz
    w2 = wx * wx + wy * wy + wz * wz
    acc = -1.0 + (dx * ry - dy * rx) + wz * wr - rz * w2 - r * q * q / s
    # jerk from n_z(t): n_dot = L x n / I1, n_ddot = L x n_dot / I1, n_dddot = L x n_ddot / I1
    n1x, n1y, n1z = (ly * nz - lz * ny) / i1, (lz * nx - lx * nz) / i1, (lx * ny - ly * nx) / i1
    n2x, n2y, n2z = ((ly * n1z - lz * n1y) / i1, (lz * n1x - lx * n1z) / i1,
                     (lx * n1y - ly * n1x) / i1)
    n3z = (lx * n2y - ly * n2x) / i1
    g1 = sgn * h + r * nz / s
    g2 = r / (s * s * s)
    g3 = 3.0 * r * nz / (s * s * s * s * s)
    jerk = g3 * n1z ** 3 + 3.0 * g2 * n1z * n2z + g1 * n3z
    return acc, jerk


@njit(cache=True)
def body_derivatives(state, wx, wy, wz, os_, rx, ry, rz):
    """(acceleration, jerk) of the height of the body point at r (relative to the centre).

    r' = omega x r, r'' = omega_dot x r + omega x r', r''' = omega_ddot x r + 2 omega_dot x r'
    + omega x r'', with omega_dot = Omega_s n_dot, omega_ddot = Omega_s n_ddot, n_dot = omega x n.
    """
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    n1x, n1y, n1z = wy * nz - wz * ny, wz * nx - wx * nz, wx * ny - wy * nx
    dx, dy, dz = os_ * n1x, os_ * n1y, os_ * n1z                       # omega_dot
    n2x = dy * nz - dz * ny + wy * n1z - wz * n1y
    n2y = dz * nx - dx * nz + wz * n1x - wx * n1z
    ddx, ddy = os_ * n2x, os_ * n2y                                    # omega_ddot (x, y)
    r1x, r1y, r1z = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
    r2x = dy * rz - dz * ry + wy * r1z - wz * r1y
    r2y = dz * rx - dx * rz + wz * r1x - wx * r1z
    r2z = dx * ry - dy * rx + wx * r1y - wy * r1x
    r3z = (ddx * ry - ddy * rx) + 2.0 * (dx * r1y - dy * r1x) + (wx * r2y - wy * r2x)
    return -1.0 + r2z, r3z


def energy_terms(state, params):
    """(E, locked energy) of a state, in Python (for tests and the env)."""
    return (float(disc_energy(state, params[Q_I1], params[Q_I3])),
            float(locked_energy(state, params)))
