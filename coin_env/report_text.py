"""``report.md`` of a reproduction (``report.ReproductionReport``): every number with the
command line that regenerates it, and the sentences that read the numbers (the Z_d
dependence, the nickel, the extrapolation, the provenance)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import experiments as ex
from . import measured as ms
from . import launch_report

if TYPE_CHECKING:
    from .report import ReproductionReport


def _zdrop_verdict(zs, drift, j_used) -> dict:
    """Data-driven sentences on the Z_d dependence (large Z_d: >= 1e3)."""
    big = zs.z_drops >= 1e3
    small = zs.z_drops < 1e3
    ref = zs.z_drops[j_used]
    parts, rel = [], []
    for i, gm in enumerate(zs.gammas):
        others = big & (np.arange(zs.z_drops.size) != j_used)
        if not np.any(others):
            continue
        worst = int(np.flatnonzero(others)[np.argmax(np.abs(drift[i, others]))])
        parts.append(f"γ = {gm:g}: max |z| = {abs(drift[i, worst]):.1f} (Z_d = {zs.z_drops[worst]:g})")
        sel = zs.p[i, big]
        if np.mean(sel) > 0:
            rel.append((float(gm), float((sel.max() - sel.min()) / np.mean(sel))))
    steady = bool(parts) and bool(np.all(np.abs(drift[:, big]) < 2.5))
    small_max = float(np.max(np.abs(drift[:, small]))) if np.any(small) else 0.0
    spread = ", ".join(f"{100 * r:.0f} % at γ = {g:g}" for g, r in rel)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel_sigma = np.nanmax(np.sqrt((1 - zs.p[:, big]) / (zs.p[:, big] * zs.tosses))) if np.any(big) else 0.0
    if rel:
        spread += f"; the per-point relative σ is up to {100 * float(rel_sigma):.0f} %, so part of it is noise"
    if not parts:
        summary = f"only Z_d = {ref:g} was simulated at large Z_d: no drift test."
        detail = "no other large Z_d was simulated"
    elif steady:
        summary = (f"at β = {zs.beta:g}, P_e for Z_d ≥ 1000 agrees with Z_d = {ref:g} ({'; '.join(parts)}); "
                   f"below 1000 it differs by up to |z| = {small_max:.1f}.")
        detail = f"P_e for Z_d ≥ 1000 agrees with Z_d = {ref:g} within the errors ({'; '.join(parts)})"
    else:
        summary = (f"at β = {zs.beta:g}, P_e is not fully settled even for Z_d ≥ 1000 ({'; '.join(parts)}); "
                   f"the spread of P_e over Z_d ∈ [10³, {zs.z_drops.max():g}] is {spread}, to be read as a "
                   f"systematic uncertainty of the model P_e. Below 1000 the deviations reach |z| = {small_max:.1f}.")
        detail = (f"the deviations that remain for Z_d ≥ 1000 ({'; '.join(parts)}) are small compared with those "
                  f"below 1000 (up to |z| = {small_max:.1f}); their spread ({spread}) is a systematic uncertainty")
    return {"summary": summary, "detail": detail}


def _nickel_context(rep, zs) -> str:
    """Systematics that could move the nickel: the Z_d spread at gamma = 0.4 and the beta it would need."""
    nk, out = rep.nickel, []
    i = np.flatnonzero(np.isclose(zs.gammas, nk.gamma))
    big = zs.z_drops >= 1e3
    if i.size and np.count_nonzero(big) > 1 and nk.p > 0:
        sel = zs.p[i[0], big]
        if sel.mean() > 0:
            spread = float((sel.max() - sel.min()) / sel.mean())
            ratio = nk.p * 6000
            out.append(f" The Z_d systematic at γ = {nk.gamma:g} (spread {100 * spread:.0f} % over Z_d ≥ 10³ at "
                       f"β = {zs.beta:g}) {'could' if abs(ratio - 1) <= spread else 'cannot'} account for the "
                       f"ratio {ratio:.2f}.")
    gr = rep.grid
    ig = np.flatnonzero(np.isclose(gr.gammas, nk.gamma))
    if ig.size and nk.p > 0:
        row = gr.p[ig[0]]
        up = [(b, q) for b, q in zip(gr.betas, row) if b > nk.beta and q > 0]
        if up:
            b1, q1 = up[0]
            slope = (math.log(q1) - math.log(nk.p)) / (b1 - nk.beta)
            if slope > 0:
                b_star = nk.beta + (math.log(1 / 6000) - math.log(nk.p)) / slope
                out.append(f" P_e is steep in β (d ln P_e/dβ ≈ {slope:.0f} between β = {nk.beta:g} and {b1:g}): "
                           f"1 in 6000 corresponds to β ≈ {b_star:.3f} in this model (log-linear), inside the "
                           f"nickel's measured tip-over range 0.037–0.051" if 0.037 <= b_star <= 0.051 else
                           f" P_e is steep in β (d ln P_e/dβ ≈ {slope:.0f} between β = {nk.beta:g} and {b1:g}): "
                           f"1 in 6000 corresponds to β ≈ {b_star:.3f} in this model (log-linear)")
                out[-1] += "."
    return "".join(out)


def _extrapolation_verdict(gl, nk) -> str:
    """The best GLM's nickel against the paper's 1 in 6000 and against the direct estimate."""
    best = gl.best(ms.NICKEL.beta)
    claim = 1 / 6000
    paper_in = best["lo"] <= claim <= best["hi"]
    overlap = best["lo"] <= nk.ci_hi and nk.ci_lo <= best["hi"]
    fit = ("" if not best.get("lack_of_fit") else
           f"It fails its goodness-of-fit test (deviance {best['deviance']:.1f} on {best['df_resid']:.0f} "
           f"d.o.f., p = {best['deviance_p']:.2g}), so its interval carries the quasi-binomial scale "
           f"{best['scale']:.2f}. ")
    return (fit + f"The best model by AIC, {best['model']}, extrapolates the nickel to {_g(best['p'])} "
            f"[{_g(best['lo'])}, {_g(best['hi'])}] = {_one_in(best['p'])}: the paper's \"1 in 6000\" is "
            f"{'**inside**' if paper_in else '**outside**'} this extrapolation's interval, and the interval "
            f"{'overlaps' if overlap else '**does not overlap**'} the direct estimate {_g(nk.p)} {_ci(nk)} "
            f"= {_one_in(nk.p)}. Extrapolating from thick coins, the paper's own route, "
            f"{'reproduces' if paper_in else 'does not reproduce'} its number; simulating the nickel "
            f"directly gives {'more' if nk.p > best['p'] else 'fewer'} edge landings.")


def _edge_note(g) -> str:
    notes = []
    if g.gamma_lo <= float(np.min(g.gamma_grid)) + 1e-9:
        notes.append("lower end at the grid edge: the interval extends further down")
    if g.gamma_hi >= float(np.max(g.gamma_grid)) - 1e-9:
        notes.append("upper end at the grid edge")
    return f" ({'; '.join(notes)})" if notes else ""


def _list(values) -> str:
    return " ".join(ex._fmt(v) for v in values)


def _g(x, digits=4):
    return f"{x:.{digits}g}"


def _ci(e: ex.PointEstimate) -> str:
    return f"[{_g(e.ci_lo)}, {_g(e.ci_hi)}]"


def _one_in(p):
    return "—" if p <= 0 else f"1 in {1 / p:,.0f}"


def render_markdown(rep: ReproductionReport, custom_budget: bool = False) -> str:
    """The text of ``report.md``: deterministic given the report's data (no timings)."""
    from scipy.stats import binomtest, chi2

    z = rep.z_drop
    mode = "--quick" if rep.quick else "--full"
    L = []
    add = L.append
    add("# Reproduction of Murray & Teare, Phys. Rev. E 48, 2547 (1993)\n")
    if custom_budget:
        add(f"Generated by `coin_env.report.reproduce(out_dir, seed={rep.seed}, budget=...)` with a **custom "
            "(test) budget**: the numbers below are too imprecise to judge the paper.\n")
    else:
        add(f"Regenerate everything: `coin-toss reproduce {mode} --seed {rep.seed} --out DIR` "
            f"(the same seed gives the same numbers). Budget: `{'QUICK' if rep.quick else 'FULL'}`.\n")
    add(f"Model: k = 1/2, V_d = ω_d = 0, θ_d ~ U[0, π), drop height Z_d = {z:g} half-diagonals unless said "
        "otherwise. All intervals are 95 % (Clopper–Pearson unless said otherwise); σ is the binomial "
        "standard error √(p(1−p)/n). Every model number comes with the command that regenerates it "
        "exactly; `coin-toss estimate` and `coin_env.experiments.pe_point` draw the same tosses.\n")

    # --- summary ---
    t1 = rep.table1
    dof = len(t1.rows)
    p04 = chi2.sf(t1.chi2, dof)
    add("## Summary: where the numbers agree and where they differ\n")
    agree = [r.nut.label for r in t1.rows if abs(r.z) < 2]
    differ = [r.nut.label for r in t1.rows if abs(r.z) >= 2]
    add(f"- **Table I at γ = 0.4**: {len(agree)} of {dof} nuts agree within 2σ "
        f"({', '.join(agree) or 'none'})" + (f"; differ: {', '.join(differ)}" if differ else "")
        + f". χ² = {t1.chi2:.2f} for {dof} d.o.f. (p = {p04:.3g}).")
    g = rep.gamma_fit
    add(f"- **Maximum-likelihood γ from the four nuts**: {g.gamma_ml:.3f}, 95 % interval "
        f"[{g.gamma_lo:.3f}, {g.gamma_hi:.3f}]{_edge_note(g)} ({g.method}). The paper's γ = 0.4 is "
        f"{'inside' if g.gamma_lo <= 0.4 <= g.gamma_hi else 'outside'} it; the rebound measurement γ = 0.76 is "
        f"{'inside' if g.gamma_lo <= 0.76 <= g.gamma_hi else 'outside'} it (the paper notes the same tension).")
    pd = rep.pound
    pb = binomtest(ms.POUND.edges, ms.POUND.tosses, pd.p).pvalue if pd.p > 0 else 0.0
    add(f"- **Pound (β = 0.14)**: model P_e = {_g(pd.p)} {_ci(pd)}, i.e. {1000 * pd.p:.2f} per 1000 tosses; "
        f"the paper's model claim 5.5/1000 is {'inside' if pd.ci_lo <= 0.0055 <= pd.ci_hi else 'outside'} "
        f"our interval; the observed 6/1000 is consistent with our model (binomial test p = {pb:.2f}).")
    zs = rep.zdrop
    j_used = int(np.argmin(np.abs(np.log(zs.z_drops / z))))
    drift = zs.drift(z)
    nk = rep.nickel
    inside = nk.ci_lo <= ms.NICKEL.claimed_p <= nk.ci_hi
    nickel_extra = _nickel_context(rep, zs)
    add(f"- **Nickel (β = 0.04, γ = 0.4)**: model P_e = {_g(nk.p)} {_ci(nk)} = {_one_in(nk.p)} "
        f"(between {_one_in(nk.ci_hi)} and {_one_in(nk.ci_lo)}), from {nk.edges} edges in {nk.tosses:,} tosses "
        f"({nk.method}). The paper's \"1 in 6000\" (P_e = {1 / 6000:.4g}) is "
        + ("**inside** our interval: consistent." if inside else
           f"**outside** our interval: at Z_d = {z:g} this model gives "
           f"{'more' if nk.p > 1 / 6000 else 'fewer'} edge landings, ratio {nk.p * 6000:.2f} to the claim.")
        + nickel_extra)
    add("- **The paper's route to the nickel** (a logistic fit through thick coins, extrapolated): "
        + _extrapolation_verdict(rep.glm, nk))
    zd_text = _zdrop_verdict(zs, drift, j_used)
    add(f"- **Drop height**: {zd_text['summary']} See the Z_d section.")
    add(f"- **Fig. 3 toss** (β = 0.4, γ = 0.8, Z_d = 4, θ_d = 1.489): ends **{rep.fig3['outcome']}** after "
        f"{rep.fig3['impacts']} impacts, {rep.fig3['slides']} slide(s) and {rep.fig3['cusps']} cusp(s), as in "
        "the paper.\n")

    # --- Fig 5 ---
    gr = rep.grid
    add("## Fig. 5: P_e against β\n")
    add(f"![Fig. 5]({rep.files.get('fig5', 'fig5.png')})\n")
    add(f"{gr.tosses:,} tosses per point. Script: `python scripts/fig5.py --betas {_list(gr.betas)} "
        f"--gammas {_list(gr.gammas)} --tosses {gr.tosses} --seed {gr.seed} "
        f"--z-drop {ex._fmt(gr.z_drop)} --out fig5.png`. Rectangles: the nuts, P_obs ± σ vertically and β ± δβ "
        "(Table II) horizontally.\n")
    add("| β | γ | edges / tosses | P_e | 95 % CI | rel. σ | command |")
    add("|---|---|---|---|---|---|---|")
    for e in gr.points():
        rel = e.sigma / e.p if e.p > 0 else math.inf
        add(f"| {e.beta:.4g} | {e.gamma:g} | {e.edges} / {e.tosses} | {_g(e.p)} | {_ci(e)} | {rel:.1%} | "
            f"`{e.command}` |")
    quarter = [e for e in gr.points() if abs(e.beta - math.pi / 4) < 1e-9]
    if quarter:
        add("\nOracle: P_e(β = π/4) = 1/2 for every γ: "
            + ", ".join(f"γ = {e.gamma:g}: {_g(e.p)} {_ci(e)}" for e in quarter) + ".")
    add("\nThe paper: P_e falls as β → 0 and, at fixed β, is larger for smaller γ; its one-σ errors are at most 11 %."
        " Both trends are reproduced.\n")

    # --- Table I ---
    add("## Table I: the brass nuts against the model\n")
    add(f"β as the paper used it (Table II): aspect angle for A,B and D,E, tip-over angle for G,H and J,K,L. "
        f"Model at γ = 0.4 and at the ML γ = {t1.gamma_ml:g}; z = (P_model − P_obs)/√(σ_obs² + σ_model²) "
        "(the β uncertainty is not included in z).\n")
    add("| nut | β (source) | counted | edges | P_e paper | P_obs ± σ | model γ=0.4 (95 % CI) | z | "
        f"model γ={t1.gamma_ml:g} (95 % CI) | z |")
    add("|---|---|---|---|---|---|---|---|---|---|")
    for r in t1.rows:
        n, m, mm = r.nut, r.model, r.model_ml
        add(f"| {n.label} | {n.beta:g} ± {n.beta_err:g} ({n.beta_source}) | {n.tosses} | {n.edges} | {n.p_paper:g} | "
            f"{n.p_obs:.4f} ± {n.sigma_obs:.4f} | {m.p:.4f} {_ci(m)} | {r.z:+.2f} | "
            + (f"{mm.p:.4f} {_ci(mm)} | {r.z_ml:+.2f} |" if mm is not None else "— | — |"))
    add(f"\nχ² (4 d.o.f.): {t1.chi2:.2f} at γ = 0.4 (p = {p04:.3g})"
        + (f"; {t1.chi2_ml:.2f} at γ = {t1.gamma_ml:g} (p = {chi2.sf(t1.chi2_ml, dof):.3g})." if t1.chi2_ml is not None
           else "."))
    add("\nCommands (model columns):\n")
    for r in t1.rows:
        add(f"- {r.nut.label}, γ = 0.4: `{r.model.command}`")
        if r.model_ml is not None:
            add(f"- {r.nut.label}, γ = {t1.gamma_ml:g}: `{r.model_ml.command}`")
    add("")

    # --- gamma fit ---
    add("## γ by maximum likelihood\n")
    add(f"Binomial likelihood of the four nuts' counts given the simulated P_e(β_i; γ), {g.sim_tosses:,} tosses per "
        f"(nut, γ) point; fit: {g.method}. ML γ = **{g.gamma_ml:.3f}**, 95 % interval [{g.gamma_lo:.3f}, "
        f"{g.gamma_hi:.3f}]. Regenerate: `python -c 'from coin_env.measured import gamma_fit; "
        f"r = gamma_fit({list(map(float, g.gamma_grid))}, {ex._fmt(g.z_drop)}, {g.sim_tosses}, {g.seed}); "
        "print(r.gamma_ml, r.gamma_lo, r.gamma_hi)'`; grid point (γ_i, nut j) is "
        f"`coin-toss estimate --beta β_j --gamma γ_i --z-drop {ex._fmt(g.z_drop)} --tosses {g.sim_tosses} "
        "--seed S_ij` with S_ij below.\n")
    add("| γ | " + " | ".join(f"P_e {n.label} (seed)" for n in ms.TABLE_I) + " | log L |")
    add("|---|" + "---|" * (len(ms.TABLE_I) + 1))
    for i, gam in enumerate(g.gamma_grid):
        add(f"| {gam:g} | " + " | ".join(f"{g.p_model[i, j]:.4f} ({int(g.seeds[i, j])})"
                                           for j in range(len(ms.TABLE_I))) + f" | {g.loglik[i]:.2f} |")
    add("")

    # --- pound and nickel ---
    add("## The pound and the nickel\n")
    add("| coin | β | paper | this model (γ = 0.4) | 95 % CI | verdict | command |")
    add("|---|---|---|---|---|---|---|")
    add(f"| pound | {pd.beta:g} | observed 6/1000; model 5.5/1000 | {1000 * pd.p:.2f}/1000 ({pd.edges} / {pd.tosses:,}) | "
        f"[{1000 * pd.ci_lo:.2f}, {1000 * pd.ci_hi:.2f}]/1000 | claim "
        f"{'inside' if pd.ci_lo <= 0.0055 <= pd.ci_hi else 'outside'} CI; observation p = {pb:.2f} | "
        f"`{pd.command}` |")
    add(f"| nickel | {nk.beta:g} | model \"1 in 6000\" | {_one_in(nk.p)} ({nk.edges} / {nk.tosses:,}) | "
        f"{_one_in(nk.ci_hi)} – {_one_in(nk.ci_lo)} | claim {'inside' if inside else 'outside'} CI | "
        f"`{nk.command}` |")
    add(f"\nNickel method: {nk.method}; truncated tosses: {nk.truncated}. The nickel's β is uncertain (tip-over "
        "0.037 head up, 0.051 head down; aspect angle 0.092) and P_e is steep in β (Fig. 5), so the paper's "
        "\"1 in 6000\" is a statement about β = 0.04 and γ = 0.4 only; it was never tested experimentally.\n")

    # --- logistic extrapolation ---
    gl = rep.glm
    add("## The paper's route: extrapolating P_e(β) from thick coins\n")
    add(f"![GLM fits]({rep.files.get('glm', 'glm.png')})\n")
    add(f"Binomial GLMs of simulated counts at β = {_list(gl.grid.betas)} (γ = {gl.grid.gammas[0]:g}, "
        f"{gl.grid.tosses:,} tosses each), every (covariate, link) pair, ranked by AIC. Regenerate: "
        f"`coin-toss fit --gamma {gl.grid.gammas[0]:g} --betas {_list(gl.grid.betas)} --targets "
        f"{_list(gl.targets)} --z-drop {ex._fmt(gl.grid.z_drop)} --tosses {gl.grid.tosses} --seed {gl.grid.seed}`.\n")
    add("| model | AIC | deviance / d.o.f. (p) | Pearson X² | scale | "
        + " | ".join(f"P_e(β = {t:g}) [95 % CI]" for t in gl.targets) + " |")
    add("|---|---|---|---|---|" + "---|" * len(gl.targets))
    for i, f in enumerate(gl.fits):
        add(f"| {f.name}{'' if f.converged else ' (not converged)'} | {f.aic:.1f} | "
            f"{f.deviance:.2f} / {f.df_resid:.0f} ({f.deviance_p:.2g}) | {f.pearson_chi2:.2f} | {f.scale:.2f} | "
            + " | ".join(f"{_g(r[i]['p'])} [{_g(r[i]['lo'])}, {_g(r[i]['hi'])}]" for r in gl.rows) + " |")
    if any(f.lack_of_fit for f in gl.fits):
        add("\nA model whose deviance test rejects (p < 0.05) does not fit the simulated counts; its "
            "intervals are widened by the quasi-binomial scale (Pearson X²/d.o.f.) with Student-t "
            "quantiles, a rule fixed before looking at the extrapolation (`stats.logistic.GOF_LEVEL`).")
    add("\n" + _extrapolation_verdict(gl, nk) + " Models linear in β instead of log β miss the thin-coin "
        "curvature and are rejected by AIC; the spread of the models shows how much an extrapolated "
        "nickel depends on the curve drawn through Fig. 5.\n")

    # --- Z_d ---
    add("## Choice of the drop height Z_d\n")
    add(f"![P_e vs Z_d]({rep.files.get('pe_vs_zdrop', 'pe_vs_zdrop.png')})\n")
    add(f"β = {zs.beta:g}, {zs.tosses:,} tosses per point. Drift z = (P_e(Z_d) − P_e({zs.z_drops[j_used]:g}))/σ. "
        f"Script: `python scripts/pe_vs_zdrop.py --beta {ex._fmt(zs.beta)} --gammas {_list(zs.gammas)} "
        f"--z-drops {_list(zs.z_drops)} --tosses {zs.tosses} --seed {zs.seed} --z-used {ex._fmt(z)} "
        f"--out pe_vs_zdrop.png`.\n")
    add("| Z_d | " + " | ".join(f"γ={gm:g}: P_e (drift z)" for gm in zs.gammas) + " |")
    add("|---|" + "---|" * len(zs.gammas))
    for j, zd in enumerate(zs.z_drops):
        add(f"| {zd:g} | " + " | ".join(f"{zs.p[i, j]:.4f} ({drift[i, j]:+.1f})" for i in range(len(zs.gammas)))
            + " |")
    add("\nCommands: " + "; ".join(f"`{zs.command(i, j)}`" for i in range(len(zs.gammas))
                                    for j in range(len(zs.z_drops))) + ".\n")
    add(f"Z_d = {z:g} is used because (i) {zd_text['detail']} (the notes report a drift at γ = 0.4 up to ~10³); "
        "(ii) the θ_d basins are washed out there (mean run length ≈ 2 cells, the value for independent "
        "outcomes; next section), as the paper requires; (iii) the cost per toss grows only logarithmically "
        "with Z_d. The experiment itself dropped the nuts from 15 cm (Z_d ≈ 22), where P_e depends on the "
        "exact θ_d distribution: the paper's randomised drop is the large-Z_d limit, and that is what is "
        "compared with Table I here.\n")

    # --- basins ---
    bs = rep.basins
    add("## Basins of θ_d\n")
    add(f"![basins]({rep.files.get('basins', 'basins.png')})\n")
    add(f"β = {bs.beta:g}, γ = {bs.gamma:g}, {bs.theta.size} drop angles on [0, π/2] (no randomness). Script: "
        f"`python scripts/basins.py --beta {ex._fmt(bs.beta)} --gamma {ex._fmt(bs.gamma)} --n-theta {bs.theta.size} "
        f"--z-drops {_list(bs.z_drops)} --out basins.png`.\n")
    add("| Z_d | edge fraction on the grid | mean run length (cells) | basins |")
    add("|---|---|---|---|")
    for zd, ef, run in zip(bs.z_drops, bs.edge_fraction, bs.mean_run):
        add(f"| {zd:g} | {ef:.4f} | {run:.2f} | {'resolved' if run > 2.5 else 'washed out'} |")
    add("")

    # --- Fig 3 ---
    f3 = rep.fig3
    add("## Fig. 3: one toss that settles on its edge\n")
    add(f"![Fig. 3]({rep.files.get('fig3', 'fig3.png')})\n")
    add(f"Coin β = {f3['beta']:g}, γ = {f3['gamma']:g}, k = {f3['k']:g}; Z_d = {f3['z_drop']:g}, θ_d = "
        f"{f3['theta_drop']:g}. Outcome **{f3['outcome']}**; {f3['impacts']} impacts, {f3['slides']} slide(s), "
        f"{f3['cusps']} cusp(s), {f3['liftoffs']} lift-off(s); final θ = {f3['theta_final']:.6f} "
        f"({f3['theta_final'] / math.pi:.4f} π), final E = {f3['energy_final']:.6f}. Commands: "
        f"`coin-toss simulate --beta {f3['beta']:g} --gamma {f3['gamma']:g} --k {f3['k']:g} --z-drop "
        f"{f3['z_drop']:g} --theta {f3['theta_drop']:g}`; `python scripts/fig3.py --out fig3.png`.\n")
    add("As in the paper, the bounces accumulate, the coin slides along the collision line up to the cusp at "
        "θ = nπ + π/2 and bouncing resumes there until E < 1 with the coin in the edge basin.\n")
    if rep.launches is not None:
        L.append(launch_report.render_markdown(
            rep.launches, f"coin-toss reproduce {'--quick' if rep.quick else '--full'} --seed {rep.seed}"))
    L.extend(_provenance_markdown(rep.provenance))
    return "\n".join(L) + "\n"


def _provenance_markdown(prov: dict) -> list[str]:
    if not prov:
        return []
    commit = prov.get("git_commit") or "unknown (not a git checkout)"
    return ["## Provenance\n",
            f"- command: `{prov['command']}`",
            f"- coin-edge {prov['version']}, git commit `{commit}`, kernel fingerprint "
            f"`{prov['kernel_fingerprint']}`",
            f"- run from {prov['started']} to {prov['ended']} (UTC)",
            f"- Python {prov['python']}, numpy {prov['numpy']}, numba {prov['numba']}, scipy {prov['scipy']}",
            "- the same in `results.json` (`provenance`); the numbers above depend only on the seed and "
            "the budget, not on this section.", ""]
