"""Fig. 3 of Murray & Teare (1993): one toss in the (theta, Z) plane, settling on its edge."""

import argparse

from coin_env.figures import plot_fig3
from coin_env.physics import Coin, Launch, trajectory


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--beta", type=float, default=0.4)
    p.add_argument("--gamma", type=float, default=0.8)
    p.add_argument("--k", type=float, default=0.5)
    p.add_argument("--z-drop", type=float, default=4.0)
    p.add_argument("--theta", type=float, default=1.489, help="drop angle theta_d (rad)")
    p.add_argument("--out", default="fig3.png")
    return p.parse_args(argv)


def main(argv=None):
    args = _parse(argv)
    coin = Coin(args.beta, args.gamma, args.k)
    traj = trajectory(coin, Launch(args.z_drop, args.theta).check(coin))
    plot_fig3(traj).savefig(args.out, dpi=130)
    print(f"{args.out}: {traj.outcome.label} after {traj.impacts} impacts")


if __name__ == "__main__":
    main()
