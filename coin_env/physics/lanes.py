"""The batch kernel: several tosses interleaved per thread ("lanes").

One toss is a chain of flight-search iterations, each needing the previous one's
result (docs/speed.md): one chain at a time leaves most of the core idle. Here every
thread task (a chunk of up to ``CHUNK`` tosses, claimed by the next free thread:
``tasks.py``) keeps up to ``columns.LANES`` tosses in flight at once and advances their
searches together, one iteration of every lane per pass (``columns.search_pass``:
vectorised, the lanes' flight state in columns), so the core overlaps the independent
chains of neighbouring lanes.

A lane holds one toss: its row of ``states`` and ``counters``, its index, and during a
flight search its columns. An impact followed by the next search is taken in the columns
too (``columns._impact``: nine of the nickel's 10.5 events per toss; the paper's stop rule
and restitution, without friction or the simultaneous cusp). Otherwise, between flight
searches a lane runs its toss serially (``_to_flight``: the budget rule, the stop rule,
slides; the same functions ``kernel.toss`` calls through ``next_event``). A lane whose
toss ends writes its results and takes the chunk's next toss.

Same results, toss for toss, as ``kernel.toss``: each toss runs the same compiled
event functions on its own state in the same order (``kernel._flight`` is
``flight_begin`` and a loop of ``flight_iter``: ``probe_values``, then
``flight_resolve``, which the columns run as their docstring says), so the float
operations are the same; only the order in which *different* tosses' operations run
changes. ``toss_batch_serial`` is the per-toss loop (one ``kernel.toss`` per launch),
kept as the reference of the tests and the baseline of ``scripts/kernel_ab.py``.
"""

import math

import numpy as np
from numba import literally, njit, prange

from .codes import NOT_FIXED, TRUNCATED
from .columns import (LANES, begin_search, end_search, needs_resolve, new_columns, resolve,
                      search_pass)
from .jitcache import literal_entry
from .kernel import (CONTINUE, IN_FLIGHT, N_BATCH_COUNTS, N_FINAL, N_LOG, event_begin,
                     init_state, toss, toss_result, truncated_before)
from .params import (CUSP_SIMULTANEOUS, C_EVENTS, C_IMPACTS, LAW_CONSTANT, N_COUNTERS, N_STATE,
                     N_STATE_FRICTION, P_BETA, STOP_ENERGY, S_OMEGA, S_T, S_THETA, S_TURNS, S_V,
                     S_VX, S_Z)
from .tasks import n_workers, new_counter, next_task

CHUNK = 4096       # tosses per thread task at most (``_task_size``)
TASKS = 64         # thread tasks of a batch at least, where CHUNK allows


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
            states, counters, index, col, stop, friction, cusp):
    """Give ``lane`` the chunk's next toss that needs a flight search (tosses that end
    before one are finished here), and begin that search in the columns ``col``. Returns
    the next unused index, and whether the lane got a toss (False: the chunk is used up)."""
    state, cnt = states[lane], counters[lane]
    while nxt < hi:
        i = nxt
        nxt += 1
        _launch(state, cnt, z[i], v[i], theta[i], omega[i], friction)
        res = _to_flight(state, cnt, params, max_events, stop, friction, cusp)
        if res == NOT_FIXED:
            index[lane] = i
            begin_search(col, lane, state, cnt, params, friction)
            return nxt, True
        _write(i, res, state, cnt, outcomes, counts, final)
    end_search(col, lane)
    return nxt, False


@njit(cache=True, _nrt=False)
def _chunk(lo, hi, z, v, theta, omega, params, max_events, outcomes, counts, final, states,
           counters, index, col, stop, law, friction, cusp):
    """Tosses lo..hi-1 in the lanes 0..n-1 of the columns ``col`` (n = the rows of
    ``states``, at most LANES), lane j on row j of ``states``: ``index[j]`` is its toss.

    Compiled without numba's reference counting (``_nrt=False``; it allocates nothing):
    the row views ``states[j]`` would otherwise cost an atomic increment and decrement
    each per use, which serialise the lanes' memory traffic.
    """
    n_lanes = states.shape[0]
    beta = params[P_BETA]
    # impacts chained in the columns (columns._impact): the paper's stop rule and
    # restitution, no friction, no simultaneous cusp
    chain = 1.0 if (stop == STOP_ENERGY and law == LAW_CONSTANT and not friction
                    and cusp != CUSP_SIMULTANEOUS) else 0.0
    nxt = lo
    live = 0
    for lane in range(n_lanes):
        nxt, got = _refill(lane, nxt, hi, z, v, theta, omega, params, max_events, outcomes,
                           counts, final, states, counters, index, col, stop, friction, cusp)
        if got:
            live += 1
    while live > 0:
        search_pass(col, params, chain, float(max_events))
        for lane in range(n_lanes):                     # the iterations the pass left
            if not needs_resolve(col, lane):
                continue
            state, cnt = states[lane], counters[lane]
            event = resolve(col, lane, state, cnt, params, law, friction, cusp)
            if event == CONTINUE:
                continue
            res = toss_result(event, state, beta)       # BUDGET: TRUNCATED
            if res == NOT_FIXED:
                res = _to_flight(state, cnt, params, max_events, stop, friction, cusp)
                if res == NOT_FIXED:                    # the next flight search of this toss
                    begin_search(col, lane, state, cnt, params, friction)
                    continue
            _write(index[lane], res, state, cnt, outcomes, counts, final)
            nxt, got = _refill(lane, nxt, hi, z, v, theta, omega, params, max_events,
                               outcomes, counts, final, states, counters, index, col, stop,
                               friction, cusp)
            if not got:
                live -= 1


@njit(cache=True)
def _task_size(n):
    """Tosses per thread task: n / TASKS, at least LANES and at most CHUNK.

    A task's lanes drain at its end (fewer than LANES live while its last tosses finish:
    94 % of the passes' lanes are live with 256 tosses per task, 99.6 % with 4 096, on the
    nickel). The threads claim tasks as they free up (``tasks.py``), so they finish within
    about one task of each other; TASKS tasks or more keep that a small part of the batch.
    """
    return max(LANES, min(CHUNK, -(-n // TASKS)))


@njit(cache=True)
def _outputs(n):
    """The batch outputs for n tosses: outcomes, counters and final states."""
    return np.empty(n, np.int8), np.empty((n, N_BATCH_COUNTS), np.int32), np.empty((n, N_FINAL))


@njit(cache=True, parallel=True)
def toss_batch_lanes(z, v, theta, omega, params, max_events, n_lanes, stop, law, friction, cusp):
    """``toss_batch_fx`` with ``n_lanes`` tosses interleaved per thread (1 to LANES).

    Returns outcomes (int8, (n,)), counters (int32, (n, 5): impacts, slides,
    lift-offs, cusps, events) and final states (float64, (n, 5): t, Z, V,
    unwrapped theta, omega).
    """
    stop = literally(stop)
    law = literally(law)
    friction = literally(friction)
    cusp = literally(cusp)
    if n_lanes < 1 or n_lanes > LANES:
        raise ValueError("toss_batch_lanes: n_lanes must be 1 to columns.LANES")
    n = theta.shape[0]
    outcomes, counts, final = _outputs(n)
    n_state = N_STATE_FRICTION if friction else N_STATE
    size = _task_size(n)
    n_tasks = (n + size - 1) // size
    counter = new_counter()
    for _worker in prange(n_workers(n_tasks)):        # tasks claimed as threads free up
        states = np.empty((n_lanes, n_state))
        counters = np.zeros((n_lanes, N_COUNTERS), np.int64)
        index = np.empty(n_lanes, np.int64)
        col = new_columns()
        ic = next_task(counter)
        while ic < n_tasks:
            _chunk(ic * size, min(n, (ic + 1) * size), z, v, theta, omega, params, max_events,
                   outcomes, counts, final, states, counters, index, col, stop, law, friction,
                   cusp)
            ic = next_task(counter)
    return outcomes, counts, final


def toss_batch(z, v, theta, omega, params, max_events):
    """Run n tosses of the paper's model in parallel: ``toss_batch_fx`` with every flag 0.

    Returns outcomes (int8, (n,)), counters (int32, (n, 5): impacts, slides,
    lift-offs, cusps, events) and final states (float64, (n, 5): t, Z, V,
    unwrapped theta, omega).
    """
    return toss_batch_fx(z, v, theta, omega, params, max_events, 0, 0, 0, 0)


def toss_batch_fx(z, v, theta, omega, params, max_events, stop, law, friction, cusp):
    """Run n tosses in parallel (chunks of up to ``CHUNK`` per thread task, ``LANES``
    interleaved tosses per thread), specialised on the flags: ``toss_batch_lanes`` with
    ``LANES`` lanes.

    The flags (see kernel.py's docstring) are compile-time literals, so each combination
    is its own cached compilation. With friction every toss starts with Vx = 0. Returns as
    ``toss_batch``; the same results as ``kernel.toss`` per launch. A Python function, not a
    compiled wrapper: it calls the compiled batch's entry point for the flags
    (``jitcache.literal_entry``; a cached compiled caller of a parallel function can crash
    when loaded, numba issue #8578).
    """
    args = (z, v, theta, omega, params, max_events, LANES)
    return literal_entry(toss_batch_lanes, args, (stop, law, friction, cusp))(
        *args, stop, law, friction, cusp)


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
    size = _task_size(n)
    n_tasks = (n + size - 1) // size
    counter = new_counter()
    for _worker in prange(n_workers(n_tasks)):
        state = np.empty(n_state)
        counters = np.zeros(N_COUNTERS, np.int64)
        no_log = np.empty((0, N_LOG))
        ic = next_task(counter)
        while ic < n_tasks:
            for i in range(ic * size, min(n, (ic + 1) * size)):
                _launch(state, counters, z[i], v[i], theta[i], omega[i], friction)
                res, _ = toss(state, counters, params, max_events, no_log, stop, law, friction,
                              cusp)
                _write(i, res, state, counters, outcomes, counts, final)
            ic = next_task(counter)
    return outcomes, counts, final
