"""Flight searches of ``LANES`` tosses at once, their flight state in columns.

The batch kernel (lanes.py) and the passive vector env (vector.py) interleave the flight
searches of up to ``LANES`` tosses per thread: one toss's search is a chain of iterations,
each needing the previous one's result (docs/speed.md), so one chain at a time leaves most
of the core idle. During a search a lane's flight state (t, Z, V, theta, omega, turns),
its search's u_rest (``kernel.flight_begin``) and iteration count live in the columns of
one flat array (``new_columns``; row ``F_*``, lane j at ``_at(F_*, j)``). A pass
(``search_pass``) runs one iteration of every lane in four loops, three of them without
branches, which LLVM vectorises (four lanes per instruction):

1. ``kernel.probe_values`` of every lane, into the probe rows: sin/cos of theta in a loop
   of their own (fewer values live at once, fewer register spills: x1.01-1.03), then
   ``kernel.probe_corners`` (the corners' contact rules and eq.-(7) roots, the step);
2. for the lanes with a lifting corner and none in contact, ``kernel.lift_steps`` (the
   step with the lifting corners' lift windows, ``flight_resolve``'s call), a scalar loop;
3. where ``kernel.flight_resolve`` would only fly a live lane on (Z <= 1, no corner in
   contact, iterations left), that flight: the Case-2 step (``flight.flown``, the function
   ``flight.advance`` applies), or where the centre would rise past Z = 1 first
   (``kernel.rises_past_unit``) the flight to its falling crossing of Z = 1
   (``flight.drop_to_unit_height``'s operations, selected for those lanes); and, in the
   batch (``chain``), where the iteration is an impact and all that follows it until the
   next search (``_impact``: one corner approaching, E >= 1 after it, events left), that
   impact and the next search's start, in the columns.

The lanes it leaves (``needs_resolve``: the toss's last impact, a slide, two corners in
contact, the budget, and in the vector env every contact; on the nickel 1.03 per toss of
60 iterations) run ``resolve``: the columns into the toss's state,
``kernel.flight_resolve`` with the probe values, and the state back. A search that starts
above Z = 1 makes its first iteration, Case 1, in ``begin_search``. Between searches a
lane's toss runs serially on its state (the caller's).

Same results, toss for toss, as ``kernel.toss``: a search's iterations, and a chained
impact, are the same float operations on the same values in the same order, whether they
run in the columns or in ``flight_resolve`` and the toss's loop (``flown`` is
``advance``'s arithmetic, ``_impact`` calls the functions of the impact, the stop rule and
``flight_begin``; the selects keep a lane's old values where it does not move); only
the order in which *different* tosses' operations run changes. A toss's counters get the
iterations, events and impacts run in the columns when its lane next runs ``resolve``,
always before the toss's next event outside them.

The contact rules are combined as booleans (``&``, ``|``), which AVX-512's mask registers
hold (this machine: docs/speed.md); on AVX2 alone LLVM packs them between comparisons,
and float flags (and = min, or = max) were the faster form there.
"""

import numpy as np
from numba import literal_unroll, njit

from .codes import BUDGET
from .flight import (corner_geometry, corner_signs, drop_to_unit_height, flown, sincos,
                     unit_speed)
from .impact import energy_of, impulsed
from .kernel import (CONTINUE, N_PROBE, Q_CONTACT, Q_COS, Q_LIFT, Q_SIN, Q_STEP, flight_begin,
                     flight_resolve, lift_steps, probe_corners, rest_speed, rises_past_unit)
from .params import (C_EVENTS, C_IMPACTS, C_ITERATIONS, P_CONTACT_TOL, P_COSB, P_GAMMA, P_K2,
                     P_MAX_ITER, P_SINB, P_SLIDE_TOL, S_CORNER, S_OMEGA, S_T, S_THETA, S_TURNS,
                     S_V, S_Z)

LANES = 16         # tosses interleaved per thread (docs/speed.md, the table of K)

# rows of the columns: a lane's flight state, its search's u_rest, its search's iterations,
# its iterations not yet in its counters, 1.0 while it holds a search; kernel.probe_values
# (N_PROBE rows); 1.0 if its iteration is left to ``resolve``
F_T, F_Z, F_V, F_THETA, F_OMEGA, F_TURNS, F_VREST, F_ITERS, F_PENDING, F_LIVE = range(10)
# the impacts chained in the columns (``_pass``): the toss's events so far, its impacts not
# yet in its counters, the corner of its last impact
F_EVENTS, F_IMPACTS, F_CORNER = 10, 11, 12
F_LIFTED = 13      # the step with the lifting corners' bounds (kernel.lift_steps)
F_PROBE = 14
F_NEED = F_PROBE + N_PROBE
assert (Q_SIN, Q_COS, Q_STEP, Q_CONTACT, Q_LIFT) == tuple(range(N_PROBE))   # resolve's tuple
N_ROWS = F_NEED + 1
_PROBE_ROWS = tuple(range(N_PROBE))


@njit(cache=True, inline="always")
def _at(row, lane):
    """Index of row ``row``, lane ``lane`` in the columns (N_ROWS rows of LANES).

    One flat array with constant row offsets, so LLVM sees that the rows cannot overlap:
    with separate arrays, or a run-time row length, its vectorised loop first checks every
    pair of rows for overlap, about 500 instructions per pass (a 19 % share when measured).
    """
    return row * LANES + lane


@njit(cache=True)
def new_columns():
    """The columns of LANES idle lanes (all zero). An idle lane is computed on by the pass
    (on zeros, or its last search's values) but never moves and is never resolved."""
    return np.zeros(N_ROWS * LANES)


@njit(cache=True, error_model="numpy")
def _pass(col, sinb, cosb, tol, max_iter, chain=0.0, k2=0.0, gamma=0.0, slide_tol=0.0,
          max_events=0.0):
    """``search_pass``'s four loops (error_model="numpy": a division that cannot raise,
    which vectorising needs; idle lanes' values are never used). ``chain`` 1.0 takes the
    impacts ``_impact`` allows (with the coin's k^2, gamma, slide_tol and the toss's event
    budget ``max_events``); 0.0 takes none."""
    for lane in range(LANES):
        st, ct = sincos(col[_at(F_THETA, lane)])
        col[_at(F_PROBE + Q_SIN, lane)] = st
        col[_at(F_PROBE + Q_COS, lane)] = ct
    for lane in range(LANES):
        q = probe_corners(col[_at(F_Z, lane)], col[_at(F_V, lane)], col[_at(F_OMEGA, lane)],
                          col[_at(F_PROBE + Q_SIN, lane)], col[_at(F_PROBE + Q_COS, lane)],
                          sinb, cosb, col[_at(F_VREST, lane)], tol)
        for j in literal_unroll(_PROBE_ROWS):
            col[_at(F_PROBE + j, lane)] = q[j]
    for lane in range(LANES):
        # the lifting corners' bounds (kernel.flight_resolve's lift_steps, with its
        # arguments) where they are what the iteration does: no corner in contact
        lifts = col[_at(F_PROBE + Q_LIFT, lane)]
        if lifts > 0.0 and col[_at(F_PROBE + Q_CONTACT, lane)] == 0.0:
            col[_at(F_LIFTED, lane)] = lift_steps(
                int(lifts), col[_at(F_PROBE + Q_STEP, lane)], col[_at(F_Z, lane)],
                col[_at(F_V, lane)], col[_at(F_OMEGA, lane)], col[_at(F_PROBE + Q_SIN, lane)],
                col[_at(F_PROBE + Q_COS, lane)], sinb, cosb)
    for lane in range(LANES):
        t, z, v = col[_at(F_T, lane)], col[_at(F_Z, lane)], col[_at(F_V, lane)]
        th, om = col[_at(F_THETA, lane)], col[_at(F_OMEGA, lane)]
        turns, iters = col[_at(F_TURNS, lane)], col[_at(F_ITERS, lane)]
        step, mask = col[_at(F_PROBE + Q_STEP, lane)], col[_at(F_PROBE + Q_CONTACT, lane)]
        lifted = col[_at(F_LIFTED, lane)]         # loaded for every lane: a select, no branch
        step = lifted if col[_at(F_PROBE + Q_LIFT, lane)] > 0.0 else step
        live, vrest = col[_at(F_LIVE, lane)], col[_at(F_VREST, lane)]
        runs = (z <= 1.0) & (iters < max_iter) & (live > 0.0)     # flight_resolve goes on
        keep = runs & (mask == 0.0)
        # the excursion (kernel.rises_past_unit): flight.drop_to_unit_height from below,
        # unit_crossing's rising form t = V + r (V > 0), to Z = 1 and V = -r
        rise = rises_past_unit(z, v, step)
        r = unit_speed(z, v)
        t1, z1, v1, th1, turns1 = flown(t, z, v, th, om, turns, v + r if rise else step)
        z1 = 1.0 if rise else z1
        v1 = -r if rise else v1
        # an impact chained in the columns (_impact)
        events, corner = col[_at(F_EVENTS, lane)], col[_at(F_CORNER, lane)]
        alone, vi, omi, vrest1, hit = _impact(z, v, om, col[_at(F_PROBE + Q_SIN, lane)],
                                              col[_at(F_PROBE + Q_COS, lane)], mask, vrest,
                                              sinb, cosb, k2, gamma, slide_tol)
        take = runs & alone & (chain > 0.0) & (events < max_events)
        move = 1.0 if keep else 0.0
        go = 1.0 if take else 0.0
        col[_at(F_T, lane)] = t1 if keep else t
        col[_at(F_Z, lane)] = z1 if keep else z
        col[_at(F_V, lane)] = v1 if keep else (vi if take else v)
        col[_at(F_THETA, lane)] = th1 if keep else th
        col[_at(F_TURNS, lane)] = turns1 if keep else turns
        col[_at(F_OMEGA, lane)] = omi if take else om
        col[_at(F_VREST, lane)] = vrest1 if take else vrest
        col[_at(F_ITERS, lane)] = 0.0 if take else iters + move
        col[_at(F_PENDING, lane)] = col[_at(F_PENDING, lane)] + (move + go)
        col[_at(F_EVENTS, lane)] = events + go
        col[_at(F_IMPACTS, lane)] = col[_at(F_IMPACTS, lane)] + go
        col[_at(F_CORNER, lane)] = hit if take else corner
        col[_at(F_NEED, lane)] = live - (move + go)


@njit(cache=True, inline="always")
def _impact(z, v, om, st, ct, mask, vrest, sinb, cosb, k2, gamma, slide_tol):
    """The impact of a lane's contact and the next search's u_rest, where they are the whole
    of what ``resolve`` and the toss's loop would do: (True if so, V, omega, u_rest, the
    corner). So: exactly one corner in contact (``mask``), approaching (U < -u_rest), and
    E >= 1 after the impact (the stop rule of Sec. II not met); ``_pass`` adds Z <= 1 and the
    iterations and events left. The functions the one-toss path calls for them:
    ``flight.corner_geometry`` and ``impact.impulsed`` (``flight_resolve``'s impact through
    ``impact.apply_impulse``, eqs. 10-11, with the paper's constant gamma),
    ``impact.energy_of`` (``kernel.is_fixed``'s ``impact.energy``, eq. 2) and
    ``kernel.rest_speed`` (``kernel.flight_begin``'s)."""
    # the corner of the mask (1, 2, 4, 8: corner 0..3), its signs and lever arm
    hit = 3.0
    hit = 2.0 if mask == 4.0 else hit
    hit = 1.0 if mask == 2.0 else hit
    hit = 0.0 if mask == 1.0 else hit
    j1, j2 = corner_signs(hit)
    _, y = corner_geometry(z, st, ct, sinb, cosb, j1, j2)
    u = v + y * om
    v1, om1 = impulsed(v, om, y, u, k2, gamma)      # restitution's constant law: gamma
    e = energy_of(z, v1, om1, k2)
    one = (mask == 1.0) | (mask == 2.0) | (mask == 4.0) | (mask == 8.0)
    go = one & (u < -vrest) & (e >= 1.0)
    return go, v1, om1, rest_speed(slide_tol, e), hit


@njit(cache=True, inline="always")
def search_pass(col, params, chain=0.0, max_events=0.0):
    """One flight-search iteration of every live lane (module docstring): the lanes that
    only advance do so in the columns; ``needs_resolve`` tells the others. With
    ``chain`` 1.0 the impacts that ``_impact`` allows are taken in the columns too (the
    batch, whose callers use only the paper's stop rule and restitution, without friction
    or the simultaneous cusp; ``max_events``: ``kernel.toss``'s event budget); 0.0 leaves
    every contact to ``resolve`` (the vector env, one event per step)."""
    _pass(col, params[P_SINB], params[P_COSB], params[P_CONTACT_TOL],
          float(int(params[P_MAX_ITER])), chain, params[P_K2], params[P_GAMMA],
          params[P_SLIDE_TOL], max_events)


@njit(cache=True, inline="always")
def needs_resolve(col, lane):
    """The lane's iteration of the last ``search_pass`` is left to ``resolve``."""
    return col[_at(F_NEED, lane)] > 0.0


@njit(cache=True, inline="always")
def _store_flight(col, lane, state):
    """The state's values that a flight changes (t, Z, V, theta, turns) into the columns."""
    col[_at(F_T, lane)] = state[S_T]
    col[_at(F_Z, lane)] = state[S_Z]
    col[_at(F_V, lane)] = state[S_V]
    col[_at(F_THETA, lane)] = state[S_THETA]
    col[_at(F_TURNS, lane)] = state[S_TURNS]


@njit(cache=True, inline="always")
def begin_search(col, lane, state, counters, params, friction):
    """The lane takes the flight search of ``state`` (``kernel._flight``: u_rest from
    ``kernel.flight_begin``). From Z > 1 the search's first iteration is Case 1 (eq. 9,
    ``flight_resolve``'s first branch); it runs here at once (a pass would only leave it
    to ``resolve``), with the same operations and count."""
    vrest = flight_begin(state, params, friction)
    iters = 0.0
    if state[S_Z] > 1.0 and int(params[P_MAX_ITER]) >= 1:
        counters[C_ITERATIONS] += 1                 # flight_resolve's Case 1
        drop_to_unit_height(state)
        iters = 1.0
    _store_flight(col, lane, state)
    col[_at(F_OMEGA, lane)] = state[S_OMEGA]
    col[_at(F_VREST, lane)] = vrest
    col[_at(F_ITERS, lane)] = iters
    col[_at(F_PENDING, lane)] = 0.0
    col[_at(F_LIVE, lane)] = 1.0
    col[_at(F_EVENTS, lane)] = float(counters[C_EVENTS])
    col[_at(F_IMPACTS, lane)] = 0.0


@njit(cache=True, inline="always")
def end_search(col, lane):
    """The lane goes idle."""
    col[_at(F_LIVE, lane)] = 0.0
    col[_at(F_NEED, lane)] = 0.0


@njit(cache=True, inline="always")
def resolve(col, lane, state, counters, params, law, friction, cusp):
    """The lane's iteration left by ``search_pass``, on its toss's ``state`` / ``counters``:
    CONTINUE, the event code, or BUDGET once the search's ``max_iter`` iterations have run
    without an event (``kernel._flight``'s rule). The state gets the columns' flight state
    first (with omega, the last corner hit and the counts of the impacts chained since the
    last resolve), and the columns the state after an iteration that goes on."""
    state[S_T] = col[_at(F_T, lane)]            # the flight values _store_flight stores
    state[S_Z] = col[_at(F_Z, lane)]
    state[S_V] = col[_at(F_V, lane)]
    state[S_THETA] = col[_at(F_THETA, lane)]
    state[S_TURNS] = col[_at(F_TURNS, lane)]
    counters[C_ITERATIONS] += int(col[_at(F_PENDING, lane)])
    col[_at(F_PENDING, lane)] = 0.0
    if col[_at(F_IMPACTS, lane)] > 0.0:             # impacts chained in the columns
        state[S_OMEGA] = col[_at(F_OMEGA, lane)]
        state[S_CORNER] = col[_at(F_CORNER, lane)]
        counters[C_IMPACTS] += int(col[_at(F_IMPACTS, lane)])
        counters[C_EVENTS] = int(col[_at(F_EVENTS, lane)])
        col[_at(F_IMPACTS, lane)] = 0.0
    if col[_at(F_ITERS, lane)] >= float(int(params[P_MAX_ITER])):
        return BUDGET
    col[_at(F_ITERS, lane)] += 1.0
    probe = (col[_at(F_PROBE + Q_SIN, lane)], col[_at(F_PROBE + Q_COS, lane)],
             col[_at(F_PROBE + Q_STEP, lane)], col[_at(F_PROBE + Q_CONTACT, lane)],
             col[_at(F_PROBE + Q_LIFT, lane)])              # kernel.flight_probe's tuple
    event = flight_resolve(state, counters, params, col[_at(F_VREST, lane)], probe, law,
                           friction, cusp)
    if event == CONTINUE:
        _store_flight(col, lane, state)
    return event
