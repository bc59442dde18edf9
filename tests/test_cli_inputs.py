"""Bad command-line input: exit 2, one stderr line naming the option or file, nothing on
stdout, and no work started (the expensive entry points are replaced by tripwires)."""

import pytest

from coin_env import experiments
from coin_env.cli import UsageError, build_parser, main

COIN = ["--beta", "0.3", "--gamma", "0.4", "--z-drop", "10"]


def run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(code, out, err, needle):
    assert code == 2, err
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert needle in lines[0], lines[0]


@pytest.fixture
def no_work(monkeypatch):
    """Every entry point that tosses coins raises: an error must come before any work."""
    def tripwire(*a, **k):
        raise AssertionError("work started before the arguments were validated")
    from coin_env import accuracy, measured, remote, report
    for mod, name in ((measured, "glm_extrapolation"), (experiments, "pe_sequential"),
                      (remote, "run_estimate"), (accuracy, "accuracy_study"), (report, "reproduce")):
        monkeypatch.setattr(mod, name, tripwire)


# runaway work: documented upper bounds (coin_env/limits.py), checked while parsing
RUNAWAY = [
    (["estimate", *COIN, "--tosses", "1e20"], "--tosses"),
    (["estimate", *COIN, "--method", "sequential", "--max-tosses", "1e20"], "--max-tosses"),
    (["nickel", "--tosses-per-beta", "1e308"], "--tosses-per-beta"),
    (["nickel", "--max-tosses", "1e12"], "--max-tosses"),
    (["fit", "--tosses", "1e308"], "--tosses"),
    (["bench", "--repeats", "1e9"], "--repeats"),
    (["bench", "--repeats", "1000000000"], "--repeats"),
    (["bench", "--tosses", "1e9"], "--tosses"),
    (["estimate", *COIN, "--tosses", "10", "--executor", "processes", "--workers", "1000000"], "--workers"),
    (["estimate", *COIN, "--method", "importance", "--bins", "1e308"], "--bins"),
    (["estimate", *COIN, "--method", "importance", "--pilot", "1e12"], "--pilot"),
    (["estimate", *COIN, "--tosses", "10", "--batch-size", "1e12"], "--batch-size"),
    (["estimate", *COIN, "--tosses", "10", "--max-events", "1e20"], "--max-events"),
    (["estimate", *COIN, "--tosses", "10", "--max-events", str(10**20)], "--max-events"),
]


@pytest.mark.parametrize("argv, flag", RUNAWAY)
def test_runaway_work_is_refused_while_parsing(argv, flag):
    with pytest.raises(UsageError, match=flag):
        build_parser().parse_args(argv)


BAD = [
    # the message names the parameter it is about, not another one
    (["estimate", *COIN, "--tosses", "10", "--seed", "-1"], "--seed"),
    (["estimate", *COIN, "--tosses", "10", "--seed", "1.5"], "--seed"),
    (["estimate", *COIN, "--tosses", "10", "--k", "1e308"], "--k"),
    (["estimate", *COIN, "--tosses", "10", "--k", "1.5"], "--k"),
    (["estimate", *COIN, "--tosses", "10", "--max-events", "0"], "--max-events"),
    (["estimate", *COIN, "--method", "importance", "--bins", "0"], "--bins"),
    (["estimate", *COIN, "--tosses", "10", "--v-drop", "nan"], "--v-drop"),
    (["estimate", *COIN, "--tosses", "10", "--omega-drop", "inf"], "--omega-drop"),
    # the first bad flag is named, not a missing one after it
    (["estimate", "--beta", "-0.1", "--gamma", "0.4", "--tosses", "1000"], "--beta"),
    (["estimate", "--beta", "0.1", "--gamma", "1.4", "--tosses", "1000"], "--gamma"),
    (["estimate", "--gamma", "0.4", "--z-drop", "10", "--tosses", "1000"], "--beta is required"),
    (["estimate", "--beta", "0.3", "--gamma", "0.4", "--z-drop", "0.5", "--tosses", "10"], "--z-drop"),
    # precision and confidence are fractions
    (["estimate", *COIN, "--method", "sequential", "--rel-precision", "1"], "--rel-precision"),
    (["estimate", *COIN, "--method", "sequential", "--rel-precision", "2"], "--rel-precision"),
    (["estimate", *COIN, "--method", "inverse", "--rel-precision", "nan"], "--rel-precision"),
    (["estimate", *COIN, "--tosses", "10", "--confidence", "1"], "--confidence"),
    (["estimate", *COIN, "--method", "importance", "--lam", "0"], "--lam"),
    # options the method would silently ignore
    (["estimate", *COIN, "--method", "sequential", "--tosses", "1000"], "--tosses"),
    (["estimate", *COIN, "--method", "importance", "--tosses", "1000"], "--tosses"),
    (["estimate", *COIN, "--method", "inverse", "--tosses", "1000"], "--tosses"),
    (["estimate", *COIN, "--tosses", "10", "--rel-precision", "0.1"], "--rel-precision"),
    (["estimate", *COIN, "--tosses", "10", "--max-tosses", "100"], "--max-tosses"),
    (["estimate", *COIN, "--method", "sequential", "--bins", "8"], "--bins"),
    (["estimate", *COIN, "--tosses", "10", "--workers", "5"], "--workers"),
    (["estimate", *COIN, "--tosses", "10", "--executor", "inprocess", "--workers", "2"], "--workers"),
    # fit: impossible betas, and the figure path, before 15-25 s of simulation
    (["fit", "--targets", "nan"], "--targets"),
    (["fit", "--targets", "-1"], "--targets"),
    (["fit", "--targets", "1.6"], "--targets"),
    (["fit", "--betas", "0.2", "0"], "--betas"),
    (["fit", "--gamma", "2"], "--gamma"),
    (["fit", "--z-drop", "0.5"], "--z-drop"),
    (["fit", "--seed", "-1"], "--seed"),
    (["fit", "--out", "/no/such/folder/fit.png"], "/no/such/folder"),
    # nickel and accuracy, before any work
    (["nickel", "--z-drop", "0.5"], "--z-drop"),
    (["nickel", "--rel-precision", "1"], "--rel-precision"),
    (["nickel", "--seed", "-1"], "--seed"),
    (["accuracy", "--seed", "-1"], "--seed"),
    (["accuracy", "--out", "/dev/null/accuracy"], "--out"),
    (["reproduce", "--seed", "-3"], "--seed"),
    (["fig3", "--theta", "1e308"], "--theta"),
    (["fig3", "--theta", "nan"], "--theta"),
    (["simulate", *COIN, "--theta", "-1e308"], "--theta"),
]


@pytest.mark.parametrize("argv, needle", BAD)
def test_bad_input_is_one_line_naming_it_before_any_work(capsys, no_work, argv, needle):
    code, out, err = run(capsys, argv + ["--json"])
    assert_one_line(code, out, err, needle or "--out")


def test_accuracy_out_at_an_existing_file(capsys, no_work, tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("mine")
    for cmd in ("accuracy", "reproduce"):
        code, out, err = run(capsys, [cmd, "--out", str(f)])
        assert_one_line(code, out, err, "--out")
        assert "not a folder" in err and f.read_text() == "mine"


def test_one_line_even_for_multiline_messages(capsys, no_work):
    code, out, err = run(capsys, ["estimate", "--scene", "nickel", "--method", "sequential", "--tosses", "5"])
    assert_one_line(code, out, err, "--tosses")
    assert err.startswith("coin-toss estimate: ")
