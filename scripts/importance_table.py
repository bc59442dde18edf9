"""Importance sampling over theta_d against plain sampling for the nickel, per CPU-second, at several Z_d.

For each drop height Z_d:

- plain: ``stats.fixed_n`` on the scene's sampler (theta_d ~ U[0, pi)), N tosses;
- IS: ``stats.importance.cross_entropy_fit`` on theta_d in [0, pi/2] (the mirror
  theta -> pi - theta keeps edges, so U[0, pi/2] has the P_e of U[0, pi)), wrapped in a
  defensive mixture with weight lam on the uniform, then ``importance_estimate`` with n draws;
- efficiency = (variance x CPU-seconds per toss)_plain / (variance x CPU-seconds per toss)_IS
  (``stats.importance.efficiency``), the pilot's CPU included in the IS cost.

CPU time is ``time.process_time()`` with numba limited to one thread
(``numba.set_num_threads(1)``), so it is the single-core cost of the run.
Units: g = 1, half-diagonal = 1.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

# OpenBLAS worker threads spin after each np.dot (importance_estimate calls it per batch); on a
# 2-core machine they add ~50% to the process CPU time of the IS draws. One BLAS thread keeps the
# CPU-seconds the kernel's. Effective only when this file runs before numpy is imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

NICKEL = {"beta": 0.04, "gamma": 0.4, "k": 0.5}
HALF_PI = 0.5 * math.pi
#: below this many effective hits behind var(w hit), the IS variance (hence eff) is flagged unreliable
UNRELIABLE_HITS = 30

#: sizes of the default run (about 3-5 CPU-minutes) and of ``--quick`` (a few seconds)
SIZES = {
    "default": {"z_drops": [5.0, 14.0, 20.0, 100.0, 1e4], "tosses": 1 << 23, "draws": 1 << 21,
                "pilot": 1 << 17, "iterations": 3, "lams": [0.1, 0.5], "bins": [64, 256]},
    "quick": {"z_drops": [5.0, 20.0, 100.0, 1e4], "tosses": 1 << 17, "draws": 1 << 16,
              "pilot": 1 << 14, "iterations": 3, "lams": [0.5], "bins": [64]},
}


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="tiny sizes (for tests)")
    p.add_argument("--z-drops", type=float, nargs="+", default=None)
    p.add_argument("--tosses", type=int, default=None, help="plain tosses per Z_d")
    p.add_argument("--draws", type=int, default=None, help="IS draws per Z_d and configuration")
    p.add_argument("--pilot", type=int, default=None, help="cross-entropy draws per iteration")
    p.add_argument("--iterations", type=int, default=None, help="cross-entropy iterations")
    p.add_argument("--lams", type=float, nargs="+", default=None, help="defensive weights lam")
    p.add_argument("--bins", type=int, nargs="+", default=None, help="proposal bins on [0, pi/2]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1, help="numba threads (1: clean per-CPU cost)")
    p.add_argument("--out", default="docs/importance.md", help="markdown table")
    p.add_argument("--png", default=None, help="proposal plot (default: importance_proposals.png beside --out)")
    p.add_argument("--json", nargs="?", const="-", default=None, metavar="PATH",
                   help="also write the results as JSON to PATH (or stdout without PATH)")
    args = p.parse_args(argv)
    sizes = dict(SIZES["quick" if args.quick else "default"])
    for key in sizes:
        if getattr(args, key) is not None:
            sizes[key] = getattr(args, key)
    args.sizes = sizes
    return args


class _HitRecorder:
    """``simulate`` that also keeps the drop angles of the hits (for the weight moments and the plot)."""

    def __init__(self, simulate):
        self.simulate = simulate
        self.hit_theta = []

    def __call__(self, theta):
        hits = self.simulate(theta)
        self.hit_theta.append(np.asarray(theta)[hits])
        return hits

    def hits(self):
        return np.concatenate(self.hit_theta) if self.hit_theta else np.empty(0)


def _plain(scene, tosses, seed):
    from coin_env.sampling import TossCounter, scene_sampler
    from stats import sequential
    counter = TossCounter()
    cpu0 = time.process_time()
    est = sequential.fixed_n(scene_sampler(scene, counter), seed=seed, tosses=tosses, batch_size=1 << 18)
    cpu = time.process_time() - cpu0
    p = est.p_edge
    return {"tosses": est.tosses, "edges": est.edges, "truncated": counter.truncated, "p": p,
            "se": math.sqrt(p * (1 - p) / est.tosses), "ci": list(est.ci), "variance": p * (1 - p),
            "cpu_seconds": cpu, "cpu_us_per_toss": 1e6 * cpu / est.tosses}


def _importance(scene, lam, bins, sizes, seed):
    from coin_env.sampling import TossCounter, scene_indicator
    from stats import importance
    counter = TossCounter()
    simulate = scene_indicator(scene, counter)
    cpu0 = time.process_time()
    proposal = importance.cross_entropy_fit(simulate, lo=0.0, hi=HALF_PI, bins=bins, pilot=sizes["pilot"],
                                            iterations=sizes["iterations"], lam=lam, seed=[*seed, 1])
    pilot_cpu = time.process_time() - cpu0
    pilot_tosses = counter.tosses
    recorder = _HitRecorder(simulate)
    cpu0 = time.process_time()
    est = importance.importance_estimate(recorder, proposal, seed=[*seed, 2], n=sizes["draws"])
    draw_cpu = time.process_time() - cpu0
    # moments of y = w * hit from the recorded hits: sum y^2 gives var(w hit), sum y^4 its noise
    w_hit = proposal.weight(recorder.hits())
    s2, s4 = float(np.sum(w_hit**2)), float(np.sum(w_hit**4))
    n = est.tosses
    var = est.extra["per_toss_variance"]
    # relative variance of the sample variance of y, m4/(n m2^2) - 1/n (P^2 << E[y^2] dropped)
    rel_var_of_var = max(s4 / s2**2 - 1.0 / n, 0.0) if s2 > 0 else math.inf
    return {"lam": lam, "bins": bins, "pilot_tosses": pilot_tosses, "pilot_hits": proposal.info["pilot_hits"],
            "pilot_fell_back": proposal.info["fell_back"], "draws": n, "hits": est.edges, "p": est.p_edge,
            "se": est.extra["se"], "variance": var, "ess": est.ess, "ess_hits": est.extra["ess_hits"],
            "variance_hits": s2**2 / s4 if s4 > 0 else 0.0,
            "rel_se_variance": math.sqrt(rel_var_of_var),
            "max_weight": est.extra["max_weight"], "weight_bound": proposal.max_weight,
            "pilot_cpu_seconds": pilot_cpu, "draw_cpu_seconds": draw_cpu, "cpu_seconds": pilot_cpu + draw_cpu,
            "cpu_us_per_draw": 1e6 * draw_cpu / n, "truncated": counter.truncated,
            "proposal": {"edges": proposal.q.edges.tolist(), "probs": proposal.q.probs.tolist()},
            "hit_theta": recorder.hits().tolist()}


def _compare(plain, imp):
    from stats.importance import efficiency
    if plain["variance"] > 0 and imp["variance"] > 0:
        eff = efficiency(plain["variance"], plain["cpu_seconds"], imp["variance"], imp["cpu_seconds"],
                         plain_tosses=plain["tosses"], is_tosses=imp["draws"])
        eff_no_pilot = efficiency(plain["variance"], plain["cpu_seconds"], imp["variance"],
                                  imp["draw_cpu_seconds"], plain_tosses=plain["tosses"], is_tosses=imp["draws"])
        # delta method: plain variance ~ p, rel SE 1/sqrt(edges); IS variance rel SE from sum y^4
        rel = math.sqrt((1 - plain["p"]) / plain["edges"] + imp["rel_se_variance"] ** 2)
        vr = plain["variance"] / imp["variance"]
    else:
        eff = eff_no_pilot = vr = rel = math.nan
    z = (imp["p"] - plain["p"]) / math.hypot(imp["se"], plain["se"]) if (imp["se"] or plain["se"]) else math.nan
    return {"variance_ratio": vr, "efficiency": eff, "efficiency_no_pilot": eff_no_pilot,
            "efficiency_rel_se": rel, "z": z}


def run(sizes, seed=0, threads=1, log=None):
    """The table as a dict: one row per Z_d with its plain run and one IS run per (lam, bins)."""
    import numba

    from coin_env.physics import Coin
    from coin_env.sampling import paper_scene, scene_indicator
    numba.set_num_threads(threads)
    coin = Coin(**NICKEL)
    rows = []
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for z_drop in sizes["z_drops"]:
        scene = paper_scene(coin, z_drop)
        scene_indicator(scene)(np.linspace(0.0, HALF_PI, 64))  # load the kernel before timing
        zkey = int(round(z_drop * 1000))
        plain = _plain(scene, sizes["tosses"], [seed, zkey, 0])
        runs = []
        for lam in sizes["lams"]:
            for bins in sizes["bins"]:
                imp = _importance(scene, lam, bins, sizes, [seed, zkey, int(round(lam * 1000)), bins])
                imp.update(_compare(plain, imp))
                runs.append(imp)
        rows.append({"z_drop": z_drop, "plain": plain, "importance": runs})
        if log is not None:
            best = max(runs, key=lambda r: r["efficiency"] if math.isfinite(r["efficiency"]) else -1)
            print(f"Z_d = {z_drop:g}: plain p = {plain['p']:.3e} ({plain['edges']} edges), "
                  f"best IS eff {best['efficiency']:.2f} (lam {best['lam']}, bins {best['bins']}), "
                  f"{time.perf_counter() - wall0:.0f} s", file=log, flush=True)
    return {"coin": NICKEL, "seed": seed, "numba_threads": threads,
            "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"), "sizes": sizes, "rows": rows,
            "cpu_seconds": time.process_time() - cpu0, "wall_seconds": time.perf_counter() - wall0}


# --- output ----------------------------------------------------------------------------------


def plot_proposals(result):
    """Fitted proposal densities (mixture, lam included) against theta_d, one panel per Z_d."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    rows = result["rows"]
    fig = Figure(figsize=(9, 2.2 * len(rows) + 0.6), constrained_layout=True)
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    x = np.linspace(0.0, HALF_PI, 4001)
    for ax, row in zip(axes, rows):
        for imp in row["importance"]:
            edges, probs = np.asarray(imp["proposal"]["edges"]), np.asarray(imp["proposal"]["probs"])
            j = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, probs.size - 1)
            q = imp["lam"] / HALF_PI + (1 - imp["lam"]) * probs[j] / np.diff(edges)[j]
            ax.step(x, q, where="post", lw=1.0,
                    label=f"q: lam {imp['lam']:g}, {imp['bins']} bins (eff {imp['efficiency']:.1f})")
        # the zero-variance density p(theta) 1{edge} / P, estimated from the IS hits of the finest fit
        ref = max(row["importance"], key=lambda r: (r["bins"], -r["lam"]))
        theta = np.asarray(ref["hit_theta"])
        if theta.size and ref["p"] > 0:
            edges = np.asarray(ref["proposal"]["edges"])
            w = (1.0 / HALF_PI) / _mixture_pdf(ref, theta)
            mass, _ = np.histogram(theta, bins=edges, weights=w)
            dens = mass / (ref["p"] * ref["draws"] * np.diff(edges))
            ax.step(edges[:-1], np.maximum(dens, 1e-3), where="post", color="k", lw=0.7, alpha=0.6,
                    label=f"p·1{{edge}}/P from IS hits ({ref['bins']} bins)")
        ax.axhline(1 / HALF_PI, color="grey", ls=":", lw=0.8)
        ax.set_yscale("log")
        ax.set_ylim(1e-2, None)
        ax.set_ylabel("density")
        ax.set_title(f"Z_d = {row['z_drop']:g}", fontsize=9, loc="left")
        ax.legend(fontsize=6.5, loc="upper right", ncol=2)
    axes[-1].set_xlabel("drop angle theta_d (rad), target U[0, pi/2] (dotted)")
    fig.suptitle(f"Cross-entropy proposals over theta_d, nickel beta={NICKEL['beta']}, "
                 f"gamma={NICKEL['gamma']}, k={NICKEL['k']}", fontsize=10)
    return fig


def _mixture_pdf(imp, theta):
    edges, probs = np.asarray(imp["proposal"]["edges"]), np.asarray(imp["proposal"]["probs"])
    j = np.clip(np.searchsorted(edges, theta, side="right") - 1, 0, probs.size - 1)
    return imp["lam"] / HALF_PI + (1 - imp["lam"]) * probs[j] / np.diff(edges)[j]


def _f(x, digits=3):
    return "nan" if not math.isfinite(x) else f"{x:.{digits}g}"


def markdown(result, command, png_name):
    s = result["sizes"]
    lines = [
        "# Importance sampling over θ_d for the nickel",
        "",
        f"Nickel β = {NICKEL['beta']}, γ = {NICKEL['gamma']}, k = {NICKEL['k']}, paper toss (V_d = ω_d = 0). "
        f"Plain: {s['tosses']} tosses per Z_d (`stats.fixed_n`, θ_d ~ U[0, π)). "
        f"IS: cross-entropy pilot of {s['iterations']} × {s['pilot']} draws on θ_d ∈ [0, π/2] "
        f"(`cross_entropy_fit`, smoothing 0.02), defensive mixture λ·U + (1 − λ)·q, then "
        f"`importance_estimate` with {s['draws']} draws. Seed {result['seed']}.",
        "",
        f"CPU seconds are `time.process_time()` with `numba.set_num_threads({result['numba_threads']})`, "
        f"i.e. the single-core cost, with OpenBLAS at {result['blas_threads']} thread(s); "
        "IS seconds include the pilot. "
        f"Whole run: {result['cpu_seconds']:.0f} CPU s, {result['wall_seconds']:.0f} s wall.",
        "",
        "Command:",
        "",
        "```",
        command,
        "```",
        "",
        "## Plain sampling",
        "",
        "| Z_d | tosses | edges | p̂ | SE | p̂(1−p̂) | CPU s | µs/toss |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in result["rows"]:
        p = row["plain"]
        lines.append(f"| {row['z_drop']:g} | {p['tosses']} | {p['edges']} | {p['p']:.3e} | {p['se']:.2e} | "
                     f"{p['variance']:.3e} | {p['cpu_seconds']:.2f} | {p['cpu_us_per_toss']:.2f} |")
    lines += [
        "",
        "## Importance sampling",
        "",
        "eff = (var × CPU-s/toss)_plain / (var × CPU-s/toss)_IS, pilot included (± one delta-method SE from "
        "the noise of both variance estimates; timing noise not included); eff∞ = the same without the pilot "
        "(the limit of many draws). VR = per-draw variance ratio. z = (p̂_IS − p̂_plain)/√(SE_IS² + SE_plain²). "
        "'hits' are the IS draws that landed on edge; 'var hits' = (Σy²)²/Σy⁴ with y = w·1{edge}, the effective "
        "number of hits behind the IS variance estimate; † marks var hits < "
        f"{UNRELIABLE_HITS}: a few heavy-weight hits carry the variance and its estimate (and the ± ) is unreliable.",
        "",
        "| Z_d | λ | bins | pilot hits | hits | p̂_IS | SE_IS | var(w·hit) | VR | ESS | ESS hits | var hits "
        "| max w | CPU s (pilot) | eff | eff∞ | z |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in result["rows"]:
        for r in row["importance"]:
            lines.append(
                f"| {row['z_drop']:g} | {r['lam']:g} | {r['bins']} | {r['pilot_hits']} | {r['hits']} | "
                f"{r['p']:.3e} | {r['se']:.2e} | {r['variance']:.3e} | {_f(r['variance_ratio'])} | "
                f"{r['ess']:.3g} | {r['ess_hits']:.0f} | {r['variance_hits']:.0f} | {r['max_weight']:.2f} | "
                f"{r['cpu_seconds']:.2f} ({r['pilot_cpu_seconds']:.2f}) | "
                f"{_f(r['efficiency'])} ± {_f(r['efficiency'] * r['efficiency_rel_se'], 2)}"
                f"{' †' if r['variance_hits'] < UNRELIABLE_HITS else ''} | "
                f"{_f(r['efficiency_no_pilot'])} | {r['z']:+.2f} |")
    lines += ["", f"![fitted proposals]({png_name})", ""]
    return "\n".join(lines)


def _finite_json(obj):
    """JSON-safe copy: non-finite floats become None."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite_json(v) for v in obj]
    return obj


def main(argv=None):
    args = _parse(argv)
    result = run(args.sizes, seed=args.seed, threads=args.threads, log=sys.stderr)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    png = Path(args.png) if args.png else out.with_name("importance_proposals.png")
    plot_proposals(result).savefig(png, dpi=120)
    command = "python scripts/importance_table.py " + " ".join(argv if argv is not None else sys.argv[1:])
    text = markdown(result, command.strip(), png.name if png.parent == out.parent else str(png))
    marker = "<!-- conclusion -->"
    if out.exists() and marker in out.read_text():  # keep a hand-written conclusion across reruns
        text += "\n" + marker + out.read_text().split(marker, 1)[1]
    out.write_text(text)
    if args.json is not None:
        payload = json.dumps(_finite_json(result), indent=1)
        if args.json == "-":
            print(payload)
        else:
            Path(args.json).write_text(payload)
    print(f"{out}, {png}: {len(result['rows'])} Z_d, {result['cpu_seconds']:.0f} CPU s",
          file=sys.stderr if args.json == "-" else sys.stdout)
    return result


if __name__ == "__main__":
    main()
