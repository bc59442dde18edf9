"""The paper's route to the nickel (logistic fit through thick coins) over several seeds.

For each seed: ``coin_env.measured.glm_extrapolation`` (beta in THICK_BETAS, gamma 0.4, Z_d 1e4,
N tosses per beta), every model's goodness of fit (deviance and Pearson X2 on their d.o.f.) and the
best converged model's nickel prediction, with the quasi-binomial interval when the fit fails its
test. The summary states what holds across the seeds: the spread of the best prediction and
whether 1/6000 is inside every interval.

Usage: ``python scripts/glm_seeds.py [--seeds 0 1 2 3 4] [--tosses 200000] [--json out.json]``
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from coin_env import measured as ms


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--tosses", type=int, default=200_000)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    runs = []
    print("| seed | best model | deviance / dof (p) | Pearson X2 | scale | P_e(0.04) [95 % CI] | 1 in | 1/6000 inside |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in args.seeds:
        ext = ms.glm_extrapolation(tosses=args.tosses, seed=seed, targets=(ms.NICKEL.beta,))
        best = ext.best(ms.NICKEL.beta)
        inside = best["lo"] <= 1 / 6000 <= best["hi"]
        runs.append({"seed": seed, "best": best, "fits": ext.to_dict()["fits"], "paper_inside": inside})
        print(f"| {seed} | {best['model']} | {best['deviance']:.1f} / {best['df_resid']:.0f} "
              f"({best['deviance_p']:.2g}) | {best['pearson_chi2']:.1f} | {best['scale']:.2f} "
              f"| {best['p']:.4g} [{best['lo']:.4g}, {best['hi']:.4g}] | {1 / best['p']:,.0f} | {inside} |",
              flush=True)
    ps = np.array([r["best"]["p"] for r in runs])
    summary = {"one_in_min": float(1 / ps.max()), "one_in_max": float(1 / ps.min()),
               "paper_inside_all": all(r["paper_inside"] for r in runs),
               "paper_inside_count": sum(r["paper_inside"] for r in runs),
               "lack_of_fit_count": sum(r["best"]["lack_of_fit"] for r in runs)}
    print(f"\nbest-model nickel over {len(runs)} seeds: 1 in {summary['one_in_min']:,.0f} to "
          f"1 in {summary['one_in_max']:,.0f}; 1/6000 inside {summary['paper_inside_count']} of "
          f"{len(runs)} intervals; best model fails its GOF test in {summary['lack_of_fit_count']}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"tosses": args.tosses, "runs": runs, "summary": summary}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
