"""The excursion skip of the flight search (``kernel.flight_resolve``): a Case-2 step that
would carry the rising centre past Z = 1 (step >= t_up) becomes the flight to the falling
crossing of Z = 1. The kernel tests step >= t_up without a square root; here the decision
is checked against exact rational arithmetic on the same doubles, at states where t_up is
far below V (Z within 1e-13 of 1, the hard case for a test in V's units) and ordinary ones.
"""

import math
from fractions import Fraction

import numpy as np
import pytest

from coin_env.physics import Coin, Numerics, kernel
from coin_env.physics.params import N_COUNTERS, N_STATE, S_OMEGA, S_THETA, S_V, S_Z, pack

PARAMS = pack(Coin(0.23, 0.4), Numerics())


def _skips(z, v, step):
    """Whether flight_resolve takes the excursion skip from (Z, V) with this Case-2 step
    (no corner in contact or lifting)."""
    state = np.zeros(N_STATE)
    state[S_Z], state[S_V], state[S_OMEGA], state[S_THETA] = z, v, 0.0, 1.0
    counters = np.zeros(N_COUNTERS, np.int64)
    probe = (math.sin(1.0), math.cos(1.0), step, 0.0, 0.0)
    kernel.flight_resolve(state, counters, PARAMS, 1e-9, probe)
    return state[S_Z] == 1.0 and state[S_V] < 0.0


def _t_up(z, v):
    """t_up = V - sqrt(V^2 - 2(1 - Z)), to about 1e-30 relative (exact rationals, one
    Newton-refined square root)."""
    fz, fv = Fraction(z), Fraction(v)
    d = fv * fv - 2 * (1 - fz)
    root = Fraction(math.sqrt(float(d)))
    for _ in range(3):
        root = (root + d / root) / 2
    return 2 * (1 - fz) / (fv + root)


@pytest.mark.parametrize("z, v", [
    (1.0 - 2.0 ** -53, 2.0), (1.0 - 1e-13, 10.0), (1.0 - 1e-10, 1000.0), (1.0 - 1e-15, 0.5),
    (0.5, 3.0), (0.9, 0.5), (0.3, 40.0), (0.999, 1e-1),
])
def test_excursion_skip_decides_step_against_t_up_to_its_own_rounding(z, v):
    t_up = _t_up(z, v)
    assert 0 < t_up < v
    for rel in (-1e-3, -1e-9, -1e-13, -1e-14, 1e-14, 1e-13, 1e-9, 1e-3):
        step = float(t_up * (1 + Fraction(rel)))
        assert _skips(z, v, step) == (Fraction(step) >= t_up), (z, v, rel)
    # far from t_up either way, and steps past the apex or the falling crossing
    assert not _skips(z, v, float(t_up) * 0.5)
    assert _skips(z, v, v) and _skips(z, v, 3.0 * v) and _skips(z, v, math.inf)


def test_excursion_skip_needs_an_apex_above_one_and_a_rising_centre():
    # V^2 + 2(Z - 1) <= 0 (the apex stays at or below Z = 1), or V <= 0: never skipped
    assert not _skips(0.5, 0.9, 10.0)
    assert not _skips(0.5, 1.0, 10.0)                   # apex exactly at Z = 1
    assert not _skips(0.9, -1.0, 10.0)
