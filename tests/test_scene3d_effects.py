"""Scene effects of the 2D coin on the 3D disc: Keller's first-impact rule and the power-law
restitution, each reduced to the 2D kernel on planar launches and checked on named cases."""

import math

import numpy as np
import pytest

from coin_env import scene3d
from coin_env.physics.disc_params import Disc, Launch3D
from coin_env.physics.disc_simulate import trajectory_3d
from coin_env.sampling import SceneSampler
from coin_env.scenes import Scene

POWER = {"law": "power", "gamma0": 0.4, "v_ref": 1.0, "exponent": 0.2}


def _planar_pair(floor, rules, z_drop=6.0):
    d2 = {"body": {"beta": 0.2, "k": 0.5}, "floor": floor, "launch": {"z_drop": z_drop}, "rules": rules}
    return Scene.from_dict(d2), Scene.from_dict({**d2, "disc": {"orientation": "plane", "i1": 0.25}})


@pytest.mark.parametrize("floor,rules", [({"gamma": 0.4}, {"stop": "first-impact"}),
                                         ({"gamma": POWER}, {}),
                                         ({"gamma": POWER}, {"stop": "first-impact"})],
                         ids=["first-impact", "power-law", "both"])
def test_planar_3d_scene_with_the_effect_is_the_2d_scene_toss_for_toss(floor, rules):
    s2, s3 = _planar_pair(floor, rules)
    a = SceneSampler(s2)(4000, np.random.default_rng(9))
    b = SceneSampler(s3)(4000, np.random.default_rng(9))
    assert a.sum() > 0 and np.array_equal(a, b)


def test_keller_3d_gives_sin_beta_exactly():
    # no spin: the disc lands at its launch tilt, edge iff |n_z| < sin(beta), n_z ~ U[-1, 1]
    s = Scene.load("keller-3d")
    n = 100_000
    res = scene3d.simulate(s, n, np.random.default_rng(0))
    p = math.sin(s.body.tip_angle)
    assert np.all(res.events == 1)
    assert abs(res.edge.mean() - p) < 4.0 * math.sqrt(p * (1 - p) / n)


def test_first_impact_stops_after_one_contact_of_a_spinning_disc():
    disc = Disc(0.23, 0.4)
    tr = trajectory_3d(disc, Launch3D(5.0, (0.3, 0.2, 0.93), (0.0, 0.0, 0.0), (3.0, -2.0, 1.0)), stop=1)
    assert tr.impacts + tr.slides == 1
    full = trajectory_3d(disc, Launch3D(5.0, (0.3, 0.2, 0.93), (0.0, 0.0, 0.0), (3.0, -2.0, 1.0)))
    assert len(full.time) > len(tr.time)
    assert np.array_equal(full.state[1], tr.state[1])      # the same first contact


def test_power_law_exponent_zero_is_the_constant_gamma_bit_for_bit():
    law = Scene.from_dict({"body": {"beta": 0.23}, "launch": {"z_drop": 22.0}, "disc": {"orientation": "sphere"},
                           "floor": {"gamma": {"law": "power", "gamma0": 0.4, "v_ref": 1.0, "exponent": 0.0}}})
    const = Scene.load("nut-GH-15cm-3d")
    a = scene3d.simulate(law, 5000, np.random.default_rng(3))
    b = scene3d.simulate(const, 5000, np.random.default_rng(3))
    assert np.array_equal(a.outcomes, b.outcomes) and np.array_equal(a.final, b.final)


def _contact_speed(disc, row):
    """Normal speed of the lowest point of the lower rim circle (n_z > 0) for a trace row."""
    n, L = row[7:10], row[10:13]
    w = L / disc.i1 + (1.0 / disc.i3 - 1.0 / disc.i1) * (L @ n) * n
    s = math.hypot(n[0], n[1])
    u = np.array([-n[2] * n[0] / s, -n[2] * n[1] / s, s])
    r = -disc.half_thickness * n - disc.radius * u
    return row[6] + np.cross(w, r)[2]


@pytest.mark.parametrize("z0", [1.5, 4.0, 30.0])
def test_power_law_impact_follows_the_law(z0):
    # a tilted disc dropped without spin strikes at u = -sqrt(2 (z0 - z1)) on its lower rim;
    # afterwards u' = -gamma(u) u with gamma(u) = min(1, 0.4 |u|^-0.2), the 2D law
    disc = Disc(0.23, 0.4, v_ref=1.0, exponent=0.2)
    tr = trajectory_3d(disc, Launch3D(z0, (0.6, 0.0, 0.8), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    row = tr.state[1]
    u0 = -math.sqrt(2.0 * (z0 - row[3]))
    g = min(1.0, 0.4 * abs(u0) ** -0.2)
    assert abs(_contact_speed(disc, row) + g * u0) < 1e-9 * abs(u0)


def test_3d_scene_refuses_the_2d_only_rules_by_name():
    with pytest.raises(ValueError, match="rules.stop.*'rest' is 2D only"):
        Scene.from_dict({"body": {"beta": 0.1}, "launch": {"z_drop": 1e4}, "rules": {"stop": "rest"}, "disc": {}})
    with pytest.raises(ValueError, match="rules.cusp"):
        Scene.from_dict({"body": {"beta": 0.1}, "launch": {"z_drop": 1e4}, "rules": {"cusp": "plastic"},
                         "disc": {}})
    with pytest.raises(ValueError, match="exponent"):
        Disc(0.1, 0.4, exponent=-1.0)
