"""The sections of a scene (``scenes.Scene``): ``Body``, ``PowerLaw``, ``Floor``, ``Launch``
and ``Rules``, each a frozen dataclass that validates its fields on construction, and the
validation helpers they share (one-line ``ValueError``s naming the field, e.g.
``floor.gamma must be in [0, 1], got 1.5``). The effects the fields switch on are
described in ``scenes``' docstring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .launches import Dist
from .limits import MAX_EVENTS
from .physics import Numerics
from .physics.params import (CUSP_PAPER, CUSP_PLASTIC, CUSP_SIMULTANEOUS, STOP_ENERGY,
                             STOP_FIRST_IMPACT, STOP_REST)

STOP_RULES = {"energy": STOP_ENERGY, "first-impact": STOP_FIRST_IMPACT, "rest": STOP_REST}
CUSP_RULES = {"paper": CUSP_PAPER, "simultaneous": CUSP_SIMULTANEOUS, "plastic": CUSP_PLASTIC}


# --- validation helpers -----------------------------------------------------------

def _num(name, value, lo=None, hi=None, lo_open=False, hi_open=False, optional=False):
    if value is None and optional:
        return None
    # types must match: a TOML string "0.3" is not silently converted
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:      # an int too large for a float
        x = math.inf
    rng = ""
    if lo is not None or hi is not None:
        left = "(" if lo_open else "["
        right = ")" if (hi_open or hi is None) else "]"
        rng = f" in {left}{_fmt(lo) if lo is not None else '-inf'}, {_fmt(hi) if hi is not None else 'inf'}{right}"
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number{rng}, got {value!r}")
    bad = ((lo is not None and (x < lo or (lo_open and x == lo)))
           or (hi is not None and (x > hi or (hi_open and x == hi))))
    if bad:
        raise ValueError(f"{name} must be{rng}, got {value!r}")
    return x


def _fmt(x):
    if x == math.pi / 2:
        return "pi/2"
    for m, text in ((1, "pi"), (2, "2 pi"), (-2, "-2 pi")):
        if x == m * math.pi:
            return text
    return f"{x:g}"


def _int(name, value, lo=1, hi=None):
    rng = f">= {lo}" if hi is None else f"in [{lo}, {hi:.0e}]".replace("e+0", "e").replace("e+", "e")
    # types must match: 1000.0 (a TOML float) is not an integer
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}")
    if value < lo or (hi is not None and value > hi):
        raise ValueError(f"{name} must be an integer {rng}, got {value!r}")
    return int(value)


def _choice(name, value, options):
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(repr(o) for o in options)}, got {value!r}")
    return value


def _check_keys(section, d, allowed):
    if not isinstance(d, dict):
        raise ValueError(f"{section} must be a table (dict), got {d!r}")
    extra = sorted(set(d) - set(allowed))
    if extra:
        raise ValueError(f"{section}: unknown field(s) {', '.join(extra)} "
                         f"(allowed: {', '.join(allowed)})")


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


# --- the scene ---------------------------------------------------------------------

@dataclass(frozen=True)
class Body:
    """The coin: tip-over angle and radius of gyration.

    beta
        tip-over angle (rad), eq. (1). If omitted: ``tip_over`` if given (a measured
        tip-over angle, as the paper used for nuts G,H and J,K,L and the nickel), else
        ``aspect`` if given (a tabulated aspect angle, Table II), else arctan(s1/s2).
    s1_mm, s2_mm
        thickness and diameter (mm), needed for ``launch.drop_height_mm``.
    k
        radius of gyration (half-diagonals), in (0, 1], default 0.5 (paper, Sec. IV). No
        point of the cross-section is farther than 1 from the centre, so k <= 1.
    """

    beta: float | None = None
    s1_mm: float | None = None
    s2_mm: float | None = None
    aspect: float | None = None
    tip_over: float | None = None
    k: float = 0.5

    def __post_init__(self):
        half_pi = math.pi / 2
        _set(self, "beta", _num("body.beta", self.beta, 0.0, half_pi, True, True, optional=True))
        _set(self, "s1_mm", _num("body.s1_mm", self.s1_mm, 0.0, None, True, optional=True))
        _set(self, "s2_mm", _num("body.s2_mm", self.s2_mm, 0.0, None, True, optional=True))
        _set(self, "aspect", _num("body.aspect", self.aspect, 0.0, half_pi, True, True, optional=True))
        _set(self, "tip_over", _num("body.tip_over", self.tip_over, 0.0, half_pi, True, True,
                                    optional=True))
        _set(self, "k", _num("body.k", self.k, 0.0, 1.0, True))
        if (self.s1_mm is None) != (self.s2_mm is None):
            missing = "body.s2_mm" if self.s2_mm is None else "body.s1_mm"
            raise ValueError(f"{missing} is required when the other dimension is given")
        if self.beta is None and self.tip_over is None and self.aspect is None and self.s1_mm is None:
            raise ValueError("body.beta is required (or body.tip_over, body.aspect, "
                             "or body.s1_mm and body.s2_mm)")

    @property
    def tip_angle(self) -> float:
        """The beta the kernel uses (see the class docstring for the order)."""
        for b in (self.beta, self.tip_over, self.aspect):
            if b is not None:
                return b
        return math.atan2(self.s1_mm, self.s2_mm)         # eq. (1)

    @property
    def half_diagonal_mm(self) -> float | None:
        if self.s1_mm is None:
            return None
        return 0.5 * math.hypot(self.s1_mm, self.s2_mm)


@dataclass(frozen=True)
class PowerLaw:
    """gamma(v) = min(1, gamma0 (|U'| / v_ref)^-exponent); |U'| the pre-impact normal speed."""

    gamma0: float
    v_ref: float = 1.0
    exponent: float = 0.0

    def __post_init__(self):
        _set(self, "gamma0", _num("floor.gamma.gamma0", self.gamma0, 0.0, 1.0))
        _set(self, "v_ref", _num("floor.gamma.v_ref", self.v_ref, 0.0, None, True))
        _set(self, "exponent", _num("floor.gamma.exponent", self.exponent, 0.0, None))

    def to_dict(self):
        return {"law": "power", "gamma0": self.gamma0, "v_ref": self.v_ref, "exponent": self.exponent}


@dataclass(frozen=True)
class Floor:
    """Restitution (``gamma``: a number, a ``PowerLaw`` or its dict) and Coulomb friction ``mu``."""

    gamma: float | PowerLaw = 0.4
    mu: float = 0.0

    def __post_init__(self):
        g = self.gamma
        if isinstance(g, dict):
            d = dict(g)
            law = d.pop("law", "power")
            if law == "constant":
                _check_keys("floor.gamma", d, ("gamma0",))
                g = _num("floor.gamma.gamma0", d.get("gamma0"), 0.0, 1.0)
            else:
                _choice("floor.gamma.law", law, ("constant", "power"))
                _check_keys("floor.gamma", d, ("gamma0", "v_ref", "exponent"))
                if "gamma0" not in d:
                    raise ValueError("floor.gamma.gamma0 is required for the power law")
                g = PowerLaw(**d)
        elif not isinstance(g, PowerLaw):
            g = _num("floor.gamma", g, 0.0, 1.0)
        _set(self, "gamma", g)
        _set(self, "mu", _num("floor.mu", self.mu, 0.0, None))

    @property
    def gamma0(self) -> float:
        return self.gamma.gamma0 if isinstance(self.gamma, PowerLaw) else self.gamma


@dataclass(frozen=True)
class Launch:
    """Drop conditions, each a value or a distribution (``coin_env.launches.Dist``).

    ``z_drop`` (half-diagonals) or ``drop_height_mm`` (the centre's height, converted with
    the body's half-diagonal); ``theta`` (theta_d: ``"uniform"`` = U[0, pi), a number or
    a table); ``v_drop``; ``omega_drop``. A fixed value is stored as a float (as before),
    a distribution as a ``Dist``; ``theta`` is always a ``Dist``. ``Scene.launch_dists()``
    gives all four as ``Dist`` in kernel units.
    """

    z_drop: float | Dist | dict | None = None
    drop_height_mm: float | Dist | dict | None = None
    theta: Dist | float | str | dict = "uniform"
    v_drop: float | Dist | dict = 0.0
    omega_drop: float | Dist | dict = 0.0

    def __post_init__(self):
        if (self.z_drop is None) == (self.drop_height_mm is None):
            raise ValueError("launch.z_drop: give exactly one of launch.z_drop and launch.drop_height_mm")
        for name in ("z_drop", "drop_height_mm"):
            v = getattr(self, name)
            if v is None:
                continue
            d = Dist.parse(f"launch.{name}", v)
            if d.is_fixed:
                _set(self, name, _num(f"launch.{name}", d.value, 0.0, None, True))
            else:
                if not d.support()[0] > 0.0:
                    raise ValueError(f"launch.{name} must be > 0 for every draw: {d.describe()} "
                                     f"reaches {d.support()[0]:g}" + ("; use dist = 'truncnormal' with lo "
                                     "above the lowest corner's depth" if d.kind == "normal" else ""))
                _set(self, name, d)
        _set(self, "theta", Dist.parse("launch.theta", self.theta, angle=True))
        for name in ("v_drop", "omega_drop"):
            d = Dist.parse(f"launch.{name}", getattr(self, name))
            _set(self, name, d.value if d.is_fixed else d)


_NUMERICS = Numerics()   # the kernel's defaults, in one place


@dataclass(frozen=True)
class Rules:
    """Stop rule, cusp rule and numerics (see ``physics.Numerics`` for the knobs)."""

    stop: str = "energy"
    cusp: str = "paper"
    max_events: int = _NUMERICS.max_events
    rest_tol: float = 1e-9
    contact_tol: float = _NUMERICS.contact_tol
    slide_tol: float = _NUMERICS.slide_tol
    max_iter: int = _NUMERICS.max_iter
    friction_tol: float = _NUMERICS.friction_tol

    def __post_init__(self):
        _choice("rules.stop", self.stop, tuple(STOP_RULES))
        _choice("rules.cusp", self.cusp, tuple(CUSP_RULES))
        _set(self, "max_events", _int("rules.max_events", self.max_events, 1, MAX_EVENTS))
        _set(self, "max_iter", _int("rules.max_iter", self.max_iter))
        _set(self, "rest_tol", _num("rules.rest_tol", self.rest_tol, 0.0, 1e-3, True))
        _set(self, "contact_tol", _num("rules.contact_tol", self.contact_tol, 0.0, 1e-3, True, True))
        _set(self, "slide_tol", _num("rules.slide_tol", self.slide_tol, 0.0, 1.0, True, True))
        _set(self, "friction_tol", _num("rules.friction_tol", self.friction_tol, 1e-14, 1e-3))


_PAPER_THETA = Dist.parse("launch.theta", "uniform", angle=True)
_SECTIONS = {"body": Body, "floor": Floor, "launch": Launch, "rules": Rules}
