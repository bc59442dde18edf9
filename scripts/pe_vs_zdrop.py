"""P_e against the drop height Z_d for several gamma at one beta (how large must Z_d be?)."""

import argparse

from coin_env.experiments import Z_DROP, pe_vs_zdrop
from coin_env.figures import plot_pe_vs_zdrop


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--beta", type=float, default=0.23)
    p.add_argument("--gammas", type=float, nargs="+", default=[0.4, 0.6, 0.8])
    p.add_argument("--z-drops", type=float, nargs="+", default=[2, 5, 10, 22, 50, 100, 300, 1e3, 3e3, 1e4, 3e4])
    p.add_argument("--tosses", type=int, default=50_000, help="tosses per point")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--z-used", type=float, default=Z_DROP, help="the Z_d used elsewhere (marked)")
    p.add_argument("--out", default="pe_vs_zdrop.png")
    return p.parse_args(argv)


def main(argv=None):
    args = _parse(argv)
    data = pe_vs_zdrop(args.beta, args.gammas, args.z_drops, args.tosses, args.seed)
    marks = {"nut drop 15 cm": 22.0, "nickel drop 15 cm": 14.0}
    plot_pe_vs_zdrop(data, args.z_used, marks).savefig(args.out, dpi=130)
    print(f"{args.out}: {data.p.size} points, {data.tosses} tosses each")


if __name__ == "__main__":
    main()
