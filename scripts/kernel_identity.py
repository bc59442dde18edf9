"""Outcome identity of the kernel against a baseline commit, toss for toss.

Exports the baseline's ``coin_env`` with ``git archive`` (default: a37381a, the
kernel before the speed work), runs the same seeded launches through it and
through this checkout (each in its own process, one thread), and compares:

* low drops (Z_d = 2, 4, 10) for four coins: the number of tosses whose outcome
  differs (the acceptance is 0 of >= 1e5 per configuration);
* a high drop (the nickel, Z_d = 1e4), where chaos amplifies round-off: the paired
  edge indicators' McNemar test (exact binomial test on the discordant pairs) and
  the fraction of flipped outcomes;
* the round-off floor: the baseline against itself with every drop angle moved by
  one unit in the last place (np.nextafter). Where that flips outcomes too, the
  dynamics amplifies a 1e-16 change into a different outcome, and a kernel that
  rounds differently (not a different physics) flips a like fraction.

Each row also says whether outcomes, the five counters and the final states are equal
byte for byte (``bit_identical``). Verdicts: a low drop is "identical" (0 differ), "within round-off" (no more differ
than the baseline's own 1-ulp floor) or "DIFFERS"; the high drop "P_e equal" if
McNemar's p >= 0.05. Exit status 1 if any configuration fails.

    python scripts/kernel_identity.py --json            # the figures in docs/speed.md
    python scripts/kernel_identity.py --tosses 20000 --high-tosses 100000   # quicker

The exported baseline is kept in --base-dir (its numba cache too), so a rerun
does not recompile it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LOW_COINS = [(0.04, 0.4), (0.23, 0.4), (0.4, 0.8), (math.pi / 4, 0.5)]
LOW_DROPS = [2.0, 4.0, 10.0]
HIGH = (0.04, 0.4, 1e4)


def _configs(tosses: int, high_tosses: int) -> list[dict]:
    out = [{"beta": b, "gamma": g, "z_drop": z, "tosses": tosses, "seed": i}
           for i, ((b, g), z) in enumerate((c, z) for c in LOW_COINS for z in LOW_DROPS)]
    out.append({"beta": HIGH[0], "gamma": HIGH[1], "z_drop": HIGH[2], "tosses": high_tosses,
                "seed": 100})
    return out


def _worker(config_path: str, out_path: str, nudge: bool) -> None:
    """Run every configuration through the ``coin_env`` found on sys.path; save outcomes.
    With ``nudge`` every drop angle is moved by one unit in the last place."""
    from coin_env.physics import Coin, run_batch
    configs = json.loads(Path(config_path).read_text())
    arrays = {}
    for i, c in enumerate(configs):
        theta = np.random.default_rng(c["seed"]).uniform(0.0, 2.0 * np.pi, c["tosses"])
        if nudge:
            theta = np.nextafter(theta, np.inf)
        res = run_batch(Coin(c["beta"], c["gamma"]), theta, c["z_drop"], check=False)
        arrays[f"c{i}"] = res.outcomes
        arrays[f"c{i}_rest"] = np.concatenate(   # counters and final state, for the bit check
            [np.stack([res.impacts, res.slides, res.liftoffs, res.cusps, res.events], 1)
             .astype(np.float64), res.final], axis=1)
    np.savez(out_path, **arrays)


def _run(pythonpath: str, configs_file: str, out: str, nudge: bool = False) -> dict:
    env = dict(os.environ, PYTHONPATH=pythonpath, NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "1"))
    subprocess.run([sys.executable, __file__, "--worker", configs_file, out, str(int(nudge))],
                   env=env, check=True)
    with np.load(out) as f:
        return {k: f[k] for k in f.files}


def _mcnemar(a: np.ndarray, b: np.ndarray) -> dict:
    from scipy.stats import binomtest
    n01 = int(np.count_nonzero(a & ~b))
    n10 = int(np.count_nonzero(~a & b))
    p = binomtest(n01, n01 + n10, 0.5).pvalue if n01 + n10 else 1.0
    return {"base_only": n01, "new_only": n10, "p_value": float(p)}


def _same_bits(base: dict, new: dict, i: int) -> bool:
    """Outcomes, the five counters and the final states of configuration i equal byte for
    byte (False also when a baseline predates the saved counters)."""
    k = f"c{i}_rest"
    return bool(k in base and k in new and base[f"c{i}"].tobytes() == new[f"c{i}"].tobytes()
                and base[k].tobytes() == new[k].tobytes())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="a37381a", help="baseline commit (default a37381a)")
    ap.add_argument("--base-dir", default=os.path.join(tempfile.gettempdir(), "coin-edge-identity-base"),
                    help="where the baseline is exported (reused if present)")
    ap.add_argument("--tosses", type=int, default=100_000, help="tosses per low-drop configuration")
    ap.add_argument("--high-tosses", type=int, default=1_000_000, help="tosses at Z_d = 1e4")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--worker", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        _worker(args.worker[0], args.worker[1], args.worker[2] == "1")
        return 0
    from coin_env.physics.codes import EDGE, TRUNCATED
    base_dir = Path(args.base_dir) / args.base
    if not (base_dir / "coin_env").is_dir():
        base_dir.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.base, "coin_env"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(base_dir)], input=archive, check=True)
    configs = _configs(args.tosses, args.high_tosses)
    with tempfile.TemporaryDirectory() as tmp:
        cfile = os.path.join(tmp, "configs.json")
        Path(cfile).write_text(json.dumps(configs))
        base = _run(str(base_dir), cfile, os.path.join(tmp, "base.npz"))
        new = _run(str(ROOT), cfile, os.path.join(tmp, "new.npz"))
        nudged = _run(str(base_dir), cfile, os.path.join(tmp, "nudged.npz"), nudge=True)
    rows = []
    for i, c in enumerate(configs):
        a, b = base[f"c{i}"], new[f"c{i}"]
        row = dict(c, differ=int(np.count_nonzero(a != b)),
                   base_vs_nudged_base=int(np.count_nonzero(a != nudged[f"c{i}"])),
                   p_edge_base=float(np.mean(a == EDGE)), p_edge_new=float(np.mean(b == EDGE)),
                   truncated_base=int(np.count_nonzero(a == TRUNCATED)), truncated_new=int(np.count_nonzero(b == TRUNCATED)),
                   bit_identical=_same_bits(base, new, i))
        if c["z_drop"] >= 100:
            row["mcnemar"] = _mcnemar(a == EDGE, b == EDGE)
            row["verdict"] = "P_e equal" if row["mcnemar"]["p_value"] >= 0.05 else "P_E DIFFERS"
        else:
            row["verdict"] = ("identical" if row["differ"] == 0 else "within round-off"
                              if row["differ"] <= row["base_vs_nudged_base"] else "DIFFERS")
        rows.append(row)
    ok = all(r["verdict"] in ("identical", "within round-off", "P_e equal") for r in rows)
    out = {"base": args.base, "rows": rows, "ok": ok}
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        for r in rows:
            extra = f"  McNemar {r['mcnemar']}" if "mcnemar" in r else ""
            print(f"beta {r['beta']:.4g} gamma {r['gamma']} Z_d {r['z_drop']:g}: {r['differ']} of "
                  f"{r['tosses']} outcomes differ (baseline vs itself with theta_d 1 ulp up: "
                  f"{r['base_vs_nudged_base']}); P_e {r['p_edge_base']:.5g} -> {r['p_edge_new']:.5g}"
                  f"{extra}: {r['verdict']}{' (bit-identical)' if r['bit_identical'] else ''}")
        print("ok" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
