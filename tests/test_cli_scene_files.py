"""Scene files as a user writes them: types must match, the file is named in every error,
overflow and pathological TOML give one line, and a scene says its drop height."""

import math

import pytest

from coin_env.cli import main
from coin_env.scenes import Body, Launch, Rules, Scene

GOOD = '[body]\nbeta = 0.3\n[floor]\ngamma = 0.4\n[launch]\nz_drop = 10.0\n'


def run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def estimate(capsys, path, *extra):
    return run(capsys, ["estimate", "--scene", str(path), "--tosses", "100", "--json", *extra])


def assert_names_file(code, out, err, path, needle):
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert path.name in lines[0] and needle in lines[0], lines[0]


@pytest.mark.parametrize("text, needle", [
    ('[body]\nbeta = "0.3"\n[launch]\nz_drop = 10.0\n', "body.beta must be a number"),
    ('[body]\nbeta = 0.3\n[floor]\ngamma = "0.4"\n[launch]\nz_drop = 10.0\n', "floor.gamma"),
    ('[body]\nbeta = 0.3\n[launch]\nz_drop = "10"\n', "launch.z_drop"),
    ('[body]\nbeta = 0.3\n[launch]\nz_drop = 10.0\n[rules]\nmax_events = 1000.0\n', "rules.max_events"),
    ('[body]\nbeta = 0.3\n[launch]\nz_drop = 10.0\n[rules]\nmax_events = 100000000000000000000\n',
     "rules.max_events"),
    ('[body]\nbeta = 0.3\nk = 1e308\n[launch]\nz_drop = 10.0\n', "body.k"),
    ('[body]\nbeta = 0.3\n[launch]\nz_drop = 10.0\ntheta = {dist = "range", lo = -1e308, hi = 1e308}\n',
     "launch.theta.lo"),
    ('[body]\nbeta = 0.3\n[launch]\nz_drop = 10.0\ntheta = 1e308\n', "launch.theta"),
    ('[body]\nbeta = 0.3\n[launch]\nz_drop = 10.0\ntheta = {dist = "vonmises", mu = 1e300, kappa = 1.0}\n',
     "launch.theta.mu"),
    ('[body]\nbeta = 0.3\n', "[launch] is required"),
    ("body = 3\n", "body must be a table"),
    ("x = " + "[" * 100_000 + "]" * 100_000 + "\n", "nested too deeply"),
    ("[body\n", "invalid TOML"),
])
def test_bad_scene_file_is_one_line_naming_file_and_field(capsys, tmp_path, text, needle):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    assert_names_file(*estimate(capsys, path), path, needle)


def test_binary_file_and_directory_and_missing_file_are_named(capsys, tmp_path):
    binary = tmp_path / "coin.toml"
    binary.write_bytes(bytes(range(256)) * 4)
    assert_names_file(*estimate(capsys, binary), binary, "binary")
    folder = tmp_path / "x.toml"
    folder.mkdir()
    code, out, err = estimate(capsys, folder)
    assert_names_file(code, out, err, folder, "is a directory")
    assert "not found" not in err
    assert_names_file(*estimate(capsys, tmp_path / "gone.toml"), tmp_path / "gone.toml", "not found")


def test_a_scene_file_without_launch_takes_z_drop_from_the_flag(capsys, tmp_path):
    path = tmp_path / "coin.toml"
    path.write_text("[body]\nbeta = 0.3\n")
    code, out, err = estimate(capsys, path, "--z-drop", "20", "--seed", "1")
    assert code == 0, err
    with pytest.raises(ValueError, match=r"\[launch\] is required"):
        Scene.load(path)
    # the Python constructor keeps its documented default
    assert Scene(Body(beta=0.3)).z_drop == 1e4


def test_a_flag_error_names_the_flag_even_for_cross_field_checks(capsys, tmp_path):
    path = tmp_path / "coin.toml"
    path.write_text(GOOD)
    code, out, err = estimate(capsys, path, "--z-drop", "0.9")
    assert code == 2 and err.startswith("coin-toss estimate: --z-drop: launch.z_drop")
    assert Scene.load(path).z_drop == 10.0


def test_types_must_match_in_the_python_api_too():
    with pytest.raises(ValueError, match="body.beta must be a number"):
        Body(beta="0.3")
    with pytest.raises(ValueError, match="rules.max_events"):
        Rules(max_events=2000.0)
    assert Body(beta=1).beta == 1.0 and Rules(max_events=50).max_events == 50
    assert Launch(z_drop=10, theta=-2 * math.pi).theta.value == -2 * math.pi
    with pytest.raises(ValueError, match=r"launch\.theta must be in \[-2 pi, 2 pi\]"):
        Launch(z_drop=10, theta=7.0)


def test_check_field_and_scene_dict():
    from coin_env.scene_args import check_field
    from coin_env.scenes import scene_dict
    assert check_field("body", "k", 0.4) == 0.4
    with pytest.raises(ValueError, match=r"body\.k must be in \(0, 1\]"):
        check_field("body", "k", 1.5)
    d, where = scene_dict("nickel")
    assert where is None and d["body"]["tip_over"] == 0.04
    d["body"]["tip_over"] = 0.3                      # a copy: the preset is untouched
    assert Scene.load("nickel").body.tip_over == 0.04
