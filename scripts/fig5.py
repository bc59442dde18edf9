"""Fig. 5 of Murray & Teare (1993): P_e against beta for several gamma, with the brass nuts."""

import argparse

from coin_env.experiments import Z_DROP, pe_grid
from coin_env.measured import NICKEL, POUND, TABLE_I
from coin_env.figures import plot_fig5


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--betas", type=float, nargs="+", default=[0.06, 0.1, 0.15, 0.2, 0.3, 0.43, 0.6, 0.7853981633974483])
    p.add_argument("--gammas", type=float, nargs="+", default=[0.4, 0.6, 0.8])
    p.add_argument("--z-drop", type=float, default=Z_DROP)
    p.add_argument("--tosses", type=int, default=100_000, help="tosses per grid point")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="fig5.png")
    return p.parse_args(argv)


def main(argv=None):
    args = _parse(argv)
    grid = pe_grid(args.betas, args.gammas, args.z_drop, args.tosses, args.seed)
    plot_fig5(grid, TABLE_I, pound_ref=POUND, nickel_ref=NICKEL).savefig(args.out, dpi=130)
    print(f"{args.out}: {grid.p.size} points, {grid.tosses} tosses each")


if __name__ == "__main__":
    main()
