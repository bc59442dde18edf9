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


def assert_vector_matches_single_envs(kwargs, n, seed, steps, vector_env=CoinTossVectorEnv,
                                      single_env=CoinTossEnv):
    """vector_env(n, **kwargs) equals a SyncVectorEnv of n single_env(**kwargs) (SAME_STEP
    autoreset): spaces, reset and every step exactly; returns both envs, still open."""
    vec = vector_env(n, **kwargs)
    ref = SyncVectorEnv([lambda: single_env(**kwargs) for _ in range(n)],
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


def vector_episodes(vec, seed, steps):
    """Every episode that ends in ``steps`` passive steps of ``vec`` after reset(seed=seed), per
    sub-env: (outcome, steps, impacts, slides, liftoffs, final observation bytes, reward)."""
    n = vec.num_envs
    vec.reset(seed=seed)
    length = np.zeros(n, np.int64)
    episodes = [[] for _ in range(n)]
    actions = np.zeros(n, dtype=np.int64)
    for _ in range(steps):
        _, rewards, terminations, truncations, infos = vec.step(actions)
        length += 1
        ended = np.flatnonzero(terminations | truncations)
        if ended.size:
            fi = infos["final_info"]
            assert np.array_equal(infos["_final_info"], terminations | truncations)
            for i in ended:
                episodes[i].append((fi["outcome"][i], int(length[i]), int(fi["impacts"][i]),
                                    int(fi["slides"][i]), int(fi["liftoffs"][i]),
                                    infos["final_obs"][i].tobytes(), float(rewards[i])))
        length[ended] = 0
    return episodes


def assert_episodes_match_single_envs(kwargs, n, seed, steps):
    """Toss for toss: the episodes that CoinTossVectorEnv(n, **kwargs) ends within ``steps``
    steps equal those of n single envs seeded seed, seed + 1, ... (their later episodes
    from reset() without a seed, as the autoreset does): outcome, number of steps (events),
    counters, final observation (bit for bit) and reward. Returns the episodes."""
    episodes = vector_episodes(CoinTossVectorEnv(n, **kwargs), seed, steps)
    for i in range(n):
        env = CoinTossEnv(**kwargs)
        for j, expected in enumerate(episodes[i]):
            rollout = run_episode(env, seed=seed + i if j == 0 else None)
            obs, reward, _, _, info = rollout[-1]
            got = (info["outcome"], len(rollout) - 1, info["impacts"], info["slides"],
                   info["liftoffs"], obs.tobytes(), reward)
            assert got == expected, (i, j)
    return episodes
