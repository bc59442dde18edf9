"""The Gymnasium environment ``CoinToss-v0`` over the Murray-Teare coin kernel.

Units are the paper's (Sec. II): g = 1, m = 1, half-diagonal of the coin's
cross-section = 1; theta = 0 lies flat heads-up, pi/2 stands on edge, pi tails-up.

The env never integrates anything itself: a passive step is one call of
``kernel.next_event``, a launch-control step one ``kernel.toss``, and the vector
env's launch step one ``kernel.toss_batch`` over all sub-environments.

With a ``scene`` (``coin_env.scenes``) the same functions run specialised on the
scene's effect flags: ``next_event``, ``toss_fx`` and the batch compiled for the
literal flags (``physics.jitcache.literal_entry``, which ``toss_batch_fx`` calls), the
entry points that ``run_batch_fx`` and ``trajectory_fx`` use. With every flag 0 that compiled code is
the paper kernel's, so a paper scene reproduces the scene-less env bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
from gymnasium.vector import AutoresetMode

from ..physics import kernel
from ..physics.codes import BUDGET, FIXED, TRUNCATED
from ..physics.params import S_THETA, S_Z
from .config import (_EVENT_LABELS, _NO_LOG, _OUTCOME_LABELS, _RENDER_MODES, _TARGET_CODES,  # noqa: F401
                     _episode_launch, _fresh_state, _kernel_fn, _make_config, _out_of_events,
                     _pre_launch, _state_obs_info, check_launch_action, check_passive_action)


class CoinTossEnv(gym.Env):
    r"""A coin dropped onto a floor: heads, tails or edge (Murray & Teare, Phys. Rev. E 48, 2547, 1993).

    ## Description

    The coin is a rigid rectangle in the plane (a cylinder's cross-section) with
    half-diagonal 1 and tip-over angle `beta` (`tan beta` = thickness / diameter).
    It is dropped from height `z_drop` at angle `theta_drop`, falls freely
    (g = 1), bounces off the floor with restitution `gamma`, may slide on a
    corner, cross cusps of the collision line and lift off again, until its
    energy E drops below 1: then it can no longer turn over and the outcome is
    fixed. theta = 0 is flat heads-up, pi/2 on edge, pi tails-up; the coin lands
    on edge if theta mod pi is within `beta` of pi/2. All physics is the compiled
    event kernel of `coin_env.physics`; this class only wraps it.

    Two modes:

    * `control=None` (passive): one step is one event of the kernel (an impact,
      the start of sliding, a cusp, a lift-off), i.e. exactly one call of
      `kernel.next_event`, the function every other path loops over.
    * `control="launch"`: a one-step episode; the action chooses the launch and
      `step` runs the whole toss with `kernel.toss`.

    ```python
    >>> import gymnasium as gym
    >>> import coin_env
    >>> env = gym.make("CoinToss-v0", beta=0.3, gamma=0.4, z_drop=20.0)
    >>> obs, info = env.reset(seed=1)
    >>> obs.shape, obs.dtype.name
    ((6,), 'float64')
    >>> terminated = truncated = False
    >>> while not (terminated or truncated):
    ...     obs, reward, terminated, truncated, info = env.step(0)
    >>> info["outcome"] in ("heads", "tails", "edge")
    True
    >>> env = gym.make("CoinToss-v0", control="launch", target="edge", beta=0.3, z_drop=20.0)
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    >>> terminated, reward in (0.0, 1.0)
    (True, True)
    >>> env = gym.make("CoinToss-v0", scene="keller")       # Keller's first-impact rule
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(0)
    >>> info["event"], info["impacts"], env.step(0)[2]
    ('impact', 1, True)

    ```

    ## Action Space

    * `control=None`: `Discrete(1)`; the only action, 0, lets the toss run on to
      its next event.
    * `control="launch"`: `Box(float64)` of the launch variables
      `[theta_drop, (omega_drop), (v_drop)]`, within `theta_bounds`, `omega_bounds`
      and `v_bounds`; ω and V are present only when their bounds are given.
      An action outside the Box (out of bounds, not finite, the wrong shape, or
      not a real number such as the string "1.0") raises ValueError. The box is in physical
      units, so `check_env` recommends a normalized one; wrap the env in
      `gymnasium.wrappers.RescaleAction(env, -1.0, 1.0)` for that.

    ## Observation Space

    `Box(float64, (6,))`, continuous in theta:

    | Num | Observation                     | Min  | Max |
    |-----|---------------------------------|------|-----|
    | 0   | Z, height of the centre         | 0    | inf |
    | 1   | V, vertical velocity            | -inf | inf |
    | 2   | cos theta                       | -1   | 1   |
    | 3   | sin theta                       | -1   | 1   |
    | 4   | omega, angular velocity         | -inf | inf |
    | 5   | E = Z + V²/2 + k²ω²/2 (eq. 2)  | 0    | inf |

    The Box's actual bounds are finite: E never exceeds the largest launch energy
    (impacts dissipate, sliding conserves E), so 0 < Z <= E, |V| <= sqrt(2E) and
    |omega| <= sqrt(2E)/k. This holds for every scene effect: a power-law
    gamma(v) = min(1, ...) is <= 1; a plastic or simultaneous cusp dissipates; with
    friction E excludes the horizontal kinetic energy Vx²/2, and since E + Vx²/2
    never rises (impacts, slip and glide dissipate, a stick conserves it; on the
    floor up to the integrator's friction_tol per step, well inside the Box's 1e-9
    slack at the default 1e-10) and Vx starts at 0, E stays below the launch
    energy even when friction turns some Vx²/2 back into rotation (E may then rise
    from one event to the next; without friction it never does). Vx is not observed.

    ## Rewards

    1.0 on the terminating step if the outcome equals `target`, else 0.0
    (always 0.0 on truncation).

    ## Starting State

    `control=None`: the launch (`z_drop`, `theta_drop`, `v_drop`, `omega_drop`),
    `theta_drop` drawn from `self.np_random`: uniform on [0, pi) by default, on
    [lo, hi) for a tuple, fixed for a float. `reset(options=...)` may fix any
    of `theta_drop`, `z_drop`, `v_drop`, `omega_drop` for that episode.

    `control="launch"`: the coin not yet launched, held heads-up (theta = 0) at
    `z_drop` with velocities `v_drop`, `omega_drop`:
    `[z_drop, v_drop, 1, 0, omega_drop, E]`; `info["theta"]` and
    `info["launch"]["theta_drop"]` are the placeholder 0.0.

    ## Episode End

    * Termination: the energy is below 1 (event `"fixed"`); the outcome can no
      longer change. A passive episode of n events takes n + 1 steps: the last
      step reports `"fixed"` with the state unchanged. With a scene, its stop
      rule (`rules.stop`, `kernel.is_fixed`) decides instead: `"energy"` is the
      paper's E < 1, `"first-impact"` (Keller) fixes the outcome after the first
      contact event, `"rest"` once E <= E_rest + rest_tol.
    * Truncation: `max_events` events were used with the outcome not yet fixed
      (E still >= 1), or one event search ran out of iterations (event
      `"budget"`); `info["outcome"]` is then `"truncated"`.
    * After either, `step()` raises RuntimeError until `reset()` (a launch
      episode is one step, so every launch step needs its own reset).

    `info` holds `outcome` (`None` until fixed, then `"heads"`, `"tails"`,
    `"edge"` or `"truncated"`), `event` (label of the last event: `"launch"`,
    `"impact"`, `"slide_start"`, `"cusp"`, `"liftoff"`, `"fixed"`, `"budget"`),
    `time` (including sliding time), `energy`, `impacts`, `slides`, `liftoffs`,
    `theta` (unwrapped) and `launch` (a dict of the four launch values).

    ## Arguments

    | Parameter      | Default    | Description |
    |----------------|------------|-------------|
    | `beta`         | 0.04       | tip-over angle in (0, pi/2); 0.04 is about a US nickel (`beta_from_dimensions`) |
    | `gamma`        | 0.4        | coefficient of restitution in [0, 1] |
    | `k`            | 0.5        | radius of gyration, > 0 |
    | `z_drop`       | 10000.0    | drop height; must exceed the lowest corner's depth for every possible theta_drop (> 1 always does) |
    | `theta_drop`   | None       | None: uniform on [0, pi); a float: fixed; (lo, hi): uniform on [lo, hi) |
    | `v_drop`       | 0.0        | launch vertical velocity |
    | `omega_drop`   | 0.0        | launch angular velocity |
    | `max_events`   | 20000      | event budget per toss (then truncated) |
    | `render_mode`  | None       | None, `"rgb_array"` or `"human"` |
    | `control`      | None       | None (one event per step) or `"launch"` (one toss per step) |
    | `target`       | `"edge"`   | rewarded outcome: `"heads"`, `"tails"` or `"edge"` |
    | `theta_bounds` | (0, pi)    | launch control: bounds of theta_drop |
    | `omega_bounds` | None       | launch control: bounds of omega_drop; None keeps it out of the action |
    | `v_bounds`     | None       | launch control: bounds of v_drop; None keeps it out of the action |
    | `scene`        | None       | a preset name, a TOML path, a dict or a `coin_env.scenes.Scene`: supplies beta, gamma (or gamma(v)), k, z_drop, the theta_drop distribution, v_drop, omega_drop, max_events, the numerics and the effects (stop rule, restitution law, Coulomb friction mu, cusp rule) |

    The registered defaults (`gym.make("CoinToss-v0")`) are beta = 0.04, gamma = 0.4,
    k = 0.5, z_drop = 1e4. Invalid arguments raise `ValueError` naming the parameter
    (an unknown scene raises `ValueError` naming it).

    With a `scene`, `beta`, `gamma`, `k`, `z_drop`, `theta_drop`, `v_drop`,
    `omega_drop` and `max_events` default to the scene's fields; any of them given
    explicitly overrides its field (an explicit `gamma` replaces a power law by the
    constant gamma; `theta_drop=(0, pi)` forces the uniform drop over the scene's
    distribution, since None means "the scene's"). The signature's None stands for
    "not given": without a scene the defaults of the table apply, so behaviour is
    unchanged (`CoinToss-v0` registers no kwargs, so `gym.make` passes only what you
    give). A uniform, fixed or range scene distribution is drawn exactly as
    the matching `theta_drop`; a von Mises or normal one with `scene.draw_theta(1, np_random)`.
    A scene law of z_drop, v_drop or omega_drop (`coin_env.launches`) is drawn per episode after
    theta_drop, in that order (the batch stream's order); it must have bounded support (the
    observation bound) and is refused with `control="launch"`.
    `env.scene` is the loaded `Scene` (or None).

    ## Registered Configurations

    One id, `CoinToss-v0`; the scene presets of `coin_env.scenes.PRESETS`
    (`coin_env.scenes.list_presets()` gives their citations) configure it:

    - `gym.make("CoinToss-v0", scene="paper-fig3")`
    - `gym.make("CoinToss-v0", scene="nickel")`
    - `gym.make("CoinToss-v0", scene="pound")`
    - `gym.make("CoinToss-v0", scene="nut-AB")`
    - `gym.make("CoinToss-v0", scene="nut-AB-15cm")`
    - `gym.make("CoinToss-v0", scene="nut-DE")`
    - `gym.make("CoinToss-v0", scene="nut-DE-15cm")`
    - `gym.make("CoinToss-v0", scene="nut-GH")`
    - `gym.make("CoinToss-v0", scene="nut-GH-15cm")`
    - `gym.make("CoinToss-v0", scene="nut-JKL")`
    - `gym.make("CoinToss-v0", scene="nut-JKL-15cm")`
    - `gym.make("CoinToss-v0", scene="die")`
    - `gym.make("CoinToss-v0", scene="keller")`
    - `gym.make("CoinToss-v0", scene="vulovic-prange")`

    `gym.make_vec("CoinToss-v0", num_envs=n, vectorization_mode="vector_entry_point",
    scene=NAME)` gives the vector env of a preset.

    ## Vectorized environment

    `gym.make_vec("CoinToss-v0", num_envs=n, vectorization_mode="vector_entry_point")`
    gives `CoinTossVectorEnv` (same arguments; `coin_env/envs/vector.py`). With
    `control="launch"` one step runs all n tosses in one call of the parallel kernel
    `kernel.toss_batch`; with `control=None` one step advances all n sub-envs by one
    event in one compiled, threaded call (`physics.vector.step_batch_fx`, calling
    `next_event` on each row of the (n, n_state) state array and restarting the
    ended tosses in the same call), with observations, rewards and infos as arrays
    (Gymnasium's `_key` masks). Autoreset is `SAME_STEP`; `reset(seed=s)` seeds
    sub-env i with s + i, and each sub-env keeps its own generator, so the episodes
    equal those of n single envs seeded s, s + 1, ..., toss for toss
    (docs/vector-env.md).

    ## Version History

    * v0: initial version; `scene` added (without it the env is unchanged).
    """

    metadata = {"render_modes": list(_RENDER_MODES), "render_fps": 30,
                "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, beta: float | None = None, gamma: float | None = None, k: float | None = None,
                 z_drop: float | None = None, theta_drop=None, v_drop: float | None = None,
                 omega_drop: float | None = None, max_events: int | None = None,
                 render_mode: str | None = None, control: str | None = None, target: str = "edge",
                 theta_bounds=(0.0, math.pi), omega_bounds=None, v_bounds=None, scene=None):
        self._cfg = _make_config(beta, gamma, k, z_drop, theta_drop, v_drop, omega_drop, max_events,
                                 render_mode, control, target, theta_bounds, omega_bounds, v_bounds,
                                 scene)
        self.scene = self._cfg.scene
        self._fx = None                     # (kernel function, flags), resolved on first use
        self.render_mode = render_mode
        self.observation_space = self._cfg.observation_space()
        self.action_space = self._cfg.action_space()
        self._params = self._cfg.params
        self._k2 = self._cfg.k2
        self._beta = self._cfg.coin.beta
        self._max_events = self._cfg.numerics.max_events
        self._target = _TARGET_CODES[target]
        self._action_low, self._action_high = self._cfg.action_bounds()
        self._action_names = ["theta_drop"] + [n for n, b in (("omega_drop", self._cfg.omega_bounds),
                                                              ("v_drop", self._cfg.v_bounds))
                                               if b is not None]
        self._state = None
        self._counters = None
        self._launch = None
        self._info = None
        self._viewer = None
        self._ended = None                  # "terminated"/"truncated" once the episode ended

    # -- Gymnasium API --
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._launch = _episode_launch(self._cfg, self.np_random, options)
        self._state, self._counters = _fresh_state(self._cfg, self._launch)
        self._ended = None
        if self._cfg.control == "launch":
            obs, info = _pre_launch(self._launch, self._k2)
        else:
            obs, info = _state_obs_info(self._state, self._counters, "launch", None, self._launch,
                                        self._k2)
        self._info = info
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        if self._ended is not None:
            raise RuntimeError(f"the episode has ended ({self._ended}); call reset() before step()")
        if self._cfg.control == "launch":
            return self._step_launch(action)
        check_passive_action(action)
        state, counters = self._state, self._counters
        if self._fx is None:
            self._fx = _kernel_fn(self._cfg, "next_event")
        next_event, flags = self._fx
        event = next_event(state, counters, self._params, *flags)
        outcome = None
        reward = 0.0
        terminated = event == FIXED
        truncated = False
        if terminated:
            code = kernel.outcome(state[S_THETA], self._beta)
            outcome = _OUTCOME_LABELS[code]
            reward = 1.0 if code == self._target else 0.0
        elif event == BUDGET or _out_of_events(self._cfg, state, counters, self._params,
                                               self._max_events):
            # the same rule as kernel.toss: out of events with the outcome not fixed (E >= 1 for
            # the paper's stop rule), or one search out of iterations
            truncated = True
            outcome = "truncated"
        obs, info = _state_obs_info(state, counters, _EVENT_LABELS[event], outcome, self._launch,
                                    self._k2)
        self._info = info
        if terminated or truncated:
            self._ended = "terminated" if terminated else "truncated"
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def _step_launch(self, action):
        a = check_launch_action(action, self._action_low, self._action_high, self._action_names)
        launch = dict(self._launch)
        launch["theta_drop"] = float(a[0])
        i = 1
        if self._cfg.omega_bounds is not None:
            launch["omega_drop"] = float(a[i])
            i += 1
        if self._cfg.v_bounds is not None:
            launch["v_drop"] = float(a[i])
        self._launch = launch
        self._state, self._counters = _fresh_state(self._cfg, launch)
        if self._fx is None:
            self._fx = _kernel_fn(self._cfg, "toss")
        toss, flags = self._fx
        code, _ = toss(self._state, self._counters, self._params, self._max_events, _NO_LOG, *flags)
        truncated = code == TRUNCATED
        reward = 1.0 if code == self._target else 0.0
        obs, info = _state_obs_info(self._state, self._counters, "budget" if truncated else "fixed",
                                    _OUTCOME_LABELS[code], launch, self._k2)
        self._info = info
        self._ended = "truncated" if truncated else "terminated"     # a launch episode is one step
        if self.render_mode == "human":
            self.render()
        return obs, reward, not truncated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._state is None:
            raise RuntimeError("call reset() before render()")
        from ..render import draw_frame
        info = self._info
        if self._cfg.control == "launch" and info["event"] == "launch":
            z, theta = self._launch["z_drop"], 0.0
        else:
            z, theta = float(self._state[S_Z]), info["theta"]
        frame = draw_frame(z, theta, self._beta, t=info["time"], energy=info["energy"],
                           event=info["event"], outcome=info["outcome"])
        if self.render_mode == "rgb_array":
            return frame
        if self._viewer is None:
            from ..render import HumanViewer
            self._viewer = HumanViewer(self.metadata["render_fps"])
        self._viewer.show(frame)
        return None

    def close(self):
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self):
        d = self.__dict__.copy()
        d["_viewer"] = None                 # a window does not pickle; a new one opens on render
        d["_fx"] = None                     # a compiled entry point does not pickle; re-resolved
        return d


from .vector import CoinTossVectorEnv  # noqa: E402,F401  (the import path of the registration)
