"""The batched 3D vector env (``physics.disc_vector.step_batch_3d``): toss-for-toss, bit-for-bit
equality with N single ``CoinToss3D-v0`` envs at N >= 1024, Gymnasium's vector conventions,
the env checks that apply to a vector env, bad input, gym.make_vec."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence
from gymnasium.vector import AutoresetMode

import coin_env  # noqa: F401  (registers CoinToss3D-v0)
from coin_env.envs.coin_toss_3d import CoinToss3DEnv
from coin_env.envs.vector_3d import CoinToss3DVectorEnv, _LaunchDraws3D, _launch_row
from coin_env.physics import Outcome
from coin_env.physics import disc_vector as dv

from .helpers import assert_vector_matches_single_envs

# launch laws in 3D (docs/vector-env.md): Z_d, V_d and omega_d drawn per episode after the axis
LAWS = {"scene": {"body": {"beta": 0.2}, "floor": {"gamma": 0.5},
                  "launch": {"z_drop": {"dist": "uniform", "lo": 4.0, "hi": 8.0},
                             "v_drop": {"dist": "normal", "mean": -0.5, "sd": 0.3},
                             "omega_drop": {"dist": "truncnormal", "mean": 0.0, "sd": 1.0, "lo": -2.0, "hi": 2.0}},
                  "disc": {"orientation": "tilt", "tilt": 0.1, "omega_sd": 0.1},
                  "rules": {"max_events": 12}}}        # truncations too


def _matches(kwargs, n, seed, steps):
    return assert_vector_matches_single_envs(kwargs, n, seed, steps, vector_env=CoinToss3DVectorEnv,
                                             single_env=CoinToss3DEnv)


def test_make_vec_with_the_vector_entry_point():
    assert gym.spec("CoinToss3D-v0").vector_entry_point == "coin_env.envs.vector_3d:CoinToss3DVectorEnv"
    vec = gym.make_vec("CoinToss3D-v0", num_envs=3, vectorization_mode="vector_entry_point", scene="pound-3d")
    assert isinstance(vec, CoinToss3DVectorEnv) and vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    ref = gym.make_vec("CoinToss3D-v0", num_envs=3, vectorization_mode="sync", scene="pound-3d",
                       vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP})
    assert data_equivalence(vec.reset(seed=1), ref.reset(seed=1), exact=True)
    actions = np.zeros(3, dtype=np.int64)
    for _ in range(40):
        assert data_equivalence(vec.step(actions), ref.step(actions), exact=True)
    vec.close()
    ref.close()


@pytest.mark.parametrize("scene, steps", [("nickel-3d", 200), ("nickel-3d-sphere", 200), ("nickel-3d-plane", 120),
                                          ("nut-GH-15cm-3d-mu", 60)],
                         ids=["tilt", "sphere", "plane", "friction"])
def test_equals_single_envs_exactly_at_n_1024(scene, steps):
    # every output of every step and every info array (final_obs / final_info included),
    # bit for bit, against a SyncVectorEnv of 1024 single envs seeded 5, 6, ...
    vec, ref = _matches({"scene": scene}, 1024, 5, steps)
    vec.close()
    ref.close()


def test_equals_single_envs_exactly_with_launch_laws():
    vec, ref = _matches(LAWS, 160, 2, steps=60)          # threaded path (>= 128 sub-envs)
    z = vec._draws.values[:, :, dv.L_Z].ravel()
    assert np.all((z >= 4.0) & (z < 8.0)) and np.unique(z).size == z.size    # Z_d drawn, in its law
    vec.close()
    ref.close()


def test_one_sub_env():
    vec, ref = _matches({"scene": "pound-3d"}, 1, 0, steps=300)
    vec.close()
    ref.close()


@pytest.mark.parametrize("e_max", [None, 6.5], ids=["bound", "redraws"])
def test_draws_ahead_are_the_next_single_env_launches_and_rewind(e_max):
    # the vectorised fill equals the single env's launch-by-launch draw_launch; with the energy
    # bound lowered to 6.5 (Z_d ~ U[4, 8]) about half the launches are redrawn, which the
    # fill hands back to the single env's own loop for the rows concerned
    env = CoinToss3DEnv(**LAWS)
    if e_max is not None:
        env._e_max = e_max
    rngs = [np.random.default_rng(5 + i) for i in range(3)]
    draws = _LaunchDraws3D(env, rngs, m=6)
    draws.fill([0, 1, 2])
    for i in range(3):
        env.np_random = ref = np.random.default_rng(5 + i)       # the single env's draws
        assert draws.values[i].tolist() == [list(_launch_row(env._draw()[0])) for _ in range(6)]
        assert rngs[i].bit_generator.state == ref.bit_generator.state
    if e_max is not None:
        assert np.all(draws.values[:, :, dv.L_Z] < 6.5)
    draws.pos[0] = 2
    draws.rewind(0)
    env.np_random = ref = np.random.default_rng(5)
    env._draw()
    env._draw()
    assert rngs[0].bit_generator.state == ref.bit_generator.state


def test_reset_without_seed_continues_the_streams():
    vec, ref = _matches({"scene": "nut-GH-15cm-3d"}, 4, 21, steps=40)
    assert data_equivalence(vec.reset(), ref.reset(), exact=True)
    actions = np.zeros(4, dtype=np.int64)
    for _ in range(20):
        assert data_equivalence(vec.step(actions), ref.step(actions), exact=True)
    vec.close()
    ref.close()


def test_pickled_vector_env_continues_identically():
    vec = CoinToss3DVectorEnv(150, scene="nut-GH-15cm-3d")
    vec.reset(seed=9)
    actions = np.zeros(150, dtype=np.int64)
    for _ in range(5):
        vec.step(actions)
    clone = pickle.loads(pickle.dumps(vec))
    for _ in range(25):                # past autoresets and refills of the draws ahead
        assert data_equivalence(vec.step(actions), clone.step(actions), exact=True)
    assert data_equivalence(vec.reset(), clone.reset(), exact=True)


def test_vector_env_checks():
    """What check_env checks for a single env, for the vector env (gymnasium has no vector checker)."""
    check_env(CoinToss3DEnv(**LAWS), skip_render_check=True)      # the single env, launch laws on
    n = 130
    a, b = CoinToss3DVectorEnv(n, **LAWS), CoinToss3DVectorEnv(n, **LAWS)
    ra, rb = a.reset(seed=4), b.reset(seed=4)
    assert data_equivalence(ra, rb, exact=True)
    assert a.observation_space.contains(ra[0]) and ra[0].dtype == np.float64 and ra[0].shape == (n, 12)
    assert not data_equivalence(a.reset(seed=5)[0], rb[0])
    a.reset(seed=4)
    actions = np.zeros(n, dtype=np.int64)
    previous = None
    seen = set()
    for _ in range(30):
        out_a, out_b = a.step(actions), b.step(actions)
        assert data_equivalence(out_a, out_b, exact=True)
        obs, rewards, terminations, truncations, infos = out_a
        assert a.observation_space.contains(obs)
        assert rewards.dtype == np.float64 and terminations.dtype == truncations.dtype == np.bool_
        assert rewards.shape == terminations.shape == (n,)
        assert infos["impacts"].dtype == infos["events"].dtype == np.int64 and infos["undecided"].dtype == np.bool_
        assert np.all(infos["_event"]) and infos["tilt"].dtype == np.float64
        seen.update(infos["final_info"]["outcome"][terminations | truncations] if "final_info" in infos else ())
        if "final_obs" in infos:
            ended = terminations | truncations
            assert np.array_equal(infos["_final_obs"], ended)
            assert all(a.single_observation_space.contains(o) for o in infos["final_obs"][ended])
        if previous is not None:
            kept = previous[0].copy()
            assert not np.shares_memory(obs, previous[0]) and np.array_equal(previous[0], kept)
        previous = out_a
    assert {"heads", "tails", "truncated"} <= seen
    a.reset(seed=0)
    assert not a.step(actions)[3].any()          # the first step of a fresh drop is never truncated
    a.close()
    b.close()


def test_render_gives_every_sub_envs_frame():
    vec = CoinToss3DVectorEnv(3, scene="pound-3d", render_mode="rgb_array")
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 3 and all(f.ndim == 3 and f.dtype == np.uint8 for f in frames)
    one = CoinToss3DEnv(scene="pound-3d", render_mode="rgb_array")
    one.reset(seed=0)
    assert np.array_equal(frames[0], one.render())


@pytest.mark.parametrize("num_envs", [0, -1, 1.5, True, "3", None])
def test_bad_num_envs(num_envs):
    with pytest.raises(ValueError, match="num_envs"):
        CoinToss3DVectorEnv(num_envs)


def test_bad_input_is_refused_with_one_line():
    with pytest.raises(ValueError, match="disc"):
        CoinToss3DVectorEnv(2, scene="nickel")
    with pytest.raises(ValueError, match="target"):
        CoinToss3DVectorEnv(2, scene="pound-3d", target="corner")
    vec = CoinToss3DVectorEnv(2, scene="pound-3d")
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros(2, dtype=np.int64))
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="options"):
        vec.reset(seed=0, options={"theta_drop": 1.0})
    vec.reset(seed=0)
    for bad in (np.zeros(3, dtype=np.int64), np.ones(2, dtype=np.int64), 0):
        with pytest.raises(ValueError, match="actions"):
            vec.step(bad)


def test_single_3d_env_with_friction_runs_the_friction_kernel():
    # the env's episodes are the batch kernel's tosses (friction specialisation) on its launches
    from coin_env.physics.disc_simulate import run_batch_3d
    from coin_env.scene3d import disc_of
    env = gym.make("CoinToss3D-v0", scene="nut-GH-15cm-3d-mu").unwrapped
    check_env(env, skip_render_check=True)
    outcomes, launches = [], []
    for seed in range(40):
        env.reset(seed=seed)
        la = env._launch
        launches.append(la)
        while True:
            _, _, term, trunc, info = env.step(0)
            if term or trunc:
                outcomes.append(info["outcome"])
                break
    s = env.scene
    z = np.array([la.z for la in launches])
    v, n, w = (np.array([getattr(la, k) for la in launches]) for k in ("v", "n", "omega"))
    res = run_batch_3d(disc_of(s), z, v, n, w, s.numerics(), mu=s.floor.mu)
    assert outcomes == [Outcome(int(c)).label for c in res.outcomes]
    plain = run_batch_3d(disc_of(s), z, v, n, w, s.numerics())
    assert not np.array_equal(res.impacts, plain.impacts)      # friction changed the tosses
    pickle.loads(pickle.dumps(env))
