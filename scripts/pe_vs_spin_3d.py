"""P_e of the 3D disc against the spread of its launch angular velocity (the singular planar limit).

With omega = 0 every launch is planar in its own vertical plane (L_z = L.n = 0 for ever),
so the 3D disc is the 2D model. Any spin gives L_z != L.n, a centrifugal barrier
(L_z - L.n cos alpha)^2 / (2 I1 sin^2 alpha) that keeps the frictionless disc from lying
flat: its slide turns back before the flat cusp instead of striking there. ``--mu`` sets
the floor's Coulomb friction at impacts (docs/disc3d.md: does it remove the barrier?).
Prints one JSON object with P_e (Clopper-Pearson 95 %) per omega_sd.
"""

import argparse
import json
import time

from scipy.stats import beta as beta_dist

from coin_env.scenes import Scene, simulate_scene


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="nickel-3d")
    p.add_argument("--spreads", type=float, nargs="+", default=[0.0, 1e-4, 1e-3, 1e-2, 0.05, 0.2])
    p.add_argument("--tosses", type=int, default=1 << 16)
    p.add_argument("--z-drop", type=float, default=None, help="override the scene's Z_d")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--mu", type=float, default=None, help="override the scene's floor.mu")
    args = p.parse_args(argv)
    base = Scene.load(args.scene).to_dict()
    rows = []
    for i, sd in enumerate(args.spreads):
        d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
        d["disc"]["omega_sd"] = sd
        if args.mu is not None:
            d["floor"] = {**d["floor"], "mu": args.mu}
        if args.z_drop is not None:
            d["launch"] = {**d["launch"], "z_drop": args.z_drop}
        t0 = time.perf_counter()
        res = simulate_scene(Scene.from_dict(d), args.tosses, [args.seed, i])
        k, n = int(res.edge.sum()), args.tosses
        lo = float(beta_dist.ppf(0.025, k, n - k + 1)) if k else 0.0
        hi = float(beta_dist.ppf(0.975, k + 1, n - k))
        rows.append({"omega_sd": sd, "tosses": n, "edges": k, "p_edge": k / n, "ci95": [lo, hi],
                     "truncated": int(res.truncated.sum()), "undecided": int(res.undecided.sum()),
                     "turns_per_toss": float(res.turns.mean()), "impacts_per_toss": float(res.impacts.mean()),
                     "seconds": time.perf_counter() - t0})
    print(json.dumps({"scene": args.scene, "z_drop": args.z_drop, "mu": args.mu, "seed": args.seed,
                      "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
