"""Importance sampling on non-planar 3D scenes: the axis variable drawn from the proposal,
the launch's other random numbers a fixed function of it (``sampling.hash_uniforms``)."""

import math

import numpy as np
import pytest

from coin_env.sampling import _hashed_launches, estimate, hash_uniforms, importance_range
from coin_env.scenes import Scene

N = 20000


def _tilt_scene():
    # a fast non-planar scene: low drop, tilted plane, an axial spin and an angular-velocity spread
    return Scene.from_dict({"body": {"beta": 0.23}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 4.0},
                            "disc": {"orientation": "tilt", "tilt": 0.1, "omega_sd": 0.1, "spin": 0.2}})


def test_hash_uniforms_are_deterministic_uniform_and_unrelated():
    x = np.random.default_rng(0).uniform(0.0, math.pi, N)
    u = hash_uniforms(x, 4)
    assert np.array_equal(u, hash_uniforms(x.copy(), 4))
    assert u.min() > 0.0 and u.max() < 1.0
    # Kolmogorov-Smirnov distance of each column from U(0, 1): 1.95 / sqrt(n) is its 0.1 % point
    grid = (np.arange(1, N + 1) - 0.5) / N
    for j in range(4):
        assert np.abs(np.sort(u[:, j]) - grid).max() < 1.95 / math.sqrt(N)
    # correlations between the columns and with x: 4 standard errors (1 / sqrt(n))
    r = np.corrcoef(np.column_stack([x, u]).T)
    assert np.abs(r[np.triu_indices(5, 1)]).max() < 4.0 / math.sqrt(N)
    # one ulp of x gives unrelated numbers
    v = hash_uniforms(np.nextafter(x, 4.0), 4)
    assert abs(np.corrcoef(u[:, 0], v[:, 0])[0, 1]) < 4.0 / math.sqrt(N)


def test_hashed_launches_have_the_scenes_laws():
    s = _tilt_scene()
    x = np.random.default_rng(1).uniform(0.0, math.pi, N)
    z, v, n, omega = _hashed_launches(s, x)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    psi = np.arcsin(n[:, 1])
    # the tilt is N(0, 0.3^2): mean within 4 SE, variance within 4 SE (sqrt(2/n) relative)
    assert abs(psi.mean()) < 4.0 * 0.1 / math.sqrt(N)
    assert abs(psi.var() / 0.01 - 1.0) < 4.0 * math.sqrt(2.0 / N)
    # theta_d = x in the tilted plane
    assert np.allclose(np.arctan2(n[:, 0], n[:, 2]) % (2 * math.pi), x)
    spread = omega - 0.2 * n                       # spin 0.2 along the axis
    assert abs(spread.var() / 0.01 - 1.0) < 4.0 * math.sqrt(2.0 / (3 * N))
    assert np.all(z == 4.0) and np.all(v == 0.0)


def test_importance_range_per_orientation():
    assert importance_range(Scene.load("nickel-3d-plane")) == (0.0, 0.5 * math.pi, True)
    assert importance_range(Scene.load("nickel-3d")) == (0.0, math.pi, False)
    assert importance_range(Scene.load("nut-GH-15cm-3d")) == (-1.0, 1.0, False)


@pytest.mark.parametrize("scene", [_tilt_scene(), Scene.load("nut-GH-15cm-3d")], ids=["tilt", "sphere"])
def test_importance_agrees_with_plain_sampling_on_non_planar_scenes(scene):
    imp, counter = estimate(scene, "importance", seed=0, rel_precision=0.15, pilot=1 << 12)
    plain, _ = estimate(scene, "plain", seed=1, tosses=40000)
    assert counter.tosses > 0 and imp.tosses > 0
    # both 95 % intervals are valid: a bias would show as a gap larger than both half-widths
    hw = 0.5 * (imp.ci[1] - imp.ci[0]) + 0.5 * (plain.ci[1] - plain.ci[0])
    assert abs(imp.p_edge - plain.p_edge) < hw
    assert imp.ci[0] < imp.p_edge < imp.ci[1]


def _law_scene():
    # axis uniform on the sphere, Z_d uniform on [3, 6], V_d normal, omega_d truncated normal
    return Scene.from_dict({"body": {"beta": 0.23}, "floor": {"gamma": 0.4},
                            "launch": {"z_drop": {"dist": "uniform", "lo": 3.0, "hi": 6.0},
                                       "v_drop": {"dist": "normal", "mean": 0.0, "sd": 0.3},
                                       "omega_drop": {"dist": "truncnormal", "mean": 0.0, "sd": 0.5,
                                                      "lo": -1.0, "hi": 1.0}},
                            "disc": {"orientation": "sphere", "omega_sd": 0.05}})


def test_hashed_launches_draw_the_launch_laws():
    s = _law_scene()
    x = np.random.default_rng(2).uniform(-1.0, 1.0, N)
    z, v, n, omega = _hashed_launches(s, x)
    grid = (np.arange(1, N + 1) - 0.5) / N
    # Kolmogorov-Smirnov against U[3, 6] (1.95 / sqrt(n): the 0.1 % point)
    assert np.abs(np.sort((z - 3.0) / 3.0) - grid).max() < 1.95 / math.sqrt(N)
    # V_d ~ N(0, 0.3^2): mean and variance within 4 SE
    assert abs(v[:, 2].mean()) < 4.0 * 0.3 / math.sqrt(N)
    assert abs(v[:, 2].var() / 0.09 - 1.0) < 4.0 * math.sqrt(2.0 / N)
    assert np.all(np.abs(omega[:, 1]) < 1.0 + 0.05 * 6)
    # the laws' numbers are not the axis': Z_d is uncorrelated with x (4 SE)
    assert abs(np.corrcoef(x, z)[0, 1]) < 4.0 / math.sqrt(N)
    # a scene without laws keeps its launches (the first four hash columns are unchanged)
    fixed = Scene.load("nut-GH-15cm-3d")
    zf, vf, nf, of = _hashed_launches(fixed, x)
    assert np.all(zf == fixed.z_drop) and np.all(vf == 0.0)


def test_importance_agrees_with_plain_sampling_on_a_scene_with_launch_laws():
    scene = _law_scene()
    imp, counter = estimate(scene, "importance", seed=0, rel_precision=0.15, pilot=1 << 12)
    plain, _ = estimate(scene, "plain", seed=1, tosses=40000)
    assert counter.tosses > 0 and imp.tosses > 0
    hw = 0.5 * (imp.ci[1] - imp.ci[0]) + 0.5 * (plain.ci[1] - plain.ci[0])
    assert abs(imp.p_edge - plain.p_edge) < hw


def test_importance_on_a_tilted_3d_scene_needs_uniform_theta():
    s = Scene.from_dict({"body": {"beta": 0.23}, "floor": {"gamma": 0.4},
                         "launch": {"z_drop": 4.0, "theta": 0.3}, "disc": {"orientation": "tilt", "tilt": 0.1}})
    with pytest.raises(ValueError, match="uniform theta_d"):
        estimate(s, "importance", seed=0)
