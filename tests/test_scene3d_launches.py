"""Launch laws (``launches.Dist``) for the 3D disc: Z_d, V_d and omega_d drawn in the documented
order from the batch's stream (``scene3d.draw_launches``), fixed scenes bit-identical to
before, the planar reduction with laws, executor invariance, validation."""

import hashlib
import json

import numpy as np
import pytest

from coin_env.cli import main
from coin_env.envs.coin_toss_3d import CoinToss3DEnv
from coin_env.sampling import SceneSampler, estimate
from coin_env.scene3d import PRESETS_3D, draw_launches, trajectory
from coin_env.scenes import Scene

CUSTOM = {"body": {"beta": 0.2}, "floor": {"gamma": 0.5},
          "launch": {"z_drop": 5.0, "v_drop": -1.5, "omega_drop": 3.0},
          "disc": {"orientation": "tilt", "tilt": 0.1, "omega_sd": 0.2, "spin": 1.0}}
CUSTOM_SPHERE = {**CUSTOM, "disc": {"orientation": "sphere", "omega": [0.5, 0.0, -0.25]}}

# sha256 (first 16 hex digits) of draw_launches(scene, 1000, default_rng(11)), and of the
# single env's observations after reset(seed=12) and 20 reset()s plus its observation box,
# computed with the code of commit 7ceddd4 (before launch laws in 3D) on this project's
# pinned numpy: fixed-value scenes must draw, and start, exactly as before.
BEFORE = {
    "nickel-3d": ("309214c858a67bce", "b20fb2dd156029ff"),
    "nickel-3d-plane": ("141e1cf3524454ad", "adb4f59ff2cb55b2"),
    "nickel-3d-sphere": ("4e3a29c3b7b17b14", "ddcc2e7fce5d2923"),
    "nut-GH-15cm-3d": ("36f24965ab9fc03c", "c2c87be565da5b60"),
    "paper-fig3-3d": ("ef5bdca39dbce032", "5850585d73d95748"),
    "pound-3d": ("309214c858a67bce", "e0c067a3eae32812"),
    "custom-tilt": ("1739910cb5a8b1db", "e64551cb02b0824b"),
    "custom-sphere": ("7d9bcad1003d932d", "56480e4e46d374af"),
}
_SCENES = {**{k: k for k in PRESETS_3D}, "custom-tilt": CUSTOM, "custom-sphere": CUSTOM_SPHERE}

Z_LAW = {"dist": "uniform", "lo": 6.0, "hi": 10.0}
V_LAW = {"dist": "normal", "mean": -0.5, "sd": 0.5}
W_LAW = {"dist": "truncnormal", "mean": 0.0, "sd": 1.0, "lo": -2.0, "hi": 2.0}


def _digest(arrays):
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def _with_laws(d, **launch):
    return {**d, "launch": {**d["launch"], **launch}}


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_fixed_launch_scenes_draw_and_start_exactly_as_before(name):
    scene = Scene.load(_SCENES[name])
    assert scene.fixed_launch
    draws = _digest(draw_launches(scene, 1000, np.random.default_rng(11)))
    env = CoinToss3DEnv(_SCENES[name])
    obs = [env.reset(seed=12)[0]] + [env.reset()[0] for _ in range(20)]
    assert (draws, _digest(obs + [env.observation_space.low, env.observation_space.high])) == BEFORE[name]


def test_drawing_order_axis_then_launch_laws_then_tilt_and_spread():
    scene = Scene.load(_with_laws(CUSTOM, z_drop=Z_LAW, v_drop=V_LAW, omega_drop=W_LAW))
    z, v, n, om = draw_launches(scene, 500, np.random.default_rng(3))
    rng = np.random.default_rng(3)          # the documented order, by hand
    theta = rng.uniform(0.0, np.pi, 500)
    z_ref = rng.uniform(6.0, 10.0, 500)
    v_ref = rng.normal(-0.5, 0.5, 500)
    w_ref = scene.launch_dists()["omega_drop"].draw(500, rng)
    psi = rng.normal(0.0, 0.1, 500)
    spread = rng.normal(0.0, 0.2, (500, 3))
    assert np.array_equal(z, z_ref) and np.array_equal(v[:, 2], v_ref) and not v[:, :2].any()
    n_ref = np.stack([np.sin(theta) * np.cos(psi), np.sin(psi), np.cos(theta) * np.cos(psi)], axis=1)
    assert np.array_equal(n, n_ref)
    om_ref = np.tile([0.0, 0.0, 0.0], (500, 1))
    om_ref[:, 1] += w_ref
    om_ref += spread
    om_ref += 1.0 * n_ref
    assert np.array_equal(om, om_ref)
    assert np.all((-2.0 <= w_ref) & (w_ref <= 2.0)) and np.unique(z).size == 500


def test_planar_3d_scene_with_launch_laws_samples_the_2d_scenes_edges_toss_for_toss():
    # the axis, then Z_d, V_d, omega_d: the 2D Scene.draw_launch stream, so with I1 = k^2 the
    # planar disc tosses the 2D scene's launches and lands as the 2D model does
    d2 = _with_laws({"body": {"beta": 0.2, "k": 0.5}, "floor": {"gamma": 0.4}, "launch": {}},
                    z_drop=Z_LAW, v_drop=V_LAW, omega_drop=W_LAW)
    s2 = Scene.from_dict(d2)
    s3 = Scene.from_dict({**d2, "disc": {"orientation": "plane", "i1": 0.25}})
    a = SceneSampler(s2)(4000, np.random.default_rng(5))
    b = SceneSampler(s3)(4000, np.random.default_rng(5))
    assert a.sum() > 0 and np.array_equal(a, b)


def test_estimate_with_laws_is_seeded_and_executor_invariant():
    from stats.executors import Processes
    s = Scene.load(_with_laws(PRESETS_3D["nut-GH-15cm-3d"], z_drop={"dist": "uniform", "lo": 18.0, "hi": 26.0},
                              omega_drop={"dist": "normal", "mean": 0.0, "sd": 0.5}))
    a, ca = estimate(s, "plain", seed=4, tosses=3000, batch_size=1000)
    b, _ = estimate(s, "plain", seed=4, tosses=3000, batch_size=1000)
    with Processes(1) as ex:
        c, cc = estimate(s, "plain", seed=4, tosses=3000, batch_size=1000, executor=ex)
    assert (a.edges, a.tosses) == (b.edges, b.tosses) == (c.edges, c.tosses)
    assert ca.to_dict() == cc.to_dict()
    fixed, _ = estimate(Scene.load("nut-GH-15cm-3d"), "plain", seed=4, tosses=3000, batch_size=1000)
    assert fixed.edges != a.edges          # the laws are used (a tie has probability ~ 2 %)


def test_the_single_env_draws_the_laws_and_bounds_them():
    env = CoinToss3DEnv(_with_laws(CUSTOM, z_drop=Z_LAW, v_drop=V_LAW))
    obs = [env.reset(seed=s)[0] for s in range(50)]
    z = np.array([o[0] for o in obs])
    assert np.all((6.0 <= z) & (z < 10.0)) and np.unique(z).size == 50
    assert all(env.observation_space.contains(o) for o in obs)
    assert env.observation_space.high[0] >= 1.0 + 10.0 + 0.5 * (0.5 + 40 * 0.5) ** 2


@pytest.mark.parametrize("disc, z_drop, msg", [
    ({"orientation": "sphere"}, {"dist": "uniform", "lo": 0.5, "hi": 3.0}, "launch.z_drop must be > 1"),
    ({"orientation": "tilt", "tilt": 0.1}, {"dist": "truncnormal", "mean": 2, "sd": 1, "lo": 1.0, "hi": 3.0},
     "launch.z_drop must be > 1"),
    ({"orientation": "plane"}, {"dist": "normal", "mean": 5.0, "sd": 1.0}, "launch.z_drop"),
    ({"orientation": "plane"}, {"dist": "uniform", "lo": 0.5, "hi": 3.0}, "lowest corner's depth"),
])
def test_a_z_law_reaching_the_floor_is_rejected(disc, z_drop, msg):
    # theta_d fixed at 0.1 (the 2D depth check passes above 0.3): a random orientation needs Z_d > 1
    theta = 0.1 if disc["orientation"] != "plane" else "uniform"
    with pytest.raises(ValueError, match=msg):
        Scene.from_dict({"body": {"beta": 0.2}, "launch": {"z_drop": z_drop, "theta": theta}, "disc": disc})


def test_a_trace_in_the_plane_needs_fixed_values_but_a_random_orientation_draws_seed_0():
    plane = Scene.load(_with_laws(PRESETS_3D["nickel-3d-plane"], v_drop=V_LAW))
    with pytest.raises(ValueError, match="launch.v_drop is a distribution"):
        trajectory(plane, 1.0)
    tilt = Scene.load(_with_laws(CUSTOM, z_drop=Z_LAW))
    tr = trajectory(tilt)
    assert tr.launch.z == draw_launches(tilt, 1, np.random.default_rng(0))[0][0]


def test_cli_estimate_and_bench_take_3d_launch_laws(capsys):
    code = main(["estimate", "--scene", "nut-GH-15cm-3d", "--z-drop", "uniform:18,26", "--v-drop", "normal:0,0.3",
                 "--tosses", "2000", "--seed", "1", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["tosses"] == 2000 and out["ci95"][0] <= out["p_edge"] <= out["ci95"][1]
    code = main(["bench", "--scene", "nut-GH-15cm-3d", "--z-drop", "uniform:18,26", "--tosses", "300",
                 "--repeats", "3", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["tosses_per_second"] > 0
