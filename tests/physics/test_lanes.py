"""The lane batch (lanes.py: several tosses interleaved per thread) gives, toss for toss,
what ``kernel.toss`` gives: outcome, counters and final state bit for bit."""

import math

import numpy as np
import pytest

from coin_env.physics import Coin, Numerics, run_batch
from coin_env.physics import kernel, lanes
from coin_env.physics.codes import TRUNCATED
from coin_env.physics.params import (CUSP_SIMULTANEOUS, LAW_POWER, N_COUNTERS, N_STATE,
                                     N_STATE_FRICTION, STOP_REST, pack)
from coin_env.physics.simulate import _fx_entry

NUM = Numerics()


def _launches(seed, n, z, v_max=0.0, omega_max=0.0):
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0.0, 2.0 * math.pi, n)
    v = rng.uniform(-v_max, v_max, n) if v_max else np.zeros(n)
    om = rng.uniform(-omega_max, omega_max, n) if omega_max else np.zeros(n)
    return np.full(n, float(z)), v, theta, om


def _params(coin, numerics=NUM, **kw):
    return pack(coin, numerics, with_time=False, **kw)


def _serial(args, flags):
    return _fx_entry(lanes.toss_batch_serial, args, flags)(*args, *flags)


def _lanes(args, flags, n_lanes):
    a = args[:6] + (n_lanes,)
    return _fx_entry(lanes.toss_batch_lanes, a, flags)(*a, *flags)


def _assert_same(a, b):
    for x, y in zip(a, b):
        assert x.dtype == y.dtype and x.shape == y.shape
        # bit for bit: compare the bytes (NaN-safe, -0.0 distinct from 0.0)
        assert np.array_equal(x.view(np.uint8), y.view(np.uint8))


def _check(args, flags, lane_counts=(1, 3, 7, lanes.LANES)):
    ref = _serial(args, flags)
    for k in lane_counts:
        _assert_same(_lanes(args, flags, k), ref)
    _assert_same(kernel.toss_batch_fx(*args, *flags), ref)
    return ref


def test_serial_reference_is_kernel_toss():
    # the reference batch is one kernel.toss per launch: check it against toss itself
    coin = Coin(0.23, 0.4)
    z, v, theta, om = _launches(1, 300, 10.0, 2.0, 5.0)
    params = _params(coin)
    ref = _serial((z, v, theta, om, params, NUM.max_events), (0, 0, 0, 0))
    state = np.empty(N_STATE)
    counters = np.zeros(N_COUNTERS, np.int64)
    no_log = np.empty((0, kernel.N_LOG))
    for i in range(theta.size):
        kernel.init_state(state, counters, z[i], v[i], theta[i], om[i])
        res, _ = kernel.toss(state, counters, params, NUM.max_events, no_log)
        assert res == ref[0][i]
        assert ref[1][i, 4] == counters[0] and ref[1][i, 0] == counters[1]
        assert ref[2][i, 1] == state[1] and ref[2][i, 4] == state[4]


def test_lanes_equal_toss_nickel():
    z, v, theta, om = _launches(2, 20_000, 1e4)
    ref = _check((z, v, theta, om, _params(Coin(0.04, 0.4)), NUM.max_events), (0, 0, 0, 0))
    assert 0 < np.count_nonzero(ref[0] == 2) < 100          # a few edges, as P_e ~ 2e-4


@pytest.mark.parametrize("beta, gamma, z_drop", [(0.23, 0.4, 4.0), (0.4, 0.8, 10.0)])
def test_lanes_equal_toss_low_drops(beta, gamma, z_drop):
    z, v, theta, om = _launches(3, 20_000, z_drop, 1.0, 3.0)
    _check((z, v, theta, om, _params(Coin(beta, gamma)), NUM.max_events), (0, 0, 0, 0))


def test_lanes_equal_toss_with_friction():
    coin = Coin(0.23, 0.4)
    z, v, theta, om = _launches(4, 20_000, 30.0, 1.0, 3.0)
    args = (z, v, theta, om, _params(coin, mu=0.3), NUM.max_events)
    ref = _check(args, (0, 0, 1, 0), lane_counts=(3, lanes.LANES))
    assert N_STATE_FRICTION > N_STATE and np.all(ref[0] != TRUNCATED)


def test_lanes_equal_toss_with_every_effect():
    # rest stop rule, power-law restitution, friction, simultaneous cusp: all flags on
    coin = Coin(0.4, 0.8)
    z, v, theta, om = _launches(5, 20_000, 10.0, 1.0, 3.0)
    args = (z, v, theta, om, _params(coin, mu=0.2, v_ref=1.0, exponent=0.1), NUM.max_events)
    _check(args, (STOP_REST, LAW_POWER, 1, CUSP_SIMULTANEOUS), lane_counts=(3, lanes.LANES))


def test_lanes_equal_toss_simultaneous_cusp():
    coin = Coin(math.pi / 4, 0.5)
    z, v, theta, om = _launches(6, 20_000, 100.0)
    _check((z, v, theta, om, _params(coin), NUM.max_events), (0, 0, 0, CUSP_SIMULTANEOUS),
           lane_counts=(3, lanes.LANES))


def test_lanes_equal_toss_when_the_event_budget_truncates():
    z, v, theta, om = _launches(7, 5_000, 1e4)
    num = Numerics(max_events=4)
    ref = _check((z, v, theta, om, _params(Coin(0.04, 0.4), num), num.max_events), (0, 0, 0, 0))
    assert np.count_nonzero(ref[0] == TRUNCATED) > 4_000     # most tosses need > 4 events


def test_lanes_equal_toss_when_the_iteration_budget_truncates():
    # max_iter 3: many searches run out of iterations (kernel._flight's BUDGET)
    z, v, theta, om = _launches(8, 5_000, 10.0)
    num = Numerics(max_iter=3)
    ref = _check((z, v, theta, om, _params(Coin(0.04, 0.4), num), num.max_events), (0, 0, 0, 0))
    n_trunc = np.count_nonzero(ref[0] == TRUNCATED)
    assert 0 < n_trunc < ref[0].size


@pytest.mark.parametrize("n", [0, 1, 2, 5, 255, 257, 1000])
def test_lanes_equal_toss_for_awkward_sizes(n):
    # n = 0, 1, fewer tosses than lanes, not a multiple of the lane count or of the chunk
    z, v, theta, om = _launches(9, n, 4.0, 1.0, 2.0)
    ref = _check((z, v, theta, om, _params(Coin(0.23, 0.4)), NUM.max_events), (0, 0, 0, 0),
                 lane_counts=(1, 2, 3, lanes.LANES, 7))
    assert ref[0].shape == (n,)


def test_run_batch_is_the_lane_batch():
    coin = Coin(0.04, 0.4)
    z, v, theta, om = _launches(10, 3_000, 1e4)
    res = run_batch(coin, theta, 1e4)
    ref = _serial((z, v, theta, om, _params(coin), NUM.max_events), (0, 0, 0, 0))
    assert np.array_equal(res.outcomes, ref[0]) and np.array_equal(res.events, ref[1][:, 4])
    assert np.array_equal(res.final.view(np.uint8), ref[2].view(np.uint8))


@pytest.mark.parametrize("n_lanes", [0, lanes.LANES + 1])
def test_lanes_refuse_a_lane_count_the_columns_do_not_hold(n_lanes):
    z, v, theta, om = _launches(11, 10, 4.0)
    with pytest.raises(ValueError, match="n_lanes"):
        _lanes((z, v, theta, om, _params(Coin(0.23, 0.4)), NUM.max_events), (0, 0, 0, 0),
               n_lanes)


@pytest.mark.parametrize("max_iter, mu", [(2000, 0.0), (3, 0.0), (1, 0.0), (0, 0.0), (2000, 0.3)])
def test_column_searches_equal_kernel_flight_with_their_iteration_counts(max_iter, mu):
    # columns.py on its own: LANES mid-toss states searched in the columns give the event,
    # the state and every counter (C_ITERATIONS too, which the batch does not output) of
    # kernel._flight; iterations run in the columns reach the counters before the event.
    # max_iter 3: searches end in BUDGET after iterations counted in the columns; 1: the
    # searches from Z > 1 end in BUDGET after the Case 1 that begin_search runs; 0: every
    # search ends in BUDGET without an iteration (begin_search runs no Case 1); mu 0.3:
    # the friction specialisation (its state has S_VX)
    from coin_env.physics import columns
    from coin_env.physics.codes import BUDGET, FLIGHT
    from coin_env.physics.params import C_ITERATIONS, P_MAX_ITER, S_MODE, S_VX
    friction = 1 if mu else 0
    n_state = N_STATE_FRICTION if friction else N_STATE
    params = _params(Coin(0.04, 0.4), Numerics(max_iter=max(max_iter, 1)), mu=mu)
    params[P_MAX_ITER] = max_iter               # 0: below what Numerics accepts (the kernel's rule)
    rng = np.random.default_rng(12)
    states, counters = [], []
    while len(states) < columns.LANES:
        state, cnt = np.empty(n_state), np.zeros(N_COUNTERS, np.int64)
        kernel.init_state(state, cnt, 30.0, 0.0, rng.uniform(0.0, 2.0 * math.pi), 0.0)
        if friction:
            state[S_VX] = 0.0
        for _ in range(len(states) % 4):                     # some after a few impacts
            kernel.next_event(state, cnt, params, 0, 0, friction, 0)
        if state[S_MODE] != FLIGHT or kernel.is_fixed(state, cnt, params, 0, friction):
            continue                                         # a flight search to compare
        states.append(state)
        counters.append(cnt)
    want = []
    for state, cnt in zip(states, counters):
        s, c = state.copy(), cnt.copy()
        event = kernel._flight(s, c, params, 0, friction, 0)
        want.append((event, s, c))
    col = columns.new_columns()
    for lane, state in enumerate(states):
        columns.begin_search(col, lane, state, counters[lane], params, friction)
    got = [None] * columns.LANES
    for _ in range(10_000):
        if all(g is not None for g in got):
            break
        columns.search_pass(col, params)
        for lane in range(columns.LANES):
            if got[lane] is None and columns.needs_resolve(col, lane):
                event = columns.resolve(col, lane, states[lane], counters[lane], params, 0,
                                        friction, 0)
                if event != kernel.CONTINUE:
                    got[lane] = event
                    columns.end_search(col, lane)
    for lane in range(columns.LANES):
        event, s, c = want[lane]
        assert got[lane] == event
        assert states[lane].tobytes() == s.tobytes()
        assert np.array_equal(counters[lane], c)
    if max_iter <= 3:
        assert sum(e == BUDGET for e, _, _ in want) >= 4      # the budget path was taken
    if max_iter > 1:
        assert sum(c[C_ITERATIONS] for _, _, c in want) > 2 * columns.LANES


@pytest.mark.parametrize("max_events", [20_000, 3])
def test_chained_impacts_equal_the_toss_loop_with_every_counter(max_events):
    # the impacts columns._pass takes in the columns (chain 1.0, as the batch runs them),
    # driven the way lanes._chunk drives them: each toss ends with kernel.toss's outcome,
    # final state and every counter (C_ITERATIONS and C_EVENTS too, which wait in the
    # columns between resolves); max_events 3: the budget stops the chain and truncates
    from coin_env.physics import columns
    from coin_env.physics.codes import NOT_FIXED
    from coin_env.physics.params import P_BETA
    params = _params(Coin(0.04, 0.4))
    rng = np.random.default_rng(13)
    n = columns.LANES
    states, counters = np.empty((n, N_STATE)), np.zeros((n, N_COUNTERS), np.int64)
    want = []
    for j in range(n):
        kernel.init_state(states[j], counters[j], 30.0, 0.0, rng.uniform(0.0, 2.0 * math.pi), 0.0)
        s, c = states[j].copy(), counters[j].copy()
        want.append((kernel.toss(s, c, params, max_events, np.empty((0, kernel.N_LOG)))[0], s, c))
    col = columns.new_columns()
    rows = col.reshape(columns.N_ROWS, n)
    got = [None] * n
    for j in range(n):
        assert lanes._to_flight(states[j], counters[j], params, max_events, 0, 0, 0) == NOT_FIXED
        columns.begin_search(col, j, states[j], counters[j], params, 0)
    chained = 0
    for _ in range(100_000):
        if all(g is not None for g in got):
            break
        before = rows[columns.F_EVENTS].copy()
        columns.search_pass(col, params, 1.0, float(max_events))
        chained += int(np.sum(rows[columns.F_EVENTS] - before))
        for lane in range(n):
            if got[lane] is not None or not columns.needs_resolve(col, lane):
                continue
            state, cnt = states[lane], counters[lane]
            event = columns.resolve(col, lane, state, cnt, params, 0, 0, 0)
            if event == kernel.CONTINUE:
                continue
            res = kernel.toss_result(event, state, params[P_BETA])
            if res == NOT_FIXED:
                res = lanes._to_flight(state, cnt, params, max_events, 0, 0, 0)
                if res == NOT_FIXED:
                    columns.begin_search(col, lane, state, cnt, params, 0)
                    continue
            got[lane] = res
            columns.end_search(col, lane)
    for lane in range(n):
        res, s, c = want[lane]
        assert got[lane] == res
        assert states[lane].tobytes() == s.tobytes()
        assert np.array_equal(counters[lane], c)
    n_events = sum(int(c[0]) for _, _, c in want)
    if max_events > 100:
        assert chained > n_events // 2             # most events were impacts chained
    else:
        assert sum(r == TRUNCATED for r, _, _ in want) > n // 2
        assert chained > 0
