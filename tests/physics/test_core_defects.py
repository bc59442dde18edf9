"""Named tests of the core's defects fixed with the kernel speed work (issue 11):
the launch range float64 keeps exact, JSON without NaN/Infinity, the sliding time
over the peak with E close to 1, and the fast sincos of the flight search."""

import json
import math

import numpy as np
import pytest
from numba import njit
from scipy.integrate import quad

from coin_env.cli import main
from coin_env.physics import Coin, Launch, run_batch
from coin_env.physics.flight import sincos
from coin_env.physics.impact import _slide_time
from coin_env.physics.params import THETA_DROP_MAX, check_launch_range, max_launch_energy

COIN = Coin(0.23, 0.4)
E_MAX = max_launch_energy(COIN.k)


# --- launch range ---------------------------------------------------------------------

def test_launch_energy_bound_value():
    # 1e-6 rad of round-off per flight at most: E_d <= 1e-6 k 2^51
    assert E_MAX == pytest.approx(1e-6 * 0.5 * 2.0 ** 51)
    assert 1e5 < E_MAX < 1e22              # the accuracy reference Z_d = 1e5 inside, the failure at 1e22 outside


@pytest.mark.parametrize("launch", [
    dict(z_drop=E_MAX * (1 + 1e-9), theta_drop=1.0),
    dict(z_drop=1e22, theta_drop=1.0),
    dict(z_drop=1e308, theta_drop=1.0),
    dict(z_drop=10.0, theta_drop=1.0, v_drop=1e200),
    dict(z_drop=10.0, theta_drop=1.0, omega_drop=1e200),
    dict(z_drop=10.0, theta_drop=1.0, v_drop=math.sqrt(2.0 * E_MAX)),
    dict(z_drop=10.0, theta_drop=THETA_DROP_MAX * 1.5),
])
def test_launch_beyond_the_range_is_rejected_everywhere(launch):
    with pytest.raises(ValueError, match=r"^(launch energy|theta) "):
        Launch(**launch).check(COIN)
    with pytest.raises(ValueError, match=r"^(launch energy|theta) "):
        run_batch(COIN, [launch["theta_drop"]] * 3, launch["z_drop"], launch.get("v_drop", 0.0),
                  launch.get("omega_drop", 0.0))


def test_launch_just_inside_the_range_runs():
    z = E_MAX * (1 - 1e-9)
    Launch(z, 1.0).check(COIN)
    check_launch_range(COIN.k, [10.0, z], [0.0, 0.0], [0.0, 0.0], [0.0, -THETA_DROP_MAX])
    res = run_batch(COIN, [1.0, 2.0], z)
    assert res.truncated.sum() == 0
    assert np.all(res.final[:, 1] > 0.0)               # the centre ends above the floor


def test_scene_and_env_reject_launch_beyond_the_range():
    from coin_env.envs.coin_toss import CoinTossEnv
    from coin_env.scenes import Scene
    d = {"body": {"beta": 0.23}, "floor": {"gamma": 0.4}, "launch": {"z_drop": 1e22}}
    with pytest.raises(ValueError, match=r"^launch energy "):
        Scene.from_dict(d)
    d["launch"] = {"z_drop": 10.0, "omega_drop": 1e200}
    with pytest.raises(ValueError, match=r"^launch energy "):
        Scene.from_dict(d)
    with pytest.raises(ValueError, match=r"^launch energy "):
        CoinTossEnv(z_drop=1e25)
    with pytest.raises(ValueError, match=r"^launch energy "):
        CoinTossEnv(control="launch", omega_bounds=(0.0, 1e200))
    Scene.from_dict({**d, "launch": {"z_drop": 1e4}})
    CoinTossEnv(z_drop=1e4)


def _strict_json(text):
    def no_constant(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=no_constant)


@pytest.mark.parametrize("extra", [["--z-drop", "1e25"], ["--z-drop", "1e308"],
                                   ["--z-drop", "10", "--v-drop", "1e200"],
                                   ["--z-drop", "10", "--omega-drop", "1e200"]])
def test_cli_rejects_huge_launch_with_one_line(capsys, extra):
    code = main(["simulate", "--beta", "0.23", "--gamma", "0.4", "--theta", "1.0", "--json", *extra])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "launch energy" in err


def test_cli_json_is_strict_json_at_the_edge_of_the_range(capsys):
    code = main(["simulate", "--beta", "0.23", "--gamma", "0.4", "--theta", "1.0", "--json",
                 "--z-drop", f"{E_MAX * 0.999:.6g}"])
    out, _ = capsys.readouterr()
    assert code == 0
    data = _strict_json(out)
    assert math.isfinite(data["time"]) and math.isfinite(data["theta_final"])


def test_cli_json_emit_refuses_nan():
    from coin_env import commands

    class Args:
        json = True
    with pytest.raises(ValueError):
        commands._emit(Args(), {"x": float("nan")}, "")


# --- sliding time over the peak ------------------------------------------------------------

def _reference_slide_time(e, k2, lo, hi):
    """Independent: adaptive quadrature of the phi integrand, with break points graded
    towards the peak phi = 0 (where it has a peak of width sqrt(E - 1))."""
    def f(p):
        return math.sqrt((math.sin(p) ** 2 + k2) / (2.0 * (e - math.cos(p))))
    marks = [0.0] + [s * 10.0 ** -j for j in range(1, 12) for s in (1.0, -1.0)]
    pts = sorted({lo, hi, *(x for x in marks if lo < x < hi)})
    return sum(quad(f, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[0] for a, b in zip(pts, pts[1:]))


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize("de", [1e-3, 1e-6, 1e-9, 1e-12])
@pytest.mark.parametrize("phi0, phi1", [(-0.3, 0.5), (0.05, -0.7), (0.1, 0.6)])
def test_slide_time_over_the_peak_near_e_one(de, phi0, phi1):
    k2 = 0.25
    ref = _reference_slide_time(1.0 + de, k2, min(phi0, phi1), max(phi0, phi1))
    assert _slide_time(1.0 + de, k2, phi0, phi1) == pytest.approx(ref, rel=1e-7)


def test_slide_time_below_e_one_unchanged_away_from_the_peak():
    # E < 1 ("rest" rule): the slide moves away from the peak, the phi integrand is smooth
    e, k2 = 0.9, 0.25
    ref = _reference_slide_time(e, k2, 0.6, 1.2)
    assert _slide_time(e, k2, 0.6, 1.2) == pytest.approx(ref, rel=1e-10)


# --- the flight search's sincos ---------------------------------------------------------

@njit(cache=False)
def _sincos_error(x):
    m = 0.0
    for i in range(x.shape[0]):
        s, c = sincos(x[i])
        m = max(m, abs(s - math.sin(x[i])), abs(c - math.cos(x[i])))
    return m


def test_sincos_agrees_with_libm_on_the_reduced_range():
    x = np.concatenate([np.random.default_rng(0).uniform(0.0, 2.0 * math.pi, 200_000),
                        np.arange(9) * (math.pi / 4), np.nextafter(2.0 * math.pi, 0.0)[None]])
    assert _sincos_error(x) <= 2.3e-16


def test_sincos_agrees_with_libm_on_its_whole_domain():
    # -pi/4 <= x < 9 pi/4: the quadrants q = 0..4 (q = 4 is 0), their edges included
    lo, hi = -math.pi / 4, 9 * math.pi / 4
    x = np.concatenate([np.random.default_rng(1).uniform(lo, hi, 100_000),
                        [lo, np.nextafter(hi, 0.0)], np.arange(-1, 10) * (math.pi / 4)])
    assert _sincos_error(x[(x >= lo) & (x < hi)]) <= 2.3e-16


def test_reduced_angles_stay_in_the_sincos_domain_over_the_launch_range():
    # the probe's sincos is exact only on its domain: every angle the kernel reduces, from
    # a launch |theta_d| <= THETA_DROP_MAX plus a step's omega t, must land in [0, 2 pi)
    from coin_env.physics.flight import reduced
    from coin_env.physics.params import THETA_DROP_MAX
    rng = np.random.default_rng(2)
    th = np.concatenate([rng.uniform(-THETA_DROP_MAX, THETA_DROP_MAX, 100_000),
                         rng.uniform(-50.0, 50.0, 100_000),
                         np.arange(-1000, 1000) * (2.0 * math.pi),
                         np.nextafter(np.arange(-1000, 1000) * (2.0 * math.pi), 0.0),
                         [THETA_DROP_MAX, -THETA_DROP_MAX, -0.0, 0.0]])
    red = reduced.py_func
    for t in th:
        r, turns = red(t, 0.0)
        assert 0.0 <= r < 2.0 * math.pi, t
        assert abs(r + 2.0 * math.pi * turns - t) <= 4e-16 * max(1.0, abs(t)) * 8, t
