"""The batch kernel: several tosses interleaved per thread ("lanes").

One toss is a chain of flight-search iterations, each needing the previous one's
result (docs/speed.md): one chain at a time leaves most of the core idle. Here every
thread task (a chunk of ``CHUNK`` tosses) keeps ``LANES`` tosses in flight at once and
advances them round-robin, one ``kernel.flight_iter`` per lane per pass, so the
out-of-order core overlaps the independent chains of neighbouring lanes.

A lane holds one toss: its row of ``states`` and ``counters``, its index, its search's
``vrest`` (``kernel.flight_begin``) and iteration count. Between flight searches a lane
runs its toss serially (``_to_flight``: the budget rule, the stop rule, slides; the
same functions ``kernel.toss`` calls through ``next_event``). A lane whose toss ends
writes its results and takes the chunk's next toss.

Same results, toss for toss, as ``kernel.toss``: each toss runs the same compiled
event functions on its own state in the same order (``_flight`` is ``flight_begin``
and a loop of ``flight_iter``), so the float operations are the same; only the order
in which *different* tosses' operations run changes. ``toss_batch_serial`` is the
per-toss loop (one ``kernel.toss`` per launch), kept as the reference of the tests
and the baseline of ``scripts/kernel_ab.py``.
"""

import math

import numpy as np
from numba import literal_unroll, literally, njit, prange

from .codes import BUDGET, NOT_FIXED, TRUNCATED
from .kernel import (CONTINUE, IN_FLIGHT, N_BATCH_COUNTS, N_FINAL, N_LOG, N_PROBE, event_begin,
                     flight_begin, flight_resolve, init_state, probe_values, toss, toss_result,
                     truncated_before)
from .params import (C_EVENTS, C_IMPACTS, N_COUNTERS, N_STATE, N_STATE_FRICTION, P_BETA,
                     P_CONTACT_TOL, P_COSB, P_MAX_ITER, P_SINB, S_OMEGA, S_T, S_THETA, S_TURNS,
                     S_V, S_VX, S_Z)

LANES = 16         # tosses interleaved per thread (docs/speed.md, the table of K)
CHUNK = 256        # tosses per thread task
_ROWS = tuple(range(N_PROBE))


@njit(cache=True, inline="always")
def _launch(state, counters, z, v, theta, omega, friction):
    init_state(state, counters, z, v, theta, omega)
    if friction:
        state[S_VX] = 0.0


@njit(cache=True, inline="always")
def _write(i, res, state, counters, outcomes, counts, final):
    """Toss i's outcome, counters and final state (the batch outputs)."""
    outcomes[i] = res
    for j in range(N_BATCH_COUNTS - 1):
        counts[i, j] = counters[C_IMPACTS + j]
    counts[i, N_BATCH_COUNTS - 1] = counters[C_EVENTS]
    final[i, 0] = state[S_T]
    final[i, 1] = state[S_Z]
    final[i, 2] = state[S_V]
    final[i, 3] = state[S_THETA] + 2.0 * math.pi * state[S_TURNS]
    final[i, 4] = state[S_OMEGA]


@njit(cache=True, inline="always")
def _to_flight(state, counters, params, max_events, stop, friction, cusp):
    """Run a toss (``kernel.toss``'s loop) until its next flight search begins.

    Returns NOT_FIXED when a search is to run, else the toss's result (outcome or
    TRUNCATED).
    """
    beta = params[P_BETA]
    while True:
        if truncated_before(state, counters, params, max_events, stop, friction):
            return TRUNCATED
        event = event_begin(state, counters, params, stop, friction, cusp)
        if event == IN_FLIGHT:
            return NOT_FIXED
        res = toss_result(event, state, beta)
        if res != NOT_FIXED:
            return res


@njit(cache=True)
def _refill(lane, nxt, hi, z, v, theta, omega, params, max_events, outcomes, counts, final,
            states, counters, index, rows, vrest, iters, stop, friction, cusp):
    """Give ``lane`` the chunk's next toss that needs a flight search (tosses that end
    before one are finished here). Returns the next unused index; rows[lane] = -1 when
    the chunk is used up."""
    state, cnt = states[lane], counters[lane]
    while nxt < hi:
        i = nxt
        nxt += 1
        _launch(state, cnt, z[i], v[i], theta[i], omega[i], friction)
        res = _to_flight(state, cnt, params, max_events, stop, friction, cusp)
        if res == NOT_FIXED:
            index[lane] = i
            rows[lane] = lane
            vrest[lane] = flight_begin(state, params, friction)
            iters[lane] = 0
            return nxt
        _write(i, res, state, cnt, outcomes, counts, final)
    rows[lane] = -1
    return nxt


@njit(cache=True, error_model="numpy")
def _probe(x, sinb, cosb, tol, probe):
    """``kernel.probe_values`` of every lane into the columns of ``probe`` (N_PROBE,
    n_lanes), from the lanes' (Z, V, omega, theta, u_rest) in the columns of ``x``
    (5, n_lanes).

    One loop over the lanes without branches, which LLVM vectorises (AVX2: four lanes
    per instruction; it needs contiguous rows, a run-time trip count, a loop of moderate
    size, and division that cannot raise: error_model="numpy", the divisors being
    positive changes nothing). IEEE arithmetic is the same, bit for bit, in vector and
    scalar registers.
    """
    for lane in range(x.shape[1]):
        q = probe_values(x[0, lane], x[1, lane], x[2, lane], x[3, lane], sinb, cosb,
                         x[4, lane], tol)
        for j in literal_unroll(_ROWS):
            probe[j, lane] = q[j]


@njit(cache=True, inline="always")
def _column(p, j):
    """Column j of the probe array as ``kernel.flight_probe``'s tuple."""
    return (p[0, j], p[1, j], p[2, j], p[3, j], p[4, j])


@njit(cache=True, _nrt=False, inline="always")
def search_pass(states, counters, rows, params, vrest, iters, x, probe, events, law, friction,
                cusp):
    """One flight-search iteration (``kernel.flight_iter``) for every live lane.

    Lane j advances the search of row ``rows[j]`` of ``states`` / ``counters``
    (rows[j] < 0: the lane is idle), with that search's ``vrest[j]``
    (``kernel.flight_begin``) and iteration count ``iters[j]``. ``events[j]`` gets
    CONTINUE, the event code, or BUDGET once the search's ``max_iter`` iterations
    have run without an event (``kernel._flight``'s rule). ``x`` (5, n) and ``probe``
    (N_PROBE, n) are scratch. First ``kernel.probe_values`` for all lanes at once
    (``_probe``, vectorised), then ``kernel.flight_resolve`` lane by lane.

    Compiled without numba's reference counting (``_nrt=False``; it allocates
    nothing): the row views ``states[r]`` would otherwise cost an atomic increment
    and decrement each per iteration, which serialise the lanes' memory traffic.
    """
    probe_pass(states, rows, params, vrest, x, probe)
    for lane in range(rows.shape[0]):
        if rows[lane] >= 0:
            events[lane] = resolve_lane(lane, states, counters, rows, params, vrest, iters,
                                        probe, law, friction, cusp)


@njit(cache=True, _nrt=False, inline="always")
def probe_pass(states, rows, params, vrest, x, probe):
    """``search_pass``'s first half: the live lanes' (Z, V, omega, theta, u_rest) into
    ``x`` and their ``kernel.probe_values`` into ``probe`` (``_probe``, vectorised)."""
    for lane in range(rows.shape[0]):
        r = rows[lane]
        if r >= 0:
            x[0, lane] = states[r, S_Z]
            x[1, lane] = states[r, S_V]
            x[2, lane] = states[r, S_OMEGA]
            x[3, lane] = states[r, S_THETA]
            x[4, lane] = vrest[lane]
    _probe(x, params[P_SINB], params[P_COSB], params[P_CONTACT_TOL], probe)


@njit(cache=True, _nrt=False, inline="always")
def resolve_lane(lane, states, counters, rows, params, vrest, iters, probe, law, friction, cusp):
    """``search_pass``'s second half for one live lane: ``kernel.flight_resolve`` of its
    probe column, or BUDGET once its search's ``max_iter`` iterations have run."""
    if iters[lane] >= int(params[P_MAX_ITER]):
        return BUDGET
    iters[lane] += 1
    r = rows[lane]
    return flight_resolve(states[r], counters[r], params, vrest[lane], _column(probe, lane),
                          law, friction, cusp)


@njit(cache=True, _nrt=False)
def _chunk(lo, hi, z, v, theta, omega, params, max_events, outcomes, counts, final, states,
           counters, index, rows, vrest, iters, x, probe, stop, law, friction, cusp):
    """Tosses lo..hi-1 as interleaved lanes, lane j on row j of ``states`` (module
    docstring): ``index[j]`` is its toss, ``rows[j]`` = j while it holds one (else -1)."""
    n_lanes = rows.shape[0]
    beta = params[P_BETA]
    nxt = lo
    live = 0
    for lane in range(n_lanes):
        nxt = _refill(lane, nxt, hi, z, v, theta, omega, params, max_events, outcomes, counts,
                      final, states, counters, index, rows, vrest, iters, stop, friction, cusp)
        live += rows[lane] >= 0
    while live > 0:
        probe_pass(states, rows, params, vrest, x, probe)
        for lane in range(n_lanes):                     # search_pass, each event handled at once
            if rows[lane] < 0:
                continue
            event = resolve_lane(lane, states, counters, rows, params, vrest, iters, probe,
                                 law, friction, cusp)
            if event == CONTINUE:
                continue
            state, cnt = states[lane], counters[lane]
            res = toss_result(event, state, beta)   # BUDGET: TRUNCATED
            if res == NOT_FIXED:
                res = _to_flight(state, cnt, params, max_events, stop, friction, cusp)
                if res == NOT_FIXED:                    # the next flight search of this toss
                    vrest[lane] = flight_begin(state, params, friction)
                    iters[lane] = 0
                    continue
            _write(index[lane], res, state, cnt, outcomes, counts, final)
            nxt = _refill(lane, nxt, hi, z, v, theta, omega, params, max_events, outcomes,
                          counts, final, states, counters, index, rows, vrest, iters, stop,
                          friction, cusp)
            live -= rows[lane] < 0


@njit(cache=True)
def lane_scratch(n_lanes):
    """The per-lane arrays of ``search_pass``: rows, vrest, iters, x, probe, events."""
    return (np.full(n_lanes, -1, np.int64), np.zeros(n_lanes), np.zeros(n_lanes, np.int64),
            np.zeros((5, n_lanes)), np.empty((N_PROBE, n_lanes)), np.zeros(n_lanes, np.int64))


@njit(cache=True)
def _outputs(n):
    """The batch outputs for n tosses: outcomes, counters and final states."""
    return np.empty(n, np.int8), np.empty((n, N_BATCH_COUNTS), np.int32), np.empty((n, N_FINAL))


@njit(cache=True, parallel=True)
def toss_batch_lanes(z, v, theta, omega, params, max_events, n_lanes, stop, law, friction, cusp):
    """``toss_batch_fx`` with ``n_lanes`` tosses interleaved per thread (>= 1).

    Returns outcomes (int8, (n,)), counters (int32, (n, 5): impacts, slides,
    lift-offs, cusps, events) and final states (float64, (n, 5): t, Z, V,
    unwrapped theta, omega).
    """
    stop = literally(stop)
    law = literally(law)
    friction = literally(friction)
    cusp = literally(cusp)
    n = theta.shape[0]
    outcomes, counts, final = _outputs(n)
    n_state = N_STATE_FRICTION if friction else N_STATE
    for ic in prange((n + CHUNK - 1) // CHUNK):
        states = np.empty((n_lanes, n_state))
        counters = np.zeros((n_lanes, N_COUNTERS), np.int64)
        index = np.empty(n_lanes, np.int64)
        rows, vrest, iters, x, probe, _ = lane_scratch(n_lanes)
        _chunk(ic * CHUNK, min(n, (ic + 1) * CHUNK), z, v, theta, omega, params, max_events,
               outcomes, counts, final, states, counters, index, rows, vrest, iters, x, probe,
               stop, law, friction, cusp)
    return outcomes, counts, final


@njit(cache=True)
def toss_batch(z, v, theta, omega, params, max_events):
    """Run n tosses of the paper's model in parallel: ``toss_batch_fx`` with every flag 0.

    Returns outcomes (int8, (n,)), counters (int32, (n, 5): impacts, slides,
    lift-offs, cusps, events) and final states (float64, (n, 5): t, Z, V,
    unwrapped theta, omega).
    """
    return toss_batch_fx(z, v, theta, omega, params, max_events, 0, 0, 0, 0)


@njit(cache=True)
def toss_batch_fx(z, v, theta, omega, params, max_events, stop, law, friction, cusp):
    """Run n tosses in parallel (chunks of ``CHUNK`` per thread task, ``LANES`` interleaved
    tosses per thread), specialised on the flags.

    The flags (see kernel.py's docstring) are forced to literals, so each combination
    is its own cached compilation. With friction every toss starts with Vx = 0.
    Returns as ``toss_batch``; the same results as ``kernel.toss`` per launch.
    """
    stop = literally(stop)
    law = literally(law)
    friction = literally(friction)
    cusp = literally(cusp)
    return toss_batch_lanes(z, v, theta, omega, params, max_events, LANES, stop, law, friction,
                            cusp)


@njit(cache=True, parallel=True)
def toss_batch_serial(z, v, theta, omega, params, max_events, stop, law, friction, cusp):
    """The per-toss batch: one ``kernel.toss`` per launch (no interleaving). Returns as
    ``toss_batch``; the reference for the lane batch."""
    stop = literally(stop)
    law = literally(law)
    friction = literally(friction)
    cusp = literally(cusp)
    n = theta.shape[0]
    outcomes, counts, final = _outputs(n)
    n_state = N_STATE_FRICTION if friction else N_STATE
    for ic in prange((n + CHUNK - 1) // CHUNK):
        state = np.empty(n_state)
        counters = np.zeros(N_COUNTERS, np.int64)
        no_log = np.empty((0, N_LOG))
        for i in range(ic * CHUNK, min(n, (ic + 1) * CHUNK)):
            _launch(state, counters, z[i], v[i], theta[i], omega[i], friction)
            res, _ = toss(state, counters, params, max_events, no_log, stop, law, friction, cusp)
            _write(i, res, state, counters, outcomes, counts, final)
    return outcomes, counts, final
