"""How many outcomes move when the contacts land elsewhere within the contact tolerance.

The kernel declares a contact at the first search iterate within ``contact_tol`` of the
floor, so the state at each contact is wherever the eq.-(7) steps happen to land in
[0, contact_tol]. A different root search (fewer, larger steps) would land elsewhere in
that window. This script measures what that costs in outcome identity, on the
configurations of ``kernel_identity.py`` (the same seeded launches): the default kernel
(contact_tol 1e-12) against itself with a smaller tolerance (the searches then take their
last step or two further, moving every contact by up to 1e-12), beside the 1-ulp floor
(every drop angle moved by one unit in the last place). At Z_d = 1e4 it also gives the
paired edge indicators' McNemar p-value, and for every configuration how many tosses end
in a different final state (so that a tolerance that had no effect would show).

    python scripts/contact_sensitivity.py --json

The outcomes do not depend on the thread count (each toss runs alone on its own state).
"""

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from kernel_identity import _configs, _mcnemar  # noqa: E402  (the same configurations)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tosses", type=int, default=100_000, help="tosses per low-drop configuration")
    ap.add_argument("--high-tosses", type=int, default=1_000_000, help="tosses at Z_d = 1e4")
    ap.add_argument("--tol", type=float, default=1e-13, help="the other contact tolerance")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    from coin_env.physics import Coin, Numerics, run_batch
    from coin_env.physics.codes import EDGE
    base_tol = Numerics().contact_tol
    rows = []
    for c in _configs(args.tosses, args.high_tosses):
        coin = Coin(c["beta"], c["gamma"])
        theta = np.random.default_rng(c["seed"]).uniform(0.0, 2.0 * np.pi, c["tosses"])
        ref = run_batch(coin, theta, c["z_drop"], check=False)
        moved = run_batch(coin, theta, c["z_drop"], check=False,
                          numerics=Numerics(contact_tol=args.tol))
        ulp = run_batch(coin, np.nextafter(theta, np.inf), c["z_drop"], check=False)
        row = dict(c, contact_tol=base_tol, other_tol=args.tol,
                   differ_tol=int(np.count_nonzero(ref.outcomes != moved.outcomes)),
                   states_differ=int(np.count_nonzero(np.any(ref.final != moved.final, axis=1))),
                   differ_ulp=int(np.count_nonzero(ref.outcomes != ulp.outcomes)))
        if c["z_drop"] >= 1e3:
            row["mcnemar_tol"] = _mcnemar(ref.outcomes == EDGE, moved.outcomes == EDGE)
        rows.append(row)
    if args.json:
        print(json.dumps(rows))
        return
    print(f"outcomes differing: contact_tol {base_tol:g} against {args.tol:g}, and against "
          "theta_d + 1 ulp")
    for r in rows:
        extra = f"  McNemar p = {r['mcnemar_tol']['p_value']:.2f}" if "mcnemar_tol" in r else ""
        print(f"beta {r['beta']:.4g} gamma {r['gamma']:g} Z_d {r['z_drop']:g}: "
              f"{r['differ_tol']} / {r['tosses']} (1 ulp: {r['differ_ulp']}){extra}")


if __name__ == "__main__":
    main()
