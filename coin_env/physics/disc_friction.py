"""Coulomb friction of the disc at impacts (the scene effect ``floor.mu`` for a ``[disc]`` scene).

Units: m = g = 1, half-diagonal 1. Compiled only into the 3D kernel specialisation with
the ``friction`` flag on (``disc_kernel``); the paper's floor is frictionless (Sec. II).
This is the 2D impact law ``friction.friction_impulse`` lifted to 3D; docs/disc3d.md
("Friction at impacts") says what the sequential law is and is not.

An impulse P (3-vector) at the body point r (relative to the centre) changes the centre
velocity by P and the angular momentum by r x P, so the velocity w = v + omega x r of
that point changes by K P, with the inverse effective mass

    K P = P - r x (I^-1 (r x P)),   I^-1 x = x/I1 + (1/I3 - 1/I1)(x.n) n,

i.e. K = 1 + [r]^T I^-1 [r] (symmetric, K >= 1: every eigenvalue at least 1). After
the normal impulse of eqs. (10)-(11) (``disc_impact.disc_impulse``, Pn >= 0) a horizontal
impulse P_t acts at the same point. The sticking impulse solves K_tt P_t = -w_t (K_tt the
2x2 horizontal block, w_t the point's horizontal velocity after the normal impulse). If
|P_t| <= mu Pn it sticks; else it is scaled radially onto the friction cone,
P_t -> s P_t with s = mu Pn / |P_t| < 1.

**Energy never rises.** The kinetic energy T = |v|^2/2 + L.I^-1 L/2 changes under an
impulse P at r by dT = P.(v + omega x r) + P^T K P / 2 (using omega.(r x P) =
P.(omega x r)), and the impulse moves no point, so the potential is unchanged. For
P = (s P*, 0) with P* = -K_tt^-1 w_t this is

    dT = s P*.w_t + s^2 P*^T K_tt P* / 2 = -(s - s^2/2) w_t^T K_tt^-1 w_t <= 0

for every s in [0, 2], since K_tt is positive definite (a principal block of K >= 1).
Stick (s = 1) dissipates the most and leaves w_t = 0; a radial scale s in [0, 1) less.
The planar case (r, n in the x-z plane, omega along y) has K_xy = 0 and
K_xx = 1 + r_z^2/I1: the 2D law, W'' = W' + Pt (1 + Z^2/k^2).

The kernel applies it at the impacts of the bouncing phase only (up to the first slide
start; the contact phase with friction, rolling on the rim, is not modelled), and it is
a sequential law, not Routh's impulse-space integration (docs/disc3d.md).
"""

import math

from numba import njit

from .disc_params import D_LX, D_LY, D_LZ, D_NX, D_NY, D_NZ, D_VX, D_VY, D_VZ


@njit(cache=True, inline="always")
def _k_column(state, rx, ry, rz, cx, cy, cz, i1, i3):
    """-r x (I^-1 c) for c = r x e_j: the part of column j of K beyond the identity."""
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    f = (1.0 / i3 - 1.0 / i1) * (cx * nx + cy * ny + cz * nz)
    ax, ay, az = cx / i1 + f * nx, cy / i1 + f * ny, cz / i1 + f * nz
    return -(ry * az - rz * ay), -(rz * ax - rx * az), -(rx * ay - ry * ax)


@njit(cache=True)
def tangential_block(state, rx, ry, rz, i1, i3):
    """(K_xx, K_xy, K_yy, K_zx, K_zy): the horizontal block of K at r and its normal coupling row."""
    # r x e_x = (0, r_z, -r_y), r x e_y = (-r_z, 0, r_x)
    gxx, gyx, gzx = _k_column(state, rx, ry, rz, 0.0, rz, -ry, i1, i3)
    gxy, gyy, gzy = _k_column(state, rx, ry, rz, -rz, 0.0, rx, i1, i3)
    return 1.0 + gxx, 0.5 * (gyx + gxy), 1.0 + gyy, gzx, gzy


@njit(cache=True)
def point_velocity(state, rx, ry, rz, i1, i3):
    """Velocity v + omega x r of the body point at r (omega = I^-1 L)."""
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    lx, ly, lz = state[D_LX], state[D_LY], state[D_LZ]
    f = (1.0 / i3 - 1.0 / i1) * (lx * nx + ly * ny + lz * nz)
    wx, wy, wz = lx / i1 + f * nx, ly / i1 + f * ny, lz / i1 + f * nz
    return (state[D_VX] + wy * rz - wz * ry, state[D_VY] + wz * rx - wx * rz,
            state[D_VZ] + wx * ry - wy * rx)


@njit(cache=True)
def disc_friction_impulse(state, rx, ry, rz, pn, mu, i1, i3):
    """Apply the Coulomb impulse at r after the normal impulse pn >= 0 (module docstring).

    Sticks (K_tt P_t = -w_t) if |P_t| <= mu pn, else scales P_t radially to |P_t| = mu pn.
    The tangential impulse also moves the point's normal speed, by K_zt P_t (the sequential
    law; as in 2D). mu = 0 adds +-0.0 to the state: nothing changes. Returns (P_x, P_y).
    """
    wx, wy, _ = point_velocity(state, rx, ry, rz, i1, i3)
    kxx, kxy, kyy, _, _ = tangential_block(state, rx, ry, rz, i1, i3)
    det = kxx * kyy - kxy * kxy                     # >= 1: K_tt >= 1
    px = -(kyy * wx - kxy * wy) / det
    py = -(kxx * wy - kxy * wx) / det
    lim = mu * pn
    size = math.hypot(px, py)                       # no underflow: mu = 0 never sticks on a tiny P_t
    if not size <= lim:
        sc = lim / size                             # radially onto the cone |P_t| = mu pn
        px *= sc
        py *= sc
    state[D_VX] += px
    state[D_VY] += py
    # Delta L = r x (P_x, P_y, 0)
    state[D_LX] += -rz * py
    state[D_LY] += rz * px
    state[D_LZ] += rx * py - ry * px
    return px, py
