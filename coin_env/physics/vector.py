"""One event for every toss of a batch, in one compiled call: the passive vector env's step.

``step_batch_fx`` advances each row of an (n, n_state) state array (with its row of an
(n, N_COUNTERS) counter array) by one event, ``kernel.next_event``'s -- the function
``kernel.toss`` loops over, so there is still one physics: ``next_event`` is
``kernel.event_begin`` and, in flight, the search ``flight_begin`` + ``flight_iter``,
which runs here for ``columns.LANES`` rows interleaved (``columns.search_pass`` and
``columns.resolve``: the same float operations). It
classifies a toss whose episode ended with ``kernel.toss``'s rules: event FIXED (the stop rule) gives the
outcome of theta (``kernel.outcome``); event BUDGET, or ``max_events`` events used with
the outcome not fixed, gives TRUNCATED. An ended toss restarts at once from its next
launch (same-step autoreset): the next unused launch (Z_d, theta_d, V_d, omega_d) of its
row of ``draws`` (the caller draws these ahead from each toss's own random stream and
keeps ``pos`` < m before every call).

For each row it writes the observation [Z, V, cos theta, sin theta, omega, E] (theta
unwrapped, E of eq. 2 without Vx^2/2) and the info table (``I_*`` rows below): for a
running toss of its new state, for an ended one of the restarted toss (event LAUNCH),
with the ended toss's own observation and info in ``final_obs`` / ``final_info``. These
are the values ``CoinTossEnv`` computes in Python from the same state, with the same
float operations in the same order (so they agree bit for bit).

The flags (stop, law, friction, cusp; ``params.py``) are numba literals, forced with
``literally`` as in ``lanes.toss_batch_lanes``: call the compiled entry point of the
literal signature (``jitcache.literal_entry``). ``step_serial_fx`` is the same step without
threads, for small batches where starting the thread pool costs more than it saves.
"""

import math

import numpy as np
from numba import literally, njit, prange

from .codes import BUDGET, FIXED, LAUNCH, NOT_FIXED, TRUNCATED
from .impact import energy
from .kernel import (CONTINUE, IN_FLIGHT, event_begin, init_state, is_fixed,
                     next_event, outcome)
from .columns import (LANES, begin_search, end_search, needs_resolve, new_columns, resolve,
                      search_pass)
from .params import (C_EVENTS, C_IMPACTS, C_LIFTOFFS, C_SLIDES, N_STATE, P_BETA, P_K2, S_OMEGA,
                     S_T, S_THETA, S_TURNS, S_V, S_VX, S_Z)
from .tasks import n_workers, new_counter, next_task

# rows of the info table (float64, (N_INFO, n)); counts and event codes are exact in float64
I_TIME, I_THETA, I_IMPACTS, I_SLIDES, I_LIFTOFFS, I_EVENT, I_Z0, I_THETA0, I_V0, I_OMEGA0 = range(10)
N_INFO = 10
# columns of the launch array (float64, (n, 4)): one row per toss, its episode's launch
D_Z, D_THETA, D_V, D_OMEGA = range(4)
N_OBS = 6

CHUNK = 64          # rows per thread task


@njit(cache=True, inline="always")
def _observe(obs, info, i, state, counters, event, launch, k2):
    """Row i of the observation and of the info table from a state (CoinTossEnv's values)."""
    theta = state[S_THETA] + 2.0 * math.pi * state[S_TURNS]      # unwrapped, as kernel._record
    obs[i, 0] = state[S_Z]
    obs[i, 1] = state[S_V]
    obs[i, 2] = math.cos(theta)
    obs[i, 3] = math.sin(theta)
    obs[i, 4] = state[S_OMEGA]
    obs[i, 5] = energy(state, k2)                                # eq. (2)
    info[I_TIME, i] = state[S_T]
    info[I_THETA, i] = theta
    info[I_IMPACTS, i] = counters[C_IMPACTS]
    info[I_SLIDES, i] = counters[C_SLIDES]
    info[I_LIFTOFFS, i] = counters[C_LIFTOFFS]
    info[I_EVENT, i] = event
    info[I_Z0, i] = launch[D_Z]
    info[I_THETA0, i] = launch[D_THETA]
    info[I_V0, i] = launch[D_V]
    info[I_OMEGA0, i] = launch[D_OMEGA]


@njit(cache=True)
def _start(state, counters, launch):
    """Launch a toss (``kernel.init_state``); with friction Vx starts at 0."""
    init_state(state, counters, launch[D_Z], launch[D_V], launch[D_THETA], launch[D_OMEGA])
    if state.shape[0] > N_STATE:
        state[S_VX] = 0.0


@njit(cache=True, inline="always")
def _finish_row(i, event, states, counters, params, max_events, launches, draws, pos, obs,
                info, final_obs, final_info, codes, stop, friction):
    """Row i after its event: its code (``kernel.toss``'s rules), observation and info,
    and the same-step autoreset of an ended toss."""
    state = states[i]
    cnt = counters[i]
    k2 = params[P_K2]
    code = NOT_FIXED
    if event == FIXED:
        code = outcome(state[S_THETA], params[P_BETA])
    elif event == BUDGET or (cnt[C_EVENTS] >= max_events
                             and not is_fixed(state, cnt, params, stop, friction)):
        code = TRUNCATED                                # kernel.toss's truncation rule
    codes[i] = code
    launch = launches[i]
    if code == NOT_FIXED:
        _observe(obs, info, i, state, cnt, event, launch, k2)
        return
    _observe(final_obs, final_info, i, state, cnt, event, launch, k2)
    for j in range(launch.shape[0]):                   # same-step autoreset
        launch[j] = draws[i, pos[i], j]
    pos[i] += 1
    _start(state, cnt, launch)
    _observe(obs, info, i, state, cnt, LAUNCH, launch, k2)


@njit(cache=True)
def _take_row(lane, nxt, hi, states, counters, params, max_events, launches, draws, pos, obs,
              info, final_obs, final_info, codes, rows, col, stop, friction, cusp):
    """Start the next rows' events (``kernel.event_begin``) until one needs a flight search,
    which ``lane`` takes in the columns ``col`` (rows[lane] = its row, or -1 when the rows
    are used up); the other rows are finished at once. Returns the next unused row."""
    while nxt < hi:
        i = nxt
        nxt += 1
        event = event_begin(states[i], counters[i], params, stop, friction, cusp)
        if event == IN_FLIGHT:
            rows[lane] = i
            begin_search(col, lane, states[i], counters[i], params, friction)
            return nxt
        _finish_row(i, event, states, counters, params, max_events, launches, draws, pos, obs,
                    info, final_obs, final_info, codes, stop, friction)
    rows[lane] = -1
    end_search(col, lane)
    return nxt


@njit(cache=True, _nrt=False)
def _step_lanes(lo, hi, states, counters, params, max_events, launches, draws, pos, obs, info,
                final_obs, final_info, codes, rows, col, stop, law, friction, cusp):
    """Rows lo..hi-1, one event each, with the flight searches interleaved in the lanes of
    the columns ``col`` (``columns.search_pass``; rows[j] is lane j's row):
    ``kernel.next_event`` is ``event_begin``, then in flight ``flight_begin`` and
    ``flight_iter`` until the event, which the columns run as their docstring says."""
    nxt = lo
    live = 0
    for lane in range(LANES):
        nxt = _take_row(lane, nxt, hi, states, counters, params, max_events, launches, draws,
                        pos, obs, info, final_obs, final_info, codes, rows, col, stop,
                        friction, cusp)
        live += rows[lane] >= 0
    while live > 0:
        search_pass(col, params)
        for lane in range(LANES):
            if not needs_resolve(col, lane):
                continue
            i = rows[lane]
            event = resolve(col, lane, states[i], counters[i], params, law, friction, cusp)
            if event == CONTINUE:
                continue
            _finish_row(i, event, states, counters, params, max_events, launches, draws,
                        pos, obs, info, final_obs, final_info, codes, stop, friction)
            nxt = _take_row(lane, nxt, hi, states, counters, params, max_events, launches,
                            draws, pos, obs, info, final_obs, final_info, codes, rows, col,
                            stop, friction, cusp)
            live -= rows[lane] < 0


@njit(cache=True)
def step_rows(lo, hi, states, counters, params, max_events, launches, draws, pos, obs, info,
              final_obs, final_info, codes, stop, law, friction, cusp):
    """Rows lo..hi-1 of ``step_batch_fx`` (the arguments are described there), their
    flight searches ``columns.LANES`` at a time (``_step_lanes``); fewer rows than lanes
    take one ``kernel.next_event`` each (the lanes' set-up costs more than they save:
    2.3 us of a 4.3 us step at one sub-env)."""
    if hi - lo < LANES:
        for i in range(lo, hi):
            event = next_event(states[i], counters[i], params, stop, law, friction, cusp)
            _finish_row(i, event, states, counters, params, max_events, launches, draws, pos, obs,
                        info, final_obs, final_info, codes, stop, friction)
        return
    rows = np.full(LANES, -1, np.int64)
    _step_lanes(lo, hi, states, counters, params, max_events, launches, draws, pos, obs, info,
                final_obs, final_info, codes, rows, new_columns(), stop, law, friction, cusp)


@njit(cache=True, parallel=True)
def step_batch_fx(states, counters, params, max_events, launches, draws, pos, obs, info,
                  final_obs, final_info, codes, stop, law, friction, cusp):
    """Advance every toss by one event, restarting the ended ones; threads over chunks of rows.

    states (n, n_state) and counters (n, N_COUNTERS) are updated in place; ``launches``
    (n, 4) is each toss's launch (``D_*`` columns; updated on restart), ``draws`` (n, m, 4)
    the future launches of each toss, consumed at ``pos`` (n,), which is advanced. Outputs: ``obs`` (n, 6) and
    ``info`` (N_INFO, n) of the state returned, ``final_obs`` / ``final_info`` (written
    only for the ended rows) and ``codes`` (int8, (n,)): NOT_FIXED for a running toss,
    else its outcome code (HEADS, TAILS, EDGE or TRUNCATED).
    """
    stop = literally(stop)
    law = literally(law)
    friction = literally(friction)
    cusp = literally(cusp)
    n = states.shape[0]
    n_chunks = (n + CHUNK - 1) // CHUNK
    counter = new_counter()
    for _worker in prange(n_workers(n_chunks)):       # chunks claimed as threads free up
        c = next_task(counter)
        while c < n_chunks:
            step_rows(c * CHUNK, min(n, (c + 1) * CHUNK), states, counters, params, max_events,
                      launches, draws, pos, obs, info, final_obs, final_info, codes, stop, law,
                      friction, cusp)
            c = next_task(counter)


@njit(cache=True)
def step_serial_fx(states, counters, params, max_events, launches, draws, pos, obs, info,
                   final_obs, final_info, codes, stop, law, friction, cusp):
    """``step_batch_fx`` in the calling thread (for small batches)."""
    stop = literally(stop)
    law = literally(law)
    friction = literally(friction)
    cusp = literally(cusp)
    step_rows(0, states.shape[0], states, counters, params, max_events, launches, draws,
              pos, obs, info, final_obs, final_info, codes, stop, law, friction, cusp)


@njit(cache=True)
def start_batch(states, counters, launches, obs, info, k2):
    """Launch every toss from its row of ``launches``; write its observation and info (event LAUNCH)."""
    for i in range(states.shape[0]):
        _start(states[i], counters[i], launches[i])
        _observe(obs, info, i, states[i], counters[i], LAUNCH, launches[i], k2)
