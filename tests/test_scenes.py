"""Scenes: validation, round trips, presets and oracles through the scene API."""

import argparse
import math

import numpy as np
import pytest

from coin_env.physics import Outcome, run_batch
from coin_env.scene_args import add_scene_argument, scene_from_args
from coin_env.scenes import (PRESETS, Body, Floor, Launch, PowerLaw, Rules, Scene, list_presets,
                             scene_trajectory, simulate_scene)


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_round_trips_through_dict_and_toml(name):
    s = Scene.load(name)
    assert Scene.from_dict(s.to_dict()) == s
    assert Scene.from_toml(s.to_toml()) == s
    assert s.citation and s.name == name


def test_list_presets_has_the_required_names_with_citations():
    names = dict(list_presets())
    for n in ("paper-fig3", "nickel", "pound", "nut-AB", "nut-DE", "nut-GH", "nut-JKL", "die",
              "keller", "vulovic-prange"):
        assert names[n]


def test_preset_betas_are_the_ones_the_paper_used():
    beta = {n: Scene.load(n).body.tip_angle for n in PRESETS}
    assert beta["nut-AB"] == 0.430 and beta["nut-DE"] == 0.354       # aspect angles
    assert beta["nut-GH"] == 0.23 and beta["nut-JKL"] == 0.19        # tip-over angles
    assert beta["nickel"] == 0.04 and beta["pound"] == 0.14
    assert beta["die"] == math.pi / 4
    assert Scene.load("nut-AB-15cm").launch_dists()["z_drop"].mean_value() == pytest.approx(22.0, abs=0.5)


def test_s1_s2_give_eq1_and_drop_height_uses_the_half_diagonal(tmp_path):
    s = Scene(Body(s1_mm=3.0, s2_mm=4.0), launch=Launch(drop_height_mm=100.0))
    assert s.body.tip_angle == math.atan2(3.0, 4.0)
    assert s.z_drop == 100.0 / 2.5
    f = tmp_path / "s.toml"
    f.write_text(s.to_toml())
    assert Scene.load(str(f)) == s


def test_power_law_round_trips_and_builds_flags():
    s = Scene(Body(beta=0.2), Floor(gamma={"law": "power", "gamma0": 0.6, "v_ref": 2.0, "exponent": 0.1},
                                    mu=0.2), Launch(z_drop=10.0, theta={"dist": "vonmises", "mu": 1.0,
                                                                        "kappa": 2.0}),
              Rules(stop="rest", cusp="plastic"))
    assert s.floor.gamma == PowerLaw(0.6, 2.0, 0.1)
    assert Scene.from_toml(s.to_toml()) == s
    f = s.flags()
    assert (f["stop"], f["law"], f["friction"], f["cusp"]) == (2, 1, 1, 1)


BAD = [
    ({"floor": {"gamma": 1.5}}, r"floor\.gamma must be in \[0, 1\], got 1\.5"),
    ({"floor": {"mu": -0.1}}, r"floor\.mu"),
    ({"floor": {"mu": 1.2}}, r"floor\.mu must be < 1\.118 for k = 0\.5 .*Painleve"),
    ({"floor": {"gamma": {"law": "power", "gamma0": 2.0}}}, r"floor\.gamma\.gamma0"),
    ({"floor": {"gamma": {"law": "power", "gamma0": 0.5, "v_ref": 0.0}}}, r"floor\.gamma\.v_ref"),
    ({"floor": {"gamma": {"law": "power", "gamma0": 0.5, "exponent": -1}}}, r"floor\.gamma\.exponent"),
    ({"floor": {"gamma": {"law": "cubic"}}}, r"floor\.gamma\.law"),
    ({"body": {"beta": 0.0}}, r"body\.beta"),
    ({"body": {"beta": 2.0}}, r"body\.beta"),
    ({"body": {"beta": 0.1, "k": 0.0}}, r"body\.k"),
    ({"body": {"s1_mm": 2.0}}, r"body\.s2_mm"),
    ({"body": {"s1_mm": -2.0, "s2_mm": 3.0}}, r"body\.s1_mm"),
    ({"body": {"tip_over": 1.7}}, r"body\.tip_over"),
    ({"body": {"beta": "thin"}}, r"body\.beta"),
    ({"body": {"k": 0.5}}, r"body\.beta is required"),
    ({"body": {"beta": 0.1, "mass": 1}}, r"body: unknown field"),
    ({"launch": {"z_drop": 0.5}}, r"launch\.z_drop"),
    ({"launch": {"z_drop": 5.0, "drop_height_mm": 10.0}}, r"launch\.z_drop"),
    ({"launch": {"drop_height_mm": 150.0}}, r"launch\.drop_height_mm"),
    ({"launch": {"z_drop": 5.0, "v_drop": math.inf}}, r"launch\.v_drop"),
    ({"launch": {"z_drop": 5.0, "omega_drop": "x"}}, r"launch\.omega_drop"),
    ({"launch": {"z_drop": 5.0, "theta": "gaussian"}}, r"launch\.theta"),
    ({"launch": {"z_drop": 5.0, "theta": {"dist": "range", "lo": 1.0, "hi": 0.5}}}, r"launch\.theta\.hi"),
    ({"launch": {"z_drop": 5.0, "theta": {"dist": "vonmises", "mu": 0.0, "kappa": -1.0}}},
     r"launch\.theta\.kappa"),
    ({"launch": {"z_drop": 5.0, "theta": {"dist": "range", "lo": 1.0}}}, r"launch\.theta\.hi"),
    ({"rules": {"stop": "never"}}, r"rules\.stop"),
    ({"rules": {"cusp": "round"}}, r"rules\.cusp"),
    ({"rules": {"max_events": 0}}, r"rules\.max_events"),
    ({"rules": {"max_events": 2.5}}, r"rules\.max_events"),
    ({"rules": {"rest_tol": 0.0}}, r"rules\.rest_tol"),
    ({"rules": {"slide_tol": 1.0}}, r"rules\.slide_tol"),
    ({"colour": "red"}, r"scene: unknown field"),
]


@pytest.mark.parametrize("patch, match", BAD)
def test_invalid_fields_raise_value_error_naming_them(patch, match):
    d = {"body": {"beta": 0.1}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 5.0}}
    for k, v in patch.items():
        d[k] = {**d.get(k, {}), **v} if isinstance(v, dict) and isinstance(d.get(k), dict) else v
    if "body" in patch and "beta" not in patch["body"]:
        d["body"] = patch["body"]
    with pytest.raises(ValueError, match=match):
        Scene.from_dict(d)


def test_unknown_scene_name_and_bad_toml():
    with pytest.raises(ValueError, match="preset"):
        Scene.load("no-such-scene")
    with pytest.raises(ValueError, match="TOML"):
        Scene.from_toml("body = {")


def test_paper_scene_through_the_scene_api_is_bit_identical_to_run_batch():
    s = Scene(Body(beta=0.2), Floor(0.4), Launch(z_drop=1e3))
    res = simulate_scene(s, 20000, seed=3)
    theta = np.random.default_rng(3).uniform(0.0, math.pi, 20000)
    ref = run_batch(s.coin(), theta, 1e3)
    np.testing.assert_array_equal(res.outcomes, ref.outcomes)
    np.testing.assert_array_equal(res.final, ref.final)
    np.testing.assert_array_equal(res.events, ref.events)


def test_keller_is_2_beta_over_pi_exactly_per_toss_and_statistically():
    s = Scene.load("keller")
    n = 200_000
    res = simulate_scene(s, n, seed=7)
    theta = np.random.default_rng(7).uniform(0.0, math.pi, n)
    beta = s.body.tip_angle
    edge = np.abs(theta % math.pi - math.pi / 2) < beta
    np.testing.assert_array_equal(res.edge, edge)
    p = 2 * beta / math.pi
    assert abs(res.edge.mean() - p) < 4 * math.sqrt(p * (1 - p) / n)
    assert (res.events == 1).all()


def test_die_gives_one_half_within_4_binomial_se():
    n = 20000
    res = simulate_scene("die", n, seed=1)
    assert not res.truncated.any()
    assert abs(res.edge.mean() - 0.5) < 4 * math.sqrt(0.25 / n)


def test_fig3_scene_trace_ends_on_edge_and_rest_rule_lies_still():
    tr = scene_trajectory("paper-fig3")
    assert tr.outcome == Outcome.EDGE
    s = Scene.load("paper-fig3")
    rest = s.replace(rules=Rules(stop="rest"))
    tr2 = scene_trajectory(rest)
    assert tr2.outcome == Outcome.EDGE
    assert tr2.energy[-1] <= math.cos(0.4) + 1e-9
    assert len(tr2.time) > len(tr.time)


def test_scene_from_args_overrides_scene_fields():
    p = argparse.ArgumentParser()
    add_scene_argument(p)
    for flag in ("--beta", "--gamma", "--k", "--z-drop", "--theta", "--v-drop", "--omega-drop"):
        p.add_argument(flag, type=float, default=None)
    p.add_argument("--max-events", type=int, default=None)
    s = scene_from_args(p.parse_args(["--scene", "nut-GH-15cm", "--gamma", "0.6", "--max-events", "50"]))
    assert s.floor.gamma == 0.6 and s.rules.max_events == 50 and s.body.tip_angle == 0.23
    assert s.launch_dists()["z_drop"].mean_value() == pytest.approx(23.02, abs=0.01)
    s = scene_from_args(p.parse_args(["--scene", "nickel", "--beta", "0.1", "--z-drop", "50",
                                      "--theta", "1.0", "--k", "0.4"]))
    assert s.body.tip_angle == 0.1 and s.z_drop == 50 and s.launch.theta.value == 1.0 and s.body.k == 0.4
    s = scene_from_args(p.parse_args(["--beta", "0.2", "--gamma", "0.4", "--z-drop", "100"]))
    assert s == Scene(Body(beta=0.2), Floor(0.4), Launch(z_drop=100.0))
    with pytest.raises(ValueError, match="--beta"):
        scene_from_args(p.parse_args(["--gamma", "0.4"]))
