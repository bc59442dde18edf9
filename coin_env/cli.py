"""The ``coin-toss`` command line.

Every subcommand takes ``--json``: one JSON object on stdout and nothing else
there (progress bars and messages go to stderr). Bad input exits with status 2
and one line on stderr naming the parameter and its valid range.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time

import numpy as np


class UsageError(Exception):
    """Bad command-line input: reported on one stderr line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump, status 2
        raise UsageError(f"{self.prog}: {message}")


def _positive_int(name):
    def parse(text):
        try:
            value = int(float(text)) if float(text).is_integer() else None
        except ValueError:
            value = None
        if value is None or value <= 0:
            raise UsageError(f"{name} must be an integer >= 1, got {text!r}")
        return value
    return parse


def _emit(args, payload: dict, text: str):
    if args.json:
        sys.stdout.write(json.dumps(payload) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")


# --- shared option groups -----------------------------------------------------

def _add_coin(p, beta=None, gamma=None):
    p.add_argument("--beta", type=float, required=beta is None, default=beta,
                   help="tip-over angle beta in (0, pi/2), eq. (1)")
    p.add_argument("--gamma", type=float, required=gamma is None, default=gamma,
                   help="coefficient of restitution in [0, 1]")
    p.add_argument("--k", type=float, default=0.5, help="radius of gyration (default 0.5)")


def _add_numerics(p):
    from .physics import Numerics
    d = Numerics()
    p.add_argument("--contact-tol", type=float, default=d.contact_tol,
                   help=f"contact tolerance in half-diagonals (default {d.contact_tol:g})")
    p.add_argument("--slide-tol", type=float, default=d.slide_tol,
                   help=f"bounce-accumulation threshold, relative normal speed (default {d.slide_tol:g})")
    p.add_argument("--max-events", type=int, default=d.max_events,
                   help=f"work budget per toss in events (default {d.max_events})")


def _coin(args):
    from .physics import Coin
    return Coin(args.beta, args.gamma, args.k)


def _numerics(args):
    from .physics import Numerics
    return Numerics(contact_tol=args.contact_tol, slide_tol=args.slide_tol, max_events=args.max_events)


def _check_z(coin, z_drop):
    from .physics import Launch
    # any theta: the lowest corner is at most one half-diagonal below the centre
    Launch(z_drop, 0.0)
    if not z_drop > 1.0:
        raise ValueError(f"z_drop must be > 1 for uniformly random theta_d (a corner could start "
                         f"at or below the floor), got {z_drop!r}")


# --- simulate -------------------------------------------------------------------

def _cmd_simulate(args):
    from .physics import Launch, trajectory
    coin = _coin(args)
    launch = Launch(args.z_drop, args.theta, args.v_drop, args.omega_drop).check(coin)
    tr = trajectory(coin, launch, _numerics(args))
    if args.trace:
        with open(args.trace, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=["time", "z", "v", "theta", "omega", "event",
                                               "corner", "energy"])
            w.writeheader()
            for row in tr.rows():
                w.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v)
                            for k, v in row.items()})
    s = tr.summary()
    text = (f"outcome {s['outcome']}  impacts {s['impacts']}  slides {s['slides']}  "
            f"lift-offs {s['liftoffs']}  truncated {s['truncated']}\n"
            f"theta_final {s['theta_final']:.12g}  energy_final {s['energy_final']:.12g}  "
            f"time {s['time']:.12g}")
    _emit(args, s, text)


# --- estimate ---------------------------------------------------------------------

def _progress_bar(args, total, desc):
    """A tqdm bar on stderr (off with --quiet or when stderr is not a terminal)."""
    if getattr(args, "quiet", False) or not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="toss", unit_scale=True, file=sys.stderr)


def _cmd_estimate(args):
    from . import experiments
    coin = _coin(args)
    _check_z(coin, args.z_drop)
    bar = _progress_bar(args, args.tosses, "estimate")
    t0 = time.perf_counter()
    try:
        est = experiments.pe_point(coin.beta, coin.gamma, args.z_drop, args.tosses, args.seed, coin.k,
                                   numerics=_numerics(args), progress=None if bar is None else bar.update)
    finally:
        if bar is not None:
            bar.close()
    out = {"p_edge": est.p, "edges": est.edges, "tosses": est.tosses, "truncated": est.truncated,
           "ci95": [est.ci_lo, est.ci_hi], "seconds": time.perf_counter() - t0}
    text = (f"P_e = {est.p:.6g}  95% CI [{est.ci_lo:.6g}, {est.ci_hi:.6g}]  "
            f"({est.edges} edges in {est.tosses} tosses, {est.truncated} truncated, "
            f"{out['seconds']:.2f} s)")
    if est.edges:
        text += f"\n  = 1 in {1 / est.p:.0f}"
    _emit(args, out, text)


# --- figures and the reproduction -----------------------------------------------------

def _cmd_fig3(args):
    from .figures import plot_fig3
    from .physics import Launch, trajectory
    coin = _coin(args)
    tr = trajectory(coin, Launch(args.z_drop, args.theta).check(coin), _numerics(args))
    plot_fig3(tr).savefig(args.out, dpi=130)
    out = dict(tr.summary(), png=args.out)
    _emit(args, out, f"{args.out}: {out['outcome']} after {out['impacts']} impacts")


def _cmd_reproduce(args):
    from .report import reproduce
    progress = not args.quiet and sys.stderr.isatty()
    rep = reproduce(args.out, quick=not args.full, seed=args.seed, progress=progress)
    files = {k: str(v) for k, v in rep.files.items()}
    out = {"out": args.out, "files": files, "seconds": rep.seconds, "quick": not args.full,
           "seed": args.seed}
    _emit(args, out, f"wrote {', '.join(files.values())} to {args.out}/ in {rep.seconds['total']:.0f} s")


# --- bench ----------------------------------------------------------------------

def bench(coin, z_drop, tosses, repeats=5, seed=0, numerics=None):
    """Kernel throughput: median tosses/s over ``repeats`` runs on the same launches,
    with all threads and with one thread (the baseline), JIT compilation excluded."""
    import numba

    from .physics import Numerics, run_batch
    numerics = numerics or Numerics()
    theta = np.random.default_rng(seed).uniform(0.0, math.pi, tosses)
    t0 = time.perf_counter()
    run_batch(coin, theta[:64], z_drop, numerics=numerics)
    compile_s = time.perf_counter() - t0
    threads = numba.get_num_threads()

    def rate(n_threads):
        numba.set_num_threads(n_threads)
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            res = run_batch(coin, theta, z_drop, numerics=numerics)
            times.append(time.perf_counter() - t)
        return tosses / float(np.median(times)), res

    try:
        multi, res = rate(threads)
        single, _ = rate(1) if threads > 1 else (multi, res)
    finally:
        numba.set_num_threads(threads)
    return {"tosses_per_second": multi, "tosses_per_second_1thread": single,
            "parallel_speedup": multi / single, "compile_seconds": compile_s,
            "impacts_per_toss": float(res.impacts.mean()), "events_per_toss": float(res.events.mean()),
            "p_edge": float(res.edge.mean()), "truncated": int(res.truncated.sum()),
            "threads": threads, "repeats": repeats, "tosses": tosses}


def _cmd_bench(args):
    if args.repeats < 3:
        raise UsageError(f"repeats must be >= 3 (a median needs several runs), got {args.repeats}")
    out = bench(_coin(args), args.z_drop, args.tosses, args.repeats, args.seed, _numerics(args))
    text = (f"{out['tosses_per_second']:.4g} tosses/s with {out['threads']} threads "
            f"(median of {out['repeats']}), baseline 1 thread {out['tosses_per_second_1thread']:.4g} "
            f"tosses/s, speed-up {out['parallel_speedup']:.2f}\n"
            f"compile/cache load {out['compile_seconds']:.2f} s, {out['impacts_per_toss']:.2f} impacts/toss")
    _emit(args, out, text)


# --- parser ------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="coin-toss", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("simulate", help="one toss, with an optional CSV event trace")
    _add_coin(p)
    p.add_argument("--z-drop", type=float, required=True, help="drop height Z_d (half-diagonals)")
    p.add_argument("--theta", type=float, required=True, help="drop angle theta_d (rad)")
    p.add_argument("--v-drop", type=float, default=0.0)
    p.add_argument("--omega-drop", type=float, default=0.0)
    p.add_argument("--trace", metavar="FILE.csv", help="write the event trace as CSV")
    _add_numerics(p)
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("estimate", help="P_e by plain Monte Carlo, theta_d ~ U[0, pi)")
    _add_coin(p)
    p.add_argument("--z-drop", type=float, required=True)
    p.add_argument("--tosses", type=_positive_int("tosses"), required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_numerics(p)
    p.set_defaults(func=_cmd_estimate)

    p = sub.add_parser("bench", help="kernel throughput (median of repeats, JIT excluded)")
    _add_coin(p, beta=0.04, gamma=0.4)
    p.add_argument("--z-drop", type=float, default=1e4)
    p.add_argument("--tosses", type=_positive_int("tosses"), default=1_000_000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    _add_numerics(p)
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("fig3", help="redraw the paper's Fig. 3 (Z against theta) as a PNG")
    _add_coin(p, beta=0.4, gamma=0.8)
    p.add_argument("--z-drop", type=float, default=4.0)
    p.add_argument("--theta", type=float, default=1.489)
    p.add_argument("--out", default="fig3.png")
    _add_numerics(p)
    p.set_defaults(func=_cmd_fig3)

    p = sub.add_parser("reproduce", help="the paper's figures, Table I, pound and nickel into a folder")
    speed = p.add_mutually_exclusive_group()
    speed.add_argument("--quick", action="store_true", help="the default: about 3 minutes on 2 cores")
    speed.add_argument("--full", action="store_true", help="publication precision (long)")
    p.add_argument("--out", default="report")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_reproduce)

    for p in sub.choices.values():
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    return parser


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        args.func(args)
    except (UsageError, ValueError) as exc:
        sys.stderr.write(f"coin-toss: error: {exc}\n".replace("coin-toss: error: coin-toss", "coin-toss"))
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
