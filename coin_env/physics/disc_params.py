"""The coin as a 3D disc: validated parameters, the packed vectors and the state layout.

A right circular cylinder of radius R and half-thickness h moving in 3D above the
floor z = 0. Units are the paper's (Sec. II), lifted to 3D: m = 1, g = 1 and the
half-diagonal sqrt(R^2 + h^2) = 1, so R = cos(beta), h = sin(beta) (eq. 1:
tan(beta) = s1/s2 = h/R). Inertia per unit mass: I1 about a diameter, I3 about the
axis; a uniform solid cylinder has I3 = R^2/2, I1 = R^2/4 + h^2/3.

The state holds the centre (x, y, z), its velocity, the unit axis n and the
angular momentum L about the centre, both in the space frame. The body's spin
angle about its own axis is not kept: the disc is axisymmetric, so no event and
no outcome depends on it (the angular velocity omega follows from L and n).
Validation happens here, once, in Python; the compiled kernel trusts its input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import Coin, _finite

# --- packed parameter vector (float64) ---------------------------------------------
Q_BETA = 0
Q_H = 1            # half-thickness sin(beta)
Q_R = 2            # radius cos(beta)
Q_I1 = 3           # moment of inertia about a diameter (per unit mass)
Q_I3 = 4           # moment of inertia about the axis
Q_GAMMA = 5
Q_CONTACT_TOL = 6
Q_SLIDE_TOL = 7
Q_MAX_ITER = 8
Q_WITH_TIME = 9    # 1: integrate the slide's time and azimuth (traces); 0: outcomes only
Q_MU = 10          # Coulomb friction at impacts (friction flag of the 3D kernel)
Q_STOP = 11        # 0: the energy stop rule; 1: Keller's first impact (params.STOP_FIRST_IMPACT)
Q_V_REF = 12       # gamma(v) = min(1, gamma (|u|/v_ref)^-exponent) (the 2D power law) ...
Q_EXPONENT = 13    # ... with exponent 0 the constant gamma, bit for bit
N_QPARAMS = 14

# --- state vector (float64) ----------------------------------------------------------
D_T, D_X, D_Y, D_Z, D_VX, D_VY, D_VZ, D_NX, D_NY, D_NZ, D_LX, D_LY, D_LZ = range(13)
D_MODE = 13        # codes.FLIGHT or codes.SLIDING
D_CONTACT = 14     # last contact: 0 the rim circle at -h n, 1 the one at +h n, 2 a face centre
#                    or a segment midpoint (a symmetric degenerate contact), -1 none
D_TRAPPED = 15     # 1: the tilt oscillates periodically without impacts inside one basin (the outcome
#                    is fixed); 2: the same across a basin boundary (it never settles)
D_TURN_A = 16      # tilt of the first turning point since the last impact or lift-off (-1: none)
D_AMIN = 17        # tilt range visited since that turning point
D_AMAX = 18
N_DSTATE = 19

# --- per-toss counters (int64): the 2D layout plus turning points of a slide ----------
from .params import C_CUSPS, C_EVENTS, C_IMPACTS, C_ITERATIONS, C_LIFTOFFS, C_SLIDES  # noqa: E402

C_TURNS = 6
N_DCOUNTERS = 7


def uniform_cylinder_inertia(beta: float) -> tuple[float, float]:
    """(I1, I3) of a uniform solid cylinder with R = cos(beta), h = sin(beta), per unit mass."""
    r, h = math.cos(beta), math.sin(beta)
    return 0.25 * r * r + h * h / 3.0, 0.5 * r * r


@dataclass(frozen=True)
class Disc:
    """The disc: tip-over angle ``beta`` (eq. 1), restitution ``gamma`` and inertia ``i1``, ``i3``.

    ``i1`` (about a diameter) and ``i3`` (about the axis) default to a uniform solid
    cylinder. The planar case of the 2D model has k^2 = i1. ``exponent`` > 0 makes gamma
    the 2D power law's gamma0: gamma(v) = min(1, gamma0 (|u|/v_ref)^-exponent), u the
    striking point's normal speed.
    """

    beta: float
    gamma: float
    i1: float | None = None
    i3: float | None = None
    v_ref: float = 1.0
    exponent: float = 0.0

    def __post_init__(self):
        coin = Coin(self.beta, self.gamma)               # validates beta and gamma as in 2D
        beta, gamma = coin.beta, coin.gamma
        i1d, i3d = uniform_cylinder_inertia(beta)
        i1 = i1d if self.i1 is None else _finite("i1", self.i1, "> 0")
        i3 = i3d if self.i3 is None else _finite("i3", self.i3, "> 0")
        for name, x in (("i1", i1), ("i3", i3)):
            if not x > 0.0:
                raise ValueError(f"{name} must be > 0, got {x!r}")
        object.__setattr__(self, "beta", beta)
        object.__setattr__(self, "gamma", gamma)
        object.__setattr__(self, "i1", i1)
        object.__setattr__(self, "i3", i3)
        v_ref = _finite("v_ref", self.v_ref, "> 0")
        exponent = _finite("exponent", self.exponent, ">= 0")
        if not v_ref > 0.0:
            raise ValueError(f"v_ref must be > 0, got {self.v_ref!r}")
        if not exponent >= 0.0:
            raise ValueError(f"exponent must be >= 0, got {self.exponent!r}")
        object.__setattr__(self, "v_ref", v_ref)
        object.__setattr__(self, "exponent", exponent)

    @property
    def radius(self) -> float:
        return math.cos(self.beta)

    @property
    def half_thickness(self) -> float:
        return math.sin(self.beta)

    def lowest_depth(self, nz: float) -> float:
        """Depth of the lowest point below the centre for axis z-component nz: h|nz| + R sin(alpha)."""
        nz = max(-1.0, min(1.0, nz))
        return self.half_thickness * abs(nz) + self.radius * math.sqrt(max(0.0, 1.0 - nz * nz))


@dataclass(frozen=True)
class Launch3D:
    """Drop state: centre height ``z``, velocity ``v`` (3,), unit axis ``n`` (3,), angular velocity
    ``omega`` (3,) in the space frame. ``n`` is normalised; ``check`` rejects a disc touching the floor."""

    z: float
    n: tuple = (0.0, 0.0, 1.0)
    v: tuple = (0.0, 0.0, 0.0)
    omega: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "z", _finite("z_drop", self.z))
        for name in ("n", "v", "omega"):
            a = tuple(_finite(f"{name}[{i}]", x) for i, x in enumerate(getattr(self, name)))
            if len(a) != 3:
                raise ValueError(f"{name} must have 3 components, got {len(a)}")
            object.__setattr__(self, name, a)
        norm = math.sqrt(sum(x * x for x in self.n))
        if not norm > 0.0:
            raise ValueError("n (the disc axis) must be a nonzero vector")
        object.__setattr__(self, "n", tuple(x / norm for x in self.n))

    @classmethod
    def planar(cls, z: float, theta: float, v: float = 0.0, omega: float = 0.0) -> "Launch3D":
        """The 2D launch (Z_d, theta_d, V_d, omega_d) embedded in the x-z plane: n = (sin, 0, cos),
        omega along +y, so theta_dot = omega and corner (j1, j2) of the 2D model is a rim point."""
        return cls(z, (math.sin(theta), 0.0, math.cos(theta)), (0.0, 0.0, v), (0.0, omega, 0.0))

    def check(self, disc: Disc) -> "Launch3D":
        depth = disc.lowest_depth(self.n[2])
        if not self.z > depth:
            raise ValueError(f"z_drop must exceed the lowest point's depth {depth:.6g} (the disc "
                             f"would start at or below the floor), got {self.z!r}")
        return self


def pack_3d(disc: Disc, numerics, with_time: bool = True, mu: float = 0.0, stop: int = 0) -> np.ndarray:
    """Packed float64 parameter vector for the 3D kernel (``numerics``: a ``params.Numerics``;
    ``stop``: 0 the energy rule, 1 = ``params.STOP_FIRST_IMPACT``)."""
    if stop not in (0, 1):
        raise ValueError(f"stop must be 0 (energy) or 1 (first impact) for the 3D disc, got {stop!r}")
    p = np.empty(N_QPARAMS)
    p[Q_BETA] = disc.beta
    p[Q_H] = math.sin(disc.beta)
    p[Q_R] = math.cos(disc.beta)
    p[Q_I1] = disc.i1
    p[Q_I3] = disc.i3
    p[Q_GAMMA] = disc.gamma
    p[Q_CONTACT_TOL] = numerics.contact_tol
    p[Q_SLIDE_TOL] = numerics.slide_tol
    p[Q_MAX_ITER] = numerics.max_iter
    p[Q_WITH_TIME] = 1.0 if with_time else 0.0
    p[Q_MU] = mu
    p[Q_STOP] = float(stop)
    p[Q_V_REF] = disc.v_ref
    p[Q_EXPONENT] = disc.exponent
    return p


__all__ = ["Disc", "Launch3D", "pack_3d", "uniform_cylinder_inertia", "C_EVENTS", "C_IMPACTS",
           "C_SLIDES", "C_LIFTOFFS", "C_CUSPS", "C_ITERATIONS", "C_TURNS", "N_DCOUNTERS"]
