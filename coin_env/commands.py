"""The ``coin-toss`` subcommands: what each one runs and prints.

``cli.py`` holds the parser (options, help, examples) and ``main``; each ``_cmd_*`` here gets
the parsed arguments, already type-checked and bounded there (``cliargs``, ``limits``), and
writes one JSON object (``--json``) or text on stdout.
"""

from __future__ import annotations

import csv
import json
import sys

import numpy as np

from .cliargs import (UsageError, bound, describe_executor, output_file, output_folder, output_image,
                      precision_bar, toss_bar, writing)
from .limits import MAX_TOSSES


def _emit(args, payload: dict, text: str):
    if args.json:
        sys.stdout.write(json.dumps(payload, allow_nan=False) + "\n")   # NaN/Infinity are not JSON
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")


def _scene(args, default: str | None = None):
    """The scene of ``--scene`` (or ``default`` when no coin is given) with the flags applied."""
    import dataclasses

    from .scene_args import scene_from_args
    if args.scene is None and default is not None and args.beta is None and args.gamma is None:
        args.scene = default
    scene = scene_from_args(args)
    rules = {k: getattr(args, k) for k in ("contact_tol", "slide_tol") if getattr(args, k) is not None}
    if rules:
        scene = scene.replace(rules=dataclasses.replace(scene.rules, **rules))
    return scene



# --- simulate -------------------------------------------------------------------

def _cmd_simulate(args):
    from .scenes import scene_trajectory
    trace = None if args.trace is None else output_file("--trace", args.trace, (".csv",), ".csv")
    scene = _scene(args)
    if scene.disc is not None:                      # the 3D disc (coin_env/scene3d.py)
        from .scene3d import cli_simulate
        if args.theta is None and scene.disc.orientation == "plane" and scene.launch.theta.kind != "fixed":
            raise UsageError("--theta is required (the drop angle theta_d) unless the scene fixes it")
        _emit(args, *cli_simulate(scene, args.theta, None if trace is None else str(trace)))
        return
    if args.theta is None and scene.launch.theta.kind != "fixed":
        raise UsageError("--theta is required (the drop angle theta_d) unless the scene fixes it")
    tr = scene_trajectory(scene, args.theta)
    s = tr.summary()
    if trace is not None:
        with writing("--trace", trace), open(trace, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=["time", "z", "v", "theta", "omega", "event",
                                               "corner", "energy"])
            w.writeheader()
            for row in tr.rows():
                w.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v)
                            for k, v in row.items()})
        s = dict(s, trace=str(trace))
    text = (f"outcome {s['outcome']}  impacts {s['impacts']}  slides {s['slides']}  "
            f"lift-offs {s['liftoffs']}  truncated {s['truncated']}\n"
            f"theta_final {s['theta_final']:.12g}  energy_final {s['energy_final']:.12g}  "
            f"time {s['time']:.12g}" + (f"\nwrote {trace}" if trace is not None else ""))
    _emit(args, s, text)


# --- estimate ---------------------------------------------------------------------

def _estimate_json(est, counter) -> dict:
    out = {"p_edge": est.p_edge, "ci": [float(x) for x in est.ci], "confidence": est.confidence,
           "tosses": est.tosses, "edges": est.edges, "truncated": counter.truncated,
           "method": est.method, "stopped": est.stopped, "seconds": est.seconds,
           "simulated_tosses": counter.tosses}
    if "cs" in est.extra and est.method == "sequential":
        out["cs"] = est.extra["cs"]
    if counter.truncated:
        out.update(truncation=est.extra.get("truncation"),
                   ci_truncated_as_non_edge=est.extra.get("ci_truncated_as_non_edge"))
    if est.extra.get("mostly_truncated"):
        out["p_edge"] = None  # most tosses have no outcome: no P_e, only the bounds in "ci"
    if est.method == "plain" and est.confidence == 0.95:
        out["ci95"] = out["ci"]
    if est.method == "importance":
        out.update(ess=est.ess, variance_reduction=est.variance_reduction,
                   variance_reduction_per_second=est.extra.get("variance_reduction_per_second"),
                   max_weight=est.extra.get("weight_bound"), pilot_tosses=est.extra.get("pilot_tosses"),
                   ess_hits=est.extra.get("ess_hits"),
                   variance_reduction_lower=est.extra.get("variance_reduction_lower"))
    return out


#: estimate options that only some methods read: option -> (attribute, methods, default)
_METHOD_OPTIONS = {
    "--tosses": ("tosses", ("plain",), None),
    "--rel-precision": ("rel_precision", ("sequential", "inverse", "importance"), 0.05),
    "--max-tosses": ("max_tosses", ("sequential", "inverse", "importance"), 10**9),
    "--cs": ("cs", ("sequential",), "linear"),           # stats.cs.DEFAULT_CS
    "--lam": ("lam", ("importance",), 0.5),
    "--bins": ("bins", ("importance",), 64),
    "--pilot": ("pilot", ("importance",), 1 << 15),
}


def _check_estimate_args(args):
    """Refuse options the method would ignore (a silently ignored --tosses once ran for 8
    minutes), then fill in the defaults; and --workers without a pool to size."""
    for flag, (attr, methods, default) in _METHOD_OPTIONS.items():
        if getattr(args, attr) is None:
            setattr(args, attr, default)
        elif args.method not in methods:
            raise UsageError(f"{flag} is not used by --method {args.method} "
                             f"(only by {', '.join(methods)}); "
                             + ("give --rel-precision (and --max-tosses) instead" if flag == "--tosses"
                                else "leave it out"))
    if args.method == "plain" and args.tosses is None:
        raise UsageError("--tosses is required for --method plain (an integer in [1, "
                         f"{bound(MAX_TOSSES)}])")
    kind = args.executor or ("dask" if args.dask else "inprocess")
    if args.workers is not None and kind == "inprocess":
        raise UsageError("--workers sizes a pool of worker processes: give --executor processes or "
                         "--dask local with it (batches run in this process otherwise)")


def _cmd_estimate(args):
    from .remote import checkpoint_from_args, executor_from_args, run_estimate
    _check_estimate_args(args)
    scene = _scene(args)
    path, resume = checkpoint_from_args(args)
    executor = executor_from_args(args)
    if args.method == "plain":
        bar, progress = toss_bar(args, args.tosses, args.method)
    else:
        needed = None
        if args.method == "inverse":
            from stats.sequential import edges_for_precision
            needed = edges_for_precision(args.rel_precision, args.confidence)
        bar, progress = precision_bar(args, args.method, args.rel_precision, needed)
    try:
        est, counter, prov = run_estimate(
            scene, args.method, seed=args.seed, executor=executor, checkpoint_path=path, resume=resume,
            tosses=args.tosses, rel_precision=args.rel_precision, confidence=args.confidence,
            max_tosses=args.max_tosses, batch_size=args.batch_size, progress=progress, lam=args.lam,
            bins=args.bins, pilot=args.pilot, cs=args.cs, force=args.force)
    finally:
        if bar is not None:
            bar.close()
        executor.close()
    out = dict(_estimate_json(est, counter), provenance=prov)
    lo, hi = out["ci"]
    head = (f"most tosses truncated ({counter.truncated} of {counter.tosses}): no P_e; it lies in"
            if out["p_edge"] is None else f"P_e = {est.p_edge:.6g} ")
    text = (f"{head} {100 * est.confidence:g}% CI [{lo:.6g}, {hi:.6g}]  "
            f"({est.edges} edges in {est.tosses} tosses, {counter.truncated} truncated, "
            f"{args.method}, stopped: {est.stopped}, {est.seconds:.2f} s, "
            f"{describe_executor(prov['executor'])})")
    if est.edges and out["p_edge"] is not None:
        text += f"\n  = 1 in {1 / est.p_edge:.0f}"
    if counter.truncated:
        text += f"\n  {out['truncation']}"
    if est.method == "importance":
        vr, vr_lo = out["variance_reduction"], out["variance_reduction_lower"]
        text += (f"\n  effective hits (Kish ESS of w*hit) {out['ess_hits']:.0f}; variance reduction per toss "
                 + ("n/a (no edges)" if vr is None else f"{vr:.3g} (from these draws)")
                 + ("" if vr_lo is None else f", >= {vr_lo:.3g} at {100 * est.confidence:g}% confidence"))
    _emit(args, out, text)


def _cmd_scenes(args):
    from .scenes import PRESETS, Scene, list_presets
    if args.show:
        if args.show not in PRESETS:
            raise UsageError(f"--show must be one of {', '.join(PRESETS)}, got {args.show!r}")
        scene = Scene.load(args.show)
        _emit(args, scene.to_dict(), scene.to_toml())
        return
    rows = list_presets()
    _emit(args, {"scenes": [{"name": n, "citation": c} for n, c in rows]},
          "\n".join(f"{n:<18} {c}" for n, c in rows))


# --- the nickel and the logistic fits --------------------------------------------------

def _check_paper_scene(beta, gamma, z_drop):
    """The paper's toss (theta_d uniform) with these values is valid, before any work."""
    import argparse as _ap

    from .scene_args import scene_from_args
    scene_from_args(_ap.Namespace(beta=beta, gamma=gamma, z_drop=z_drop))


def _cmd_fit(args):
    from . import measured as ms
    from .figures import plot_glm
    png = output_image("--out", args.out)
    for beta in args.betas:
        _check_paper_scene(beta, args.gamma, args.z_drop)
    ext = ms.glm_extrapolation(args.betas, args.gamma, args.z_drop, args.tosses, args.seed,
                               targets=tuple(args.targets))
    with writing("--out", png):
        plot_glm(ext).savefig(png, dpi=130)
    out = {"png": str(png), **ext.to_dict()}
    lines = [f"{'model':<20} {'AIC':>8} {'deviance':>9} {'dof':>4} {'p(dev)':>8} {'X2':>8} {'scale':>6}  "
             + "  ".join(f"P_e({t:g}) [95% CI]" for t in ext.targets)]
    for i, f in enumerate(ext.fits):
        preds = "  ".join(f"{r[i]['p']:.3g} [{r[i]['lo']:.3g}, {r[i]['hi']:.3g}]" for r in ext.rows)
        lines.append(f"{f.name:<20} {f.aic:8.1f} {f.deviance:9.2f} {f.df_resid:4.0f} {f.deviance_p:8.2g} "
                     f"{f.pearson_chi2:8.2f} {f.scale:6.2f}  {preds}" + ("" if f.converged else "  (not converged)"))
    if any(f.lack_of_fit for f in ext.fits):
        lines.append("lack of fit (deviance p < 0.05): those intervals use the quasi-binomial scale "
                     "X2/dof and Student t quantiles")
    lines.append(f"wrote {png}")
    _emit(args, out, "\n".join(lines))


def _cmd_nickel(args):
    from . import experiments as ex
    from . import measured as ms
    _check_paper_scene(ms.NICKEL.beta, ex.GAMMA_PAPER, args.z_drop)
    # a count, not a bar toward --max-tosses: the run stops at the precision, long before the cap
    bar, _ = toss_bar(args, None, "nickel, direct")
    try:
        direct = ex.pe_sequential(ms.NICKEL.beta, ex.GAMMA_PAPER, args.z_drop, seed=args.seed,
                                  rel_precision=args.rel_precision, max_tosses=args.max_tosses,
                                  progress=None if bar is None else bar.update)
    finally:
        if bar is not None:
            bar.close()
    ext = ms.glm_extrapolation(seed=args.seed + 1, z_drop=args.z_drop, tosses=args.tosses_per_beta,
                               targets=(ms.NICKEL.beta,))
    best = ext.best(ms.NICKEL.beta)
    claim = 1 / 6000
    out = {"direct": direct.to_dict(), "logistic": best, "logistic_models": ext.rows[0],
           "paper": {"p_edge": claim, "one_in": 6000},
           "paper_inside_direct_ci": bool(direct.ci_lo <= claim <= direct.ci_hi)}

    def one_in(p):
        return f"1 in {1 / p:,.0f}" if p > 0 else "none"
    text = "\n".join([
        f"American nickel, beta = {ms.NICKEL.beta}, gamma = {ex.GAMMA_PAPER}, k = 0.5, Z_d = {args.z_drop:g}",
        f"  direct (sequential CS)  P_e = {direct.p:.4g} [{direct.ci_lo:.4g}, {direct.ci_hi:.4g}]  "
        f"= {one_in(direct.p)}  ({direct.edges} edges in {direct.tosses:,} tosses)",
        f"  logistic from thick beta, {best['model']}: P_e = {best['p']:.4g} [{best['lo']:.4g}, "
        f"{best['hi']:.4g}]  = {one_in(best['p'])}"
        + (f"  (lack of fit: deviance {best['deviance']:.1f} on {best['df_resid']:.0f} d.o.f., "
           f"p = {best['deviance_p']:.2g}; quasi-binomial interval, scale {best['scale']:.2f})"
           if best.get("lack_of_fit") else ""),
        f"  paper (extrapolated)    P_e = {claim:.4g}  = 1 in 6,000  "
        f"({'inside' if out['paper_inside_direct_ci'] else 'outside'} the direct interval)"])
    _emit(args, out, text)


# --- figures and the reproduction -----------------------------------------------------

def _cmd_fig3(args):
    from .figures import plot_fig3
    from .scenes import scene_trajectory
    png = output_image("--out", args.out)
    scene = _scene(args, default="paper-fig3")
    if args.theta is None and scene.launch.theta.kind != "fixed":
        raise UsageError("--theta is required (the drop angle theta_d) unless the scene fixes it")
    tr = scene_trajectory(scene, args.theta)
    with writing("--out", png):
        plot_fig3(tr).savefig(png, dpi=130)
    out = dict(tr.summary(), png=str(png))
    _emit(args, out, f"wrote {png}: {out['outcome']} after {out['impacts']} impacts")


def _cmd_reproduce(args):
    from .cliargs import show_progress
    from .report import reproduce
    folder = output_folder("--out", args.out)
    with writing("--out", folder):
        rep = reproduce(folder, quick=not args.full, seed=args.seed, progress=show_progress(args))
    files = {k: str(v) for k, v in rep.files.items()}
    out = {"out": str(folder), "files": files, "seconds": rep.seconds, "quick": not args.full,
           "seed": args.seed}
    _emit(args, out, f"wrote {', '.join(files.values())} to {folder}/ in {rep.seconds['total']:.0f} s")


def _cmd_accuracy(args):
    from .accuracy import accuracy_study, render_markdown
    from .figures import plot_accuracy
    out_dir = output_folder("--out", args.out)
    study = accuracy_study(quick=not args.full, seed=args.seed)
    command = f"coin-toss accuracy {'--full' if args.full else '--quick'} --seed {args.seed} --out {args.out}"
    with writing("--out", out_dir):
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "accuracy.md").write_text(render_markdown(study, command))
        plot_accuracy(study).savefig(out_dir / "accuracy.png", dpi=130)
    payload = {"out": str(out_dir), "files": ["accuracy.md", "accuracy.png"], **study.to_dict()}
    _emit(args, payload, f"wrote {out_dir / 'accuracy.md'} and {out_dir / 'accuracy.png'}")


# --- the fair three-sided coin ------------------------------------------------------

def _cmd_fair_coin(args):
    from .faircoin import fair_coin
    if not args.lo < args.hi:
        raise UsageError(f"--hi must be > --lo = {args.lo:g}, got {args.hi:g}")
    png = output_image("--out", args.out) if args.out else None
    total = args.m1 * args.n1 + args.max_rounds * args.m2 * args.n2
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=total, desc="fair-coin", unit="toss", unit_scale=True, file=sys.stderr)
    try:
        fc = fair_coin(args.launch, gamma=args.gamma, seed=args.seed, lo=args.lo, hi=args.hi, m1=args.m1,
                       n1=args.n1, m2=args.m2, half_width=args.half_width, n2=args.n2, target=args.target,
                       max_rounds=args.max_rounds, progress=None if bar is None else bar.update)
    finally:
        if bar is not None:
            bar.close()
    out = fc.to_dict()
    if png is not None:
        from .figures_launch import plot_faircoin
        with writing("--out", png):
            plot_faircoin([fc]).savefig(png, dpi=130)
        out["png"] = str(png)
    lo, hi = fc.ratio_ci
    ci = "unbounded" if lo is None else f"[{fc.beta_lo:.4f}, {fc.beta_hi:.4f}]"
    rci = "unbounded" if lo is None else f"[{lo:.3f}, {hi:.3f}]"
    text = (f"P_e = 1/3 at beta = {fc.beta:.4f} {ci} (95 %), thickness/diameter tan beta = {fc.ratio:.3f} {rci}\n"
            f"  {fc.launch_text}, gamma = {fc.gamma:g}, k = 0.5; {fc.tosses:,} tosses, {fc.rounds} round(s); "
            f"GLM lack of fit p = {fc.lack_of_fit_pvalue:.2g}\n"
            f"  equal solid angles: thickness/diameter 0.354 (beta 0.340); Keller first impact: beta = pi/6")
    _emit(args, out, text)


# --- bench ----------------------------------------------------------------------

def _cmd_bench(args):
    from .bench import bench
    out = bench(_scene(args, default="nickel"), args.tosses, args.repeats, args.seed)
    text = (f"{out['tosses_per_second']:.4g} tosses/s with {out['threads']} threads "
            f"(median of {out['repeats']}); baseline 1 thread {out['tosses_per_second_1thread']:.4g} "
            f"tosses/s (speed-up {out['parallel_speedup']:.2f}); raw paper kernel "
            f"{out['raw_kernel_tosses_per_second']:.4g} tosses/s (scene/raw {out['scene_vs_raw']:.3f})\n"
            f"compile/cache load {out['compile_seconds']:.2f} s, {out['impacts_per_toss']:.2f} impacts/toss")
    _emit(args, out, text)
