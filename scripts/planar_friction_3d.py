"""The planar reduction with friction: the 3D disc's Coulomb impacts against the 2D friction kernel.

A planar launch (axis n = (sin theta_d, 0, cos theta_d), omega_d along y, no sideways
velocity) of the 3D disc with friction at impacts (``disc_friction``) against the 2D kernel
with friction (``kernel`` flag friction = 1, k^2 = I1), toss for toss. The 3D friction
model acts at impacts only (its slide stays frictionless, docs/disc3d.md), so the
comparison is over the tosses whose 2D toss has no floor phase (every 2D event an impact:
no slide, stick, slip, glide or cusp). Prints one JSON object: per configuration the
launches, how many qualify, and the outcome and impact-count disagreements among them.
"""

import argparse
import json
import math
import time

import numpy as np

from coin_env.physics import Coin
from coin_env.physics.disc_params import Disc
from coin_env.physics.disc_simulate import planar_launches, random_planar_drops, run_batch_3d
from coin_env.physics.simulate import run_batch_fx

CONFIGS = [  # (beta, gamma, mu, Z_d max, |V_d| max, |omega_d| max)
    (0.04, 0.4, 0.3, 10.0, 0.0, 0.0), (0.23, 0.4, 0.1, 10.0, 1.0, 2.0), (0.23, 0.4, 0.3, 10.0, 1.0, 2.0),
    (0.3, 0.0, 0.3, 10.0, 0.0, 0.0), (0.4, 0.8, 0.3, 10.0, 0.0, 0.0), (0.7, 0.6, 1.0, 10.0, 1.0, 2.0)]


def compare(beta, gamma, mu, z_max, v_max, om_max, n, seed):
    disc = Disc(beta, gamma)
    coin = Coin(beta, gamma, math.sqrt(disc.i1))
    theta, z, v, om = random_planar_drops(beta, n, z_max, v_max, om_max, seed)
    t0 = time.perf_counter()
    r2 = run_batch_fx(coin, theta, z, v, om, friction=1, mu=mu)
    t1 = time.perf_counter()
    r3 = run_batch_3d(disc, *planar_launches(theta, z, v, om), mu=mu)
    t2 = time.perf_counter()
    qualify = r2.events == r2.impacts                 # the 2D toss has no floor phase
    out_diff = qualify & (r2.outcomes != r3.outcomes)
    imp_diff = qualify & (r2.impacts != r3.impacts)
    bad = np.flatnonzero(out_diff | imp_diff)
    return {"beta": beta, "gamma": gamma, "mu": mu, "z_drop_max": z_max, "v_drop_max": v_max,
            "omega_drop_max": om_max, "launches": n, "seed": seed, "qualify": int(qualify.sum()),
            "outcome_disagreements": int(out_diff.sum()), "impact_count_disagreements": int(imp_diff.sum()),
            "all_tosses_outcome_disagreements": int(np.count_nonzero(r2.outcomes != r3.outcomes)),
            "truncated_2d": int(r2.truncated.sum()), "truncated_3d": int(r3.truncated.sum()),
            "p_edge_2d": float(r2.edge.mean()), "p_edge_3d": float(r3.edge.mean()),
            "first_disagreements": [{"theta": float(theta[i]), "z": float(z[i]), "v": float(v[i]),
                                     "omega": float(om[i]), "impacts_2d": int(r2.impacts[i]),
                                     "impacts_3d": int(r3.impacts[i])} for i in bad[:3]],
            "seconds_2d": t1 - t0, "seconds_3d": t2 - t1}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--launches", type=int, default=20_000, help="launches per configuration")
    p.add_argument("--seed", type=int, default=2027)
    args = p.parse_args(argv)
    rows = [compare(*c, n=args.launches, seed=args.seed + i) for i, c in enumerate(CONFIGS)]
    print(json.dumps({"launches": sum(r["launches"] for r in rows),
                      "qualify": sum(r["qualify"] for r in rows), "configs": rows,
                      "outcome_disagreements": sum(r["outcome_disagreements"] for r in rows),
                      "impact_count_disagreements": sum(r["impact_count_disagreements"] for r in rows)},
                     indent=1))


if __name__ == "__main__":
    main()
