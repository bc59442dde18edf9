"""``CoinToss3DVectorEnv``: ``num_envs`` independent ``CoinToss3D-v0`` tosses, stepped in one call.

The 3D disc's counterpart of ``envs/vector.py`` (whose seeding and draws-ahead helpers it
reuses). Its configuration, spaces, launch drawing and render are those of one
``CoinToss3DEnv`` built from the same arguments (``self._env``, never stepped), so the
single and the vector env cannot drift apart; the batched step is
``physics.disc_vector.step_batch_3d`` (one ``disc_kernel.next_event_3d`` per sub-env).
The design and the equality argument are in docs/vector-env.md ("The 3D disc").
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..physics import disc_vector as dv
from ..physics.codes import NOT_FIXED, TRUNCATED
from ..physics.disc_params import N_DCOUNTERS, N_DSTATE
from ..physics.jitcache import first_call
from ..scene3d import assemble_launches, launch_variates
from .coin_toss_3d import _EVENT_LABELS, CoinToss3DEnv, frame
from .vector import _LaunchDraws, _int_seeds, _object_rows

_EVENT_ARRAY = np.array(_EVENT_LABELS, dtype=object)                 # by event code
_OUTCOME_ARRAY = np.array(["heads", "tails", "edge", "truncated"], dtype=object)   # by outcome code
_SERIAL_BELOW = 2 * dv.CHUNK   # fewer sub-envs than this step in the calling thread
_STEPS = {True: ("disc_vector.step_serial_3d", dv.step_serial_3d),
          False: ("disc_vector.step_batch_3d", dv.step_batch_3d)}
_DRAWS_AHEAD = 2               # launches drawn ahead per sub-env (see _LaunchDraws3D)


def _launch_row(launch) -> tuple:
    """A ``Launch3D`` as a row of ``disc_vector.L_*`` columns (init_state_3d's arguments)."""
    return (launch.z, *launch.v, *launch.n, *launch.omega)


class _LaunchDraws3D(_LaunchDraws):
    """Each sub-env's next ``m`` launches (``disc_vector.L_*`` columns), drawn ahead from its own
    generator exactly as the single env draws them one reset after the other.

    A 3D launch interleaves several laws (theta_d, the tilt, the angular-velocity spread,
    launch laws of Z_d, V_d, omega_d), so a block of m values per law would not be the next
    m single-env launches. ``fill`` therefore draws each launch's random numbers in turn
    (``scene3d.launch_variates``, the single env's order), and then turns the random
    numbers of all the rows being filled into launches in one vectorised pass
    (``scene3d.assemble_launches``, ``Launch3D``'s normalisation of n, the energy check
    ``disc_vector.launch_energies``): the same element-wise float operations as the single
    env's ``draw_launch`` on each launch. A row with a launch beyond the energy bound (which
    the single env redraws; 10 sd out, so practically never) is drawn again from its saved
    generator state by the single env's ``draw_launch`` itself (``_draw``), as is every
    ``rewind``. ``refill``, ``forget`` and ``rewind`` are the 2D class's: the generator state
    before each block is kept, so a reset without a seed puts it back where the single
    env's generator would be. m is small: a reset draws m per sub-env beside its own launch.
    """

    def __init__(self, env: CoinToss3DEnv, rngs: list, m: int = _DRAWS_AHEAD):
        self._env = env
        self._rngs = rngs                     # the vector env's list of generators (shared)
        self.m = int(m)
        self.values = np.zeros((len(rngs), self.m, dv.N_LAUNCH))
        self.pos = np.full(len(rngs), self.m, np.int64)     # m: nothing left (refill before use)
        self._saved = [None] * len(rngs)

    def fill(self, rows) -> None:
        env, m = self._env, self.m
        rows = list(rows)
        if not rows:
            return
        parts = []
        for i in rows:
            rng = self._rngs[i]
            self._saved[i] = rng.bit_generator.state
            parts.extend(launch_variates(env.scene, rng, env._dists) for _ in range(m))
            self.pos[i] = 0
        z, v, n, om = assemble_launches(env.scene, parts)
        n = n / np.sqrt(n[:, 0] * n[:, 0] + n[:, 1] * n[:, 1] + n[:, 2] * n[:, 2])[:, None]   # as Launch3D
        block = np.ascontiguousarray(np.column_stack((z, v, n, om)))
        ok = (dv.launch_energies(block, env._params) <= env._e_max).reshape(len(rows), m).all(axis=1)
        self.values[rows] = block.reshape(len(rows), m, dv.N_LAUNCH)
        for r in np.flatnonzero(~ok).tolist():          # a redraw: the single env's own loop
            i = rows[r]
            rng = self._rngs[i]
            rng.bit_generator.state = self._saved[i]
            self._draw(rng, m, self.values[i])

    def _draw(self, rng, m: int, out: np.ndarray | None = None) -> None:
        env = self._env
        for j in range(m):
            launch, _, _ = env._draw_with(rng)
            if out is not None:
                out[j] = _launch_row(launch)


def _vector_info(table: np.ndarray, outcome: np.ndarray, n: int, rows: np.ndarray | None = None) -> dict:
    """The infos ``VectorEnv._add_info`` builds sub-env by sub-env from ``CoinToss3DEnv``'s info
    dicts, at once from an info table.

    ``table`` is (N_INFO, k) (``disc_vector.I_*`` rows) and ``outcome`` (labels or None,
    object) (k,): for every sub-env (rows None, k = n) or for the sub-envs ``rows``; the
    others hold ``_add_info``'s defaults (None, 0.0, 0, False) under a False mask. dtypes as
    ``_add_info`` makes them: str/None -> object, float -> float64, int -> int64, bool -> bool.
    """
    events = _EVENT_ARRAY[table[dv.I_EVENT].astype(np.intp)]
    if rows is None:
        floats = table
        masks = np.ones((7, n), np.bool_)
    else:
        floats = np.zeros((dv.N_INFO, n))
        floats[:, rows] = table
        outcome, labels = np.full(n, None, dtype=object), outcome
        outcome[rows] = labels
        events, labels = np.full(n, None, dtype=object), events
        events[rows] = labels
        masks = np.zeros((7, n), np.bool_)
        masks[:, rows] = True
    ints = floats[dv.I_IMPACTS:dv.I_EVENTS + 1].astype(np.int64)
    m = iter(masks)
    # the single env's key order: event, outcome, time, impacts, events, tilt, undecided
    return {"event": events, "_event": next(m), "outcome": outcome, "_outcome": next(m),
            "time": floats[dv.I_TIME], "_time": next(m), "impacts": ints[0], "_impacts": next(m),
            "events": ints[1], "_events": next(m), "tilt": floats[dv.I_TILT], "_tilt": next(m),
            "undecided": floats[dv.I_UNDECIDED] != 0.0, "_undecided": next(m)}


class CoinToss3DVectorEnv(VectorEnv):
    """``num_envs`` independent ``CoinToss3D-v0`` tosses (same arguments as ``CoinToss3DEnv``).

    One ``step`` advances every sub-env by one event in one compiled call,
    ``physics.disc_vector.step_batch_3d`` (threads over chunks of sub-envs; in the calling
    thread below 128 sub-envs): ``next_event_3d`` on each row of an (n, N_DSTATE) state
    array, the ended episodes restarted in the same call from launches drawn ahead, and the
    observations and info values written into arrays there.

    Autoreset is ``AutoresetMode.SAME_STEP``, the only mode built: a sub-env whose episode
    ends returns its reset observation at once, with ``infos["final_obs"]`` and
    ``infos["final_info"]`` holding the terminal ones. Infos follow Gymnasium's vector
    layout (arrays with ``_key`` masks), built without a loop over the sub-envs
    (``final_obs``, an object array of rows, loops over the ended ones).

    ``reset(seed=s)`` seeds sub-env i with s + i, as ``SyncVectorEnv`` does; each sub-env
    keeps its own generator and draws its launches with the single env's ``draw_launch``,
    so every episode equals that of a single env seeded alike, bit for bit. ``reset``
    takes no options (as ``CoinToss3DEnv``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30, "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int, scene: Any = "nickel-3d", target: str = "edge",
                 render_mode: str | None = None):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self._env = env = CoinToss3DEnv(scene, target, render_mode)    # the configuration
        self.scene = env.scene
        self.render_mode = render_mode
        self.autoreset_mode = AutoresetMode.SAME_STEP
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs = [None] * self.num_envs
        self._draws = _LaunchDraws3D(env, self._rngs)
        self._states = None                 # (n, N_DSTATE), the kernel states
        self._counters = None               # (n, N_DCOUNTERS)
        self._table = None                  # the last info table (render)

    def reset(self, *, seed=None, options: dict[str, Any] | None = None):
        if options:
            raise ValueError(f"CoinToss3D-v0 takes no reset options, got {options!r}")
        n, env = self.num_envs, self._env
        for i, s in enumerate(_int_seeds(seed, n)):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
                self._draws.forget(i)
            else:
                self._draws.rewind(i)
        launches = np.array([_launch_row(env._draw_with(rng)[0]) for rng in self._rngs]).reshape(n, dv.N_LAUNCH)
        self._draws.fill(range(n))
        self._states = np.zeros((n, N_DSTATE))
        self._counters = np.zeros((n, N_DCOUNTERS), np.int64)
        obs, table = np.empty((n, dv.N_OBS)), np.empty((dv.N_INFO, n))
        first_call("disc_vector.start_batch_3d", dv.start_batch_3d, self._states, self._counters,
                   launches, env._params, obs, table)
        self._table = table
        return obs, _vector_info(table, np.full(n, None, dtype=object), n)

    def step(self, actions):
        if self._states is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions)
        if a.shape != (self.num_envs,) or a.any():
            raise ValueError(f"actions must be {self.num_envs} zeros (Discrete(1) per sub-env), got {actions!r}")
        n = self.num_envs
        obs, table = np.empty((n, dv.N_OBS)), np.empty((dv.N_INFO, n))
        final_obs, final_table = np.empty((n, dv.N_OBS)), np.empty((dv.N_INFO, n))
        codes = np.empty(n, np.int8)
        key, step = _STEPS[n < _SERIAL_BELOW]
        first_call(key, step, self._states, self._counters, self._env._params, self._env._max_events,
                   self._draws.values, self._draws.pos, obs, table, final_obs, final_table, codes,
                   self._env._friction)
        ended = codes != NOT_FIXED
        truncations = codes == TRUNCATED
        terminations = ended & ~truncations
        rewards = (codes == self._env._target).astype(np.float64)
        infos = {}
        rows = np.flatnonzero(ended)
        if rows.size:
            self._draws.refill()            # only restarts use draws
            infos["final_obs"] = _object_rows(final_obs[rows], rows, n)
            infos["_final_obs"] = ended.copy()
            infos["final_info"] = _vector_info(final_table[:, rows], _OUTCOME_ARRAY[codes[rows]], n, rows)
            infos["_final_info"] = ended.copy()
        infos.update(_vector_info(table, np.full(n, None, dtype=object), n))
        self._table = table
        return obs, rewards, terminations, truncations, infos

    def render(self):
        """rgb_array: a tuple of every sub-env's frame (the single env's side view)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._states is None:
            raise RuntimeError("call reset() before render()")
        p, t = self._env._params, self._table
        # the top-level info of a sub-env is that of a running or a just restarted toss:
        # its outcome is not yet known
        return tuple(frame(self._states[i], self._env.disc.beta, p[3], p[4],
                           _EVENT_LABELS[int(t[dv.I_EVENT, i])], None) for i in range(self.num_envs))
