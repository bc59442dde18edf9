"""The Gymnasium environment ``CoinToss3D-v0``: the 3D disc (``physics/disc_kernel.py``).

Units: g = 1, m = 1, half-diagonal 1. One step is one call of ``disc_kernel.next_event_3d``,
the function the batch and the trace loop over; the env integrates nothing itself.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..physics import Event, Outcome
from ..physics import disc_kernel as dk
from ..physics.codes import BUDGET, FIXED
from ..physics.disc_flight import disc_energy
from ..physics.disc_impact import locked_energy, outcome_3d
from ..physics.disc_params import C_EVENTS, C_IMPACTS, D_NX, D_NZ, D_T, D_TRAPPED, D_Z, Launch3D, pack_3d
from ..physics.disc_simulate import new_state_3d
from ..physics.simulate import _fx_entry
from ..scenes import Scene

_EVENT_LABELS = tuple(Event(i).label for i in range(len(Event)))
_TARGETS = {"heads": int(Outcome.HEADS), "tails": int(Outcome.TAILS), "edge": int(Outcome.EDGE)}
N_OBS = 12   # z, v (3), n (3), omega (3), E, E - locked


def energy_bound(scene, disc) -> float:
    """The largest launch energy: Z_d, V_d and omega_d at the largest value their laws draw
    (``Dist.largest_drawn``), angular-velocity spreads cut at 10 standard deviations."""
    spec, d = scene.disc, scene.launch_dists()
    om = (math.sqrt(sum(x * x for x in spec.omega)) + d["omega_drop"].largest_drawn() + abs(spec.spin)
          + 10.0 * math.sqrt(3.0) * spec.omega_sd)
    return (1.0 + d["z_drop"].largest_drawn() + 0.5 * d["v_drop"].largest_drawn() ** 2
            + 0.5 * max(disc.i1, disc.i3) * om * om)


def draw_launch(scene, disc, e_max: float, rng: np.random.Generator, dists: dict | None = None):
    """(launch, state, counters) of one launch of a 3D scene drawn with ``rng``
    (``scene3d.draw_launches``; ``dists``: the scene's ``launch_dists()``), redrawn (rarely)
    until its energy is within ``e_max``. The single env's reset and the vector env's
    launches drawn ahead both call this."""
    from ..scene3d import draw_launches
    while True:
        z, v, n, om = draw_launches(scene, 1, rng, dists)
        launch = Launch3D(float(z[0]), tuple(n[0]), tuple(v[0]), tuple(om[0]))
        state, counters = new_state_3d(disc, launch)
        if disc_energy(state, disc.i1, disc.i3) <= e_max:
            return launch, state, counters


def frame(state, beta: float, i1: float, i3: float, event, outcome):
    """The render: the disc's side view in the vertical plane of its axis (the 2D drawing at the tilt)."""
    from ..render import draw_frame
    s = state
    theta = math.atan2(math.hypot(s[D_NX], s[D_NX + 1]), s[D_NZ])
    return draw_frame(float(s[D_Z]), theta, beta, t=float(s[D_T]), energy=float(disc_energy(s, i1, i3)),
                      event=event, outcome=outcome)


class CoinToss3DEnv(gym.Env):
    """A 3D disc tossed onto the floor, event by event (frictionless, or with the scene's
    Coulomb friction at the impacts of the bouncing phase, docs/disc3d.md).

    ``scene``: a 3D scene (a preset name, a TOML path, a dict or a ``Scene`` with a ``[disc]``
    section; default ``"nickel-3d"``); each reset draws one launch from it with the env's
    ``np_random``. ``target``: the outcome that earns reward 1 at termination.

    Observation (float64, (12,)): centre height z, velocity (v_x, v_y, v_z), unit axis n,
    angular velocity omega (space frame), energy E and E minus the locked energy (the stop
    rule is E - locked < 1, docs/disc3d.md; with friction, E < 1 while the disc bounces).
    Action: ``Discrete(1)`` (let the toss run to its next event). Terminated once the outcome is fixed; truncated when the work budget
    runs out or the disc rocks for ever across a basin boundary (``info["undecided"]``).
    The observation box is bounded by the largest launch energy, with angular-velocity
    spreads cut at 10 standard deviations (a launch beyond is redrawn).
    The render draws the disc's side view in the vertical plane of its axis (the tilt).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, scene: Any = "nickel-3d", target: str = "edge", render_mode: str | None = None):
        self.scene = Scene.load(scene)
        if self.scene.disc is None:
            raise ValueError("scene must have a [disc] section (a 3D scene), e.g. 'nickel-3d'")
        if target not in _TARGETS:
            raise ValueError(f"target must be one of {', '.join(_TARGETS)}, got {target!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        from ..scene3d import disc_of, stop_of
        self.disc = disc_of(self.scene)
        self.render_mode = render_mode
        self._target = _TARGETS[target]
        mu = self.scene.floor.mu          # Coulomb friction at impacts (disc_friction.py), or none
        self._params = pack_3d(self.disc, self.scene.numerics(), mu=mu, stop=stop_of(self.scene))
        self._friction = 1 if mu > 0.0 else 0
        self._next_event = None           # the friction specialisation's entry point, on first use
        self._max_events = self.scene.rules.max_events
        # bounds from the largest launch energy (angular-velocity spreads cut at 10 sd)
        self._dists = self.scene.launch_dists()
        e_max = self._e_max = energy_bound(self.scene, self.disc)
        w = math.sqrt(2.0 * e_max / min(self.disc.i1, self.disc.i3))
        v = math.sqrt(2.0 * e_max)
        n1 = 1.0 + 1e-9
        high = np.array([e_max, v, v, v, n1, n1, n1, w, w, w, e_max, e_max])
        low = np.array([-1e-9, -v, -v, -v, -n1, -n1, -n1, -w, -w, -w, 0.0, -e_max])
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Discrete(1)
        self._state = None
        self._info: dict = {}

    def _draw(self):
        """One launch from the scene with the env's generator."""
        return self._draw_with(self.np_random)

    def _draw_with(self, rng: np.random.Generator):
        """(launch, state, counters): one launch from the scene with ``rng`` (``draw_launch``);
        the vector env draws its sub-envs' launches through this too."""
        return draw_launch(self.scene, self.disc, self._e_max, rng, self._dists)

    def _obs(self):
        s, p = self._state, self._params
        om = np.array(dk.spin_rates(s, p[3], p[4])[:3])
        e = disc_energy(s, p[3], p[4])
        return np.concatenate([[s[D_Z]], s[4:7], s[D_NX:D_NZ + 1], om,
                               [e, e - locked_energy(s, p)]]).astype(np.float64)

    def _make_info(self, event, outcome):
        s = self._state
        return {"event": _EVENT_LABELS[event], "outcome": outcome, "time": float(s[D_T]),
                "impacts": int(self._counters[C_IMPACTS]), "events": int(self._counters[C_EVENTS]),
                "tilt": float(math.acos(max(-1.0, min(1.0, s[D_NZ])))),
                "undecided": bool(s[D_TRAPPED] == 2.0)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._launch, self._state, self._counters = self._draw()
        self._info = self._make_info(0, None)
        return self._obs(), dict(self._info)

    def step(self, action):
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        if not self.action_space.contains(action):
            raise ValueError(f"action must be 0, got {action!r}")
        s, c = self._state, self._counters
        if self._friction:
            if self._next_event is None:
                self._next_event = _fx_entry(dk.next_event_3d_fx, (s, c, self._params), (1,))
            event = self._next_event(s, c, self._params, 1)
        else:
            event = dk.next_event_3d(s, c, self._params)
        terminated = truncated = False
        reward, outcome = 0.0, None
        if event == FIXED:
            if s[D_TRAPPED] == 2.0:
                truncated, outcome = True, "truncated"
            else:
                code = outcome_3d(s[D_NZ], self.disc.beta)
                terminated = True
                outcome = Outcome(int(code)).label
                reward = 1.0 if code == self._target else 0.0
        elif event == BUDGET or c[C_EVENTS] >= self._max_events:
            truncated, outcome = True, "truncated"
        self._info = self._make_info(event, outcome)
        return self._obs(), reward, terminated, truncated, dict(self._info)

    def __getstate__(self):
        d = self.__dict__.copy()
        d["_next_event"] = None           # a compiled entry point: resolved again on first use
        return d

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._state is None:
            raise RuntimeError("call reset() before render()")
        return frame(self._state, self.disc.beta, self._params[3], self._params[4],
                     self._info.get("event"), self._info.get("outcome"))
