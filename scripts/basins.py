"""Outcome against the drop angle theta_d for several drop heights Z_d (basins of attraction)."""

import argparse

from coin_env.experiments import basins
from coin_env.figures import plot_basins


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--beta", type=float, default=0.23)
    p.add_argument("--gamma", type=float, default=0.4)
    p.add_argument("--k", type=float, default=0.5)
    p.add_argument("--z-drops", type=float, nargs="+", default=[2, 5, 14, 22, 100, 1e3, 1e4])
    p.add_argument("--n-theta", type=int, default=3000)
    p.add_argument("--out", default="basins.png")
    return p.parse_args(argv)


def main(argv=None):
    args = _parse(argv)
    data = basins(args.beta, args.gamma, args.z_drops, args.n_theta, k=args.k)
    plot_basins(data).savefig(args.out, dpi=130)
    print(f"{args.out}: mean run lengths {[round(float(r), 2) for r in data.mean_run]}")


if __name__ == "__main__":
    main()
