"""Configuration shared by the CoinToss-v0 envs (single and vector): argument and action
validation, the scene behind an env (``_make_config``), the kernel entry points of its effect
flags, episode launches, and the observation and info of a state.

The env classes (``coin_toss.py``, ``vector.py``) hold no physics: they call the kernel through
the entry points resolved here.
"""


from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from ..physics import Coin, Event, Launch, Numerics, Outcome, kernel
from ..physics.impact import energy as _energy_jit
from ..physics.params import (C_EVENTS, C_IMPACTS, C_LIFTOFFS, C_SLIDES, LAW_CONSTANT, N_COUNTERS,
                              N_PARAMS, N_STATE, N_STATE_FRICTION, S_OMEGA, S_THETA, S_TURNS, S_V,
                              S_Z, STOP_ENERGY, check_launch_range, pack)
from ..physics.jitcache import first_call
from ..physics.simulate import _fx_entry, new_state
from ..scenes import Scene

# eq. (2) as written in the physics package; its Python body works on scalars and on
# arrays alike, so the single and the vector env compute E with the same expression.
_energy = _energy_jit.py_func

_EVENT_LABELS = tuple(Event(i).label for i in range(len(Event)))
_OUTCOME_LABELS = {int(o): o.label for o in Outcome if o != Outcome.NOT_FIXED}
_TARGETS = ("heads", "tails", "edge")
_TARGET_CODES = {"heads": int(Outcome.HEADS), "tails": int(Outcome.TAILS), "edge": int(Outcome.EDGE)}
_CONTROLS = (None, "launch")
_RENDER_MODES = ("rgb_array", "human")
_OPTION_KEYS = ("theta_drop", "z_drop", "v_drop", "omega_drop")
_NO_LOG = np.empty((0, kernel.N_LOG))

# constructor defaults (CoinToss-v0 registers no kwargs, coin_env/__init__.py); the
# signature uses None so that a scene's value can be told from a default
_DEFAULTS = {"beta": 0.04, "gamma": 0.4, "k": 0.5, "z_drop": 1e4, "v_drop": 0.0, "omega_drop": 0.0,
             "max_events": 20000}

# relative slack on the energy bound: E never increases (impacts dissipate, eq. 13; sliding
# conserves it), up to round-off
_E_SLACK = 1e-9


# --- validation --------------------------------------------------------------

def _bounds(name: str, value, allow_none: bool = True):
    if value is None:
        if allow_none:
            return None
        raise ValueError(f"{name} must be a (low, high) pair of finite numbers with low < high, got None")
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (low, high) pair of finite numbers with low < high, "
                         f"got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"{name} must be a (low, high) pair of finite numbers with low < high, "
                         f"got {value!r}")
    return lo, hi


def check_passive_action(action) -> None:
    """The passive env's one action is the integer 0 (``Discrete(1)``); raise on anything else.

    Accepted as ``Discrete.contains`` does: a Python or numpy integer, or a 0-d integer array,
    equal to 0; refused: floats (0.0, nan), strings, None, bools, 5, sequences."""
    kind = type(action)
    if kind is int or kind is np.int64:                # the usual actions, checked cheaply
        if action == 0:
            return
    elif (isinstance(action, (np.integer, np.ndarray)) and action.shape == ()
          and action.dtype.kind in "iu" and action == 0):
        return
    raise ValueError(f"action must be 0, the only action of Discrete(1) (control=None), got {action!r}")


def check_launch_action(action, low: np.ndarray, high: np.ndarray, names) -> np.ndarray:
    """The launch action as a float64 vector; a clear ``ValueError`` unless it lies in the Box.

    Only real numbers are taken (``np.asarray("1.0", float)`` would parse a string); the
    shape must be the Box's, every entry finite and within [low, high]."""
    raw = np.asarray(action) if action is not None else np.asarray([], dtype=object)
    if raw.dtype.kind not in "biuf" or raw.dtype.kind == "b":
        raise ValueError(f"action must be {low.shape[0]} real numbers [{', '.join(names)}], "
                         f"got {action!r}")
    a = raw.astype(np.float64).reshape(-1)
    if a.shape != low.shape or not np.all(np.isfinite(a)):
        raise ValueError(f"action must be {low.shape[0]} finite numbers [{', '.join(names)}], "
                         f"got {action!r}")
    if np.any(a < low) or np.any(a > high):
        raise ValueError(f"action {a.tolist()} lies outside the action space: each of "
                         f"[{', '.join(names)}] must be within [{low.tolist()}, {high.tolist()}]")
    return a


def _max_abs_sin(a: float, b: float) -> float:
    """max |sin x| over [a, b]."""
    m = math.ceil((a - 0.5 * math.pi) / math.pi)
    if 0.5 * math.pi + m * math.pi <= b:
        return 1.0
    return max(abs(math.sin(a)), abs(math.sin(b)))


def _max_depth(coin: Coin, lo: float, hi: float) -> float:
    """Largest lowest-corner depth max_j(-j1 sin(theta + j2 beta)) over theta in [lo, hi] (eq. 6)."""
    return max(_max_abs_sin(lo + coin.beta, hi + coin.beta), _max_abs_sin(lo - coin.beta, hi - coin.beta))


def _check_z_drop(coin: Coin, z_drop: float, theta_range: tuple[float, float]) -> None:
    """Raise ValueError unless a drop from z_drop is possible for every theta in the range."""
    lo, hi = theta_range
    if lo == hi:
        Launch(z_drop, lo).check(coin)
        return
    depth = _max_depth(coin, lo, hi)
    if not z_drop > depth:
        raise ValueError(f"z_drop must exceed {depth:.6g}, the largest lowest-corner depth for theta in "
                         f"[{lo:.6g}, {hi:.6g}] (z_drop > 1 always suffices), got {z_drop!r}")


@dataclass(frozen=True)
class _Config:
    """Validated constructor arguments shared by the single and the vector env."""

    coin: Coin
    numerics: Numerics
    z_drop: float
    theta_range: tuple[float, float]     # (x, x) for a fixed theta_drop
    v_drop: float
    omega_drop: float
    control: str | None
    target: str
    render_mode: str | None
    theta_bounds: tuple[float, float]
    omega_bounds: tuple[float, float] | None
    v_bounds: tuple[float, float] | None
    # scene effects: flags (stop, law, friction, cusp) or None without a scene (the paper's
    # kernel called with its default flags), and the effect parameters packed for the kernel
    flags: tuple[int, int, int, int] | None = None
    mu: float = 0.0
    v_ref: float = 1.0
    exponent: float = 0.0
    rest_tol: float = 1e-9
    scene: Scene | None = None
    theta_scene: Scene | None = None     # draws theta_drop (a von Mises or normal scene law)
    # scene laws of z_drop, v_drop, omega_drop drawn per episode after theta_drop, in the
    # order of coin_env.launches.LAUNCH_KEYS (the batch stream's order): ((key, Dist), ...).
    # With a z_drop law, the z_drop field holds its lowest value (the floor check).
    launch_dists: tuple = ()

    @property
    def params(self) -> np.ndarray:
        if self.flags is None:
            return pack(self.coin, self.numerics, with_time=True)
        return pack(self.coin, self.numerics, with_time=True, mu=self.mu, v_ref=self.v_ref,
                    exponent=self.exponent, rest_tol=self.rest_tol)

    @property
    def stop(self) -> int:
        return STOP_ENERGY if self.flags is None else self.flags[0]

    @property
    def friction(self) -> bool:
        return self.flags is not None and bool(self.flags[2])

    @property
    def n_state(self) -> int:
        """Length of the kernel state: with friction it carries Vx (S_VX)."""
        return N_STATE_FRICTION if self.friction else N_STATE

    @property
    def k2(self) -> float:
        return self.coin.k * self.coin.k

    @property
    def launch_range(self) -> tuple[float, float]:
        """The theta_drop values that can occur: the action bounds or the drop distribution."""
        return self.theta_bounds if self.control == "launch" else self.theta_range

    @property
    def energy_max(self) -> float:
        """Largest launch energy (eq. 2) the arguments allow; E never exceeds it.

        Scene effects keep the bound: gamma(v) = min(1, ...) <= 1, so a power-law impact
        dissipates as a constant-gamma one does (eq. 13); a plastic cusp stops the coin;
        Coulomb friction (at impacts and on the floor) never raises the total energy E + Vx^2/2, and every
        toss starts with Vx = 0, so E (which, as in the kernel, excludes Vx^2/2) stays
        <= E + Vx^2/2 <= the launch energy even when an impact turns some Vx^2/2 back
        into rotation.
        """
        v = self.v_bounds if self.v_bounds is not None and self.control == "launch" else (self.v_drop,)
        om = self.omega_bounds if self.omega_bounds is not None and self.control == "launch" \
            else (self.omega_drop,)
        z = self.z_drop
        for key, dist in self.launch_dists:       # a drawn value stays inside the law's support
            bound = dist.max_abs()
            if key == "z_drop":
                z = bound
            elif key == "v_drop":
                v = (bound,)
            else:
                om = (bound,)
        return z + 0.5 * max(x * x for x in v) + 0.5 * self.coin.k ** 2 * max(x * x for x in om)

    def observation_space(self) -> spaces.Box:
        """[Z, V, cos theta, sin theta, omega, E], bounded by energy conservation (eq. 2):
        0 < Z <= E, |V| <= sqrt(2E), |omega| <= sqrt(2E)/k, E <= the largest launch energy."""
        e = self.energy_max * (1.0 + _E_SLACK)
        vmax = math.sqrt(2.0 * e)
        omax = vmax / self.coin.k
        low = np.array([0.0, -vmax, -1.0, -1.0, -omax, 0.0])
        high = np.array([e, vmax, 1.0, 1.0, omax, e])
        return spaces.Box(low, high, dtype=np.float64)

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        b = [self.theta_bounds] + [x for x in (self.omega_bounds, self.v_bounds) if x is not None]
        return np.array([x[0] for x in b]), np.array([x[1] for x in b])

    def action_space(self) -> spaces.Space:
        if self.control is None:
            return spaces.Discrete(1)
        low, high = self.action_bounds()
        return spaces.Box(low, high, dtype=np.float64)


def _load_scene(scene) -> Scene:
    """``Scene.load`` with its errors prefixed by the scene named (an unknown preset or file
    already is: "scene must be a preset (...) or a .toml file, got 'name'")."""
    try:
        sc = Scene.load(scene)
    except ValueError as exc:
        msg = str(exc)
        if msg.startswith("scene"):
            raise
        where = f"scene {str(scene)!r}" if isinstance(scene, (str, os.PathLike)) else "scene"
        raise ValueError(f"{where}: {msg}") from None
    if sc.disc is not None:
        raise ValueError(f"scene {sc.name or ''!s}: a 3D disc scene runs in CoinToss3D-v0, not CoinToss-v0")
    return sc


def _scene_args(scene, beta, gamma, k, z_drop, theta_drop, v_drop, omega_drop, max_events):
    """Constructor values with a scene's fields filling in the arguments not given, and the
    scene's effects (``_Config`` keywords); without a scene the defaults fill them in."""
    values = {"beta": beta, "gamma": gamma, "k": k, "z_drop": z_drop, "v_drop": v_drop,
              "omega_drop": omega_drop, "max_events": max_events}
    # None is "not given": the scene's field, or without a scene the default, applies
    given = {name: v is not None for name, v in values.items()}
    if scene is None:
        values = {name: v if given[name] else _DEFAULTS[name] for name, v in values.items()}
        return values, theta_drop, None, {}
    sc = _load_scene(scene)
    flags = sc.flags()
    dists = sc.launch_dists()
    launch_dists = tuple((key, dists[key]) for key in ("z_drop", "v_drop", "omega_drop")
                         if not given[key] and not dists[key].is_fixed)
    for key, dist in launch_dists:
        lo, hi = dist.support()
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError(f"scene launch.{key} = {dist.describe()}: the env's observation bounds need a "
                             f"law with bounded support (uniform or truncnormal)")
    from_scene = {"beta": sc.body.tip_angle, "gamma": sc.floor.gamma0, "k": sc.body.k,
                  "max_events": sc.rules.max_events}
    for key in ("z_drop", "v_drop", "omega_drop"):      # a law's lowest value (see _Config)
        from_scene[key] = dists[key].support()[0]
    values = {name: v if given[name] else from_scene[name] for name, v in values.items()}
    if given["gamma"]:            # an explicit gamma is the paper's constant restitution
        flags.update(law=LAW_CONSTANT, v_ref=1.0, exponent=0.0)
    theta_scene = None
    if theta_drop is None:
        dist = dists["theta"]
        if dist.kind == "fixed":
            theta_drop = dist.value
        elif dist.kind == "uniform":
            # U[0, pi): theta_drop None, the env's own uniform draw on [0, pi)
            theta_drop = None if dist.support() == (0.0, math.pi) else dist.support()
        else:
            theta_scene = sc              # drawn by scene.draw_theta (von Mises in [-pi, pi])
    r = sc.rules
    numerics = dict(contact_tol=r.contact_tol, slide_tol=r.slide_tol, max_iter=r.max_iter,
                    friction_tol=r.friction_tol)
    effects = dict(flags=(flags["stop"], flags["law"], flags["friction"], flags["cusp"]),
                   mu=flags["mu"], v_ref=flags["v_ref"], exponent=flags["exponent"],
                   rest_tol=flags["rest_tol"], scene=sc, theta_scene=theta_scene,
                   launch_dists=launch_dists)
    return values, theta_drop, numerics, effects


def _make_config(beta, gamma, k, z_drop, theta_drop, v_drop, omega_drop, max_events, render_mode,
                 control, target, theta_bounds, omega_bounds, v_bounds, scene=None) -> _Config:
    values, theta_drop, scene_numerics, effects = _scene_args(
        scene, beta, gamma, k, z_drop, theta_drop, v_drop, omega_drop, max_events)
    beta, gamma, k = values["beta"], values["gamma"], values["k"]
    z_drop, v_drop, omega_drop = values["z_drop"], values["v_drop"], values["omega_drop"]
    max_events = values["max_events"]
    coin = Coin(beta, gamma, k)
    if scene_numerics is None:
        numerics = Numerics(max_events=max_events)
    else:
        numerics = Numerics(max_events=max_events, **scene_numerics)
    launch = Launch(z_drop, 0.0, v_drop, omega_drop)      # finiteness of z_drop, v_drop, omega_drop
    if control not in _CONTROLS:
        raise ValueError(f"control must be one of {_CONTROLS}, got {control!r}")
    if target not in _TARGETS:
        raise ValueError(f"target must be one of {_TARGETS}, got {target!r}")
    if render_mode is not None and render_mode not in _RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {_RENDER_MODES}, got {render_mode!r}")
    if effects.get("launch_dists") and control == "launch":
        raise ValueError("control='launch' needs fixed scene launch values; "
                         f"{', '.join('launch.' + k for k, _ in effects['launch_dists'])} "
                         "are distributions (pass z_drop, v_drop, omega_drop)")
    if effects.get("theta_scene") is not None:
        lo, hi = effects["theta_scene"].launch.theta.support()
        # von Mises: [-pi, pi]; a normal's support is unbounded: any 2 pi window gives depth 1
        theta_range = (lo, hi) if math.isfinite(lo) and math.isfinite(hi) else (-math.pi, math.pi)
    elif theta_drop is None:
        theta_range = (0.0, math.pi)
    elif np.ndim(theta_drop) == 0:
        try:
            x = float(theta_drop)
        except (TypeError, ValueError):
            x = math.nan
        if not math.isfinite(x):
            raise ValueError(f"theta_drop must be None, a finite number or a (low, high) pair, "
                             f"got {theta_drop!r}")
        theta_range = (x, x)
    else:
        theta_range = _bounds("theta_drop", theta_drop)
    theta_bounds = _bounds("theta_bounds", theta_bounds, allow_none=False)
    omega_bounds = _bounds("omega_bounds", omega_bounds)
    v_bounds = _bounds("v_bounds", v_bounds)
    cfg = _Config(coin, numerics, launch.z_drop, theta_range, launch.v_drop, launch.omega_drop,
                  control, target, render_mode, theta_bounds, omega_bounds, v_bounds, **effects)
    _check_z_drop(coin, cfg.z_drop, cfg.launch_range)
    check_launch_range(coin.k, cfg.energy_max)      # the largest launch energy the arguments allow
    return cfg


# --- the kernel entry points -----------------------------------------------------

def _kernel_fn(cfg: _Config, which: str):
    """(function, flags) for one of "next_event", "toss", "toss_batch".

    Without a scene: the paper kernel's functions, called as before with their
    default flags. With a scene: the specialisation on the scene's literal flags
    (``_fx_entry``; resolved once per env, not per step, and not pickled), called
    with the flags appended; for "toss_batch" the Python function ``toss_batch_fx``,
    which resolves the batch's entry point itself (``jitcache.literal_entry``).
    """
    state = np.zeros(cfg.n_state)
    counters = np.zeros(N_COUNTERS, np.int64)
    params = np.zeros(N_PARAMS)
    max_events = cfg.numerics.max_events
    a = np.zeros(1)
    # (paper function, scene function, arguments of a first call)
    plain, fx, args = {
        "next_event": (kernel.next_event, kernel.next_event, (state, counters, params)),
        "toss": (kernel.toss, kernel.toss_fx, (state, counters, params, max_events, _NO_LOG)),
        "toss_batch": (kernel.toss_batch, kernel.toss_batch_fx, (a, a, a, a, params, max_events)),
    }[which]
    if cfg.flags is None:
        # loaded (or compiled) once under the cross-process lock, on an all-zero state
        # that is fixed at once (E = 0 < 1); then called directly
        first_call(which, plain, *args)
        return plain, ()
    if which == "toss_batch":       # a Python function over the batch's literal entry point
        first_call(("toss_batch", cfg.flags), fx, *args, *cfg.flags)
        return fx, cfg.flags
    return _fx_entry(fx, args, cfg.flags), cfg.flags


def _fresh_state(cfg: _Config, launch: dict):
    """Kernel state and counters of a launch; with friction the state carries Vx = 0."""
    state, counters = new_state(Launch(**launch))
    if cfg.friction:
        state = np.append(state, 0.0)       # S_VX (= N_STATE): every toss starts with Vx = 0
    return state, counters


def _out_of_events(cfg: _Config, state, counters, params, max_events: int) -> bool:
    """kernel.toss's truncation rule: max_events events used and the outcome not yet fixed."""
    if counters[C_EVENTS] < max_events:
        return False
    return not kernel.is_fixed(state, counters, params, cfg.stop, int(cfg.friction))


def _episode_launch(cfg: _Config, rng: np.random.Generator, options: dict | None) -> dict:
    """The episode's launch values (theta_drop drawn from rng unless fixed); validated."""
    options = {} if options is None else dict(options)
    unknown = set(options) - set(_OPTION_KEYS)
    if unknown:
        raise ValueError(f"reset options must be among {_OPTION_KEYS}, got {sorted(unknown)}")
    values = {}
    for key in ("z_drop", "v_drop", "omega_drop"):
        values[key] = getattr(cfg, key) if key not in options else \
            getattr(Launch(**{"z_drop": 2.0, "theta_drop": 0.0, key: options[key]}), key)
    if cfg.control == "launch":
        if "theta_drop" in options:
            raise ValueError("reset option theta_drop is set by the action when control='launch'")
        values["theta_drop"] = 0.0                          # placeholder: held heads-up before launch
        if "z_drop" in options:
            _check_z_drop(cfg.coin, values["z_drop"], cfg.theta_bounds)
    elif "theta_drop" in options:
        values["theta_drop"] = Launch(2.0, options["theta_drop"]).theta_drop
        Launch(values["z_drop"], values["theta_drop"]).check(cfg.coin)
    else:
        if cfg.theta_scene is not None:
            values["theta_drop"] = float(cfg.theta_scene.draw_theta(1, rng)[0])
        else:
            lo, hi = cfg.theta_range
            values["theta_drop"] = lo if lo == hi else float(rng.uniform(lo, hi))
        if "z_drop" in options:
            Launch(values["z_drop"], values["theta_drop"]).check(cfg.coin)
    for key, dist in cfg.launch_dists:      # after theta_drop: the batch stream's order
        if key not in options:
            values[key] = float(dist.draw(1, rng)[0])
    if any(k in options for k in ("z_drop", "v_drop", "omega_drop")):
        e_max = cfg.energy_max
        probe = _Config(**{**cfg.__dict__, "z_drop": values["z_drop"], "v_drop": values["v_drop"],
                           "omega_drop": values["omega_drop"]})
        if probe.energy_max > e_max:
            raise ValueError(f"reset options z_drop, v_drop, omega_drop must keep the launch energy "
                             f"<= {e_max:.6g}, the observation bound set by the constructor's "
                             f"arguments, got {probe.energy_max:.6g}")
    return {"z_drop": values["z_drop"], "theta_drop": values["theta_drop"],
            "v_drop": values["v_drop"], "omega_drop": values["omega_drop"]}


# --- observations and infos ----------------------------------------------------

def _unwrapped_theta(state: np.ndarray) -> float:
    # the kernel's own expression for the unwrapped angle (kernel._record, toss_batch)
    return float(state[S_THETA] + 2.0 * math.pi * state[S_TURNS])


def _obs(z: float, v: float, theta: float, omega: float, e: float) -> np.ndarray:
    return np.array((z, v, math.cos(theta), math.sin(theta), omega, e), dtype=np.float64)


def _pre_launch(launch: dict, k2: float):
    """Observation and info of a coin held heads-up at the launch height (launch control)."""
    state = np.array([0.0, launch["z_drop"], launch["v_drop"], 0.0, launch["omega_drop"]])
    e = float(_energy(state, k2))
    obs = _obs(launch["z_drop"], launch["v_drop"], 0.0, launch["omega_drop"], e)
    info = {"outcome": None, "event": "launch", "time": 0.0, "energy": e, "impacts": 0, "slides": 0,
            "liftoffs": 0, "theta": 0.0, "launch": dict(launch)}
    return obs, info


def _state_obs_info(state, counters, event_label, outcome, launch, k2):
    theta = _unwrapped_theta(state)
    e = float(_energy(state, k2))
    obs = _obs(float(state[S_Z]), float(state[S_V]), theta, float(state[S_OMEGA]), e)
    info = {"outcome": outcome, "event": event_label, "time": float(state[0]), "energy": e,
            "impacts": int(counters[C_IMPACTS]), "slides": int(counters[C_SLIDES]),
            "liftoffs": int(counters[C_LIFTOFFS]), "theta": theta, "launch": dict(launch)}
    return obs, info


