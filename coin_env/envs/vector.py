"""``CoinTossVectorEnv``: ``num_envs`` independent ``CoinToss-v0`` tosses, stepped in one call.

It shares ``config.py``'s configuration, launch and observation helpers, so the
single and the vector env cannot drift apart; the batched passive step itself is
``physics.vector.step_batch_fx`` (one ``kernel.next_event`` per sub-env). The design
and the equality argument are in docs/vector-env.md.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..physics import vector as vk
from ..physics.codes import BUDGET, FIXED, LAUNCH, NOT_FIXED, TRUNCATED
from ..physics.jitcache import first_call
from ..physics.params import (CUSP_PAPER, LAW_CONSTANT, N_COUNTERS, S_OMEGA, S_THETA, S_V, S_Z,
                              STOP_ENERGY)
from ..physics.simulate import _fx_entry
from .config import (_EVENT_LABELS, _OUTCOME_LABELS, _RENDER_MODES, _TARGET_CODES, _energy,
                        _episode_launch, _kernel_fn, _make_config, _pre_launch)

_EVENT_ARRAY = np.array(_EVENT_LABELS, dtype=object)                       # by event code
_OUTCOME_ARRAY = np.array([_OUTCOME_LABELS[c] for c in sorted(_OUTCOME_LABELS)], dtype=object)
_PAPER_FLAGS = (STOP_ENERGY, LAW_CONSTANT, 0, CUSP_PAPER)
_DRAWS_AHEAD = 1 << 19  # launches kept ahead in all (4096 sub-envs: 128 each, 16 MB)


def _draws_ahead(n: int) -> int:
    """Launches drawn ahead per sub-env: refills (a Python loop over the used-up rows) come
    once per m episodes of a sub-env, so m is as large as about 16 MB of draws allows."""
    return int(min(256, max(16, _DRAWS_AHEAD // n)))
_SERIAL_BELOW = 2 * vk.CHUNK   # fewer sub-envs than this step in the calling thread


def _int_seeds(seed, n: int) -> list:
    """Per-sub-env seeds as SyncVectorEnv makes them: s + i for an int s."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed must be None, an int or a list of {n} seeds, got {len(seeds)} seeds")
    return [None if s is None else int(s) for s in seeds]


class _LaunchDraws:
    """Each sub-env's next ``m`` launches (Z_d, theta_d, V_d, omega_d), drawn ahead from its
    own generator.

    A single env draws one launch per reset (``_episode_launch``): theta_drop
    (``rng.uniform(lo, hi)`` or ``scene.draw_theta(1, rng)``), then, for a scene whose
    Z_d, V_d or omega_d is a distribution, each of those in turn. When theta_drop is the
    only random quantity, numpy fills an array draw element by element from the same
    stream, so one block ``rng.uniform(lo, hi, m)`` (or ``draw_theta(m, rng)``) holds
    exactly the next m values of m single draws (tests/envs/test_vector_env.py checks it);
    otherwise the m launches are drawn one by one with ``_episode_launch`` itself. The
    compiled step reads row i in order at sub-env i's autoresets. The generator's state
    before each block is kept, so ``rewind`` can put it back where the single env's
    generator would be (block start + the draws used) before a reset draws in Python.
    """

    def __init__(self, cfg, rngs: list, m: int | None = None):
        self._cfg = cfg
        self._rngs = rngs                     # the env's list of generators (shared)
        self.m = _draws_ahead(len(rngs)) if m is None else m
        m = self.m
        self.values = np.zeros((len(rngs), m, 4))        # vk.D_* columns
        self.values[:, :, vk.D_Z] = cfg.z_drop
        self.values[:, :, vk.D_V] = cfg.v_drop
        self.values[:, :, vk.D_OMEGA] = cfg.omega_drop
        self.pos = np.full(len(rngs), m, np.int64)      # m: nothing left (refill before use)
        self._saved = [None] * len(rngs)

    def _draw(self, rng, m: int, out: np.ndarray | None = None) -> None:
        cfg = self._cfg
        if cfg.launch_dists:                  # drawn quantities interleave: one launch at a time
            for j in range(m):
                la = _episode_launch(cfg, rng, None)
                if out is not None:
                    out[j] = (la["z_drop"], la["theta_drop"], la["v_drop"], la["omega_drop"])
            return
        if cfg.theta_scene is not None:
            theta = cfg.theta_scene.draw_theta(m, rng)
        else:
            lo, hi = cfg.theta_range
            theta = np.full(m, lo) if lo == hi else rng.uniform(lo, hi, m)
        if out is not None:
            out[:, vk.D_THETA] = theta

    def fill(self, rows) -> None:
        for i in rows:
            rng = self._rngs[i]
            self._saved[i] = rng.bit_generator.state
            self._draw(rng, self.m, self.values[i])
            self.pos[i] = 0

    def refill(self) -> None:
        """Fill the rows that are used up (the step consumes at most one launch per row)."""
        rows = np.flatnonzero(self.pos >= self.m)
        if rows.size:
            self.fill(rows.tolist())

    def forget(self, i: int) -> None:
        """Drop row i (its generator was replaced by a new seed)."""
        self._saved[i] = None
        self.pos[i] = self.m

    def rewind(self, i: int) -> None:
        """Put generator i where a single env's would be: block start, then the draws used."""
        if self._saved[i] is not None:
            rng = self._rngs[i]
            rng.bit_generator.state = self._saved[i]
            self._draw(rng, int(self.pos[i]))
            self.forget(i)


_INT_KEYS = ("impacts", "slides", "liftoffs")             # table rows I_IMPACTS.. in this order
_LAUNCH_KEYS = ("z_drop", "theta_drop", "v_drop", "omega_drop")   # table rows I_Z0.. in this order
_N_MASKS = 13                     # one per info key: 8 + the 4 launch keys + "launch"


def _vector_info(table: np.ndarray, energy: np.ndarray, outcome: np.ndarray, n: int,
                 rows: np.ndarray | None = None) -> dict:
    """The infos ``VectorEnv._add_info`` builds sub-env by sub-env, at once from an info table.

    ``table`` is (N_INFO, k) (``physics.vector.I_*`` rows), ``energy`` and ``outcome``
    (labels or None, object) are (k,): for every sub-env (rows None, k = n) or for the
    sub-envs ``rows``; the others hold ``_add_info``'s defaults (0, 0.0, None) under a False
    mask. The dtypes are ``_add_info``'s for the single env's values (int -> int64, float ->
    float64, str/None -> object). Arrays of one dtype are rows of one block (few allocations).
    """
    events = _EVENT_ARRAY[table[vk.I_EVENT].astype(np.intp)]
    counts = table[vk.I_IMPACTS:vk.I_LIFTOFFS + 1]
    if rows is None:            # table is the step's own, new every step: no copy needed
        floats = table
        ints = counts.astype(np.int64)
        e = energy.copy()       # a column of the observations returned beside it
        masks = np.ones((_N_MASKS, n), np.bool_)
    else:
        floats = np.zeros((vk.N_INFO, n))
        floats[:, rows] = table
        ints = np.zeros((3, n), np.int64)
        ints[:, rows] = counts
        e = np.zeros(n)
        e[rows] = energy
        outcome, labels = np.empty(n, dtype=object), outcome     # numpy fills object arrays with None
        outcome[rows] = labels
        events, labels = np.empty(n, dtype=object), events
        events[rows] = labels
        masks = np.zeros((_N_MASKS, n), np.bool_)
        masks[:, rows] = True
    m = iter(masks)
    info = {"outcome": outcome, "_outcome": next(m), "event": events, "_event": next(m),
            "time": floats[vk.I_TIME], "_time": next(m), "energy": e, "_energy": next(m)}
    for key, row in zip(_INT_KEYS, ints):
        info[key], info["_" + key] = row, next(m)
    info["theta"], info["_theta"] = floats[vk.I_THETA], next(m)
    launch = {}
    for j, key in enumerate(_LAUNCH_KEYS):
        launch[key], launch["_" + key] = floats[vk.I_Z0 + j], next(m)
    info["launch"], info["_launch"] = launch, next(m)
    return info


def _object_rows(a: np.ndarray, rows: np.ndarray, n: int) -> np.ndarray:
    """An (n,) object array holding row j of ``a`` (a view) at index rows[j], None elsewhere
    (Gymnasium's ``final_obs``)."""
    out = np.empty(n, dtype=object)                 # numpy fills object arrays with None
    if len(rows) < 16:                              # np.fromiter's set-up costs more here
        for i, row in zip(rows.tolist(), a):
            out[i] = row
    else:
        out[rows] = np.fromiter(a, dtype=object, count=len(rows))
    return out


class CoinTossVectorEnv(VectorEnv):
    """``num_envs`` independent ``CoinToss-v0`` tosses (same arguments as ``CoinTossEnv``).

    control=None (passive): one ``step`` advances every sub-env by one event in one
    compiled call, ``physics.vector.step_batch_fx`` (threads over chunks of sub-envs;
    in the calling thread below 128 sub-envs): ``kernel.next_event`` on each row of an
    (n, n_state) state array, the ended episodes restarted in the same call, and the
    observations and info values written into arrays there. control="launch": one
    ``step`` runs every sub-env's toss in one call of the parallel ``kernel.toss_batch``.

    Autoreset is ``AutoresetMode.SAME_STEP`` (Gymnasium 1.x), the only mode built: a
    sub-env whose episode ends returns its reset observation at once, with
    ``infos["final_obs"]`` and ``infos["final_info"]`` holding the terminal ones; the
    top-level infos of such a sub-env are its reset infos. Infos follow Gymnasium's
    vector layout (arrays with ``_key`` masks), built from arrays without a loop over
    the sub-envs (``final_obs``, an object array of rows, loops over the ended ones).

    ``reset(seed=s)`` seeds sub-env i with s + i, as ``SyncVectorEnv`` does; each
    sub-env keeps its own generator, and its autoreset launches are drawn ahead from it
    in blocks (``_LaunchDraws``), so every episode equals that of a single env seeded
    alike, toss for toss and bit for bit. ``reset(options=...)`` applies the options
    to every sub-env's next episode (``reset`` draws in a Python loop: it is rare).
    ``scene`` works as for ``CoinTossEnv``: the compiled step is specialised on its flags
    (``toss_batch_fx`` for the launch step).
    """

    metadata = {"render_modes": list(_RENDER_MODES), "render_fps": 30,
                "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int, beta: float | None = None, gamma: float | None = None,
                 k: float | None = None, z_drop: float | None = None, theta_drop=None,
                 v_drop: float | None = None, omega_drop: float | None = None,
                 max_events: int | None = None, render_mode: str | None = None,
                 control: str | None = None, target: str = "edge", theta_bounds=(0.0, math.pi),
                 omega_bounds=None, v_bounds=None, scene=None):
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or int(num_envs) < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self._cfg = _make_config(beta, gamma, k, z_drop, theta_drop, v_drop, omega_drop, max_events,
                                 render_mode, control, target, theta_bounds, omega_bounds, v_bounds,
                                 scene)
        self.scene = self._cfg.scene
        self._fx = None                     # compiled step entry point and flags, on first use
        self.render_mode = render_mode
        self.autoreset_mode = AutoresetMode.SAME_STEP
        self.single_observation_space = self._cfg.observation_space()
        self.single_action_space = self._cfg.action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._params = self._cfg.params
        self._k2 = self._cfg.k2
        self._beta = self._cfg.coin.beta
        self._max_events = self._cfg.numerics.max_events
        self._target = _TARGET_CODES[target]
        self._action_low, self._action_high = self._cfg.action_bounds()
        self._rngs = [None] * self.num_envs
        self._draws = _LaunchDraws(self._cfg, self._rngs)
        self._states = None                 # (n, n_state), the kernel states
        self._counters = None               # (n, N_COUNTERS)
        self._launches = None               # (n, 4): each episode's launch (vk.D_* columns)
        self._obs = None                    # the last observations and info table (render)
        self._table = None
        self._viewer = None

    # -- helpers --
    def _pre_launch_batch(self, launch: dict):
        """Observations and info table of every sub-env held before its launch (control="launch")."""
        n = self.num_envs
        obs0, info0 = _pre_launch(launch, self._k2)
        self._launches = np.tile([launch["z_drop"], launch["theta_drop"], launch["v_drop"],
                                  launch["omega_drop"]], (n, 1))
        table = np.zeros((vk.N_INFO, n))
        table[vk.I_EVENT] = LAUNCH
        table[vk.I_Z0:] = self._launches.T
        return np.tile(obs0, (n, 1)), table

    def _stepper(self):
        """The compiled step for this env's flags (resolved once; not pickled)."""
        if self._fx is None:
            flags = self._cfg.flags if self._cfg.flags is not None else _PAPER_FLAGS
            n = self.num_envs
            fn = vk.step_serial_fx if n < _SERIAL_BELOW else vk.step_batch_fx
            args = (self._states, self._counters, self._params, self._max_events,
                    self._launches, self._draws.values, self._draws.pos, np.empty((n, vk.N_OBS)),
                    np.empty((vk.N_INFO, n)), np.empty((n, vk.N_OBS)), np.empty((vk.N_INFO, n)),
                    np.empty(n, np.int8))
            self._fx = _fx_entry(fn, args, flags), flags
        return self._fx

    # -- Gymnasium API --
    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        n = self.num_envs
        passive = self._cfg.control is None
        for i, s in enumerate(_int_seeds(seed, n)):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
                self._draws.forget(i)
            elif passive:
                self._draws.rewind(i)
        self._states = np.zeros((n, self._cfg.n_state))
        self._counters = np.zeros((n, N_COUNTERS), np.int64)
        if passive:
            launches = [_episode_launch(self._cfg, rng, options) for rng in self._rngs]
            self._launches = np.array([[la["z_drop"], la["theta_drop"], la["v_drop"], la["omega_drop"]]
                                       for la in launches])
            self._draws.fill(range(n))
            obs, table = np.empty((n, vk.N_OBS)), np.empty((vk.N_INFO, n))
            first_call("vector.start_batch", vk.start_batch, self._states, self._counters,
                       self._launches, obs, table, self._k2)
        else:
            # no random draw before a launch: every sub-env gets the same validated launch
            obs, table = self._pre_launch_batch(_episode_launch(self._cfg, self._rngs[0], options))
        self._obs, self._table = obs, table
        infos = _vector_info(table, obs[:, 5], np.empty(n, dtype=object), n)
        if self.render_mode == "human":
            self.render()
        return obs, infos

    def step(self, actions):
        if self._states is None:
            raise RuntimeError("call reset() before step()")
        if self._cfg.control == "launch":
            return self._step_launch(actions)
        n = self.num_envs
        obs, table = np.empty((n, vk.N_OBS)), np.empty((vk.N_INFO, n))
        final_obs, final_table = np.empty((n, vk.N_OBS)), np.empty((vk.N_INFO, n))
        codes = np.empty(n, np.int8)
        step, flags = self._stepper()
        step(self._states, self._counters, self._params, self._max_events,
             self._launches, self._draws.values, self._draws.pos, obs, table, final_obs,
             final_table, codes, *flags)
        ended = codes != NOT_FIXED
        truncations = codes == TRUNCATED
        terminations = ended & ~truncations
        rewards = (codes == self._target).astype(np.float64)
        infos = {}
        rows = np.flatnonzero(ended)
        if rows.size:
            self._draws.refill()            # only restarts use draws
            fobs = final_obs[rows]
            infos["final_obs"] = _object_rows(fobs, rows, n)
            infos["_final_obs"] = ended.copy()
            infos["final_info"] = _vector_info(final_table[:, rows], fobs[:, 5],
                                               _OUTCOME_ARRAY[codes[rows]], n, rows)
            infos["_final_info"] = ended.copy()
        infos.update(_vector_info(table, obs[:, 5], np.empty(n, dtype=object), n))
        self._obs, self._table = obs, table
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _step_launch(self, actions):
        n = self.num_envs
        a = np.asarray(actions, dtype=np.float64).reshape(n, -1)
        if a.shape[1] != self._action_low.shape[0] or not np.all(np.isfinite(a)):
            raise ValueError(f"actions must be a finite ({n}, {self._action_low.shape[0]}) array")
        a = np.clip(a, self._action_low, self._action_high)
        z = self._launches[:, vk.D_Z].copy()
        v = self._launches[:, vk.D_V].copy()
        om = self._launches[:, vk.D_OMEGA].copy()
        theta = np.ascontiguousarray(a[:, 0])
        i = 1
        if self._cfg.omega_bounds is not None:
            om = np.ascontiguousarray(a[:, i])
            i += 1
        if self._cfg.v_bounds is not None:
            v = np.ascontiguousarray(a[:, i])
        if self._fx is None:
            self._fx = _kernel_fn(self._cfg, "toss_batch")
        toss_batch, flags = self._fx
        codes, counts, final = toss_batch(z, v, theta, om, self._params, self._max_events, *flags)
        # final columns t, Z, V, theta (unwrapped), omega sit at the state indices S_Z, S_V, S_OMEGA
        cols = final.T
        e = _energy(cols, self._k2)
        final_obs = np.column_stack((cols[S_Z], cols[S_V], np.cos(cols[S_THETA]), np.sin(cols[S_THETA]),
                                     cols[S_OMEGA], e))
        truncations = codes == TRUNCATED
        terminations = ~truncations
        rewards = (codes == self._target).astype(np.float64)
        table = np.empty((vk.N_INFO, n))
        table[vk.I_TIME] = final[:, 0]
        table[vk.I_THETA] = final[:, 3]
        table[vk.I_IMPACTS:vk.I_LIFTOFFS + 1] = counts[:, :3].T
        table[vk.I_EVENT] = np.where(truncations, BUDGET, FIXED)
        table[vk.I_Z0], table[vk.I_THETA0], table[vk.I_V0], table[vk.I_OMEGA0] = z, theta, v, om
        everyone = np.ones(n, dtype=np.bool_)
        infos = {"final_obs": _object_rows(final_obs, np.arange(n), n), "_final_obs": everyone,
                 "final_info": _vector_info(table, e, _OUTCOME_ARRAY[codes], n),
                 "_final_info": everyone.copy()}
        # SAME_STEP autoreset: every one-step episode has ended, so every sub-env resets now
        obs, self._table = self._pre_launch_batch(_episode_launch(self._cfg, None, None))
        self._obs = obs
        infos.update(_vector_info(self._table, obs[:, 5], np.empty(n, dtype=object), n))
        if self.render_mode == "human":
            self.render()
        return obs.copy(), rewards, terminations, truncations, infos

    def _frame(self, i: int):
        from ..render import draw_frame
        t = self._table
        if self._cfg.control == "launch":
            z, theta = float(self._launches[i, vk.D_Z]), 0.0
        else:
            z, theta = float(self._states[i, S_Z]), float(t[vk.I_THETA, i])
        # the top-level info of a sub-env is that of a running or a just restarted toss:
        # its outcome is not yet known
        return draw_frame(z, theta, self._beta, t=float(t[vk.I_TIME, i]), energy=float(self._obs[i, 5]),
                          event=_EVENT_LABELS[int(t[vk.I_EVENT, i])], outcome=None)

    def render(self):
        """rgb_array: a tuple of every sub-env's frame; human: sub-env 0 in a window."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._states is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "rgb_array":
            return tuple(self._frame(i) for i in range(self.num_envs))
        from ..render import HumanViewer
        if self._viewer is None:
            self._viewer = HumanViewer(self.metadata["render_fps"])
        self._viewer.show(self._frame(0))
        return None

    def close_extras(self, **kwargs):
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self):
        d = self.__dict__.copy()
        d["_viewer"] = None
        d["_fx"] = None
        return d
