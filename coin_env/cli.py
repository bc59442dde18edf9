"""The ``coin-toss`` command line: the subcommands and their options.

Every subcommand takes ``--json``: one JSON object on stdout and nothing else
there (progress bars and messages go to stderr). Bad input exits with status 2
and one line on stderr naming the option, file or field, before any work
(option types, output paths and bounds: ``cliargs`` and ``limits``). The
reference is docs/cli.md.
"""

from __future__ import annotations

import argparse
import sys

from .cliargs import HelpFormatter, UsageError, bound, integer, launch_value, real, scene_value
from .commands import (_cmd_accuracy, _cmd_bench, _cmd_estimate, _cmd_fair_coin, _cmd_fig3, _cmd_fit,
                       _cmd_nickel, _cmd_reproduce, _cmd_scenes, _cmd_simulate)
from .limits import MAX_BATCH, MAX_BENCH_TOSSES, MAX_BINS, MAX_REPEATS, MAX_SEED, MAX_TOSSES, MAX_WORKERS

EXAMPLES = """\
subcommands, one example each (coin-toss SUBCOMMAND --help for its options):
  simulate   one toss, with its event trace as CSV
             coin-toss simulate --beta 0.4 --gamma 0.8 --z-drop 4 --theta 1.489 --trace fig3.csv
  estimate   P_e by plain, sequential, inverse or importance sampling
             coin-toss estimate --scene nickel --method sequential --rel-precision 0.1
  bench      kernel throughput (median of repeats, JIT compile time excluded)
             coin-toss bench --scene nickel --tosses 1e6
  scenes     the scene presets, or one of them as TOML
             coin-toss scenes --show nut-GH
  nickel     the American nickel: direct estimate, logistic extrapolation and the paper's 1/6000
             coin-toss nickel --z-drop 1e4
  accuracy   what accuracy costs in time: numerical and statistical knobs
             coin-toss accuracy --quick --out accuracy
  fit        binomial GLM fits of P_e(beta) extrapolated to thin coins, as a figure
             coin-toss fit --out fit.png
  fair-coin  the beta (thickness/diameter) at which P_e = 1/3, a fair three-sided coin
             coin-toss fair-coin --launch paper --out fair.png
  fig3       the paper's Fig. 3 (Z against theta of one toss) as a figure
             coin-toss fig3 --out fig3.png
  reproduce  the paper's figures, Table I, the pound and the nickel into a folder
             coin-toss reproduce --quick --out report
"""

EPILOG = """\
Units are the paper's: g = 1, half-diagonal of the cross-section = 1, angles in radians.
Every subcommand takes --json (one JSON object on stdout, progress and errors on stderr).
Exit status: 0 done, 2 bad input (one line on stderr naming the option or file).
Reference: docs/cli.md.
"""

SEED = integer(0, MAX_SEED)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", HelpFormatter)
        super().__init__(*a, **kw)

    def error(self, message):  # one line, no usage dump, status 2
        raise UsageError(f"{self.prog}: {message}")


# --- shared option groups -----------------------------------------------------

_SCENE_DEFAULT = "default: the scene's; required without --scene"


def _add_scene(p, theta=False, default_scene=None):
    """--scene plus the coin and launch flags that override its fields (None = the scene's).
    Each flag's range is the scene field's (``scene_args.check_field``)."""
    from .physics import Numerics
    from .scene_args import add_scene_argument
    opt = "default: the scene's" if default_scene is None else f"default: the scene's, {default_scene}'s without --scene"
    req = _SCENE_DEFAULT if default_scene is None else opt
    g = p.add_argument_group("scene (flags override the scene's fields)")
    add_scene_argument(g, "without it (the default) give --beta, --gamma and --z-drop" if default_scene is None
                       else f"default: {default_scene}, unless --beta or --gamma is given: then --beta, "
                            "--gamma and --z-drop are all required")
    g.add_argument("--beta", type=scene_value("body", "beta"), metavar="RAD",
                   help=f"tip-over angle beta in (0, pi/2) rad, eq. (1) ({req})")
    g.add_argument("--gamma", type=scene_value("floor", "gamma"), metavar="G",
                   help=f"coefficient of restitution in [0, 1] ({req})")
    g.add_argument("--k", type=scene_value("body", "k"),
                   help=f"radius of gyration in (0, 1] half-diagonals ({opt}; 0.5 if it gives none)")
    spec = "a value or KIND:ARGS (uniform:lo,hi, normal:mean,sd, truncnormal:mean,sd,lo,hi)"

    def launch(name):           # one toss takes plain values; estimates take distributions too
        return scene_value("launch", name) if theta else launch_value(name)
    tail = " (one toss: a value)" if theta else ": " + spec
    g.add_argument("--z-drop", type=launch("z_drop"), metavar="Z",
                   help=f"drop height Z_d of the centre in half-diagonals, above the lowest corner's "
                        f"depth{tail} ({req})")
    g.add_argument("--drop-height-mm", type=launch("drop_height_mm"), metavar="MM",
                   help=f"instead of --z-drop: the centre's drop height in mm, converted with the scene's "
                        f"s1_mm, s2_mm{tail} (default: the scene's)")
    if theta:
        g.add_argument("--theta", type=scene_value("launch", "theta"), metavar="RAD",
                       help="drop angle theta_d in [-2 pi, 2 pi] rad (default: the scene's fixed angle; "
                            "required if the scene draws theta_d)")
    else:
        g.add_argument("--theta", type=launch_value("theta", angle=True), metavar="RAD|SPEC",
                       help=f"drop angle theta_d in [-2 pi, 2 pi] rad: 'uniform' (U[0, pi)), {spec}, or "
                            f"vonmises:mu,kappa ({opt}; uniform if it gives none)")
    g.add_argument("--v-drop", type=launch("v_drop"), metavar="V",
                   help=f"vertical velocity V_d at the drop in sqrt(g x half-diagonal), < 0 downwards{tail} "
                        f"({opt}; 0 if it gives none)")
    g.add_argument("--omega-drop", type=launch("omega_drop"), metavar="W",
                   help=f"angular velocity omega_d at the drop in sqrt(g / half-diagonal) rad{tail} "
                        f"({opt}; 0 if it gives none)")
    d = Numerics()
    g.add_argument("--contact-tol", type=scene_value("rules", "contact_tol"), metavar="TOL",
                   help=f"contact tolerance in half-diagonals, in (0, 1e-3) ({opt}; {d.contact_tol:g} if it "
                        "gives none)")
    g.add_argument("--slide-tol", type=scene_value("rules", "slide_tol"), metavar="TOL",
                   help=f"bounce-accumulation threshold, relative normal speed in (0, 1) ({opt}; "
                        f"{d.slide_tol:g} if it gives none)")
    g.add_argument("--max-events", type=scene_value("rules", "max_events", int), metavar="N",
                   help=f"work budget per toss in events, at most 1e9; a toss that needs more ends "
                        f"truncated ({opt}; {d.max_events} if it gives none)")


def _add_seed(p):
    p.add_argument("--seed", type=SEED, default=0,
                   help=f"master seed, an integer in [0, {MAX_SEED}]; the same seed gives the same tosses")


def _add_quiet(p):
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (there is none either when stderr is not a terminal)")


# --- parser ------------------------------------------------------------------------

_REL = real(0.0, 1.0, lo_open=True, hi_open=True)
_BETAS = scene_value("body", "beta")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="coin-toss", description="Edge landings of a tossed coin: the 2D model of "
                     "Murray & Teare, Phys. Rev. E 48, 2547 (1993).\n\n" + EXAMPLES, epilog=EPILOG)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="SUBCOMMAND",
                                title="subcommands", help="one of those above")

    def add(name, summary, description=None):    # the summaries are in EXAMPLES
        return sub.add_parser(name, description=description or summary[0].upper() + summary[1:] + ".",
                              epilog=EPILOG)

    p = add("simulate", "one toss, with an optional CSV event trace")
    _add_scene(p, theta=True)
    p.add_argument("--trace", metavar="FILE.csv",
                   help="write the event trace as CSV (.csv appended if there is no suffix; an existing "
                        ".csv is overwritten; default: no trace)")
    p.set_defaults(func=_cmd_simulate)

    from .sampling import BATCH_SIZES, METHODS
    p = add("estimate", "P_e by plain, sequential, inverse or importance sampling")
    _add_scene(p)
    p.add_argument("--method", choices=METHODS, default="plain",
                   help="plain: exactly --tosses tosses, Clopper-Pearson interval; sequential: "
                        "anytime-valid confidence sequence, stops at --rel-precision; inverse: stops at "
                        "the edges that give --rel-precision; importance: cross-entropy proposal over "
                        "theta_d, then sequential importance sampling")
    m = p.add_argument_group("stopping (each option is refused by the methods that do not read it)")
    m.add_argument("--tosses", type=integer(1, MAX_TOSSES), metavar="N",
                   help=f"plain only, and required there: number of tosses, at most {bound(MAX_TOSSES)}")
    m.add_argument("--rel-precision", type=_REL, metavar="R",
                   help="sequential, inverse, importance: stop when the interval's half-width is R x P_e, "
                        "R in (0, 1) (default: 0.05)")
    m.add_argument("--max-tosses", type=integer(1, MAX_TOSSES), metavar="N",
                   help="sequential, inverse, importance: stop after N tosses even if the precision is "
                        "not reached (default: 1e9)")
    from stats.cs import CS_NAMES, DEFAULT_CS
    m.add_argument("--cs", choices=CS_NAMES, metavar="|".join(CS_NAMES),
                   help="sequential only: the anytime-valid confidence sequence; linear, the likelihood-"
                        "ratio mixture tuned to --rel-precision (~1.9x inverse sampling's tosses), gamma "
                        "(tuned, closed form), beta (the Beta(0.1, 1) mixture), stitched (Howard et al. "
                        f"2021); docs/statistics.md (default: {DEFAULT_CS})")
    p.add_argument("--confidence", type=_REL, default=0.95, metavar="C",
                   help="confidence level of the interval, in (0, 1)")
    p.add_argument("--batch-size", type=integer(1, MAX_BATCH), metavar="N",
                   help=f"tosses per seeded batch, at most {bound(MAX_BATCH)} (default: "
                   + ", ".join(f"{m} {n}" for m, n in BATCH_SIZES.items()) + ")")
    _add_seed(p)
    i = p.add_argument_group("importance sampling (--method importance only)")
    i.add_argument("--lam", type=real(0.0, 1.0, lo_open=True), metavar="W",
                   help="defensive weight on the uniform theta_d in the proposal mixture, in (0, 1] "
                        "(default: 0.5)")
    i.add_argument("--bins", type=integer(1, MAX_BINS), metavar="N",
                   help=f"bins of the piecewise-constant proposal over theta_d in [0, pi/2], at most "
                        f"{MAX_BINS} (default: 64)")
    i.add_argument("--pilot", type=integer(1, MAX_BATCH), metavar="N",
                   help=f"pilot tosses per cross-entropy iteration, at most {bound(MAX_BATCH)} (default: 32768)")
    _add_quiet(p)
    from .remote import add_executor_arguments
    add_executor_arguments(p)
    for action in p._actions:        # remote.py defines --workers; its bound is the CLI's (limits.py)
        if action.dest == "workers":
            action.type = integer(1, MAX_WORKERS)
            action.help += f"; an integer in [1, {MAX_WORKERS}]"
    p.set_defaults(func=_cmd_estimate)

    p = add("bench", "kernel throughput (median of repeats, JIT excluded)")
    _add_scene(p, default_scene="nickel")
    p.add_argument("--tosses", type=integer(1, MAX_BENCH_TOSSES), default=1_000_000, metavar="N",
                   help=f"tosses per timed run, at most {bound(MAX_BENCH_TOSSES)} (all held in memory)")
    p.add_argument("--repeats", type=integer(3, MAX_REPEATS), default=5, metavar="N",
                   help=f"timed runs of each kernel, in [3, {MAX_REPEATS}]; the median is reported")
    _add_seed(p)
    p.set_defaults(func=_cmd_bench)

    p = add("scenes", "list the scene presets (or print one as TOML)")
    p.add_argument("--show", metavar="NAME", help="print this preset as TOML (default: list them all)")
    p.set_defaults(func=_cmd_scenes)

    p = add("nickel", "the American nickel: direct estimate, logistic extrapolation, paper",
            "The American nickel (beta = 0.04, gamma = 0.4, k = 0.5, theta_d uniform): P_e by the "
            "sequential confidence sequence, by binomial GLMs fitted on thick coins and extrapolated, "
            "and the paper's 1 in 6000, side by side. The coin is fixed, so there is no --scene "
            "(coin-toss estimate --scene nickel runs the direct estimate on any variant).")
    p.add_argument("--z-drop", type=scene_value("launch", "z_drop"), default=1e4, metavar="Z",
                   help="drop height Z_d in half-diagonals, > 1")
    p.add_argument("--rel-precision", type=_REL, default=0.1, metavar="R",
                   help="direct estimate: stop when the half-width is R x P_e, R in (0, 1)")
    p.add_argument("--max-tosses", type=integer(1, MAX_TOSSES), default=40_000_000, metavar="N",
                   help="direct estimate: stop after N tosses even if the precision is not reached")
    p.add_argument("--tosses-per-beta", type=integer(1, MAX_TOSSES), default=200_000, metavar="N",
                   help="logistic fit: tosses at each of the 7 thick betas 0.1 ... 0.43")
    p.add_argument("--seed", type=integer(0, MAX_SEED - 1), default=0,
                   help="seed of the direct estimate; the fit uses seed + 1")
    _add_quiet(p)
    p.set_defaults(func=_cmd_nickel)

    p = add("accuracy", "what accuracy costs in time: numerical and statistical knobs",
            "What accuracy costs in time: P_e and seconds against the numerical knobs (contact_tol, "
            "slide_tol, max_events) and the statistical methods. Writes accuracy.md and accuracy.png "
            "into --out (existing files of those names are overwritten). It studies the paper's toss "
            "at fixed coins, so there is no --scene.")
    speed = p.add_mutually_exclusive_group()
    speed.add_argument("--quick", action="store_true", help="the default: a few minutes on 2 cores")
    speed.add_argument("--full", action="store_true", help="more tosses, and the 2 %% targets measured")
    _add_seed(p)
    p.add_argument("--out", default="accuracy", metavar="FOLDER",
                   help="folder for accuracy.md and accuracy.png (created if missing)")
    p.set_defaults(func=_cmd_accuracy)

    p = add("fit", "binomial GLM fits of P_e(beta) and their extrapolation, as a figure",
            "Simulate P_e at thick betas, fit every binomial GLM (beta or log beta, logit or cloglog) and "
            "predict P_e at --targets with 95% intervals; the figure goes to --out. The paper's toss "
            "(theta_d uniform, k = 0.5), so there is no --scene.")
    p.add_argument("--gamma", type=scene_value("floor", "gamma"), default=0.4, metavar="G",
                   help="coefficient of restitution in [0, 1]")
    p.add_argument("--betas", type=_BETAS, nargs="+", default=[0.1, 0.14, 0.19, 0.23, 0.3, 0.354, 0.43],
                   metavar="RAD", help="tip-over angles simulated and fitted, each in (0, pi/2) rad")
    p.add_argument("--targets", type=_BETAS, nargs="+", default=[0.04, 0.14], metavar="RAD",
                   help="tip-over angles to predict P_e at, each in (0, pi/2) rad")
    p.add_argument("--z-drop", type=scene_value("launch", "z_drop"), default=1e4, metavar="Z",
                   help="drop height Z_d in half-diagonals, > 1")
    p.add_argument("--tosses", type=integer(1, MAX_TOSSES), default=200_000, metavar="N",
                   help="tosses at each beta")
    _add_seed(p)
    p.add_argument("--out", default="fit.png", metavar="FILE.png",
                   help="the figure (.png appended if there is no suffix; an existing file of that "
                        "format is overwritten)")
    p.set_defaults(func=_cmd_fit)

    from .faircoin import LAUNCHES
    p = add("fair-coin", "the beta (thickness/diameter) at which P_e = 1/3: a GLM root search",
            "Find the tip-over angle beta at which P_e = 1/3 (a fair three-sided coin) by a binomial GLM "
            "fitted near the root, with a Fieller 95% interval (docs/launches.md). Stage 1 brackets the "
            "root on --m1 betas in [--lo, --hi]; stage 2 fits --m2 betas around it, adding rounds until "
            "the half-width is at most --target. The paper's coin (k = 0.5), so there is no --scene.")
    p.add_argument("--launch", choices=LAUNCHES, default="paper",
                   help="paper: Z_d = 1e4, theta_d uniform; 15cm: the hand drop of the *-15cm presets")
    p.add_argument("--gamma", type=scene_value("floor", "gamma"), default=0.4, metavar="G",
                   help="coefficient of restitution in [0, 1]")
    _add_seed(p)
    p.add_argument("--lo", type=_BETAS, default=0.45, metavar="RAD", help="stage 1 bracket: lowest beta")
    p.add_argument("--hi", type=_BETAS, default=0.78, metavar="RAD", help="stage 1 bracket: highest beta")
    p.add_argument("--m1", type=integer(3, 1000), default=12, metavar="N", help="stage 1 points")
    p.add_argument("--n1", type=integer(1, MAX_TOSSES), default=20_000, metavar="N",
                   help="stage 1 tosses per point")
    p.add_argument("--m2", type=integer(3, 1000), default=7, metavar="N", help="stage 2 points around the root")
    p.add_argument("--n2", type=integer(1, MAX_TOSSES), default=100_000, metavar="N",
                   help="stage 2 tosses per point per round")
    p.add_argument("--half-width", type=real(0.0, 0.5, lo_open=True), default=0.03, metavar="RAD",
                   help="stage 2 design half-width in beta")
    p.add_argument("--target", type=real(0.0, 0.5, lo_open=True), default=0.002, metavar="RAD",
                   help="stop when the interval's half-width in beta is at most this")
    p.add_argument("--max-rounds", type=integer(1, 100), default=3, metavar="N", help="stage 2 rounds at most")
    p.add_argument("--out", metavar="FILE.png",
                   help="write the P_e(beta) figure (.png appended if there is no suffix; default: none)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_fair_coin)

    p = add("fig3", "redraw the paper's Fig. 3 (Z against theta) as a figure")
    _add_scene(p, theta=True, default_scene="paper-fig3")
    p.add_argument("--out", default="fig3.png", metavar="FILE.png",
                   help="the figure (.png appended if there is no suffix; an existing file of that "
                        "format is overwritten)")
    p.set_defaults(func=_cmd_fig3)

    p = add("reproduce", "the paper's figures, Table I, pound and nickel into a folder",
            "Regenerate the paper's Figs. 3 and 5, Table I against the model, the pound and the nickel: "
            "fig3.png, fig5.png, basins.png, pe_vs_zdrop.png, glm.png, report.md and results.json in "
            "--out (existing files of those names are overwritten). The paper's coins, so there is no "
            "--scene.")
    speed = p.add_mutually_exclusive_group()
    speed.add_argument("--quick", action="store_true", help="the default: about 3 minutes on 2 cores")
    speed.add_argument("--full", action="store_true", help="publication precision (long)")
    p.add_argument("--out", default="report", metavar="FOLDER", help="the report's folder (created if missing)")
    _add_seed(p)
    _add_quiet(p)
    p.set_defaults(func=_cmd_reproduce)

    for p in sub.choices.values():
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    return parser


def main(argv=None) -> int:
    args = None
    try:
        args = build_parser().parse_args(argv)
        args.func(args)
    except (UsageError, ValueError) as exc:
        msg = " ".join(str(exc).split())       # one line
        if not msg.startswith("coin-toss"):
            msg = f"coin-toss {args.command}: {msg}" if args is not None else f"coin-toss: {msg}"
        sys.stderr.write(msg + "\n")
        return 2
    except RuntimeError as exc:
        from stats.executors import ExecutorError
        if not isinstance(exc, ExecutorError):
            raise
        sys.stderr.write(f"coin-toss: error: {exc}\n")       # workers kept dying: not bad input
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
