"""Figures of the paper, drawn from data; nothing here simulates.

Each function takes the data returned by ``coin_env.experiments`` (or a
``Trajectory``) and returns a ``matplotlib.figure.Figure``. The figures are
built with the object API (``Figure`` directly, no pyplot state), so they work
under any backend and never open a window.

Units are the paper's: g = 1, half-diagonal = 1.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle

from .physics import Event, Outcome
from .physics.codes import ON_FLOOR_AFTER

_OUTCOME_COLOURS = {Outcome.HEADS: "#4c72b0", Outcome.TAILS: "#dd8452", Outcome.EDGE: "#c44e52",
                    Outcome.TRUNCATED: "#000000"}
_GAMMA_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e")


def collision_line(theta, beta: float) -> np.ndarray:
    """Height of the centre with the lowest corner on the floor: max_j(-j1 sin(theta + j2 beta))."""
    theta = np.asarray(theta, dtype=float)
    return np.maximum(np.abs(np.sin(theta + beta)), np.abs(np.sin(theta - beta)))


def trajectory_path(traj, points_per_segment: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """The toss's (theta, Z) path: free-flight parabolas (eqs. 3-5) between events and
    the collision line after SLIDE_START (and, with friction, STICK / SLIP / GLIDE) up
    to the following event."""
    beta = traj.coin.beta
    thetas, zs = [], []
    for i in range(len(traj.time) - 1):
        dt = traj.time[i + 1] - traj.time[i]
        if traj.event[i] in ON_FLOOR_AFTER:
            th = np.linspace(traj.theta[i], traj.theta[i + 1], points_per_segment)
            z = collision_line(th, beta)
        else:
            t = np.linspace(0.0, max(dt, 0.0), points_per_segment)
            th = traj.theta[i] + traj.omega[i] * t                       # eq. (5)
            z = traj.z[i] + traj.v[i] * t - 0.5 * t * t                  # eq. (3)
        thetas.append(th)
        zs.append(z)
    if not thetas:
        return np.array(traj.theta), np.array(traj.z)
    return np.concatenate(thetas), np.concatenate(zs)


def plot_fig3(traj, points_per_segment: int = 60, zoom_width: float = 0.7) -> Figure:
    """Fig. 3: Z against theta for one toss, collision line dotted, collisions dashed.

    An inset magnifies the last ``zoom_width`` radians of theta before the end
    (the accumulation of bounces, the slide and the cusp); 0 turns it off.

    Intended for ``trajectory(Coin(0.4, 0.8, 0.5), Launch(4.0, 1.489))``; works for any toss.
    """
    beta = traj.coin.beta
    fig = Figure(figsize=(9, 4.8), layout="constrained")
    ax = fig.add_subplot()
    th, z = trajectory_path(traj, points_per_segment)
    lo, hi = float(np.min(th)), float(np.max(th))
    pad = 0.05 * (hi - lo + 1e-9)
    grid = np.linspace(lo - pad, hi + pad, 4000)
    for n in range(math.floor((lo - pad) / math.pi) - 1, math.ceil((hi + pad) / math.pi) + 1):
        centre = n * math.pi + 0.5 * math.pi
        ax.axvspan(centre - beta, centre + beta, color=_OUTCOME_COLOURS[Outcome.EDGE], alpha=0.07, lw=0,
                   label=rf"edge basin: $|\theta - (n+\frac{{1}}{{2}})\pi| < \beta$" if n == 0 else None)
    ax.plot(grid, collision_line(grid, beta), ":", color="0.35", lw=1.2, label="collision line")
    ax.plot(th, z, "-", color="k", lw=1.0, label="motion of the centre")
    contact = np.isin(traj.event, [Event.IMPACT, Event.SLIDE_START, Event.CUSP])
    ct, cz = traj.theta[contact], traj.z[contact]
    half = 0.04
    ax.vlines(ct, cz - 2.5 * half, cz - half, color="0.55", lw=0.8, label="collisions")
    _event_markers(ax, traj, legend=True)
    below = np.flatnonzero(traj.energy < 1.0)
    if below.size:
        i = below[0]
        ax.annotate(f"E = {traj.energy[i]:.3f} < 1", (traj.theta[i], traj.z[i]), xytext=(-60, 25),
                    textcoords="offset points", color="tab:red", fontsize=8)
    flat = ct[np.abs(ct / math.pi - np.round(ct / math.pi)) * math.pi < 0.15]
    if flat.size:
        ax.annotate("flat cusp (θ = nπ): zero-time impacts\non alternating corners (path, not a marker)",
                    (flat[0], float(collision_line(flat[0], beta))), xytext=(flat[0] - 0.25, 0.08),
                    textcoords="data", fontsize=7, color="0.3", ha="right", va="bottom",
                    arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.6})
    if zoom_width > 0 and len(traj.time) > 2:
        _zoom_inset(ax, traj, th, z, zoom_width)
    ticks = np.arange(math.ceil(2 * (lo - pad) / math.pi), math.floor(2 * (hi + pad) / math.pi) + 1)
    ax.set_xticks(ticks * math.pi / 2, [_half_pi_label(int(t)) for t in ticks])
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(0.0, max(float(np.max(z)), 1.0) * 1.05)
    ax.set_xlabel(r"$\theta$ (rad)")
    ax.set_ylabel(r"$Z$, height of the centre (half-diagonals)")
    c, la = traj.coin, traj.launch
    ax.set_title(rf"Fig. 3: $k={c.k:g}$, $\beta={c.beta:g}$, $\gamma={c.gamma:g}$; "
                 rf"$Z_d={la.z_drop:g}$, $\theta_d={la.theta_drop:g}$ $\to$ {traj.outcome.label} "
                 f"({traj.impacts} impacts)", fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    return fig


def _event_markers(ax, traj, legend: bool, ms: float = 6.0) -> None:
    """Sliding starts, cusps and the first E < 1, drawn so that none hides another: the
    outcome ring is large and underneath, the event markers small, filled and on top."""
    below = np.flatnonzero(traj.energy < 1.0)
    if below.size:
        i = below[0]
        ax.plot(traj.theta[i], traj.z[i], "o", ms=2.2 * ms, mfc="none", mec="tab:red", mew=1.4, zorder=4,
                label="E < 1: outcome fixed" if legend else None)
    for event, marker, colour, label in ((Event.SLIDE_START, "v", "tab:blue", "bounces accumulate: sliding starts"),
                                          (Event.CUSP, "D", "tab:purple", "cusp: bouncing resumes")):
        sel = traj.event == event
        if np.any(sel):
            ax.plot(traj.theta[sel], traj.z[sel], marker, ms=ms, mfc=colour, mec="white", mew=0.6, zorder=5,
                    label=label if legend else None)


def _zoom_inset(ax, traj, th, z, width):
    beta = traj.coin.beta
    end = traj.theta[-1]
    sign = 1.0 if traj.theta[-1] >= traj.theta[0] else -1.0
    a, b = (end - width, end) if sign > 0 else (end, end + width)
    pad = 0.1 * width
    sel = (th >= a - pad) & (th <= b + pad)
    inset = ax.inset_axes([0.2, 0.5, 0.3, 0.42])
    grid = np.linspace(a - pad, b + pad, 800)
    inset.plot(grid, collision_line(grid, beta), ":", color="0.35", lw=1.0)
    inset.plot(th[sel], z[sel], "-", color="k", lw=0.8)
    contact = np.isin(traj.event, [Event.IMPACT, Event.SLIDE_START, Event.CUSP])
    ct, cz = traj.theta[contact], traj.z[contact]
    keep = (ct >= a - pad) & (ct <= b + pad)
    zr = float(np.ptp(z[sel])) if np.any(sel) else 0.1
    inset.vlines(ct[keep], cz[keep] - 0.25 * zr, cz[keep] - 0.1 * zr, color="0.55", lw=0.6)
    _event_markers(inset, traj, legend=False, ms=5.0)
    inset.set_xlim(a - pad, b + pad)
    if np.any(sel):
        inset.set_ylim(float(np.min(z[sel])) - 0.3 * zr, float(np.max(z[sel])) + 0.1 * zr)
    inset.tick_params(labelsize=6)
    n_in = int(np.count_nonzero(keep))
    inset.set_title(f"last {width:g} rad: {n_in} collisions", fontsize=7)
    ax.indicate_inset_zoom(inset, edgecolor="0.5")


def _half_pi_label(n: int) -> str:
    if n == 0:
        return "0"
    if n % 2 == 0:
        m = n // 2
        return r"$\pi$" if m == 1 else rf"${m}\pi$"
    return r"$\pi/2$" if n == 1 else rf"${n}\pi/2$"


def plot_fig5(grid, experiments=None, pound=None, nickel=None, pound_ref=None, nickel_ref=None) -> Figure:
    """Fig. 5: P_e against beta (log y) per gamma with 95% CI bands, the nuts as open rectangles.

    Parameters
    ----------
    grid : ``experiments.PeGrid``.
    experiments : sequence of ``measured.Nut`` (default Table I): rectangles spanning
        beta +- beta_err and P_obs +- sigma_obs.
    pound, nickel : optional model ``PointEstimate`` (filled marker with CI).
    pound_ref, nickel_ref : optional ``measured.RealCoin``: the paper's claim (x) and
        observation (open diamond with +-1 sigma).
    """
    if experiments is None:
        from .measured import TABLE_I
        experiments = TABLE_I
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = fig.add_subplot()
    ax.set_yscale("log")
    bands = {}
    for i, g in enumerate(grid.gammas):
        colour = _GAMMA_COLOURS[i % len(_GAMMA_COLOURS)]
        p = grid.p[i]
        ok = p > 0
        band = ax.fill_between(grid.betas, np.maximum(grid.ci_lo[i], 1e-7), grid.ci_hi[i], color=colour,
                               alpha=0.2, lw=0)
        (line,) = ax.plot(grid.betas[ok], p[ok], "o-", color=colour, ms=3.5, lw=1.2,
                          label=rf"model $\gamma={g:g}$ (band: 95% CI)")
        bands[line] = band
    for n, nut in enumerate(experiments):
        rect = Rectangle((nut.beta - nut.beta_err, nut.p_obs - nut.sigma_obs), 2 * nut.beta_err,
                         2 * nut.sigma_obs, fill=False, ec="k", lw=1.2,
                         label="nuts (Table I), $\\pm1\\sigma$" if n == 0 else None)
        ax.add_patch(rect)
        ax.annotate(nut.label, (nut.beta + nut.beta_err, nut.p_obs), xytext=(3, -3),
                    textcoords="offset points", fontsize=7)
    # the model, the paper's claim and the observation share one beta: drawn side by side
    # (offsets of 0.012 rad, far below the coins' own beta uncertainty), never on top of each other
    dodge = 0.012
    for est, ref, colour, name in ((pound, pound_ref, "tab:olive", "pound"),
                                   (nickel, nickel_ref, "tab:brown", "nickel")):
        if est is not None:
            ax.errorbar([est.beta], [est.p], yerr=[[est.p - est.ci_lo], [est.ci_hi - est.p]], fmt="s",
                        color=colour, ms=5, capsize=3, label=rf"{name}: model $\gamma={est.gamma:g}$, 95% CI")
        if ref is not None:
            ax.plot([ref.beta - dodge], [ref.claimed_p], "x", color=colour, ms=8, mew=2,
                    label=f"{name}: paper's model claim")
            if ref.p_obs:
                ax.errorbar([ref.beta + dodge], [ref.p_obs], yerr=[ref.sigma_obs], fmt="D", mfc="none",
                            color=colour, ms=6, capsize=3, label=f"{name}: observed, $\\pm1\\sigma$")
    ax.axhline(0.5, color="0.7", lw=0.8, ls="--", label=r"$P_e = 1/2$ (square, $\beta = \pi/4$)")
    ax.set_xlim(0.0, max(math.pi / 4, float(np.max(grid.betas))) * 1.03)
    ax.set_xlabel(r"$\beta$ (rad): tip-over angle; aspect angle for nuts A,B and D,E (as in Table II)")
    ax.set_ylabel(r"$P_e$")
    ax.set_title(rf"Fig. 5: $P_e$ vs $\beta$, $k={grid.k:g}$, $Z_d={grid.z_drop:g}$, "
                 f"{grid.tosses:,} tosses per point", fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    ax.legend([(bands[h], h) if h in bands else h for h in handles], labels, fontsize=7, loc="lower right")
    return fig


def plot_basins(basins) -> Figure:
    """Outcome against theta_d in [0, pi/2] as colour strips, one row per Z_d."""
    nz = len(basins.z_drops)
    fig = Figure(figsize=(9, 0.55 * nz + 1.6), layout="constrained")
    ax = fig.add_subplot()
    codes = [Outcome.HEADS, Outcome.TAILS, Outcome.EDGE, Outcome.TRUNCATED]
    cmap = ListedColormap([_OUTCOME_COLOURS[c] for c in codes])
    norm = BoundaryNorm(np.arange(len(codes) + 1) - 0.5, cmap.N)
    ax.imshow(basins.outcomes, aspect="auto", interpolation="nearest", cmap=cmap, norm=norm,
              extent=(0.0, 0.5 * math.pi, nz - 0.5, -0.5))
    ax.set_yticks(range(nz), [f"$Z_d$={z:g}\n(run {r:.1f})" for z, r in zip(basins.z_drops, basins.mean_run)],
                  fontsize=7)
    ax.axvline(0.5 * math.pi - basins.beta, color="w", lw=0.8, ls="--")
    ax.set_xlabel(r"$\theta_d$ (rad)")
    ax.set_title(rf"Outcome vs $\theta_d$: $\beta={basins.beta:g}$, $\gamma={basins.gamma:g}$, $k={basins.k:g}$, "
                 f"{basins.theta.size} drop angles (dashed: edge basin of Keller's first-impact rule); "
                 "run = mean run length in cells", fontsize=8)
    ax.legend(handles=[Patch(color=_OUTCOME_COLOURS[c], label=c.label) for c in codes], fontsize=7,
              loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return fig


def plot_pe_vs_zdrop(data, z_used: float, marks: dict | None = None) -> Figure:
    """P_e against Z_d (log x) per gamma with 95% CIs; the Z_d used is marked.

    ``marks`` maps a label to a Z_d drawn as a thin vertical line (e.g. physical drop heights).
    """
    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    ax = fig.add_subplot()
    ax.set_xscale("log")
    for i, g in enumerate(data.gammas):
        colour = _GAMMA_COLOURS[i % len(_GAMMA_COLOURS)]
        p = data.p[i]
        ax.errorbar(data.z_drops, p, yerr=[p - data.ci_lo[i], data.ci_hi[i] - p], fmt="o-", color=colour, ms=3.5,
                    capsize=2, lw=1.0, label=rf"$\gamma={g:g}$")
    ax.axvline(z_used, color="k", lw=1.2, ls="--", label=rf"$Z_d$ used = {z_used:g}")
    marks = dict(marks or {})
    for z in marks.values():
        ax.axvline(z, color="0.5", lw=0.8, ls=":")
    if marks:
        # labelled on a top axis, slanted: outside the data, so nearby heights (the nut's and
        # the nickel's 15 cm) overlap neither each other nor a point
        top = ax.secondary_xaxis("top")
        top.set_xticks(list(marks.values()), [f"{label} ($Z_d$ = {z:g})" for label, z in marks.items()],
                       fontsize=7, rotation=30, ha="left", color="0.3")
        top.tick_params(axis="x", which="minor", top=False, labeltop=False)
    ax.set_xlabel(r"drop height $Z_d$ (half-diagonals)")
    ax.set_ylabel(r"$P_e$")
    ax.set_ylim(bottom=0.0)
    ax.set_title(rf"$P_e$ vs $Z_d$: $\beta={data.beta:g}$, $k={data.k:g}$, {data.tosses:,} tosses per point, "
                 "95% CI", fontsize=10)
    ax.legend(fontsize=7)
    return fig


def plot_glm(ext, measured: dict | None = None) -> Figure:
    """P_e(beta) of ``measured.glm_extrapolation``: the simulated points with their CIs,
    every fitted GLM with its 95 % band down to the smallest target, and ``measured``
    ({label: (beta, p, lo, hi)}) direct estimates for comparison.

    The right panel magnifies the smallest target (the nickel) on a linear scale, where the
    gap between the extrapolations and a direct estimate, invisible on the log scale, shows.
    """
    fig = Figure(figsize=(12, 5.5), layout="constrained")
    ax, zx = fig.subplots(1, 2, width_ratios=[2.2, 1])
    g = ext.grid
    b = np.linspace(min(min(ext.targets), g.betas.min()) * 0.9, g.betas.max() * 1.05, 200)
    t0 = min(ext.targets)
    bz = np.linspace(0.85 * t0, 1.15 * t0, 100)
    for i, f in enumerate(ext.fits):
        colour = _GAMMA_COLOURS[i % len(_GAMMA_COLOURS)]
        for axis, grid_b in ((ax, b), (zx, bz)):
            p, lo, hi = f.predict(grid_b)
            axis.plot(grid_b, p, color=colour, label=f"{f.name}  AIC {f.aic:.1f}" if axis is ax else None)
            axis.fill_between(grid_b, lo, hi, color=colour, alpha=0.12)
    yerr = np.vstack([g.p[0] - g.ci_lo[0], g.ci_hi[0] - g.p[0]])
    ax.errorbar(g.betas, g.p[0], yerr=yerr, fmt="ko", ms=4, label=f"simulated, {g.tosses:,} tosses each")
    zoom_lo, zoom_hi = [], []
    for n, (label, (beta, p, lo, hi)) in enumerate((measured or {}).items()):
        colour = ("tab:red", "tab:blue", "tab:brown")[n % 3]
        for axis in (ax, zx):
            if axis is zx and not bz[0] <= beta <= bz[-1]:
                continue
            axis.errorbar([beta], [p], yerr=[[p - lo], [hi - p]], fmt="s", ms=6, capsize=3, color=colour,
                          label=label + ", 95% CI" if axis is ax else None)
            if axis is zx:
                zoom_lo.append(lo)
                zoom_hi.append(hi)
    for t in ext.targets:
        ax.axvline(t, color="grey", ls=":", lw=0.8)
        ax.annotate(rf"target $\beta$ = {t:g}", (t, 1.0), xycoords=("data", "axes fraction"), rotation=90,
                    xytext=(2, -4), textcoords="offset points", ha="left", va="top", fontsize=7, color="0.35")
    ax.set_yscale("log")
    ax.set_xlabel(r"tip-over angle $\beta$ (rad)")
    ax.set_ylabel(r"$P_e$")
    ax.set_title(rf"Binomial GLM fits of $P_e(\beta)$, $\gamma$ = {g.gammas[0]:g}, $Z_d$ = {g.z_drop:g}, "
                 "with 95% bands", fontsize=10)
    ax.legend(fontsize=7, loc="lower right")
    # the nickel, magnified: fits of log(beta) against the direct estimate
    preds = [f.predict(np.array([t0])) for f in ext.fits]
    close = [pr for pr, f in zip(preds, ext.fits) if f.aic - min(x.aic for x in ext.fits) < 10]
    lo_all = min([float(pr[1][0]) for pr in close] + zoom_lo)
    hi_all = max([float(pr[2][0]) for pr in close] + zoom_hi)
    zx.set_ylim(max(0.0, lo_all - 0.3 * (hi_all - lo_all)), hi_all + 0.3 * (hi_all - lo_all))
    zx.set_xlim(bz[0], bz[-1])
    zx.axvline(t0, color="grey", ls=":", lw=0.8)
    if abs(t0 - 0.04) < 1e-9:                         # the nickel: the paper's "about 1 in 6000"
        zx.axhline(1 / 6000, color="k", ls="--", lw=0.8, label='paper: "1 in 6000"')
        zx.legend(fontsize=7, loc="upper left")
    unit = 10.0 ** math.floor(math.log10(max(hi_all, 1e-300)))
    from matplotlib.ticker import FuncFormatter
    zx.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / unit:g}"))
    zx.set_xlabel(r"tip-over angle $\beta$ (rad)")
    zx.set_ylabel(rf"$P_e$ / $10^{{{int(round(math.log10(unit)))}}}$ (linear scale)")
    zx.set_title(rf"At $\beta$ = {t0:g}: extrapolation vs direct estimate", fontsize=10)
    return fig


def plot_accuracy(study) -> Figure:
    """Pareto plots of ``accuracy.AccuracyStudy``: numerical error against seconds per
    million tosses (left), and relative precision against CPU seconds (right), log-log."""
    fig = Figure(figsize=(12, 5))
    ax, bx = fig.subplots(1, 2)
    markers = {"contact_tol": "o", "slide_tol": "s", "max_events": "^", "z_drop": "D"}
    for i, beta in enumerate(sorted({r.beta for r in study.numerical})):
        for knob, m in markers.items():
            rows = [r for r in study.numerical if r.beta == beta and r.knob == knob]
            if not rows:
                continue
            x = [1e6 / r.tosses_per_second for r in rows]
            y = [max(abs(r.bias), r.bias_se) for r in rows]
            ax.plot(x, y, m + "-", color=_GAMMA_COLOURS[i], ms=5, label=f"β={beta:g} {knob}")
            for r, xx, yy in zip(rows, x, y):
                if r.default:
                    ax.plot(xx, yy, "*", color="k", ms=10)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU seconds per 10⁶ tosses")
    ax.set_ylabel("|P_e − P_e,ref| (or its paired SE when smaller)")
    ax.set_title(f"Numerical knobs at Z_d = {study.z_drop:g} (★ = default)")
    ax.legend(fontsize=7, ncol=2)
    for j, method in enumerate(("plain", "sequential", "inverse", "importance")):
        rows = [r for r in study.statistical if r.method == method]
        if rows:
            bx.plot([r.cpu_seconds for r in rows], [r.target for r in rows], "o-",
                    color=_GAMMA_COLOURS[j], label=method + (" (oracle n)" if method == "plain" else ""))
    bx.set_xscale("log")
    bx.set_yscale("log")
    bx.invert_yaxis()
    bx.set_xlabel("CPU seconds")
    bx.set_ylabel("relative half-width of the 95 % interval\n(axis inverted: more precise is higher)")
    bx.set_title("Statistical knobs: the nickel (β = 0.04, γ = 0.4)")
    bx.legend(fontsize=8)
    fig.tight_layout()
    return fig
