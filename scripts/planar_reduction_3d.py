"""The planar reduction: the 3D disc launched in a vertical plane against the 2D kernel, toss for toss.

A planar launch (axis n = (sin theta_d, 0, cos theta_d), angular velocity omega_d along y,
no sideways velocity) of the 3D disc with inertia I1 must reproduce the 2D kernel with
k^2 = I1: the same outcome and the same number of impacts, toss for toss. Prints one
JSON object: per configuration the launches compared and the disagreements, beside the
2D kernel's disagreements with itself when theta_d moves by 1e-15 (its own round-off
sensitivity: a chaotic toss amplifies the 1e-12 contact tolerance bounce by bounce).
"""

import argparse
import json
import math
import time

import numpy as np

from coin_env.physics import Coin, run_batch
from coin_env.physics.disc_params import Disc
from coin_env.physics.disc_simulate import planar_launches, random_planar_drops, run_batch_3d

CONFIGS = [  # (beta, gamma, Z_d max, |V_d| max, |omega_d| max)
    (0.04, 0.4, 10.0, 0.0, 0.0), (0.1, 0.4, 10.0, 0.0, 0.0), (0.23, 0.4, 10.0, 1.0, 2.0),
    (0.3, 0.0, 10.0, 0.0, 0.0), (0.4, 0.8, 10.0, 0.0, 0.0), (0.7, 0.6, 10.0, 1.0, 2.0)]


def compare(beta, gamma, z_max, v_max, om_max, n, seed):
    disc = Disc(beta, gamma)
    coin = Coin(beta, gamma, math.sqrt(disc.i1))
    theta, z, v, om = random_planar_drops(beta, n, z_max, v_max, om_max, seed)
    t0 = time.perf_counter()
    r2 = run_batch(coin, theta, z, v, om)
    t1 = time.perf_counter()
    r3 = run_batch_3d(disc, *planar_launches(theta, z, v, om))
    t2 = time.perf_counter()
    # the 2D model against itself with theta_d moved by 1e-15: its own round-off sensitivity
    r2b = run_batch(coin, theta + 1e-15, z, v, om)
    out_diff = np.flatnonzero(r2.outcomes != r3.outcomes)
    imp_diff = np.flatnonzero(r2.impacts != r3.impacts)
    return {"beta": beta, "gamma": gamma, "z_drop_max": z_max, "v_drop_max": v_max,
            "omega_drop_max": om_max, "launches": n, "seed": seed,
            "outcome_disagreements": int(out_diff.size), "impact_count_disagreements": int(imp_diff.size),
            "slide_count_disagreements": int(np.count_nonzero(r2.slides != r3.slides)),
            "baseline_2d_vs_2d_theta_plus_1e-15": {
                "outcome_disagreements": int(np.count_nonzero(r2.outcomes != r2b.outcomes)),
                "impact_count_disagreements": int(np.count_nonzero(r2.impacts != r2b.impacts))},
            "truncated_2d": int(r2.truncated.sum()), "truncated_3d": int(r3.truncated.sum()),
            "p_edge_2d": float(r2.edge.mean()), "p_edge_3d": float(r3.edge.mean()),
            "first_disagreements": [{"theta": float(theta[i]), "z": float(z[i]), "v": float(v[i]),
                                     "omega": float(om[i]), "impacts_2d": int(r2.impacts[i]),
                                     "impacts_3d": int(r3.impacts[i])}
                                    for i in np.union1d(out_diff, imp_diff)[:3]],
            "seconds_2d": t1 - t0, "seconds_3d": t2 - t1}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--launches", type=int, default=100_000, help="launches per configuration")
    p.add_argument("--seed", type=int, default=2026)
    args = p.parse_args(argv)
    rows = [compare(*c, n=args.launches, seed=args.seed + i) for i, c in enumerate(CONFIGS)]
    total = sum(r["launches"] for r in rows)
    print(json.dumps({"launches": total, "configs": rows,
                      "outcome_disagreements": sum(r["outcome_disagreements"] for r in rows),
                      "impact_count_disagreements": sum(r["impact_count_disagreements"] for r in rows)},
                     indent=1))


if __name__ == "__main__":
    main()
