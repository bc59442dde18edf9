"""One event for every 3D toss of a batch, in one compiled call: the 3D vector env's step.

The 3D disc's counterpart of ``physics/vector.py``. ``step_batch_3d`` advances each row of
an (n, N_DSTATE) state array (with its row of an (n, N_DCOUNTERS) counter array) by one
call of ``disc_kernel.next_event_3d`` -- the function ``toss_3d``, the batch and the
single env ``CoinToss3DEnv`` call, so there is still one physics. An ended episode is
classified with the single env's rules: event FIXED gives ``outcome_3d(n_z)``, or
TRUNCATED if the disc rocks for ever across a basin boundary (``D_TRAPPED == 2``); event
BUDGET, or ``max_events`` events used, gives TRUNCATED. An ended toss restarts at once
(same-step autoreset) from the next unused launch of its row of ``draws`` (the ``L_*``
columns below; the caller draws them ahead from each sub-env's own random stream and
keeps ``pos`` < m before every call).

For each row it writes the observation [z, v (3), n (3), omega (3), E, E - E_locked] and
the info table (``I_*`` rows): for a running toss of its new state, for an ended one of
the restarted toss (event LAUNCH), with the ended toss's own observation and info in
``final_obs`` / ``final_info``. These are the values ``CoinToss3DEnv`` computes in Python
from the same state, with the same float operations in the same order (so they agree bit
for bit; tests/envs/test_vector_env_3d.py). ``step_serial_3d`` is the same step without
threads, for small batches. The physics core: no gym here.
"""

import math

import numpy as np
from numba import njit, prange

from .codes import BUDGET, FIXED, LAUNCH, NOT_FIXED, TRUNCATED
from .disc_flight import disc_energy, spin_rates
from .disc_impact import locked_energy, outcome_3d
from .disc_kernel import init_state_3d, next_event_3d
from .disc_params import (C_EVENTS, C_IMPACTS, D_NX, D_NY, D_NZ, D_T, D_TRAPPED, D_VX, D_VY, D_VZ, D_Z,
                          N_DCOUNTERS, N_DSTATE, Q_BETA, Q_I1, Q_I3)
from .tasks import n_workers, new_counter, next_task

# rows of the info table (float64, (N_INFO, n)); counts, codes and flags are exact in float64
I_TIME, I_TILT, I_IMPACTS, I_EVENTS, I_EVENT, I_UNDECIDED = range(6)
N_INFO = 6
# columns of a launch (float64): the arguments of init_state_3d, in its order
L_Z, L_VX, L_VY, L_VZ, L_NX, L_NY, L_NZ, L_WX, L_WY, L_WZ = range(10)
N_LAUNCH = 10
N_OBS = 12

CHUNK = 64          # rows per thread task (the 2D step's)


@njit(cache=True, inline="always")
def _observe(obs, info, i, state, counters, event, params):
    """Row i of the observation and of the info table from a state (CoinToss3DEnv's values:
    ``_obs`` and ``_make_info``)."""
    i1, i3 = params[Q_I1], params[Q_I3]
    wx, wy, wz, _, _, _ = spin_rates(state, i1, i3)
    e = disc_energy(state, i1, i3)
    obs[i, 0] = state[D_Z]
    obs[i, 1] = state[D_VX]
    obs[i, 2] = state[D_VY]
    obs[i, 3] = state[D_VZ]
    obs[i, 4] = state[D_NX]
    obs[i, 5] = state[D_NY]
    obs[i, 6] = state[D_NZ]
    obs[i, 7] = wx
    obs[i, 8] = wy
    obs[i, 9] = wz
    obs[i, 10] = e
    obs[i, 11] = e - locked_energy(state, params)
    info[I_TIME, i] = state[D_T]
    info[I_TILT, i] = math.acos(max(-1.0, min(1.0, state[D_NZ])))
    info[I_IMPACTS, i] = counters[C_IMPACTS]
    info[I_EVENTS, i] = counters[C_EVENTS]
    info[I_EVENT, i] = event
    info[I_UNDECIDED, i] = 1.0 if state[D_TRAPPED] == 2.0 else 0.0


@njit(cache=True, inline="always")
def _start(state, counters, la, params):
    """Launch a toss from a launch row (``L_*`` columns): ``init_state_3d``, as ``new_state_3d``."""
    init_state_3d(state, counters, la[L_Z], la[L_VX], la[L_VY], la[L_VZ], la[L_NX], la[L_NY],
                  la[L_NZ], la[L_WX], la[L_WY], la[L_WZ], params[Q_I1], params[Q_I3])


@njit(cache=True)
def step_rows_3d(lo, hi, states, counters, params, max_events, draws, pos, obs, info,
                 final_obs, final_info, codes, friction):
    """Rows lo..hi-1 of ``step_batch_3d`` (the arguments are described there)."""
    beta = params[Q_BETA]
    for i in range(lo, hi):
        state = states[i]
        cnt = counters[i]
        if friction:                                    # next_event_3d's friction literal
            event = next_event_3d(state, cnt, params, 1)
        else:
            event = next_event_3d(state, cnt, params)
        code = NOT_FIXED
        if event == FIXED:                              # CoinToss3DEnv.step's classification
            code = TRUNCATED if state[D_TRAPPED] == 2.0 else outcome_3d(state[D_NZ], beta)
        elif event == BUDGET or cnt[C_EVENTS] >= max_events:
            code = TRUNCATED
        codes[i] = code
        if code == NOT_FIXED:
            _observe(obs, info, i, state, cnt, event, params)
            continue
        _observe(final_obs, final_info, i, state, cnt, event, params)
        _start(state, cnt, draws[i, pos[i]], params)     # same-step autoreset
        pos[i] += 1
        _observe(obs, info, i, state, cnt, LAUNCH, params)


@njit(cache=True, parallel=True)
def step_batch_3d(states, counters, params, max_events, draws, pos, obs, info, final_obs,
                  final_info, codes, friction):
    """Advance every 3D toss by one event, restarting the ended ones; threads over chunks of rows.

    states (n, N_DSTATE) and counters (n, N_DCOUNTERS) are updated in place; ``draws``
    (n, m, N_LAUNCH) are the future launches of each toss, consumed at ``pos`` (n,), which
    is advanced. Outputs: ``obs`` (n, 12) and ``info`` (N_INFO, n) of the state returned,
    ``final_obs`` / ``final_info`` (written only for the ended rows) and ``codes`` (int8,
    (n,)): NOT_FIXED for a running toss, else its outcome code (HEADS, TAILS, EDGE or
    TRUNCATED). ``friction`` 1 runs ``next_event_3d`` with Coulomb friction at the impacts
    (mu = params[Q_MU]; its literal specialisation, chosen per row), 0 the frictionless one.
    """
    n = states.shape[0]
    n_chunks = (n + CHUNK - 1) // CHUNK
    counter = new_counter()
    for _worker in prange(n_workers(n_chunks)):       # chunks claimed as threads free up
        c = next_task(counter)
        while c < n_chunks:
            step_rows_3d(c * CHUNK, min(n, (c + 1) * CHUNK), states, counters, params,
                         max_events, draws, pos, obs, info, final_obs, final_info, codes,
                         friction)
            c = next_task(counter)


@njit(cache=True)
def step_serial_3d(states, counters, params, max_events, draws, pos, obs, info, final_obs,
                   final_info, codes, friction):
    """``step_batch_3d`` in the calling thread (for small batches)."""
    step_rows_3d(0, states.shape[0], states, counters, params, max_events, draws, pos, obs, info,
                 final_obs, final_info, codes, friction)


@njit(cache=True)
def start_batch_3d(states, counters, launches, params, obs, info):
    """Launch every toss from its row of ``launches`` (n, N_LAUNCH); write its observation and
    info (event LAUNCH)."""
    for i in range(states.shape[0]):
        _start(states[i], counters[i], launches[i], params)
        _observe(obs, info, i, states[i], counters[i], LAUNCH, params)


@njit(cache=True)
def launch_energies(launches, params):
    """E (``disc_energy``) of the state ``init_state_3d`` makes from each row of ``launches``
    (n, N_LAUNCH): the single env's energy check of a drawn launch, for many at once."""
    out = np.empty(launches.shape[0])
    state = np.zeros(N_DSTATE)
    counters = np.zeros(N_DCOUNTERS, np.int64)
    for i in range(launches.shape[0]):
        _start(state, counters, launches[i], params)
        out[i] = disc_energy(state, params[Q_I1], params[Q_I3])
    return out
