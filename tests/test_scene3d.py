"""3D scenes: the [disc] section, its presets, the sampler and the CLI on the 3D disc."""

import json
import math

import numpy as np
import pytest

from coin_env.cli import main
from coin_env.sampling import SceneSampler, estimate
from coin_env.scene3d import PRESETS_3D
from coin_env.scenes import Scene, simulate_scene


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", sorted(PRESETS_3D))
def test_3d_presets_round_trip(name):
    s = Scene.load(name)
    assert s.disc is not None
    assert Scene.from_dict(s.to_dict()) == s
    assert Scene.from_toml(s.to_toml()) == s


@pytest.mark.parametrize("disc,msg", [({"orientation": "cone"}, "disc.orientation"),
                                      ({"tilt": -1.0}, "disc.tilt"),
                                      ({"omega": [1.0, 2.0]}, "disc.omega"),
                                      ({"i1": 0.0}, "disc.i1"),
                                      ({"colour": "red"}, "unknown field")])
def test_bad_disc_fields_name_the_field(disc, msg):
    with pytest.raises(ValueError, match=msg):
        Scene.from_dict({"body": {"beta": 0.1}, "launch": {"z_drop": 1e4}, "disc": disc})


def test_what_the_3d_disc_does_not_model_is_rejected():
    with pytest.raises(ValueError, match="rules.stop"):
        Scene.from_dict({"body": {"beta": 0.1}, "launch": {"z_drop": 1e4}, "rules": {"stop": "rest"}, "disc": {}})


def test_planar_3d_scene_samples_the_2d_scenes_edges_toss_for_toss():
    # theta_d is drawn first, as in 2D; with I1 = k^2 the planar disc is the 2D model
    d2 = {"body": {"beta": 0.2, "k": 0.5}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 8.0}}
    s2 = Scene.from_dict(d2)
    s3 = Scene.from_dict({**d2, "disc": {"orientation": "plane", "i1": 0.25}})
    a = SceneSampler(s2)(4000, np.random.default_rng(5))
    b = SceneSampler(s3)(4000, np.random.default_rng(5))
    assert a.sum() > 0 and np.array_equal(a, b)


def test_uniform_sphere_without_spin_is_planar_with_theta_arccos():
    s = Scene.load("nut-GH-15cm-3d")
    res = simulate_scene(s, 3000, 2)
    assert res.turns.sum() == 0 and not res.truncated.any()


def test_estimate_runs_on_a_3d_scene_and_counts_truncation():
    est, counter = estimate(Scene.load("nut-GH-15cm-3d"), "plain", seed=3, tosses=5000)
    p = est.p_edge
    assert counter.tosses == 5000 and 0.0 < p < 0.2


def test_cli_simulate_estimate_bench_on_3d_scenes(capsys, tmp_path):
    trace = tmp_path / "t.csv"
    code, out, _ = _run(capsys, ["simulate", "--scene", "paper-fig3-3d", "--json", "--trace", str(trace)])
    data = json.loads(out)
    assert code == 0 and data["outcome"] == "edge" and data["slides"] >= 1
    assert trace.read_text().splitlines()[0].startswith("time,x,y,z,vx,vy,vz,nx,ny,nz")
    code, out, _ = _run(capsys, ["estimate", "--scene", "nut-GH-15cm-3d", "--tosses", "3000", "--json"])
    data = json.loads(out)
    assert code == 0 and data["tosses"] == 3000 and data["ci95"][0] <= data["p_edge"] <= data["ci95"][1]
    code, out, _ = _run(capsys, ["bench", "--scene", "nut-GH-15cm-3d", "--tosses", "500", "--repeats",
                                 "3", "--json"])
    data = json.loads(out)
    assert code == 0 and data["tosses_per_second"] > 0 and data["undecided"] == 0
    assert math.isfinite(data["scene_vs_raw"])


def test_executors_and_checkpoints_give_the_in_process_answer_on_a_3d_scene(capsys, tmp_path):
    base = ["estimate", "--scene", "nut-GH-15cm-3d", "--tosses", "6000", "--batch-size", "2000",
            "--seed", "4", "--json", "--quiet"]
    ref = json.loads(_run(capsys, base)[1])
    ck = tmp_path / "ck.jsonl"
    par = json.loads(_run(capsys, base + ["--executor", "processes", "--workers", "2",
                                          "--checkpoint", str(ck)])[1])
    again = json.loads(_run(capsys, base + ["--resume", str(ck)])[1])
    for key in ("p_edge", "edges", "tosses"):
        assert ref[key] == par[key] == again[key]
