"""Each figure script at a tiny size into tmp_path, and ``reproduce`` with a tiny budget."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from coin_env import launch_report, report

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"

TINY = {
    "fig3.py": [],
    "fig5.py": ["--betas", "0.2", "0.6", "--gammas", "0.4", "0.8", "--tosses", "300", "--z-drop", "100"],
    "basins.py": ["--z-drops", "2", "50", "--n-theta", "200"],
    "pe_vs_zdrop.py": ["--gammas", "0.4", "--z-drops", "3", "30", "--tosses", "300"],
}


def _load(name):
    spec = importlib.util.spec_from_file_location(f"_script_{name[:-3]}", SCRIPTS / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", sorted(TINY))
def test_script_writes_png(name, tmp_path):
    out = tmp_path / (name[:-3] + ".png")
    _load(name).main(TINY[name] + ["--out", str(out)])
    assert out.exists() and out.stat().st_size > 1000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_script_runs_as_a_program(tmp_path):
    out = tmp_path / "fig3.png"
    res = subprocess.run([sys.executable, str(SCRIPTS / "fig3.py"), "--out", str(out)], capture_output=True,
                         text=True, env={**__import__("os").environ, "MPLBACKEND": "Agg"}, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "edge" in res.stdout and out.stat().st_size > 1000


TINY_BUDGET = report.Budget(
    fig5_betas=(0.2, 0.7853981633974483), fig5_gammas=(0.4, 0.8), fig5_tosses=300,
    gamma_grid=(0.3, 0.4, 0.6), nut_tosses=400, pound_tosses=500,
    nickel_rel_precision=0.5, nickel_max_tosses=2000, nickel_batch=1000, glm_tosses=2000,
    zdrop_gammas=(0.4,), zdrop_list=(3, 100, 1e4), zdrop_tosses=300,
    basin_z=(2, 1e3), basin_n_theta=100, launches=launch_report.TINY)


def test_reproduce_tiny_budget_writes_report_and_pngs(tmp_path):
    rep = report.reproduce(tmp_path / "a", seed=3, budget=TINY_BUDGET)
    for name in ("fig3.png", "fig5.png", "basins.png", "pe_vs_zdrop.png", "glm.png", "report.md",
                 "results.json"):
        path = tmp_path / "a" / name
        assert path.exists() and path.stat().st_size > 0, name
    text = (tmp_path / "a" / "report.md").read_text()
    for needle in ("Table I", "nickel", "pound", "coin-toss estimate --beta", "Fig. 3", "Z_d", "1 in 6000",
                   "Table I as performed", "fair three-sided coin", "P_e against the drop height"):
        assert needle in text
    for name in ("lowdrop.png", "lowdrop_basins.png", "table1_performed.png", "fair_coin.png"):
        assert (tmp_path / "a" / name).stat().st_size > 0, name
    assert rep.fig3["outcome"] == "edge"
    assert len(rep.table1.rows) == 4 and rep.grid.p.shape == (2, 2)
    # provenance, as estimate --json carries it: version, commit, dates, command
    import json

    from coin_env import __version__
    prov = json.loads((tmp_path / "a" / "results.json").read_text())["provenance"]
    assert prov["version"] == __version__ and "git_commit" in prov and prov["kernel_fingerprint"]
    assert prov["started"] <= prov["ended"] and "reproduce" in prov["command"]
    assert prov["params"]["seed"] == 3 and prov["params"]["custom_budget"] is True
    body, tail = text.split("## Provenance\n")
    assert prov["kernel_fingerprint"] in tail and prov["started"] in tail and "command:" in tail
    # same seed and budget: the same report, byte for byte, up to its provenance section
    report.reproduce(tmp_path / "b", seed=3, budget=TINY_BUDGET)
    assert (tmp_path / "b" / "report.md").read_text().split("## Provenance\n")[0] == body


def test_budgets():
    assert report.QUICK.planned_tosses() < report.FULL.planned_tosses()
    assert report.QUICK.planned_tosses() < 2.5e7      # about 3 minutes on 2 cores


def test_scene_table_covers_every_preset(capsys):
    import json

    from coin_env.scenes import PRESETS
    _load("scene_table.py").main(["--tosses", "500", "--thin-tosses", "500", "--speed-tosses", "500", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert [r["scene"] for r in out["presets"]] == list(PRESETS)
    # (Wilson bounds at k = 0 or k = n are 0 and 1 up to round-off)
    assert all(r["ci95"][0] - 1e-12 <= r["p_edge"] <= r["ci95"][1] + 1e-12 for r in out["presets"])
    assert len(out["friction"]) == 7 and all(v > 0 for v in out["speed"].values())


def test_learn_tosser_raises_the_edge_rate_through_gym_make_vec(tmp_path, capsys):
    # the experiment of scripts/learn_tosser.py, briefly: cross-entropy over the launch of
    # CoinToss-v0 (control="launch", vector entry point) from a low drop
    out = tmp_path / "curve.png"
    assert _load("learn_tosser.py").main(["--num-envs", "2048", "--iterations", "12", "--seed", "1",
                                          "--out", str(out), "--json"]) == 0
    res = __import__("json").loads(capsys.readouterr().out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    first, last = res["ci"][0], res["ci"][-1]
    assert last[0] > first[1] and res["edge_rate"][-1] > 5 * res["edge_rate"][0]   # intervals apart


def test_contact_sensitivity_reports_every_identity_configuration(capsys):
    # kernel_identity's 13 configurations, tiny: counts of differing outcomes, the nickel's McNemar
    import json
    _load("contact_sensitivity.py").main(["--tosses", "300", "--high-tosses", "300", "--json"])
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 13
    assert all(0 <= r["differ_tol"] <= r["tosses"] and 0 <= r["differ_ulp"] <= r["tosses"] for r in rows)
    assert [r for r in rows if "mcnemar_tol" in r][0]["z_drop"] == 1e4
    # the other tolerance took effect: the contacts moved, so final states differ in every
    # configuration (the outcomes mostly do not: docs/speed.md)
    assert all(r["states_differ"] > 0 for r in rows)
    assert all(r["differ_tol"] <= r["states_differ"] for r in rows)


def test_profile_kernel_names_compiled_functions_without_perf():
    # profile_kernel.py's naming (perf itself is not needed): every compiled function has an
    # address range inside one memory mapping, and its demangled name is the Python one
    from numba import njit
    prof = _load("profile_kernel.py")

    @njit
    def _toy_square(x):
        return x * x

    assert _toy_square(3.0) == 9.0
    funcs = prof._jit_functions()
    mine = [(a, s, n) for a, s, n in funcs if prof._demangle(n).endswith("_toy_square")]
    assert mine, "the toy function was not found"
    maps = prof._mappings()
    for addr, size, _ in mine:
        assert size > 0 and any(lo <= addr and addr + size <= hi for lo, hi in maps)
    assert prof._labels(["_ZN1a1fB2v1E", "_ZN1a1fB2v2E", "_ZN1a1gE"]) == ["a.f#1", "a.f#2", "a.g"]


def test_kernel_pairs_loads_the_other_core_beside_this_one(tmp_path):
    # kernel_pairs.py imports another version's physics core under its own package name, so
    # both run in one process: the copy's modules are distinct objects with the same
    # contents (nothing is compiled here), and a directory without the lane kernel is refused
    from coin_env.physics import lanes, params
    pairs = _load("kernel_pairs.py")
    source = Path(__file__).resolve().parents[1]
    other_lanes, other_params = pairs.load_other(str(source), root=str(tmp_path))
    assert other_lanes.__name__ == pairs.PACKAGE + ".lanes" and other_lanes is not lanes
    assert str(tmp_path) in other_lanes.__file__
    assert other_params.N_PARAMS == params.N_PARAMS and other_params.Coin is not params.Coin
    assert other_lanes.LANES == lanes.LANES
    with pytest.raises(SystemExit, match="no lanes.py"):
        pairs.load_other(str(tmp_path), root=str(tmp_path / "x"))
