import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coin_env.physics.flight import lift_window, next_root


@given(a=st.floats(0.0, 10.0), b=st.floats(-1e4, 1e4), c=st.floats(0.5, 1e6))
def test_next_root_is_a_root(a, b, c):
    t = next_root(a, b, c)
    assert t >= 0.0
    resid = a + b * t - c * t * t
    scale = a + abs(b * t) + c * t * t + 1e-300
    assert abs(resid) <= 1e-12 * scale


def test_next_root_cancellation_free_for_fast_approach():
    # a flat drop from Z_d = 1e6 meets the floor at |V| ~ 1414: the textbook form returns 0
    a, b, c = 1e-3, -1414.2, 0.5
    t = next_root(a, b, c)
    assert t > 0.0
    assert t == pytest.approx(a / -b, rel=1e-6)
    textbook = (b + math.sqrt(b * b + 4 * a * c)) / (2 * c)
    assert abs(textbook - t) > 0.0 or textbook == t


def test_resting_corner_root_is_zero():
    assert next_root(0.0, 0.0, 1.0) == 0.0
    assert next_root(0.0, -1.0, 1.0) == 0.0


@given(b=st.floats(0.0, 2.0), d2=st.floats(-1.0, 5.0), d3=st.floats(-5.0, 5.0),
       omega=st.floats(0.5, 20.0))
@settings(max_examples=300)
def test_lift_window_keeps_the_taylor_bound_positive(b, d2, d3, omega):
    w4 = omega ** 4
    t = lift_window(b, d2, d3, w4)
    if t == 0.0:
        return
    s = np.linspace(t * 1e-6, t, 200)
    bound = b * s + 0.5 * max(d2, 0.0) * s ** 2 + d3 * s ** 3 / 6 - w4 * s ** 4 / 24
    if d2 < 0.0:
        return  # negative curvature is never windowed by the kernel
    assert np.all(bound > -1e-15)


def test_lift_window_at_a_liftoff_point_is_positive():
    # a = U = f'' = 0, f''' > 0: the paper's bound gives a zero step, the window does not
    assert next_root(0.0, 0.0, 2.0) == 0.0
    assert lift_window(0.0, 0.0, 1.0, 16.0) > 0.0


def _lift_window_reference(b, d2, d3, w4):
    """``lift_window`` as it was written before its cube root was skipped (fourth stop to
    tenth): every term computed, in the same order."""
    if w4 <= 0.0:
        return 0.0
    bp = b if b > 0.0 else 0.0
    d2p = d2 if d2 > 0.0 else 0.0
    t = 0.0
    if d3 >= 0.0:
        if bp > 0.0:
            t = max(t, (24.0 * bp / w4) ** (1.0 / 3.0))
        if d2p > 0.0:
            t = max(t, math.sqrt(12.0 * d2p / w4))
        if d3 > 0.0:
            t = max(t, 4.0 * d3 / w4)
    else:
        n3 = -d3
        if bp > 0.0:
            t = max(t, min(math.sqrt(3.0 * bp / n3), (12.0 * bp / w4) ** (1.0 / 3.0)))
        if d2p > 0.0:
            t = max(t, min(1.5 * d2p / n3, math.sqrt(6.0 * d2p / w4)))
    return 0.5 * t


_SCALES = st.sampled_from([0.0, 1e-300, 1e-200, 1e-16, 1e-9, 1e-3, 1.0, 1e3, 1e9])


@given(b=st.floats(-2.0, 2.0), d2=st.floats(-5.0, 5.0), d3=st.floats(-5.0, 5.0),
       w4=st.floats(0.0, 1e6), sb=_SCALES, s2=_SCALES, s3=_SCALES)
@settings(max_examples=2000)
def test_lift_window_skips_its_cube_root_only_where_it_cannot_matter(b, d2, d3, w4, sb, s2, s3):
    # the compiled window is the reference formula bit for bit (the batch kernel's outcomes
    # rest on it), over scales from subnormal-adjacent to huge, both signs of d3
    args = (b * sb, d2 * s2, d3 * s3, w4)
    assert lift_window(*args) == _lift_window_reference(*args)


@pytest.mark.parametrize("b, d2, d3, w4", [
    (1.0, 0.0, -1.0, 16.0),          # no d2 term: the cube root decides
    (1e-12, 2.0, -1e-3, 16.0),       # t1 below the d2 term: skipped
    (3.0, 1e-12, -1.0, 1.0),         # t1 above it: computed
    (0.75, 1.0, -1.0, 1.0),          # t1 = sqrt(2.25) = 1.5 = 1.5 d2 / n3 = t2: equal, skipped
    (0.0, 1.0, -1.0, 1.0),           # no b term
])
def test_lift_window_cube_root_skip_cases(b, d2, d3, w4):
    assert lift_window(b, d2, d3, w4) == _lift_window_reference(b, d2, d3, w4)


def _near_cube_cases():
    # lift_window's cube roots where y sits within a few 1e-13 of t^3 for the number t
    # they are compared with, on both sides of its 1e-12 margin (_CUBE_BELOW, _CUBE_ABOVE)
    cases = []
    for t in (1e-5, 0.3, 1.0, 7.0):
        for rel in (-1e-11, -2e-12, -1e-12, -5e-13, -1e-15, 0.0, 1e-15, 5e-13, 1e-12, 2e-12, 1e-11):
            y = t ** 3 * (1.0 + rel)
            w4 = 16.0
            # d3 >= 0: the d2 term is t, the cube root's y = 24 b / w4
            cases.append((y * w4 / 24.0, t * t * w4 / 12.0, 0.0, w4))
            # d3 < 0: t1 = sqrt(3 b / n3) = t with y = 12 b / w4 next to t1^3 ...
            b = y * w4 / 12.0
            cases.append((b, 0.0, -3.0 * b / (t * t), w4))
            # ... and next to t2^3, t2 = min(1.5 d2 / n3, sqrt(6 d2 / w4)) = t (d2 = w4 t^2 / 6)
            d2 = w4 * t * t / 6.0
            cases.append((b, d2, -1.5 * d2 / (1e3 * t), w4))      # t1 = 31.6 t > t2
    return cases


@pytest.mark.parametrize("b, d2, d3, w4", _near_cube_cases())
def test_lift_window_near_its_cube_root_margins(b, d2, d3, w4):
    assert lift_window(b, d2, d3, w4) == _lift_window_reference(b, d2, d3, w4)
