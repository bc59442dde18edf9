import math

import pytest

from coin_env.physics import Coin, Launch, Numerics, beta_from_dimensions


@pytest.mark.parametrize("beta", [0.0, -0.1, math.pi / 2, 2.0, float("nan"), float("inf"), "x"])
def test_bad_beta(beta):
    with pytest.raises(ValueError, match=r"beta must be .*\(0, pi/2\)"):
        Coin(beta, 0.4)


@pytest.mark.parametrize("gamma", [-0.01, 1.01, float("nan"), float("-inf")])
def test_bad_gamma(gamma):
    with pytest.raises(ValueError, match=r"gamma must be .*\[0, 1\]"):
        Coin(0.1, gamma)


@pytest.mark.parametrize("k", [0.0, -0.5, float("nan")])
def test_bad_k(k):
    with pytest.raises(ValueError, match="k must be"):
        Coin(0.1, 0.4, k)


def test_launch_with_corner_at_or_below_floor_is_rejected():
    coin = Coin(0.3, 0.4)
    depth = coin.lowest_corner_depth(1.0)
    with pytest.raises(ValueError, match="z_drop must exceed"):
        Launch(depth, 1.0).check(coin)
    with pytest.raises(ValueError, match="z_drop must exceed"):
        Launch(-2.0, 1.0).check(coin)
    Launch(depth + 1e-9, 1.0).check(coin)


@pytest.mark.parametrize("field", ["z_drop", "theta_drop", "v_drop", "omega_drop"])
def test_launch_non_finite(field):
    kwargs = dict(z_drop=5.0, theta_drop=1.0)
    kwargs[field] = float("nan")
    with pytest.raises(ValueError, match="must be a finite number"):
        Launch(**kwargs)


@pytest.mark.parametrize("kwargs, name", [
    (dict(contact_tol=0.0), "contact_tol"), (dict(contact_tol=1.0), "contact_tol"),
    (dict(slide_tol=0.0), "slide_tol"), (dict(slide_tol=2.0), "slide_tol"),
    (dict(max_events=0), "max_events"), (dict(max_events=2.5), "max_events"),
    (dict(max_iter=-1), "max_iter")])
def test_bad_numerics(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Numerics(**kwargs)


def test_beta_from_dimensions_matches_table_ii_aspect_angles():
    # Table I dimensions give the Table II aspect angles (A,B: 0.430; J,K,L: 0.230)
    assert beta_from_dimensions(5.76, 12.55) == pytest.approx(0.430, abs=0.001)
    assert beta_from_dimensions(2.93, 12.52) == pytest.approx(0.230, abs=0.001)
