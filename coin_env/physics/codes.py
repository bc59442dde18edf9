"""Outcome and event codes shared by the compiled kernel and Python callers.

The kernel works with the plain integer constants; Python code can use the
mirroring ``IntEnum`` classes for readable output.
"""

from enum import IntEnum

# Outcomes (the toss result once E < 1, or TRUNCATED when the work budget ran out).
NOT_FIXED = -1
HEADS = 0
TAILS = 1
EDGE = 2
TRUNCATED = 3

# Events returned by ``kernel.next_event`` and recorded in a trace.
LAUNCH = 0        # the initial state (trace row 0 only)
IMPACT = 1        # a corner strikes the floor, eqs. (10)-(11)
SLIDE_START = 2   # bounces accumulated: the corner's normal speed is removed, sliding begins
CUSP = 3          # sliding reached a cusp of the collision line (theta = n pi/2)
LIFTOFF = 4       # sliding ended where the normal force vanished; free flight follows
FIXED = 5         # E < 1: the outcome can no longer change (stop rule)
BUDGET = 6        # the per-event iteration budget ran out (the toss ends TRUNCATED)

# Kernel modes.
FLIGHT = 0
SLIDING = 1


class Outcome(IntEnum):
    """Toss outcome, mirroring the kernel's integer codes."""

    NOT_FIXED = NOT_FIXED
    HEADS = HEADS
    TAILS = TAILS
    EDGE = EDGE
    TRUNCATED = TRUNCATED

    @property
    def label(self) -> str:
        return self.name.lower()


class Event(IntEnum):
    """Event kind, mirroring the kernel's integer codes."""

    LAUNCH = LAUNCH
    IMPACT = IMPACT
    SLIDE_START = SLIDE_START
    CUSP = CUSP
    LIFTOFF = LIFTOFF
    FIXED = FIXED
    BUDGET = BUDGET

    @property
    def label(self) -> str:
        return self.name.lower()
