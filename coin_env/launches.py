"""Launch quantities as distributions: Z_d, V_d, omega_d and theta_d each a value or a law.

A ``Dist`` is one launch quantity: a fixed value or a distribution. Kinds:

``fixed``
    a number (TOML/dict: the bare number).
``uniform``
    on [lo, hi) (``{dist = "uniform", lo, hi}``; for theta_d also the word
    ``"uniform"``, the paper's U[0, pi)). ``{dist = "range", lo, hi}`` is read as the
    same thing (the scene format's older name).
``normal``
    ``{dist = "normal", mean, sd}``.
``truncnormal``
    a normal (``mean``, ``sd``) conditioned on [lo, hi] (``{dist = "truncnormal", mean,
    sd, lo, hi}``), drawn by inversion of the normal CDF.
``vonmises``
    for angles only (theta_d): ``{dist = "vonmises", mu, kappa}``, numpy's draw (in
    [-pi, pi]).

Drawing. ``draw_launch(dists, n, rng)`` draws theta_d first, then Z_d, V_d and omega_d,
each from the same ``rng`` and only if it is not fixed. A fixed quantity consumes no
random numbers and is returned as a scalar, so a scene whose only random quantity is
theta_d draws exactly what it drew before this module existed (bit-identical results),
and the kernel receives the scalar it received before (no per-toss array is built by
this module; ``simulate._launch_arrays`` broadcasts it). The draws belong to the seeded
batch stream of the sampler: batch i is drawn from batch i's generator, so the launches
do not depend on the executor that runs the batch.

Validation. ``Dist.parse(field, x)`` rejects a bad law with one line naming the field
(``launch.z_drop.sd must be in (0, inf), got -1``). Every drawn launch must start with
all four corners above the floor (eq. 6 at t = 0: Z_d > max_j -j1 sin(theta_d + j2 beta)).
The decision: a Z_d law whose support reaches the deepest corner is **rejected**, not
truncated behind the user's back; a normal Z_d is therefore always rejected (use
``truncnormal`` with ``lo`` above the depth). ``support()`` gives the closed hull of the
support used for these checks.

The 3D disc draws Z_d, V_d and omega_d from these laws too (``scene3d.draw_launches``,
after its axis); its orientation and spin-vector laws are the ``[disc]`` section's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Dist", "KINDS", "draw_launch", "parse_spec", "LAUNCH_KEYS"]

KINDS = ("fixed", "uniform", "normal", "truncnormal", "vonmises")
_KEYS = {"fixed": ("value",), "uniform": ("lo", "hi"), "normal": ("mean", "sd"),
         "truncnormal": ("mean", "sd", "lo", "hi"), "vonmises": ("mu", "kappa")}
#: the scene's launch fields in drawing order (theta first keeps the old stream)
LAUNCH_KEYS = ("theta", "z_drop", "v_drop", "omega_drop")


def _finite(name, value):
    """A finite float, or ValueError naming ``name`` (the scenes' number check)."""
    from .scene_parts import _num     # scene_parts imports this module: imported at call time
    return _num(name, value)


def _check_angles(name, kind, values, raw):
    """An angle's location parameters lie in [-2 pi, 2 pi] and its sd in (0, 2 pi]
    (``limits.MAX_ABS_THETA``): an angle needs no more, and huge ones lose all precision."""
    from .limits import MAX_ABS_THETA as t
    for k, x in values.items():
        where = name if kind == "fixed" else f"{name}.{k}"
        if k in ("value", "lo", "hi", "mean", "mu") and not abs(x) <= t:
            raise ValueError(f"{where} must be in [-2 pi, 2 pi], got {raw[k]!r}")
        if k == "sd" and not x <= t:
            raise ValueError(f"{where} must be in (0, 2 pi] for an angle, got {raw[k]!r}")


@dataclass(frozen=True)
class Dist:
    """One launch quantity: ``kind`` (``KINDS``) and its parameters (unused ones are 0).

    Build with ``Dist.parse(field, x)`` (validates, names ``field`` in errors) or
    ``Dist.fixed(x)``; serialise with ``to_value()``; draw with ``draw(n, rng)``.
    """

    kind: str = "fixed"
    value: float = 0.0
    lo: float = 0.0
    hi: float = 0.0
    mean: float = 0.0
    sd: float = 0.0
    mu: float = 0.0
    kappa: float = 0.0
    name: str = "launch"        # the field, for messages (not compared)

    def __eq__(self, other):
        return isinstance(other, Dist) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def _key(self):
        return (self.kind,) + tuple(getattr(self, k) for k in _KEYS[self.kind])

    # --- construction -----------------------------------------------------------------
    @classmethod
    def fixed(cls, value, name: str = "launch", angle: bool = False) -> "Dist":
        x = _finite(name, value)
        if angle:
            _check_angles(name, "fixed", {"value": x}, {"value": value})
        return cls("fixed", value=x, name=name)

    @classmethod
    def parse(cls, name: str, x, *, angle: bool = False) -> "Dist":
        """A ``Dist`` from a number, a table ``{dist = KIND, ...}`` or a ``Dist``.

        ``angle`` allows ``vonmises`` and the word ``"uniform"`` (U[0, pi)).
        Raises ``ValueError`` naming ``name`` (e.g. ``launch.z_drop.hi``).
        """
        if isinstance(x, Dist):
            return cls.parse(name, x.to_value(), angle=angle)
        if isinstance(x, str):
            if angle and x == "uniform":
                return cls("uniform", lo=0.0, hi=math.pi, name=name)
            raise ValueError(f"{name} must be a number or a table {{dist = ...}}, got {x!r}")
        if not isinstance(x, dict):
            return cls.fixed(x, name, angle)
        d = dict(x)
        kind = d.pop("dist", None)
        if kind == "range":
            kind = "uniform"
        kinds = KINDS if angle else tuple(k for k in KINDS if k != "vonmises")
        if kind not in kinds:
            raise ValueError(f"{name}.dist must be one of {', '.join(repr(k) for k in kinds)}, got {kind!r}")
        keys = _KEYS[kind]
        extra = sorted(set(d) - set(keys))
        if extra:
            raise ValueError(f"{name}: unknown field(s) {', '.join(extra)} for dist = {kind!r} "
                             f"(allowed: {', '.join(keys)})")
        for k in keys:
            if k not in d:
                raise ValueError(f"{name}.{k} is required for dist = {kind!r}")
        v = {k: _finite(f"{name}.{k}", d[k]) for k in keys}
        if angle:
            _check_angles(name, kind, v, d)
        if kind == "fixed":
            return cls("fixed", value=v["value"], name=name)
        if "sd" in v and not v["sd"] > 0:
            raise ValueError(f"{name}.sd must be in (0, inf), got {d['sd']!r}")
        if kind == "vonmises" and v["kappa"] < 0:
            raise ValueError(f"{name}.kappa must be in [0, inf), got {d['kappa']!r}")
        if "lo" in v and not v["hi"] > v["lo"]:
            raise ValueError(f"{name}.hi must be > {name}.lo = {v['lo']!r}, got {d['hi']!r}")
        if kind == "truncnormal":
            # the inversion needs Phi(lo) < Phi(hi) in double precision
            a, b = _std_bounds(v["mean"], v["sd"], v["lo"], v["hi"])
            if not _mass(a, b) > 1e-12:
                raise ValueError(f"{name}: the normal (mean {v['mean']:g}, sd {v['sd']:g}) has no "
                                 f"mass on [{v['lo']:g}, {v['hi']:g}]")
        return cls(kind, name=name, **v)

    # --- description ------------------------------------------------------------------
    @property
    def is_fixed(self) -> bool:
        return self.kind == "fixed"

    def to_value(self):
        """The TOML/dict form: a number for ``fixed``, else ``{"dist": kind, ...}``."""
        if self.kind == "fixed":
            return self.value
        return {"dist": self.kind, **{k: getattr(self, k) for k in _KEYS[self.kind]}}

    def support(self) -> tuple[float, float]:
        """The closed hull [lo, hi] of the values ``draw`` can return (may be infinite)."""
        if self.kind == "fixed":
            return self.value, self.value
        if self.kind in ("uniform", "truncnormal"):
            return self.lo, self.hi
        if self.kind == "vonmises":
            return -math.pi, math.pi
        return -math.inf, math.inf

    def max_abs(self) -> float:
        lo, hi = self.support()
        return max(abs(lo), abs(hi))

    def largest_drawn(self) -> float:
        """The largest |value| ``draw`` can return in float64: ``max_abs`` of the support, and
        for a normal |mean| + 40 sd (numpy's ziggurat never draws beyond about 14 sd: its
        tail is -log(u)/r with u >= 2^-53)."""
        return abs(self.mean) + 40.0 * self.sd if self.kind == "normal" else self.max_abs()

    def scaled(self, factor_inverse: float) -> "Dist":
        """The law of X / ``factor_inverse`` (mm to half-diagonals: divide by the half-diagonal).

        Every location and scale parameter is divided (not multiplied by the inverse), so
        a fixed 150 mm gives exactly ``150 / half_diagonal``, the value of the old presets.
        """
        f = float(factor_inverse)
        if self.kind == "vonmises":
            raise ValueError(f"{self.name}: a von Mises law cannot be rescaled")
        kw = {k: getattr(self, k) / f for k in _KEYS[self.kind]}
        return Dist(self.kind, name=self.name, **kw)

    def mean_value(self) -> float:
        """The distribution's mean (for labels and tables)."""
        if self.kind == "fixed":
            return self.value
        if self.kind == "uniform":
            return 0.5 * (self.lo + self.hi)
        if self.kind == "normal":
            return self.mean
        if self.kind == "vonmises":
            return self.mu
        from scipy.stats import truncnorm
        a, b = _std_bounds(self.mean, self.sd, self.lo, self.hi)
        return float(truncnorm.mean(a, b, loc=self.mean, scale=self.sd))

    def describe(self) -> str:
        """Short text, e.g. ``U[20, 24)``, ``N(22, 0.5) on [20, 24]``, ``22``."""
        g = "{:.4g}".format
        if self.kind == "fixed":
            return g(self.value)
        if self.kind == "uniform":
            return f"U[{g(self.lo)}, {g(self.hi)})"
        if self.kind == "normal":
            return f"N({g(self.mean)}, {g(self.sd)})"
        if self.kind == "truncnormal":
            return f"N({g(self.mean)}, {g(self.sd)}) on [{g(self.lo)}, {g(self.hi)}]"
        return f"vonMises({g(self.mu)}, {g(self.kappa)})"

    # --- drawing ------------------------------------------------------------------------
    def draw(self, n: int, rng: np.random.Generator):
        """``n`` draws as a float64 array from ``rng``; a fixed value returns the scalar
        (no random numbers used)."""
        if self.kind == "fixed":
            return self.value
        n = int(n)
        if self.kind == "uniform":
            return rng.uniform(self.lo, self.hi, n)
        if self.kind == "normal":
            return rng.normal(self.mean, self.sd, n)
        if self.kind == "vonmises":
            return rng.vonmises(self.mu, self.kappa, n)
        return _truncnormal(self.mean, self.sd, self.lo, self.hi, rng.uniform(0.0, 1.0, n))

    def quantile(self, u):
        """The law's inverse CDF at uniforms ``u`` in (0, 1) (an array); a fixed value
        returns the scalar. For callers that derive a launch from given uniforms (the 3D
        importance sampler's hashed launches), not from a generator."""
        if self.kind == "fixed":
            return self.value
        u = np.asarray(u, dtype=np.float64)
        if self.kind == "uniform":
            return self.lo + u * (self.hi - self.lo)
        if self.kind == "normal":
            from scipy.special import ndtri
            return self.mean + self.sd * ndtri(u)
        if self.kind == "vonmises":
            from scipy.stats import vonmises
            return vonmises.ppf(u, self.kappa, loc=self.mu)
        return _truncnormal(self.mean, self.sd, self.lo, self.hi, u)


def _std_bounds(mean, sd, lo, hi):
    return (lo - mean) / sd, (hi - mean) / sd


def _mass(a, b):
    from scipy.special import ndtr
    if a > 0:                           # upper tail: use the symmetric lower tail
        return float(ndtr(-a) - ndtr(-b))
    return float(ndtr(b) - ndtr(a))


def _truncnormal(mean, sd, lo, hi, u):
    """Inverse-CDF draws of N(mean, sd) on [lo, hi] from uniforms ``u`` in [0, 1).

    In the upper tail (a > 0) the mirror image is drawn, so Phi stays away from 1 and the
    inversion keeps its precision; the result is clipped to [lo, hi] against round-off.
    """
    from scipy.special import ndtr, ndtri
    a, b = _std_bounds(mean, sd, lo, hi)
    if a > 0:
        pa, pb = ndtr(-b), ndtr(-a)
        x = -ndtri(pb - u * (pb - pa))
    else:
        pa, pb = ndtr(a), ndtr(b)
        x = ndtri(pa + u * (pb - pa))
    return np.clip(mean + sd * x, lo, hi)


def lowest_corner_depth(beta: float, theta: Dist) -> float:
    """Largest depth max_j |sin(theta_d +- beta)| of the lowest corner below the centre over
    the support of ``theta`` (eq. 6 at t = 0)."""
    def depth(t):
        return max(abs(math.sin(t + beta)), abs(math.sin(t - beta)))
    lo, hi = theta.support()
    if lo == hi:
        return depth(lo)
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo >= math.pi:
        return 1.0
    for s in (beta, -beta):                 # |sin| peaks where theta +- beta = pi/2 + n pi
        n = math.ceil((lo + s - math.pi / 2) / math.pi)
        if math.pi / 2 + n * math.pi - s <= hi:
            return 1.0
    return max(depth(lo), depth(hi))


def check_floor(beta: float, theta: Dist, z: Dist, field: str = "launch.z_drop") -> None:
    """Raise ``ValueError`` unless every (theta_d, Z_d) of the two supports starts with all
    corners above the floor. A Z_d law reaching the depth is rejected (see the module)."""
    depth = lowest_corner_depth(beta, theta)
    z_lo = z.support()[0]
    if not z_lo > depth:
        what = "a normal law reaches every depth" if z.kind == "normal" else f"its lowest value is {z_lo:.6g}"
        raise ValueError(f"{field} must exceed the lowest corner's depth {depth:.6g} for every launch "
                         f"drawn (a corner would start at or below the floor): {what}"
                         + ("; use dist = 'truncnormal' with lo above the depth" if z.kind == "normal" else ""))


def draw_launch(dists: dict, n: int, rng: np.random.Generator) -> dict:
    """Draw ``n`` launches: ``{key: array or scalar}`` for ``LAUNCH_KEYS`` in that order.

    ``dists`` maps each key to a ``Dist``. theta_d is always drawn first (it is the old
    stream); fixed quantities are scalars and use no random numbers.
    """
    return {key: dists[key].draw(n, rng) for key in LAUNCH_KEYS}


# --- the command line's spec -------------------------------------------------------------

def parse_spec(name: str, text: str, *, angle: bool = False) -> Dist:
    """A ``Dist`` from a command-line spec: ``22``, ``uniform:20,24``, ``normal:22,0.5``,
    ``truncnormal:22,0.5,20,24`` (mean, sd, lo, hi) or (angles) ``vonmises:mu,kappa`` and
    ``uniform``. Errors name ``name`` (the flag)."""
    text = str(text).strip()
    kind, sep, rest = text.partition(":")
    if not sep:
        if angle and text == "uniform":
            return Dist.parse(name, "uniform", angle=True)
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"{name} must be a number or KIND:ARGS (uniform:lo,hi, normal:mean,sd, "
                             f"truncnormal:mean,sd,lo,hi{', vonmises:mu,kappa' if angle else ''}), "
                             f"got {text!r}") from None
        return Dist.fixed(value, name, angle)
    kind = kind.strip()
    keys = _KEYS.get("uniform" if kind == "range" else kind)
    if keys is None or kind == "fixed" or (kind == "vonmises" and not angle):
        raise ValueError(f"{name}: unknown distribution {kind!r} (uniform, normal, truncnormal"
                         f"{', vonmises' if angle else ''})")
    parts = [p.strip() for p in rest.split(",")]
    if len(parts) != len(keys):
        raise ValueError(f"{name}: {kind} takes {len(keys)} numbers ({','.join(keys)}), got {rest!r}")
    values = {}
    for k, p in zip(keys, parts):
        try:
            values[k] = float(p)
        except ValueError:
            raise ValueError(f"{name}.{k} must be a number, got {p!r}") from None
    return Dist.parse(name, {"dist": kind, **values}, angle=angle)
