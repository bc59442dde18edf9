"""The 3D disc's event loop: ``next_event_3d`` advances one toss to its next event,
``toss_3d`` loops over it, ``toss_batch_3d`` runs many tosses in parallel. The batch, the
trace (``disc_simulate.trajectory_3d``) and the Gymnasium env call these same functions.

Units: m = g = 1, half-diagonal 1. See docs/disc3d.md for the model and its proofs.
"""

import math

import numpy as np
from numba import literally, njit, prange

from .codes import BUDGET, FIXED, FLIGHT, IMPACT, LAUNCH, SLIDE_START, SLIDING, TRUNCATED
from .disc_flight import (advance_3d, circle_root, cross_z, curvature_3d, disc_energy,
                          disc_frame, drop_to_unit_height_3d, lift_window_3d, renormalise,
                          spin_rates)
from .disc_friction import disc_friction_impulse
from .disc_impact import (body_derivatives, disc_impulse, fixed_3d, lowest_derivatives,
                          outcome_3d, restitution_3d)
from .disc_params import (C_EVENTS, C_IMPACTS, C_ITERATIONS, C_SLIDES, C_TURNS, D_CONTACT, D_LX,
                          D_LY, D_LZ, D_MODE, D_NX, D_NY, D_NZ, D_T, D_TRAPPED, D_TURN_A, D_VX,
                          D_VY, D_VZ, D_Z, N_DCOUNTERS, N_DSTATE, Q_BETA, Q_CONTACT_TOL, Q_H,
                          Q_I1, Q_I3, Q_MAX_ITER, Q_MU, Q_R, Q_SLIDE_TOL, Q_STOP)
from .disc_slide import slide_3d
from .flight import corner_lifts, lift_window, next_root
from .jitcache import literal_entry
from .tasks import n_workers, new_counter, next_task

# trace columns
(G_T, G_X, G_Y, G_Z, G_VX, G_VY, G_VZ, G_NX, G_NY, G_NZ, G_LX, G_LY, G_LZ, G_EVENT, G_CONTACT,
 G_ENERGY) = range(16)
N_GLOG = 16

_NEAR = 1e-6          # circles farther than this from the floor get no contact checks (as in 2D)


@njit(cache=True)
def init_state_3d(state, counters, z, vx, vy, vz, nx, ny, nz, wx, wy, wz, i1, i3):
    """Fill a state with a launch (centre at (0, 0, z), velocity, unit axis, angular velocity)."""
    state[:] = 0.0
    state[D_Z] = z
    state[D_VX], state[D_VY], state[D_VZ] = vx, vy, vz
    state[D_NX], state[D_NY], state[D_NZ] = nx, ny, nz
    renormalise(state)
    nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
    wn = wx * nx + wy * ny + wz * nz
    # L = I omega, I = I1 (1 - n n^T) + I3 n n^T
    state[D_LX] = i1 * wx + (i3 - i1) * wn * nx
    state[D_LY] = i1 * wy + (i3 - i1) * wn * ny
    state[D_LZ] = i1 * wz + (i3 - i1) * wn * nz
    state[D_MODE] = FLIGHT
    state[D_CONTACT] = -1.0
    state[D_TURN_A] = -1.0
    counters[:] = 0


@njit(cache=True)
def _flight_3d(state, counters, params, friction=0):
    """Fly to the next contact (Case 1 / Case 2 of Sec. II, in 3D) and resolve it.

    Each Case-2 step is the smaller of the two rim circles' lower-bound roots
    (``circle_root``). A circle whose lowest point is within ``contact_tol`` of the floor is
    in contact if that point approaches (u < -u_rest) or rests (|u| <= u_rest, u_rest =
    slide_tol sqrt(2 (E - v_h^2/2))) while the floor must push on it (its free acceleration
    m'' < 0, or m'' ~ 0 and m''' <= 0: ``flight.corner_lifts``). An approaching point gets an
    impact, a resting one starts sliding; a resting point that lifts gets a window: the 2D
    ``lift_window`` in the plane, ``disc_flight.lift_window_3d`` (proven for the whole
    circle) off it. Degenerate contacts (the 3D cusps; docs/disc3d.md):
    a face flat (the whole rim circle within contact_tol of the floor, as both 2D corners of
    a face are at the flat cusp): the point of that circle that approaches fastest
    strikes alone, the face centre if all approach alike; the axis horizontal
    (both circles touch): the faster circle's point strikes alone, the midpoint of the
    segment if both approach alike. The paper's cusp rule is the planar case of this.

    ``friction`` (a compile-time literal): 1 adds the Coulomb impulse
    (``disc_friction.disc_friction_impulse``) after each normal impulse while friction is
    live (mu > 0 and no slide yet: the bouncing phase; docs/disc3d.md, friction), and u_rest
    then scales with the total energy (as in the 2D friction kernel: friction can turn
    horizontal motion into rotation). From the first slide start on the toss is the
    frictionless kernel's.
    """
    h, r, i1, i3 = params[Q_H], params[Q_R], params[Q_I1], params[Q_I3]
    tol = params[Q_CONTACT_TOL]
    max_iter = int(params[Q_MAX_ITER])
    vx, vy = state[D_VX], state[D_VY]
    e_scale = disc_energy(state, i1, i3) - 0.5 * (vx * vx + vy * vy)
    live = False
    if friction:
        live = counters[C_SLIDES] == 0 and params[Q_MU] > 0.0
        if live:
            e_scale = disc_energy(state, i1, i3)        # v_h is not conserved: the total
    vrest = params[Q_SLIDE_TOL] * math.sqrt(2.0 * max(e_scale, 0.0))
    for _ in range(max_iter):
        counters[C_ITERATIONS] += 1
        z = state[D_Z]
        if z > 1.0:
            drop_to_unit_height_3d(state, i1)          # Case 1, eq. (9)
            continue
        v = state[D_VZ]
        nx, ny, nz = state[D_NX], state[D_NY], state[D_NZ]
        wx, wy, wz, om3, op, os_ = spin_rates(state, i1, i3)
        c, w4 = curvature_3d(wx, wy, wz, op, os_, i1, i3, nx, ny, nz,
                             state[D_LX], state[D_LY], state[D_LZ])
        s, ux, uy, uz, e2x, e2y, e2z = disc_frame(nx, ny, nz)
        dn = cross_z(wx, wy, nx, ny)                    # (omega x n)_z
        p = cross_z(wx, wy, ux, uy)                     # (omega x u)_z
        q = cross_z(wx, wy, e2x, e2y)                   # (omega x e2)_z
        pq = math.sqrt(p * p + q * q)
        eps2 = 1e-12 * (1.0 + wx * wx + wy * wy + wz * wz)
        step = math.inf
        hit = -1
        hits = 0
        hit_u = 0.0
        hrx, hry, hrz = 0.0, 0.0, 0.0
        other_u = 0.0
        orx, ory, orz = 0.0, 0.0, 0.0
        for ci in range(2):
            sg = -1.0 if ci == 0 else 1.0
            a0 = z + sg * h * nz
            b0 = v + sg * h * dn
            a = a0 - r * s
            if a <= _NEAR:
                if a + 2.0 * r * s <= tol or r * s <= 1e-12:
                    # the whole circle touches (a face flat), or the lowest point is ill-defined
                    if pq > 0.0:                        # the fastest-approaching rim point
                        dx, dy = -p / pq, -q / pq
                        rx = sg * h * nx + r * (dx * ux + dy * e2x)
                        ry = sg * h * ny + r * (dx * uy + dy * e2y)
                        rz = sg * h * nz + r * (dx * uz + dy * e2z)
                        u = b0 - r * pq
                    else:                               # all alike: the face centre
                        rx, ry, rz = sg * h * nx, sg * h * ny, sg * h * nz
                        u = b0
                    d2, jerk = body_derivatives(state, wx, wy, wz, os_, rx, ry, rz)
                else:
                    rx, ry, rz = sg * h * nx - r * ux, sg * h * ny - r * uy, sg * h * nz - r * uz
                    u = b0 - r * p
                    d2, jerk = lowest_derivatives(state, params, sg, wx, wy, wz, os_)
                lifting = corner_lifts(d2, jerk, eps2)
                if live and lifting and q != 0.0 and u < 0.0:
                    # the sequential friction impulse can leave a lifting point approaching
                    # slowly (|u| <= u_rest); off the plane it takes the resting point's
                    # plastic entry (a slide that lifts off at once) rather than the window,
                    # which counts that speed as zero. In the plane the 2D window is kept.
                    lifting = False
                if a <= tol and (u < -vrest or (u <= vrest and not lifting)):
                    hits += 1
                    if hit < 0 or u < hit_u:            # the fastest approach goes first
                        if hit >= 0:
                            other_u, orx, ory, orz = hit_u, hrx, hry, hrz
                        hit, hit_u, hrx, hry, hrz = ci, u, rx, ry, rz
                    else:
                        other_u, orx, ory, orz = u, rx, ry, rz
                    continue
                t = circle_root(a0, b0, c, r, s, p, q)
                if lifting and u >= -vrest:
                    if q != 0.0:
                        # off the plane: the window proven for the whole circle (docs/disc3d.md)
                        t_win = lift_window_3d(state, sg, h, r, i1, eps2,
                                               4.0 * lift_window(u, d2, jerk, w4))
                    else:
                        # the 2D rule: the window extends the lifting point's bound only; the
                        # opposite rim point (the other 2D corner of this circle, across the
                        # flat cusp) keeps its own
                        t_up = next_root(a0 + r * s, b0 + r * p, c)
                        t_low = max(next_root(max(a, 0.0), u, c), lift_window(u, d2, jerk, w4))
                        t_win = min(t_low, t_up)
                    if t_win > t:
                        t = t_win
            else:
                t = circle_root(a0, b0, c, r, s, p, q)  # Case 2, eq. (7) in 3D
            if t < step:
                step = t
        if hit >= 0:
            if hits == 2 and abs(other_u - hit_u) <= 1e-15 * abs(hit_u):
                # both circles approach alike (axis horizontal): the segment's midpoint
                hrx, hry, hrz = 0.5 * (hrx + orx), 0.5 * (hry + ory), 0.5 * (hrz + orz)
                hit = 2
            state[D_CONTACT] = hit
            if hit_u < -vrest:
                pn = disc_impulse(state, hrx, hry, hit_u, restitution_3d(hit_u, params), i1, i3)
                if live:
                    disc_friction_impulse(state, hrx, hry, hrz, pn, params[Q_MU], i1, i3)
                state[D_TURN_A] = -1.0                  # energy lost: no periodic tilt yet
                counters[C_IMPACTS] += 1
                return IMPACT
            disc_impulse(state, hrx, hry, hit_u, 0.0, i1, i3)   # remove the residual normal speed
            state[D_MODE] = SLIDING
            counters[C_SLIDES] += 1
            return SLIDE_START
        advance_3d(state, step, i1)
    return BUDGET


@njit(cache=True, inline="always")
def _fixed(state, counters, params, friction):
    """The stop rule of ``disc_impact.fixed_3d``: the plain E < 1 while friction is live (mu > 0
    and no slide yet), else E - locked < 1 (from the first slide on the floor is frictionless).
    Keller's rule (params[Q_STOP] = 1, ref. 3): fixed after the first event (the first
    contact), the outcome then read from the tilt, as in 2D."""
    if params[Q_STOP] != 0.0:
        return counters[C_EVENTS] > 0
    if friction:
        if counters[C_SLIDES] == 0 and params[Q_MU] > 0.0:
            return fixed_3d(state, params, 1)
    return fixed_3d(state, params)


@njit(cache=True)
def next_event_3d(state, counters, params, friction=0):
    """Advance a toss to its next event and return its code (codes.py).

    FIXED (the stop rule ``disc_impact.fixed_3d``) leaves the state unchanged. ``friction``
    defaults to the frictionless floor (a numba ``Omitted`` constant, as the 2D
    ``kernel.next_event``'s flags); 1 (a literal) adds Coulomb friction at the impacts of
    the bouncing phase (mu = params[Q_MU]), with the plain energy stop rule while it lasts.
    """
    if _fixed(state, counters, params, friction):
        return FIXED
    counters[C_EVENTS] += 1
    if state[D_MODE] != FLIGHT:
        return slide_3d(state, counters, params)
    return _flight_3d(state, counters, params, friction)


@njit(cache=True)
def next_event_3d_fx(state, counters, params, friction):
    """``next_event_3d`` with ``friction`` forced to a compile-time literal (Python callers)."""
    friction = literally(friction)
    return next_event_3d(state, counters, params, friction)


@njit(cache=True, inline="always")
def _record(log, n, state, event, params):
    for j in range(13):
        log[n, j] = state[j]
    log[n, G_EVENT] = event
    log[n, G_CONTACT] = state[D_CONTACT]
    log[n, G_ENERGY] = disc_energy(state, params[Q_I1], params[Q_I3])


@njit(cache=True)
def toss_3d(state, counters, params, max_events, log, friction=0):
    """Run one toss until the outcome is fixed or the budget is spent.

    ``log`` is (m, N_GLOG): row 0 the launch, row n the n-th event while rows remain.
    Returns (outcome code, rows written); TRUNCATED if ``max_events`` events or one
    search's ``max_iter`` iterations ran out. ``friction`` as in ``next_event_3d``.
    """
    rows = 0
    if log.shape[0] > 0:
        _record(log, 0, state, LAUNCH, params)
        rows = 1
    while True:
        if counters[C_EVENTS] >= max_events and not _fixed(state, counters, params, friction):
            return TRUNCATED, rows
        event = next_event_3d(state, counters, params, friction)
        if rows < log.shape[0]:
            _record(log, rows, state, event, params)
            rows += 1
        if event == FIXED:
            if state[D_TRAPPED] == 2.0:                 # rocks across a basin boundary for ever
                return TRUNCATED, rows
            return outcome_3d(state[D_NZ], params[Q_BETA]), rows
        if event == BUDGET:
            return TRUNCATED, rows


@njit(cache=True)
def toss_3d_fx(state, counters, params, max_events, log, friction):
    """``toss_3d`` with ``friction`` forced to a compile-time literal (scene traces)."""
    friction = literally(friction)
    return toss_3d(state, counters, params, max_events, log, friction)


N_BATCH_COUNTS_3D = 6   # impacts, slides, liftoffs, cusps, turns, events
N_FINAL_3D = 7          # t, z, v_z, n_x, n_y, n_z, trapped (disc_params.D_TRAPPED)


def toss_batch_3d(z, v, n, omega, params, max_events):
    """Run len(z) tosses of the frictionless disc in parallel: ``toss_batch_3d_fx`` with friction 0.

    ``v``, ``n``, ``omega``: (m, 3) launch velocity, axis and angular velocity. Returns
    outcomes (int8, (m,)), counters (int32, (m, 6): impacts, slides, lift-offs, cusps,
    turning points, events) and final states (float64, (m, 7): t, z, v_z, n, trapped).
    A Python function over the compiled batch's entry point (``jitcache.literal_entry``,
    as ``kernel.toss_batch``: no cached compiled caller of a parallel function).
    """
    args = (z, v, n, omega, params, max_events)
    return literal_entry(toss_batch_3d_fx, args, (0,))(*args, 0)


@njit(cache=True, inline="always")
def _write_3d(i, res, state, counters, outcomes, counts, final):
    """Toss i's outcome, counters and final state (``toss_batch_3d``'s outputs)."""
    outcomes[i] = res
    for j in range(4):
        counts[i, j] = counters[C_IMPACTS + j]
    counts[i, 4] = counters[C_TURNS]
    counts[i, 5] = counters[C_EVENTS]
    final[i, 0] = state[D_T]
    final[i, 1] = state[D_Z]
    final[i, 2] = state[D_VZ]
    final[i, 3] = state[D_NX]
    final[i, 4] = state[D_NY]
    final[i, 5] = state[D_NZ]
    final[i, 6] = state[D_TRAPPED]


@njit(cache=True, parallel=True)
def toss_batch_3d_fx(z, v, n, omega, params, max_events, friction):
    """Run len(z) tosses in parallel (chunks of 256 per thread task), specialised on the
    ``friction`` literal (0: frictionless, 1: Coulomb friction at impacts). Returns as
    ``toss_batch_3d``."""
    friction = literally(friction)
    m = z.shape[0]
    outcomes = np.empty(m, np.int8)
    counts = np.empty((m, N_BATCH_COUNTS_3D), np.int32)
    final = np.empty((m, N_FINAL_3D))
    chunk = 256
    n_chunks = (m + chunk - 1) // chunk
    i1, i3 = params[Q_I1], params[Q_I3]
    counter = new_counter()
    for _worker in prange(n_workers(n_chunks)):       # chunks claimed as threads free up
        state = np.empty(N_DSTATE)
        counters = np.zeros(N_DCOUNTERS, np.int64)
        no_log = np.empty((0, N_GLOG))
        ic = next_task(counter)
        while ic < n_chunks:
            for i in range(ic * chunk, min(m, (ic + 1) * chunk)):
                init_state_3d(state, counters, z[i], v[i, 0], v[i, 1], v[i, 2], n[i, 0],
                              n[i, 1], n[i, 2], omega[i, 0], omega[i, 1], omega[i, 2], i1, i3)
                res, _ = toss_3d(state, counters, params, max_events, no_log, friction)
                _write_3d(i, res, state, counters, outcomes, counts, final)
            ic = next_task(counter)
    return outcomes, counts, final
