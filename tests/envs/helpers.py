"""Shared checks of the env tests."""

import numpy as np
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from coin_env.envs import CoinTossEnv, CoinTossVectorEnv
from coin_env.physics import Outcome


def labels(codes):
    """Outcome labels of kernel outcome codes."""
    return [Outcome(int(c)).label for c in codes]


def run_episode(env, seed=None, options=None, action=0):
    """[(obs, info), (obs, reward, terminated, truncated, info), ...] of one episode."""
    obs, info = env.reset(seed=seed, options=options)
    rollout = [(obs, info)]
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(action)
        rollout.append((obs, reward, terminated, truncated, info))
    return rollout


def assert_vector_matches_single_envs(kwargs, n, seed, steps):
    """CoinTossVectorEnv(n, **kwargs) equals a SyncVectorEnv of n single envs (SAME_STEP
    autoreset): spaces, reset and every step exactly; returns both envs, still open."""
    vec = CoinTossVectorEnv(n, **kwargs)
    ref = SyncVectorEnv([lambda: CoinTossEnv(**kwargs) for _ in range(n)],
                        autoreset_mode=AutoresetMode.SAME_STEP)
    assert vec.single_observation_space == ref.single_observation_space
    assert vec.single_action_space == ref.single_action_space
    assert data_equivalence(vec.reset(seed=seed), ref.reset(seed=seed), exact=True)
    vec.action_space.seed(3)
    ended = 0
    for _ in range(steps):
        actions = vec.action_space.sample()
        out_vec, out_ref = vec.step(actions), ref.step(actions)
        assert data_equivalence(out_vec, out_ref, exact=True)
        ended += int(np.sum(out_vec[2] | out_vec[3]))
    assert ended >= n                                  # autoresets were compared too
    return vec, ref
