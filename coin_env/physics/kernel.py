"""The event loop: ``next_event`` advances one toss to its next event; ``toss`` loops
over it; ``toss_batch`` runs many tosses in parallel. Every path (batch, trace,
Gymnasium env) calls these same compiled functions.

Units: g = 1, m = 1, half-diagonal = 1 (paper, Sec. II).

Scene effects are compile-time specialisations of these same functions, selected by
four integer flags (``params.py``): ``stop`` (STOP_ENERGY | STOP_FIRST_IMPACT |
STOP_REST), ``law`` (LAW_CONSTANT | LAW_POWER), ``friction`` (0 | 1) and ``cusp``
(CUSP_PAPER | CUSP_PLASTIC | CUSP_SIMULTANEOUS). The flags are numba literals:
``lanes.toss_batch_lanes`` (the batch) and ``toss_fx`` force them with ``numba.literally``
and hand them down as literals, and
``next_event``/``toss`` default them to the paper (numba ``Omitted`` constants), so
every ``if flag`` is resolved by numba's dead-branch pruning before lowering. An
effect that is off does not exist in the compiled loop; each combination compiles
once and is cached on disk (cache=True) like the paper kernel. ``toss_batch`` (the
paper) is ``toss_batch_fx`` with every flag 0; both are Python functions that call the
batch's compiled entry point for the flags (``jitcache.literal_entry``).
"""

import math

from numba import literally, njit

from .codes import (BUDGET, EDGE, FIXED, FLIGHT, HEADS, IMPACT, LAUNCH, NOT_FIXED, SLIDE_START,
                    SLIDING, TAILS, TRUNCATED)
from .friction import entry_impulse, friction_impulse, glide, slide_friction, tangential_impulse
from .flight import (advance, corner_geometry, corner_lifts, corner_signs, drop_to_unit_height,
                     lift_window, next_root, next_root_select, reduce_angle, sincos)
from .impact import apply_impulse, energy, restitution, settled, slide, two_point_impulse
from .params import (CUSP_SIMULTANEOUS, C_EVENTS, C_IMPACTS, C_ITERATIONS, C_SLIDES, P_BETA,
                     P_CONTACT_TOL, P_COSB, P_K2, P_MAX_ITER, P_MU, P_SINB, P_SLIDE_TOL, S_CORNER,
                     S_MODE, S_OMEGA, S_T, S_THETA, S_TURNS, S_V, S_VX, S_Z, STOP_FIRST_IMPACT,
                     STOP_REST)

# trace columns
L_T, L_Z, L_V, L_THETA, L_OMEGA, L_EVENT, L_CORNER, L_ENERGY = range(8)
N_LOG = 8

# Corners farther than this from the floor never get the lift window (it only helps near contact).
_NEAR = 1e-6

# flight_iter: the search goes on (not an event code, codes.py)
CONTINUE = -1
# probe_values' tuple: sin, cos theta, Case-2 step of the free corners, the bit masks
# of the corners in contact and of the lifting corners (floats: bit c = corner c)
Q_SIN, Q_COS, Q_STEP, Q_CONTACT, Q_LIFT = range(5)
N_PROBE = 5
# event_begin: the event is a flight search (not an event code)
IN_FLIGHT = -2


@njit(cache=True)
def init_state(state, counters, z, v, theta, omega):
    """Fill a state vector with a launch (Z_d, V_d, theta_d, omega_d) and zero the counters."""
    state[S_T] = 0.0
    state[S_Z] = z
    state[S_V] = v
    state[S_THETA] = theta
    state[S_OMEGA] = omega
    state[S_TURNS] = 0.0
    state[S_MODE] = FLIGHT
    state[S_CORNER] = -1.0
    counters[:] = 0
    reduce_angle(state)


@njit(cache=True)
def flight_begin(state, params, friction=0):
    """The speed below which a corner counts as resting, for one flight search (``_flight``).

    u_rest = slide_tol sqrt(2E), with E the energy (eq. 2; with friction the total
    E + Vx^2/2) at the start of the search.
    """
    e_scale = energy(state, params[P_K2])
    if friction:
        e_scale += 0.5 * state[S_VX] * state[S_VX]         # the total energy sets the speed scale
    return rest_speed(params[P_SLIDE_TOL], e_scale)


@njit(cache=True, inline="always")
def rest_speed(slide_tol, e):
    """``flight_begin``'s u_rest = slide_tol sqrt(2E) for the energy E."""
    return slide_tol * math.sqrt(2.0 * e)


@njit(cache=True, inline="always")
def _corner_rules(a, u, y, z, om, om2, eps2, curv, curv4, vrest, atol):
    """The contact rules of one corner (height a, lever arm y, vertical speed u), without
    branches: (in contact, lifting off the floor, eq.-(7) root), the first two booleans.

    In contact: within ``atol`` = min(contact_tol, 1e-6: ``_NEAR``) of the floor and
    approaching (u < -vrest) or resting (|u| <= vrest) while the floor must push on it
    (not ``flight.corner_lifts``: free acceleration
    f2 = -1 + Z_c omega^2 < 0, or f2 ~ 0 and jerk <= 0). Lifting: within 1e-6,
    ``corner_lifts`` and u >= -vrest (such a corner is never in contact); its bound is
    max(root, ``lift_window``), taken by ``lift_steps``. The root is
    ``flight.next_root_select``, ``next_root`` operation for operation. These are the float
    operations and comparisons of the loop over corners they replaced, so the bits are the
    same.
    """
    d2 = -1.0 + (z - a) * om2                               # f2 of the free corner
    # corner_lifts looks at the jerk -y omega^3 only for its sign, which is that of -y omega
    # (omega^2 >= 0; where it underflows to 0, d2 = -1 and the jerk is not looked at)
    lifting = corner_lifts(d2, -y * om, eps2)
    contact = (a <= atol) & ((u < -vrest) | ((u <= vrest) & (not lifting)))
    lift = (a <= _NEAR) & lifting & (u >= -vrest)
    return contact, lift, next_root_select(a, u, curv, curv4)


@njit(cache=True, inline="always")
def probe_values(z, v, om, theta, sinb, cosb, vrest, tol):
    """The branch-free part of a flight-search iteration from the state's (Z, V, omega,
    theta) and the search's u_rest (``vrest``, ``flight_begin``): a tuple of N_PROBE
    floats, indexed by the Q_* constants.

    sin and cos of theta (``flight.sincos``); each corner's contact rules
    (``_corner_rules``; height and lever arm as ``flight.corner_geometry``'s, eqs. 6, 12);
    the Case-2 step, the smallest eq.-(7) root of the corners neither in contact nor
    lifting (curvature bound eq. 8); the bit masks of the corners in contact and of the
    lifting ones whose root is below the step (only their lift windows can change it).
    Pure arithmetic with selects, no branches: the lanes evaluate it for 16 tosses at once
    in vectorised loops (``columns.search_pass``: sin/cos, then ``probe_corners``).
    """
    st, ct = sincos(theta)
    return probe_corners(z, v, om, st, ct, sinb, cosb, vrest, tol)


@njit(cache=True, inline="always")
def probe_corners(z, v, om, st, ct, sinb, cosb, vrest, tol):
    """``probe_values`` from sin and cos of theta (``st``, ``ct``)."""
    om2 = om * om
    curv = 0.5 * (1.0 + om2)                                # eq. (8) bound
    curv4 = 4.0 * curv
    eps2 = 1e-12 * (1.0 + om2)
    atol = min(tol, _NEAR)
    sm = st * cosb - ct * sinb          # sin(theta - beta): corners j2 = -1
    sp = st * cosb + ct * sinb          # sin(theta + beta): corners j2 = +1
    cm = ct * cosb + st * sinb          # cos(theta - beta)
    cp = ct * cosb - st * sinb          # cos(theta + beta)
    # corners 0..3 (flight.corner_signs): height z + j1 sin, lever arm y = j1 cos, U = V + y om
    c0, l0, t0 = _corner_rules(z - sm, v - cm * om, -cm,
                               z, om, om2, eps2, curv, curv4, vrest, atol)
    c1, l1, t1 = _corner_rules(z - sp, v - cp * om, -cp,
                               z, om, om2, eps2, curv, curv4, vrest, atol)
    c2, l2, t2 = _corner_rules(z + sm, v + cm * om, cm,
                               z, om, om2, eps2, curv, curv4, vrest, atol)
    c3, l3, t3 = _corner_rules(z + sp, v + cp * om, cp,
                               z, om, om2, eps2, curv, curv4, vrest, atol)
    inf = math.inf
    step = min(min(inf if (c0 | l0) else t0, inf if (c1 | l1) else t1),
               min(inf if (c2 | l2) else t2, inf if (c3 | l3) else t3))
    contact = _mask(c0, c1, c2, c3)
    # a lifting corner whose root already reaches the others' step cannot lower it,
    # whatever its lift window (``lift_steps``): its bit is left out
    lifts = _mask(l0 & (t0 < step), l1 & (t1 < step), l2 & (t2 < step), l3 & (t3 < step))
    return st, ct, step, contact, lifts


@njit(cache=True, inline="always")
def _mask(b0, b1, b2, b3):
    """The bit mask (as a float) of four corner booleans: bit c = corner c."""
    return ((1.0 if b0 else 0.0) + (2.0 if b1 else 0.0)) + ((4.0 if b2 else 0.0)
                                                            + (8.0 if b3 else 0.0))


@njit(cache=True, inline="always")
def flight_probe(state, params, vrest):
    """``probe_values`` of a state in a search with u_rest ``vrest``: N_PROBE floats."""
    return probe_values(state[S_Z], state[S_V], state[S_OMEGA], state[S_THETA],
                        params[P_SINB], params[P_COSB], vrest, params[P_CONTACT_TOL])


@njit(cache=True, inline="always")
def flight_iter(state, counters, params, vrest, law=0, friction=0, cusp=0):
    """One iteration of the flight search (``_flight``): CONTINUE, or the event code.

    A Case-1 drop, or a Case-2 step (eqs. 7-8) that finds no contact, advances the
    state and returns CONTINUE; a contact is resolved (impact or slide start) and its
    event code returned. ``vrest`` is ``flight_begin``'s. It is ``flight_probe``
    followed by ``flight_resolve``.
    """
    return flight_resolve(state, counters, params, vrest, flight_probe(state, params, vrest),
                          law, friction, cusp)


@njit(cache=True, inline="always")
def flight_resolve(state, counters, params, vrest, probe, law=0, friction=0, cusp=0):
    """The rest of a flight-search iteration after ``probe_values`` (``probe``): Case 1
    (Z > 1, eq. 9), the impact or slide start of the corners in contact, the lifting
    corners' lift windows, the excursion skip, the Case-2 advance. Returns CONTINUE or
    the event code."""
    counters[C_ITERATIONS] += 1
    z = state[S_Z]
    if z > 1.0:
        drop_to_unit_height(state)                          # Case 1, eq. (9)
        return CONTINUE
    st, ct, step = probe[Q_SIN], probe[Q_COS], probe[Q_STEP]
    sinb, cosb, k2 = params[P_SINB], params[P_COSB], params[P_K2]
    v, om = state[S_V], state[S_OMEGA]
    hit = -1
    hit_u = 0.0
    hit_y = 0.0
    rest1 = -1                                          # friction: resting corners
    rest2 = -1
    if probe[Q_CONTACT] > 0.0:                          # the mask tested as a float first
        contact = int(probe[Q_CONTACT])
        for c in range(4):
            if contact & (1 << c):
                j1, j2 = corner_signs(c)
                _, y = corner_geometry(z, st, ct, sinb, cosb, j1, j2)
                u = v + y * om
                if (friction or cusp == CUSP_SIMULTANEOUS) and u >= -vrest:
                    if rest1 < 0:
                        rest1 = c
                    else:
                        rest2 = c
                if hit < 0 or u < hit_u:                # the fastest approach goes first
                    hit, hit_u, hit_y = c, u, y
    if hit >= 0:
        state[S_CORNER] = hit
        if hit_u < -vrest:
            e = restitution(hit_u, params, law)
            if cusp == CUSP_SIMULTANEOUS and rest1 >= 0:
                # the arriving corner strikes together with the one resting on the floor
                ja, jb = corner_signs(rest1)
                _, ya = corner_geometry(z, st, ct, sinb, cosb, ja, jb)
                pb, pa = two_point_impulse(state, hit_y, hit_u, ya, v + ya * om, k2, e)
                if friction:
                    tangential_impulse(state, pb, k2, params[P_MU])
                    tangential_impulse(state, pa, k2, params[P_MU])
            else:
                apply_impulse(state, hit_y, hit_u, k2, e)   # eqs. (10)-(11)
                if friction:
                    friction_impulse(state, hit_y, hit_u, k2, e, params[P_MU])
            counters[C_IMPACTS] += 1
            return IMPACT
        if friction and params[P_MU] > 0.0:
            if rest2 >= 0:                              # two corners rest: a face or the edge lies flat
                return glide(state, counters, params, rest1, rest2)
            entry_impulse(state, hit_y, hit_u, k2, params[P_MU])
        else:
            apply_impulse(state, hit_y, hit_u, k2, 0.0)  # remove the residual normal speed
        state[S_MODE] = SLIDING
        counters[C_SLIDES] += 1
        return SLIDE_START
    if probe[Q_LIFT] > 0.0:
        step = lift_steps(int(probe[Q_LIFT]), step, z, v, om, st, ct, sinb, cosb)
    if rises_past_unit(z, v, step):
        # the centre rises past Z = 1 before any corner can touch: no contact
        # until it is back at Z = 1 (Case 1, eq. 9, from below)
        drop_to_unit_height(state)
        return CONTINUE
    advance(state, step)
    return CONTINUE


@njit(cache=True, inline="always")
def rises_past_unit(z, v, step):
    """The excursion test: the rising centre passes Z = 1 within ``step`` (Z <= 1).

    It rises (V > 0) to an apex above 1 (V^2 + 2(Z - 1) > 0) and reaches Z = 1 at t_up,
    the smaller root of f(t) = t (t - 2V) + 2(1 - Z) (0 <= t_up < V). step >= t_up is
    step >= V or f(step) <= 0, tested without the square root; near t_up the two terms of
    f are ~2V t_up, so its rounding is relative to t_up, as t_up's own. The conditions are
    combined without short-circuits (one branch where the sign of V alone would be one the
    lanes' order mispredicts; the lanes' vectorised flight evaluates it as it is).
    """
    return ((v > 0.0) & (v * v + 2.0 * (z - 1.0) > 0.0)
            & ((step >= v) | (step * (step - 2.0 * v) + 2.0 * (1.0 - z) <= 0.0)))


@njit(cache=True)
def lift_steps(lifts, step, z, v, om, st, ct, sinb, cosb):
    """The Case-2 step with the lifting corners (bits of ``lifts``) included: each one's
    bound is max(next_root, lift_window) (``flight_resolve``).

    ``step`` is the other corners' minimum. A lifting corner whose eq.-(7) root already
    reaches ``step`` cannot lower the minimum whatever its lift window, so its window
    (two cube roots) is skipped: the minimum is the same number either way. The probe
    leaves such corners out of ``lifts`` already (``probe_values``), so most searches
    never call this; the ``t < step`` test here repeats the rule. The lanes call it in
    their pass (``columns._pass``), the one-toss path in ``flight_resolve``.
    """
    om2 = om * om
    curv = 0.5 * (1.0 + om2)                                # eq. (8) bound
    w4 = om2 * om2
    out = step
    for c in range(4):
        if lifts & (1 << c):
            j1, j2 = corner_signs(c)
            a, y = corner_geometry(z, st, ct, sinb, cosb, j1, j2)
            u = v + y * om
            t = next_root(a, u, curv)
            if t < step:
                t = max(t, lift_window(u, -1.0 + (z - a) * om2, -y * om * om2, w4))
                if t < out:
                    out = t
    return out


@njit(cache=True)
def _flight(state, counters, params, law=0, friction=0, cusp=0):
    """Fly to the next contact (Case 1 / Case 2 of Sec. II) and resolve it.

    Each Case-2 step is the smallest of the four corners' lower-bound roots of
    eq. (7) (curvature bound eq. 8). A corner within ``contact_tol`` of the floor
    is in contact if it approaches (U < -u_rest) or rests (|U| <= u_rest, with
    u_rest = slide_tol sqrt(2E)) while the floor must push on it (free corner acceleration f'' = -1 + Z_c
    omega^2 < 0, or f'' ~ 0 and f''' <= 0). An approaching corner gets an
    impact (eqs. 10-11); a resting one starts sliding after its normal speed is
    removed (the limit of the accumulating bounces of Fig. 3). A resting corner
    that lifts is bounded by ``lift_window`` instead, so it never stalls the step.

    Speed (docs/speed.md): the four corners' contact rules and roots are evaluated
    without branches (``probe_values``: masks of the corners in contact and lifting,
    the free corners' smallest root), the rare contact and lift-window work after them
    (``flight_resolve``); sin and cos
    of theta from one ``flight.sincos``; and a step that would carry the rising centre
    past Z = 1 is replaced by the flight to its falling crossing of Z = 1 (no corner
    can touch while Z > 1: Case 1 from below).

    Flags: ``law`` picks the restitution law (``impact.restitution``); ``friction``
    adds the Coulomb impulse (``friction.friction_impulse``) after each normal impulse,
    and with mu > 0 two resting corners start a flat glide (``friction.glide``);
    ``cusp`` = CUSP_SIMULTANEOUS lets a striking corner hit together with a corner
    that rests on the floor (``impact.two_point_impulse``).
    """
    vrest = flight_begin(state, params, friction)
    for _ in range(int(params[P_MAX_ITER])):
        r = flight_iter(state, counters, params, vrest, law, friction, cusp)
        if r != CONTINUE:
            return r
    return BUDGET


@njit(cache=True)
def is_fixed(state, counters, params, stop=0, friction=0):
    """The stop rule: True once the outcome is fixed.

    STOP_ENERGY (paper, Sec. II): E < 1, with E = Z + V^2/2 + k^2 omega^2/2.
    STOP_FIRST_IMPACT (Keller, ref. 3): after the first contact event.
    STOP_REST: E <= E_rest + rest_tol, E_rest = cos(beta) on edge, sin(beta) flat.
    With friction the rules use the total energy E + Vx^2/2: friction can turn
    horizontal motion back into rotation, so only the total bounds the heights
    the coin can still reach (a peak of the collision line, Z = 1, needs >= 1).
    """
    if stop == STOP_FIRST_IMPACT:
        return counters[C_EVENTS] > 0
    e = energy(state, params[P_K2])
    if friction:
        vx = state[S_VX]
        e += 0.5 * vx * vx
    return settled(e, state[S_THETA], params, stop)


@njit(cache=True)
def event_begin(state, counters, params, stop=0, friction=0, cusp=0):
    """``next_event`` up to its flight search: the event code, or IN_FLIGHT.

    FIXED (the stop rule) leaves the state unchanged; otherwise the event is counted
    and a slide (or, with friction, a stick/slip phase) is run to its event. A coin in
    flight returns IN_FLIGHT: the caller runs the search (``_flight``, or
    ``flight_begin`` and the lanes' ``columns.search_pass`` / ``columns.resolve``).
    """
    if is_fixed(state, counters, params, stop, friction):
        return FIXED
    counters[C_EVENTS] += 1
    if state[S_MODE] != FLIGHT:
        if friction:
            if params[P_MU] > 0.0:
                return slide_friction(state, counters, params, stop, cusp)
        if stop == STOP_REST:
            return slide(state, counters, params, 1, cusp)     # below E = 1 a slide can turn back
        return slide(state, counters, params, 0, cusp)
    return IN_FLIGHT


@njit(cache=True)
def next_event(state, counters, params, stop=0, law=0, friction=0, cusp=0):
    """Advance a toss to its next event and return the event code (codes.py).

    FIXED (the stop rule, ``is_fixed``; paper: E < 1, Sec. II) leaves the state
    unchanged. The flags default to the paper (see the module docstring). With
    friction and mu > 0 a corner on the floor sticks or slips (``friction.py``);
    mu = 0 keeps the closed-form frictionless slide.
    """
    event = event_begin(state, counters, params, stop, friction, cusp)
    if event != IN_FLIGHT:
        return event
    return _flight(state, counters, params, law, friction, cusp)


@njit(cache=True, inline="always")
def truncated_before(state, counters, params, max_events, stop=0, friction=0):
    """``toss``'s budget rule before an event: ``max_events`` used and the outcome not fixed."""
    return counters[C_EVENTS] >= max_events and not is_fixed(state, counters, params, stop, friction)


@njit(cache=True, inline="always")
def toss_result(event, state, beta):
    """The toss's result after ``event``: its outcome once FIXED, TRUNCATED after BUDGET,
    else NOT_FIXED (the toss goes on)."""
    if event == FIXED:
        return outcome(state[S_THETA], beta)
    if event == BUDGET:
        return TRUNCATED
    return NOT_FIXED


@njit(cache=True)
def outcome(theta, beta):
    """Heads, tails or edge from theta (Sec. II): edge if theta mod pi is within beta of pi/2."""
    r = theta % math.pi
    if abs(r - 0.5 * math.pi) < beta:
        return EDGE
    return HEADS if math.cos(theta) > 0.0 else TAILS


@njit(cache=True, inline="always")
def _record(log, n, state, event, k2, friction=0):
    log[n, L_T] = state[S_T]
    log[n, L_Z] = state[S_Z]
    log[n, L_V] = state[S_V]
    log[n, L_THETA] = state[S_THETA] + 2.0 * math.pi * state[S_TURNS]
    log[n, L_OMEGA] = state[S_OMEGA]
    log[n, L_EVENT] = event
    log[n, L_CORNER] = state[S_CORNER]
    if friction:
        vx = state[S_VX]
        log[n, L_ENERGY] = energy(state, k2) + 0.5 * vx * vx     # total, with Vx^2/2
    else:
        log[n, L_ENERGY] = energy(state, k2)


@njit(cache=True)
def toss(state, counters, params, max_events, log, stop=0, law=0, friction=0, cusp=0):
    """Run one toss from ``state`` until the outcome is fixed or the budget is spent.

    ``log`` is an (m, N_LOG) array: row 0 gets the launch and row n the n-th
    event, as long as rows remain; m = 0 records nothing. Returns the outcome
    code; TRUNCATED if ``max_events`` events (or one search's iterations) ran out.
    Returns also the number of log rows written. The flags default to the paper;
    with friction the state has N_STATE_FRICTION entries (S_VX) and the log's
    energy column is the total energy E + Vx^2/2.
    """
    k2 = params[P_K2]
    rows = 0
    if log.shape[0] > 0:
        _record(log, 0, state, LAUNCH, k2, friction)
        rows = 1
    while True:
        if truncated_before(state, counters, params, max_events, stop, friction):
            return TRUNCATED, rows
        event = next_event(state, counters, params, stop, law, friction, cusp)
        if rows < log.shape[0]:
            _record(log, rows, state, event, k2, friction)
            rows += 1
        res = toss_result(event, state, params[P_BETA])
        if res != NOT_FIXED:
            return res, rows


N_BATCH_COUNTS = 5   # impacts, slides, liftoffs, cusps, events
N_FINAL = 5          # t, Z, V, theta (unwrapped), omega


@njit(cache=True)
def toss_fx(state, counters, params, max_events, log, stop, law, friction, cusp):
    """``toss`` with the effect flags forced to compile-time literals (scene traces)."""
    stop = literally(stop)
    law = literally(law)
    friction = literally(friction)
    cusp = literally(cusp)
    return toss(state, counters, params, max_events, log, stop, law, friction, cusp)


# The batch entry points run the tosses as interleaved lanes (lanes.py); re-exported here.
from .lanes import toss_batch, toss_batch_fx  # noqa: E402,F401  (lanes.py imports this module)
